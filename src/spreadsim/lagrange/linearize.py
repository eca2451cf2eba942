"""Exact linearization of the analytic Lagrange models about a parked equilibrium.

For Lagrange's equations ``d/dt(∂T/∂q̇) − ∂T/∂q + ∂V/∂q + ∂D/∂q̇ = Q`` with
``T = ½ q̇ᵀ M(q) q̇`` and ``D = ½ q̇ᵀ C(q) q̇``, the first-order expansion about a state
at rest (``q̇ = 0``) is

    M(q₀) δq̈ + C(q₀) δq̇ + [∇²V(q₀) − ∂Q/∂q] δq = ∂Q/∂u δu,

because every velocity-product term (Coriolis, centrifugal, ∂M/∂q) is second order.
The matrices are the Hessians of the model's energies, so the same symbolic parts that
define the model (``energy_parts``) give the per-part matrices of the energy tables
directly. ``Q = J_hᵀ F_h + (f_x, f_y, 0, …)`` has no ``q`` dependence at zero hopper
force, so ``∂Q/∂q = 0`` at the equilibrium.

Rail or ground excitation (flex7): a vertical rail-profile displacement ``r`` under a
wheel line (or a motion of the beam supports) turns the beam spring and damper's
stretch ``w`` into ``w − r``. With ``V(q, r)`` and ``D(q, q̇, ṙ)`` the expansion about
``r = ṙ = 0`` adds ``B_r δr + Bv_r δṙ`` to the right-hand side, with

    B_r = −∂²V/∂q∂r = k(x) ∂w/∂q + k′(x) w₀ e_x,      Bv_r = −∂²D/∂q̇∂ṙ = c(x) ∂w/∂q,

both computed symbolically from the model's :class:`~spreadsim.symbolic.lagrange.Excitation`;
the beam deflection outputs become ``w − r`` (a direct term ``Du``).

The parked trolley is not an equilibrium of the free system on flexible beams (the
beam energy ½ k(x) w² pushes it towards mid-span): the drives hold it with a constant
force, reported as ``holding_force_x``/``holding_force_y``; in ``servo`` condition they
add their position-loop stiffness and speed-loop damping.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import sympy as sp

from spreadsim.linear.operating import OperatingPoint
from spreadsim.linear.system import SecondOrderSystem
from spreadsim.model_names import DISPLACEMENT_INPUTS, RAIL_INPUTS
from spreadsim.scenario import Scenario, ScenarioError
from spreadsim.symbolic.models import MODELS, build_model, parameter_values

from .drive import feed_masses, loop_gains

__all__ = ["linearize", "DriveCondition", "equilibrium", "RAIL_INPUTS", "DISPLACEMENT_INPUTS"]

DriveCondition = Literal["scenario", "servo", "free", "locked"]

_DRIVE_COORDINATES = ("x", "y")
_UNITS = {
    "x": "m", "y": "m", "l": "m", "z": "m", "theta_x": "rad", "theta_y": "rad", "theta_M": "rad",
    "f_x": "N", "f_y": "N", "F_hx": "N", "F_hy": "N", "F_hz": "N", "r_left": "m", "r_right": "m",
}  # fmt: skip


@dataclass(frozen=True)
class _Compiled:
    """Numeric functions of (q, p) of one model's linearization ingredients."""

    coordinates: tuple[str, ...]
    inputs: tuple[str, ...]
    parameters: tuple[str, ...]
    position_outputs: tuple[str, ...]
    grad_v: Callable[..., np.ndarray]
    hess_v: Callable[..., np.ndarray]
    mass: Callable[..., np.ndarray]
    damping: Callable[..., np.ndarray]
    input_matrix: Callable[..., np.ndarray]
    output_jacobian: Callable[..., np.ndarray]
    parts: dict[str, dict[str, Callable[..., np.ndarray]]]
    excitation_inputs: tuple[str, ...] = ()
    excitation_stiffness: Callable[..., np.ndarray] | None = None
    excitation_damping: Callable[..., np.ndarray] | None = None
    excitation_outputs: Callable[..., np.ndarray] | None = None


def _matrix_function(args: list[sp.Symbol], matrix: sp.Matrix) -> Callable[..., np.ndarray]:
    f = sp.lambdify(args, matrix, modules="numpy", cse=True)
    shape = matrix.shape

    def evaluate(*values: float) -> np.ndarray:
        return np.array(f(*values), dtype=float).reshape(shape)

    return evaluate


