"""The equivalent slosh model calibrated on a CFD run: multi-mode fit and load check.

The antisymmetric surface elevation at the observation sections and the wall force
``F_x(t)`` of a :class:`~spreadsim.slosh.result.SloshResult` are fitted together, in the
part of the record where the loading is constant (after the initial-velocity start or the
last change of the hopper acceleration), by a sum of damped cosines that share their
frequencies and damping ratios:

    y_s(t) = c_s + sum_n exp(-zeta_n w_n tau) (A_sn cos(w_dn tau) + B_sn sin(w_dn tau)),
    w_dn = w_n sqrt(1 - zeta_n^2),   tau = t - t_min,

for the antisymmetric modes n = 1, 3 (, 5, ...) started from potential theory
(:func:`spreadsim.slosh.equivalent.slosh_modes`). ``scipy.optimize.least_squares`` fits
all parameters; each signal's residual is divided by its own residual RMS from a first
pass (so elevation [m] and force [N/m] weigh alike) and the 1-sigma uncertainties are
from the Jacobian, ``cov = s^2 (J^T J)^-1``, inflated by the integrated autocorrelation
time of the residuals (the residual of a CFD record is not white noise: neighbouring
samples are not independent, and without the factor the error bars would be several times
too small).

Masses and moment arms stay potential theory; the calibrated
:class:`~spreadsim.slosh.equivalent.EquivalentSloshModel` is then run under the CFD's
own loading and compared with the CFD's wall loads (:func:`load_errors`).

Not every concrete sloshes. :func:`calibrate` sorts the run into one of three regimes
(``regime``), in this order:

* ``"rigid"`` (the concrete moves with the hopper: no slosh modes) when its yield stress
  holds it against the hydrostatic shear of the largest wave the loading could raise,
  ``tau_0 >= rho g h k_1 A`` (:func:`spreadsim.slosh.damping.yield_check`; the CFD's
  regularized plug would creep at the viscosity cap instead), or when the CFD's
  antisymmetric elevation stays below :data:`RIGID_AMPLITUDE` of undamped potential
  theory's under the same loading, or when a non-oscillating record relaxes by less than
  :data:`RIGID_RELAXATION` over the fit window;
* ``"overdamped"`` when the elevation does not cross its equilibrium level in the fit
  window (:func:`zero_crossings`): one mode with the potential-theory frequency and a
  damping ratio ``zeta >= 1`` fitted to the non-oscillating decay
  (:func:`fit_overdamped_mode`);
* ``"oscillating"``: the damped cosines above.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from spreadsim.errors import InputFileError

from .damping import mode1_response_amplitude, yield_check

__all__ = [
    "MODEL_FORMAT",
    "FIT_DAMPING_RANGE",
    "ModeEstimate",
    "MultiModeFit",
    "fit_damped_modes",
    "fit_overdamped_mode",
    "zero_crossings",
    "slow_decay_rate",
    "CalibratedMode",
    "LoadErrors",
    "CalibratedSloshModel",
    "calibrate",
    "load_errors",
    "loading_change_time",
]

#: ``format`` key of ``slosh_model.json``.
MODEL_FORMAT = "spreadsim slosh model v1"
#: Start window after the start of a free oscillation (impulse, nonlinear transient) [s].
START_WINDOW = 0.1
#: Periods of mode 1 the fit window must hold.
MIN_PERIODS = 2.0
#: Largest F_x relative RMS error of an acceptable calibrated model.
MAX_FX_RMS_REL = 0.10
#: Bounds of the fitted damping ratios [-]. A slightly negative ratio (the CFD record
#: gaining energy within the fit's uncertainty) is kept in the model as fitted and applied
#: as 0 (:func:`load_errors`, :meth:`EquivalentSloshModel.from_calibration`); a model file
#: with a ratio outside these bounds is refused.
FIT_DAMPING_RANGE = (-0.2, 0.9)
#: Below this fraction of undamped potential theory's antisymmetric elevation the CFD's
#: concrete counts as moving with the hopper [-].
RIGID_AMPLITUDE = 0.02
#: A non-oscillating record that relaxes by less than this fraction over the fit window
#: (``1 - exp(-r_1 T)``, ``r_1`` the slow rate of the overdamped fit) moves with the hopper [-].
RIGID_RELAXATION = 0.05
#: Upper bound of the damping ratio of the overdamped fit [-].
ZETA_MAX = 1.0e3
#: Half width of the band about the equilibrium level a record must leave on both sides
#: for a zero crossing, as a fraction of its largest excursion [-].
CROSSING_BAND = 0.05


# --------------------------------------------------------------------------- fit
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


# --------------------------------------------------------------------------- model
@dataclass(frozen=True)
class CalibratedMode:
    """One X mode of the calibrated model: CFD frequency and damping, potential-theory mass and arm."""

    order: int  #: n = 1, 3, ...
    frequency_hz: float  #: natural frequency at the CFD's gravity (from the CFD) [Hz]
    frequency_sigma_hz: float  #: 1-sigma [Hz]
    damping_ratio: float  #: (from the CFD) [-]
    damping_ratio_sigma: float  #: 1-sigma [-]
    mass_kg: float  #: potential-theory sloshing mass, whole hopper [kg]
    arm_m: float  #: potential-theory moment arm above the floor, floor pressure included [m]
    potential_theory_hz: float  #: inviscid potential-theory frequency [Hz]
    axis: str = "x"


@dataclass(frozen=True)
class LoadErrors:
    """Calibrated model against the CFD wall loads (see :func:`load_errors`)."""

    fx_rms_rel: float
    fx_peak_rel: float
    my_rms_rel: float
    my_peak_rel: float
    window_s: tuple[float, float]
    #: RMS(model - CFD) of F_x in the result's units (N per metre in 2D, N in 3D)
    fx_rms: float = float("nan")


def _nan_to_none(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _nan_to_none(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_nan_to_none(x) for x in v]
    return v


def _none_to_nan(v: Any) -> float:
    return float("nan") if v is None else float(v)


class _BadModel(Exception):
    """What is wrong with a slosh model's JSON (one line)."""


