"""Craig-Bampton reduction: frequencies against the full model, reduced K properties,
static exactness at the interface."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from spreadsim.fem import bc, modal, reduction
from spreadsim.fem.bc import SUPPORT_LABELS as SS_DROP

from .fem_helpers import SS, beams, build


@pytest.fixture(scope="module")
def reduced():
    b = beams("machine.beams.mesh.elements_along=24")
    fe, c = build(b)
    ties = bc.end_ties(fe, "rbe3", c)
    supported = bc.constrain(fe, ties, SS)
    line = reduction.rail_line_nodes(supported, b.section.rail_offset, b.section.height + b.section.rail_height)
    stations = reduction.rail_stations(supported, line, b.interface_stations)
    st = reduction.station_ties(fe, b.section, stations)
    free = bc.constrain(fe, (*ties, *st), ((),) * (2 + len(st)))
    cb = reduction.craig_bampton(free, b.cb_modes)
    return b, fe, supported, free, cb, stations


@pytest.mark.slow
def test_cb_reproduces_full_free_free_and_supported_frequencies(reduced):
    b, fe, supported, free, cb, _ = reduced
    f_free = modal.solve_modes(free.K, free.M, 16).frequencies_hz
    f_cb = cb.frequencies_hz()
    err_free = np.abs(f_cb[6:16] / f_free[6:16] - 1)
    f_ss = modal.solve_modes(supported.K, supported.M, 10, sigma=0.0).frequencies_hz
    f_cb_ss = cb.frequencies_hz(SS_DROP["simply_supported"])[:10]
    err_ss = np.abs(f_cb_ss / f_ss - 1)
    assert err_free.max() < 0.005
    assert err_ss.max() < 0.005
    # the reduced model is an upper bound (Rayleigh-Ritz)
    assert np.all(f_cb[6:16] >= f_free[6:16] * (1 - 1e-9)) and np.all(f_cb_ss >= f_ss * (1 - 1e-9))


@pytest.mark.heavy
def test_reduced_stiffness_symmetric_psd_with_six_rigid_modes(reduced):
    b, fe, supported, free, cb, _ = reduced
    K, M = cb.K, cb.M
    assert np.allclose(K, K.T, rtol=0, atol=1e-12 * np.abs(K).max())
    w = sla.eigh(K, M, eigvals_only=True)
    scale = w.max()
    assert w.min() > -1e-9 * scale
    assert np.sum(w < 1e-9 * scale) == 6
    assert np.sqrt(w[6]) / (2 * np.pi) > 1.0
    # the modal block is diagonal with the fixed-interface eigenvalues
    nb = cb.n_boundary
    lam = (2 * np.pi * cb.fixed_interface_hz) ** 2
    assert np.allclose(np.diag(K)[nb:], lam, rtol=1e-8)
    assert np.abs(K[:nb, nb:]).max() < 1e-6 * np.abs(K).max()
    # and the total mass is preserved: rigid translation of all boundary DOFs
    r = np.zeros(K.shape[0])
    for k, lab in enumerate(cb.boundary_labels):
        if lab.endswith(".uz"):
            r[k] = 1.0
    assert r @ M @ r == pytest.approx(b.material.rho * fe.mesh.volume(), rel=1e-8)


def test_static_load_at_rail_station_is_exact(reduced):
    """Constraint modes make the reduced model exact for static loads at interface DOFs."""
    b, fe, supported, free, cb, stations = reduced
    k = cb.boundary_labels.index("rail09.uz")
    keep = np.array(
        [
            i
            for i in range(cb.K.shape[0])
            if i >= cb.n_boundary or cb.boundary_labels[i] not in SS_DROP["simply_supported"]
        ]
    )
    f = np.zeros(cb.K.shape[0])
    f[k] = -1.0e4
    x = np.zeros(cb.K.shape[0])
    x[keep] = np.linalg.solve(cb.K[np.ix_(keep, keep)], f[keep])
    # full model with the same supports and the same (spider) load
    t = 2 + 8  # tie index of rail09
    Kq = free.K.tocsr()
    fixed_q = [int(free.interface_q[i, d]) for i, dofs in enumerate(SS) for d in dofs]
    mask = np.ones(free.n_q, dtype=bool)
    mask[fixed_q] = False
    idx = np.flatnonzero(mask)
    fq = np.zeros(free.n_q)
    fq[free.interface_q[t, 2]] = -1.0e4
    uq = np.zeros(free.n_q)
    uq[idx] = modal.ShiftInvert(Kq[idx][:, idx], None, 0.0).solve(fq[idx])
    assert x[k] == pytest.approx(uq[free.interface_q[t, 2]], rel=1e-8)
    assert x[k] < 0
