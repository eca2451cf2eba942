"""1D Timoshenko/Vlasov beam: analytic frequencies, convergence, supports, rail-line shapes."""

from __future__ import annotations

import numpy as np
import pytest

from spreadsim.fem import timoshenko as tm
from spreadsim.section import section_properties

from .fem_helpers import beams


@pytest.fixture(scope="module")
def paper():
    b = beams()
    bp = tm.beam_properties(b.section, b.material)
    m = tm.timoshenko_1d(bp, b.span, 200)
    f, shapes = m.modes(12)
    return b, bp, m, f, shapes, m.classify(shapes)


def _nth(f, cls, name, n):
    return [fk for fk, c in zip(f, cls) if c == name][n - 1]


def test_simply_supported_frequencies_match_closed_forms(paper):
    """Modes 1..3 of each family within 0.05 % of the closed forms (Timoshenko with shear
    and rotary inertia; Vlasov torsion with warping, fork supports)."""
    b, bp, m, f, shapes, cls = paper
    L = b.span
    for n in (1, 2):
        assert _nth(f, cls, "vertical_bending", n) == pytest.approx(
            tm.timoshenko_ss_frequency(n, L, bp.E, bp.rho, bp.A, bp.I_yy, bp.kGA_z), rel=5e-4
        )
    for n in (1, 2, 3):
        assert _nth(f, cls, "lateral_bending", n) == pytest.approx(
            tm.timoshenko_ss_frequency(n, L, bp.E, bp.rho, bp.A, bp.I_zz, bp.kGA_y), rel=5e-4
        )
        assert _nth(f, cls, "torsion", n) == pytest.approx(
            tm.torsion_ss_frequency(n, L, bp.G, bp.E, bp.rho, bp.J_t, bp.I_w, bp.I_p), rel=5e-4
        )
    # warping matters for this open section: Saint-Venant torsion alone is far lower
    f_sv = np.pi / L * np.sqrt(bp.G * bp.J_t / (bp.rho * bp.I_p)) / (2 * np.pi)
    assert _nth(f, cls, "torsion", 1) > 1.2 * f_sv  # +24 % here


def test_linear_timoshenko_element_converges_at_second_order():
    b = beams()
    bp = tm.beam_properties(b.section, b.material)
    exact = tm.timoshenko_ss_frequency(2, b.span, bp.E, bp.rho, bp.A, bp.I_zz, bp.kGA_y)
    err = []
    for ne in (20, 40, 80):
        m = tm.timoshenko_1d(bp, b.span, ne)
        f, s = m.modes(8)
        err.append(_nth(f, m.classify(s), "lateral_bending", 2) - exact)
    assert err[0] > err[1] > err[2] > 0
    assert np.log2(err[0] / err[1]) == pytest.approx(2.0, abs=0.15)
    assert np.log2(err[1] / err[2]) == pytest.approx(2.0, abs=0.15)


def test_clamped_and_free_free_slender_limit():
    """Stocky section, long span (shear negligible): clamped-clamped and free-free bending
    at (4.730 / L)^2 sqrt(EI / rho A); free-free has six rigid-body modes."""
    b = beams()
    w, h, L = 0.12, 0.10, 6.0
    A, I = w * h, w * h**3 / 12
    G = b.material.E / (2 * (1 + b.material.nu))
    J = w * h**3 / 3 * (1 - 0.63 * h / w)
    bp = tm.BeamProperties(
        b.material.E,
        G,
        b.material.rho,
        A,
        I,
        h * w**3 / 12,
        J,
        1e-12,
        I + h * w**3 / 12,
        5 / 6 * A * G,
        5 / 6 * A * G,
        section_properties(b.section),
    )
    beta = 4.730040745
    f_ref = beta**2 / L**2 * np.sqrt(b.material.E * I / (b.material.rho * A)) / (2 * np.pi)
    mc = tm.timoshenko_1d(bp, L, 200, "clamped")
    f, s = mc.modes(4)
    assert _nth(f, mc.classify(s), "vertical_bending", 1) == pytest.approx(f_ref, rel=5e-3)
    mf = tm.timoshenko_1d(bp, L, 200, "free_free")
    f, s = mf.modes(9)
    assert np.all(f[:6] < 1e-3 * f_ref)
    assert _nth(f[6:], mf.classify(s[:, 6:]), "vertical_bending", 1) == pytest.approx(f_ref, rel=5e-3)


def test_rail_line_shapes(paper):
    """Rail-line displacements: a vertical mode moves the rail vertically as w, a torsion
    mode moves an off-centre rail vertically by y phi."""
    b, bp, m, f, shapes, cls = paper
    c = section_properties(b.section)
    y_r, z_r = b.section.rail_offset + 0.05 - c.centroid_y, b.section.height + b.section.rail_height - c.centroid_z
    u = m.point_displacements(shapes, y_r, z_r)
    s = shapes.reshape(m.n_nodes, 7, -1)
    kv, kt = cls.index("vertical_bending"), cls.index("torsion")
    assert np.allclose(u[:, 2, kv], s[:, 2, kv])
    assert np.allclose(u[:, 2, kt], y_r * s[:, 3, kt]) and np.abs(u[:, 2, kt]).max() > 0
    assert np.allclose(u[:, 1, kt], -z_r * s[:, 3, kt])
    # the first vertical mode is a half sine along the span
    wv = s[:, 2, kv] / s[m.n_nodes // 2, 2, kv]
    assert np.allclose(wv, np.sin(np.pi * m.x / b.span), atol=1e-3)


def test_rail_line_modes_are_mass_normalized_half_sines():
    """First vertical mode on the rail line: sqrt(2 / m_beam) sin(pi x / L) (rotary inertia
    and shear shift it by < 1 %)."""
    b = beams()
    x, f, u, cls = tm.rail_line_modes(b, 6)
    k = cls.index("vertical_bending")
    bp = tm.beam_properties(b.section, b.material)
    amp = np.sqrt(2 / (bp.rho * bp.A * b.span))
    assert np.abs(u[:, 2, k]).max() == pytest.approx(amp, rel=0.01)
    assert np.allclose(np.abs(u[:, 2, k]), amp * np.sin(np.pi * x / b.span), atol=0.01 * amp)
    assert f[k] == pytest.approx(tm.timoshenko_ss_frequency(1, b.span, bp.E, bp.rho, bp.A, bp.I_yy, bp.kGA_z), rel=5e-4)
