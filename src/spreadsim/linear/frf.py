"""Frequency response functions and their decomposition into mode contributions.

``H(s) = (Cd + s Cv + s² Ca)(K + s C + s² M)⁻¹ (B + s Bv) + Du`` at ``s = iω`` is
evaluated directly (one batched complex solve per frequency). The modal form

    H(s) = Σ_k (C_s v_k)(w_k B_s) / (s − λ_k) + D + s E

from the state matrix's eigenvectors ``V`` (``w_k`` rows of ``V⁻¹``) splits the same
response into one term per mode plus the direct term ``D + sE``; the terms sum to the
direct FRF to round-off. ``E = Ca M⁻¹ Bv`` is the improper part: the acceleration
of a mass driven through a damper by a prescribed displacement follows the
displacement's rate instantly (see :func:`output_state_matrices`).
"""

from __future__ import annotations

import numpy as np

from .modes import DampedModes
from .system import SecondOrderSystem

__all__ = ["frequency_grid", "frequency_response", "output_state_matrices", "modal_contributions", "peak"]


def frequency_grid(
    f_min: float, f_max: float, n: int, modes: DampedModes | None = None, points_per_peak: int = 41
) -> np.ndarray:
    """Log-spaced frequencies [Hz] in ``[f_min, f_max]``, refined around resonances.

    Around each oscillatory mode ``points_per_peak`` extra points span ±5 half-power
    bandwidths (``2ζf``; at least ±0.5 % of ``f``), so the peak of an FRF is resolved
    whatever the grid density.
    """
    if not 0.0 < f_min < f_max:
        raise ValueError(f"frequency_grid: need 0 < f_min < f_max, got {f_min:g}, {f_max:g}")
    grid = [np.geomspace(f_min, f_max, n)]
    poles: list[float] = []
    if modes is not None:
        for i in modes.oscillatory:
            f, zeta = modes.frequencies_hz[i], modes.damping_ratios[i]
            f_peak = f * np.sqrt(max(1.0 - 2.0 * zeta**2, 0.0)) if zeta < 0.7 else f
            half = max(5.0 * zeta * f, 0.005 * f)
            pts = f_peak + np.linspace(-half, half, points_per_peak)
            grid.append(pts[(pts >= f_min) & (pts <= f_max)])
            if zeta <= UNDAMPED:
                poles.append(f)
    out = np.unique(np.concatenate(grid))
    for f in poles:  # an undamped mode's pole is on the axis: the response there is unbounded
        out = out[np.abs(out - f) > POLE_GAP * f]
    return out


#: Damping ratio at or below which a mode counts as undamped (its FRF peak is unbounded).
UNDAMPED = 1e-9
#: Relative distance from an undamped pole inside which no FRF point is evaluated.
POLE_GAP = 1e-6


def frequency_response(system: SecondOrderSystem, frequencies_hz: np.ndarray, chunk: int = 64) -> np.ndarray:
    """FRF ``H[f, output, input]`` (complex, output unit per input unit).

    Solved ``chunk`` frequencies at a time, so memory stays ∝ chunk·n² for large models.
    """
    f_all = np.asarray(frequencies_hz, dtype=float)
    H = np.empty((len(f_all), len(system.outputs), len(system.inputs)), dtype=complex)
    B = system.B.astype(complex)
    Bv = system.Bv.astype(complex)
    for start in range(0, len(f_all), chunk):
        f = f_all[start : start + chunk].copy()
        try:
            H[start : start + chunk] = _response(system, f, B, Bv)
        except np.linalg.LinAlgError:  # a frequency on an undamped pole: evaluate beside it
            for k in range(len(f)):
                for shift in (0.0, POLE_GAP, -POLE_GAP):
                    try:
                        H[start + k] = _response(system, f[k : k + 1] * (1.0 + shift), B, Bv)[0]
                        break
                    except np.linalg.LinAlgError:
                        continue
    return H


def _response(system: SecondOrderSystem, f: np.ndarray, B: np.ndarray, Bv: np.ndarray) -> np.ndarray:
    s = 2j * np.pi * f[:, None, None]
    Z = system.K[None] + s * system.C[None] + s**2 * system.M[None]
    X = np.linalg.solve(Z, B[None] + s * Bv[None])
    return (system.Cd[None] + s * system.Cv[None] + s**2 * system.Ca[None]) @ X + system.Du[None]


