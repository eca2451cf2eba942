"""A constant force crossing the simply supported beam at constant speed, on the modal model.

The modal equations ``q_j'' + 2 zeta w_j q_j' + w_j^2 q_j = -P phi_zj(v t)`` (mass-normalized
modes, ``phi_zj`` the vertical mode shape along the rail line, linearly interpolated between
rail-line nodes) are integrated exactly for a piecewise-linear force (first-order hold),
while the force is on the span (``0 <= t <= L / v``). Deflections ``w`` are positive
downwards; the modes' static part is replaced by the full model's static deflection
(mode-acceleration method). The analytic reference is Fryba's series for an Euler-Bernoulli beam,
``w(x, t) = w0 96/pi^4 sum_j sin(j pi x/L) / (j^2 (j^2 - a^2)) [sin(j W t) - (a/j) sin(j^2 w1 t)]``,
``W = pi v / L``, ``a = W / w1``, ``w0 = P L^3 / (48 E I)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.signal import cont2discrete

if TYPE_CHECKING:
    from .bc import ConstrainedModel
    from .modal import ModalResult, ShiftInvert

__all__ = ["MovingLoadResult", "modal_moving_load", "fe_moving_load", "fryba_midspan", "fryba_daf"]


@dataclass(frozen=True)
class MovingLoadResult:
    """Time histories of the mid-span deflection (positive down) [s, m]."""

    t: np.ndarray
    w_mid: np.ndarray
    w_static_mid: np.ndarray
    speed: float
    force: float

    @property
    def daf(self) -> float:
        """Dynamic amplification factor ``max w_mid / max w_static_mid``."""
        return float(np.max(self.w_mid) / np.max(self.w_static_mid))


def modal_moving_load(
    x_line: np.ndarray,
    phi_z: np.ndarray,
    omega: np.ndarray,
    phi_z_mid: np.ndarray,
    influence_mid: np.ndarray,
    force: float,
    speed: float,
    span: float,
    zeta: float = 0.0,
    steps: int | None = None,
    static_correction: bool = True,
) -> MovingLoadResult:
    """Moving constant force on a modal model.

    Parameters
    ----------
    x_line
        (n,) increasing x of the rail-line nodes [m].
    phi_z
        (n, n_modes) vertical components of mass-normalized mode shapes at those nodes.
    omega
        (n_modes,) circular frequencies [rad/s].
    phi_z_mid
        (n_modes,) vertical mode components at the mid-span output point.
    influence_mid
        (n,) static mid-span deflection (positive down) per unit downward force at each
        rail-line node [m/N] (from the full stiffness matrix).
    force
        Downward force ``P`` [N].
    speed
        Crossing speed ``v`` [m/s].
    span
        Beam length [m].
    zeta
        Modal damping ratio.
    steps
        Time steps over the crossing (default: at least 40 per period of the highest mode
        and 2000 overall).
    static_correction
        Mode-acceleration method: ``w = w_static + sum_j phi_j (q_j - f_j / w_j^2)``, so the
        modes left out of the model still contribute their static part and the response
        tends to ``w_static`` exactly as ``v -> 0`` (plain mode superposition with 10-20
        modes misses about 1.5 % of the mid-span deflection, all of it in the DAF).
    """
    if speed <= 0:
        raise ValueError("speed must be > 0")
    if np.any(omega <= 0):
        raise ValueError("moving load needs a supported model: all omega must be > 0")
    t_end = span / speed
    if steps is None:
        steps = int(max(2000, np.ceil(t_end * omega.max() / (2 * np.pi) * 40)))
    t = np.linspace(0.0, t_end, steps + 1)
    dt = t[1] - t[0]
    xs = np.clip(speed * t, x_line[0], x_line[-1])
    f = -force * np.stack([np.interp(xs, x_line, phi_z[:, j]) for j in range(phi_z.shape[1])], axis=1)
    nm = len(omega)
    Ad = np.zeros((nm, 2, 2))
    Bd = np.zeros((nm, 2))
    Dd = np.zeros(nm)
    for j, w in enumerate(omega):
        A = np.array([[0.0, 1.0], [-w * w, -2 * zeta * w]])
        a_d, b_d, _, d_d, _ = cont2discrete(
            (A, np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]), np.zeros((1, 1))), dt, method="foh"
        )
        Ad[j], Bd[j], Dd[j] = a_d, b_d[:, 0], d_d[0, 0]
    # first-order hold: y[k] = x~[k, 0] + Dd u[k], x~[k+1] = Ad x~[k] + Bd u[k] (scipy's state transform)
    q = np.zeros((len(t), nm))
    xk = np.zeros((nm, 2))
    for k in range(len(t)):
        q[k] = xk[:, 0] + Dd * f[k]
        xk = np.einsum("jab,jb->ja", Ad, xk) + Bd * f[k][:, None]
    w_static = np.interp(xs, x_line, influence_mid) * force
    if static_correction:
        w_mid = w_static - (q - f / np.maximum(omega, 1e-300) ** 2) @ phi_z_mid
    else:
        w_mid = -(q @ phi_z_mid)
    return MovingLoadResult(t, w_mid, w_static, float(speed), float(force))


def fe_moving_load(
    cm: ConstrainedModel,
    modes: ModalResult,
    line: np.ndarray,
    factor: ShiftInvert,
    force: float,
    speed: float,
    zeta: float = 0.0,
) -> MovingLoadResult:
    """A downward force crossing the supported 3D model along the rail-line nodes ``line``.

    The output ``w_mid`` is the area-weighted mean vertical deflection of the mesh station
    closest to mid-span (the beam-theory deflection): reading it at a loaded rail node
    would add the local indentation under a nodal point load, which no beam model has
    and a truncated modal sum cannot represent.

    Parameters
    ----------
    cm
        Supported (not free) constrained model.
    modes
        Its mass-normalized modes.
    line
        Basis nodes of the rail line, sorted by x (:func:`~spreadsim.fem.reduction.rail_line_nodes`).
    factor
        Factorization of ``cm.K`` (``sigma = 0``) for the static influence line.
    force, speed, zeta
        Downward force [N], speed [m/s], modal damping ratio [-].
    """
    from .bc import face_weights

    fe = cm.fe
    x_line = fe.nodes[line, 0]
    disp = cm.node_displacements(modes.shapes)
    # the vertex layer closest to mid-span: odd layer counts have none at exactly L/2
    stations = np.unique(fe.mesh.points[:, 0])
    x_mid = float(stations[np.argmin(np.abs(stations - fe.mesh.span / 2))])
    sec = np.flatnonzero(np.abs(fe.nodes[:, 0] - x_mid) < 1e-9 * max(1.0, fe.mesh.span))
    w = face_weights(fe, sec, x_mid)
    w = w / w.sum()
    phi_mid = w @ disp[sec, 2, :]
    # static influence line of the mean mid-span deflection (Maxwell-Betti): the rail-line
    # deflections under a unit downward load spread over the mid-span section
    f_ext = np.zeros(cm.T.shape[0])
    f_ext[fe.node_dofs[sec, 2]] = -w
    influence = -cm.node_displacements(factor.solve(cm.T.T @ f_ext))[line, 2]
    omega = np.sqrt(np.clip(modes.omega2, 0, None))
    return modal_moving_load(x_line, disp[line, 2, :], omega, phi_mid, influence, force, speed, fe.mesh.span, zeta)


def fryba_midspan(t: np.ndarray, speed: float, span: float, omega1: float, n_terms: int = 200) -> np.ndarray:
    """Fryba's undamped series ``w(L/2, t) / w0`` for a moving constant force (Euler-Bernoulli)."""
    W = np.pi * speed / span
    a = W / omega1
    j = np.arange(1, n_terms + 1)[:, None]
    terms = (
        np.sin(j * np.pi / 2)
        / (j**2 * (j**2 - a**2))
        * (np.sin(j * W * t[None, :]) - (a / j) * np.sin(j**2 * omega1 * t[None, :]))
    )
    return 96 / np.pi**4 * terms.sum(axis=0)


def fryba_daf(speed: float, span: float, omega1: float, n_terms: int = 200, steps: int = 20000) -> float:
    """Dynamic amplification factor of Fryba's series over the crossing ``0 <= t <= L / v``."""
    t = np.linspace(0.0, span / speed, steps + 1)
    return float(np.max(fryba_midspan(t, speed, span, omega1, n_terms)))
