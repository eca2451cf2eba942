"""Fitting slosh modes to a CFD record: damped cosines, or one overdamped mode.

Owns the least-squares fits of :mod:`spreadsim.slosh.calibrate`. The antisymmetric surface
elevation and the wall force ``F_x(t)`` of a CFD run are fitted together by a sum of damped
cosines that share their frequencies and damping ratios (:func:`fit_damped_modes`),

    y_s(t) = c_s + sum_n exp(-zeta_n w_n tau) (A_sn cos(w_dn tau) + B_sn sin(w_dn tau)),
    w_dn = w_n sqrt(1 - zeta_n^2),   tau = t - t_min,

or, when the record does not oscillate (:func:`zero_crossings`), by one mode with
``zeta >= 1`` (:func:`fit_overdamped_mode`). ``scipy.optimize.least_squares`` fits all
parameters; each signal's residual is divided by its own residual RMS from a first pass
(so elevation [m] and force [N/m] weigh alike) and the 1-sigma uncertainties are from the
Jacobian, ``cov = s^2 (J^T J)^-1``, inflated by the integrated autocorrelation time of the
residuals (the residual of a CFD record is not white noise: neighbouring samples are not
independent, and without the factor the error bars would be several times too small).
The results are :class:`ModeEstimate` per mode in a :class:`MultiModeFit`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "MIN_PERIODS",
    "FIT_DAMPING_RANGE",
    "ZETA_MAX",
    "CROSSING_BAND",
    "ModeEstimate",
    "MultiModeFit",
    "fit_damped_modes",
    "fit_overdamped_mode",
    "zero_crossings",
    "slow_decay_rate",
]

#: Periods of mode 1 the fit window must hold.
MIN_PERIODS = 2.0
#: Bounds of the fitted damping ratios [-]. A slightly negative ratio (the CFD record
#: gaining energy within the fit's uncertainty) is kept in the model as fitted and applied
#: as 0 (:func:`load_errors`, :meth:`EquivalentSloshModel.from_calibration`); a model file
#: with a ratio outside these bounds is refused.
FIT_DAMPING_RANGE = (-0.2, 0.9)
#: Upper bound of the damping ratio of the overdamped fit [-].
ZETA_MAX = 1.0e3
#: Half width of the band about the equilibrium level a record must leave on both sides
#: for a zero crossing, as a fraction of its largest excursion [-].
CROSSING_BAND = 0.05


@dataclass(frozen=True)
class ModeEstimate:
    """Fitted natural frequency and damping ratio of one mode with 1-sigma uncertainties."""

    order: int  #: n = 1, 3, 5, ...
    frequency_hz: float  #: undamped natural frequency w_n / 2 pi [Hz]
    frequency_sigma_hz: float
    damping_ratio: float  #: zeta_n [-]
    damping_ratio_sigma: float

    @property
    def damped_frequency_hz(self) -> float:
        """w_n sqrt(1 - zeta^2) / 2 pi [Hz]."""
        return self.frequency_hz * math.sqrt(max(1.0 - self.damping_ratio**2, 0.0))


@dataclass(frozen=True)
class MultiModeFit:
    """Result of :func:`fit_damped_modes`; ``modes`` is empty when ``reason`` says why not."""

    modes: tuple[ModeEstimate, ...]
    window_s: tuple[float, float]  #: fitted time window [s]
    n_samples: int
    residual_rms_rel: tuple[float, ...]  #: per signal: residual RMS / RMS of the signal minus its mean
    correlation_factor: float  #: autocorrelation inflation of the covariance [-]
    reason: str | None = None
    #: per signal: offset and (A_n, B_n) per mode, for evaluation (:meth:`evaluate`)
    amplitudes: tuple[tuple[float, ...], ...] = ()
    #: "oscillating" (damped cosines, :func:`fit_damped_modes`) or "overdamped"
    #: (two real exponentials per mode, :func:`fit_overdamped_mode`)
    kind: str = "oscillating"

    @property
    def ok(self) -> bool:
        return self.reason is None and bool(self.modes)

    def evaluate(self, t: np.ndarray, signal: int = 0) -> np.ndarray:
        """The fitted sum of damped cosines (or decaying exponentials) of ``signal`` at times ``t`` [s]."""
        if not self.ok:
            raise ValueError(f"no fit: {self.reason}")
        f = np.array([m.frequency_hz for m in self.modes])
        z = np.array([m.damping_ratio for m in self.modes])
        tau = np.asarray(t, dtype=float) - self.window_s[0]
        amps = np.asarray(self.amplitudes[signal])
        if self.kind == "overdamped":
            return _decay_basis(tau, f, z) @ amps
        return _model(tau, f, z, amps)


def _basis(tau: np.ndarray, f: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Columns 1, then e cos, e sin per mode."""
    w = 2.0 * math.pi * f
    wd = w * np.sqrt(np.clip(1.0 - z * z, 1e-12, None))
    e = np.exp(-np.outer(tau, z * w))
    c, s = np.cos(np.outer(tau, wd)), np.sin(np.outer(tau, wd))
    cols = [np.ones_like(tau)]
    for j in range(f.size):
        cols += [e[:, j] * c[:, j], e[:, j] * s[:, j]]
    return np.column_stack(cols)