def output_state_matrices(system: SecondOrderSystem) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """First-order ``(B_s, C_s, D, E)``: ``ẋ = A x + B_s u``, ``y = C_s x + D u + E u̇``.

    The state is ``x = (q, q̇ − M⁻¹Bv u)``, which removes ``u̇`` from the state
    equation (``A`` is :func:`~spreadsim.linear.modes.state_matrix`):

        B_s = [M⁻¹Bv; M⁻¹(B − C M⁻¹Bv)],    C_s = [Cd − Ca M⁻¹K, Cv − Ca M⁻¹C],
        D = Du + Cv M⁻¹Bv + Ca M⁻¹(B − C M⁻¹Bv),    E = Ca M⁻¹Bv.

    ``E`` is zero unless an acceleration output sees an input-rate force at once (a
    mass pushed through a damper by a prescribed displacement); then ``H`` grows as
    ``s E`` and is improper in ``u`` (see :mod:`~spreadsim.linear.statespace` for
    the proper realization with the input's rate). Without ``Bv`` the state is
    ``(q, q̇)`` and ``E = 0``.
    """
    minv_k = np.linalg.solve(system.M, system.K)
    minv_c = np.linalg.solve(system.M, system.C)
    minv_b = np.linalg.solve(system.M, system.B)
    minv_bv = np.linalg.solve(system.M, system.Bv)
    lower = minv_b - minv_c @ minv_bv
    Bs = np.vstack([minv_bv, lower])
    Cs = np.hstack([system.Cd - system.Ca @ minv_k, system.Cv - system.Ca @ minv_c])
    D = system.Du + system.Cv @ minv_bv + system.Ca @ lower
    E = system.Ca @ minv_bv
    return Bs, Cs, D, E


def modal_contributions(
    system: SecondOrderSystem,
    modes: DampedModes,
    frequencies_hz: np.ndarray,
    output: int | None = None,
    input: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Contribution of each listed mode to the FRF, and the direct term.

    Parameters
    ----------
    output, input
        Indices of one output/input pair; both ``None`` decomposes every pair
        (memory ∝ modes × frequencies × outputs × inputs: for small systems).

    Returns
    -------
    contributions : (n_modes, n_f, n_y, n_u) complex, or (n_modes, n_f) for one pair
        Term of mode k (both members of a conjugate pair) in ``H``. The modes of a
        defective cluster (``modes.defective``) share one term, given to the first
        of them: the rest of the direct FRF.
    direct : (n_f, n_y, n_u) complex, or (n_f,) for one pair
        Direct term ``D + iωE`` (:func:`output_state_matrices`): the feed-through
        ``D`` of acceleration outputs and inputs' direct terms, plus ``iωE`` of
        acceleration outputs driven by an input's rate.
    """
    Bs, Cs, D, E = output_state_matrices(system)
    s = 2j * np.pi * np.asarray(frequencies_hz, dtype=float)
    V, W, lam = modes.state_vectors, modes.state_inverse, modes.state_eigenvalues
    one = output is not None and input is not None
    left = (Cs[[output]] if one else Cs) @ V  # (n_y, 2n)
    right = W @ (Bs[:, [input]] if one else Bs)  # (2n, n_u)
    poles = 1.0 / (s[None, :] - lam[:, None])  # (2n, n_f)
    owner = np.full(len(lam), -1)
    for k, cols in enumerate(modes.members):
        if k not in modes.defective:
            owner[list(cols)] = k
    out = np.zeros((len(modes.members), len(s), left.shape[0], right.shape[1]), dtype=complex)
    for c in np.nonzero(owner >= 0)[0]:
        out[owner[c]] += poles[c][:, None, None] * np.outer(left[:, c], right[c])[None]
    D_pair, E_pair = (D[[output]][:, [input]], E[[output]][:, [input]]) if one else (D, E)
    direct = D_pair[None].astype(complex) + s[:, None, None] * E_pair[None]
    if modes.defective:
        # A Jordan block has no per-mode split: its modes together carry the rest of H.
        H = frequency_response(system, frequencies_hz)
        H = H[:, [output]][:, :, [input]] if one else H
        out[modes.defective[0]] = H - direct - out.sum(axis=0)
    if one:
        return out[:, :, 0, 0], direct[:, 0, 0]
    return out, direct


def peak(frequencies_hz: np.ndarray, magnitude: np.ndarray) -> tuple[float, float]:
    """Highest interior local maximum ``(f [Hz], |H|)``; the global maximum if none.

    Interior maxima exclude the ``1/ω²`` growth of displacement FRFs towards 0 Hz on
    rigid-body modes, which is not a resonance.
    """
    m = np.asarray(magnitude)
    inner = np.nonzero((m[1:-1] > m[:-2]) & (m[1:-1] >= m[2:]))[0] + 1
    k = int(inner[np.argmax(m[inner])]) if len(inner) else int(np.argmax(m))
    return float(frequencies_hz[k]), float(m[k])
