"""A flexible cart beam for the multibody model, read from the open modal file.

The modal file (:mod:`spreadsim.fem.modalfile`) holds the Craig-Bampton (CB) reduction of
the *free* beam: boundary DOFs (six per end interface node, three per rail station) and
fixed-interface modes, with the basis shapes at the mesh vertices. The supports are
applied here exactly as the FE stage does for its supported frequencies: the support
DOFs are deleted from the reduced model. What remains has no rigid-body motion, so it is
a valid deformation basis of a floating frame of reference (FFRF) body whose frame is
the beam's support frame.

The FFRF inertia invariants (total mass, centre of mass, rigid inertia and the
rigid-flexible coupling integrals) are computed with the vertex masses lumped from the
hexahedra (``rho * volume / 8`` per vertex); the flexible block uses the consistent
reduced mass and stiffness of the modal file.
"""

from __future__ import annotations

import bisect
import dataclasses
import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from spreadsim.errors import InputFileError, SpreadsimError
from spreadsim.fem.bc import SUPPORT_LABELS
from spreadsim.fem.modalfile import read_modal_file

__all__ = ["FlexibleBeam", "load_flexible_beam", "truncate_beam", "BEAM_SUPPORTS", "von_mises", "skew_rows"]

#: supports a beam of the multibody model can have (a free-free beam needs one: the cart
#: frame is its support); the boundary DOFs each deletes are :data:`spreadsim.fem.bc.SUPPORT_LABELS`
BEAM_SUPPORTS = ("simply_supported", "clamped")


def von_mises(s: np.ndarray) -> np.ndarray:
    """Von Mises stress of Voigt stresses ``s[..., 6]`` (xx yy zz yz xz xy) [Pa]."""
    return np.sqrt(
        0.5 * ((s[..., 0] - s[..., 1]) ** 2 + (s[..., 1] - s[..., 2]) ** 2 + (s[..., 2] - s[..., 0]) ** 2)
        + 3.0 * (s[..., 3] ** 2 + s[..., 4] ** 2 + s[..., 5] ** 2)
    )


