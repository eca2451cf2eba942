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
or the CFD :class:`~spreadsim.slosh.subsystem.SloshSubsystem`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import xarray as xr

__all__ = [
    "SloshSlot",
    "MultibodySlot",
    "CouplingLog",
    "cosimulate",
    "hopper_frame",
    "hanger_couple",
    "MULTIBODY_STEPS_PER_MACRO_STEP",
]


class MultibodySlot(Protocol):
    """What the master needs of the multibody subsystem
    (:class:`~spreadsim.multibody.subsystem.MultibodySubsystem`)."""

    t: float
    wall_time: float

    def set_input(self, force: Any, suspension_force: Any = None) -> None: ...
    def step(self, h: float) -> None: ...
    def outputs(self) -> dict[str, Any]: ...
    def sway_angles(self) -> tuple[float, float]: ...
    def sway_rates(self) -> tuple[float, float]: ...
    def checkpoint(self) -> Any: ...
    def restore(self, saved: Any) -> None: ...


class SloshSlot(Protocol):
    """What the master needs of a slosh subsystem."""

    def init(
        self,
        t0: float = 0.0,
        acceleration: Any = (0.0, 0.0, 0.0),
        macro_step: float = 0.05,
        angular_velocity: Any = (0.0, 0.0, 0.0),
    ) -> None: ...
    def step(self, t_next: float, acceleration: Any, angular_acceleration: Any = None) -> None: ...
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
    sway_acceleration: list[np.ndarray] = field(default_factory=list)
    beam_q: list[list[np.ndarray]] = field(default_factory=list)
    wall_slosh: float = 0.0
    wall_multibody: float = 0.0

    def to_xarray(self) -> xr.Dataset:
        t = np.asarray(self.t)
        ds = xr.Dataset(
            {
                "coupling_error": (
                    ("t",),
                    np.asarray(self.error),
                    {"units": "1", "long_name": "relative coupling error of the macro-step"},
                ),
                "coupling_iterations": (
                    ("t",),
                    np.asarray(self.iterations),
                    {"units": "1", "long_name": "coupling iterations of the macro-step"},
                ),
                "slosh_force": (
                    ("t", "axis"),
                    np.asarray(self.force),
                    {"units": "N", "long_name": "concrete load on the hopper"},
                ),
                "hopper_acceleration_mean": (
                    ("t", "axis"),
                    np.asarray(self.acceleration),
                    {"units": "m/s^2", "long_name": "mean hopper acceleration over the macro-step"},
                ),
                "hopper_position": (
                    ("t", "axis"),
                    np.asarray(self.hopper_position),
                    {"units": "m", "long_name": "hopper centroid position"},
                ),
                "hopper_velocity": (
                    ("t", "axis"),
                    np.asarray(self.hopper_velocity),
                    {"units": "m/s", "long_name": "hopper centroid velocity"},
                ),
                "sway_angle": (
                    ("t", "angle"),
                    np.asarray(self.sway).reshape(-1, 2),
                    {"units": "rad", "long_name": "hopper sway angle"},
                ),
            },
            coords={"t": t, "axis": ["x", "y", "z"], "angle": ["theta_x", "theta_y"]},
        )
        ds["t"].attrs.update(units="s", long_name="end of macro-step")
        ds["axis"].attrs.update(units="1", long_name="direction")
        ds["angle"].attrs.update(units="1", long_name="sway angle component")
        return ds


def hopper_frame(theta_x: float, theta_y: float) -> np.ndarray:
    """Rotation hopper axes -> world of a hopper fixed to its hanger at sway angles
    ``theta_x``, ``theta_y`` [rad].

    The hanger points from the suspension point along ``(sin θx cos θy, sin θy,
    −cos θx cos θy)`` (paper eq. 2, as rigid5 and the multibody model's sway angles), which
    is ``R (0, 0, −1)`` for ``R = R_Y(−θx) R_X(θy)``: a hopper swung towards +X turns by
    ``−θx`` about +Y, so its floor rises on the +X side.
    """
    cx, sx = math.cos(theta_x), math.sin(theta_x)
    cy, sy = math.cos(theta_y), math.sin(theta_y)
    ry = np.array([[cx, 0.0, -sx], [0.0, 1.0, 0.0], [sx, 0.0, cx]])  # R_Y(-theta_x)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cy, -sy], [0.0, sy, cy]])  # R_X(theta_y)
    return ry @ rx


def hanger_couple(R: np.ndarray, moment: Any, length: float) -> np.ndarray:
    """Force [N] on the suspension point (its opposite on the hopper centroid) of the couple
    through the hanger that carries ``moment`` about the centroid (hopper axes ``R``,
    :func:`hopper_frame`): with ``u`` the hanger's direction (suspension -> hopper) and
    ``L`` its length, ``(-L u) x F = M`` for the moment's part across the hanger."""
    u = R @ np.array([0.0, 0.0, -1.0])
    return np.cross(u, R @ np.asarray(moment, dtype=float)) / length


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
    hanger_length: float  # [m], the arm of the couple of a moment about the centroid


