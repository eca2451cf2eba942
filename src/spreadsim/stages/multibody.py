"""The multibody stage: modal file -> exudyn model -> run with the concrete's loads -> files.

What it takes from other stages comes in as artifacts (:mod:`spreadsim.artifacts`): the
beam FE stage's modal file and, when the slosh stage ran, its wall loads and its
calibrated equivalent slosh model. It computes no other stage's work: flexible beams need
the modal file (``multibody.modal_file`` or the artifact ``beam.modal_file``), which
``spreadsim multibody`` without ``--modal-file`` obtains by running the chain's ``beam``
stage (:func:`spreadsim.standalone.run_multibody`). ``run_stage`` is the ``spreadsim run``
entry; ``run_multibody`` is what ``spreadsim multibody`` calls with an explicit coupling.
The drives' input shapers are the scenario's (:mod:`spreadsim.machine.shaping`), the
concrete's routes, their table and checks :mod:`spreadsim.machine.routes`', the concrete's
loads and slosh model :mod:`spreadsim.machine.concrete_loads`', the checks against the
Lagrange models :mod:`spreadsim.machine.cross_checks`'; this module reads the artifacts,
runs them and writes the files.

Concrete loads (``coupling``):

* ``"none"``: no concrete loads (the concrete rides rigidly in the hopper mass);
* ``"oneway"``: a load history applied to the hopper -- the paper's route. Its source, in
  this order: the CFD wall loads of the slosh stage when its run followed the
  machine's move (``slosh.loading = "acceleration"``); the table
  ``excitation.hopper_force_table``; else the equivalent slosh model (calibrated from the
  CFD when the slosh stage's model is there, ``slosh.rom_damping_ratio`` otherwise)
  driven by the hopper acceleration of an uncoupled run;
* ``"twoway"``: the equivalent slosh model (calibrated if given) with its modes as bodies
  on the hopper, coupled exactly inside the multibody model (no co-simulation);
* ``"twoway-cfd"``: co-simulation with the CFD itself (short runs: one interFoam restart
  per macro-step).
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from spreadsim.artifacts import StageInputs, StageOptions
from spreadsim.machine.beams import beams_for, modal_file_path
from spreadsim.machine.concrete_loads import (
    ONEWAY_PAPER,
    ONEWAY_REPLAY,
    ConcreteLoads,
    cfd_loads_refusal,
    check_load_table,
    concrete_loads,
    equivalent_slosh,
    source_text,
)
from spreadsim.machine.cross_checks import (
    DEFLECTION_TOLERANCE,
    FE_SHEAR_SOFTENING,
    SWAY_TOLERANCE,
    LagrangeResults,
)
from spreadsim.machine.cross_checks import cross_model_checks as rigid_run_checks
from spreadsim.machine.models import simulate_multibody
from spreadsim.machine.routes import (
    COMPARED,
    ONEWAY_TOLERANCE,
    REPLAY_TOLERANCE,
    ROUTES,
    compare_couplings,
    route_checks,
    route_table,
)
from spreadsim.multibody.flexbody import FlexibleBeam
from spreadsim.scenario import Scenario, ScenarioError, with_values
from spreadsim.verdicts import Check, fast_changes

__all__ = [
    "run_stage",
    "run_multibody",
    "multibody_results",
    "write_multibody",
    "compare_couplings",
    "concrete_surface_of",
    "ConcreteLoads",
    "concrete_loads",
    "COUPLINGS",
    "cross_model_checks",
    "lagrange_results",
    "route_table",
    "route_checks",
    "ROUTES",
    "COMPARED",
    "ONEWAY_PAPER",
    "ONEWAY_REPLAY",
    "ONEWAY_TOLERANCE",
    "REPLAY_TOLERANCE",
    "SWAY_TOLERANCE",
    "DEFLECTION_TOLERANCE",
    "FE_SHEAR_SOFTENING",
]

COUPLINGS = ("none", "oneway", "twoway", "twoway-cfd")

#: captions of the stage's figures for the report
FIGURE_CAPTIONS = {
    "motion.png": "Multibody model: trolley and cart position and speed, hopper acceleration (paper §8 motion curves).",
    "sway.png": "Multibody model: hopper sway angles.",
    "drives.png": "Multibody model: motor torques and rack forces of the servo drive lines (paper §8 motor driving forces).",
    "contacts.png": (
        "Multibody model: normal forces of the four trolley wheels on the beams' rails "
        "and of the four cart wheels on the frame rails."
    ),
    "deflection.png": (
        "Multibody model: rail deflection along the span at the worst instant, and the largest deflection over time "
        "(paper §8 deformation of the flexible beams)."
    ),
    "machine.gif": (
        "Multibody model: the machine in motion -- cart and beams, trolley, hopper swaying on its hanger, "
        "the concrete's CFD free surface; the small displacements (beam deflection, trolley and cart bounce) "
        "multiplied by the factor printed on the frames, travel and sway true to scale."
    ),
    "routes.png": (
        "Multibody model: hopper sway angle of the coupling routes on the same move -- rigid concrete, the paper's "
        "one-way route on the two-way run's motion, and the headline two-way run with the slosh modes in the hopper frame."
    ),
    "stress.png": (
        "Multibody model: von Mises stress of the most stressed beam at the worst instant "
        "(element centroids of the Craig-Bampton stress recovery), "
        "side view and the section at the largest stress, with the yield strength."
    ),
}


# --------------------------------------------------------------------------- the artifacts read
def _slosh_summary(inputs: StageInputs | None) -> dict[str, Any] | None:
    path = inputs.get("slosh.summary") if inputs is not None else None
    return json.loads(path.read_text(encoding="utf-8")) if path is not None else None


def _concrete_loads(scenario: Scenario, inputs: StageInputs | None) -> ConcreteLoads:
    """The one-way concrete loads (:func:`~spreadsim.machine.concrete_loads.concrete_loads`)
    from the artifacts ``slosh.summary`` and ``slosh.loads`` (the loads read only when used)."""
    slosh = _slosh_summary(inputs)
    has_loads = inputs is not None and inputs.has("slosh.loads")
    refusal = cfd_loads_refusal(scenario, has_loads, slosh)
    loads = inputs.get("slosh.loads") if inputs is not None and has_loads and not refusal else None
    origin = inputs.origin("slosh.loads") if inputs is not None else ""
    return concrete_loads(scenario, loads, refusal, slosh, origin)


def _equivalent_slosh(scenario: Scenario, inputs: StageInputs | None) -> tuple[Any, dict[str, Any]]:
    """The equivalent slosh model (:func:`~spreadsim.machine.concrete_loads.equivalent_slosh`)
    of the artifact ``slosh.slosh_model`` (the user's when given on the command line)."""
    path = inputs.get("slosh.slosh_model") if inputs is not None else None
    explicit = bool(inputs is not None and inputs.origin("slosh.slosh_model") == "command line")
    return equivalent_slosh(scenario, path, explicit)


def lagrange_results(inputs: StageInputs | None) -> LagrangeResults:
    """The Lagrange models' results the cross-model checks compare with, from the artifacts
    ``simulate_rigid5.summary``/``.timeseries`` and ``simulate_flex7.summary``."""
    if inputs is None:
        return LagrangeResults()
    r5 = inputs.get("simulate_rigid5.summary") if inputs.has("simulate_rigid5.summary") else None
    rigid5 = sway = None
    if r5 is not None:
        import xarray as xr

        rigid5 = json.loads(r5.read_text(encoding="utf-8"))
        ts = inputs.get("simulate_rigid5.timeseries") if inputs.has("simulate_rigid5.timeseries") else None
        if ts is not None:
            with xr.open_dataset(ts, engine="h5netcdf") as r5ds:
                sway = (r5ds["t"].values, r5ds["theta_x"].values)
    f7 = inputs.get("simulate_flex7.summary") if inputs.has("simulate_flex7.summary") else None
    flex7 = json.loads(f7.read_text(encoding="utf-8")) if f7 is not None else None
    return LagrangeResults(rigid5, sway, flex7)


def cross_model_checks(scenario: Scenario, rigid: Any, inputs: StageInputs | None) -> list[Check]:
    """:func:`spreadsim.machine.cross_checks.cross_model_checks` of the rigid-concrete run
    against the Lagrange models' results among ``inputs`` (:func:`lagrange_results`)."""
    return rigid_run_checks(scenario, rigid, lagrange_results(inputs))


# --------------------------------------------------------------------------- running
def run_multibody(
    scenario: Scenario,
    folder: Path,
    coupling: str = "none",
    fast: bool = False,
    plots: bool = True,
    inputs: StageInputs | None = None,
    say: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Run the multibody model with ``coupling`` and write results, figures and VTU files
    into ``folder`` (:func:`multibody_results`, then :func:`write_multibody`)."""
    t0 = time.perf_counter()
    results, flex = multibody_results(scenario, Path(folder), coupling, fast, inputs, say)
    results.summary.wall_time_s = time.perf_counter() - t0
    return write_multibody(results, flex, Path(folder), scenario, plots)


#: Coarsest output interval of a fast run (``--fast``) [s].
FAST_OUTPUT_DT = 0.02


def multibody_results(
    scenario: Scenario,
    folder: Path,
    coupling: str = "none",
    fast: bool = False,
    inputs: StageInputs | None = None,
    say: Callable[[str], None] = print,
    flex: list[FlexibleBeam] | None = None,
) -> tuple[Any, list[FlexibleBeam] | None]:
    """The multibody run with ``coupling`` and its flexible beams.

    ``inputs`` holds the artifacts it may use (``beam.modal_file``, ``slosh.loads``,
    ``slosh.summary``, ``slosh.slosh_model``); flexible beams need the modal file
    (``multibody.modal_file`` or ``beam.modal_file``: :func:`~spreadsim.machine.beams.beams_for`
    refuses them without). ``flex``: the beams of an earlier call on the same scenario (not
    loaded again). ``say``: the progress messages.
    """
    if coupling not in COUPLINGS:
        raise ScenarioError("--coupling", f"must be one of {', '.join(COUPLINGS)} (got {coupling!r})")
    if fast:
        # the whole move still runs (the model is several times faster than real time);
        # only the CFD co-simulation, which restarts interFoam every macro-step, is cut short
        sim = scenario.simulation
        t_end = min(sim.t_end, 5.0) if coupling == "twoway-cfd" else sim.t_end
        scenario = with_values(
            scenario, {"simulation.t_end": t_end, "simulation.output_dt": max(sim.output_dt, FAST_OUTPUT_DT)}
        )
    modal = modal_file_path(scenario, inputs)
    if flex is None:
        flex = beams_for(scenario, modal)
    loads_info: dict[str, Any] = {}
    if coupling == "twoway":
        from spreadsim.machine.routes import twoway_in_model

        results, loads_info = twoway_in_model(scenario, flex, *_equivalent_slosh(scenario, inputs))
    elif coupling == "twoway-cfd":
        from spreadsim.machine.routes import cosimulate_cfd

        results = cosimulate_cfd(scenario, flex, workdir=folder / "cosim_cfd", fast=fast)
        loads_info = {
            "concrete_loads_source": "cfd",
            "concrete_loads": "two-way co-simulation with the CFD (interFoam restarted per macro-step)",
        }
    else:
        from spreadsim.multibody.simulate import table_force

        if coupling == "oneway":
            loads = _concrete_loads(scenario, inputs)
            table = loads.table
            loads_info = {"concrete_loads_source": loads.source, "concrete_loads": loads.description}
            if table is None:
                from spreadsim.machine.routes import oneway_on_motion

                say("multibody: run with rigid concrete for the hopper motion that drives the slosh model (one-way)")
                model, source = _equivalent_slosh(scenario, inputs)
                rigid = simulate_multibody(scenario, flex, coupling="none")
                results, table = oneway_on_motion(scenario, flex, rigid.dataset, model)
                loads_info["slosh_model"] = source
                loads_info["concrete_loads"] = ONEWAY_PAPER + f"; slosh model: {source_text(source)}"
            else:
                check_load_table(table)
                results = simulate_multibody(scenario, flex, coupling="oneway", hopper_force=table_force(table))
            loads_info["peak_concrete_load_x_N"] = float(np.max(np.abs(np.asarray(table)[:, 1]))) if table else 0.0
        else:
            results = simulate_multibody(scenario, flex, coupling="none")
            loads_info = {
                "concrete_loads_source": "none",
                "concrete_loads": "none: the concrete rides rigidly in the hopper mass",
            }
    for key, value in loads_info.items():  # concrete_loads_source, concrete_loads, slosh_model, peak_concrete_load_x_N
        setattr(results.summary, key, value)
    if modal is not None:
        results.summary.modal_file = str(modal)
    return results, flex


def write_multibody(
    results: Any,
    flex: list[FlexibleBeam] | None,
    folder: Path,
    scenario: Scenario,
    plots: bool = True,
    surface: Any = None,
    extra_figures: list[Path] | None = None,
) -> dict[str, Any]:
    """Write a multibody run's ``timeseries.nc``, ``summary.json`` and (``plots``) its
    figures, the animation of the machine and the VTU files into ``folder``; returns the
    summary (a ``wall_time_s`` of the run gets the time of the figures added).
    ``surface``: the concrete's free surface drawn in the hopper
    (:func:`concrete_surface_of`), or None; ``extra_figures``: figures already drawn into
    ``folder`` to list in the summary."""
    t0 = time.perf_counter()
    if plots:
        from spreadsim.plot.multibody import plot_multibody, write_machine_outputs

        paths = plot_multibody(results.dataset, folder)
        machine = write_machine_outputs(scenario, results.dataset, flex, folder, surface)
        paths += [folder / f for f in machine["files"]] + list(extra_figures or [])
        results.summary.machine_animation = machine
        results.summary.figures = {p.name: FIGURE_CAPTIONS[p.name] for p in paths if p.name in FIGURE_CAPTIONS}
    if results.summary.wall_time_s is not None:
        results.summary.wall_time_s += time.perf_counter() - t0
    results.write(folder)
    return results.summary.to_json()


def concrete_surface_of(scenario: Scenario, inputs: StageInputs | None) -> Any:
    """The concrete's free surface from the slosh stage's ``slosh.nc`` (artifact
    ``slosh.netcdf``; its loading from ``slosh.summary``) for the animation, or None when
    the slosh stage did not run."""
    path = inputs.get("slosh.netcdf") if inputs is not None else None
    if path is None:
        return None
    from spreadsim.multibody.scene import concrete_surface

    summary = inputs.get("slosh.summary")  # type: ignore[union-attr]
    return concrete_surface(path, scenario.machine.hopper.geometry.fill_height, summary)


def coupling_routes(
    scenario: Scenario, two: Any, flex: list[FlexibleBeam] | None, folder: Path, inputs: StageInputs | None
) -> dict[str, Any]:
    """The routes beside the headline two-way run ``two``, each written without figures:
    rigid concrete (``folder/rigid``), the paper's one-way route -- the slosh model's loads
    on the rigid run's hopper motion (``folder/oneway``) -- and those loads replayed on the
    two-way run's own motion (``folder/oneway_replay``, which must give the two-way sway
    back). Returns the route table for the summary (:func:`route_table`) with the
    validity criterion of the one-way assumption
    (:func:`~spreadsim.machine.routes.oneway_validity`) and the runs' datasets under
    ``"_datasets"``."""
    from spreadsim.machine.routes import oneway_on_motion, oneway_validity

    t0 = time.perf_counter()
    rigid = simulate_multibody(scenario, flex, coupling="none")
    rigid.summary.concrete_loads_source, rigid.summary.concrete_loads = "none", ROUTES["none"][1]
    rigid.summary.wall_time_s = time.perf_counter() - t0
    model, source = _equivalent_slosh(scenario, inputs)
    t0 = time.perf_counter()
    one, _ = oneway_on_motion(scenario, flex, rigid.dataset, model)
    one.summary.wall_time_s = time.perf_counter() - t0
    model, _ = _equivalent_slosh(scenario, inputs)
    t0 = time.perf_counter()
    replay, _ = oneway_on_motion(scenario, flex, two.dataset, model)
    replay.summary.wall_time_s = time.perf_counter() - t0
    for run, what in ((one, ONEWAY_PAPER), (replay, ONEWAY_REPLAY)):
        run.summary.concrete_loads_source, run.summary.concrete_loads = "equivalent", what
        run.summary.slosh_model = source
    for name, run in (("rigid", rigid), ("oneway", one), ("oneway_replay", replay)):
        (folder / name).mkdir()
        write_multibody(run, flex, folder / name, scenario, plots=False)
    routes = route_table({"none": rigid, "oneway": one, "replay": replay, "twoway": two})
    if model is not None:
        routes["oneway_validity"] = oneway_validity(
            scenario, model, float(two.dataset["t"].values[-1]), ONEWAY_TOLERANCE
        )
    routes["_datasets"] = {"none": rigid.dataset, "oneway": one.dataset, "twoway": two.dataset}
    routes["_rigid"] = rigid
    return routes


def run_stage(scenario: Scenario, folder: Path, options: StageOptions) -> dict[str, Any]:
    """Stage entry point for ``spreadsim run``: the headline run couples the equivalent
    slosh model (calibrated on the slosh stage's CFD when there) two-way, its modes as
    bodies in the frame of the hopper on its hanger; beside it rigid concrete
    (``rigid/``) and the paper's one-way route on the headline run's hopper motion
    (``oneway/``), compared in the summary's ``routes`` and checked (``checks``)."""
    from spreadsim.plot.multibody import plot_routes

    folder = Path(folder)
    two, flex = multibody_results(scenario, folder, "twoway", bool(options.fast), options.inputs)
    routes = coupling_routes(scenario, two, flex, folder, options.inputs)
    datasets, rigid = routes.pop("_datasets"), routes.pop("_rigid")
    two.summary.routes = routes
    two.summary.add_checks(route_checks(routes))
    two.summary.add_checks(cross_model_checks(scenario, rigid, options.inputs))
    if options.fast:
        sim = scenario.simulation
        two.summary.fast_changes = fast_changes(
            {"simulation.output_dt": (sim.output_dt, max(sim.output_dt, FAST_OUTPUT_DT))}
        )
    logging.getLogger(__name__).info(
        "multibody two-way: %s steps of %g s to t = %g s, %s ODE2 coordinates, %.3g × real time; concrete loads: %s",
        two.summary.n_steps,
        two.summary.time_step_s,
        two.summary.t_end_s,
        two.summary.n_ode2,
        two.summary.real_time_factor or float("nan"),
        two.summary.concrete_loads,
    )
    routes_figure = plot_routes({ROUTES[k][0]: ds for k, ds in datasets.items()}, folder)
    summary = write_multibody(
        two,
        flex,
        folder,
        scenario,
        surface=concrete_surface_of(scenario, options.inputs),
        extra_figures=[routes_figure],
    )
    return summary