#: Keys every ``slosh_model.json`` has; the other keys of :meth:`CalibratedSloshModel.to_dict` may be left out.
_REQUIRED_KEYS = ("modes", "width_m", "depth_m", "fill_height_m", "density_kg_m3", "gravity_m_s2", "loading")
#: Keys every mode object has (``axis`` may be left out: ``"x"``).
_MODE_KEYS = (
    "order",
    "frequency_hz",
    "frequency_sigma_hz",
    "damping_ratio",
    "damping_ratio_sigma",
    "mass_kg",
    "arm_m",
    "potential_theory_hz",
)


def _json_kind(v: Any) -> str:
    """The JSON name of the type of ``v``."""
    if isinstance(v, bool):
        return "boolean"
    if isinstance(v, (int, float)):
        return "number"
    if isinstance(v, str):
        return "string"
    if isinstance(v, list):
        return "list"
    if v is None:
        return "null"
    return "object"


def _value(
    d: Mapping[str, Any],
    key: str,
    where: str,
    *,
    optional: bool = False,
    positive: bool = False,
    nonnegative: bool = False,
    unit: str = "",
) -> float:
    """``d[key]`` as a float: a finite number (``null`` is NaN when ``optional``), > 0 when
    ``positive``, >= 0 when ``nonnegative``."""
    v = d.get(key)
    name = f"{where}{key}"
    if v is None and optional:
        return float("nan")
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise _BadModel(f"{name} must be a number, got {json.dumps(v) if _json_kind(v) != 'object' else 'an object'}")
    if not math.isfinite(v):
        raise _BadModel(f"{name} = {v}: must be a finite number")
    u = f" {unit}" if unit else ""
    if positive and not v > 0.0:
        raise _BadModel(f"{name} = {v:g}{u}: must be positive")
    if nonnegative and v < 0.0:
        raise _BadModel(f"{name} = {v:g}{u}: must not be negative")
    return float(v)


def _mode(m: Any, k: int) -> CalibratedMode:
    """Mode ``k`` (0-based) of the ``modes`` list, checked."""
    where = f"modes[{k}]."
    if not isinstance(m, dict):
        raise _BadModel(f"modes[{k}] must be an object, got a JSON {_json_kind(m)}")
    for key in _MODE_KEYS:
        if key not in m:
            raise _BadModel(f"modes[{k}]: missing key {key!r}")
    order = m["order"]
    if isinstance(order, bool) or not isinstance(order, int) or order < 1:
        raise _BadModel(f"{where}order = {order!r}: must be a positive integer (1, 3, 5, ...)")
    damping = _value(m, "damping_ratio", where)
    # the oscillating fit's lower bound; the overdamped fit reaches ZETA_MAX
    z_lo, z_hi = FIT_DAMPING_RANGE[0], ZETA_MAX
    if not z_lo <= damping <= z_hi:
        raise _BadModel(
            f"{where}damping_ratio = {damping:g}: outside [{z_lo:g}, {z_hi:g}], the damping ratios a calibration "
            "gives (a negative one, a record gaining energy within the fit's uncertainty, is applied as 0)"
        )
    axis = m.get("axis", "x")
    if axis not in ("x", "y"):
        raise _BadModel(f"{where}axis {axis!r}: must be 'x' or 'y'")
    return CalibratedMode(
        order=order,
        frequency_hz=_value(m, "frequency_hz", where, positive=True, unit="Hz"),
        frequency_sigma_hz=_value(m, "frequency_sigma_hz", where, optional=True, nonnegative=True, unit="Hz"),
        damping_ratio=damping,
        damping_ratio_sigma=_value(m, "damping_ratio_sigma", where, optional=True, nonnegative=True),
        mass_kg=_value(m, "mass_kg", where, nonnegative=True, unit="kg"),
        arm_m=_value(m, "arm_m", where, unit="m"),
        potential_theory_hz=_value(m, "potential_theory_hz", where, optional=True, positive=True, unit="Hz"),
        axis=axis,
    )


def _list(d: Mapping[str, Any], key: str, kinds: Any) -> list[Any]:
    """``d[key]`` (default empty): a list of items of ``kinds``."""
    v = d.get(key, [])
    if not isinstance(v, list) or not all(isinstance(x, kinds) and not isinstance(x, bool) for x in v):
        raise _BadModel(f"{key!r} must be a list, got {json.dumps(v)[:60]}")
    return v


def _pair(d: Mapping[str, Any], key: str) -> tuple[float, float]:
    """``d[key]`` (default ``[null, null]``): two numbers or nulls, as floats (NaN for null)."""
    v = d.get(key, [None, None])
    if not isinstance(v, list) or len(v) != 2:
        raise _BadModel(f"{key!r} must be a list of two numbers, got {json.dumps(v)[:60]}")
    pair = {f"[{k}]": x for k, x in enumerate(v)}
    return (_value(pair, "[0]", key, optional=True), _value(pair, "[1]", key, optional=True))


def _source(d: Mapping[str, Any]) -> dict[str, Any]:
    """``d["source"]`` (default empty): an object."""
    v = d.get("source", {})
    if not isinstance(v, dict):
        raise _BadModel(f"'source' must be an object, got a JSON {_json_kind(v)}")
    return dict(v)