@dataclass(frozen=True)
class FlexibleBeam:
    """One supported cart beam, ready for an exudyn ``ObjectFFRFreducedOrder``.

    Attributes
    ----------
    nodes : (n, 3)
        Vertex positions in the beam frame (x along the span from the left support,
        y lateral from the web plane, z up from the bottom flange) [m]; ``elements``
        (n_e, 8) the hexahedra's vertices.
    mode_basis : (3 n, n_q)
        Displacements of the vertices per reduced coordinate (node-major x, y, z).
    K, M : (n_q, n_q)
        Reduced stiffness [N/m, ...] and consistent mass of the supported beam.
    labels : tuple of str
        Name of each reduced coordinate (boundary label or ``mode01`` ...).
    node_mass : (n,)
        Lumped vertex masses [kg].
    rail_nodes : (n_r, n_s)
        Vertices on the rail top centre line (``n_s = 1``) or on the two vertex lines
        symmetric about it (``n_s = 2``, averaged), per station sorted by x; ``rail_x``
        the station positions [m].
    span, rail_y, rail_z : float
        Span and rail line position in the beam frame [m].
    frequencies_hz : (n_f,)
        Supported normal-mode frequencies of the FE stage; ``mode_classes`` their kind
        (``vertical_bending``, ``lateral_bending``, ``torsion``, ...).
    mode_shapes : (n, 3, n_f)
        Supported normal modes at the vertices. ``cb_stress`` (n_e, 6, n_q): element-centroid
        stresses of each reduced coordinate (stress recovery); ``element_centroids`` (n_e, 3).
    yield_strength : float
        Material yield strength [Pa].
    path : str
        Modal file the beam was read from.
    """

    nodes: np.ndarray
    elements: np.ndarray
    mode_basis: np.ndarray
    K: np.ndarray
    M: np.ndarray
    labels: tuple[str, ...]
    node_mass: np.ndarray
    rail_nodes: np.ndarray
    rail_x: np.ndarray
    span: float
    rail_y: float
    rail_z: float
    frequencies_hz: np.ndarray
    mode_classes: tuple[str, ...]
    mode_shapes: np.ndarray
    cb_stress: np.ndarray
    element_centroids: np.ndarray
    yield_strength: float
    path: str

    @property
    def n_q(self) -> int:
        """Number of reduced (flexible) coordinates."""
        return int(self.K.shape[0])

    def damping_beta(self, zeta: float) -> float:
        """Stiffness-proportional damping factor [s] giving ratio ``zeta`` in the first
        vertical bending mode (higher modes are damped more)."""
        f1 = next(
            (f for f, c in zip(self.frequencies_hz, self.mode_classes) if c == "vertical_bending"),
            self.frequencies_hz[0],
        )
        return 2.0 * zeta / (2.0 * math.pi * float(f1))

    @property
    def mass(self) -> float:
        """Total beam mass [kg]."""
        return float(self.node_mass.sum())

    def rail_weights(self, x: float) -> tuple[np.ndarray, np.ndarray]:
        """Rail-line vertices of the two stations around ``x`` and their weights
        (linear interpolation along x, summing to one)."""
        k, w = self._station_interval(x)
        n_s = self.rail_nodes.shape[1]
        nodes = self.rail_nodes[k : k + 2].reshape(-1)
        weights = np.repeat([1.0 - w, w], n_s) / n_s
        return nodes, weights

    def _station_interval(self, x: float) -> tuple[int, float]:
        """Index ``k`` of the rail stations ``k, k + 1`` around ``x`` and the weight of
        station ``k + 1`` (clipped to the rail's ends)."""
        xs = self._rail_x_list
        # scalar bisection: called for every wheel before every step
        k = min(max(bisect.bisect_left(xs, x) - 1, 0), len(xs) - 2)
        return k, min(max((x - xs[k]) / (xs[k + 1] - xs[k]), 0.0), 1.0)

    @functools.cached_property
    def _rail_x_list(self) -> list[float]:
        return [float(v) for v in self.rail_x]

    def rail_marker(self, x: float) -> tuple[int, list[int], list[float]]:
        """What the wheel's rail marker needs at ``x``: the station interval ``k``, the
        :attr:`marker_nodes` indices of its rail-line vertices and their weights (as
        :meth:`rail_weights`, in plain Python numbers: this runs for every wheel before
        every step)."""
        k, w = self._station_interval(x)
        n_s = self.rail_nodes.shape[1]
        return k, self._station_marker_indices[k], [(1.0 - w) / n_s] * n_s + [w / n_s] * n_s

    @functools.cached_property
    def _station_marker_indices(self) -> list[list[int]]:
        return [
            [int(i) for i in self.marker_index(self.rail_nodes[k : k + 2].reshape(-1))]
            for k in range(len(self.rail_x) - 1)
        ]

    @functools.cached_property
    def marker_nodes(self) -> np.ndarray:
        """Vertices handed to exudyn as the FFRF body's mesh nodes: the rail-line vertices.

        The inertia invariants are computed here from the whole mesh and passed
        explicitly, so exudyn needs the mode basis only where markers sit; keeping the
        rest of the mesh out of the body makes each evaluation cheaper.
        """
        return np.unique(self.rail_nodes.reshape(-1))

    def marker_basis(self) -> tuple[np.ndarray, np.ndarray]:
        """Mode basis rows (3 per node) and reference positions of :attr:`marker_nodes`."""
        idx = self.marker_nodes
        rows = (3 * idx[:, None] + np.arange(3)).reshape(-1)
        return self.mode_basis[rows], self.nodes[idx]

    def marker_index(self, nodes: np.ndarray) -> np.ndarray:
        """Positions of mesh vertices ``nodes`` among :attr:`marker_nodes`."""
        return np.searchsorted(self.marker_nodes, nodes)

    def rail_uz(self, q: np.ndarray) -> np.ndarray:
        """Vertical displacement [m] of the rail line at each station, ``(..., n_stations)``."""
        uz = self.mode_basis[3 * self.rail_nodes + 2].mean(axis=1)  # (n_st, n_q)
        return np.asarray(q) @ uz.T

    def rail_deflection(self, q: np.ndarray, x: float) -> np.ndarray:
        """Vertical rail deflection [m] at position ``x`` for reduced coordinates ``q`` (..., n_q)."""
        nodes, w = self.rail_weights(x)
        return np.asarray(q) @ (w @ self.mode_basis[3 * nodes + 2])

    def stress_recovery_matrix(self) -> np.ndarray:
        """Matrix ``S`` (n_e * 6, n_q) mapping reduced coordinates to element-centroid
        stresses (Voigt xx yy zz yz xz xy) [Pa], from the modal file's CB modal stresses."""
        return self.cb_stress.reshape(-1, self.cb_stress.shape[2])

    # ------------------------------------------------------------------ FFRF invariants
    def ffrf_invariants(self) -> dict[str, np.ndarray | float]:
        """Inertia terms of exudyn's ``ObjectFFRFreducedOrder`` (lumped vertex masses)."""
        return self._invariants

    @functools.cached_property
    def _invariants(self) -> dict[str, np.ndarray | float]:
        # computed once per beam: every model build (each point of a frequency map) needs them
        n = self.nodes.shape[0]
        m3 = np.repeat(self.node_mass, 3)
        psi = self.mode_basis
        x_ref = self.nodes.reshape(-1)
        x_tilde = skew_rows(x_ref[:, None])  # (3n, 3)
        psi_tilde = skew_rows(psi)  # (3n, 3 n_q)
        phit = np.kron(np.ones(n), np.eye(3)).T  # (3n, 3)
        mass = float(self.node_mass.sum())
        mpsi = m3[:, None] * psi
        mpsit = m3[:, None] * psi_tilde
        return {
            "mass": mass,
            "inertia": x_tilde.T @ (m3[:, None] * x_tilde),
            "centerOfMass": (phit.T @ (m3 * x_ref)) / mass,
            "mPsiTildePsi": psi_tilde.T @ mpsi,
            "mPsiTildePsiTilde": psi_tilde.T @ mpsit,
            "mPhitTPsi": phit.T @ mpsi,
            "mPhitTPsiTilde": phit.T @ mpsit,
            "mXRefTildePsi": x_tilde.T @ mpsi,
            "mXRefTildePsiTilde": x_tilde.T @ mpsit,
        }

    def reference_inertia(self) -> np.ndarray:
        """Constant mass matrix of the beam over (frame translation, frame rotation, modal
        coordinates), ``(6 + n_q, 6 + n_q)``: the FFRF mass matrix at the undeformed,
        unrotated reference configuration.

        With frame velocity ``v``, angular velocity ``w`` and vertex ``i`` at ``x_i + Psi_i q``,
        the vertex velocity is ``v - x~_i w + Psi_i q'`` at ``q = 0``, so the blocks are
        ``m I``, ``-m c~`` (translation-rotation), ``sum m_i Psi_i`` (translation-modal),
        ``sum m_i x~_i^T x~_i`` (rotation), ``sum m_i x~_i Psi_i`` (rotation-modal) with the
        lumped vertex masses of :meth:`ffrf_invariants`, and the modal file's consistent
        reduced mass for the modal block. What the constant matrix leaves out is the
        dependence of the inertia on the deflection and the frame rotation and the quadratic
        velocity terms: products of small quantities for a beam riding on a cart that only
        bounces and pitches (docs/multibody.md, "Beam formulations").
        """
        inv = self.ffrf_invariants()
        mass = float(inv["mass"])
        com = np.asarray(inv["centerOfMass"], dtype=float)
        com_tilde = np.array([[0.0, -com[2], com[1]], [com[2], 0.0, -com[0]], [-com[1], com[0], 0.0]])
        n = 6 + self.n_q
        out = np.zeros((n, n))
        out[:3, :3] = mass * np.eye(3)
        out[:3, 3:6] = -mass * com_tilde
        out[3:6, :3] = out[:3, 3:6].T
        out[3:6, 3:6] = inv["inertia"]
        out[:3, 6:] = inv["mPhitTPsi"]
        out[3:6, 6:] = -np.asarray(inv["mXRefTildePsi"])
        out[6:, :6] = out[:6, 6:].T
        out[6:, 6:] = self.M
        return _symmetric(out)

    def reference_gravity(self, gravity: np.ndarray) -> np.ndarray:
        """Generalized weight over (frame translation, frame rotation about the frame origin,
        modal coordinates) for the acceleration of gravity ``gravity`` (3,) [m/s²], in the
        unrotated frame: ``(m g, m c x g, sum_i Psi_i^T m_i g)`` [N, N m, N]."""
        g = np.asarray(gravity, dtype=float)
        inv = self.ffrf_invariants()
        mass = float(inv["mass"])
        com = np.asarray(inv["centerOfMass"], dtype=float)
        modal = np.asarray(inv["mPhitTPsi"]).T @ g
        return np.concatenate([mass * g, mass * np.cross(com, g), modal])


