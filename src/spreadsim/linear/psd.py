"""Power spectral densities: linear-model prediction and Welch estimate of a signal.

All spectra are one-sided [unit²/Hz], so ``∫₀^∞ S(f) df`` is the variance.

The random input of the time-domain check is a white Gaussian sequence of interval
``dt`` and variance ``σ² = S₀ / (2 dt)``, linearly interpolated between samples (that
is how force tables enter the models). Linear interpolation is the convolution with a
triangle of base ``2 dt``, so the input's one-sided PSD is exactly

    S_u(f) = S₀ · sinc⁴(f dt),     sinc(x) = sin(πx)/(πx),

which is flat (S₀) well below ``1/dt`` and is what the linear prediction uses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal
import scipy.stats

__all__ = [
    "interpolated_white_psd",
    "response_psd",
    "random_force_table",
    "WelchEstimate",
    "welch_psd",
    "confidence_factors",
]


def interpolated_white_psd(frequencies_hz: np.ndarray, level: float, dt: float) -> np.ndarray:
    """One-sided PSD of a linearly interpolated white sequence of PSD ``level`` [unit²/Hz]."""
    return level * np.sinc(np.asarray(frequencies_hz) * dt) ** 4


def response_psd(frf: np.ndarray, input_psd: np.ndarray) -> np.ndarray:
    """``S_y = |H|² S_u`` for one input (arrays over frequency)."""
    return np.abs(frf) ** 2 * input_psd


def random_force_table(duration: float, dt: float, level: float, seed: int, component: int) -> np.ndarray:
    """``[[t, F_x, F_y, F_z], ...]`` with white Gaussian samples in ``component`` (0, 1, 2).

    ``level`` is the one-sided PSD S₀ [N²/Hz]; the sample standard deviation is
    ``sqrt(S₀ / (2 dt))``. The same seed gives the same table.
    """
    if duration <= 0 or dt <= 0:
        raise ValueError("random_force_table: duration and dt must be > 0")
    n = int(round(duration / dt)) + 1
    rng = np.random.default_rng(seed)
    table = np.zeros((n, 4))
    table[:, 0] = np.arange(n) * dt
    table[:, 1 + component] = rng.standard_normal(n) * np.sqrt(level / (2.0 * dt))
    return table


@dataclass(frozen=True)
class WelchEstimate:
    """Welch PSD estimate with its equivalent degrees of freedom."""

    frequencies_hz: np.ndarray
    psd: np.ndarray
    dof: float
    segments: int


def welch_psd(signal: np.ndarray, fs: float, segment_s: float) -> WelchEstimate:
    """Welch PSD (Hann window, 50 % overlap, mean removed) of a sampled signal.

    The degrees of freedom follow Welch (1967) for 50 %-overlapped Hann segments:
    ``ν = 2K / (1 + 2 ρ²)`` with ``ρ = 0.167`` the correlation of adjacent segments.
    """
    nperseg = int(round(segment_s * fs))
    if nperseg < 8 or nperseg > len(signal):
        raise ValueError(f"welch_psd: segment of {nperseg} samples does not fit a signal of {len(signal)}")
    f, p = scipy.signal.welch(
        signal, fs=fs, window="hann", nperseg=nperseg, noverlap=nperseg // 2, detrend="constant", scaling="density"
    )
    k = 1 + (len(signal) - nperseg) // (nperseg - nperseg // 2)
    dof = 2.0 * k / (1.0 + 2.0 * 0.167**2)
    return WelchEstimate(frequencies_hz=f, psd=p, dof=dof, segments=k)


def confidence_factors(dof: float, confidence: float = 0.99) -> tuple[float, float]:
    """Factors ``(lo, hi)``: the true PSD lies in ``[Ŝ·lo, Ŝ·hi]`` with ``confidence``.

    From ``ν Ŝ / S ~ χ²_ν``.
    """
    alpha = 1.0 - confidence
    return dof / scipy.stats.chi2.ppf(1.0 - alpha / 2, dof), dof / scipy.stats.chi2.ppf(alpha / 2, dof)
