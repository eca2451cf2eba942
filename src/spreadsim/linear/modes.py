"""Modes of a linear second-order system: complex (damped) and normal (undamped).

The damped modes are the eigenpairs of the first-order state matrix

    A = [[0, I], [−M⁻¹K, −M⁻¹C]],

listed once per conjugate pair (``Im λ > 0``) plus every real eigenvalue (rigid-body
and overdamped motions). Their natural frequency is ``|λ|/2π`` and their damping
ratio ``−Re λ/|λ|``, as Adams/Vibration reports them. The normal modes of ``(K, M)``
give the modal effective masses, which need real, mass-normalized shapes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .system import SecondOrderSystem

__all__ = [
    "DampedModes",
    "NormalModes",
    "damped_modes",
    "normal_modes",
    "state_matrix",
    "classify",
    "COORDINATE_LABELS",
]

#: label of a mode by the coordinate that holds most of its kinetic energy
COORDINATE_LABELS = {
    "x": "trolley travel X",
    "y": "cart travel Y",
    "theta_x": "sway X",
    "theta_y": "sway Y",
    "l": "hopper bounce",
    "z": "beam bounce",
    "theta_M": "trolley roll",
    # multibody model (Cartesian point-mass hopper, 6-DOF trolley)
    "hopper.x": "sway X",
    "hopper.y": "sway Y",
    "hopper.z": "hopper bounce",
    "trolley.x": "trolley travel X",
    "trolley.y": "trolley lateral",
    "trolley.z": "trolley bounce",
    "trolley.rx": "trolley roll",
    "trolley.ry": "trolley pitch",
    "trolley.rz": "trolley yaw",
    "cart.x": "cart lateral X",
    "cart.y": "cart travel Y",
    "cart.z": "cart bounce",
    "cart.rx": "cart roll",
    "cart.ry": "cart pitch",
    "cart.rz": "cart yaw",
}

#: label of a mode whose dominant coordinate name starts with this prefix
PREFIX_LABELS = {"motor": "drive line", "beam": "beam mode", "slosh": "slosh", "wheel": "trolley wheel spin"}

#: eigenvalues below this fraction of the largest |λ| count as rigid-body (zero) modes
RIGID_TOLERANCE = 1e-9


def state_matrix(system: SecondOrderSystem) -> np.ndarray:
    """First-order state matrix ``A`` of ``s = [q, q̇]``."""
    n = system.n
    minv_k = np.linalg.solve(system.M, system.K)
    minv_c = np.linalg.solve(system.M, system.C)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-minv_k, -minv_c]])


def _energy_weights(system: SecondOrderSystem, shape: np.ndarray) -> np.ndarray:
    w = np.abs(shape) ** 2 * np.diag(system.M)
    total = w.sum()
    return w / total if total > 0 else w


def classify(system: SecondOrderSystem, shape: np.ndarray, kind: str) -> str:
    """Label of a mode from its dominant coordinate (by kinetic-energy weight)."""
    weights = _energy_weights(system, shape)
    name = system.coordinates[int(np.argmax(weights))]
    label = COORDINATE_LABELS.get(name)
    if label is None:
        label = next((v for k, v in PREFIX_LABELS.items() if name.startswith(k)), f"{name} dominant")
    if kind == "rigid body":
        return f"rigid body ({label})"
    if kind == "overdamped":
        return f"overdamped ({label})"
    return label


def _normalize(shape: np.ndarray) -> np.ndarray:
    k = int(np.argmax(np.abs(shape)))
    return shape / shape[k]


@dataclass(frozen=True)
class DampedModes:
    """Complex modes, ordered by natural frequency.

    Attributes
    ----------
    eigenvalues : (n_m,) complex
        ``λ`` [1/s]: one of each conjugate pair (``Im λ > 0``) and all real ones.
    frequencies_hz, damping_ratios, damped_frequencies_hz : (n_m,) float
        ``|λ|/2π`` [Hz], ``−Re λ/|λ|`` [-] (0 for rigid-body modes), ``Im λ/2π`` [Hz].
    kinds : tuple of str
        ``"oscillatory"``, ``"overdamped"`` or ``"rigid body"``.
    labels : tuple of str
        Physical description (sway X, beam bounce, ...).
    shapes : (n, n_m) complex
        Displacement part of each eigenvector, largest entry scaled to 1.
    state_vectors, state_inverse : (2n, 2n) complex
        All right eigenvectors ``V`` of ``A`` and their duals ``U`` (``U V = I``, i.e.
        ``V⁻¹``, on every non-defective eigenvalue cluster), for modal decompositions.
    state_eigenvalues : (2n,) complex
        All eigenvalues of ``A`` in the order of ``V``'s columns.
    members : tuple of tuple of int
        Columns of ``V`` that make up each listed mode (a conjugate pair, or one).
    condition : float
        Condition number of ``V``; large values mean (nearly) defective modes.
    defective : tuple of int
        Listed modes in a defective eigenvalue cluster (a Jordan block, e.g. the double
        zero eigenvalue of a free axis without damping); they have no modal
        decomposition of their own.
    """

    eigenvalues: np.ndarray
    frequencies_hz: np.ndarray
    damping_ratios: np.ndarray
    damped_frequencies_hz: np.ndarray
    kinds: tuple[str, ...]
    labels: tuple[str, ...]
    shapes: np.ndarray
    state_vectors: np.ndarray
    state_inverse: np.ndarray
    state_eigenvalues: np.ndarray
    members: tuple[tuple[int, ...], ...]
    condition: float
    defective: tuple[int, ...] = ()

    @property
    def oscillatory(self) -> np.ndarray:
        """Indices of the oscillatory modes."""
        return np.array([i for i, k in enumerate(self.kinds) if k == "oscillatory"], dtype=int)


def _dual_vectors(lam: np.ndarray, V: np.ndarray, W: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``U`` with ``U V = I`` on every non-defective eigenvalue cluster.

    For a cluster of equal eigenvalues ``c`` (a repeated, semisimple eigenvalue such
    as two sway modes of one frequency, or a simple one) ``U_c = (W_cᴴ V_c)⁻¹ W_cᴴ``
    from the left eigenvectors ``W`` — equal to the rows of ``V⁻¹`` but computed per
    cluster, so that one defective cluster does not spoil the others. A defective
    cluster (a Jordan block: the double zero eigenvalue of a free, undamped axis) has
    a singular ``W_cᴴ V_c``; its columns are flagged in the returned mask and get
    zero rows.
    """
    m = len(lam)
    U = np.zeros((m, m), dtype=complex)
    defective = np.zeros(m, dtype=bool)
    done = np.zeros(m, dtype=bool)
    for i in range(m):
        if done[i]:
            continue
        cluster = np.nonzero(~done & (np.abs(lam - lam[i]) <= tol))[0]
        done[cluster] = True
        G = W[:, cluster].conj().T @ V[:, cluster]
        # unit-norm eigenvectors: a well-posed cluster has W_cᴴ V_c of order one
        if np.linalg.svd(G, compute_uv=False).min() < 1e-8:
            defective[cluster] = True
            continue
        U[cluster] = np.linalg.solve(G, W[:, cluster].conj().T)
    return U, defective


