"""Mode tracking by the MAC (frequency maps): two coupled oscillators whose stiffness
ratio sweeps through 1 — a crossing without coupling, a veering with it."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from spreadsim.linear.tracking import mac_matrix, track_modes


def _sweep(coupling: float, ratios: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]]:
    """Masses m1 = 1 kg, m2 = 2 kg on springs k1 = 1 N/m and k2 = 2 r N/m (so the
    uncoupled frequencies √(k1/m1) and √(k2/m2) are equal at r = 1), joined by a spring
    ``coupling`` [N/m]; modes sorted by frequency, mass-normalized, as eigh gives them."""
    M = np.diag([1.0, 2.0])
    shapes, masses, freqs = [], [], []
    for r in ratios:
        K = np.array([[1.0 + coupling, -coupling], [-coupling, 2.0 * r + coupling]])
        w2, phi = sla.eigh(K, M)
        shapes.append(phi)
        masses.append(M)
        freqs.append(np.sqrt(w2) / (2 * np.pi))
    return shapes, masses, freqs


def test_mac_is_one_for_a_mode_and_zero_between_modes():
    M = np.diag([1.0, 2.0])
    _, phi = sla.eigh(np.array([[3.0, -1.0], [-1.0, 4.0]]), M)
    mac = mac_matrix(phi, -2.5 * phi, M)  # scale and sign do not matter
    assert mac == pytest.approx(np.eye(2), abs=1e-12)
    assert mac_matrix(phi + 0j, 1j * phi, M) == pytest.approx(np.eye(2), abs=1e-12)


def test_uncoupled_modes_cross_and_keep_their_shape():
    r = np.linspace(0.5, 1.5, 10)  # r = 1 (equal frequencies) is not a sweep point
    shapes, masses, freqs = _sweep(0.0, r)
    tracks = track_modes(shapes, masses, freqs)
    f1 = np.sqrt(1.0) / (2 * np.pi)
    f2 = np.sqrt(r) / (2 * np.pi)
    # track 0 starts as the lower mode (mass 2, k2 = 2r: f2 < f1 at r = 0.5) and stays mass 2
    assert tracks.frequencies[:, 0] == pytest.approx(f2, rel=1e-12)
    assert tracks.frequencies[:, 1] == pytest.approx(np.full_like(r, f1), rel=1e-12)
    for p in range(len(r)):
        shape = shapes[p][:, tracks.order[p, 0]]
        assert abs(shape[0]) < 1e-12 and abs(shape[1]) > 0.1
    assert np.all(tracks.mac > 1 - 1e-12)
    assert [(e.kind, e.tracks) for e in tracks.events] == [("crossing", (0, 1))]
    assert r[tracks.events[0].point - 1] < 1.0 < r[tracks.events[0].point]
    # sorted by frequency, the columns would swap at the crossing
    assert list(tracks.order[0]) == [0, 1] and list(tracks.order[-1]) == [1, 0]


def test_coupled_modes_veer_and_exchange_their_shapes():
    r = np.linspace(0.5, 1.5, 41)
    shapes, masses, freqs = _sweep(0.05, r)
    tracks = track_modes(shapes, masses, freqs)
    # the frequencies never cross: each track stays on its branch
    assert np.all(tracks.frequencies[:, 0] < tracks.frequencies[:, 1])
    assert [(e.kind, e.tracks) for e in tracks.events] == [("veering", (0, 1))]
    # the smallest gap is where the uncoupled frequencies would cross, r ≈ 1
    assert abs(r[tracks.events[0].point] - 1.0) <= 0.05
    # the lower branch starts as mass 2 and ends as mass 1: the shapes were exchanged
    first = shapes[0][:, tracks.order[0, 0]]
    last = shapes[-1][:, tracks.order[-1, 0]]
    assert abs(first[1]) > 5 * abs(first[0]) and abs(last[0]) > 5 * abs(last[1])
    assert np.all(tracks.mac > 0.9)  # a fine sweep follows the rotation step by step


def test_tracks_need_the_same_coordinates():
    with pytest.raises(ValueError, match="same coordinates"):
        track_modes([np.eye(2), np.eye(3)])
