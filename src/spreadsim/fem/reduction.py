"""Craig-Bampton reduction of the constrained beam model.

With boundary DOFs ``b`` (the six DOFs of each end interface node and the three
translations of the rail-line interface nodes, each an RBE3 spider over the rail
cross-section at its station) and interior DOFs ``i``:

``u = [u_b; u_i] = [[I, 0], [Psi, Phi]] [u_b; eta]``, ``Psi = -K_ii^-1 K_ib`` (static
constraint modes), ``Phi`` the first fixed-interface normal modes (``K_ii Phi = M_ii Phi
Lambda``), both from one factorization of ``K_ii``. The reduced matrices are
``K_r = T^T K T`` (block diagonal: Guyan stiffness and ``Lambda``) and ``M_r = T^T M T``.
The reduction of the free structure keeps its six rigid-body modes; supports are applied
to the reduced model afterwards by deleting the fixed interface DOFs, exactly as the
multibody code does with the flexible body.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from spreadsim.scenario import Section

from .assembly import FEModel
from .bc import ConstrainedModel, Tie
from .modal import ShiftInvert, single_threaded_blas, solve_modes

__all__ = ["CraigBampton", "craig_bampton", "rail_line_nodes", "rail_stations", "station_ties"]


@dataclass(frozen=True)
class CraigBampton:
    """A Craig-Bampton reduced model.

    Attributes
    ----------
    K, M : (n_r, n_r)
        Reduced stiffness and mass, ordered ``[boundary DOFs, modal coordinates]``.
    basis : (n_q, n_r)
        Columns: static constraint modes then fixed-interface modes, in the ``q`` space of
        the constrained model.
    boundary : (n_b,) int
        Boundary DOFs (positions in ``q``).
    boundary_labels : list of str
        ``"left.ux"``, ..., ``"rail07.uz"`` for each boundary DOF.
    fixed_interface_hz : (n_m,)
        Frequencies of the fixed-interface modes.
    """

    K: np.ndarray
    M: np.ndarray
    basis: np.ndarray
    boundary: np.ndarray
    boundary_labels: list[str]
    fixed_interface_hz: np.ndarray

    @property
    def n_boundary(self) -> int:
        return int(len(self.boundary))

    def frequencies_hz(self, drop: list[str] | tuple[str, ...] = ()) -> np.ndarray:
        """Frequencies of the reduced model with the boundary DOFs named in ``drop`` fixed."""
        keep = np.array(
            [k for k in range(self.K.shape[0]) if k >= self.n_boundary or self.boundary_labels[k] not in drop]
        )
        with single_threaded_blas():
            w2 = sla.eigh(self.K[np.ix_(keep, keep)], self.M[np.ix_(keep, keep)], eigvals_only=True)
        return np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)


def rail_line_nodes(cm: ConstrainedModel, y: float, z: float) -> np.ndarray:
    """Basis nodes on the line ``(y, z)`` along the beam (the rail top centre line), sorted by x."""
    nodes = cm.fe.nodes
    scale = max(1e-6, float(np.ptp(nodes[:, 1])))
    d = np.hypot(nodes[:, 1] - y, nodes[:, 2] - z)
    on = np.flatnonzero(d < 1e-7 * scale + d.min())
    return on[np.argsort(nodes[on, 0])]


def rail_stations(cm: ConstrainedModel, line: np.ndarray, count: int) -> np.ndarray:
    """``count`` interior rail-line nodes, equally spaced between the two supports
    (the end stations are represented by the end interface nodes)."""
    L = cm.fe.mesh.span
    targets = np.linspace(0.0, L, count + 2)[1:-1]
    x = cm.fe.nodes[line, 0]
    picked = np.unique([line[np.argmin(np.abs(x - t))] for t in targets])
    return picked


def station_ties(fe: FEModel, section: Section, station_nodes: np.ndarray) -> list[Tie]:
    """RBE3 spiders of the rail-line interface nodes: each master sits on the rail top centre
    line and follows the rail cross-section nodes at its x station (uniform weights), so a
    wheel load enters the rail without a point-load singularity."""
    y0 = section.rail_offset - section.rail_width / 2
    y1 = section.rail_offset + section.rail_width / 2
    z0, z1 = section.height, section.height + section.rail_height
    tol = 1e-9 * max(1.0, fe.mesh.span)
    p = fe.nodes
    in_rail = (p[:, 1] > y0 - tol) & (p[:, 1] < y1 + tol) & (p[:, 2] > z0 - tol) & (p[:, 2] < z1 + tol)
    ties = []
    for k, node in enumerate(station_nodes):
        slaves = np.flatnonzero(in_rail & (np.abs(p[:, 0] - p[node, 0]) < tol))
        ties.append(Tie(f"rail{k + 1:02d}", "rbe3", p[node].copy(), slaves, np.ones(len(slaves))))
    return ties


def craig_bampton(cm: ConstrainedModel, n_modes: int) -> CraigBampton:
    """Reduce the constrained (normally free-free) model to boundary DOFs + ``n_modes`` modes.

    Parameters
    ----------
    cm
        Constrained model with the end ties ``left``/``right`` (all their free DOFs are
        boundary DOFs) and rail-station ties (their three translations are boundary DOFs;
        their rotations stay interior).
    n_modes
        Number of fixed-interface modes.
    """
    from .bc import DOF_NAMES, END_NAMES

    labels = []
    bq = []
    for t, tie in enumerate(cm.ties):
        dofs = range(6) if tie.name in END_NAMES else range(3)
        for k in dofs:
            if cm.interface_q[t, k] >= 0:
                bq.append(int(cm.interface_q[t, k]))
                labels.append(f"{tie.name}.{DOF_NAMES[k]}")
    b = np.array(bq, dtype=np.int64)
    mask = np.ones(cm.n_q, dtype=bool)
    mask[b] = False
    i = np.flatnonzero(mask)
    K = cm.K.tocsr()
    M = cm.M.tocsr()
    Kii = K[i][:, i].tocsc()
    Mii = M[i][:, i].tocsc()
    Kib = K[i][:, b].toarray()
    factor = ShiftInvert(Kii, Mii, 0.0)
    Psi = -factor.solve(Kib)
    if n_modes > 0:
        fi = solve_modes(Kii, Mii, n_modes, factor=factor)
        Phi = fi.shapes
        fi_hz = fi.frequencies_hz
    else:
        Phi = np.zeros((len(i), 0))
        fi_hz = np.zeros(0)
    nb, nm = len(b), Phi.shape[1]
    basis = np.zeros((cm.n_q, nb + nm))
    basis[b, np.arange(nb)] = 1.0
    basis[np.ix_(i, np.arange(nb))] = Psi
    basis[np.ix_(i, nb + np.arange(nm))] = Phi
    Kr = basis.T @ (K @ basis)
    Mr = basis.T @ (M @ basis)
    Kr = 0.5 * (Kr + Kr.T)
    Mr = 0.5 * (Mr + Mr.T)
    return CraigBampton(Kr, Mr, basis, b, labels, fi_hz)