def _model(tau: np.ndarray, f: np.ndarray, z: np.ndarray, amps: np.ndarray) -> np.ndarray:
    return _basis(tau, f, z) @ amps


def _autocorrelation_time(r: np.ndarray) -> float:
    """Integrated autocorrelation time 1 + 2 sum rho_k (sum up to the first rho_k <= 0)."""
    r = np.asarray(r, dtype=float) - np.mean(r)
    n = r.size
    if n < 4 or not np.any(r):
        return 1.0
    spec = np.fft.rfft(r, 2 * n)
    acf = np.fft.irfft(spec * np.conj(spec))[:n]
    acf = acf / acf[0]
    tau = 1.0
    for k in range(1, n // 2):
        if acf[k] <= 0.0:
            break
        tau += 2.0 * acf[k]
    return float(tau)


@dataclass(frozen=True)
class _DampedCosines:
    """The least-squares problem of :func:`fit_damped_modes`: signals ``yy`` sampled at
    ``tau`` (window start at 0), each an offset plus damped cosines of ``nm`` shared modes.

    The parameter vector is ``[f (nm), z (nm), amplitudes of signal 0 (1 + 2 nm), …]``.
    """

    tau: np.ndarray
    yy: list[np.ndarray]
    nm: int

    @property
    def ns(self) -> int:
        """Number of signals."""
        return len(self.yy)

    @property
    def la(self) -> int:
        """Linear parameters (offset, cosine and sine amplitudes) per signal."""
        return 1 + 2 * self.nm

    def linear(self, f: np.ndarray, z: np.ndarray) -> list[np.ndarray]:
        """Best amplitudes of every signal for the modes ``f``, ``z`` (linear least squares)."""
        a = _basis(self.tau, f, z)
        return [np.linalg.lstsq(a, y, rcond=None)[0] for y in self.yy]

    def pack(self, f: np.ndarray, z: np.ndarray, amps: list[np.ndarray]) -> np.ndarray:
        return np.concatenate([f, z] + amps)

    def unpack(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
        nm, la = self.nm, self.la
        return p[:nm], p[nm : 2 * nm], [p[2 * nm + i * la : 2 * nm + (i + 1) * la] for i in range(self.ns)]

    def resid(self, p: np.ndarray, w: np.ndarray) -> np.ndarray:
        """Residuals of all signals, each divided by its weight ``w[i]``."""
        f, z, amps = self.unpack(p)
        a = _basis(self.tau, f, z)
        return np.concatenate([(a @ amps[i] - self.yy[i]) / w[i] for i in range(self.ns)])

    def linear_cost(self, f: np.ndarray, z: np.ndarray, scale: np.ndarray) -> float:
        """Sum of the scaled squared residuals with the best amplitudes for ``f``, ``z``."""
        a = _basis(self.tau, f, z)
        return sum(
            float(np.sum((a @ np.linalg.lstsq(a, y, rcond=None)[0] - y) ** 2)) / sc**2 for y, sc in zip(self.yy, scale)
        )


def _start_point(problem: _DampedCosines, f0: np.ndarray, damping_ratio: float, scale: np.ndarray) -> np.ndarray:
    """Start parameters: the theory frequencies, the lowest one scanned by linear least
    squares (the CFD modes sit a few % below potential theory), and their best amplitudes."""
    nm = problem.nm
    z_start = np.full(nm, damping_ratio)
    scan = np.arange(0.80, 1.101, 0.01)
    costs = [problem.linear_cost(f0 * np.where(np.arange(nm) == 0, s, 1.0), z_start, scale) for s in scan]
    f_start = f0 * np.where(np.arange(nm) == 0, scan[int(np.argmin(costs))], 1.0)
    return problem.pack(f_start, z_start, problem.linear(f_start, z_start))


def _two_pass_fit(
    problem: _DampedCosines, p0: np.ndarray, lo: np.ndarray, hi: np.ndarray, scale: np.ndarray
) -> tuple[Any, np.ndarray]:
    """Nonlinear least squares weighted by the signals' spread, then again weighted by each
    signal's residual RMS; the second solution and its weights."""
    from scipy.optimize import least_squares

    best = least_squares(problem.resid, p0, bounds=(lo, hi), args=(scale,), x_scale="jac", method="trf")
    r0 = problem.resid(best.x, np.ones(problem.ns)).reshape(problem.ns, -1)
    w = np.array([max(float(np.sqrt(np.mean(r * r))), 1e-300) for r in r0])
    return least_squares(problem.resid, best.x, bounds=(lo, hi), args=(w,), x_scale="jac", method="trf"), w


def _bound_reached(x: np.ndarray, lo: np.ndarray, hi: np.ndarray, orders: tuple[int, ...]) -> str | None:
    """Which frequency or damping ratio of ``x`` (``nm`` each, first) sits at its bound (None: none)."""
    nm = len(orders)
    at_bound = np.isclose(x[: 2 * nm], lo[: 2 * nm], rtol=1e-6, atol=1e-9) | np.isclose(
        x[: 2 * nm], hi[: 2 * nm], rtol=1e-6, atol=1e-9
    )
    if not np.any(at_bound):
        return None
    k = int(np.nonzero(at_bound)[0][0])
    what = "frequency" if k < nm else "damping ratio"
    return f"the {what} of mode {orders[k % nm]} is at its bound"


def _sigmas(problem: _DampedCosines, sol: Any, w: np.ndarray) -> tuple[np.ndarray, float, np.ndarray] | str:
    """1-sigma of the frequencies and damping ratios (``cov = s² (JᵀJ)⁻¹`` times the
    residuals' autocorrelation time), that time, and the unweighted residuals per signal;
    or why there are none."""
    r = sol.fun
    n, p = r.size, sol.x.size
    s2 = float(r @ r) / max(n - p, 1)
    jac = sol.jac
    try:
        cov = s2 * np.linalg.inv(jac.T @ jac)
    except np.linalg.LinAlgError:
        return "singular Jacobian"
    rr = r.reshape(problem.ns, -1) * w[:, None]
    corr = max(_autocorrelation_time(ri) for ri in rr)
    cov = cov * max(corr, 1.0)
    sig = np.sqrt(np.clip(np.diag(cov)[: 2 * problem.nm], 0.0, None))
    if not np.all(np.isfinite(sig)):
        return "non-finite covariance"
    return sig, corr, rr


def fit_damped_modes(
    t: np.ndarray,
    signals: Sequence[np.ndarray],
    frequencies_hz: Sequence[float],
    orders: Sequence[int] | None = None,
    damping_ratio: float = 0.05,
    t_min: float = 0.0,
    t_max: float | None = None,
    min_periods: float = MIN_PERIODS,
) -> MultiModeFit:
    """Fit sums of damped cosines with shared frequencies and damping ratios to signals.

    Parameters
    ----------
    t
        Sample times [s] (shared by all signals).
    signals
        One or more records sampled at ``t`` (e.g. an elevation [m] and a force [N/m]);
        each gets its own offset and amplitudes, all share the modes.
    frequencies_hz
        Start values of the natural frequencies (e.g. potential theory) [Hz], lowest first.
    orders
        Mode orders for the labels (default 1, 3, 5, ...).
    damping_ratio
        Start value of every damping ratio [-].
    t_min, t_max
        Fit window [s] (``t_max`` default: the last sample).
    min_periods
        The window must hold at least this many periods of the lowest start frequency.

    Returns
    -------
    MultiModeFit
        ``modes`` with natural frequencies, damping ratios and 1-sigma uncertainties
        (``cov = s^2 (J^T J)^-1`` of the weighted residuals, times the residuals'
        integrated autocorrelation time), or no modes and a ``reason`` (record too
        short, no convergence, a parameter at its bound, singular Jacobian).
    """
    t = np.asarray(t, dtype=float)
    ys = [np.asarray(y, dtype=float) for y in signals]
    f0 = np.asarray(frequencies_hz, dtype=float)
    nm = f0.size
    orders = tuple(int(o) for o in orders) if orders is not None else tuple(2 * j + 1 for j in range(nm))
    t_hi = float(t[-1]) if t_max is None else float(min(t_max, t[-1]))
    sel = (t >= t_min) & (t <= t_hi)
    tt = t[sel]
    window = (float(tt[0]) if tt.size else float(t_min), float(tt[-1]) if tt.size else float(t_min))

    def refuse(reason: str, n: int = int(sel.sum())) -> MultiModeFit:
        return MultiModeFit((), window, n, (), float("nan"), reason)

    if nm < 1 or not np.all(np.isfinite(f0)) or np.any(f0 <= 0):
        return refuse("no valid start frequencies")
    periods = (window[1] - window[0]) * f0[0]
    if periods < min_periods:
        return refuse(
            f"record too short: {periods:.2f} periods of mode {orders[0]} "
            f"({window[1] - window[0]:.2f} s from t = {window[0]:.2f} s) < {min_periods:g}"
        )
    yy = [y[sel] for y in ys]
    if tt.size < 4 * (1 + 2 * nm) * len(yy):
        return refuse(f"too few samples ({tt.size}) for {nm} modes")
    if not all(np.all(np.isfinite(y)) for y in yy):
        return refuse("non-finite samples in the window")
    problem = _DampedCosines(tt - tt[0], yy, nm)
    scale = np.array([max(float(np.std(y)), 1e-300) for y in yy])
    z_lo, z_hi = FIT_DAMPING_RANGE
    lo = np.concatenate([0.6 * f0, np.full(nm, z_lo), np.full(problem.ns * problem.la, -np.inf)])
    hi = np.concatenate([1.4 * f0, np.full(nm, z_hi), np.full(problem.ns * problem.la, np.inf)])
    sol, w = _two_pass_fit(problem, _start_point(problem, f0, damping_ratio, scale), lo, hi, scale)
    if not sol.success:
        return refuse(f"fit did not converge: {sol.message}")
    bound = _bound_reached(sol.x, lo, hi, orders)
    if bound is not None:
        return refuse(f"fit did not converge: {bound}")
    sigmas = _sigmas(problem, sol, w)
    if isinstance(sigmas, str):
        return refuse(f"fit did not converge: {sigmas}")
    sig, corr, rr = sigmas
    f, z, amps = problem.unpack(sol.x)
    modes = tuple(
        ModeEstimate(orders[j], float(f[j]), float(sig[j]), float(z[j]), float(sig[nm + j])) for j in range(nm)
    )
    rms_rel = tuple(float(np.sqrt(np.mean(ri * ri)) / max(float(np.std(yi)), 1e-300)) for ri, yi in zip(rr, yy))
    return MultiModeFit(
        modes, window, int(tt.size), rms_rel, float(corr), None, tuple(tuple(float(v) for v in a) for a in amps)
    )


def _decay_basis(tau: np.ndarray, f: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Columns 1, then per mode (z >= 1) ``exp(-r1 tau)`` and ``(exp(-r1 tau) - exp(-r2 tau)) / (r2 - r1)``,
    ``r_1,2 = w (z -+ sqrt(z^2 - 1))``: the same span as the two exponentials, but well conditioned
    at critical damping, where the second column becomes ``tau exp(-w tau)``."""
    w = 2.0 * math.pi * f
    mu = w * np.sqrt(np.clip((z - 1.0) * (z + 1.0), 0.0, None))
    r1 = w * w / (z * w + mu)  # the slow rate w (z - sqrt(z^2 - 1)) without cancellation
    cols = [np.ones_like(tau)]
    for j in range(f.size):
        e1 = np.exp(-r1[j] * tau)
        second = e1 * tau if mu[j] == 0.0 else e1 * (-np.expm1(-2.0 * mu[j] * tau)) / (2.0 * mu[j])
        cols += [e1, second]
    return np.column_stack(cols)


def slow_decay_rate(frequency_hz: float, damping_ratio: float) -> float:
    """Slowest decay rate of a mode [1/s]: ``zeta w`` below critical damping, ``w (zeta - sqrt(zeta^2 - 1))`` above."""
    w = 2.0 * math.pi * frequency_hz
    if damping_ratio <= 1.0:
        return damping_ratio * w
    return w / (damping_ratio + math.sqrt((damping_ratio - 1.0) * (damping_ratio + 1.0)))


def zero_crossings(y: np.ndarray, level: float = 0.0, band: float = CROSSING_BAND) -> int:
    """How often ``y`` crosses ``level``, counted only when it leaves the band ``level +- band * max|y - level|``
    on the other side (noise about the level does not count)."""
    d = np.asarray(y, dtype=float) - level
    if d.size == 0 or not np.any(d):
        return 0
    eps = band * float(np.max(np.abs(d)))
    side = np.where(d > eps, 1, np.where(d < -eps, -1, 0))
    s = side[side != 0]
    return int(np.count_nonzero(s[1:] != s[:-1]))


def fit_overdamped_mode(
    t: np.ndarray,
    signals: Sequence[np.ndarray],
    frequency_hz: float,
    equilibria: Sequence[float] | None = None,
    order: int = 1,
    t_min: float = 0.0,
    t_max: float | None = None,
    min_periods: float = MIN_PERIODS,
    zeta_max: float = ZETA_MAX,
) -> MultiModeFit:
    """Fit one critically damped or overdamped mode (``zeta >= 1``) to non-oscillating records.

    Each signal is its equilibrium value plus the free response of an oscillator of natural
    frequency ``w = 2 pi frequency_hz`` (held: potential theory; an overdamped record does not
    show its frequency) and damping ratio ``zeta``,

        y_s(tau) = c_s + A_s exp(-r1 tau) + B_s (exp(-r1 tau) - exp(-r2 tau)) / (r2 - r1),
        r_1,2 = w (zeta -+ sqrt(zeta^2 - 1)),

    ``tau = t - t_min`` (the second term ``B_s tau exp(-w tau)`` at critical damping).
    ``zeta`` (bounds 1 and ``zeta_max``) and the amplitudes are fitted by
    ``scipy.optimize.least_squares`` from the best ``zeta`` of a logarithmic scan, with each
    signal weighted by its residual RMS of a first pass; ``c_s`` is fixed at ``equilibria``
    (the end of a linear decay is the static equilibrium; free, a slow decay and the offset
    cannot be told apart). The 1-sigma uncertainty of ``zeta`` is from the Jacobian times the
    residuals' integrated autocorrelation time, as in :func:`fit_damped_modes`.

    Parameters
    ----------
    t
        Sample times [s].
    signals
        Records sampled at ``t``, sharing the mode.
    frequency_hz
        Natural frequency of the mode [Hz] (not fitted; its ``frequency_sigma_hz`` is NaN).
    equilibria
        Equilibrium value of each signal (default 0).
    order
        Mode order for the label.
    t_min, t_max
        Fit window [s].
    min_periods
        The window must hold this many periods of ``frequency_hz``.
    zeta_max
        Upper bound of the damping ratio: a fit at it means no relaxation to measure.

    Returns
    -------
    MultiModeFit
        ``kind = "overdamped"``, one mode, or no mode and a ``reason``.
    """
    from scipy.optimize import least_squares

    t = np.asarray(t, dtype=float)
    ys = [np.asarray(y, dtype=float) for y in signals]
    eq = [0.0] * len(ys) if equilibria is None else [float(c) for c in equilibria]
    if len(eq) != len(ys):
        raise ValueError("equilibria: one value per signal")
    t_hi = float(t[-1]) if t_max is None else float(min(t_max, t[-1]))
    sel = (t >= t_min) & (t <= t_hi)
    tt = t[sel]
    window = (float(tt[0]) if tt.size else float(t_min), float(tt[-1]) if tt.size else float(t_min))

    def refuse(reason: str) -> MultiModeFit:
        return MultiModeFit((), window, int(sel.sum()), (), float("nan"), reason, kind="overdamped")

    if not (math.isfinite(frequency_hz) and frequency_hz > 0.0):
        return refuse("no valid frequency")
    periods = (window[1] - window[0]) * frequency_hz
    if periods < min_periods:
        return refuse(
            f"record too short: {periods:.2f} periods of mode {order} "
            f"({window[1] - window[0]:.2f} s from t = {window[0]:.2f} s) < {min_periods:g}"
        )
    yy = [y[sel] - c for y, c in zip(ys, eq)]
    if tt.size < 12 * len(yy):
        return refuse(f"too few samples ({tt.size})")
    if not all(np.all(np.isfinite(y)) for y in yy):
        return refuse("non-finite samples in the window")
    tau = tt - tt[0]
    f = np.array([float(frequency_hz)])
    ns = len(yy)

    def amps_for(z: float) -> tuple[np.ndarray, list[np.ndarray]]:
        a = _decay_basis(tau, f, np.array([z]))[:, 1:]
        return a, [np.linalg.lstsq(a, y, rcond=None)[0] for y in yy]

    def resid(p: np.ndarray, w: np.ndarray) -> np.ndarray:
        a = _decay_basis(tau, f, p[:1])[:, 1:]
        return np.concatenate([(a @ p[1 + 2 * i : 3 + 2 * i] - yy[i]) / w[i] for i in range(ns)])

    scale = np.array([max(float(np.sqrt(np.mean(y * y))), 1e-300) for y in yy])
    grid = np.exp(np.linspace(0.0, math.log(zeta_max), 121))
    costs = []
    for z in grid:
        a, amps = amps_for(float(z))
        costs.append(sum(float(np.sum((a @ c - y) ** 2)) / sc**2 for c, y, sc in zip(amps, yy, scale)))
    z0 = float(grid[int(np.argmin(costs))])
    p0 = np.concatenate([[z0], *amps_for(z0)[1]])
    lo = np.concatenate([[1.0], np.full(2 * ns, -np.inf)])
    hi = np.concatenate([[zeta_max], np.full(2 * ns, np.inf)])
    p0[0] = min(max(p0[0], 1.0), zeta_max * (1.0 - 1e-9))
    first = least_squares(resid, p0, bounds=(lo, hi), args=(scale,), x_scale="jac", method="trf")
    r0 = resid(first.x, np.ones(ns)).reshape(ns, -1)
    w = np.array([max(float(np.sqrt(np.mean(r * r))), 1e-300) for r in r0])
    sol = least_squares(resid, first.x, bounds=(lo, hi), args=(w,), x_scale="jac", method="trf")
    if not sol.success:
        return refuse(f"fit did not converge: {sol.message}")
    r = sol.fun
    s2 = float(r @ r) / max(r.size - sol.x.size, 1)
    try:
        cov = s2 * np.linalg.inv(sol.jac.T @ sol.jac)
    except np.linalg.LinAlgError:
        cov = np.full((sol.x.size, sol.x.size), np.nan)
    rr = r.reshape(ns, -1) * w[:, None]
    corr = max(_autocorrelation_time(ri) for ri in rr)
    sig_z = float(np.sqrt(max(float(cov[0, 0]), 0.0) * max(corr, 1.0))) if np.isfinite(cov[0, 0]) else float("nan")
    z = float(sol.x[0])
    mode = ModeEstimate(int(order), float(frequency_hz), float("nan"), z, sig_z)
    rms_rel = tuple(float(np.sqrt(np.mean(ri * ri)) / max(float(np.std(yi)), 1e-300)) for ri, yi in zip(rr, yy))
    amplitudes = tuple((c, float(sol.x[1 + 2 * i]), float(sol.x[2 + 2 * i])) for i, c in enumerate(eq))
    return MultiModeFit((mode,), window, int(tt.size), rms_rel, float(corr), None, amplitudes, kind="overdamped")