@functools.cache
def _compiled(model_name: str) -> _Compiled:
    model = build_model(model_name)
    q, u = model.coordinates, model.speeds
    qv, uv = sp.Matrix(q), sp.Matrix(u)
    args = list(q) + list(model.parameters)
    outputs = tuple(k for k in model.extra_outputs if k.startswith("hopper_") or k.startswith("deflection_"))
    positions = sp.Matrix([model.extra_outputs[k] for k in outputs])
    q_force = sp.Matrix(model.Q)
    parts: dict[str, dict[str, Callable[..., np.ndarray]]] = {}
    families = {"kinetic": ("mass", uv), "potential": ("stiffness", qv), "dissipation": ("damping", uv)}
    for family, exprs in model.energy_parts.items():
        matrix_name, variables = families[family]
        parts[matrix_name] = {name: _matrix_function(args, sp.hessian(e, variables)) for name, e in exprs.items()}
    excitation: dict[str, object] = {}
    ex = model.excitation
    if ex is not None:
        rv, rdv = sp.Matrix(ex.inputs), sp.Matrix(ex.rates)
        at_rest = {s: 0 for s in (*ex.inputs, *ex.rates, *u)}
        # −∂²V/∂q∂r and −∂²D/∂q̇∂ṙ at r = ṙ = q̇ = 0: the input and input-rate matrices
        stiffness = -sp.Matrix([ex.V]).jacobian(qv).T.jacobian(rv).subs(at_rest)
        damping = -sp.Matrix([ex.D]).jacobian(uv).T.jacobian(rdv).subs(at_rest)
        # outputs written with r (the beam deflection w − r): their direct term ∂y/∂r
        direct = sp.Matrix([ex.outputs.get(k, sp.Integer(0)) for k in outputs]).jacobian(rv).subs(at_rest)
        if any(
            direct[i, j] != 0 for i, k in enumerate(outputs) if k.startswith("hopper_") for j in range(len(ex.inputs))
        ):
            raise ValueError(
                f"{model_name}: a hopper output depends on an excitation input directly, which the velocity/acceleration rows cannot carry"
            )
        excitation = {
            "excitation_inputs": tuple(s.name for s in ex.inputs),
            "excitation_stiffness": _matrix_function(args, stiffness),
            "excitation_damping": _matrix_function(args, damping),
            "excitation_outputs": _matrix_function(args, direct),
        }
    return _Compiled(
        coordinates=tuple(s.name for s in q),
        inputs=tuple(s.name for s in model.inputs),
        parameters=tuple(s.name for s in model.parameters),
        position_outputs=outputs,
        grad_v=_matrix_function(args, sp.Matrix([model.V]).jacobian(qv).T),
        hess_v=_matrix_function(args, sp.hessian(model.V, qv)),
        mass=_matrix_function(args, sp.hessian(model.T, uv)),
        damping=_matrix_function(args, sp.hessian(model.D, uv)),
        input_matrix=_matrix_function(args, q_force.jacobian(sp.Matrix(model.inputs))),
        output_jacobian=_matrix_function(args, positions.jacobian(qv)),
        parts=parts,
        **excitation,  # type: ignore[arg-type]
    )


def _initial_guess(model: str, scenario: Scenario, values: Mapping[str, float], x0: float, y0: float) -> np.ndarray:
    guess = {
        "x": x0,
        "y": y0,
        "l": values["l_0"] + values["m"] * values["g"] / values["k_s"],
        "theta_x": 0.0,
        "theta_y": 0.0,
        "theta_M": 0.0,
        "z": 0.0,
    }
    if model == "flex7":
        k = 3.0 * values["EI"] * values["r"] / (x0**2 * (values["r"] - x0) ** 2)
        guess["z"] = -(values["M"] + values["m"]) * values["g"] / (2.0 * k)
    return np.array([guess[c] for c in _compiled(model).coordinates])