def skew_rows(a: np.ndarray) -> np.ndarray:
    """Skew (cross-product) matrices of node vectors: ``a`` (3 n, m) holds m columns of n
    stacked 3-vectors; returns (3 n, 3 m) whose block (i, j) is ``v~`` of node i's vector
    in column j (``v~ w = v x w``), the layout of exudyn's ``ComputeSkewMatrix``."""
    n, m = a.shape[0] // 3, a.shape[1]
    v = a.reshape(n, 3, m)
    out = np.zeros((n, 3, m, 3))
    out[:, 0, :, 1], out[:, 0, :, 2] = -v[:, 2], v[:, 1]
    out[:, 1, :, 0], out[:, 1, :, 2] = v[:, 2], -v[:, 0]
    out[:, 2, :, 0], out[:, 2, :, 1] = -v[:, 1], v[:, 0]
    return out.reshape(3 * n, 3 * m)


def _element_volumes(nodes: np.ndarray, elements: np.ndarray) -> np.ndarray:
    """Volumes of 8-node hexahedra (vertex order of gmsh/VTK) by 5-tetrahedra splitting."""
    p = nodes[elements]  # (n_e, 8, 3)
    tets = ((0, 1, 3, 4), (1, 2, 3, 6), (1, 4, 5, 6), (3, 4, 6, 7), (1, 3, 4, 6))
    vol = np.zeros(len(elements))
    for a, b, c, d in tets:
        vol += np.abs(np.einsum("ij,ij->i", p[:, b] - p[:, a], np.cross(p[:, c] - p[:, a], p[:, d] - p[:, a]))) / 6.0
    return vol


