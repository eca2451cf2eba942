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

from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg as sla

from ..scenario import Scenario
from ..vibration.system import SecondOrderSystem
from .flexbody import FlexibleBeam

__all__ = ["linearized_system", "coordinate_names", "geometric_stiffness"]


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
        unit = ["rad" if lab.split(".")[-1].startswith("r") and "." in lab else ("m" if "." in lab else "m (modal)") for lab in fb.labels]
        label(n_mod, list(fb.labels), unit, f"beam_{side}")
    for mot in model.motors:
        label(mot.node, ["s"], ["m"], f"motor_{mot.name}")
    return names, units


def _constraint_matrix(mbs: Any, solver: Any, n2: int, n1: int) -> np.ndarray:
    """``C_q^T`` (n2 x n_AE) at the current configuration (the stored Jacobian is zeroed first:
    ``ComputeJacobianAE`` only writes the entries of the constraints)."""
    n = n2 + n1 + mbs.systemData.AEsize()
    solver.SetSystemJacobian(np.zeros((n, n)))
    solver.ComputeJacobianAE(mbs, scalarFactor_ODE2=1.0, scalarFactor_ODE2_t=0.0, scalarFactor_ODE1=0.0, velocityLevel=False)
    return np.array(solver.GetSystemJacobian())[:n2, n2 + n1 :]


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

    from ..errors import SpreadsimError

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
        raise SpreadsimError(f"linearization: the state is not a static equilibrium (reaction sign {sign:.4g}, residual {np.abs(f + sign * g0).max():.3g} N)")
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


_BEAMS: dict[str, list[FlexibleBeam]] = {}


def _cached_beams(scenario: Scenario) -> list[FlexibleBeam]:
    """The flexible beams of a scenario, made once per process and beam definition (a
    frequency map calls :func:`linearized_system` at many trolley positions)."""
    import json
    import tempfile

    from .stage import beams_for

    key = json.dumps([scenario.machine.beams.model_dump(mode="json"), scenario.multibody.modal_file], sort_keys=True)
    if key not in _BEAMS:
        with tempfile.TemporaryDirectory(prefix="spreadsim-linearize-") as tmp:
            beams = beams_for(scenario, Path(tmp))
        assert beams is not None
        _BEAMS[key] = beams
    return _BEAMS[key]


def _independent_basis(C: np.ndarray, n: int, tol: float = 1e-10) -> tuple[np.ndarray, np.ndarray]:
    """``T`` (n x n_i) with ``C_q T = 0`` and the kept (independent) coordinate indices."""
    Cq = C.T  # (n_AE, n)
    if Cq.size == 0:
        return np.eye(n), np.arange(n)
    _, R, piv = sla.qr(Cq, pivoting=True, mode="economic")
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


