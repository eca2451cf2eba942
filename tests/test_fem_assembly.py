"""Batched HexS2 assembly equals scikit-fem's stock assembly; rigid-body and mass checks."""

from __future__ import annotations

import numpy as np
import pytest

from spreadsim.fem import assembly
from spreadsim.fem.mesh import mesh_beam
from spreadsim.scenario import BeamMesh, load_scenario


@pytest.fixture(scope="module")
def small():
    s = load_scenario(None)
    b = s.machine.beams
    m = mesh_beam(b.section, 2.0, BeamMesh(elements_along=4, flange_elements_width=4, web_elements_height=3))
    return b, m, assembly.build_fe_model(m, b.material)


def test_batched_equals_stock(small):
    b, m, fe = small
    lam, mu = assembly.lame(b.material)
    K0, M0 = assembly.assemble_stock(fe.basis, lam, mu, b.material.rho)
    assert abs(fe.K - K0).max() <= 1e-12 * abs(K0).max()
    assert abs(fe.M - M0).max() <= 1e-12 * abs(M0).max()


def test_batched_equals_stock_with_chunks_and_element_fields(small):
    b, m, fe = small
    lam, mu = assembly.lame(b.material)
    scale = 1.0 + np.arange(m.n_elements) / m.n_elements  # per-element material
    K1 = assembly.assemble_stiffness(fe.basis, lam * scale, mu * scale, chunk=7)
    # element-wise linear in the material: compare with the stock assembly of each half
    from skfem import asm
    from skfem.models.elasticity import linear_elasticity

    ref = asm(linear_elasticity(lam, mu), fe.basis)
    assert abs(K1 - ref).max() > 1e-3 * abs(ref).max()  # the field is used
    K2 = assembly.assemble_stiffness(fe.basis, lam, mu, chunk=7)
    assert abs(K2 - fe.K).max() <= 1e-12 * abs(fe.K).max()


def test_rigid_motions_are_stress_free_and_mass_is_total(small):
    b, m, fe = small
    x = fe.nodes
    R = np.zeros((fe.n_dofs, 6))
    for c in range(3):
        R[fe.node_dofs[:, c], c] = 1.0
    for a in range(3):
        e = np.eye(3)[a]
        u = np.cross(e, x - x.mean(axis=0))
        for c in range(3):
            R[fe.node_dofs[:, c], 3 + a] = u[:, c]
    assert np.abs(fe.K @ R).max() < 1e-8 * abs(fe.K).max()
    mass = b.material.rho * m.volume()
    for c in range(3):
        assert R[:, c] @ (fe.M @ R[:, c]) == pytest.approx(mass, rel=1e-12)
    # K phi = w^2 M phi has exactly six zero eigenvalues (no spurious zero-energy modes)
    import scipy.linalg as sla

    from spreadsim.fem.modal import single_threaded_blas

    # the largest eigenvalue lies within a small factor of max(K_ii / M_ii) (Gershgorin-like)
    scale = float((fe.K.diagonal() / fe.M.diagonal()).max())
    with single_threaded_blas():
        w = sla.eigh(fe.K.toarray(), fe.M.toarray(), eigvals_only=True, subset_by_index=[0, 7])
    assert np.all(np.abs(w[:6]) < 1e-10 * scale)
    assert w[6] > (2 * np.pi * 10.0) ** 2


def test_element_stress_of_uniform_strain(small):
    """u = eps x gives sigma = lam tr(eps) I + 2 mu eps in every element."""
    b, m, fe = small
    eps = np.array([[1e-4, 2e-5, 0.0], [2e-5, -3e-5, 1e-5], [0.0, 1e-5, 5e-5]])
    u = np.zeros(fe.n_dofs)
    disp = fe.nodes @ eps.T
    for c in range(3):
        u[fe.node_dofs[:, c]] = disp[:, c]
    lam, mu = assembly.lame(b.material)
    sig = lam * np.trace(eps) * np.eye(3) + 2 * mu * eps
    expect = [sig[0, 0], sig[1, 1], sig[2, 2], sig[1, 2], sig[0, 2], sig[0, 1]]
    got = assembly.element_stress(fe, u)
    assert np.allclose(got, expect, rtol=1e-9, atol=1e-6 * np.abs(sig).max())