@dataclass(frozen=True)
class CalibratedSloshModel:
    """Equivalent slosh model of a hopper calibrated on one CFD run (SI units).

    ``modes`` hold the X modes with CFD frequencies and damping ratios; empty when the
    run could not be calibrated (``reason``) and when the concrete moves with the hopper
    (``regime = "rigid"``). ``fx_*`` / ``my_*`` compare the calibrated
    :class:`~spreadsim.slosh.equivalent.EquivalentSloshModel` with the CFD wall loads
    under the CFD's loading (NaN when not calibrated); ``acceptable`` is False when the
    F_x RMS error exceeds :data:`MAX_FX_RMS_REL` (``reason`` says so). A ``"rigid"``
    result is acceptable: the concrete rides with the hopper, ``regime_reason`` says why.
    """

    modes: tuple[CalibratedMode, ...]
    width_m: float  #: section width W [m]
    depth_m: float  #: hopper depth D along Y (masses are whole-hopper) [m]
    fill_height_m: float  #: mean fill depth (volume / width) [m]
    density_kg_m3: float
    gravity_m_s2: float
    loading: str  #: "initial_velocity" or "acceleration"
    signals: tuple[str, ...] = ()  #: fitted records
    window_s: tuple[float, float] = (float("nan"), float("nan"))  #: fit window [s]
    residual_rms_rel: tuple[float, ...] = ()  #: per signal
    correlation_factor: float = float("nan")  #: covariance inflation for correlated residuals
    fx_rms_rel: float = float("nan")
    fx_peak_rel: float = float("nan")
    my_rms_rel: float = float("nan")
    my_peak_rel: float = float("nan")
    compare_window_s: tuple[float, float] = (float("nan"), float("nan"))
    acceptable: bool = False
    reason: str | None = None
    source: Mapping[str, Any] = field(default_factory=dict)  #: CFD run: t_end_s, mesh_cells, wall, ...
    #: "oscillating" (damped modes), "overdamped" (one mode, zeta >= 1), "rigid" (the concrete
    #: moves with the hopper: no slosh modes) or "" (not calibrated: ``reason``)
    regime: str = ""
    regime_reason: str | None = None  #: the criterion that chose the regime, with its numbers
    #: numbers of the criteria: yield_stress_pa, wave_shear_pa, wave_amplitude_m, amplitude_ratio, zero_crossings, ...
    criterion: Mapping[str, Any] = field(default_factory=dict)

    @property
    def calibrated(self) -> bool:
        """True when the modes carry fitted frequencies and damping ratios."""
        return bool(self.modes)

    @property
    def rides_rigidly(self) -> bool:
        """True when the concrete moves with the hopper (no slosh modes, ``regime = "rigid"``)."""
        return self.regime == "rigid"

    @property
    def first_mode(self) -> CalibratedMode | None:
        return self.modes[0] if self.modes else None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (NaN as null), the layout of ``slosh_model.json``."""
        d = asdict(self)
        d = {"format": MODEL_FORMAT, "calibrated": self.calibrated, **d}
        d["source"] = dict(self.source)
        d["criterion"] = dict(self.criterion)
        return _nan_to_none(d)

    def to_json(self, path: str | Path) -> Path:
        """Write ``slosh_model.json`` (format :data:`MODEL_FORMAT`)."""
        p = Path(path)
        p.write_text(json.dumps(self.to_dict(), indent=2) + "\n")
        return p

    @classmethod
    def from_dict(cls, d: Any, source: str = "slosh model") -> CalibratedSloshModel:
        """The model of a ``slosh_model.json`` layout (:meth:`to_dict`), checked.

        Parameters
        ----------
        d
            The parsed JSON.
        source
            What ``d`` was read from, for the message of a bad model (the file).

        Raises
        ------
        InputFileError
            Naming ``source`` and what is wrong: not an object, another format, a missing
            key, a value that is not a finite number where one is needed, a non-positive
            frequency, width, depth, fill, density or gravity, a damping ratio outside
            :data:`FIT_DAMPING_RANGE`, a negative mass, repeated mode orders, or no modes without the
            ``reason`` that a failed calibration records.
        """
        try:
            return cls._from_checked_dict(d)
        except _BadModel as exc:
            raise InputFileError(source, str(exc)) from None

    @classmethod
    def _from_checked_dict(cls, d: Any) -> CalibratedSloshModel:
        if not isinstance(d, dict):
            raise _BadModel(f"holds a JSON {_json_kind(d)}, not an object; not a '{MODEL_FORMAT}' model")
        if d.get("format") != MODEL_FORMAT:
            raise _BadModel(f"not a '{MODEL_FORMAT}' model (format {d.get('format')!r})")
        for key in _REQUIRED_KEYS:
            if key not in d:
                raise _BadModel(f"missing key {key!r}")
        if not isinstance(d["modes"], list):
            raise _BadModel(f"'modes' must be a list of mode objects, got a JSON {_json_kind(d['modes'])}")
        modes = tuple(_mode(m, k) for k, m in enumerate(d["modes"]))
        orders = [m.order for m in modes]
        if len(set(orders)) != len(orders):
            raise _BadModel(f"modes repeat an order: {orders}")
        if "calibrated" in d and d["calibrated"] is not bool(modes):
            raise _BadModel(
                f"'calibrated' is {json.dumps(d['calibrated'])} but the file holds {len(modes)} modes"
                if isinstance(d["calibrated"], bool)
                else f"'calibrated' must be true or false, got {d['calibrated']!r}"
            )
        reason = d.get("reason")
        if reason is not None and not isinstance(reason, str):
            raise _BadModel(f"'reason' must be text or null, got {reason!r}")
        if not modes and not reason and d.get("regime") != "rigid":
            raise _BadModel("no modes, and no reason why the calibration failed: a calibrated model needs its modes")
        for key in ("width_m", "depth_m", "fill_height_m", "density_kg_m3", "gravity_m_s2"):
            _value(d, key, "", positive=True)
        if d["loading"] not in ("initial_velocity", "acceleration"):
            raise _BadModel(f"loading {d['loading']!r}: must be 'initial_velocity' or 'acceleration'")
        # the peak errors are signed (model peak above or below the CFD's); the others are not
        floats = ("correlation_factor", "fx_rms_rel", "fx_peak_rel", "my_rms_rel", "my_peak_rel")
        kw: dict[str, Any] = {
            k: _value(d, k, "", optional=True, nonnegative=not k.endswith("peak_rel")) for k in floats
        }
        for key in ("acceptable",):
            if not isinstance(d.get(key, False), bool):
                raise _BadModel(f"{key!r} must be true or false, got {d[key]!r}")
        return cls(
            modes=modes,
            width_m=_value(d, "width_m", ""),
            depth_m=_value(d, "depth_m", ""),
            fill_height_m=_value(d, "fill_height_m", ""),
            density_kg_m3=_value(d, "density_kg_m3", ""),
            gravity_m_s2=_value(d, "gravity_m_s2", ""),
            loading=str(d["loading"]),
            signals=tuple(_list(d, "signals", str)),
            window_s=_pair(d, "window_s"),
            residual_rms_rel=tuple(_none_to_nan(v) for v in _list(d, "residual_rms_rel", (int, float, type(None)))),
            compare_window_s=_pair(d, "compare_window_s"),
            acceptable=bool(d.get("acceptable", False)),
            reason=reason,
            source=_source(d),
            regime=str(d.get("regime", "oscillating" if modes else "")),
            regime_reason=d.get("regime_reason"),
            criterion=dict(d.get("criterion") or {}),
            **kw,
        )

    @classmethod
    def from_json(cls, path: str | Path) -> CalibratedSloshModel:
        """Read and check a ``slosh_model.json`` written by :meth:`to_json` (:meth:`from_dict`).

        Raises
        ------
        InputFileError
            One line naming the file and what is wrong with it (unreadable, not JSON, or
            a model :meth:`from_dict` refuses): never a silent fallback.
        """
        p = Path(path)
        try:
            text = p.read_text(encoding="utf-8-sig")
        except UnicodeDecodeError:
            raise InputFileError(p, f"not text (UTF-8), so not a '{MODEL_FORMAT}' model") from None
        except OSError as exc:
            raise InputFileError(p, f"cannot read the slosh model: {exc.strerror or exc}") from None
        if not text.strip():
            raise InputFileError(p, f"the file is empty, not a '{MODEL_FORMAT}' model")
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputFileError(p, f"not valid JSON: {exc}") from None
        return cls.from_dict(data, source=str(p))

    def summary(self) -> dict[str, Any]:
        """The ``calibration`` block of the slosh summary."""
        out: dict[str, Any] = {
            "calibrated": self.calibrated,
            "acceptable": self.acceptable,
            "reason": self.reason,
            "regime": self.regime,
            "regime_reason": self.regime_reason,
            "criterion": dict(self.criterion),
            "modes": [
                {
                    "order": m.order,
                    "frequency_hz": m.frequency_hz,
                    "frequency_sigma_hz": m.frequency_sigma_hz,
                    "damping_ratio": m.damping_ratio,
                    "damping_ratio_sigma": m.damping_ratio_sigma,
                    "mass_kg": m.mass_kg,
                    "arm_m": m.arm_m,
                    "potential_theory_hz": m.potential_theory_hz,
                }
                for m in self.modes
            ],
            "fx_rms_rel": self.fx_rms_rel,
            "fx_peak_rel": self.fx_peak_rel,
            "my_rms_rel": self.my_rms_rel,
            "my_peak_rel": self.my_peak_rel,
            "window_s": list(self.window_s),
            "signals": list(self.signals),
        }
        return out


# --------------------------------------------------------------------------- from a CFD run
def loading_change_time(case: Any) -> float:
    """Time [s] after which the CFD case's loading stays constant.

    Initial-velocity loading (no acceleration table): 0. Acceleration table: the time of
    the first row from which ``(a_x, a_z)`` (and the rotation, ``a_y`` of the 3D box) keep
    the last row's values; ``inf`` when they change up to the end of the table.
    """
    rows = [np.asarray(case.acceleration, dtype=float).reshape(-1, 3)] if case.acceleration else []
    if case.acceleration_y:
        rows.append(np.asarray(case.acceleration_y, dtype=float).reshape(-1, 2))
    if case.rotation:
        rows.append(np.asarray(case.rotation, dtype=float).reshape(-1, 3))
    t_c = 0.0
    for tab in rows:
        vals = tab[:, 1:]
        same = np.all(np.abs(vals - vals[-1]) <= 1e-12 * max(1.0, float(np.max(np.abs(vals)))), axis=1)
        k = tab.shape[0] - 1  # first row of the trailing run equal to the last row
        while k > 0 and same[k - 1]:
            k -= 1
        t_k = float(tab[k, 0])
        t_c = max(t_c, t_k if k > 0 else 0.0)
    return t_c


def _section(result: Any) -> tuple[float, float, float, float, float]:
    """width, mean depth, density, gravity, breadth (1 per unit depth in 2D, box depth in 3D)."""
    c = result.case
    sec = c.section
    h = sec.area_below(sec.fill_height) / sec.width
    breadth = 1.0 if result.per_unit_depth else result.depth
    return sec.width, h, c.rheology.density, c.gravity, breadth


def _hopper_acceleration(case: Any, t: np.ndarray) -> np.ndarray:
    """(a_x, a_y, a_z) at times t from the case's tables (linear, held past the ends)."""
    out = np.zeros((t.size, 3))
    if case.acceleration:
        a = np.asarray(case.acceleration, dtype=float).reshape(-1, 3)
        out[:, 0] = np.interp(t, a[:, 0], a[:, 1])
        out[:, 2] = np.interp(t, a[:, 0], a[:, 2])
    if case.acceleration_y:
        a = np.asarray(case.acceleration_y, dtype=float).reshape(-1, 2)
        out[:, 1] = np.interp(t, a[:, 0], a[:, 1])
    return out


