"""The routes of the concrete's loads onto the multibody model of a scenario: co-simulations
of the multibody model coupled two-way with the equivalent slosh model
(:func:`cosimulate_paper`) or with the CFD itself (:func:`cosimulate_cfd`) through the
master of :mod:`spreadsim.cosim.master`, the one-way loads of the equivalent model on a
known hopper motion (:func:`rom_force_table`, :func:`oneway_on_motion`), whether the
one-way assumption holds (:func:`oneway_validity`) and the comparison of the routes
(:func:`oneway_vs_twoway`); the two-way run with the slosh modes as bodies
(:func:`twoway_in_model`), the table of the routes of a run (:func:`route_table`) and its
checks (:func:`route_checks`). Every route puts the concrete in the frame of the hopper on its
hanger; the multibody model drives the scenario's shaped moves (:mod:`spreadsim.machine.shaping`)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from spreadsim.cosim.master import MULTIBODY_STEPS_PER_MACRO_STEP, CouplingLog, SloshSlot, cosimulate
from spreadsim.scenario import Scenario, ScenarioError, with_values
from spreadsim.slosh.equivalent import EquivalentSloshModel
from spreadsim.slosh.subsystem import SloshSubsystem
from spreadsim.verdicts import Check

from .concrete_loads import ONEWAY_PAPER, ONEWAY_REPLAY, source_text
from .models import simulate_multibody
from .shaping import drive_shapers
from .slosh_case import slosh_case

__all__ = [
    "cosimulate_paper",
    "cosimulate_cfd",
    "cfd_subsystem",
    "rom_force_table",
    "oneway_on_motion",
    "oneway_validity",
    "oneway_vs_twoway",
    "twoway_in_model",
    "COMPARED",
    "compare_couplings",
    "ROUTES",
    "ONEWAY_TOLERANCE",
    "REPLAY_TOLERANCE",
    "route_table",
    "route_checks",
]


def cfd_subsystem(scenario: Scenario, workdir: str | Path, fast: bool = False) -> SloshSubsystem:
    """The CFD subsystem of a scenario's hopper, concrete and mesh, starting at rest
    (2D section; the Y direction is the equivalent model's)."""
    if scenario.slosh.dimension == "3d":
        raise ScenarioError("slosh.dimension", "the co-simulation subsystem runs the 2D section; set it to '2d'")
    case = slosh_case(scenario, fast=fast).with_(acceleration=(), rotation=(), initial_velocity=0.0, n_procs=1)
    y = EquivalentSloshModel.from_scenario(scenario, axes="y")
    xr_, zr = case.reference_point
    y.reference_point = (xr_, 0.5 * scenario.machine.hopper.geometry.depth, zr)
    return SloshSubsystem(case, workdir, depth=scenario.machine.hopper.geometry.depth, y_model=y)


def _twoway(
    scenario: Scenario, flex: Any, slosh: SloshSlot, macro_step: float | None = None
) -> tuple[Any, CouplingLog]:
    """Two-way co-simulation of the multibody model with ``slosh`` (the equivalent model
    or the CFD subsystem), with the scenario's ``multibody.coupling_*`` settings; returns
    the multibody subsystem (its final state) and the coupling log."""
    from spreadsim.multibody.subsystem import MultibodySubsystem

    mb = scenario.multibody
    macro_step = macro_step or mb.coupling_dt
    step = min(mb.time_step, macro_step / MULTIBODY_STEPS_PER_MACRO_STEP)
    if step < mb.time_step:
        scenario = with_values(scenario, {"multibody.time_step": step})
    sub = MultibodySubsystem(scenario, flex, shapers=drive_shapers(scenario))
    sub.init()
    sub.accumulate = True
    concrete_mass = getattr(slosh, "mass", None)
    if concrete_mass is None:
        from spreadsim.hopper import concrete_mass as hopper_concrete_mass

        concrete_mass = hopper_concrete_mass(scenario)
    log = cosimulate(
        sub, slosh, scenario.simulation.t_end, macro_step=macro_step, tolerance=mb.coupling_tolerance,
        max_iterations=mb.coupling_max_iterations, concrete_mass=float(concrete_mass), gravity=scenario.environment.gravity,
        tilt=True, hanger_length=scenario.machine.hopper.length,
    )  # fmt: skip
    return sub, log


def _twoway_results(scenario: Scenario, sub: Any, log: CouplingLog, model: str, macro_step: float) -> Any:
    from spreadsim.multibody.results import MultibodyResults, summarize
    from spreadsim.results import provenance

    mb = scenario.multibody
    series = sub.collect()
    record = log.to_xarray().rename({"t": "t_macro"})
    ds = xr.merge([series, record], combine_attrs="override")
    theta = np.abs(record["sway_angle"].values).max() if record.sizes["t_macro"] else 0.0
    wall = log.wall_multibody + log.wall_slosh
    summary = summarize(sub, series, "twoway")
    summary.update({
        "model": model,
        "macro_step_s": macro_step,
        "coupling_tolerance": mb.coupling_tolerance,
        "max_coupling_error": float(record["coupling_error"].max()),
        "mean_iterations": float(record["coupling_iterations"].mean()),
        "peak_slosh_force_x_N": float(np.abs(record["slosh_force"].sel(axis="x")).max()),
        "timing_s": {"multibody": log.wall_multibody, "slosh": log.wall_slosh},
        "real_time_factor": float(record["t_macro"].values[-1]) / max(wall, 1e-12),
        "real_time_factor_note": "simulated time / wall time of both subsystems, repeated macro-steps included",
        "peak_theta_rad": float(theta),
        "provenance": provenance(scenario, model="multibody-cosim"),
    })  # fmt: skip
    return MultibodyResults(ds, summary)


def cosimulate_paper(scenario: Scenario, flex: Any, slosh: Any = None) -> Any:
    """Two-way coupling of the scenario's multibody model with the equivalent mechanical
    slosh model ``slosh`` (default: from ``slosh.rom_*``); returns
    :class:`~spreadsim.multibody.results.MultibodyResults` with the multibody model's
    full sensor series (as a monolithic run) plus the co-simulation record per
    macro-step (dimension ``t_macro``), and a summary with the coupling error."""
    slosh = slosh if slosh is not None else EquivalentSloshModel.from_scenario(scenario)
    sub, log = _twoway(scenario, flex, slosh)
    return _twoway_results(
        scenario,
        sub,
        log,
        "multibody (exudyn) + equivalent slosh model, two-way Gauss-Seidel",
        scenario.multibody.coupling_dt,
    )


def cosimulate_cfd(scenario: Scenario, flex: Any, workdir: Any = None, fast: bool = False) -> Any:
    """Two-way coupling of the multibody model with the CFD itself
    (:class:`~spreadsim.slosh.subsystem.SloshSubsystem`, interFoam restarted every
    macro-step; for short runs). The macro-step is ``multibody.coupling_dt`` but at
    least 0.02 s (each restart costs about the solver's start-up)."""
    import contextlib
    import tempfile

    dt = max(scenario.multibody.coupling_dt, 0.02)
    with (
        tempfile.TemporaryDirectory(prefix="spreadsim-cosim-cfd-")
        if workdir is None
        else contextlib.nullcontext(workdir) as root
    ):
        slosh = cfd_subsystem(scenario, Path(root) / "case", fast=fast)
        sub, log = _twoway(scenario, flex, slosh, macro_step=dt)
    return _twoway_results(scenario, sub, log, "multibody (exudyn) + interFoam CFD, two-way Gauss-Seidel", dt)


def rom_force_table(
    scenario: Scenario, dataset: xr.Dataset, slosh: Any = None
) -> tuple[list[list[float]], list[list[float]]]:
    """One-way loads: the equivalent slosh model driven by a run's hopper motion, in the
    frame of the hopper on its hanger.

    ``dataset`` is the run whose hopper motion the concrete follows (the two-way run's:
    the actual motion); the model sees the effective gravity ``g0 - R^T (g0 - a)`` in the
    hopper axes ``R`` of the run's sway angles (:func:`~spreadsim.cosim.master.hopper_frame`)
    and the hopper's angular acceleration (the sway angles' second derivative), as in the
    two-way co-simulation. ``slosh``: the model (default from ``slosh.rom_*``).

    Returns
    -------
    hopper, suspension
        Rows ``[[t, F_x, F_y, F_z], ...]`` [s, N] (world axes): the concrete's load beyond its
        rigid motion with the hopper on the hopper centroid (the format of
        ``excitation.hopper_force_table``), and on the suspension point the other end of
        the couple that carries the sloshing masses' moment about the centroid through the
        hanger.
    """
    from spreadsim.cosim.master import hanger_couple, hopper_frame

    slosh = slosh if slosh is not None else EquivalentSloshModel.from_scenario(scenario)
    g0 = np.array([0.0, 0.0, -scenario.environment.gravity])
    length = scenario.machine.hopper.length
    t = dataset["t"].values
    acc = np.stack([dataset[f"hopper_{c}_ddot"].values for c in "xyz"], axis=1)
    sway = np.stack([dataset["theta_x"].values, dataset["theta_y"].values], axis=1)
    sway_acc = np.gradient(np.gradient(sway, t, axis=0), t, axis=0)
    slosh.init(float(t[0]), g0 - hopper_frame(*sway[0]).T @ (g0 - acc[0]), float(t[1] - t[0]))
    rows, rows_s = [[float(t[0]), 0.0, 0.0, 0.0]], [[float(t[0]), 0.0, 0.0, 0.0]]
    for k in range(1, len(t)):
        a_mid = 0.5 * (acc[k - 1] + acc[k])
        R = hopper_frame(*(0.5 * (sway[k - 1] + sway[k])))
        aa = 0.5 * (sway_acc[k - 1] + sway_acc[k])
        a_frame = g0 - R.T @ (g0 - a_mid)
        slosh.step(float(t[k]), a_frame, np.array([aa[1], -aa[0], 0.0]))
        out = slosh.outputs()
        extra = R @ (np.asarray(out["force_mean"]) + slosh.mass * (a_frame - g0))
        at_suspension = hanger_couple(R, out["sloshing_moment_mean"], length)
        t_mid = float(0.5 * (t[k - 1] + t[k]))
        rows.append([t_mid] + [float(v) for v in extra - at_suspension])
        rows_s.append([t_mid] + [float(v) for v in at_suspension])
    return rows, rows_s


def oneway_on_motion(scenario: Scenario, flex: Any, motion: xr.Dataset, slosh: Any) -> tuple[Any, list[list[float]]]:
    """The paper's one-way route on a known hopper motion: the load history of the
    equivalent slosh model ``slosh`` driven by the hopper motion of ``motion`` (in the
    hopper frame, :func:`rom_force_table`), applied to the multibody model with rigid
    concrete, the hopper's response not fed back. With ``motion`` the two-way run, these
    are the loads the concrete exerts while the hopper moves as it actually does; the
    one-way run equals the two-way run where the concrete's feedback on the sway is
    negligible. ``slosh`` None (the concrete moves with the hopper): no loads. Returns the
    one-way run's results and the load table."""
    from spreadsim.multibody.simulate import table_force

    if slosh is None:  # the concrete moves with the hopper: no loads beyond its rigid motion
        t = [float(motion["t"].values[0]), float(motion["t"].values[-1])]
        table = at_suspension = [[tt, 0.0, 0.0, 0.0] for tt in t]
    else:
        table, at_suspension = rom_force_table(scenario, motion, slosh=slosh)
    run = simulate_multibody(
        scenario, flex, coupling="oneway", hopper_force=table_force(table), suspension_force=table_force(at_suspension)
    )
    return run, table


def oneway_validity(scenario: Scenario, slosh: Any, duration: float, tolerance: float) -> dict[str, Any]:
    """Whether the paper's one-way assumption (the hopper moves as with rigid concrete) holds
    for this machine, from the hand model of the hopper in its own frame
    (:func:`spreadsim.slosh.pendulum.hopper_pendulum`).

    Held suspension point, pendulum of mass ``m`` and length ``L``, the concrete's own
    rotational inertia ``I`` (:meth:`~spreadsim.slosh.equivalent.EquivalentSloshModel.pitch_inertia`),
    the X slosh modes (masses ``m_n``, frequencies ``w_n``, mass points ``c_n`` above the
    centroid) along the tilted floor: ``M = [[m L² + I, m_n (L - c_n)], [m_n (L - c_n), m_n]]``,
    ``K = [[m g L, m_n g], [m_n g, m_n w_n²]]`` (docs/multibody.md). The concrete's
    feedback moves the pendulum's frequency from ``f_p = sqrt(g/L)/2π`` to the coupled
    ``f_c``; a one-way run keeps ``f_p``, so over ``duration`` its sway drifts in phase by
    ``δφ = 2π |f_c - f_p| duration`` and differs from the coupled sway by up to
    ``2 sin(δφ/2)`` of its amplitude. To first order in the mass ratio ``μ_n = m_n/m``,
    ``(f_c - f_p)/f_p ≈ -I/(2 m L²) - Σ_n (μ_n/2) (c_n/L)² w_p²/(w_n² - w_p²)``: a heavy
    concrete (large ``μ_n``, ``I``), modes close to the sway (small ``w_n² - w_p²``) and
    mass points far from the centroid (large ``c_n/L``) break the assumption. Valid when ``2 sin(δφ/2) <= tolerance``.
    """
    from spreadsim.slosh.pendulum import hopper_pendulum

    hand = hopper_pendulum(
        scenario.machine.hopper.mass, scenario.machine.hopper.length, scenario.environment.gravity, slosh, "x"
    )
    f_p, f_c, first_order = hand.rigid_hz, hand.coupled_hz, hand.first_order_shift_rel
    drift = 2 * math.pi * abs(f_c - f_p) * duration
    difference = 2 * abs(math.sin(0.5 * min(drift, math.pi)))
    return {
        "pendulum_frequency_rigid_Hz": f_p,
        "pendulum_frequency_coupled_Hz": f_c,
        "frequency_shift_rel": (f_c - f_p) / f_p,
        "frequency_shift_first_order_rel": first_order,
        "phase_drift_rad": drift,
        "predicted_sway_difference_rel": difference,
        "duration_s": duration,
        "tolerance": tolerance,
        "valid": difference <= tolerance,
    }


def oneway_vs_twoway(scenario: Scenario, flex: Any = None) -> dict[str, float]:
    """Sway of the paper's one-way route (slosh loads of the equivalent model on the hopper
    motion of the run with rigid concrete) against the two-way run with the same model's
    modes as bodies in the hopper frame, against rigid concrete, and the one-way loads
    replayed on the two-way run's own motion (which must give the two-way sway back: a
    check of the load transfer, the couple through the hanger included).

    Returns peak sway angles [rad] and the largest sway differences [rad] relative to the
    two-way peak.
    """
    two = simulate_multibody(scenario, flex, slosh=EquivalentSloshModel.from_scenario(scenario)).dataset
    rigid = simulate_multibody(scenario, flex).dataset
    one, _ = oneway_on_motion(scenario, flex, rigid, EquivalentSloshModel.from_scenario(scenario))
    replay, _ = oneway_on_motion(scenario, flex, two, EquivalentSloshModel.from_scenario(scenario))
    th2 = two["theta_x"].values

    def on_two(ds: xr.Dataset) -> np.ndarray:
        return np.interp(two["t"].values, ds["t"].values, ds["theta_x"].values)

    th1, th0, th_r = on_two(one.dataset), on_two(rigid), on_two(replay.dataset)
    peak2 = float(np.abs(th2).max())
    return {
        "peak_theta_rigid_rad": float(np.abs(th0).max()),
        "peak_theta_oneway_rad": float(np.abs(th1).max()),
        "peak_theta_twoway_rad": peak2,
        "max_difference_oneway_twoway_rel": float(np.abs(th1 - th2).max() / peak2),
        "max_difference_rigid_twoway_rel": float(np.abs(th0 - th2).max() / peak2),
        "max_difference_replay_twoway_rel": float(np.abs(th_r - th2).max() / peak2),
    }


def twoway_in_model(scenario: Scenario, flex: Any, model: Any, source: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
    """The multibody model with the equivalent slosh model ``model`` (None: the concrete
    moves with the hopper; ``source``: where it came from,
    :func:`~spreadsim.machine.concrete_loads.equivalent_slosh`) as bodies on the hopper
    (exact two-way coupling, no co-simulation), and the summary's concrete-load keys."""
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
        "concrete_loads": f"{what}; slosh model: {source_text(source)}",
    }
    return results, info


# --------------------------------------------------------------------------- the routes compared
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
