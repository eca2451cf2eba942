"""Stiffness and consistent mass of the 3D beam with quadratic serendipity hexahedra.

scikit-fem provides the element (``ElementHexS2``, 20 nodes, the SOLID186 analogue), the
mapping, the quadrature and the DOF numbering; this module replaces its generic
vector-form assembly, which evaluates the bilinear form on every pair of the 60 vector
basis functions, by a batched one: the scalar basis gradients are evaluated once and the
element matrices are built with one batched matrix product per derivative pair
``(a, b)`` of the 20-function scalar basis,

``G_ab[e, i, j] = sum_q w[e, q] dphi_i/dx_a dphi_j/dx_b``,

``K_e[(i, a), (j, b)] = lam G_ab + mu G_ba + mu delta_ab sum_c G_cc``.

The global numbering is the one of ``Basis(mesh, ElementVector(ElementHexS2()))``, so the
result equals the stock ``asm(linear_elasticity(...), basis)`` to round-off (tested).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from spreadsim.scenario import Material

from .mesh import BeamMeshData

if TYPE_CHECKING:  # scikit-fem is imported lazily: importing spreadsim.fem stays cheap
    from skfem import CellBasis, MeshHex

__all__ = [
    "FEModel",
    "build_fe_model",
    "element_stress",
    "lame",
    "assemble_stiffness",
    "assemble_mass",
    "assemble_stock",
    "skfem_mesh",
]

#: Quadrature order: exact for the mass and stiffness of affine (box-shaped) HexS2 elements.
INTORDER = 4


def lame(material: Material) -> tuple[float, float]:
    """Lamé parameters ``(lambda, mu)`` [Pa]."""
    E, nu = material.E, material.nu
    return E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))


def skfem_mesh(mesh: BeamMeshData) -> MeshHex:
    """The scikit-fem ``MeshHex`` of a :class:`BeamMeshData` (vertex order converted by meshio)."""
    import meshio
    from skfem.io.meshio import from_meshio

    return from_meshio(meshio.Mesh(mesh.points, [("hexahedron", mesh.hexes)]))


def vector_basis(mesh: MeshHex, intorder: int = INTORDER) -> CellBasis:
    """``Basis(mesh, ElementVector(ElementHexS2()))`` with the quadrature used here."""
    from skfem import Basis, ElementHexS2, ElementVector

    return Basis(mesh, ElementVector(ElementHexS2()), intorder=intorder)


def _scalar_gradients(vbasis, elements: slice) -> tuple[np.ndarray, np.ndarray]:
    """Scalar basis gradients ``(n_bfun, 3, n_el, n_qp)`` and weights ``(n_el, n_qp)``."""
    from skfem import Basis

    sb = Basis(
        vbasis.mesh,
        vbasis.elem.elem,
        quadrature=vbasis.quadrature,
        elements=np.arange(vbasis.mesh.t.shape[1])[elements],
    )
    grads = np.stack([sb.basis[i][0].grad for i in range(sb.Nbfun)])
    return grads, sb.dx


def _scalar_values(vbasis, elements: slice) -> tuple[np.ndarray, np.ndarray]:
    from skfem import Basis

    sb = Basis(
        vbasis.mesh,
        vbasis.elem.elem,
        quadrature=vbasis.quadrature,
        elements=np.arange(vbasis.mesh.t.shape[1])[elements],
    )
    vals = np.stack([np.array(sb.basis[i][0]) for i in range(sb.Nbfun)])
    return vals, sb.dx


def _scatter(vbasis, local: np.ndarray, elements: slice) -> sp.csr_matrix:
    dofs = vbasis.element_dofs[:, elements]  # (60, n_el)
    nloc = dofs.shape[0]
    rows = np.broadcast_to(dofs.T[:, :, None], (dofs.shape[1], nloc, nloc))
    cols = np.broadcast_to(dofs.T[:, None, :], (dofs.shape[1], nloc, nloc))
    return sp.coo_matrix((local.ravel(), (rows.ravel(), cols.ravel())), shape=(vbasis.N, vbasis.N)).tocsr()


def _chunks(n: int, size: int):
    for start in range(0, n, size):
        yield slice(start, min(n, start + size))


def assemble_stiffness(
    vbasis: CellBasis, lam: float | np.ndarray, mu: float | np.ndarray, chunk: int = 4000
) -> sp.csr_matrix:
    """Linear-elastic stiffness matrix, batched over elements (see module docstring).

    Parameters
    ----------
    vbasis
        ``Basis(mesh, ElementVector(ElementHexS2()))``; defines numbering and quadrature.
    lam, mu
        Lamé parameters [Pa], scalars or one value per element.
    chunk
        Elements per batch (bounds the memory of the dense element matrices).
    """
    n_el = vbasis.mesh.t.shape[1]
    lam_e = np.broadcast_to(np.asarray(lam, dtype=float), (n_el,))
    mu_e = np.broadcast_to(np.asarray(mu, dtype=float), (n_el,))
    K = None
    for sl in _chunks(n_el, chunk):
        g, dx = _scalar_gradients(vbasis, sl)  # (nb, 3, e, q), (e, q)
        nb = g.shape[0]
        gw = np.transpose(g, (1, 2, 0, 3))  # (3, e, i, q)
        gq = gw * dx[None, :, None, :]
        G = np.empty((3, 3, gw.shape[1], nb, nb))
        for a in range(3):
            for b in range(3):
                G[a, b] = gq[a] @ np.transpose(gw[b], (0, 2, 1))
        trace = G[0, 0] + G[1, 1] + G[2, 2]
        le = np.zeros((gw.shape[1], nb, 3, nb, 3))
        la = lam_e[sl][:, None, None]
        m = mu_e[sl][:, None, None]
        for a in range(3):
            for b in range(3):
                blk = la * G[a, b] + m * G[b, a]
                if a == b:
                    blk = blk + m * trace
                le[:, :, a, :, b] = blk
        part = _scatter(vbasis, le.reshape(gw.shape[1], 3 * nb, 3 * nb), sl)
        K = part if K is None else K + part
    return K


def assemble_mass(vbasis: CellBasis, rho: float | np.ndarray, chunk: int = 4000) -> sp.csr_matrix:
    """Consistent mass matrix ``int rho u.v``, batched over elements."""
    n_el = vbasis.mesh.t.shape[1]
    rho_e = np.broadcast_to(np.asarray(rho, dtype=float), (n_el,))
    M = None
    eye = np.eye(3)
    for sl in _chunks(n_el, chunk):
        v, dx = _scalar_values(vbasis, sl)  # (nb, e, q)
        vw = np.transpose(v, (1, 0, 2))  # (e, i, q)
        S = (vw * (dx * rho_e[sl][:, None])[:, None, :]) @ np.transpose(vw, (0, 2, 1))
        nb = S.shape[1]
        le = S[:, :, None, :, None] * eye[None, None, :, None, :]
        part = _scatter(vbasis, le.reshape(S.shape[0], 3 * nb, 3 * nb), sl)
        M = part if M is None else M + part
    return M


def assemble_stock(vbasis: CellBasis, lam: float, mu: float, rho: float) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """The same matrices with scikit-fem's generic form assembly (the baseline)."""
    from skfem import BilinearForm, asm
    from skfem.helpers import dot
    from skfem.models.elasticity import linear_elasticity

    @BilinearForm
    def mass(u, v, w):
        return rho * dot(u, v)

    return asm(linear_elasticity(lam, mu), vbasis).tocsr(), asm(mass, vbasis).tocsr()