def simulate_loads(
    result: Any,
    frequencies_hz: Sequence[float | None] | None,
    damping_ratio: float | Sequence[float],
    n_modes: int,
    dt: float | None = None,
) -> dict[str, np.ndarray]:
    """Run the equivalent model under the CFD run's loading, in the result's load units.

    The model starts at rest relative to the hopper with the case's initial velocity
    (each slosh mass starts with it), or with the initial surface ``a cos(n pi x / W)`` of
    an odd mode n as that mode's displacement, and steps through the case's acceleration table
    (held at its midpoint value over each step of ``dt``, default the probe interval).
    Returns ``t`` [s] and the dynamic loads (total minus the loads at rest, as in
    ``loads.csv``) ``fx``, ``my`` together with their quasi-static part ``fx_qs``,
    ``my_qs`` (the loads with the slosh masses at rest relative to the tank: ``-m a_x``
    and the tilted-surface moment), per unit depth (2D) or box totals (3D).
    """
    from .equivalent import EquivalentSloshModel

    c = result.case
    w, h, rho, g, breadth = _section(result)
    xr, zr = c.reference_point
    mdl = EquivalentSloshModel(
        w,
        breadth,
        h,
        rho,
        g,
        n_modes=n_modes,
        damping_ratio=damping_ratio,
        reference_point=(xr, 0.5 * breadth, zr),
        axes="x",
        frequencies_hz=frequencies_hz,
    )
    step = float(dt if dt is not None else c.sample_interval)
    t_end = float(min(c.t_end, result.t_forces[-1]))
    tt = np.arange(1, int(math.floor(t_end / step + 1e-9)) + 1) * step
    acc_mid = _hopper_acceleration(c, tt - 0.5 * step)
    acc_end = _hopper_acceleration(c, tt)
    mdl.init(
        0.0, tuple(_hopper_acceleration(c, np.zeros(1))[0]), macro_step=step, initial_velocity=(c.initial_velocity, 0.0)
    )
    if c.surface_amplitude and c.surface_mode % 2 == 1 and c.fill_width is None:
        # initial surface fill + a cos(n pi x / W): mode n displaced, at rest
        for j, md in enumerate(mdl.modes):
            if md.order == c.surface_mode:
                mdl._x[j] = c.surface_amplitude * math.cos(math.pi * md.order) / md.wall_gain
    fx = np.empty(tt.size)
    my = np.empty(tt.size)
    fx_qs = np.empty(tt.size)
    my_qs = np.empty(tt.size)
    zeros = np.zeros(len(mdl.modes))
    for i, tn in enumerate(tt):
        mdl.step(float(tn), acc_mid[i])
        o = mdl.outputs()
        fx[i] = o["force"][0] - o["force_static"][0]
        my[i] = o["moment"][1] - o["moment_static"][1]
        qs = mdl._loads(acc_end[i], zeros, zeros)  # the slosh masses at rest relative to the tank
        fx_qs[i] = qs["force"][0] - qs["force_static"][0]
        my_qs[i] = qs["moment"][1] - qs["moment_static"][1]
    return {"t": tt, "fx": fx, "my": my, "fx_qs": fx_qs, "my_qs": my_qs}


