"""Co-simulation master: the multibody model and a slosh model in Gauss-Seidel macro-steps.

Per macro-step ``[t_n, t_n + H]``:

1. the slosh subsystem steps with the hopper acceleration predicted for the step (the
   mean acceleration of the previous step; hopper axes, the hopper's tilt on the hanger
   included as ``g0 - R^T (g0 - a)``);
2. its step-mean concrete load, minus the load of the concrete moving rigidly with the
   hopper (already the hopper particle's inertia and weight in the multibody model),
   is rotated to world axes and held on the hopper centroid while the multibody model
   steps;
3. the coupling error is the change of the exchanged acceleration,
   ``|a_new - a_used| / max(|a_new|, a_scale)``; explicit Gauss-Seidel accepts the step
   as it is; when the error exceeds ``multibody.coupling_tolerance`` both subsystems are
   rolled back and the step is repeated with the acceleration relaxed towards ``a_new``
   (Aitken's dynamic relaxation, first factor 0.5: the concrete's added mass makes plain
   Gauss-Seidel converge slowly), at most ``multibody.coupling_max_iterations`` passes.

Any slosh object with ``init / step / outputs / rollback`` fits the slot: the
equivalent mechanical model :class:`~spreadsim.slosh.equivalent.EquivalentSloshModel`
or the CFD :class:`~spreadsim.slosh.cosim.SloshSubsystem`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import xarray as xr

from ..scenario import Scenario

__all__ = ["SloshSlot", "CouplingLog", "cosimulate", "cosimulate_paper", "cosimulate_cfd", "hopper_frame", "rom_force_table", "oneway_vs_twoway"]


class SloshSlot(Protocol):
    """What the master needs of a slosh subsystem."""

    def init(self, t0: float = 0.0, acceleration: Any = (0.0, 0.0, 0.0), macro_step: float = 0.05) -> None: ...
    def step(self, t_next: float, acceleration: Any) -> None: ...
    def outputs(self) -> dict[str, Any]: ...
    def rollback(self) -> None: ...


@dataclass
class CouplingLog:
    """Per macro-step record of the co-simulation."""

    t: list[float] = field(default_factory=list)
    error: list[float] = field(default_factory=list)
    iterations: list[int] = field(default_factory=list)
    force: list[np.ndarray] = field(default_factory=list)
    acceleration: list[np.ndarray] = field(default_factory=list)
    hopper_position: list[np.ndarray] = field(default_factory=list)
    hopper_velocity: list[np.ndarray] = field(default_factory=list)
    sway: list[np.ndarray] = field(default_factory=list)
    beam_q: list[list[np.ndarray]] = field(default_factory=list)
    wall_slosh: float = 0.0
    wall_multibody: float = 0.0

    def to_xarray(self) -> xr.Dataset:
        t = np.asarray(self.t)
        ds = xr.Dataset(
            {
                "coupling_error": (("t",), np.asarray(self.error), {"units": "1", "long_name": "relative coupling error of the macro-step"}),
                "coupling_iterations": (("t",), np.asarray(self.iterations), {"units": "1", "long_name": "coupling iterations of the macro-step"}),
                "slosh_force": (("t", "axis"), np.asarray(self.force), {"units": "N", "long_name": "concrete load on the hopper"}),
                "hopper_acceleration_mean": (("t", "axis"), np.asarray(self.acceleration),
                                             {"units": "m/s^2", "long_name": "mean hopper acceleration over the macro-step"}),
                "hopper_position": (("t", "axis"), np.asarray(self.hopper_position), {"units": "m", "long_name": "hopper centroid position"}),
                "hopper_velocity": (("t", "axis"), np.asarray(self.hopper_velocity), {"units": "m/s", "long_name": "hopper centroid velocity"}),
                "sway_angle": (("t", "angle"), np.asarray(self.sway).reshape(-1, 2), {"units": "rad", "long_name": "hopper sway angle"}),
            },
            coords={"t": t, "axis": ["x", "y", "z"], "angle": ["theta_x", "theta_y"]},
        )
        ds["t"].attrs.update(units="s", long_name="end of macro-step")
        ds["axis"].attrs.update(units="1", long_name="direction")
        ds["angle"].attrs.update(units="1", long_name="sway angle component")
        return ds


def hopper_frame(theta_x: float, theta_y: float) -> np.ndarray:
    """Rotation hopper axes -> world of a hopper hanging at sway angles ``theta_x`` (about Y)
    and ``theta_y`` (about -X) [rad]."""
    cx, sx = math.cos(theta_x), math.sin(theta_x)
    cy, sy = math.cos(theta_y), math.sin(theta_y)
    ry = np.array([[cx, 0.0, sx], [0.0, 1.0, 0.0], [-sx, 0.0, cx]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cy, -sy], [0.0, sy, cy]])
    return ry @ rx.T


def _sway(sub: Any) -> tuple[float, float]:
    import exudyn as exu

    mbs = sub.model.mbs
    s = np.array(mbs.GetMarkerOutput(sub.model.suspension_marker, exu.OutputVariableType.Position))
    p = np.array(mbs.GetNodeOutput(sub.model.hopper_node, exu.OutputVariableType.Position))
    d = p - s
    return math.atan2(d[0], -d[2]), math.asin(max(-1.0, min(1.0, d[1] / max(np.linalg.norm(d), 1e-12))))


@dataclass(frozen=True)
class _CouplingSettings:
    """How :func:`cosimulate` couples the two subsystems (its keyword arguments)."""

    tolerance: float
    max_iterations: int
    concrete_mass: float  # [kg], already in the hopper particle
    g0: np.ndarray  # gravity vector [m/s²]
    iterate: bool
    acceleration_scale: float  # floor of the error's denominator [m/s²]
    tilt: bool


def _coupled_pass(multibody: Any, slosh: SloshSlot, t_next: float, h: float, a_used: np.ndarray, R: np.ndarray, v0: np.ndarray,
                  cfg: _CouplingSettings, log: CouplingLog) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """One Gauss-Seidel pass of a macro-step: the slosh model under the mean hopper
    acceleration ``a_used`` (in the hopper frame ``R``), its load (less the concrete's
    rigid-body load) on the multibody model, the multibody step. Returns the load, the mean
    hopper acceleration of the step and the multibody outputs."""
    a_frame = cfg.g0 - R.T @ (cfg.g0 - a_used)
    start = time.perf_counter()
    slosh.step(t_next, a_frame)
    out = slosh.outputs()
    log.wall_slosh += time.perf_counter() - start
    extra = np.asarray(out["force_mean"], dtype=float) + cfg.concrete_mass * (a_frame - cfg.g0)
    force = R @ extra
    multibody.set_input(force)
    multibody.step(h)
    o = multibody.outputs()
    return force, (np.array(o["hopper_velocity"]) - v0) / h, o


def _aitken_factor(omega: float, r: np.ndarray, r_prev: np.ndarray | None) -> float:
    """Aitken's dynamic relaxation factor of the exchanged acceleration from the last two
    residuals ``r``, ``r_prev`` (``omega`` kept when there is no previous residual)."""
    if r_prev is None:
        return omega
    dr = r - r_prev
    if dr @ dr > 0.0:
        return float(np.clip(-omega * (r_prev @ dr) / (dr @ dr), 0.05, 1.5))
    return omega


def _macro_step(multibody: Any, slosh: SloshSlot, h: float, a_used: np.ndarray, cfg: _CouplingSettings, log: CouplingLog) -> np.ndarray:
    """One macro-step of length ``h`` from the first guess ``a_used``, repeated (both
    subsystems rolled back, Aitken-relaxed) until the coupling error is within tolerance;
    recorded in ``log``. Returns the step's mean hopper acceleration."""
    t0 = multibody.t
    saved = multibody.checkpoint()
    v0 = np.array(multibody.outputs()["hopper_velocity"], dtype=float)
    R = hopper_frame(*_sway(multibody)) if cfg.tilt else np.eye(3)
    iterations = 0
    omega, r_prev = 0.5, None
    while True:
        iterations += 1
        force, a_new, o = _coupled_pass(multibody, slosh, t0 + h, h, a_used, R, v0, cfg, log)
        error = float(np.linalg.norm(a_new - a_used) / max(np.linalg.norm(a_new), cfg.acceleration_scale))
        if not cfg.iterate or error <= cfg.tolerance or iterations >= cfg.max_iterations:
            break
        slosh.rollback()
        multibody.restore(saved)
        r = a_new - a_used
        omega = _aitken_factor(omega, r, r_prev)
        r_prev = r
        a_used = a_used + omega * r
    log.t.append(multibody.t)
    log.error.append(error)
    log.iterations.append(iterations)
    log.force.append(force)
    log.acceleration.append(a_new)
    log.hopper_position.append(np.array(o["hopper_position"]))
    log.hopper_velocity.append(np.array(o["hopper_velocity"]))
    log.sway.append(np.array(_sway(multibody)))
    if "beam_q" in o:
        log.beam_q.append(o["beam_q"])
    return a_new