@dataclass(frozen=True)
class FEModel:
    """Assembled 3D model: mesh, basis, stiffness ``K`` and mass ``M`` on the displacement DOFs.

    ``node_dofs[n, c]`` is the global DOF of component ``c`` (x, y, z) of basis node ``n``;
    ``nodes`` are the coordinates of all basis nodes (vertices then edge midpoints).
    """

    mesh: BeamMeshData
    basis: CellBasis
    K: sp.csr_matrix
    M: sp.csr_matrix
    nodes: np.ndarray
    node_dofs: np.ndarray
    material: Material

    @property
    def n_dofs(self) -> int:
        return int(self.K.shape[0])


def build_fe_model(mesh: BeamMeshData, material: Material) -> FEModel:
    """Assemble ``K`` and ``M`` of a beam mesh with the batched assembler."""
    skm = skfem_mesh(mesh)
    vb = vector_basis(skm)
    lam, mu = lame(material)
    K = assemble_stiffness(vb, lam, mu)
    M = assemble_mass(vb, material.rho)
    nodes = vb.doflocs[:, ::3].T.copy()
    node_dofs = np.arange(vb.N).reshape(-1, 3)
    if not np.allclose(vb.doflocs[:, node_dofs[:, 1]], nodes.T) or not np.allclose(
        vb.doflocs[:, node_dofs[:, 2]], nodes.T
    ):
        raise RuntimeError("unexpected DOF numbering of the vector basis")
    return FEModel(mesh, vb, K, M, nodes, node_dofs, material)


def element_stress(fe: FEModel, u: np.ndarray) -> np.ndarray:
    """Cauchy stress at the element centroids for displacement vector(s) ``u``.

    Parameters
    ----------
    fe
        Assembled model.
    u
        (n_dofs,) or (n_dofs, n_vec) displacements.

    Returns
    -------
    (n_elements, 6) or (n_elements, 6, n_vec) stresses in Voigt order
    ``xx, yy, zz, yz, xz, xy`` [Pa].
    """
    from skfem import Basis

    vb = fe.basis
    single = u.ndim == 1
    U = u[:, None] if single else u
    centroid = (np.full((3, 1), 0.5), np.ones(1))
    sb = Basis(vb.mesh, vb.elem.elem, quadrature=centroid)
    g = np.stack([sb.basis[i][0].grad[:, :, 0] for i in range(sb.Nbfun)])  # (nb, 3, e)
    dofs = vb.element_dofs.reshape(sb.Nbfun, 3, -1)  # (nb, comp, e)
    ue = U[dofs]  # (nb, comp, e, n_vec)
    grad = np.einsum("iae...,ibe...->abe...", ue, g[:, :, :, None])  # du_a/dx_b
    eps = 0.5 * (grad + np.swapaxes(grad, 0, 1))
    lam, mu = lame(fe.material)
    tr = eps[0, 0] + eps[1, 1] + eps[2, 2]
    sig = [
        lam * tr + 2 * mu * eps[0, 0],
        lam * tr + 2 * mu * eps[1, 1],
        lam * tr + 2 * mu * eps[2, 2],
        2 * mu * eps[1, 2],
        2 * mu * eps[0, 2],
        2 * mu * eps[0, 1],
    ]
    out = np.stack(sig, axis=1)  # (e, 6, n_vec)
    return out[:, :, 0] if single else out