def equilibrium(model: str, scenario: Scenario, x0: float, y0: float, values: Mapping[str, float]) -> np.ndarray:
    """Static equilibrium ``q₀`` with the drive coordinates held at ``(x0, y0)``.

    Newton's method on ``∂V/∂q = 0`` over the non-drive coordinates, from the
    small-deflection estimate; converges in a few iterations because V is nearly
    quadratic about the hanging, deflected state.
    """
    c = _compiled(model)
    p = [values[name] for name in c.parameters]
    q = _initial_guess(model, scenario, values, x0, y0)
    free = [i for i, name in enumerate(c.coordinates) if name not in _DRIVE_COORDINATES]
    scale = np.ones(len(free))
    for _ in range(50):
        g = c.grad_v(*q, *p)[free, 0]
        h = c.hess_v(*q, *p)[np.ix_(free, free)]
        step = np.linalg.solve(h, g)
        q[free] -= step
        scale = np.maximum(np.abs(q[free]), 1e-3)
        if np.all(np.abs(step) <= 1e-13 * scale):
            return q
    raise RuntimeError(f"{model}: static equilibrium not found at x = {x0:g} m (Newton did not converge)")


def _drive_gains(scenario: Scenario) -> dict[str, tuple[float, float]]:
    feed = feed_masses(scenario)
    return {axis: loop_gains(feed[axis], getattr(scenario.drive, axis).bandwidth) for axis in _DRIVE_COORDINATES}


def _operating_point(
    model: str, scenario: Scenario, trolley_position: float | None, parameters: Mapping[str, float] | None
) -> tuple[float, float, dict[str, float]]:
    """Trolley and cart position ``(x0, y0)`` [m] of the linearization and the model's parameter values."""
    vib = scenario.vibration
    x_min, x_max = scenario.travel_range
    x0 = trolley_position if trolley_position is not None else vib.trolley_position
    if x0 is None:
        x0 = 0.5 * scenario.machine.beams.span
    if not x_min <= x0 <= x_max:
        raise ScenarioError(
            "vibration.trolley_position", f"must be in the travel range [{x_min:g}, {x_max:g}] m, got {x0:g}"
        )
    values = dict(parameter_values(model, scenario))
    for name, value in (parameters or {}).items():
        if name not in values:
            raise KeyError(f"unknown parameter {name!r} of {model}; choose from {', '.join(values)}")
        values[name] = float(value)
    return x0, scenario.initial.y, values


@dataclass
class _Matrices:
    """The linearization's matrices in all coordinates, with their parts by energy term."""

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    B: np.ndarray
    Bv: np.ndarray
    inputs: tuple[str, ...]
    mass_parts: dict[str, np.ndarray]
    stiffness_parts: dict[str, np.ndarray]
    damping_parts: dict[str, np.ndarray]


def _matrices(c: _Compiled, q0: np.ndarray, p: list[float]) -> _Matrices:
    """Hessians of T, D, V and the input matrices at ``q0``; the rail inputs appended where the model has them."""
    B = c.input_matrix(*q0, *p)
    Bv = np.zeros_like(B)
    inputs = c.inputs
    if c.excitation_stiffness is not None and c.excitation_damping is not None:
        B_r = c.excitation_stiffness(*q0, *p)
        B = np.hstack([B, B_r])
        Bv = np.hstack([Bv, c.excitation_damping(*q0, *p)])
        inputs = c.inputs + c.excitation_inputs
    return _Matrices(
        M=c.mass(*q0, *p),
        C=c.damping(*q0, *p),
        K=c.hess_v(*q0, *p),
        B=B,
        Bv=Bv,
        inputs=inputs,
        mass_parts={k: f(*q0, *p) for k, f in c.parts.get("mass", {}).items()},
        stiffness_parts={k: f(*q0, *p) for k, f in c.parts.get("stiffness", {}).items()},
        damping_parts={k: f(*q0, *p) for k, f in c.parts.get("damping", {}).items()},
    )


