"""The multibody stage: modal file -> exudyn model -> run with the concrete's loads -> files.

What it takes from other stages comes in as artifacts (:mod:`spreadsim.artifacts`): the
beam FE stage's modal file and, when the slosh stage ran, its wall loads and its
calibrated equivalent slosh model. It computes no other stage's work: flexible beams need
the modal file (``multibody.modal_file`` or the artifact ``beam.modal_file``), which
``spreadsim multibody`` without ``--modal-file`` obtains by running the chain's ``beam``
stage (:func:`spreadsim.standalone.run_multibody`). ``run_stage`` is the ``spreadsim run``
entry; ``run_multibody`` is what ``spreadsim multibody`` calls with an explicit coupling.
The drives' input shapers are the scenario's (:mod:`spreadsim.machine.shaping`), the
concrete's routes :mod:`spreadsim.machine.routes`'.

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

import dataclasses
import json
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from spreadsim.artifacts import StageInputs, StageOptions
from spreadsim.errors import SpreadsimError
from spreadsim.machine.beams import beams_for, modal_file_path
from spreadsim.machine.models import simulate_multibody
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


# --------------------------------------------------------------------------- concrete loads
@dataclass(frozen=True)
class ConcreteLoads:
    """A one-way load history of the concrete on the hopper, beyond its rigid motion.

    Attributes
    ----------
    table
        Rows ``[t, F_x, F_y, F_z]`` [s, N] (the format of ``excitation.hopper_force_table``),
        or None when made from an uncoupled run (``source`` ``"equivalent"``).
    source
        ``"cfd"``, ``"table"`` or ``"equivalent"``.
    description
        One line for the summary and the report.
    """

    table: list[list[float]] | None
    source: str
    description: str


def _slosh_summary(inputs: StageInputs | None) -> dict[str, Any] | None:
    path = inputs.get("slosh.summary") if inputs is not None else None
    return json.loads(path.read_text(encoding="utf-8")) if path is not None else None


def _cfd_follows_move(scenario: Scenario, slosh: dict[str, Any]) -> str:
    """``""`` when the slosh run's hopper followed the machine's move, else why not."""
    if slosh.get("loading") != "acceleration":
        return (
            f"the CFD run was loaded by {slosh.get('loading', 'an unknown loading')} (slosh.loading), "
            "not by the machine's move"
        )
    return (
        "the CFD run followed the move in a level hopper (slosh.loading = 'acceleration'), but the hopper tilts with "
        "its hanger: its loads belong to another frame"
    )


def cfd_load_table(scenario: Scenario, loads_csv: Path) -> list[list[float]]:
    """The CFD wall loads as a one-way table: ``loads.csv`` minus the loads of the
    concrete moving rigidly with the hopper (weight and ``-m a`` of the applied hopper
    acceleration), which the multibody hopper mass already carries."""
    from spreadsim.slosh.loading import trapezoid_acceleration
    from spreadsim.slosh.loads import read_loads

    table = read_loads(loads_csv)
    fd, _ = table.dynamic()
    if scenario.slosh.acceleration_table:
        acc = np.asarray(scenario.slosh.acceleration_table, dtype=float)
    else:
        from spreadsim.machine.shaping import drive_shaper

        d = scenario.drive.x
        acc = trapezoid_acceleration(
            d.distance, d.v_max, d.a_max, d.start_time, float(table.t[-1]), drive_shaper(scenario, "x"), d.j_max
        )
    mass = -table.static[1] / scenario.environment.gravity  # F_z at rest = -m g
    ax = np.interp(table.t, acc[:, 0], acc[:, 1], left=0.0, right=0.0)
    az = np.interp(table.t, acc[:, 0], acc[:, 2], left=0.0, right=0.0)
    fx = fd[:, 0] + mass * ax
    fz = fd[:, 1] + mass * az
    rows = [[float(t), float(x), 0.0, float(z)] for t, x, z in zip(table.t, fx, fz)]
    if rows and rows[0][0] > 0.0:
        rows.insert(0, [0.0, 0.0, 0.0, 0.0])
    return rows


def concrete_loads(scenario: Scenario, inputs: StageInputs | None) -> ConcreteLoads:
    """The one-way concrete loads of the paper's route for this scenario (see the module).

    CFD loads (artifact ``slosh.loads``) are used unless the slosh stage's summary
    (``slosh.summary``) shows that its run did not follow the machine's move; loads given
    without a summary (``--loads``) are taken as the user's word.
    """
    slosh = _slosh_summary(inputs)
    has_loads = inputs is not None and inputs.has("slosh.loads")
    reason = (
        "no CFD loads (the slosh stage did not run)"
        if not has_loads
        else ("" if slosh is None else _cfd_follows_move(scenario, slosh))
    )
    if has_loads and not reason:
        loads = inputs.get("slosh.loads")  # type: ignore[union-attr]
        assert loads is not None
        what = (
            f"{slosh.get('mesh_cells', '?')} cells, {slosh.get('t_end_s', '?')} s"
            if slosh
            else inputs.origin("slosh.loads")
        )  # type: ignore[union-attr]
        return ConcreteLoads(
            cfd_load_table(scenario, loads),
            "cfd",
            f"CFD wall loads ({loads.name}, {what}), the concrete's rigid motion removed; zero after the CFD record",
        )
    if scenario.excitation.hopper_force_table:
        return ConcreteLoads(
            [list(map(float, r)) for r in scenario.excitation.hopper_force_table],
            "table",
            "excitation.hopper_force_table",
        )
    return ConcreteLoads(None, "equivalent", f"{ONEWAY_PAPER} (CFD loads not used: {reason})")


#: what the one-way route's loads are when no CFD loads or table are given
ONEWAY_PAPER = (
    "equivalent spring-mass slosh model driven by the hopper motion of the run with rigid concrete (the paper's "
    "assumption: the concrete does not change the hopper's motion), in the frame of the hopper on its hanger, "
    "its loads applied without feedback"
)
#: ... and replayed on the two-way run's own motion (a check of the load transfer)
ONEWAY_REPLAY = (
    "the same slosh model's loads computed on the two-way run's own hopper motion and applied without feedback: "
    "must give the two-way sway back"
)


def equivalent_slosh(scenario: Scenario, inputs: StageInputs | None) -> tuple[Any, dict[str, Any]]:
    """The equivalent slosh model (None: the concrete moves with the hopper) and where it
    came from, by the one rule of :func:`spreadsim.slosh.selection.select_slosh_model`:
    the slosh stage's calibration (``slosh.slosh_model``) when it is of this hopper and
    concrete, else potential theory with a damping valid for this concrete; a file given
    on the command line (``--slosh-model``) that does not fit is an error."""
    from spreadsim.slosh.selection import select_slosh_model

    path = inputs.get("slosh.slosh_model") if inputs is not None else None
    explicit = bool(inputs is not None and inputs.origin("slosh.slosh_model") == "command line")
    model, info = select_slosh_model(scenario, path, explicit=explicit, axes="xy")
    if path is None:
        info["reason"] = "no calibrated slosh model (the slosh stage did not run)" + (
            f"; {info['reason']}" if info.get("reason") else ""
        )
    return model, info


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
        results, loads_info = _twoway_in_model(scenario, flex, inputs)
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
            loads = concrete_loads(scenario, inputs)
            table = loads.table
            loads_info = {"concrete_loads_source": loads.source, "concrete_loads": loads.description}
            if table is None:
                from spreadsim.machine.routes import oneway_on_motion

                say("multibody: run with rigid concrete for the hopper motion that drives the slosh model (one-way)")
                model, source = equivalent_slosh(scenario, inputs)
                rigid = simulate_multibody(scenario, flex, coupling="none")
                results, table = oneway_on_motion(scenario, flex, rigid.dataset, model)
                loads_info["slosh_model"] = source
                loads_info["concrete_loads"] = ONEWAY_PAPER + f"; slosh model: {_source_text(source)}"
            else:
                _check_load_table(table)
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


def _twoway_in_model(
    scenario: Scenario, flex: list[FlexibleBeam] | None, inputs: StageInputs | None
) -> tuple[Any, dict[str, Any]]:
    """The multibody model with the equivalent slosh model's modes as bodies on the hopper
    (exact two-way coupling, no co-simulation)."""
    model, source = equivalent_slosh(scenario, inputs)
    results = simulate_multibody(scenario, flex, slosh=model)
    results.summary.coupling = "twoway"
    results.dataset.attrs["coupling"] = "twoway"
    what = (
        f"the equivalent slosh model's {len(model.modes)} modes as bodies in the frame of the hopper on its hanger, "
        "coupled exactly"
        if model is not None
        else "no slosh modes: the concrete moves with the hopper"
    )
    info = {
        "concrete_loads_source": "equivalent",
        "slosh_model": source,
        "concrete_loads": f"{what}; slosh model: {_source_text(source)}",
    }
    return results, info


def _source_text(source: dict[str, Any]) -> str:
    return source["source"] + (f" ({source['reason']})" if source.get("reason") else "")


#: summary keys compared between the one-way and the two-way run [unit]
COMPARED = {
    "peak_theta_x_rad": "rad",
    "peak_hopper_sway_m": "m",
    "max_beam_deflection_m": "m",
    "max_stress_Pa": "Pa",
    "max_cart_wheel_force_N": "N",
    "min_wheel_force_N": "N",
}


def compare_couplings(oneway: Any, twoway: Any) -> dict[str, Any]:
    """One-way against two-way: each :data:`COMPARED` quantity of both runs and the
    relative difference (two-way as reference), and the largest sway-angle difference
    over the run relative to the two-way peak."""
    rows = {}
    for key, unit in COMPARED.items():
        a, b = getattr(oneway.summary, key), getattr(twoway.summary, key)
        if a is None or b is None:
            continue
        rows[key] = {
            "oneway": float(a),
            "twoway": float(b),
            "unit": unit,
            "difference_rel": float((a - b) / b) if b else None,
        }
    t1, t2 = oneway.dataset["t"].values, twoway.dataset["t"].values
    th1 = np.interp(t2, t1, oneway.dataset["theta_x"].values)
    th2 = twoway.dataset["theta_x"].values
    peak = float(np.abs(th2).max())
    return {
        "quantities": rows,
        "max_sway_difference_rel": float(np.abs(th1 - th2).max() / peak) if peak else None,
        "note": "one-way: the concrete loads of the paper's route applied to the hopper, the hopper's response not fed "
        "back; two-way: the calibrated slosh model's modes as bodies on the hopper",
    }


def _check_load_table(table: list[list[float]]) -> None:
    arr = np.asarray(table, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 4 or not np.all(np.isfinite(arr)):
        raise SpreadsimError("multibody: the concrete load table is not finite rows [t, F_x, F_y, F_z]")
    if np.any(np.diff(arr[:, 0]) <= 0.0):
        raise SpreadsimError("multibody: the concrete load table's times do not increase strictly")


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
    model, source = equivalent_slosh(scenario, inputs)
    t0 = time.perf_counter()
    one, _ = oneway_on_motion(scenario, flex, rigid.dataset, model)
    one.summary.wall_time_s = time.perf_counter() - t0
    model, _ = equivalent_slosh(scenario, inputs)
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


#: the coupling routes of :func:`route_table`: label and what each is
ROUTES = {
    "none": ("rigid concrete", "the concrete rides rigidly in the hopper particle (the paper's §2 assumption)"),
    "oneway": ("one-way (the paper's route)", ONEWAY_PAPER),
    "replay": ("one-way loads on the two-way motion", ONEWAY_REPLAY),
    "twoway": (
        "two-way (headline)",
        "the equivalent slosh model's modes as bodies in the hopper frame, coupled exactly",
    ),
    "twoway-cfd": ("two-way with the CFD", "co-simulation with interFoam in the hopper frame"),
}

#: tolerance of the one-way route against two-way: the largest sway-angle difference over
#: the run relative to the two-way peak below which the paper's one-way assumption holds
ONEWAY_TOLERANCE = 0.05
#: tolerance of the replayed one-way loads against two-way (the load transfer's check): the
#: co-simulation of the same model in the same frame agrees to 1 % (docs/multibody.md)
REPLAY_TOLERANCE = 0.02


def route_table(runs: dict[str, Any]) -> dict[str, Any]:
    """Each run's :data:`COMPARED` quantities and its largest sway-angle difference from
    the two-way run (relative to its peak), one row per route of :data:`ROUTES`."""
    two = runs["twoway"]
    t2, th2 = two.dataset["t"].values, two.dataset["theta_x"].values
    peak = float(np.abs(th2).max())
    rows = {}
    for key, run in runs.items():
        th = np.interp(t2, run.dataset["t"].values, run.dataset["theta_x"].values)
        rows[key] = {
            "label": ROUTES[key][0],
            "what": run.summary.concrete_loads if run.summary.concrete_loads is not None else ROUTES[key][1],
            **{q: getattr(run.summary, q) for q in COMPARED},
            "max_sway_difference_rel": float(np.abs(th - th2).max() / peak) if peak else None,
        }
    return {"rows": rows, "units": dict(COMPARED), "reference": "twoway"}


def route_checks(routes: dict[str, Any]) -> list[Check]:
    """Check records of the routes: the replayed one-way loads give the two-way sway back
    (within :data:`REPLAY_TOLERANCE`: the load transfer, a check that fails on a broken
    coupling); the paper's one-way route against two-way (valid for this machine within
    :data:`ONEWAY_TOLERANCE`, shown as not valid otherwise, with the hand model's criterion
    in the note)."""
    from spreadsim.verdicts import check

    rows = routes["rows"]
    records = []
    replay = rows.get("replay")
    if replay is not None and replay["max_sway_difference_rel"] is not None:
        records.append(
            check(
                "cross-check",
                "one-way loads replayed on the two-way motion vs two-way: largest sway-angle difference / two-way peak",
                replay["max_sway_difference_rel"],
                0.0,
                "the two-way run: the slosh model driven by the hopper's own motion exerts the two-way loads",
                "1",
                REPLAY_TOLERANCE,
                absolute=True,
                note="the same linear slosh model on the same motion must give the same loads; what is left is the "
                "load table's sampling and the frame taken at mid-sample",
            )
        )
    one = rows.get("oneway")
    if one is None or one["max_sway_difference_rel"] is None:
        return records
    diff = one["max_sway_difference_rel"]
    valid = diff <= ONEWAY_TOLERANCE
    crit = routes.get("oneway_validity", {})
    record = check(
        "cross-check",
        "paper's one-way route vs two-way: largest sway-angle difference / two-way peak"
        + ("" if valid else " -- one-way route not valid for this machine"),
        diff,
        0.0,
        "two-way run with the slosh modes in the hopper frame (docs/multibody.md)",
        "1",
        ONEWAY_TOLERANCE,
        absolute=True,
        note="the one-way loads cannot feel the concrete's feedback on the sway; within 5 % of the sway peak the "
        "paper's assumption holds"
        + (
            f"; hand model: the concrete shifts the pendulum by {100 * crit['frequency_shift_rel']:+.2f} % "
            f"({crit['pendulum_frequency_rigid_Hz']:.4f} -> {crit['pendulum_frequency_coupled_Hz']:.4f} Hz), "
            f"a phase drift of {crit['phase_drift_rad']:.2f} rad over {crit['duration_s']:.0f} s"
            if crit
            else ""
        ),
    )
    if not valid:
        record = dataclasses.replace(record, verdict="info")
    records.append(record)
    return records


#: tolerance of the rigid-concrete multibody run's sway (peak, period) against rigid5's on
#: the same move: the multibody trolley also drives its wheels' spin (2 x 59 kg of 2000 kg
#: in X) through a servo on the motor encoder and a gear mesh; measured +0.3 % (peak)
SWAY_TOLERANCE = 0.01
#: tolerance of its largest rail deflection against flex7's trolley deflection plus the
#: beam's own weight: the FE beam's shear and local rail compliance (+10.7 % on the paper's
#: beam, docs/multibody.md) are added to flex7's Euler-Bernoulli k(x); the rest is the
#: wheel positions about the trolley centroid and the dynamics
DEFLECTION_TOLERANCE = 0.05
#: the FE beam's compliance beyond Euler-Bernoulli k(x) (shear and local rail compliance,
#: the paper's 8 m beam: docs/multibody.md, "Validation")
FE_SHEAR_SOFTENING = 0.107


def _sway_period(t: np.ndarray, theta: np.ndarray, after: float) -> float | None:
    """Mean period [s] of ``theta`` between its upward zero crossings after ``after``."""
    keep = t > after
    tt, y = t[keep], theta[keep]
    k = np.where((y[:-1] < 0.0) & (y[1:] >= 0.0))[0]
    if len(k) < 2:
        return None
    crossings = tt[k] - y[k] * (tt[k + 1] - tt[k]) / (y[k + 1] - y[k])
    return float(np.diff(crossings).mean())


def cross_model_checks(scenario: Scenario, rigid: Any, inputs: StageInputs | None) -> list[Check]:
    """Check records of the rigid-concrete multibody run against the Lagrange models of the
    same move, from their results when the chain ran them (artifacts
    ``simulate_rigid5.summary``/``.timeseries``, ``simulate_flex7.summary``): sway peak and
    period against rigid5 (:data:`SWAY_TOLERANCE`); the largest rail deflection against
    flex7's trolley deflection with the FE beam's shear softening and the beam's own weight
    ``5 w r^4 / (384 EI)`` (:data:`DEFLECTION_TOLERANCE`)."""
    import xarray as xr

    from spreadsim.section import section_properties
    from spreadsim.verdicts import check

    records: list[Check] = []
    if inputs is None:
        return records
    ds = rigid.dataset
    r5 = inputs.get("simulate_rigid5.summary") if inputs.has("simulate_rigid5.summary") else None
    if r5 is not None:
        ref = json.loads(r5.read_text(encoding="utf-8"))
        records.append(
            check(
                "cross-check",
                "multibody with rigid concrete vs rigid5: peak sway angle θ_x",
                rigid.summary.peak_theta_x_rad,
                ref.get("peak_theta_x_rad"),
                "rigid5 on the same move (simulate_rigid5)",
                "rad",
                SWAY_TOLERANCE,
                note="the multibody trolley also drives its wheels' spin through its servo and gear mesh",
            )
        )
        ts = inputs.get("simulate_rigid5.timeseries") if inputs.has("simulate_rigid5.timeseries") else None
        move_end = float(ref.get("move_end_s") or 0.0)
        if ts is not None:
            with xr.open_dataset(ts, engine="h5netcdf") as r5ds:
                period_ref = _sway_period(r5ds["t"].values, r5ds["theta_x"].values, move_end)
            records.append(
                check(
                    "cross-check",
                    "multibody with rigid concrete vs rigid5: sway period after the move",
                    _sway_period(ds["t"].values, ds["theta_x"].values, move_end),
                    period_ref,
                    "rigid5 on the same move (simulate_rigid5), upward zero crossings",
                    "s",
                    SWAY_TOLERANCE,
                    note="the multibody trolley also drives its wheels' spin through its servo and gear mesh",
                )
            )
    f7 = inputs.get("simulate_flex7.summary") if inputs.has("simulate_flex7.summary") else None
    if f7 is not None and rigid.summary.max_beam_deflection_m:
        ref = json.loads(f7.read_text(encoding="utf-8"))
        beams = scenario.machine.beams
        props = section_properties(beams.section)
        w = beams.material.rho * props.area * scenario.environment.gravity
        own_weight = 5.0 * w * beams.span**4 / (384.0 * beams.material.E * props.I_yy)
        z = abs(float(ref.get("min_z_m") or 0.0))
        records.append(
            check(
                "cross-check",
                "multibody flexible beams vs flex7: largest rail deflection",
                rigid.summary.max_beam_deflection_m,
                z * (1.0 + FE_SHEAR_SOFTENING) + own_weight,
                "flex7's largest trolley deflection (simulate_flex7) x 1.107 (the FE beam's shear and local rail "
                "compliance) + the beam's own weight 5 w r^4 / (384 EI)",
                "m",
                DEFLECTION_TOLERANCE,
                note="the rest is where the wheels stand about the trolley centroid and the beams' dynamics",
            )
        )
    return records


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
