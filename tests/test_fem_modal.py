"""Modes of the solid beam against beam theory: Timoshenko and Euler-Bernoulli frequencies,
static deflection with shear, mesh convergence rate, RBE2/RBE3 torsion, effective mass."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from spreadsim.fem import bc, modal, timoshenko
from spreadsim.fem.bc import face_weights
from spreadsim.scenario import BeamMesh

from .fem_helpers import SS, bar, beams, build, first, i_section, modes


@pytest.fixture(scope="module")
def bare_i_default_mesh():
    b = beams()
    fe, c = build(b, rects=i_section(b))
    cm, r, cls = modes(fe, c, SS, n=6)
    return b, fe, c, cm, r, cls


def test_ss_bending_matches_timoshenko_on_default_mesh(bare_i_default_mesh):
    """First vertical and lateral bending of the simply supported I-beam within 1 % of the
    Timoshenko value (Cowper shear coefficient, rotary inertia)."""
    b, fe, c, cm, r, cls = bare_i_default_mesh
    bp = timoshenko.beam_properties(b.section, b.material, include_bars=False)
    f = r.frequencies_hz
    fv = timoshenko.timoshenko_ss_frequency(1, b.span, bp.E, bp.rho, bp.A, bp.I_yy, bp.kGA_z)
    fl = timoshenko.timoshenko_ss_frequency(1, b.span, bp.E, bp.rho, bp.A, bp.I_zz, bp.kGA_y)
    assert first(f, cls, "vertical_bending") == pytest.approx(fv, rel=0.01)
    assert first(f, cls, "lateral_bending") == pytest.approx(fl, rel=0.01)
    # shear matters here: Euler-Bernoulli is off by more than the tolerance in vertical bending
    fe_eb = timoshenko.euler_ss_frequency(1, b.span, bp.E, bp.rho, bp.A, bp.I_yy)
    assert abs(first(f, cls, "vertical_bending") / fe_eb - 1) > 0.02


def test_euler_bernoulli_slender_limit():
    """Long span, stocky solid section: both bending planes within 0.5 % of Euler-Bernoulli."""
    b = beams()
    w, h, L = 0.12, 0.10, 6.0
    fe, c = build(
        b, BeamMesh(elements_along=30, flange_elements_width=2, web_elements_height=2), rects=bar(w, h), span=L
    )
    _, r, cls = modes(fe, c, SS, n=4)
    A, Iv, Il = w * h, w * h**3 / 12, h * w**3 / 12
    fv = timoshenko.euler_ss_frequency(1, L, b.material.E, b.material.rho, A, Iv)
    fl = timoshenko.euler_ss_frequency(1, L, b.material.E, b.material.rho, A, Il)
    assert first(r.frequencies_hz, cls, "vertical_bending") == pytest.approx(fv, rel=0.005)
    assert first(r.frequencies_hz, cls, "lateral_bending") == pytest.approx(fl, rel=0.005)


def test_clamped_slender_bar_matches_euler_bernoulli():
    """Both interface nodes clamped with rigid (RBE2) end faces: first bending in both planes
    at (4.730 / L)^2 sqrt(EI / rho A) within 0.5 % (L/h = 60, shear negligible)."""
    b = beams()
    w, h, L = 0.12, 0.10, 6.0
    fe, c = build(
        b, BeamMesh(elements_along=30, flange_elements_width=2, web_elements_height=2), rects=bar(w, h), span=L
    )
    _, r, cls = modes(fe, c, bc.SUPPORT_FIXED["clamped"], "rbe2", n=4)
    beta = 4.730040745
    for name, I in (("vertical_bending", w * h**3 / 12), ("lateral_bending", h * w**3 / 12)):
        ref = beta**2 / L**2 * np.sqrt(b.material.E * I / (b.material.rho * w * h)) / (2 * np.pi)
        assert first(r.frequencies_hz, cls, name) == pytest.approx(ref, rel=0.005)


def test_static_midspan_deflection_bending_plus_shear(bare_i_default_mesh):
    """Mid-span load spread over the mid-span section: P L^3/48EI + P L/(4 kGA) within 1 %."""
    b, fe, c, cm, r, cls = bare_i_default_mesh
    L = b.span
    sec_nodes = np.flatnonzero(np.isclose(fe.nodes[:, 0], L / 2))
    w = face_weights(fe, sec_nodes, L / 2)
    w = w / w.sum()
    P = 1.0e5
    f = np.zeros(cm.T.shape[0])
    f[fe.node_dofs[sec_nodes, 2]] = -P * w
    q = modal.ShiftInvert(cm.K, None, 0.0).solve(cm.T.T @ f)
    u = cm.node_displacements(q)
    deflection = -float(w @ u[sec_nodes, 2])
    bp = timoshenko.beam_properties(b.section, b.material, include_bars=False)
    expected = timoshenko.ss_midspan_deflection(P, L, bp.E, bp.I_yy, bp.kGA_z)
    assert deflection == pytest.approx(expected, rel=0.01)
    assert expected / (P * L**3 / (48 * bp.E * bp.I_yy)) > 1.02  # the shear term is not negligible


def _free_bending(n: int) -> float:
    b = beams()
    fe, c = build(
        b, BeamMesh(elements_along=2 * n, flange_elements_width=n, web_elements_height=n), rects=bar(0.2, 0.2), span=2.0
    )
    ties = bc.end_ties(fe, "rbe3", c)
    cm = bc.constrain(fe, ties, ((), ()))
    r = modal.solve_modes(cm.K, cm.M, 7)
    return float(r.frequencies_hz[6])


def test_mesh_convergence_rate():
    """Free-free bending of a stocky bar: HexS2 eigenvalue error falls like h^4
    (observed order from three meshes, each halving h)."""
    f = [_free_bending(n) for n in (1, 2, 4)]
    order = np.log2((f[0] - f[1]) / (f[1] - f[2]))
    assert f[0] > f[1] > f[2]  # conforming elements converge from above
    assert 3.3 < order < 4.7


def test_rbe2_end_face_suppresses_warping():
    """A rigid end-face tie raises the first torsion frequency well above the fork-support
    (warping-free) value, which the distributing RBE3 tie reproduces (Vlasov)."""
    b = beams("machine.beams.mesh.elements_along=40")
    fe, c = build(b, rects=i_section(b))
    _, r3, c3 = modes(fe, c, SS, "rbe3", n=4)
    _, r2, c2 = modes(fe, c, SS, "rbe2", n=4)
    t3, t2 = first(r3.frequencies_hz, c3, "torsion"), first(r2.frequencies_hz, c2, "torsion")
    bp = timoshenko.beam_properties(b.section, b.material, include_bars=False)
    ft = timoshenko.torsion_ss_frequency(1, b.span, bp.G, bp.E, bp.rho, bp.J_t, bp.I_w, bp.I_p)
    assert t3 == pytest.approx(ft, rel=0.06)
    assert t2 > 1.6 * t3  # 21.5 vs 12.4 Hz on this mesh
    # bending is hardly affected by the tie type
    assert first(r2.frequencies_hz, c2, "vertical_bending") == pytest.approx(
        first(r3.frequencies_hz, c3, "vertical_bending"), rel=0.02
    )


def test_effective_mass(bare_i_default_mesh):
    """SS first bending modes carry 8/pi^2 of the mass; free-free rigid modes carry all of it."""
    b, fe, c, cm, r, cls = bare_i_default_mesh
    mass = b.material.rho * fe.mesh.volume()
    origin = np.array([b.span / 2, c[0], c[1]])
    R = cm.rigid_vectors(origin)
    u = cm.T @ r.shapes
    meff = (u.T @ (cm.M_ext @ R)) ** 2
    kv = cls.index("vertical_bending")
    kl = cls.index("lateral_bending")
    assert meff[kv, 2] / mass == pytest.approx(8 / np.pi**2, rel=0.02)
    assert meff[kl, 1] / mass == pytest.approx(8 / np.pi**2, rel=0.02)
    # free-free, coarse: six rigid modes hold the total mass in each translation
    fe2, c2 = build(b, BeamMesh(elements_along=8, flange_elements_width=2, web_elements_height=2), rects=i_section(b))
    cm2, r2, _ = modes(fe2, c2, ((), ()), n=8, sigma=-10.0)
    u2 = cm2.T @ r2.shapes[:, :6]
    m2 = (u2.T @ (cm2.M_ext @ cm2.rigid_vectors(origin))) ** 2
    assert m2[:, :3].sum(axis=0) == pytest.approx([b.material.rho * fe2.mesh.volume()] * 3, rel=1e-8)
    assert np.all(r2.frequencies_hz[:6] < 1e-2) and r2.frequencies_hz[6] > 1.0


def test_end_point_masses_lower_the_axial_mode_as_the_bar_equation_says():
    """mass21 analogue on a free-free bar: end masses M = m_bar / 2 on both interface nodes
    (RBE2 faces) move the first axial mode from c / 2L to the root of
    (kL/2) tan(kL/2) = m_bar / 2M, i.e. to 0.548 of it."""
    from scipy.optimize import brentq

    b = beams()
    L, a = 2.0, 0.1
    fe, c = build(
        b, BeamMesh(elements_along=8, flange_elements_width=2, web_elements_height=2), rects=bar(a, a), span=L
    )
    m_bar = b.material.rho * a * a * L
    speed = np.sqrt(b.material.E / b.material.rho)  # 1D bar wave speed (lateral contraction free)
    ties = bc.end_ties(fe, "rbe2", c)
    found = []
    for m_end in (0.0, m_bar / 2):
        cm = bc.constrain(fe, ties, ((), ()), point_mass=m_end)
        r = modal.solve_modes(cm.K, cm.M, 16, sigma=-100.0)
        cls = modal.classify_modes(
            cm.node_displacements(r.shapes), fe.nodes, c, r.omega2, np.zeros(len(fe.nodes), dtype=bool)
        )
        found.append(first(r.frequencies_hz, cls, "axial"))
    assert found[0] == pytest.approx(speed / (2 * L), rel=0.005)
    x = brentq(lambda x: x * np.tan(x) - m_bar / (2 * m_bar / 2), 1e-6, np.pi / 2 - 1e-9)
    assert found[1] == pytest.approx(2 * x / L * speed / (2 * np.pi), rel=0.005)


def test_interface_point_mass_and_inertia_in_the_rigid_body_mass():
    """Total rigid translational mass grows by 2 m; the rigid vectors lie in the tied space."""
    b = beams()
    fe, c = build(b, BeamMesh(elements_along=6, flange_elements_width=2, web_elements_height=2), rects=i_section(b))
    ties = bc.end_ties(fe, "rbe2", c)
    m_pt = 50.0
    cm = bc.constrain(fe, ties, ((), ()), point_mass=m_pt, point_inertia=2.0)
    R = cm.rigid_vectors(np.array([0.0, c[0], c[1]]))
    total = b.material.rho * fe.mesh.volume() + 2 * m_pt
    assert R[:, 2] @ (cm.M_ext @ R[:, 2]) == pytest.approx(total, rel=1e-10)
    # roll about the centroidal axis: rho I_p L of the solid plus the two point inertias
    bp = timoshenko.beam_properties(b.section, b.material, include_bars=False)
    assert R[:, 3] @ (cm.M_ext @ R[:, 3]) == pytest.approx(b.material.rho * bp.I_p * fe.mesh.span + 2 * 2.0, rel=1e-9)
    # rigid vectors lie in the constrained space: T q = R for some q, and K q = 0
    q = spla.lsqr(cm.T, R[:, 2], atol=1e-14, btol=1e-14)[0]
    assert np.abs(cm.T @ q - R[:, 2]).max() < 1e-8
    assert np.abs(cm.K @ q).max() < 1e-6 * abs(cm.K).max()


def _web_classes(b, L, mesh, n_modes):
    sec = b.section
    fe, c = build(b, mesh, rects=i_section(b), span=L)
    cm = bc.constrain(fe, bc.end_ties(fe, "rbe3", c), SS)
    r = modal.solve_modes(cm.K, cm.M, n_modes, sigma=0.0)
    n = fe.nodes
    web = (
        (np.abs(n[:, 1]) < sec.web_thickness / 2 * (1 + 1e-9))
        & (n[:, 2] > sec.flange_thickness * (1 + 1e-9))
        & (n[:, 2] < (sec.height - sec.flange_thickness) * (1 - 1e-9))
    )
    u = cm.node_displacements(r.shapes)
    return r, u, web, modal.classify_modes(u, n, c, r.omega2, web)


def test_local_web_modes_of_a_slender_web():
    """A 0.9 m deep, 4 mm web (h/t = 215) on a 2 m span: web-plate modes appear among the
    first modes and are named ``local_web``; their motion is out-of-plane web bending, and
    they lie above the lowest simply supported plate mode of the web panel."""
    b = beams("machine.beams.section.height=0.9", "machine.beams.section.web_thickness=0.004")
    sec, L = b.section, 2.0
    r, u, web, cls = _web_classes(b, L, BeamMesh(elements_along=16, flange_elements_width=4, web_elements_height=10), 8)
    local = [k for k, name in enumerate(cls) if name == "local_web"]
    assert len(local) >= 3
    hw, t = sec.height - 2 * sec.flange_thickness, sec.web_thickness
    D = b.material.E * t**3 / (12 * (1 - b.material.nu**2))
    f_plate = np.pi / 2 * ((1 / L) ** 2 + (1 / hw) ** 2) * np.sqrt(D / (b.material.rho * t))
    for k in local:
        assert r.frequencies_hz[k] > f_plate
        assert np.abs(u[web, 1, k]).max() > 2 * np.abs(u[web, 2, k]).max()
    # the paper's beam (h/t = 46, 8 m span): its first modes are beam modes
    _, _, _, cls0 = _web_classes(
        beams(), 8.0, BeamMesh(elements_along=16, flange_elements_width=4, web_elements_height=10), 8
    )
    assert "local_web" not in cls0 and {"vertical_bending", "lateral_bending", "torsion"} <= set(cls0)