def damped_modes(system: SecondOrderSystem) -> DampedModes:
    """Complex modes of ``system`` (eigen-decomposition of the state matrix)."""
    n = system.n
    A = state_matrix(system)
    lam, W, V = scipy.linalg.eig(A, left=True, right=True)
    scale = max(float(np.max(np.abs(lam))), 1e-300)
    lam = np.where(np.abs(lam) < RIGID_TOLERANCE * scale, 0.0, lam)
    imag_tol = 1e-9 * scale
    entries: list[tuple[float, tuple[int, ...]]] = []
    used: set[int] = set()
    for i, li in enumerate(lam):
        if i in used:
            continue
        if abs(li.imag) <= imag_tol:
            entries.append((abs(li), (i,)))
            used.add(i)
            continue
        if li.imag < 0:
            continue
        candidates = [
            j
            for j in range(2 * n)
            if j not in used and j != i and abs(lam[j] - np.conj(li)) <= 1e-6 * max(abs(li), 1.0)
        ]
        if not candidates:
            raise RuntimeError("damped_modes: a complex eigenvalue has no conjugate partner")
        j = min(candidates, key=lambda c: abs(lam[c] - np.conj(li)))
        entries.append((abs(li), (i, j)))
        used.update((i, j))
    entries.sort(key=lambda e: e[0])
    eigen, freq, zeta, fd, kinds, labels, shapes, members = [], [], [], [], [], [], [], []
    for magnitude, cols in entries:
        li = lam[cols[0]]
        shape = _normalize(V[:n, cols[0]]) if np.any(V[:n, cols[0]]) else V[:n, cols[0]]
        if magnitude == 0.0:
            kind = "rigid body"
        elif len(cols) == 1:
            kind = "overdamped"
        else:
            kind = "oscillatory"
        eigen.append(li)
        freq.append(magnitude / (2 * np.pi))
        zeta.append(-li.real / magnitude if magnitude > 0 else 0.0)
        fd.append(abs(li.imag) / (2 * np.pi))
        kinds.append(kind)
        labels.append(classify(system, shape, kind))
        shapes.append(shape)
        members.append(cols)
    condition = float(np.linalg.cond(V))
    dual, defective_columns = _dual_vectors(lam, V, W, 1e-7 * scale)
    defective = tuple(k for k, cols in enumerate(members) if defective_columns[list(cols)].any())
    return DampedModes(
        eigenvalues=np.array(eigen),
        frequencies_hz=np.array(freq),
        damping_ratios=np.array(zeta),
        damped_frequencies_hz=np.array(fd),
        kinds=tuple(kinds),
        labels=tuple(labels),
        shapes=np.array(shapes).T,
        state_vectors=V,
        state_inverse=dual,
        state_eigenvalues=lam,
        members=tuple(members),
        condition=condition,
        defective=defective,
    )


