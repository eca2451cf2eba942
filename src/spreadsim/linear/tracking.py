"""Following modes from one operating point to the next (frequency maps).

At each point of a sweep (trolley position, fill level) the eigenvectors come out
sorted by frequency; when two frequencies cross, "the third mode" is a different mode
on either side. :func:`track_modes` matches the modes of neighbouring points by the
mass-weighted modal assurance criterion

    MAC(a, b) = |φ_aᴴ M φ_b|² / ((φ_aᴴ M φ_a)(φ_bᴴ M φ_b)),

with the optimal one-to-one assignment (Hungarian method, maximum total MAC), so that a
track keeps one physical mode through frequency crossings. Where two modes' frequencies
approach without crossing while their shapes rotate into each other (curve veering,
a coupling between them), the tracks follow the frequency branches and the event is
reported as a veering rather than a crossing.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.optimize

__all__ = ["mac_matrix", "TrackEvent", "ModeTracks", "track_modes", "VEERING_ROTATION", "VEERING_APPROACH"]

#: total rotation of a pair's shapes into each other [rad] from which an approach
#: without crossing counts as veering (π/4: the shapes are at least half exchanged)
VEERING_ROTATION = np.pi / 4
#: a veering pair's smallest frequency gap is below this fraction of its gap at both
#: ends of the sweep
VEERING_APPROACH = 0.5


def mac_matrix(a: np.ndarray, b: np.ndarray, mass: np.ndarray | None = None) -> np.ndarray:
    """Modal assurance criterion between the columns of ``a`` and of ``b``.

    Parameters
    ----------
    a, b : (n, n_a), (n, n_b) arrays, real or complex
        Mode shapes as columns, in the same coordinates.
    mass : (n, n) array, optional
        Weighting matrix (the mass matrix: a unit-independent MAC for coordinates of
        mixed units); identity if None.

    Returns
    -------
    (n_a, n_b) array
        MAC values in [0, 1]; 0 for a zero column.
    """
    a = np.asarray(a)
    b = np.asarray(b)
    w = np.eye(a.shape[0]) if mass is None else np.asarray(mass)
    cross = a.conj().T @ w @ b
    na = np.real(np.einsum("ij,ij->j", a.conj(), w @ a))
    nb = np.real(np.einsum("ij,ij->j", b.conj(), w @ b))
    norm = np.outer(na, nb)
    return np.divide(np.abs(cross) ** 2, norm, out=np.zeros(norm.shape), where=norm > 0)


@dataclass(frozen=True)
class TrackEvent:
    """A crossing or a veering of two tracks.

    Attributes
    ----------
    kind : str
        ``"crossing"`` (the frequencies swap order, each track keeps its shape) or
        ``"veering"`` (they approach and separate again while the shapes exchange).
    point : int
        Index of the sweep point at (crossing: just after) the event; for a veering
        the point of the smallest frequency gap.
    tracks : tuple of int
        The two tracks (columns of :attr:`ModeTracks.frequencies`).
    """

    kind: str
    point: int
    tracks: tuple[int, int]


@dataclass(frozen=True)
class ModeTracks:
    """Modes followed through a sweep.

    Attributes
    ----------
    order : (n_points, n_modes) int
        ``order[p, j]``: column of point ``p``'s eigenvectors on track ``j`` (track ``j``
        starts at the ``j``-th mode of the first point).
    mac : (n_points, n_modes)
        MAC of each track between point ``p − 1`` and ``p`` (1 at the first point); a low
        value says the step was too coarse to follow that mode safely.
    frequencies : (n_points, n_modes) or None
        Frequencies along each track when given [Hz].
    events : tuple of TrackEvent
        Crossings and veerings (frequencies needed).
    """

    order: np.ndarray
    mac: np.ndarray
    frequencies: np.ndarray | None
    events: tuple[TrackEvent, ...]


def _events(freqs: np.ndarray, rotation: np.ndarray, min_rotation: float) -> tuple[TrackEvent, ...]:
    """Crossings (order swaps) and veerings (approach with shape exchange) of track pairs.

    ``rotation[p, i, j]``: rotation angle of track ``i``'s shape towards track ``j``'s in
    the step ``p − 1 → p`` (``asin √MAC`` of the cross terms)."""
    n_p, n_m = freqs.shape
    out: list[TrackEvent] = []
    for i in range(n_m):
        for j in range(i + 1, n_m):
            d = freqs[:, i] - freqs[:, j]
            if not np.all(np.isfinite(d)):
                continue
            swaps = np.nonzero(np.sign(d[1:]) * np.sign(d[:-1]) < 0)[0]
            out += [TrackEvent("crossing", int(p + 1), (i, j)) for p in swaps]
            if swaps.size or float(np.sum(0.5 * (rotation[1:, i, j] + rotation[1:, j, i]))) < min_rotation:
                continue
            gap = np.abs(d) / np.maximum(np.abs(freqs[:, i]) + np.abs(freqs[:, j]), 1e-300)
            p = int(np.argmin(gap))
            lo, hi = sorted((freqs[p, i], freqs[p, j]))
            between = np.any((freqs[p] > lo) & (freqs[p] < hi))
            # a veering: the two frequencies approach (the gap has a minimum well below
            # its size at the ends of the sweep) as neighbours, with no mode between them
            if not between and gap[p] < VEERING_APPROACH * min(gap[0], gap[-1]):
                out.append(TrackEvent("veering", p, (i, j)))
    return tuple(sorted(out, key=lambda e: (e.point, e.tracks)))


def track_modes(
    shapes: Sequence[np.ndarray],
    masses: Sequence[np.ndarray] | None = None,
    frequencies: Sequence[np.ndarray] | None = None,
    min_rotation: float = VEERING_ROTATION,
) -> ModeTracks:
    """Follow the modes of a sweep by the MAC between neighbouring points.

    Parameters
    ----------
    shapes
        Mode shapes at each point, ``(n, n_modes)`` each (columns; the same coordinates
        and number of modes at every point; mass-normalized or not, the MAC does not care).
    masses
        Mass matrix at each point (``(n, n)``); the MAC of a step weights with the mean of
        the two points' matrices. Identity if None.
    frequencies
        Frequencies at each point (``(n_modes,)``) [Hz], for the tracked frequencies and
        the crossing/veering events.
    min_rotation
        Total shape rotation [rad] of a non-crossing pair from which it is a veering.

    Returns
    -------
    ModeTracks
    """
    n_points = len(shapes)
    if n_points == 0:
        raise ValueError("track_modes: no points")
    n_modes = shapes[0].shape[1]
    if any(s.shape != shapes[0].shape for s in shapes):
        raise ValueError("track_modes: every point needs the same coordinates and number of modes")
    order = np.zeros((n_points, n_modes), dtype=int)
    order[0] = np.arange(n_modes)
    mac = np.ones((n_points, n_modes))
    rotation = np.zeros((n_points, n_modes, n_modes))
    for p in range(1, n_points):
        weight = None if masses is None else 0.5 * (np.asarray(masses[p - 1]) + np.asarray(masses[p]))
        prev = shapes[p - 1][:, order[p - 1]]
        m = mac_matrix(prev, shapes[p], weight)
        rows, cols = scipy.optimize.linear_sum_assignment(-m)
        order[p, rows] = cols
        step = m[:, order[p]]  # (track at p-1, track at p)
        mac[p] = np.diag(step)
        rotation[p] = np.arcsin(np.sqrt(np.clip(step, 0.0, 1.0)))
        np.fill_diagonal(rotation[p], 0.0)
    freqs = None
    events: tuple[TrackEvent, ...] = ()
    if frequencies is not None:
        freqs = np.array([np.asarray(frequencies[p])[order[p]] for p in range(n_points)], dtype=float)
        events = _events(freqs, rotation, min_rotation)
    return ModeTracks(order=order, mac=mac, frequencies=freqs, events=events)