def linearized_system(
    scenario: Scenario,
    *,
    x: float | None = None,
    y: float | None = None,
    flex: list[FlexibleBeam] | None = None,
    drive_condition: str | None = None,
    hanger: str | None = None,
    beams: str | None = None,
    correct_constraints: bool = True,
) -> SecondOrderSystem:
    """The multibody model linearized about its static equilibrium with the trolley at ``x``.

    Parameters
    ----------
    scenario
        Validated scenario (``multibody.*`` chooses beams and hanger).
    x, y
        Trolley and cart position [m]; default ``vibration.trolley_position`` (else mid-span)
        and ``initial.y``.
    flex
        The two flexible beams; read from the modal file (or made by the FE stage) when
        the beams are flexible and none are given.
    drive_condition
        ``servo`` (the speed loop as spring-damper), ``free`` (no motor) or ``locked``
        (trolley X held by a constraint; the held-trolley pendulum); default
        ``vibration.drive_condition`` where ``scenario`` means servo for velocity drives.
    hanger, beams
        Override ``multibody.hanger`` / ``multibody.beams``.
    correct_constraints
        Add the constraint-reaction stiffness ``d(C_q^T λ)/dq`` (off: exudyn's plain
        linearization, for comparison).

    Returns
    -------
    SecondOrderSystem
        In independent physical coordinates; inputs ``F_hx, F_hy, F_hz`` (force on the
        hopper centroid [N]) and ``f_x`` (force on the trolley along X [N]); outputs
        ``hopper_x/y/z`` [m], ``hopper_ax/ay/az`` [m/s²], ``trolley_x`` [m].
    """
    import exudyn as exu

    from .simulate import MultibodySubsystem

    span = scenario.machine.beams.span
    x = x if x is not None else (scenario.vibration.trolley_position if scenario.vibration.trolley_position is not None else span / 2)
    y = y if y is not None else scenario.initial.y
    cond = drive_condition or scenario.vibration.drive_condition
    if cond == "scenario":
        cond = "servo" if scenario.drive.x.mode == "velocity" else "free"
    if cond not in ("servo", "free", "locked"):
        raise ValueError(f"drive_condition must be servo, free or locked (got {cond!r})")
    x_mode = "velocity" if cond == "servo" else "free"
    y_mode = "velocity" if scenario.drive.y.mode == "velocity" else "free"
    drive = scenario.drive.model_copy(
        update={
            "x": scenario.drive.x.model_copy(update={"mode": x_mode, "distance": 0.0}),
            "y": scenario.drive.y.model_copy(update={"mode": y_mode, "distance": 0.0}),
        }
    )
    initial = scenario.initial.model_copy(update={"x": float(x), "y": float(y), "x_dot": 0.0, "y_dot": 0.0, "theta_x": 0.0, "theta_y": 0.0, "theta_x_dot": 0.0, "theta_y_dot": 0.0, "l_offset": 0.0, "settle": True})
    mb = scenario.multibody.model_copy(update={k: v for k, v in (("hanger", hanger), ("beams", beams)) if v is not None})
    s = scenario.model_copy(update={"drive": drive, "initial": initial, "multibody": mb})
    if mb.beams == "flexible" and flex is None:
        flex = _cached_beams(s)
    sub = MultibodySubsystem(s, flex, hold_trolley=(cond == "locked"))
    sub.init()
    mbs = sub.model.mbs
    settings = exu.SimulationSettings()
    settings.solution.file.write = False
    settings.linearSolver.solverType = exu.LinearSolverType.EigenDense
    cfg = exu.ConfigurationType.Current
    lam = np.array(mbs.systemData.GetAECoordinates(configuration=cfg))
    M, K, D, C, _ = mbs.ComputeLinearizedSystem(settings, projectIntoConstraintNullspace=False, returnConstraintJacobian=True, returnConstraintNullspace=True)
    M, K, D = (np.asarray(a, dtype=float) for a in (M, K, D))
    n = M.shape[0]
    C = np.asarray(C, dtype=float).reshape(n, -1) if np.size(C) else np.zeros((n, 0))
    if correct_constraints and C.shape[1]:
        K = K + geometric_stiffness(mbs, settings, lam)
    names, units = coordinate_names(sub.model)
    T, ind = _independent_basis(C, n)
    Mr, Kr, Dr = T.T @ M @ T, T.T @ K @ T, T.T @ D @ T
    Mr, Kr, Dr = (0.5 * (a + a.T) for a in (Mr, Kr, Dr))
    hop = np.array(mbs.systemData.GetNodeLTGODE2(sub.model.hopper_node))
    tro = np.array(mbs.systemData.GetNodeLTGODE2(sub.model.trolley_node))
    B = np.zeros((n, 4))
    B[hop, np.arange(3)] = 1.0
    B[tro[0], 3] = 1.0
    Y = np.zeros((4, n))
    Y[np.arange(3), hop] = 1.0
    Y[3, tro[0]] = 1.0
    Cd = np.vstack([Y[:3], np.zeros((3, n)), Y[3:]]) @ T
    Ca = np.vstack([np.zeros((3, n)), Y[:3], np.zeros((1, n))]) @ T
    coord_names = tuple(names[i] for i in ind)
    unit_map = {names[i]: units[i] for i in ind}
    unit_map.update({"F_hx": "N", "F_hy": "N", "F_hz": "N", "f_x": "N"})
    unit_map.update({f"hopper_{c}": "m" for c in "xyz"})
    unit_map.update({f"hopper_a{c}": "m/s^2" for c in "xyz"})
    unit_map["trolley_x"] = "m"
    return SecondOrderSystem(
        M=Mr,
        C=Dr,
        K=Kr,
        B=T.T @ B,
        coordinates=coord_names,
        inputs=("F_hx", "F_hy", "F_hz", "f_x"),
        outputs=("hopper_x", "hopper_y", "hopper_z", "hopper_ax", "hopper_ay", "hopper_az", "trolley_x"),
        Cd=Cd,
        Cv=np.zeros_like(Cd),
        Ca=Ca,
        units=unit_map,
        operating_point={"x": float(x), "y": float(y), "hopper_mass": s.machine.hopper.mass, "constraint_correction": float(correct_constraints), "n_constraints": float(C.shape[1]), "hanger_rigid": float(mb.hanger == "rigid"), "beams_flexible": float(mb.beams == "flexible"), "drive_locked": float(cond == "locked"), "g": s.environment.gravity},
    )
