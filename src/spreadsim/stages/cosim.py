"""Co-simulations of a scenario: the multibody model coupled two-way with the equivalent
slosh model (:func:`cosimulate_paper`) or with the CFD itself (:func:`cosimulate_cfd`)
through the master of :mod:`spreadsim.cosim.master`, the one-way loads of the
equivalent model on a known hopper motion (:func:`rom_force_table`,
:func:`oneway_on_motion`), and the comparison of the routes (:func:`oneway_vs_twoway`).
Every route puts the concrete in the frame of the hopper on its hanger."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from spreadsim.cosim.master import MULTIBODY_STEPS_PER_MACRO_STEP, CouplingLog, SloshSlot, cosimulate
from spreadsim.scenario import Scenario, ScenarioError, with_values
from spreadsim.slosh.cosim import SloshSubsystem
from spreadsim.slosh.equivalent import EquivalentSloshModel

from .slosh_case import case_from_scenario

__all__ = [
    "cosimulate_paper",
    "cosimulate_cfd",
    "cfd_subsystem",
    "rom_force_table",
    "oneway_on_motion",
    "oneway_vs_twoway",
]


def cfd_subsystem(scenario: Scenario, workdir: str | Path, fast: bool = False) -> SloshSubsystem:
    """The CFD subsystem of a scenario's hopper, concrete and mesh, starting at rest
    (2D section; the Y direction is the equivalent model's)."""
    if scenario.slosh.dimension == "3d":
        raise ScenarioError("slosh.dimension", "the co-simulation subsystem runs the 2D section; set it to '2d'")
    case = case_from_scenario(scenario, fast=fast).with_(acceleration=(), rotation=(), initial_velocity=0.0, n_procs=1)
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
    sub = MultibodySubsystem(scenario, flex)
    sub.init()
    sub.accumulate = True
    concrete_mass = getattr(slosh, "mass", None)
    if concrete_mass is None:
        from spreadsim.hopper import concrete_mass as hopper_concrete_mass

        concrete_mass = hopper_concrete_mass(scenario)
    log = cosimulate(
        sub, slosh, scenario.simulation.t_end, macro_step=macro_step, tolerance=mb.coupling_tolerance,
        max_iterations=mb.coupling_max_iterations, concrete_mass=float(concrete_mass), gravity=scenario.environment.gravity,
        tilt=True,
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
    (:class:`~spreadsim.slosh.cosim.SloshSubsystem`, interFoam restarted every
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


def rom_force_table(scenario: Scenario, dataset: xr.Dataset, slosh: Any = None) -> list[list[float]]:
    """One-way loads: the equivalent slosh model driven by a run's hopper motion, in the
    frame of the hopper on its hanger.

    ``dataset`` is the run whose hopper motion the concrete follows (the two-way run's:
    the actual motion); the model sees the effective gravity ``g0 - R^T (g0 - a)`` in the
    hopper axes ``R`` of the run's sway angles (:func:`~spreadsim.cosim.master.hopper_frame`),
    as in the two-way co-simulation. ``slosh``: the model (default from ``slosh.rom_*``).
    Returns ``[[t, F_x, F_y, F_z], ...]`` (world axes) of the concrete's load beyond its
    rigid motion with the hopper, the format of ``excitation.hopper_force_table``.
    """
    from spreadsim.cosim.master import hopper_frame

    slosh = slosh if slosh is not None else EquivalentSloshModel.from_scenario(scenario)
    g0 = np.array([0.0, 0.0, -scenario.environment.gravity])
    t = dataset["t"].values
    acc = np.stack([dataset[f"hopper_{c}_ddot"].values for c in "xyz"], axis=1)
    sway = np.stack([dataset["theta_x"].values, dataset["theta_y"].values], axis=1)
    frames = [hopper_frame(*angles) for angles in sway]

    def in_frame(k: int, a: np.ndarray) -> np.ndarray:
        return g0 - frames[k].T @ (g0 - a)

    slosh.init(float(t[0]), in_frame(0, acc[0]), float(t[1] - t[0]))
    rows = [[float(t[0]), 0.0, 0.0, 0.0]]
    for k in range(1, len(t)):
        a_mid = 0.5 * (acc[k - 1] + acc[k])
        R = hopper_frame(*(0.5 * (sway[k - 1] + sway[k])))
        a_frame = g0 - R.T @ (g0 - a_mid)
        slosh.step(float(t[k]), a_frame)
        extra = R @ (np.asarray(slosh.outputs()["force_mean"]) + slosh.mass * (a_frame - g0))
        rows.append([float(0.5 * (t[k - 1] + t[k]))] + [float(v) for v in extra])
    return rows


def oneway_on_motion(scenario: Scenario, flex: Any, motion: xr.Dataset, slosh: Any) -> tuple[Any, list[list[float]]]:
    """The paper's one-way route on a known hopper motion: the load history of the
    equivalent slosh model ``slosh`` driven by the hopper motion of ``motion`` (in the
    hopper frame, :func:`rom_force_table`), applied to the multibody model with rigid
    concrete, the hopper's response not fed back. With ``motion`` the two-way run, these
    are the loads the concrete exerts while the hopper moves as it actually does; the
    one-way run equals the two-way run where the concrete's feedback on the sway is
    negligible. Returns the one-way run's results and the load table."""
    from spreadsim.multibody.simulate import simulate_multibody, table_force

    table = rom_force_table(scenario, motion, slosh=slosh)
    return simulate_multibody(scenario, flex, coupling="oneway", hopper_force=table_force(table)), table


def oneway_vs_twoway(scenario: Scenario, flex: Any = None) -> dict[str, float]:
    """Sway of the paper's one-way route (slosh loads of the equivalent model on the
    two-way run's hopper motion) against the two-way run with the same model's modes as
    bodies in the hopper frame, and against rigid concrete.

    Returns peak sway angles [rad] and the largest sway differences [rad] relative to the
    two-way peak.
    """
    from spreadsim.multibody.simulate import simulate_multibody

    two = simulate_multibody(scenario, flex, slosh=EquivalentSloshModel.from_scenario(scenario)).dataset
    one, _ = oneway_on_motion(scenario, flex, two, EquivalentSloshModel.from_scenario(scenario))
    rigid = simulate_multibody(scenario, flex).dataset
    th2 = two["theta_x"].values
    th1 = np.interp(two["t"].values, one.dataset["t"].values, one.dataset["theta_x"].values)
    th0 = np.interp(two["t"].values, rigid["t"].values, rigid["theta_x"].values)
    peak2 = float(np.abs(th2).max())
    return {
        "peak_theta_rigid_rad": float(np.abs(th0).max()),
        "peak_theta_oneway_rad": float(np.abs(th1).max()),
        "peak_theta_twoway_rad": peak2,
        "max_difference_oneway_twoway_rel": float(np.abs(th1 - th2).max() / peak2),
        "max_difference_rigid_twoway_rel": float(np.abs(th0 - th2).max() / peak2),
    }