def _coupled_pass(
    multibody: MultibodySlot,
    slosh: SloshSlot,
    t_next: float,
    h: float,
    a_used: np.ndarray,
    frame: tuple[np.ndarray, np.ndarray],
    v0: np.ndarray,
    cfg: _CouplingSettings,
    log: CouplingLog,
) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """One Gauss-Seidel pass of a macro-step: the slosh model under the mean hopper
    acceleration ``a_used`` in the hopper frame ``frame = (R, alpha)`` (rotation hopper ->
    world and the hopper's angular acceleration in its own axes), its load (less the
    concrete's rigid-body load) on the multibody model -- a force on the hopper centroid
    and, when the slosh model gives the sloshing masses' moment about the centroid, that
    moment as a couple through the hanger --, the multibody step. Returns the load, the
    mean hopper acceleration of the step and the multibody outputs."""
    R, alpha = frame
    a_frame = cfg.g0 - R.T @ (cfg.g0 - a_used)
    start = time.perf_counter()
    if cfg.tilt:
        slosh.step(t_next, a_frame, alpha)
    else:
        slosh.step(t_next, a_frame)
    out = slosh.outputs()
    log.wall_slosh += time.perf_counter() - start
    extra = np.asarray(out["force_mean"], dtype=float) + cfg.concrete_mass * (a_frame - cfg.g0)
    force = R @ extra
    at_suspension = None
    if cfg.tilt and "sloshing_moment_mean" in out:
        at_suspension = hanger_couple(R, out["sloshing_moment_mean"], cfg.hanger_length)
        force = force - at_suspension
    multibody.set_input(force, at_suspension)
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


def _macro_step(
    multibody: MultibodySlot, slosh: SloshSlot, h: float, a_used: np.ndarray, cfg: _CouplingSettings, log: CouplingLog
) -> np.ndarray:
    """One macro-step of length ``h`` from the first guess ``a_used``, repeated (both
    subsystems rolled back, Aitken-relaxed) until the coupling error is within tolerance;
    recorded in ``log``. Returns the step's mean hopper acceleration."""
    t0 = multibody.t
    saved = multibody.checkpoint()
    v0 = np.array(multibody.outputs()["hopper_velocity"], dtype=float)
    # the hopper frame at mid-step: extrapolated from the last two step ends on the first
    # pass, the mean of the step's start and end on the repeated ones (the effective
    # gravity's lateral part g*theta nearly cancels the lateral acceleration of a swinging
    # hopper, so a frame lagging by half a step would drive the slosh by that lag); the
    # angular acceleration: the last step's mean, then the pass's own
    sway0 = np.array(multibody.sway_angles())
    rates0 = np.array(multibody.sway_rates()) if cfg.tilt else np.zeros(2)
    sway_mid = sway0 + 0.5 * (sway0 - log.sway[-2]) if len(log.sway) > 1 else sway0
    sway_acc = log.sway_acceleration[-1] if log.sway_acceleration else np.zeros(2)
    iterations = 0
    omega, r_prev = 0.5, None
    while True:
        iterations += 1
        R = hopper_frame(*sway_mid) if cfg.tilt else np.eye(3)
        alpha = np.array([sway_acc[1], -sway_acc[0], 0.0])  # hopper axes: turned by -theta_x about Y, theta_y about X
        force, a_new, o = _coupled_pass(multibody, slosh, t0 + h, h, a_used, (R, alpha), v0, cfg, log)
        sway_acc_new = (np.array(multibody.sway_rates()) - rates0) / h if cfg.tilt else np.zeros(2)
        error = float(np.linalg.norm(a_new - a_used) / max(np.linalg.norm(a_new), cfg.acceleration_scale))
        if cfg.tilt:  # the angular acceleration is exchanged too (the concrete's rotational inertia, its couple)
            scale = max(float(np.linalg.norm(sway_acc_new)), cfg.acceleration_scale / cfg.hanger_length)
            error = max(error, float(np.linalg.norm(sway_acc_new - sway_acc)) / scale)
        if not cfg.iterate or error <= cfg.tolerance or iterations >= cfg.max_iterations:
            break
        sway_mid = 0.5 * (sway0 + np.array(multibody.sway_angles()))
        sway_acc = sway_acc + omega * (sway_acc_new - sway_acc) if r_prev is not None else sway_acc_new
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
    log.sway.append(np.array(multibody.sway_angles()))
    log.sway_acceleration.append(sway_acc_new)
    if "beam_q" in o:
        log.beam_q.append(o["beam_q"])
    return a_new


def cosimulate(
    multibody: MultibodySlot,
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
    hanger_length: float = 1.0,
) -> CouplingLog:
    """Run two-way co-simulation of an initialized multibody subsystem and a slosh subsystem.

    Parameters
    ----------
    multibody
        :class:`~spreadsim.multibody.subsystem.MultibodySubsystem` after ``init()``.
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
        The hopper tilts with its hanger (one suspension point, paper Fig. 3: the slosh
        subsystem then sees the effective gravity along the hanger); False (default): it
        stays level (parallel hangers), so its axes are the world axes.
    hanger_length
        Suspension point to hopper centroid [m]: the arm of the couple that carries the
        sloshing masses' moment about the centroid (``tilt`` only).
    predict
        Start each macro-step from the linear extrapolation of the last two steps' mean
        hopper acceleration (fewer passes); False: from the last step's.
    """
    cfg = _CouplingSettings(
        tolerance,
        max_iterations,
        concrete_mass,
        np.array([0.0, 0.0, -gravity]),
        iterate,
        acceleration_scale,
        tilt,
        hanger_length,
    )
    log = CouplingLog()
    a_used = np.array(multibody.outputs()["hopper_acceleration"], dtype=float)
    if tilt and hasattr(multibody, "sway_rates"):
        # the concrete starts at rest in a hopper that may already swing: the frame turns with it
        rates = multibody.sway_rates()
        slosh.init(multibody.t, a_used, macro_step, angular_velocity=(rates[1], -rates[0], 0.0))
    else:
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
