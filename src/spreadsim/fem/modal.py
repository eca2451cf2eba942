"""Modal analysis: shift-invert Lanczos with one reusable factorization, classification,
modal effective mass.

``K phi = omega^2 M phi`` is solved by ARPACK's Lanczos (``scipy.sparse.linalg.eigsh``) in
shift-invert mode around ``sigma``; the factorization of ``K - sigma M`` is done once by
:class:`ShiftInvert` and can be reused for static solves (the same object solves
``(K - sigma M) x = b``). For a free structure ``sigma < 0`` keeps the matrix definite.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from spreadsim.errors import SpreadsimError

__all__ = [
    "single_threaded_blas",
    "ShiftInvert",
    "ModalResult",
    "solve_modes",
    "classify_modes",
    "effective_mass",
    "MODE_CLASSES",
]

MODE_CLASSES = ("rigid", "vertical_bending", "lateral_bending", "torsion", "axial", "local_web")


def single_threaded_blas() -> contextlib.AbstractContextManager:
    """Limit BLAS to one thread (threadpoolctl, when installed).

    ARPACK's Lanczos steps and the triangular solves are level-2 BLAS on thin blocks;
    multithreaded OpenBLAS spends its time synchronizing there. Measured at 28k DOFs on
    the shared 2-core machine: ``dsaupd`` 6.2 s -> 0.3 s, the 53 SuperLU solves 7.8 s ->
    4.6 s, the whole 20-mode ``eigsh`` 15.7 s -> 6.0 s.
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # optional: without it the eigensolver is only slower
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