@dataclass(frozen=True)
class NormalModes:
    """Undamped normal modes (``K φ = ω² M φ``), mass-normalized (``φᵀMφ = 1``).

    Attributes
    ----------
    frequencies_hz : (n,) float
        Natural frequencies [Hz] (negative ω² from round-off clipped to 0).
    shapes : (n, n) float
        Mass-normalized shapes as columns.
    labels : tuple of str
    effective_mass : dict of str to (n,) arrays
        Modal effective mass [kg] per rigid direction ``"X"``, ``"Y"``, ``"Z"``;
        over all modes it sums to ``ιᵀ M ι``, the mass moving in that direction.
    participation : (n, n_u) float
        Modal participation factors ``φᵀ b`` of each input [input unit·kg^-½].
    """

    frequencies_hz: np.ndarray
    shapes: np.ndarray
    labels: tuple[str, ...]
    effective_mass: dict[str, np.ndarray]
    participation: np.ndarray


class UnstableOperatingPoint(ValueError):
    """The linear model has a negative stiffness eigenvalue: no oscillation about an
    unstable equilibrium (or about a state that is no equilibrium)."""

    def __init__(self, message: str, omega_squared: float) -> None:
        super().__init__(message)
        self.omega_squared = omega_squared


def normal_modes(system: SecondOrderSystem) -> NormalModes:
    """Undamped modes of ``(K, M)`` with effective masses and participation factors."""
    w2, phi = scipy.linalg.eigh(system.K, system.M)
    scale = max(float(np.max(np.abs(w2))), 1e-300)
    w2 = np.where(np.abs(w2) < RIGID_TOLERANCE * scale, 0.0, w2)
    if np.any(w2 < 0):
        k = int(np.argmin(w2))
        raise UnstableOperatingPoint(
            f"the stiffness matrix is not positive semi-definite (ω² = {w2[k]:.4g} 1/s², mode moving mostly "
            f"{system.coordinates[int(np.argmax(np.abs(phi[:, k])))]}): the operating point is unstable",
            float(w2[k]),
        )
    freq = np.sqrt(w2) / (2 * np.pi)
    labels = tuple(
        classify(system, phi[:, i], "rigid body" if w2[i] == 0.0 else "oscillatory") for i in range(system.n)
    )
    effective = {d: (phi.T @ system.M @ iota) ** 2 for d, iota in system.rigid_directions.items()}
    return NormalModes(
        frequencies_hz=freq,
        shapes=phi,
        labels=labels,
        effective_mass=effective,
        participation=phi.T @ system.B,
    )
