"""Supports and interface ties: RBE2 (rigid) and RBE3 (distributing) ties at the beam ends.

Each end of the beam has one *interface node* (the Adams marker / the paper's mass21
node) at the centroid of the end face, with six DOFs ``ux, uy, uz, rx, ry, rz``, tied to
the end-face nodes of the solid mesh:

* **RBE2** -- the end face moves as a rigid body with the interface node:
  ``u_s = u_m + theta_m x (x_s - x_m)``; the face cannot warp.
* **RBE3** -- the interface node moves with the weighted least-squares rigid fit of the
  face nodes' motion, ``[u_m; theta_m] = N^-1 sum_s w_s B_s^T u_s`` with
  ``B_s = [I, -[r_s]x]`` and ``N = sum_s w_s B_s^T B_s``; the face keeps its flexibility
  (warping is free), no stiffness is added. Weights ``w_s`` are the nodes' shares of the
  end-face area (each face quadrilateral gives a quarter of its area to its corners).

The constraints are eliminated by a sparse transformation ``u = T q`` (master-slave
elimination). For RBE2 the face DOFs are the dependent ones; for RBE3 six face DOFs,
picked by column-pivoted QR, are dependent, so in both cases the interface node's six
DOFs stay independent and supports are applied by removing them from ``q``:

* ``simply_supported`` -- fork supports: ``ux, uy, uz, rx`` fixed at the left end,
  ``uy, uz, rx`` at the right end (bending rotations free, axial motion free at the right);
* ``clamped`` -- all six fixed at both ends;
* ``free_free`` -- nothing fixed (six rigid-body modes).

Point masses and rotary inertias (the mass21 analogue) can be put on the interface nodes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from .assembly import FEModel

__all__ = [
    "Tie",
    "ConstrainedModel",
    "end_ties",
    "constrain",
    "face_weights",
    "SUPPORT_FIXED",
    "SUPPORT_LABELS",
    "DOF_NAMES",
    "END_NAMES",
]

DOF_NAMES = ("ux", "uy", "uz", "rx", "ry", "rz")
#: the two end-interface nodes (ties of :func:`end_ties`), in the order of :data:`SUPPORT_FIXED`'s pairs
END_NAMES = ("left", "right")
Support = Literal["simply_supported", "clamped", "free_free"]
TieKind = Literal["rbe2", "rbe3"]

#: fixed interface DOFs (left end, right end) per support type
SUPPORT_FIXED: dict[str, tuple[tuple[int, ...], tuple[int, ...]]] = {
    "simply_supported": ((0, 1, 2, 3), (1, 2, 3)),
    "clamped": ((0, 1, 2, 3, 4, 5), (0, 1, 2, 3, 4, 5)),
    "free_free": ((), ()),
}

#: the same fixed DOFs by label, ``end.dof`` (``left.ux``, ...): the boundary-DOF names of the
#: Craig-Bampton model and of the modal file, which the reduced models drop for a support
SUPPORT_LABELS: dict[str, tuple[str, ...]] = {
    support: tuple(f"{end}.{DOF_NAMES[k]}" for end, fixed in zip(END_NAMES, ends) for k in fixed)
    for support, ends in SUPPORT_FIXED.items()
}


@dataclass(frozen=True)
class Tie:
    """A tie of one interface node (six DOFs at ``master``) to solid-mesh nodes ``slaves``."""

    name: str
    kind: TieKind
    master: np.ndarray
    slaves: np.ndarray
    weights: np.ndarray


@dataclass(frozen=True)
class ConstrainedModel:
    """The constrained system ``Kq = T^T K T``, ``Mq = T^T M T`` on the independent DOFs ``q``.

    The extended DOF vector is ``[u (fe.n_dofs); 6 DOFs per tie]``; ``T`` maps ``q`` to it.
    ``interface_q[t, k]`` is the position in ``q`` of DOF ``k`` of tie ``t`` (``-1`` if fixed).
    """

    fe: FEModel
    ties: tuple[Tie, ...]
    T: sp.csr_matrix
    K: sp.csr_matrix
    M: sp.csr_matrix
    interface_q: np.ndarray
    fixed: tuple[tuple[int, ...], ...]
    M_ext: sp.csr_matrix

    def rigid_vectors(self, origin: np.ndarray) -> np.ndarray:
        """(n_ext, 6) rigid-body motions of the extended DOFs: unit translations x, y, z and
        unit rotations about x, y, z through ``origin``."""
        n = self.fe.n_dofs
        R = np.zeros((self.T.shape[0], 6))
        r = self.fe.nodes - origin
        for c in range(3):
            R[self.fe.node_dofs[:, c], c] = 1.0
        for a in range(3):
            e = np.zeros(3)
            e[a] = 1.0
            u = np.cross(e, r)
            for c in range(3):
                R[self.fe.node_dofs[:, c], 3 + a] = u[:, c]
        for t, tie in enumerate(self.ties):
            base = n + 6 * t
            rm = tie.master - origin
            for c in range(3):
                R[base + c, c] = 1.0
            for a in range(3):
                e = np.zeros(3)
                e[a] = 1.0
                R[base : base + 3, 3 + a] = np.cross(e, rm)
                R[base + 3 + a, 3 + a] = 1.0
        return R

    @property
    def n_q(self) -> int:
        return int(self.K.shape[0])

    def expand(self, q: np.ndarray) -> np.ndarray:
        """Extended DOF vector(s) ``T q``."""
        return self.T @ q

    def node_displacements(self, q: np.ndarray) -> np.ndarray:
        """Displacements ``(n_nodes, 3)`` (or ``(n_nodes, 3, n_vec)``) of the basis nodes."""
        u = self.T @ q
        n = self.fe.n_dofs
        return u[:n].reshape((-1, 3) + u.shape[1:])


def face_weights(fe: FEModel, face_nodes: np.ndarray, x_face: float) -> np.ndarray:
    """Area weights of the nodes of the cross-section at ``x_face`` (an end face or any
    mesh station): each face quadrilateral gives one eighth of its area to each of its
    eight serendipity nodes (four corners, four edge midpoints); the weights add up to the
    section area."""
    pts = fe.mesh.points
    hexes = fe.mesh.hexes
    on = np.isclose(pts[:, 0], x_face, atol=1e-9 * max(1.0, fe.mesh.span))
    weights = np.zeros(len(fe.nodes))
    lookup = {tuple(np.round(p, 9)): i for i, p in zip(face_nodes, fe.nodes[face_nodes])}
    for h in hexes:
        f = [v for v in h if on[v]]
        if len(f) != 4:
            continue
        c = pts[f]
        area = (np.ptp(c[:, 1])) * (np.ptp(c[:, 2]))
        ring = list(f)
        corners = c
        # the four edge midpoints of this face
        mids = [(corners[a] + corners[b]) / 2 for a in range(4) for b in range(a + 1, 4)]
        for v in ring:
            weights[v] += area / 8
        for m in mids:
            idx = lookup.get(tuple(np.round(m, 9)))
            if idx is not None:
                weights[idx] += area / 8
    return weights[face_nodes]


def end_ties(fe: FEModel, kind: TieKind, centroid_yz: tuple[float, float]) -> tuple[Tie, Tie]:
    """RBE2 or RBE3 ties of the two end faces to interface nodes at the face centroids."""
    x = fe.nodes[:, 0]
    tol = 1e-9 * max(1.0, fe.mesh.span)
    ties = []
    for name, xf in zip(END_NAMES, (0.0, fe.mesh.span)):
        slaves = np.flatnonzero(np.abs(x - xf) < tol)
        w = face_weights(fe, slaves, xf)
        if not np.isclose(w.sum(), fe.mesh.volume() / fe.mesh.span, rtol=1e-6):
            raise RuntimeError("end-face weights do not add up to the section area")
        ties.append(Tie(name, kind, np.array([xf, centroid_yz[0], centroid_yz[1]]), slaves, w))
    return ties[0], ties[1]


def _skew(r: np.ndarray) -> np.ndarray:
    """Skew matrices ``[r]x`` of shape (n, 3, 3)."""
    s = np.zeros(r.shape[:-1] + (3, 3))
    s[..., 0, 1], s[..., 0, 2] = -r[..., 2], r[..., 1]
    s[..., 1, 0], s[..., 1, 2] = r[..., 2], -r[..., 0]
    s[..., 2, 0], s[..., 2, 1] = -r[..., 1], r[..., 0]
    return s


def rbe3_matrix(tie: Tie, nodes: np.ndarray) -> np.ndarray:
    """``C`` (6 x 3 n_slaves): ``[u_m; theta_m] = C u_slaves`` for an RBE3 tie."""
    r = nodes[tie.slaves] - tie.master
    B = np.concatenate([np.broadcast_to(np.eye(3), (len(r), 3, 3)), -_skew(r)], axis=2)  # (n, 3, 6)
    w = tie.weights
    N = np.einsum("n,nia,nib->ab", w, B, B)
    rhs = np.transpose(B, (0, 2, 1)) * w[:, None, None]  # (n, 6, 3)
    return np.linalg.solve(N, rhs.transpose(1, 0, 2).reshape(6, -1))


def constrain(
    fe: FEModel,
    ties: tuple[Tie, ...],
    fixed: tuple[tuple[int, ...], ...],
    point_mass: float = 0.0,
    point_inertia: float = 0.0,
) -> ConstrainedModel:
    """Eliminate the ties and fixed interface DOFs: ``u = T q``.

    Parameters
    ----------
    fe
        Assembled model.
    ties
        Interface ties (disjoint slave sets).
    fixed
        Per tie, the interface DOF indices (0..5 = ux..rz) held at zero.
    point_mass, point_inertia
        Point mass [kg] and rotary inertia about each axis [kg m^2] on every interface node.
    """
    n = fe.n_dofs
    n_ext = n + 6 * len(ties)
    dep_rows: list[np.ndarray] = []  # dependent dof index
    dep_cols: list[np.ndarray] = []  # (n_dep, n_terms) independent dofs
    dep_vals: list[np.ndarray] = []
    is_dep = np.zeros(n_ext, dtype=bool)
    for t, tie in enumerate(ties):
        mdofs = n + 6 * t + np.arange(6)
        sdofs = fe.node_dofs[tie.slaves]  # (ns, 3)
        if tie.kind == "rbe2":
            r = fe.nodes[tie.slaves] - tie.master
            coef = np.concatenate([np.broadcast_to(np.eye(3), (len(r), 3, 3)), -_skew(r)], axis=2)  # (ns,3,6)
            dep_rows.append(sdofs.ravel())
            dep_cols.append(np.broadcast_to(mdofs, (sdofs.size, 6)))
            dep_vals.append(coef.reshape(-1, 6))
        elif tie.kind == "rbe3":
            C = rbe3_matrix(tie, fe.nodes)  # (6, 3ns); u_m = C u_s
            flat = sdofs.ravel()
            _, _, piv = sla.qr(C, mode="economic", pivoting=True)
            d = piv[:6]
            i = np.setdiff1d(np.arange(C.shape[1]), d)
            Cd_inv = np.linalg.inv(C[:, d])
            # u_d = Cd^-1 (u_m - C_i u_i)
            coef_m = Cd_inv
            coef_i = -Cd_inv @ C[:, i]
            dep_rows.append(flat[d])
            dep_cols.append(
                np.concatenate([np.broadcast_to(mdofs, (6, 6)), np.broadcast_to(flat[i], (6, len(i)))], axis=1)
            )
            dep_vals.append(np.concatenate([coef_m, coef_i], axis=1))
        else:
            raise ValueError(f"unknown tie kind {tie.kind!r}")
        is_dep[dep_rows[-1]] = True
    fixed_mask = np.zeros(n_ext, dtype=bool)
    for t, dofs in enumerate(fixed):
        fixed_mask[[n + 6 * t + k for k in dofs]] = True
    free = np.flatnonzero(~is_dep & ~fixed_mask)
    col_of = np.full(n_ext, -1, dtype=np.int64)
    col_of[free] = np.arange(len(free))
    rows = [free]
    cols = [np.arange(len(free))]
    vals = [np.ones(len(free))]
    for r, c, v in zip(dep_rows, dep_cols, dep_vals):
        if np.any(is_dep[c]):
            raise ValueError("ties overlap: a dependent DOF appears on the right-hand side")
        rr = np.broadcast_to(r[:, None], c.shape)
        cc = col_of[c]
        keep = cc >= 0
        rows.append(rr[keep])
        cols.append(cc[keep])
        vals.append(v[keep])
    T = sp.coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n_ext, len(free))
    ).tocsr()
    pad = sp.csr_matrix((6 * len(ties), 6 * len(ties)))
    K_ext = sp.block_diag([fe.K, pad], format="csr")
    m_int = np.tile([point_mass] * 3 + [point_inertia] * 3, len(ties))
    M_ext = sp.block_diag([fe.M, sp.diags(m_int)], format="csr")
    Kq = (T.T @ K_ext @ T).tocsr()
    Mq = (T.T @ M_ext @ T).tocsr()
    Kq = ((Kq + Kq.T) * 0.5).tocsr()
    Mq = ((Mq + Mq.T) * 0.5).tocsr()
    interface_q = col_of[n:].reshape(len(ties), 6)
    return ConstrainedModel(fe, tuple(ties), T, Kq, Mq, interface_q, tuple(tuple(f) for f in fixed), M_ext)