def load_flexible_beam(path: str | Path, support: str = "simply_supported") -> FlexibleBeam:
    """Read a modal file and apply the beam supports to its Craig-Bampton model.

    Parameters
    ----------
    path
        Modal file written by the FE stage (``beam_modal.npz``).
    support
        ``"simply_supported"`` or ``"clamped"`` (a free-free beam needs a support in
        the multibody model; the cart frame is its support).

    Raises
    ------
    InputFileError
        When the file is no valid modal file (:func:`~spreadsim.fem.modalfile.read_modal_file`),
        or it lacks what this model takes from it: the support's boundary DOFs, the
        Craig-Bampton modal stresses, a regular rail line of vertices, or a stiffness
        without rigid-body motion once the support is applied.
    """
    if support not in BEAM_SUPPORTS:
        raise SpreadsimError(
            f"multibody: beam support {support!r} not supported here; use one of {', '.join(BEAM_SUPPORTS)}"
        )
    d = read_modal_file(path)
    labels = [str(s) for s in d["boundary_labels"]]
    n_red = d["reduced_stiffness"].shape[0]
    all_labels = labels + [f"mode{k + 1:02d}" for k in range(n_red - len(labels))]
    drop = set(SUPPORT_LABELS[support])
    missing = drop - set(labels)
    if missing:
        raise InputFileError(path, f"boundary DOFs {sorted(missing)} missing; cannot apply the {support} support")
    if "cb_modal_stress" not in d:
        raise InputFileError(path, "no cb_modal_stress entry: the multibody model recovers its stresses from it")
    keep = np.array([k for k, name in enumerate(all_labels) if name not in drop])
    nodes = np.asarray(d["nodes"], dtype=float)
    elements = np.asarray(d["elements"], dtype=np.int64)
    rho = float(d["material"]["rho"])
    vol = _element_volumes(nodes, elements)
    node_mass = np.zeros(len(nodes))
    np.add.at(node_mass, elements.reshape(-1), np.repeat(rho * vol / 8.0, 8))
    shapes = np.asarray(d["cb_shapes"], dtype=float)[:, :, keep]
    basis = shapes.reshape(-1, len(keep))
    model = d["model"]
    rail_y = float(model["rail_line"]["y_m"])
    rail_z = float(model["rail_line"]["z_m"])
    scale = max(1.0, float(np.ptp(nodes[:, 0])))
    tol = 1e-7 * scale
    top = np.flatnonzero(np.abs(nodes[:, 2] - rail_z) < tol)
    if top.size == 0:
        raise InputFileError(path, f"no mesh vertex on the rail line (model rail_line z_m = {rail_z:g} m)")
    dy = np.abs(nodes[top, 1] - rail_y)
    rail = top[dy < dy.min() + tol]  # the rail top centre line, or the two vertex lines beside it
    xs = np.unique(np.round(nodes[rail, 0] / tol) * tol)
    if len(xs) < 2:
        raise InputFileError(path, "fewer than two stations on the rail line")
    per_station = len(rail) // len(xs)
    if per_station * len(xs) != len(rail):
        raise InputFileError(path, "irregular vertex lines along the rail")
    rail = rail[np.lexsort((nodes[rail, 1], nodes[rail, 0]))].reshape(len(xs), per_station)
    K = np.asarray(d["reduced_stiffness"], dtype=float)[np.ix_(keep, keep)]
    M = np.asarray(d["reduced_mass"], dtype=float)[np.ix_(keep, keep)]
    try:
        np.linalg.cholesky(_symmetric(K))
    except np.linalg.LinAlgError:
        raise InputFileError(
            path, f"reduced_stiffness with the {support} support applied still allows rigid-body motion"
        ) from None
    return FlexibleBeam(
        nodes=nodes,
        elements=elements,
        mode_basis=basis,
        K=_symmetric(K),
        M=_symmetric(M),
        labels=tuple(all_labels[k] for k in keep),
        node_mass=node_mass,
        rail_nodes=rail,
        rail_x=nodes[rail[:, 0], 0],
        span=float(model["span_m"]),
        rail_y=rail_y,
        rail_z=rail_z,
        frequencies_hz=np.asarray(d["frequencies_hz"], dtype=float),
        mode_classes=tuple(str(c) for c in d["mode_classes"]),
        mode_shapes=np.asarray(d["mode_shapes"], dtype=float),
        cb_stress=np.asarray(d["cb_modal_stress"], dtype=float)[:, :, keep],
        element_centroids=nodes[elements].mean(axis=1),
        yield_strength=float(d["material"]["yield_strength"]),
        path=str(path),
    )