def cosimulate(
    multibody: Any,
    slosh: SloshSlot,
    t_end: float,
    *,
    macro_step: float,
    tolerance: float,
    max_iterations: int,
    concrete_mass: float,
    gravity: float,
    iterate: bool = True,
    acceleration_scale: float = 0.1,
    tilt: bool = False,
    predict: bool = True,
) -> CouplingLog:
    """Run two-way co-simulation of an initialized multibody subsystem and a slosh subsystem.

    Parameters
    ----------
    multibody
        :class:`~spreadsim.multibody.simulate.MultibodySubsystem` after ``init()``.
    slosh
        Slosh subsystem (not yet initialized).
    t_end, macro_step
        End time and macro step [s].
    tolerance, max_iterations
        Coupling-error tolerance and Gauss-Seidel passes per step at most.
    concrete_mass
        Concrete mass already in the hopper particle [kg] (its rigid-body load is removed
        from the slosh load).
    gravity
        [m/s²].
    iterate
        False: explicit Gauss-Seidel only (one pass, the error is reported).
    acceleration_scale
        Floor of the error's denominator [m/s²].
    tilt
        The hopper tilts with its hanger (one pivot); False (default): it stays level
        (parallel hangers), so its axes are the world axes.
    predict
        Start each macro-step from the linear extrapolation of the last two steps' mean
        hopper acceleration (fewer passes); False: from the last step's.
    """
    cfg = _CouplingSettings(tolerance, max_iterations, concrete_mass, np.array([0.0, 0.0, -gravity]), iterate, acceleration_scale, tilt)
    log = CouplingLog()
    a_used = np.array(multibody.outputs()["hopper_acceleration"], dtype=float)
    slosh.init(multibody.t, a_used, macro_step)
    n_steps = int(math.ceil((t_end - multibody.t) / macro_step - 1e-9))
    a_last: np.ndarray | None = None
    for _ in range(n_steps):
        a_new = _macro_step(multibody, slosh, min(macro_step, t_end - multibody.t), a_used, cfg, log)
        # first guess of the next step's mean acceleration: linear extrapolation of the
        # last two step means (second order), or the last one
        a_used = 2.0 * a_new - a_last if predict and a_last is not None else a_new
        a_last = a_new
    log.wall_multibody = multibody.wall_time
    return log