def cfd_dynamic_loads(result: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CFD ``t``, ``F_x`` and ``M_y`` minus the loads at rest (as ``Fx_dyn``, ``My_dyn`` of ``loads.csv``),
    in the result's units (per unit depth in 2D)."""
    c = result.case
    x_c = 0.5 * c.section.width
    xr, _ = c.reference_point
    weight = -c.rheology.density * c.gravity * float(result.volume[0])
    my_static = -(x_c - xr) * weight
    return result.t_forces, result.force[:, 0], result.moment[:, 1] - my_static


def load_errors(
    result: Any,
    frequencies_hz: Sequence[float | None] | None,
    damping_ratio: float | Sequence[float],
    n_modes: int,
    t_min: float = START_WINDOW,
) -> LoadErrors:
    """Equivalent model against the CFD wall loads of ``result`` under the same loading.

    Both sides are dynamic loads (totals minus the loads at rest, as in ``loads.csv``);
    the errors are measured on their **sloshing parts** (minus the model's quasi-static
    load ``-m a_x`` and tilted-surface moment, zero for the initial-velocity loading), so
    that a large rigid inertial load cannot hide a slosh mismatch:

        rms_rel  = RMS(model - CFD) / RMS(CFD - quasi-static),
        peak_rel = (max |model - qs| - max |CFD - qs|) / max |CFD - qs|   (signed),

    on ``t >= t_min`` (the start impulse of the initial-velocity loading is left out).

    Parameters
    ----------
    result
        The CFD run (:class:`~spreadsim.slosh.result.SloshResult`).
    frequencies_hz, damping_ratio, n_modes
        The model's X modes (``None`` frequencies: potential theory).
    t_min
        Start of the comparison [s].
    """
    sim = simulate_loads(result, frequencies_hz, damping_ratio, n_modes)
    tt = sim["t"]
    sel = tt >= t_min
    t_f, fx_c, my_c = cfd_dynamic_loads(result)
    fx_cfd = np.interp(tt, t_f, fx_c)[sel]
    my_cfd = np.interp(tt, t_f, my_c)[sel]
    out = []
    for mod, cfd, qs in ((sim["fx"][sel], fx_cfd, sim["fx_qs"][sel]), (sim["my"][sel], my_cfd, sim["my_qs"][sel])):
        ref = cfd - qs
        rms_ref = float(np.sqrt(np.mean(ref**2)))
        peak_ref = float(np.max(np.abs(ref)))
        out += [
            float(np.sqrt(np.mean((mod - cfd) ** 2))) / rms_ref,
            (float(np.max(np.abs(mod - qs))) - peak_ref) / peak_ref,
        ]
    win = (float(tt[sel][0]), float(tt[sel][-1])) if sel.any() else (float("nan"), float("nan"))
    fx_rms = float(np.sqrt(np.mean((sim["fx"][sel] - fx_cfd) ** 2))) if sel.any() else float("nan")
    return LoadErrors(out[0], out[1], out[2], out[3], win, fx_rms)


def inviscid_sloshing_force_rms(result: Any, n_modes: int, t_min: float = START_WINDOW) -> float:
    """RMS of the sloshing part of F_x (minus the quasi-static load) of undamped potential theory
    under the CFD run's loading, on ``t >= t_min``, in the result's units: the slosh load at
    stake, the scale :func:`calibrate` judges an overdamped model's F_x error by."""
    sim = simulate_loads(result, None, 0.0, n_modes)
    sel = sim["t"] >= t_min
    d = sim["fx"][sel] - sim["fx_qs"][sel]
    return float(np.sqrt(np.mean(d * d))) if d.size else float("nan")


def _run_description(c: Any) -> dict[str, Any]:
    """The CFD run a calibration comes from (the ``source`` of the model)."""
    return {
        "t_end_s": float(c.t_end),
        "mesh_cells": int(c.mesh.n_cells),
        "cells_x": int(c.mesh.cells_x),
        "cells_z": int(c.mesh.cells_z),
        "wall": c.wall,
        "dimension": "3d" if c.mesh.is_3d else "2d",
        "shape": c.section.shape,
        "rheology": c.rheology.model,
        "kinematic_viscosity_m2_s": float(c.rheology.viscosity / c.rheology.density),
        "yield_stress_pa": float(c.rheology.yield_stress) if c.rheology.model != "newtonian" else 0.0,
        "flow_index": float(c.rheology.flow_index) if c.rheology.model == "herschel_bulkley" else 1.0,
        "initial_velocity_m_s": float(c.initial_velocity),
    }


def _fit_records(result: Any, t: np.ndarray, signals: Sequence[str]) -> list[np.ndarray]:
    """The records ``signals`` of the run on its surface sample times ``t``."""
    recs = []
    for s in signals:
        if s == "elevation":
            recs.append(result.antisymmetric)
        elif s == "force_x":
            recs.append(np.interp(t, result.t_forces, result.force[:, 0]))
        else:
            raise ValueError(f"unknown signal {s!r}: 'elevation' or 'force_x'")
    return recs


def _fit_dropping_modes(
    t: np.ndarray,
    recs: list[np.ndarray],
    f_theory: list[float],
    orders: list[int],
    t_min: float,
    t_max: float | None,
    min_periods: float,
) -> tuple[MultiModeFit, int]:
    """:func:`fit_damped_modes` with all modes, then, while it does not converge, without the
    highest one (not resolved in the record); the fit and its number of modes."""
    n_fit = len(f_theory)
    fit = fit_damped_modes(t, recs, f_theory, orders=orders, t_min=t_min, t_max=t_max, min_periods=min_periods)
    while not fit.ok and fit.reason is not None and fit.reason.startswith("fit did not converge") and n_fit > 1:
        n_fit -= 1  # the highest mode could not be resolved: drop it (the source records it)
        fit = fit_damped_modes(
            t, recs, f_theory[:n_fit], orders=orders[:n_fit], t_min=t_min, t_max=t_max, min_periods=min_periods
        )
    return fit, n_fit


def calibrate(
    result: Any,
    n_modes: int = 3,
    t_min: float | None = None,
    t_max: float | None = None,
    min_periods: float = MIN_PERIODS,
    signals: Sequence[str] = ("elevation", "force_x"),
) -> CalibratedSloshModel:
    """Calibrate the equivalent slosh model on a CFD run.

    Parameters
    ----------
    result
        A :class:`~spreadsim.slosh.result.SloshResult` (2D section or 3D box; X modes).
    n_modes
        Antisymmetric X modes fitted together (orders 1, 3, 5, ...; at least 1), started
        from potential theory at the mean fill depth. When the fit does not converge
        (a parameter at its bound: the highest mode is not in the record) the highest
        mode is dropped and the fit repeated.
    t_min
        Start of the fit window [s]; default: the time from which the loading stays
        constant (:func:`loading_change_time`) plus :data:`START_WINDOW`.
    t_max
        End of the fit window [s]; default: the end of the record.
    min_periods
        Refuse (``reason``) when the window holds fewer periods of mode 1.
    signals
        Records fitted together: ``"elevation"`` (antisymmetric elevation at the
        observation sections, ``(eta_left_obs - eta_right_obs) / 2``) and/or
        ``"force_x"`` (wall force F_x).

    Returns
    -------
    CalibratedSloshModel
        ``regime`` (module docstring) with its criterion in ``regime_reason`` and
        ``criterion``. ``"oscillating"``: per mode CFD frequency and damping ratio with
        1-sigma uncertainties; ``"overdamped"``: mode 1 at the potential-theory frequency
        with a fitted ``zeta >= 1`` (:func:`fit_overdamped_mode`); both with the
        potential-theory mass (whole hopper) and arm, and the load errors of the
        calibrated model under the run's loading (:func:`load_errors`).
        ``"rigid"``: no modes, acceptable -- the concrete moves with the hopper. When the
        record cannot be fitted the model has no modes and says why in ``reason``; when
        the F_x RMS error exceeds :data:`MAX_FX_RMS_REL` (an overdamped model: of the
        undamped sloshing force) it is ``acceptable = False`` with the reason.
    """
    from .equivalent import slosh_modes

    if n_modes < 1:
        raise ValueError("n_modes must be >= 1")
    c = result.case
    w, h, rho, g, _ = _section(result)
    theory = slosh_modes(w, result.depth, h, rho, n_modes=n_modes)
    f_theory = [md.omega(g, h) / (2.0 * math.pi) for md in theory]
    loading = "acceleration" if c.has_acceleration else "initial_velocity"
    source = _run_description(c)
    source["modes_requested"] = n_modes
    base: dict[str, Any] = {
        "width_m": w,
        "depth_m": float(result.depth),
        "fill_height_m": h,
        "density_kg_m3": rho,
        "gravity_m_s2": g,
        "loading": loading,
        "signals": tuple(signals),
        "source": source,
    }
    if c.rotation:
        return CalibratedSloshModel(
            modes=(), reason="the hopper frame rotates (swaying hopper): no free decay to fit", **base
        )
    criterion: dict[str, Any] = {}
    base["criterion"] = criterion
    amplitude, what = _theory_wave_amplitude(c, w, h, g)
    if c.rheology.model != "newtonian" and c.rheology.yield_stress > 0.0 and amplitude > 0.0:
        check = yield_check(c.rheology.yield_stress, rho, g, h, w, amplitude, what)
        criterion.update(check.as_dict())
        if check.holds:
            return _rigid(base, f"moves with the hopper: {check.text()}; the CFD's regularized plug creeps instead")
    t = np.asarray(result.t, dtype=float)
    y = np.asarray(result.antisymmetric, dtype=float)
    obs = amplitude * math.cos(math.pi / w * c.observation_offset)  # mode 1 at the observation sections
    ratio = float(np.max(np.abs(y))) / obs if obs > 0.0 and y.size else float("nan")
    criterion["amplitude_ratio"] = ratio
    if ratio < RIGID_AMPLITUDE:
        return _rigid(
            base,
            f"moves with the hopper: the CFD's antisymmetric elevation peaks at {1000 * float(np.max(np.abs(y))):.3g} mm, "
            f"{100 * ratio:.2g} % of undamped potential theory's {1000 * obs:.3g} mm under {what} "
            f"(< {100 * RIGID_AMPLITUDE:g} %)",
        )
    t_c = loading_change_time(c)
    if t_min is None:
        t_min = t_c + START_WINDOW
    if not math.isfinite(t_min):
        return CalibratedSloshModel(modes=(), reason="the loading changes up to the end of the record", **base)
    recs = _fit_records(result, t, signals)
    equilibria = _equilibria(result, signals)
    win = (t >= t_min) & (t <= (t[-1] if t_max is None else t_max))
    crossings = zero_crossings(y[win], equilibria[signals.index("elevation")] if "elevation" in signals else 0.0)
    criterion["zero_crossings"] = crossings
    if crossings == 0 and np.any(win):
        return _overdamped(result, recs, equilibria, theory[0], f_theory[0], t, t_min, t_max, min_periods, base)
    fit, n_fit = _fit_dropping_modes(t, recs, f_theory, [md.order for md in theory], t_min, t_max, min_periods)
    theory = theory[:n_fit]
    base.update(window_s=fit.window_s, residual_rms_rel=fit.residual_rms_rel, correlation_factor=fit.correlation_factor)
    if not fit.ok:
        return CalibratedSloshModel(modes=(), reason=fit.reason, **base)
    modes = tuple(
        CalibratedMode(
            order=e.order,
            frequency_hz=e.frequency_hz,
            frequency_sigma_hz=e.frequency_sigma_hz,
            damping_ratio=e.damping_ratio,
            damping_ratio_sigma=e.damping_ratio_sigma,
            mass_kg=float(md.mass),
            arm_m=float(md.arm),
            potential_theory_hz=float(ft),
        )
        for e, md, ft in zip(fit.modes, theory, f_theory)
    )
    base.update(
        regime="oscillating",
        regime_reason=f"the antisymmetric elevation crosses its equilibrium level {crossings} times in the fit window",
    )
    return _judged_model(result, modes, base)


def _rigid(base: dict[str, Any], why: str) -> CalibratedSloshModel:
    """The result "moves with the hopper" (no slosh modes, acceptable) with the reason ``why``."""
    return CalibratedSloshModel(modes=(), acceptable=True, regime="rigid", regime_reason=why, **base)


def _theory_wave_amplitude(c: Any, width: float, fill_height: float, gravity: float) -> tuple[float, str]:
    """Largest mode-1 wall elevation of undamped potential theory under the case's loading [m], and the loading in words."""
    parts = []
    if c.initial_velocity:
        parts.append(f"the initial velocity {c.initial_velocity:g} m/s")
    surface = c.surface_amplitude if c.surface_mode == 1 else 0.0
    if surface:
        parts.append(f"the initial mode-1 surface of {1000 * surface:g} mm")
    table: list[tuple[float, float]] = []
    if c.acceleration:
        rows = np.asarray(c.acceleration, dtype=float).reshape(-1, 3)
        table = [(float(r[0]), float(r[1])) for r in rows]
        parts.append(f"the acceleration table (largest |a_x| {float(np.max(np.abs(rows[:, 1]))):.3g} m/s^2)")
    amp = mode1_response_amplitude(
        width, fill_height, gravity, initial_velocity=c.initial_velocity, surface_amplitude=surface, acceleration=table
    )
    return amp, " and ".join(parts) if parts else "no loading"


def _equilibria(result: Any, signals: Sequence[str]) -> list[float]:
    """The static equilibrium of each fitted record under the loading at the end of the run: the
    tilted surface ``-a_x / g_eff`` at the observation sections, and ``F_x = -m a_x``."""
    c = result.case
    a = _hopper_acceleration(c, np.array([float(result.t[-1])]))[0]
    g_eff = c.gravity + a[2]
    half = 0.5 * c.section.width - c.observation_offset
    out = []
    for s in signals:
        if s == "elevation":
            out.append(float(a[0] / g_eff * half) if g_eff > 0 else 0.0)
        else:
            out.append(float(-c.rheology.density * float(result.volume[0]) * a[0]))
    return out


def _overdamped(
    result: Any,
    recs: list[np.ndarray],
    equilibria: list[float],
    mode: Any,
    f_theory: float,
    t: np.ndarray,
    t_min: float,
    t_max: float | None,
    min_periods: float,
    base: dict[str, Any],
) -> CalibratedSloshModel:
    """The calibration of a record without zero crossing: one mode with ``zeta >= 1``
    (:func:`fit_overdamped_mode`), or "moves with the hopper" when it barely relaxes."""
    fit = fit_overdamped_mode(
        t, recs, f_theory, equilibria, order=mode.order, t_min=t_min, t_max=t_max, min_periods=min_periods
    )
    base.update(window_s=fit.window_s, residual_rms_rel=fit.residual_rms_rel, correlation_factor=fit.correlation_factor)
    if not fit.ok:
        return CalibratedSloshModel(modes=(), reason=f"no oscillation, and {fit.reason}", **base)
    e = fit.modes[0]
    span = fit.window_s[1] - fit.window_s[0]
    relaxed = -math.expm1(-slow_decay_rate(f_theory, e.damping_ratio) * span)
    base["criterion"]["relaxation"] = relaxed
    no_cross = (
        f"the antisymmetric elevation does not cross its equilibrium level in the fit window "
        f"({fit.window_s[0]:.2f}-{fit.window_s[1]:.2f} s)"
    )
    if relaxed < RIGID_RELAXATION:
        return _rigid(
            base,
            f"moves with the hopper: {no_cross} and relaxes by {100 * relaxed:.2g} % in it "
            f"(< {100 * RIGID_RELAXATION:g} %; overdamped fit zeta = {e.damping_ratio:.4g})",
        )
    cal = CalibratedMode(
        order=e.order,
        frequency_hz=e.frequency_hz,
        frequency_sigma_hz=e.frequency_sigma_hz,
        damping_ratio=e.damping_ratio,
        damping_ratio_sigma=e.damping_ratio_sigma,
        mass_kg=float(mode.mass),
        arm_m=float(mode.arm),
        potential_theory_hz=float(f_theory),
    )
    base.update(
        regime="overdamped",
        regime_reason=(
            f"{no_cross}: overdamped, zeta = {e.damping_ratio:.4g} +- {e.damping_ratio_sigma:.2g} fitted "
            f"to the decay at the potential-theory frequency {f_theory:.4g} Hz"
        ),
    )
    return _judged_model(result, (cal,), base)


def _judged_model(result: Any, modes: tuple[CalibratedMode, ...], base: dict[str, Any]) -> CalibratedSloshModel:
    """The model of the fitted ``modes`` with its load errors against the CFD ``result``
    (:func:`load_errors`, negative damping ratios as 0), acceptable when the F_x RMS error
    is within :data:`MAX_FX_RMS_REL` of the CFD's sloshing F_x -- or, for an overdamped
    model, of the sloshing F_x of undamped potential theory under the same loading
    (:func:`inviscid_sloshing_force_rms`: the CFD's own is then small, and relative to it a
    small absolute error would count as large); ``base``: the other fields of the model."""
    err = load_errors(
        result, [m.frequency_hz for m in modes], [max(m.damping_ratio, 0.0) for m in modes], n_modes=len(modes)
    )
    measure, what = err.fx_rms_rel, "RMS"
    if base.get("regime") == "overdamped":
        measure = err.fx_rms / inviscid_sloshing_force_rms(result, len(modes))
        what = "RMS of the undamped sloshing force"
        base["criterion"]["fx_rms_rel_undamped"] = measure
    acceptable = math.isfinite(measure) and measure <= MAX_FX_RMS_REL
    reason = (
        None
        if acceptable
        else (
            f"the calibrated model misses the CFD F_x by {100 * measure:.1f} % {what} (> {100 * MAX_FX_RMS_REL:.0f} %)"
        )
    )
    return CalibratedSloshModel(
        modes=modes,
        fx_rms_rel=err.fx_rms_rel,
        fx_peak_rel=err.fx_peak_rel,
        my_rms_rel=err.my_rms_rel,
        my_peak_rel=err.my_peak_rel,
        compare_window_s=err.window_s,
        acceptable=acceptable,
        reason=reason,
        **base,
    )