def _apply_drives(
    model: str, scenario: Scenario, c: _Compiled, mats: _Matrices, condition: DriveCondition
) -> list[int]:
    """Add each servo-held drive's position-loop spring and speed-loop damper to ``mats``
    (as parts ``drive x (servo)``, …); returns the indices of the locked drive coordinates."""
    gains = _drive_gains(scenario)
    modes = {"x": scenario.drive.x.mode, "y": scenario.drive.y.mode}
    locked: list[int] = []
    for axis in _DRIVE_COORDINATES:
        i = c.coordinates.index(axis)
        axis_condition = condition
        if condition == "scenario":
            axis_condition = "servo" if modes[axis] == "velocity" else "free"
        if axis_condition == "servo":
            kp, kv = gains[axis]
            servo_k = np.zeros_like(mats.K)
            servo_c = np.zeros_like(mats.C)
            servo_k[i, i], servo_c[i, i] = kp, kv
            mats.K = mats.K + servo_k
            mats.C = mats.C + servo_c
            mats.stiffness_parts[f"drive {axis} (servo)"] = servo_k
            mats.damping_parts[f"drive {axis} (servo)"] = servo_c
        elif axis_condition == "locked":
            locked.append(i)
    return locked


@dataclass
class _OutputRows:
    """Output rows under construction: ``y = Cd q + Cv q̇ + Ca q̈ + Du u``."""

    n: int
    n_u: int
    names: list[str] = field(default_factory=list)
    d: list[np.ndarray] = field(default_factory=list)
    v: list[np.ndarray] = field(default_factory=list)
    a: list[np.ndarray] = field(default_factory=list)
    u: list[np.ndarray] = field(default_factory=list)

    def add(
        self,
        name: str,
        d: np.ndarray | None = None,
        v: np.ndarray | None = None,
        a: np.ndarray | None = None,
        u: np.ndarray | None = None,
    ) -> None:
        """One output; the rows not given are zero."""
        zero = np.zeros(self.n)
        self.names.append(name)
        self.d.append(zero if d is None else d)
        self.v.append(zero if v is None else v)
        self.a.append(zero if a is None else a)
        self.u.append(np.zeros(self.n_u) if u is None else u)


def _output_rows(c: _Compiled, q0: np.ndarray, p: list[float], keep: list[int], n_u: int) -> _OutputRows:
    """The outputs over the kept coordinates: hopper position, velocity and acceleration, beam
    deflections (``w − r``, with their direct rail term), the sway angles, the deflection at the
    trolley and the trolley's vertical motion."""
    J = c.output_jacobian(*q0, *p)[:, keep]
    direct = np.zeros((len(c.position_outputs), n_u))
    if c.excitation_outputs is not None:
        direct[:, len(c.inputs) :] = c.excitation_outputs(*q0, *p)
    rows = _OutputRows(len(keep), n_u)
    for k, name in enumerate(c.position_outputs):
        axis = name.split("_", 1)[1]
        if name.startswith("hopper_"):  # hopper outputs do not depend on r (checked in _compiled)
            rows.add(f"hopper_{axis}", d=J[k])
            rows.add(f"hopper_v{axis}", v=J[k])
            rows.add(f"hopper_a{axis}", a=J[k])
        else:
            rows.add(name, d=J[k], u=direct[k])
    coords = [c.coordinates[i] for i in keep]

    def unit_row(coordinate: str) -> np.ndarray:
        row = np.zeros(len(keep))
        row[coords.index(coordinate)] = 1.0
        return row

    for angle in ("theta_x", "theta_y"):
        if angle in coords:
            rows.add(angle, d=unit_row(angle))
    if "deflection_left" in rows.names and "deflection_right" in rows.names:
        left, right = rows.names.index("deflection_left"), rows.names.index("deflection_right")
        rows.add(
            "deflection_at_trolley", d=0.5 * (rows.d[left] + rows.d[right]), u=0.5 * (rows.u[left] + rows.u[right])
        )
    if "z" in coords:  # the trolley's vertical motion: what a rail or ground input drives first
        row = unit_row("z")
        rows.add("trolley_z", d=row)
        rows.add("trolley_vz", v=row)
        rows.add("trolley_az", a=row)
    return rows


def _output_units(out_names: list[str]) -> dict[str, str]:
    """Units of the coordinates, inputs and outputs."""
    units = dict(_UNITS)
    for name in out_names:
        if name.startswith(("hopper_v", "trolley_v")):
            units[name] = "m/s"
        elif name.startswith(("hopper_a", "trolley_a")):
            units[name] = "m/s^2"
        elif name.startswith("theta"):
            units[name] = "rad"
        else:
            units[name] = "m"
    return units