#: generalized-alpha restarts at every macro-step (exudyn 1.13.6 does not expose its
#: start-of-step acceleration state), which costs accuracy when a macro-step is one step:
#: the multibody model takes at least this many steps per macro-step (restart error 0.3 %
#: of the swing, tests/test_cosim_master.py)
MULTIBODY_STEPS_PER_MACRO_STEP = 5


def _twoway(scenario: Scenario, flex: Any, slosh: SloshSlot, macro_step: float | None = None) -> tuple[Any, CouplingLog]:
    """Two-way co-simulation of the multibody model with ``slosh`` (the equivalent model
    or the CFD subsystem), with the scenario's ``multibody.coupling_*`` settings; returns
    the multibody subsystem (its final state) and the coupling log."""
    from ..multibody.simulate import MultibodySubsystem
    from ..scenario import with_values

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
        from ..hopper import concrete_mass as hopper_concrete_mass

        concrete_mass = hopper_concrete_mass(scenario)
    log = cosimulate(
        sub, slosh, scenario.simulation.t_end, macro_step=macro_step, tolerance=mb.coupling_tolerance,
        max_iterations=mb.coupling_max_iterations, concrete_mass=float(concrete_mass), gravity=scenario.environment.gravity,
    )  # fmt: skip
    return sub, log


