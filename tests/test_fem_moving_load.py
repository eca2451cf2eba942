"""Moving constant force on the modal model against Fryba's series solution."""

from __future__ import annotations

import numpy as np
import pytest

from spreadsim.fem import bc, modal, reduction
from spreadsim.fem.moving_load import fe_moving_load, fryba_daf, fryba_midspan, modal_moving_load
from spreadsim.scenario import BeamMesh

from .fem_helpers import SS, bar, beams, build, first

E, RHO = 212e9, 7850.0


@pytest.mark.parametrize("alpha", [0.05, 0.25, 0.5])
def test_modal_integration_reproduces_fryba_series_with_exact_modes(alpha):
    """Exact Euler-Bernoulli modes (sin, j^2 w1) in the modal integrator give Fryba's
    w(L/2, t) to 1e-4 w0 over the whole crossing; alpha = v / (2 f1 L)."""
    L, A, I = 8.0, 0.01, 2e-4
    m = RHO * A
    w1 = (np.pi / L) ** 2 * np.sqrt(E * I / m)
    x = np.linspace(0.0, L, 401)
    j = np.arange(1, 11)
    phi = np.sqrt(2 / (m * L)) * np.sin(np.outer(x, j) * np.pi / L)
    a = np.minimum(x, L - x)
    influence = a * (3 * L**2 - 4 * a**2) / (48 * E * I)  # mid deflection per unit load at x
    v = alpha * 2 * L * w1 / (2 * np.pi)
    P = 1.0e4
    w0 = P * L**3 / (48 * E * I)
    for corrected in (True, False):
        r = modal_moving_load(x, phi, j**2 * w1, phi[200], influence, P, v, L, static_correction=corrected)
        ref = fryba_midspan(r.t, v, L, w1) * w0
        assert np.abs(r.w_mid - ref).max() < (2e-5 if corrected else 3e-4) * w0
    assert r.daf == pytest.approx(fryba_daf(v, L, w1), rel=3e-4)
    # Fryba's DAF grows with speed (1.05 / 1.25 / 1.71 at these alpha)
    assert fryba_daf(v, L, w1) > 1 + 0.8 * alpha


def test_damping_lowers_the_amplification():
    L, A, I = 8.0, 0.01, 2e-4
    m = RHO * A
    w1 = (np.pi / L) ** 2 * np.sqrt(E * I / m)
    x = np.linspace(0.0, L, 201)
    j = np.arange(1, 6)
    phi = np.sqrt(2 / (m * L)) * np.sin(np.outer(x, j) * np.pi / L)
    a = np.minimum(x, L - x)
    influence = a * (3 * L**2 - 4 * a**2) / (48 * E * I)
    v = 0.25 * 2 * L * w1 / (2 * np.pi)
    dafs = [modal_moving_load(x, phi, j**2 * w1, phi[100], influence, 1.0, v, L, zeta=z).daf for z in (0.0, 0.02, 0.1)]
    assert dafs[0] > dafs[1] > dafs[2] > 1.0


@pytest.fixture(scope="module")
def slender_bar():
    """Simply supported solid bar, L/h = 60: the Euler-Bernoulli limit of the 3D model."""
    b = beams()
    w, h, L = 0.12, 0.10, 6.0
    fe, c = build(
        b, BeamMesh(elements_along=30, flange_elements_width=2, web_elements_height=2), rects=bar(w, h), span=L
    )
    ties = bc.end_ties(fe, "rbe3", c)
    cm = bc.constrain(fe, ties, SS)
    factor = modal.ShiftInvert(cm.K, cm.M, 0.0)
    r = modal.solve_modes(cm.K, cm.M, 8, factor=factor)
    cls = modal.classify_modes(
        cm.node_displacements(r.shapes), fe.nodes, c, r.omega2, np.zeros(len(fe.nodes), dtype=bool)
    )
    line = reduction.rail_line_nodes(cm, 0.0, h)
    return fe, cm, r, cls, line, factor, L


@pytest.mark.parametrize("alpha", [0.01, 0.15, 0.4])
def test_solid_beam_daf_matches_fryba(slender_bar, alpha):
    """The trolley weight running along the top centre line of the 3D bar: DAF within
    1 % of Fryba's undamped series for the same first vertical frequency."""
    fe, cm, r, cls, line, factor, L = slender_bar
    f1 = first(r.frequencies_hz, cls, "vertical_bending")
    v = alpha * 2 * f1 * L
    res = fe_moving_load(cm, r, line, factor, 2000 * 9.80665, v)
    assert res.daf == pytest.approx(fryba_daf(v, L, 2 * np.pi * f1), rel=0.01)
    # the static reference is the beam-theory deflection of the bar (w0 = P L^3/48EI, +0.5 %)
    I = 0.12 * 0.10**3 / 12
    assert res.w_static_mid.max() == pytest.approx(2000 * 9.80665 * L**3 / (48 * E * I), rel=0.01)
    assert res.w_static_mid[0] == pytest.approx(0.0, abs=1e-3 * res.w_static_mid.max())