def _rigid_directions(c: _Compiled, coords: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Rigid translations X, Y, Z of the machine in the kept coordinates (for effective masses)."""
    directions = {"X": {"x": 1.0}, "Y": {"y": 1.0}, "Z": {"z": 1.0} if "z" in c.coordinates else {"l": -1.0}}
    rigid = {}
    for d, entries in directions.items():
        vec = np.zeros(len(coords))
        for name, value in entries.items():
            if name in coords:
                vec[coords.index(name)] = value
        if np.any(vec):
            rigid[d] = vec
    return rigid


def linearize(
    model: str,
    scenario: Scenario,
    *,
    trolley_position: float | None = None,
    drive_condition: DriveCondition | None = None,
    parameters: Mapping[str, float] | None = None,
) -> SecondOrderSystem:
    """Linearize analytic model ``model`` about the parked, static equilibrium.

    Parameters
    ----------
    model
        ``"rigid5"`` or ``"flex7"``.
    scenario
        Validated scenario; the cart is parked at ``initial.y``.
    trolley_position
        Trolley position x [m]; default ``vibration.trolley_position`` or mid-span.
    drive_condition
        ``servo`` (drive position loop acts as spring kₚ and damper k_v on x and y),
        ``free`` (no drive force), ``locked`` (x and y removed), or ``scenario`` (servo
        for velocity-mode drives, free otherwise). Default ``vibration.drive_condition``.
    parameters
        Model parameter values replacing the scenario's (e.g. ``{"m": 3000.0}``).

    Returns
    -------
    SecondOrderSystem
        With inputs ``f_x, f_y, F_hx, F_hy, F_hz`` [N] and, for flex7, the rail-profile
        displacements ``r_left, r_right`` [m] (with their input-rate matrix ``Bv``);
        outputs hopper centroid position/velocity/acceleration (``hopper_x``,
        ``hopper_vx``, ``hopper_ax``, …), the sway angles and, for flex7, the beam
        deflections under the wheels (``w − r``) and the trolley's vertical motion
        (``trolley_z``, ``trolley_vz``, ``trolley_az``).

    Examples
    --------
    >>> import spreadsim
    >>> system = spreadsim.linearize("rigid5", spreadsim.load_scenario(None))
    >>> system.M.shape, system.coordinates
    ((5, 5), ('x', 'y', 'l', 'theta_x', 'theta_y'))
    """
    if model not in MODELS:
        raise ValueError(f"unknown model {model!r}; accepted: {', '.join(MODELS)}")
    x0, y0, values = _operating_point(model, scenario, trolley_position, parameters)
    condition = drive_condition or scenario.vibration.drive_condition
    c = _compiled(model)
    p = [values[name] for name in c.parameters]
    q0 = equilibrium(model, scenario, x0, y0, values)
    mats = _matrices(c, q0, p)
    locked = _apply_drives(model, scenario, c, mats, condition)
    keep = [i for i in range(len(c.coordinates)) if i not in locked]
    sub = np.ix_(keep, keep)
    coords = tuple(c.coordinates[i] for i in keep)
    rows = _output_rows(c, q0, p, keep, len(mats.inputs))
    holding = c.grad_v(*q0, *p)[:, 0]
    operating = OperatingPoint(
        hopper_mass_kg=values["m"],
        trolley_position_m=float(x0),
        cart_position_m=float(y0),
        description={
            "model": model,
            "drive_condition": condition,
            "holding_force_x_N": float(holding[c.coordinates.index("x")]),
            "holding_force_y_N": float(holding[c.coordinates.index("y")]),
            **{f"{name}_eq": float(q0[i]) for i, name in enumerate(c.coordinates)},
        },
    )
    return SecondOrderSystem(
        M=mats.M[sub],
        C=mats.C[sub],
        K=mats.K[sub],
        B=mats.B[keep],
        coordinates=coords,
        inputs=mats.inputs,
        outputs=tuple(rows.names),
        Cd=np.array(rows.d),
        Cv=np.array(rows.v),
        Ca=np.array(rows.a),
        units=_output_units(rows.names),
        operating_point=operating,
        mass_parts={k: v[sub] for k, v in mats.mass_parts.items()},
        damping_parts={k: v[sub] for k, v in mats.damping_parts.items()},
        stiffness_parts={k: v[sub] for k, v in mats.stiffness_parts.items()},
        rigid_directions=_rigid_directions(c, coords),
        Bv=mats.Bv[keep],
        Du=np.array(rows.u),
    )