def _twoway_results(scenario: Scenario, sub: Any, log: CouplingLog, model: str, macro_step: float) -> Any:
    from ..multibody.simulate import MultibodyResults, summarize
    from ..results import provenance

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
    :class:`~spreadsim.multibody.simulate.MultibodyResults` with the multibody model's
    full sensor series (as a monolithic run) plus the co-simulation record per
    macro-step (dimension ``t_macro``), and a summary with the coupling error."""
    from ..slosh.equivalent import EquivalentSloshModel

    slosh = slosh if slosh is not None else EquivalentSloshModel.from_scenario(scenario)
    sub, log = _twoway(scenario, flex, slosh)
    return _twoway_results(scenario, sub, log, "multibody (exudyn) + equivalent slosh model, two-way Gauss-Seidel",
                           scenario.multibody.coupling_dt)


def cosimulate_cfd(scenario: Scenario, flex: Any, workdir: Any = None, fast: bool = False) -> Any:
    """Two-way coupling of the multibody model with the CFD itself
    (:class:`~spreadsim.slosh.cosim.SloshSubsystem`, interFoam restarted every
    macro-step; for short runs). The macro-step is ``multibody.coupling_dt`` but at
    least 0.02 s (each restart costs about the solver's start-up)."""
    import contextlib
    import tempfile
    from pathlib import Path

    from ..slosh.cosim import SloshSubsystem

    dt = max(scenario.multibody.coupling_dt, 0.02)
    with tempfile.TemporaryDirectory(prefix="spreadsim-cosim-cfd-") if workdir is None else contextlib.nullcontext(workdir) as root:
        slosh = SloshSubsystem.from_scenario(scenario, Path(root) / "case", fast=fast)
        sub, log = _twoway(scenario, flex, slosh, macro_step=dt)
    return _twoway_results(scenario, sub, log, "multibody (exudyn) + interFoam CFD, two-way Gauss-Seidel", dt)


def rom_force_table(scenario: Scenario, dataset: xr.Dataset, slosh: Any = None) -> list[list[float]]:
    """One-way loads: the equivalent slosh model driven by a run's hopper acceleration.

    ``slosh``: the model (default from ``slosh.rom_*``). Returns ``[[t, F_x, F_y, F_z],
    ...]`` of the concrete's load beyond its rigid motion with the (level) hopper, the
    format of ``excitation.hopper_force_table``.
    """
    from ..slosh.equivalent import EquivalentSloshModel

    slosh = slosh if slosh is not None else EquivalentSloshModel.from_scenario(scenario)
    g0 = np.array([0.0, 0.0, -scenario.environment.gravity])
    t = dataset["t"].values
    acc = np.stack([dataset[f"hopper_{c}_ddot"].values for c in "xyz"], axis=1)
    slosh.init(float(t[0]), acc[0], float(t[1] - t[0]))
    rows = [[float(t[0]), 0.0, 0.0, 0.0]]
    for k in range(1, len(t)):
        a_mid = 0.5 * (acc[k - 1] + acc[k])
        slosh.step(float(t[k]), a_mid)
        extra = np.asarray(slosh.outputs()["force_mean"]) + slosh.mass * (a_mid - g0)
        rows.append([float(0.5 * (t[k - 1] + t[k]))] + [float(v) for v in extra])
    return rows


def oneway_vs_twoway(scenario: Scenario, flex: Any = None) -> dict[str, float]:
    """Sway of the paper's route (one-way: slosh loads from the uncoupled run's acceleration)
    against two-way co-simulation with the same equivalent slosh model.

    Returns peak sway angles [rad], the largest sway difference [rad] relative to the
    two-way peak, and the two-way run's largest coupling error.
    """
    from ..multibody.simulate import simulate_multibody, table_force

    free = simulate_multibody(scenario, flex)
    table = rom_force_table(scenario, free.dataset)
    one = simulate_multibody(scenario, flex, coupling="oneway", hopper_force=table_force(table)).dataset
    from ..slosh.equivalent import EquivalentSloshModel

    sub, log = _twoway(scenario, flex, EquivalentSloshModel.from_scenario(scenario))
    two = log.to_xarray()
    t2 = two["t"].values
    th1 = np.interp(t2, one["t"].values, one["theta_x"].values)
    th2 = two["sway_angle"].sel(angle="theta_x").values
    th0 = np.interp(t2, free.dataset["t"].values, free.dataset["theta_x"].values)
    peak2 = float(np.abs(th2).max())
    return {
        "peak_theta_uncoupled_rad": float(np.abs(th0).max()),
        "peak_theta_oneway_rad": float(np.abs(th1).max()),
        "peak_theta_twoway_rad": peak2,
        "max_difference_oneway_twoway_rel": float(np.abs(th1 - th2).max() / peak2),
        "max_difference_uncoupled_twoway_rel": float(np.abs(th0 - th2).max() / peak2),
        "max_coupling_error": float(two["coupling_error"].max()),
        "mean_iterations": float(two["coupling_iterations"].mean()),
    }