def truncate_beam(
    beam: FlexibleBeam, n_modes: int, static_directions: str = "yz", static_tolerance: float = 0.0
) -> FlexibleBeam:
    """The beam on a smaller basis: its lowest normal modes plus the rail stations' static
    correction (modal truncation augmentation).

    The kept basis spans the ``n_modes`` lowest normal modes of the supported beam and
    residual static deflections ``K⁻¹f − Σ φᵢφᵢᵀf/ωᵢ²`` of unit loads ``f`` at the rail
    stations in each of ``static_directions`` (the loads the wheels put on the rail). The
    residuals are ordered by their strain energy (an SVD in the stiffness metric) and as
    many are kept as it takes for the static compliance ``fᵀK⁻¹f`` at every station and
    direction to be within ``static_tolerance`` of the full basis (0: all of them, exact to
    round-off; the wheels' interpolation between stations is linear in those loads). The
    kept modes' frequencies are unchanged; what is lost is the dynamics of the dropped
    modes above the kept ones. The basis is returned mass-orthonormal with a diagonal
    stiffness, coordinates named ``mode01 ...`` in order of frequency.

    Parameters
    ----------
    beam
        Beam on the modal file's full (Craig-Bampton) basis.
    n_modes
        Normal modes kept, ``1 <= n_modes``; 0 returns ``beam`` unchanged.
    static_directions
        Any of ``"x"``, ``"y"``, ``"z"`` (rail-station load directions of the static
        correction); ``""`` for pure modal truncation.
    static_tolerance
        Largest relative shortfall of the static compliance at a rail station allowed,
        ``0 <= static_tolerance < 1``.
    """
    import scipy.linalg as sla

    if n_modes == 0:
        return beam
    if n_modes < 0 or n_modes > beam.n_q:
        raise SpreadsimError(f"multibody.beam_modes must be 0 (full basis) or 1..{beam.n_q}, got {n_modes}")
    bad = set(static_directions) - set("xyz")
    if bad:
        raise SpreadsimError(
            f"multibody.beam_static_correction: directions must be from 'xyz', got {static_directions!r}"
        )
    if not 0.0 <= static_tolerance < 1.0:
        raise SpreadsimError(f"multibody.beam_static_tolerance must be in [0, 1), got {static_tolerance:g}")
    K, M = beam.K, beam.M
    omega2, phi = sla.eigh(K, M)
    kept = phi[:, :n_modes]
    basis = kept
    if static_directions:
        loads = np.hstack(
            [
                beam.mode_basis[3 * beam.rail_nodes + "xyz".index(d)].mean(axis=1).T
                for d in sorted(set(static_directions))
            ]
        )
        residual = np.linalg.solve(K, loads) - kept @ ((kept.T @ loads) / omega2[:n_modes, None])
        # in the stiffness metric the residuals are orthogonal to the kept modes; their
        # SVD there orders them by strain energy and gives independent directions
        chol = np.linalg.cholesky(K)
        u, sv, _ = np.linalg.svd(chol.T @ residual, full_matrices=False)
        rank = int(np.sum(sv > 1e-9 * sv[0])) if len(sv) and sv[0] > 0 else 0
        directions = np.linalg.solve(chol.T, u[:, :rank])  # K-orthonormal residual shapes
        exact = np.einsum("ij,ij->j", loads, np.linalg.solve(K, loads))

        def shortfall(r: int) -> float:
            t = np.hstack([kept, directions[:, :r]])
            g = t.T @ loads
            reduced = np.einsum("ij,ij->j", g, np.linalg.solve(t.T @ K @ t, g))
            return float(np.max(1.0 - reduced / exact))

        lo, hi = 0, rank  # the compliance grows with every added shape: bisect the count
        while lo < hi:
            mid = (lo + hi) // 2
            if shortfall(mid) <= static_tolerance:
                hi = mid
            else:
                lo = mid + 1
        basis = np.hstack([kept, directions[:, :lo]])
    # diagonalize within the kept space, so that coordinates are modes of the reduced beam
    _, q = sla.eigh(basis.T @ K @ basis, basis.T @ M @ basis)
    t = basis @ q
    return dataclasses.replace(
        beam,
        mode_basis=beam.mode_basis @ t,
        K=_symmetric(t.T @ K @ t),
        M=_symmetric(t.T @ M @ t),
        labels=tuple(f"mode{k + 1:02d}" for k in range(t.shape[1])),
        cb_stress=beam.cb_stress @ t,
    )


def _symmetric(a: np.ndarray) -> np.ndarray:
    return 0.5 * (a + a.T)
