"""Linearization of the multibody model about a parked static equilibrium.

exudyn's ``ComputeLinearizedSystem`` returns ``M``, ``K = -df/dq`` and ``D = -df/dq̇`` of
the ODE2 forces and the constraint Jacobian, but leaves out the stiffness of the
constraint reactions: with the hopper on a distance constraint (or any joint carrying a
load whose direction turns with the bodies) the pendulum modes come out at 0 Hz. Here the
geometric term of the equations ``M q̈ + C_q(q)^T λ = f(q, q̇)`` is added,

    K = -df/dq + d(C_q^T λ)/dq |_λ fixed,

by central differences of ``C_q(q)^T λ`` at the equilibrium multipliers ``λ``, and the
system is reduced to independent coordinates ``q = T q_i`` chosen by a column-pivoted QR
of ``C_q`` (so that the kept coordinates keep their physical names).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla

from spreadsim.linear.operating import OperatingPoint
from spreadsim.linear.system import SecondOrderSystem
from spreadsim.model_names import DISPLACEMENT_INPUTS  # rail profile under each wheel line, ground under the cart
from spreadsim.scenario import Scenario, with_values

from .flexbody import FlexibleBeam

__all__ = [
    "linearized_system",
    "linearize_multibody",
    "MultibodyLinearization",
    "coordinate_names",
    "geometric_stiffness",
    "part_of",
]


def coordinate_names(model: Any) -> tuple[list[str], list[str]]:
    """Name and unit of every ODE2 coordinate of a :class:`~spreadsim.multibody.model.SpreaderModel`."""
    mbs = model.mbs
    n = mbs.systemData.ODE2Size()
    names = [f"q{i}" for i in range(n)]
    units = ["" for _ in range(n)]

    def label(node: int, parts: list[str], part_units: list[str], prefix: str) -> None:
        for k, i in enumerate(mbs.systemData.GetNodeLTGODE2(node)):
            names[i] = f"{prefix}.{parts[k]}"
            units[i] = part_units[k]

    rigid = (["x", "y", "z", "rx", "ry", "rz"], ["m", "m", "m", "rad", "rad", "rad"])
    label(model.trolley_node, *rigid, "trolley")
    label(model.hopper_node, ["x", "y", "z"], ["m", "m", "m"], "hopper")
    label(model.cart_node, *rigid, "cart")
    for k, n_s in enumerate(model.wheel_spin_nodes):
        label(n_s, ["s"], ["m"], f"wheel_{k}")
    for k, (n_ref, n_mod) in enumerate(zip(model.beam_ref_nodes, model.beam_modal_nodes)):
        side = ["left", "right"][k]
        label(n_ref, *rigid, f"beam_{side}.frame")
        fb = model.flex[k]
        unit = [
            "rad" if lab.split(".")[-1].startswith("r") and "." in lab else ("m" if "." in lab else "m (modal)")
            for lab in fb.labels
        ]
        label(n_mod, list(fb.labels), unit, f"beam_{side}")
    for mot in model.motors:
        label(mot.node, ["s"], ["m"], f"motor_{mot.name}")
    return names, units


def _constraint_matrix(mbs: Any, solver: Any, n2: int, n1: int) -> np.ndarray:
    """``C_q^T`` (n2 x n_AE) at the current configuration (the stored Jacobian is zeroed first:
    ``ComputeJacobianAE`` only writes the entries of the constraints)."""
    n = n2 + n1 + mbs.systemData.AEsize()
    solver.SetSystemJacobian(np.zeros((n, n)))
    solver.ComputeJacobianAE(
        mbs, scalarFactor_ODE2=1.0, scalarFactor_ODE2_t=0.0, scalarFactor_ODE1=0.0, velocityLevel=False
    )
    return np.array(solver.GetSystemJacobian())[:n2, n2 + n1 :]


#: force inputs of the linear multibody model: on the hopper centroid and on the trolley along X [N]
FORCE_INPUTS = ("F_hx", "F_hy", "F_hz", "f_x")


def _displacement_input_columns(mbs: Any, settings: Any, groups: list[list[int]], delta: float = 1e-6) -> np.ndarray:
    """Generalized force per metre of raising the rail point of each group of wheel
    contacts (central differences of the ODE2 forces in the contacts' normal offset)."""
    import exudyn as exu

    solver = exu.MainSolverStatic()
    solver.InitializeSolver(mbs, settings)
    n2 = solver.GetODE2size()
    columns = []
    for objects in groups:
        base = {o: np.array(mbs.GetObjectParameter(o, "offset"), dtype=float) for o in objects}
        forces = []
        for step in (1.0, -1.0):
            for o in objects:
                # a rail raised by r shortens d (wheel minus rail point) to d - r: the law sees d - offset
                mbs.SetObjectParameter(o, "offset", (base[o] + [0.0, 0.0, step * delta]).tolist())
            solver.ComputeODE2RHS(mbs)
            forces.append(np.array(solver.GetSystemResidual())[:n2])
        for o in objects:
            mbs.SetObjectParameter(o, "offset", base[o].tolist())
        columns.append((forces[0] - forces[1]) / (2.0 * delta))
    solver.FinalizeSolver(mbs, settings)
    return np.column_stack(columns) if columns else np.zeros((n2, 0))


#: constraint reactions below this [N, N m] count as none (their stiffness is negligible)
NEGLIGIBLE_REACTION = 1e-6


def geometric_stiffness(mbs: Any, settings: Any, lam: np.ndarray, eps: float = 1e-7) -> np.ndarray:
    """Stiffness of the constraint reactions at the current (equilibrium) state, ``n2 x n2``.

    With ``g(q) = C_q(q)^T λ`` as exudyn stores it (the constraint block of the system
    Jacobian times the multipliers), the reactions enter the force balance as ``f + s g``;
    the sign ``s`` is read off the equilibrium itself (``f + s g = 0``), so no solver
    convention is assumed. Returns ``-s dg/dq`` by central differences (``λ`` fixed), the
    term to add to exudyn's ``K = -df/dq``.
    """
    import exudyn as exu

    from spreadsim.errors import SpreadsimError

    solver = exu.MainSolverStatic()
    solver.InitializeSolver(mbs, settings)
    n2, n1 = solver.GetODE2size(), solver.GetODE1size()
    cfg = exu.ConfigurationType.Current
    q0 = np.array(mbs.systemData.GetODE2Coordinates(configuration=cfg))
    mbs.systemData.SetAECoordinates(list(lam), configuration=cfg)
    solver.ComputeODE2RHS(mbs)
    f = np.array(solver.GetSystemResidual())[:n2]
    g0 = _constraint_matrix(mbs, solver, n2, n1) @ lam
    if np.abs(g0).max(initial=0.0) < NEGLIGIBLE_REACTION:
        # no constraint carries load (e.g. a hopper on its spring, wheels rolling): the
        # reactions' stiffness, proportional to them, vanishes
        solver.FinalizeSolver(mbs, settings)
        return np.zeros((n2, n2))
    sign = -float(f @ g0) / float(g0 @ g0)
    if abs(abs(sign) - 1.0) > 1e-3 or np.abs(f + sign * g0).max() > 1e-6 * max(1.0, np.abs(f).max()):
        raise SpreadsimError(
            f"linearization: the state is not a static equilibrium (reaction sign {sign:.4g}, residual {np.abs(f + sign * g0).max():.3g} N)"
        )
    sign = float(np.sign(sign))
    Kg = np.zeros((n2, n2))
    for i in range(n2):
        h = eps * max(1.0, abs(q0[i]))
        cols = []
        for step in (1.0, -1.0):
            q = q0.copy()
            q[i] += step * h
            mbs.systemData.SetODE2Coordinates(q.tolist(), configuration=cfg)
            cols.append(_constraint_matrix(mbs, solver, n2, n1) @ lam)
        Kg[:, i] = (cols[0] - cols[1]) / (2.0 * h)
    mbs.systemData.SetODE2Coordinates(q0.tolist(), configuration=cfg)
    solver.FinalizeSolver(mbs, settings)
    return -sign * Kg


#: relative weight step by coordinate index that breaks ties of the QR pivoting
TIE_BREAK = 1e-6


def _independent_basis(
    C: np.ndarray, n: int, tol: float = 1e-10, preference: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``T`` (n x n_i) with ``C_q T = 0`` and the kept (independent) coordinate indices.

    ``preference`` (n,) weights the columns of ``C_q`` in the pivoting: a coordinate with a
    larger weight is eliminated first (e.g. a wheel's spin before the trolley's travel)."""
    Cq = C.T  # (n_AE, n)
    if Cq.size == 0:
        return np.eye(n), np.arange(n)
    weights = np.ones(n) if preference is None else np.asarray(preference, dtype=float)
    # Equal columns (the x of the two beam frames, both fixed to the cart) would be told
    # apart by round-off, so the kept set could change from one operating point to the
    # next and the modes of a frequency map could not be compared: a tie goes to the
    # later coordinate (eliminated first).
    weights = weights * (1.0 + TIE_BREAK * np.arange(n) / max(n, 1))
    _, R, piv = sla.qr(Cq * weights[None, :], pivoting=True, mode="economic")
    diag = np.abs(np.diag(R))
    rank = int((diag > tol * max(diag.max(), 1.0)).sum())
    dep = np.sort(piv[:rank])
    ind = np.array(sorted(set(range(n)) - set(dep.tolist())))
    T = np.zeros((n, len(ind)))
    T[ind, np.arange(len(ind))] = 1.0
    if rank:
        sol = np.linalg.lstsq(Cq[:, dep], -Cq[:, ind], rcond=None)[0]
        T[dep] = sol
    return T, ind


@dataclass(frozen=True)
class MultibodyLinearization:
    """A linearized multibody model and the map back to its full coordinates.

    Attributes
    ----------
    system
        The linear model in independent coordinates ``q_i``.
    T : (n, n_i)
        Full ODE2 coordinates per independent coordinate, ``q = T q_i``.
    names : tuple of str
        Name of each full coordinate (``trolley.x``, ``beam_left.mode03``, ...).
    beams
        The flexible beams (None for rigid beams); ``beam_modal_index[k]`` the full
        indices of beam k's modal coordinates, ``beam_frame_index[k]`` of its frame node's
        six coordinates, ``beam_offset[k]`` the world position of its mesh origin.
    points : dict
        ``name -> (reference position (3,), full indices of its x, y, z)`` of the
        trolley, the hopper and the cart body.
    """

    system: SecondOrderSystem
    T: np.ndarray
    names: tuple[str, ...]
    beams: list[FlexibleBeam] | None
    beam_modal_index: list[np.ndarray]
    beam_frame_index: list[np.ndarray]
    beam_offset: list[np.ndarray]
    points: dict[str, tuple[np.ndarray, np.ndarray]]


#: part of a coordinate by the first component of its name
_PART_NAMES = {
    "trolley": "trolley",
    "hopper": "hopper",
    "cart": "cart (supporting beams)",
    "beam_left": "beam left",
    "beam_right": "beam right",
}


def part_of(name: str) -> str:
    """Part (energy-table row) a full multibody coordinate belongs to."""
    head = name.split(".", 1)[0]
    if head.startswith("wheel_"):
        return "trolley wheels (spin)"
    if head.startswith("motor_"):
        return "drive lines"
    return _PART_NAMES.get(head, head)


def _connector_groups(model: Any) -> dict[str, list[int]]:
    """Connector objects whose stiffness and damping form one row of the energy tables."""
    groups = {
        "trolley wheels on rails": list(model.contacts),
        "cart wheels on frame rails": list(model.cart_contacts),
        "gear-rack meshes": [mot.mesh for mot in model.motors],
        "servo loops": [mot.pd for mot in model.motors],
        "cart travel resistance": list(model.travel_dampers),
    }
    if model.hanger == "spring":
        groups["hanger"] = [model.hanger_object]
    return {k: v for k, v in groups.items() if v}


def _rigid_translation(names: tuple[str, ...], axis: int) -> np.ndarray:
    """Full-coordinate vector of a unit translation of the whole machine along ``axis``."""
    comp = "xyz"[axis]
    r = np.zeros(len(names))
    for i, name in enumerate(names):
        head, _, tail = name.partition(".")
        if tail in (comp, f"frame.{comp}") and head in ("trolley", "hopper", "cart", "beam_left", "beam_right"):
            r[i] = 1.0
        elif axis == 0 and (head.startswith("wheel_") or head == "motor_trolley"):
            r[i] = 1.0  # rolling wheels and the trolley pinion travel with the trolley
        elif axis == 1 and head.startswith("motor_cart"):
            r[i] = 1.0
    return r


def linearized_system(scenario: Scenario, **options: Any) -> SecondOrderSystem:
    """The multibody model linearized about its static equilibrium (see :func:`linearize_multibody`,
    whose keyword options this takes); only the linear model."""
    return linearize_multibody(scenario, **options).system


def _parked_scenario(
    scenario: Scenario,
    x: float | None,
    y: float | None,
    drive_condition: str | None,
    hanger: str | None,
    beams: str | None,
) -> tuple[Scenario, str, float, float]:
    """The scenario parked at rest at ``(x, y)`` with the drives held as ``drive_condition``
    says, and ``(scenario, condition, x, y)`` with the defaults filled in."""
    span = scenario.machine.beams.span
    x = (
        x
        if x is not None
        else (scenario.vibration.trolley_position if scenario.vibration.trolley_position is not None else span / 2)
    )
    y = y if y is not None else scenario.initial.y
    cond = drive_condition or scenario.vibration.drive_condition
    if cond == "scenario":
        cond = "servo" if scenario.drive.x.mode == "velocity" else "free"
    if cond not in ("servo", "free", "locked"):
        raise ValueError(f"drive_condition must be servo, free or locked (got {cond!r})")
    x_mode = "velocity" if cond == "servo" else "free"
    y_mode = "velocity" if scenario.drive.y.mode == "velocity" else "free"
    values: dict[str, Any] = {
        "drive.x.mode": x_mode,
        "drive.x.distance": 0.0,
        "drive.y.mode": y_mode,
        "drive.y.distance": 0.0,
        "initial.x": float(x),
        "initial.y": float(y),
        "initial.l_offset": 0.0,
        "initial.settle": True,
        **{f"initial.{rate}": 0.0 for rate in ("x_dot", "y_dot", "theta_x", "theta_y", "theta_x_dot", "theta_y_dot")},
        **{f"multibody.{key}": value for key, value in (("hanger", hanger), ("beams", beams)) if value is not None},
    }
    return with_values(scenario, values), cond, x, y


def _linear_settings() -> Any:
    """exudyn settings of the static solve and the linearization (dense, silent, no files)."""
    import exudyn as exu

    settings = exu.SimulationSettings()
    settings.solution.file.write = False
    settings.linearSolver.solverType = exu.LinearSolverType.EigenDense
    settings.staticSolver.verboseMode = 0
    return settings


def _full_matrices(
    mbs: Any, settings: Any, correct_constraints: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``M``, exudyn's ``K``, ``D``, the constraint Jacobian ``C_q^T`` (n x n_c) and the constraint
    reactions' stiffness ``K_geo`` (zero when not corrected) in the full ODE2 coordinates."""
    import exudyn as exu

    lam = np.array(mbs.systemData.GetAECoordinates(configuration=exu.ConfigurationType.Current))
    M, K, D, C, _ = mbs.ComputeLinearizedSystem(
        settings, projectIntoConstraintNullspace=False, returnConstraintJacobian=True, returnConstraintNullspace=True
    )
    M, K, D = (np.asarray(a, dtype=float) for a in (M, K, D))
    n = M.shape[0]
    C = np.asarray(C, dtype=float).reshape(n, -1) if np.size(C) else np.zeros((n, 0))
    K_geo = geometric_stiffness(mbs, settings, lam) if correct_constraints and C.shape[1] else np.zeros_like(K)
    return M, K, D, C, K_geo


def _reduced(T: np.ndarray, a: np.ndarray) -> np.ndarray:
    """``T^T a T``, symmetrized: a full-coordinate matrix in the independent coordinates."""
    r = T.T @ a @ T
    return 0.5 * (r + r.T)


def _energy_parts(
    model: Any,
    settings: Any,
    names: list[str],
    M: np.ndarray,
    K_plain: np.ndarray,
    K_geo: np.ndarray,
    D: np.ndarray,
    T: np.ndarray,
    ind: np.ndarray,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], dict[str, np.ndarray], dict[str, np.ndarray]]:
    """``M``, ``K``, ``C`` by part (:func:`_part_matrices`) and the rigid translations X, Y, Z
    that the constraints allow, all in the independent coordinates ``q = T q_i``."""
    mass_parts, stiffness_parts, damping_parts = _part_matrices(
        model, settings, names, M, K_plain, K_geo, D, functools.partial(_reduced, T)
    )
    rigid: dict[str, np.ndarray] = {}
    for axis, label in enumerate("XYZ"):
        r = _rigid_translation(tuple(names), axis)
        if np.abs(T @ r[ind] - r).max() < 1e-8:  # a translation the constraints allow
            rigid[label] = r[ind]
    return mass_parts, stiffness_parts, damping_parts, rigid


def _input_matrices(model: Any, settings: Any, s: Scenario, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``B``, ``Bv`` (full coordinates) of the inputs :data:`FORCE_INPUTS` + ``DISPLACEMENT_INPUTS``."""
    mbs = model.mbs
    hop = np.array(mbs.systemData.GetNodeLTGODE2(model.hopper_node))
    tro = np.array(mbs.systemData.GetNodeLTGODE2(model.trolley_node))
    B = np.zeros((n, len(FORCE_INPUTS) + len(DISPLACEMENT_INPUTS)))
    B[hop, np.arange(3)] = 1.0
    B[tro[0], 3] = 1.0
    contact_groups = [model.contacts[:2], model.contacts[2:], model.cart_contacts]  # r_left, r_right, ground_z
    B[:, len(FORCE_INPUTS) :] = _displacement_input_columns(mbs, settings, contact_groups)
    # the contacts' law acts on (d - r) and its rate alike: the rate term is c/k times the spring term
    Bv = np.zeros_like(B)
    Bv[:, len(FORCE_INPUTS) :] = (s.multibody.contact_damping / s.multibody.contact_stiffness) * B[
        :, len(FORCE_INPUTS) :
    ]
    return B, Bv


#: outputs of the linear multibody model
OUTPUTS = ("hopper_x", "hopper_y", "hopper_z", "hopper_ax", "hopper_ay", "hopper_az", "trolley_x", "theta_x", "theta_y")


def _suspension_point(model: Any, delta: float = 1e-7) -> tuple[np.ndarray, np.ndarray]:
    """World position (3,) of the trolley's suspension point at the current (equilibrium)
    state and its Jacobian (3 x n) in the full ODE2 coordinates: central differences of the
    marker's position in the trolley node's coordinates, which alone carry it (its offset
    below the trolley centroid turns with the trolley's roll and pitch)."""
    import exudyn as exu

    mbs = model.mbs
    cfg = exu.ConfigurationType.Current
    q0 = np.array(mbs.systemData.GetODE2Coordinates(configuration=cfg), dtype=float)

    def position(q: np.ndarray) -> np.ndarray:
        mbs.systemData.SetODE2Coordinates(q.tolist(), configuration=cfg)
        return np.array(mbs.GetMarkerOutput(model.suspension_marker, exu.OutputVariableType.Position, cfg), dtype=float)

    p0 = position(q0)
    S = np.zeros((3, len(q0)))
    for i in mbs.systemData.GetNodeLTGODE2(model.trolley_node):
        step = np.zeros_like(q0)
        step[i] = delta
        S[:, i] = (position(q0 + step) - position(q0 - step)) / (2.0 * delta)
    mbs.systemData.SetODE2Coordinates(q0.tolist(), configuration=cfg)
    return p0, S


def _output_matrices(model: Any, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``Cd``, ``Ca`` of :data:`OUTPUTS` in the independent coordinates; the sway angles are the
    hanger's tilt ``(hopper − suspension point)/L`` along X and Y (L the hanger's length at the
    equilibrium), as rigid5's and flex7's ``theta_x``, ``theta_y`` to first order."""
    import exudyn as exu

    mbs = model.mbs
    n = T.shape[0]
    hop = np.array(mbs.systemData.GetNodeLTGODE2(model.hopper_node))
    tro = np.array(mbs.systemData.GetNodeLTGODE2(model.trolley_node))
    Y = np.zeros((4, n))
    Y[np.arange(3), hop] = 1.0
    Y[3, tro[0]] = 1.0
    p_s, S = _suspension_point(model)
    p_h = np.array(mbs.GetNodeOutput(model.hopper_node, exu.OutputVariableType.Position), dtype=float)
    tilt = (Y[:2] - S[:2]) / float(np.linalg.norm(p_h - p_s))
    Cd = np.vstack([Y[:3], np.zeros((3, n)), Y[3:], tilt]) @ T
    Ca = np.vstack([np.zeros((3, n)), Y[:3], np.zeros((3, n))]) @ T
    return Cd, Ca


def _linear_units(names: list[str], units: list[str], ind: np.ndarray) -> dict[str, str]:
    """Units of the independent coordinates, the inputs and the outputs."""
    unit_map = {names[i]: units[i] for i in ind}
    unit_map.update({"F_hx": "N", "F_hy": "N", "F_hz": "N", "f_x": "N", "r_left": "m", "r_right": "m", "ground_z": "m"})
    unit_map.update({f"hopper_{c}": "m" for c in "xyz"})
    unit_map.update({f"hopper_a{c}": "m/s^2" for c in "xyz"})
    unit_map["trolley_x"] = "m"
    unit_map.update({"theta_x": "rad", "theta_y": "rad"})
    return unit_map


def _linearization_map(
    model: Any, system: SecondOrderSystem, T: np.ndarray, names: list[str]
) -> MultibodyLinearization:
    """``system`` with the map back to the full coordinates: beams, their indices and the points' positions."""
    mbs = model.mbs

    def ltg(node: int) -> np.ndarray:
        return np.array(mbs.systemData.GetNodeLTGODE2(node), dtype=int)

    def reference(node: int) -> np.ndarray:
        return np.array(mbs.GetNodeParameter(node, "referenceCoordinates")[:3], dtype=float)

    return MultibodyLinearization(
        system=system,
        T=T,
        names=tuple(names),
        beams=list(model.flex) if model.beams == "flexible" else None,
        beam_modal_index=[ltg(nm) for nm in model.beam_modal_nodes],
        beam_frame_index=[ltg(nr) for nr in model.beam_ref_nodes],
        beam_offset=[reference(nr) for nr in model.beam_ref_nodes],
        points={
            name: (reference(node), ltg(node)[:3])
            for name, node in (
                ("trolley", model.trolley_node),
                ("hopper", model.hopper_node),
                ("cart", model.cart_node),
            )
        },
    )


def linearize_multibody(
    scenario: Scenario,
    *,
    x: float | None = None,
    y: float | None = None,
    flex: list[FlexibleBeam] | None = None,
    drive_condition: str | None = None,
    hanger: str | None = None,
    beams: str | None = None,
    correct_constraints: bool = True,
    parts: bool = True,
) -> MultibodyLinearization:
    """The multibody model linearized about its static equilibrium with the trolley at ``x``.

    Parameters
    ----------
    scenario
        Validated scenario (``multibody.*`` chooses beams and hanger).
    x, y
        Trolley and cart position [m]; default ``vibration.trolley_position`` (else mid-span)
        and ``initial.y``.
    flex
        The two flexible beams (:func:`~spreadsim.machine.beams.beams_for`); needed
        when the beams are flexible.
    drive_condition
        ``servo`` (the speed loop as spring-damper), ``free`` (no motor) or ``locked``
        (trolley X held by a constraint; the held-trolley pendulum); default
        ``vibration.drive_condition`` where ``scenario`` means servo for velocity drives.
    hanger, beams
        Override ``multibody.hanger`` / ``multibody.beams``.
    correct_constraints
        Add the constraint-reaction stiffness ``d(C_q^T λ)/dq`` (off: exudyn's plain
        linearization, for comparison).
    parts
        Also split M, K, C by part (bodies; connector groups, found by switching each
        group off and linearizing again) and give the rigid translation vectors, for
        the energy and effective-mass tables (off: faster, for frequency maps).

    Returns
    -------
    MultibodyLinearization
        ``system`` in independent physical coordinates; inputs ``F_hx, F_hy, F_hz``
        (force on the hopper centroid [N]), ``f_x`` (force on the trolley along X [N]),
        ``r_left``, ``r_right`` (rail-top profile under the trolley's wheel lines [m]) and
        ``ground_z`` (vertical motion of the frame rails under the cart wheels [m]), the
        last three with their rate terms ``Bv``; outputs ``hopper_x/y/z`` [m], ``hopper_ax/ay/az`` [m/s²], ``trolley_x``
        [m] and the hanger's sway angles ``theta_x``, ``theta_y`` [rad] (the hopper's tilt, which couples the slosh
        modes of :func:`~spreadsim.vibration.slosh.with_slosh`); and the map ``T`` back to the full coordinates for
        mode-shape files.

    Examples
    --------
    >>> import spreadsim
    >>> scenario = spreadsim.with_values(spreadsim.load_scenario(None), {"multibody.beams": "rigid"})
    >>> spreadsim.linearize_multibody(scenario).system.M.shape
    (16, 16)
    """
    from .subsystem import MultibodySubsystem

    s, cond, x, y = _parked_scenario(scenario, x, y, drive_condition, hanger, beams)
    mb = s.multibody
    if mb.beams == "flexible" and flex is None:
        from spreadsim.errors import SpreadsimError

        raise SpreadsimError(
            "linearize_multibody: flexible beams need flex= (spreadsim.machine.beams.beams_for with the "
            "beam modal file), or beams='rigid'"
        )
    sub = MultibodySubsystem(s, flex, hold_trolley=(cond == "locked"))
    sub.init()
    model = sub.model
    settings = _linear_settings()
    M, K_plain, D, C, K_geo = _full_matrices(model.mbs, settings, correct_constraints)
    K = K_plain + K_geo
    n = M.shape[0]
    names, units = coordinate_names(model)
    # eliminate the wheels' spins rather than the trolley travel they are tied to
    T, ind = _independent_basis(C, n, preference=np.array([100.0 if nm.startswith("wheel_") else 1.0 for nm in names]))
    reduce = functools.partial(_reduced, T)
    mass_parts, stiffness_parts, damping_parts, rigid = (
        _energy_parts(model, settings, names, M, K_plain, K_geo, D, T, ind) if parts else ({}, {}, {}, {})
    )
    B, Bv = _input_matrices(model, settings, s, n)
    Cd, Ca = _output_matrices(model, T)
    system = SecondOrderSystem(
        M=reduce(M),
        C=reduce(D),
        K=reduce(K),
        B=T.T @ B,
        Bv=T.T @ Bv,
        coordinates=tuple(names[i] for i in ind),
        inputs=FORCE_INPUTS + DISPLACEMENT_INPUTS,
        outputs=OUTPUTS,
        Cd=Cd,
        Cv=np.zeros_like(Cd),
        Ca=Ca,
        units=_linear_units(names, units, ind),
        operating_point=OperatingPoint(
            hopper_mass_kg=s.machine.hopper.mass,
            description={
                "x": float(x),
                "y": float(y),
                "constraint_correction": float(correct_constraints),
                "n_constraints": float(C.shape[1]),
                "hanger_rigid": float(mb.hanger == "rigid"),
                "beams_flexible": float(mb.beams == "flexible"),
                "drive_locked": float(cond == "locked"),
                "g": s.environment.gravity,
            },
        ),
        mass_parts=mass_parts,
        damping_parts=damping_parts,
        stiffness_parts=stiffness_parts,
        rigid_directions=rigid,
    )
    return _linearization_map(model, system, T, names)


def _part_matrices(
    model: Any,
    settings: Any,
    names: list[str],
    M: np.ndarray,
    K_plain: np.ndarray,
    K_geo: np.ndarray,
    D: np.ndarray,
    reduce: Callable[[np.ndarray], np.ndarray],
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Mass by body (coordinate blocks); stiffness and damping by connector group (the
    change of exudyn's ``K``, ``D`` when the group is switched off), the rest (the beams'
    own elasticity and damping) and the constraint reactions' stiffness ``K_geo``."""
    mbs = model.mbs
    owner = np.array([part_of(nm) for nm in names])
    mass_parts = {}
    for part in dict.fromkeys(owner):
        sel = owner == part
        block = np.zeros_like(M)
        block[np.ix_(sel, sel)] = M[np.ix_(sel, sel)]
        if np.any(block):
            mass_parts[part] = reduce(block)
    stiffness_parts, damping_parts = {}, {}
    rest_k, rest_d = K_plain.copy(), D.copy()
    for group, objects in _connector_groups(model).items():
        for o in objects:
            mbs.SetObjectParameter(o, "activeConnector", False)
        _, K_off, D_off = mbs.ComputeLinearizedSystem(settings, projectIntoConstraintNullspace=False)[:3]
        for o in objects:
            mbs.SetObjectParameter(o, "activeConnector", True)
        dk, dd = K_plain - np.asarray(K_off), D - np.asarray(D_off)
        rest_k, rest_d = rest_k - dk, rest_d - dd
        if np.any(dk):
            stiffness_parts[group] = reduce(dk)
        if np.any(dd):
            damping_parts[group] = reduce(dd)
    noise_k = 1e-9 * max(np.abs(K_plain).max(), 1.0)
    noise_d = 1e-9 * max(np.abs(D).max(), 1.0)
    if np.abs(rest_k).max() > noise_k:
        stiffness_parts["beams (elastic)" if model.beams == "flexible" else "other"] = reduce(rest_k)
    if np.abs(rest_d).max() > noise_d:
        damping_parts["beams (material damping)" if model.beams == "flexible" else "other"] = reduce(rest_d)
    if np.abs(K_geo).max() > noise_k:
        stiffness_parts["constraint reactions (hanging load)"] = reduce(K_geo)
    return mass_parts, stiffness_parts, damping_parts