class ShiftInvert:
    """Sparse LU factorization of ``K - sigma M`` (SuperLU, symmetric ordering), reusable.

    Parameters
    ----------
    K, M
        Symmetric stiffness and mass.
    sigma
        Shift [rad^2/s^2].
    """

    def __init__(self, K: sp.spmatrix, M: sp.spmatrix | None, sigma: float) -> None:
        A = K - sigma * M if (M is not None and sigma != 0.0) else K
        self.sigma = float(sigma)
        self.n = A.shape[0]
        try:
            self._lu = spla.splu(
                sp.csc_matrix(A),
                permc_spec="MMD_AT_PLUS_A",
                diag_pivot_thresh=0.0,
                options={"SymmetricMode": True},
            )
        except RuntimeError as exc:  # singular factor
            raise SpreadsimError(
                f"factorization of K - sigma M failed ({exc}); is the structure under-constrained?"
            ) from None

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``(K - sigma M)^-1 b`` for a vector or a block of columns."""
        # single-threaded BLAS: a 30-column block solve at 50k DOFs took 5.6 s with
        # OpenBLAS threads on the shared machine and 1.2 s without
        with single_threaded_blas():
            return self._lu.solve(np.asarray(b, dtype=float))

    def operator(self) -> spla.LinearOperator:
        return spla.LinearOperator((self.n, self.n), matvec=self.solve, dtype=float)


@dataclass(frozen=True)
class ModalResult:
    """Eigenpairs sorted by frequency; ``shapes`` are mass-normalized (``phi^T M phi = 1``)."""

    omega2: np.ndarray
    shapes: np.ndarray

    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.sqrt(np.clip(self.omega2, 0.0, None)) / (2 * np.pi)


def solve_modes(
    K: sp.spmatrix,
    M: sp.spmatrix,
    n_modes: int,
    sigma: float | None = None,
    factor: ShiftInvert | None = None,
    tol: float = 1e-10,
) -> ModalResult:
    """First ``n_modes`` eigenpairs of ``K phi = omega^2 M phi`` by shift-invert Lanczos.

    Parameters
    ----------
    K, M
        Symmetric stiffness (PSD) and mass (PD).
    n_modes
        Number of modes.
    sigma
        Shift [rad^2/s^2]; default ``-(2 pi 0.5 Hz)^2`` (safe for free structures).
    factor
        A :class:`ShiftInvert` of ``K - sigma M`` to reuse.
    """
    n = K.shape[0]
    if n_modes >= n - 1:
        raise SpreadsimError(f"{n_modes} modes requested from a model with only {n} DOFs")
    if factor is None:
        factor = ShiftInvert(K, M, -((2 * np.pi * 0.5) ** 2) if sigma is None else sigma)
    ncv = min(n, max(2 * n_modes + 1, n_modes + 20))
    # ARPACK starts from a random vector of its own unless given one, so two runs of one
    # model differed in the last digits (and in the signs of the shapes); a fixed, generic
    # start makes a rerun identical to the bit
    start = np.random.default_rng(0).uniform(-1.0, 1.0, n)
    with single_threaded_blas():
        vals, vecs = spla.eigsh(
            K, k=n_modes, M=M, sigma=factor.sigma, which="LM", OPinv=factor.operator(), tol=tol, ncv=ncv, v0=start
        )
    order = np.argsort(vals)
    vals, vecs = vals[order], vecs[:, order]
    if not np.all(np.isfinite(vals)):
        raise SpreadsimError("eigenvalue solver returned non-finite values")
    norms = np.sqrt(np.einsum("ij,ij->j", vecs, M @ vecs))
    # the sign of a shape is the solver's choice: make its largest component positive
    signs = np.sign(vecs[np.argmax(np.abs(vecs), axis=0), np.arange(vecs.shape[1])])
    return ModalResult(vals, vecs * (signs / norms))


def effective_mass(M: sp.spmatrix, shapes: np.ndarray, rigid: np.ndarray) -> np.ndarray:
    """Modal effective mass ``(phi^T M R_k)^2 / (phi^T M phi)`` per mode and rigid direction.

    Parameters
    ----------
    M
        Mass matrix.
    shapes
        (n, n_modes) mode shapes.
    rigid
        (n, 6) rigid-body vectors (unit translations x, y, z and rotations about x, y, z).

    Returns
    -------
    (n_modes, 6) array [kg, kg m^2].
    """
    L = shapes.T @ (M @ rigid)
    mm = np.einsum("ij,ij->j", shapes, M @ shapes)
    return L**2 / mm[:, None]


def classify_modes(
    disp: np.ndarray,
    nodes: np.ndarray,
    centroid_yz: tuple[float, float],
    omega2: np.ndarray,
    web_mask: np.ndarray,
    rigid_tol: float = 1.0,
) -> list[str]:
    """Name each mode from its displacement field.

    The displacement of every node is split into the part explained by cross-section
    rigid motion (least-squares per x station: ``u_y``, ``u_z``, twist ``theta_x``,
    axial ``u_x``) and the rest (section distortion). A mode is ``local_web`` when the web
    nodes carry most of the distortion and the distortion dominates, otherwise it is named
    after the dominant beam motion (kinetic-energy-like weights, uniform per node).

    Parameters
    ----------
    disp
        (n_nodes, 3, n_modes) node displacements.
    nodes
        (n_nodes, 3) coordinates.
    centroid_yz
        Section centroid (twist reference).
    omega2
        Eigenvalues (rigid below ``(2 pi rigid_tol Hz)^2``).
    web_mask
        (n_nodes,) True for nodes inside the web (off the flanges).
    """
    y = nodes[:, 1] - centroid_yz[0]
    z = nodes[:, 2] - centroid_yz[1]
    names = []
    for k in range(disp.shape[2]):
        if omega2[k] < (2 * np.pi * rigid_tol) ** 2:
            names.append("rigid")
            continue
        u = disp[:, :, k]
        # section-rigid fit over all nodes at once with station-wise translations is costly;
        # use global energy split instead: twist = (y u_z - z u_y), bending = mean u_y/u_z.
        stations = np.round(nodes[:, 0], 9)
        _, inv = np.unique(stations, return_inverse=True)
        ns = inv.max() + 1
        cnt = np.bincount(inv, minlength=ns)
        uy_m = np.bincount(inv, u[:, 1], ns) / cnt
        uz_m = np.bincount(inv, u[:, 2], ns) / cnt
        ux_m = np.bincount(inv, u[:, 0], ns) / cnt
        r2 = np.bincount(inv, y**2 + z**2, ns)
        yu = np.bincount(inv, y * (u[:, 2] - uz_m[inv]) - z * (u[:, 1] - uy_m[inv]), ns)
        tw = yu / np.maximum(r2, 1e-30)
        fit = np.stack([ux_m[inv], uy_m[inv] - z * tw[inv], uz_m[inv] + y * tw[inv]], axis=1)
        rest = u - fit
        e_v = float(np.sum(uz_m[inv] ** 2))
        e_l = float(np.sum(uy_m[inv] ** 2))
        e_t = float(np.sum((z * tw[inv]) ** 2 + (y * tw[inv]) ** 2))
        e_a = float(np.sum(ux_m[inv] ** 2))
        e_r = float(np.sum(rest**2))
        e_r_web = float(np.sum(rest[web_mask] ** 2))
        energies = {"vertical_bending": e_v, "lateral_bending": e_l, "torsion": e_t, "axial": e_a}
        if e_r > max(energies.values()) and e_r_web > 0.5 * e_r:
            names.append("local_web")
        else:
            names.append(max(energies, key=energies.get))
    return names
