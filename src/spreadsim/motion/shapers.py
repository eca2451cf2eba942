"""Input shapers: impulse sequences that cancel the residual vibration of a mode.

A shaper ``{A_i, t_i}`` (``sum A_i = 1``) convolved with any command leaves a linear
oscillator of natural frequency ``f`` and damping ratio ``z`` with the residual vibration
of the unshaped command times

    V(f, z) = exp(-z w t_N) |sum_i A_i exp(z w t_i) exp(i w_d t_i)|

(``w = 2 pi f``, ``w_d = w sqrt(1 - z^2)``, ``t_N`` the last impulse; Singer & Seering
1990): the residual amplitude after the shaped move against the unshaped move's, each
measured the same time after its end.

* ZV (zero vibration): two impulses, ``V = 0`` at the design mode; undamped
  ``V = |cos(pi f / (2 f_d))|``.
* ZVD (zero vibration and derivative): three impulses, also ``dV/df = 0`` there;
  undamped ``V = cos^2(pi f / (2 f_d))``.
* EI (extra-insensitive, Singhose, Seering & Singer 1994): three impulses that allow
  ``V = tol`` at the design frequency to keep ``V <= tol`` over a wider band:
  ``A = [(1 + tol)/4, (1 - tol)/2, (1 + tol)/4]`` at ``[0, T/2, T]`` undamped; with damping
  the impulses are weighted by the decay ``K^i`` like the damped ZV/ZVD (accurate for the
  light damping of a sway mode, ``z < 0.05``: checked in the tests).

Shapers for several modes are convolved (:func:`convolve`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .profile import MAX_IMPULSES

__all__ = ["Shaper", "SHAPERS", "zv", "zvd", "ei", "optimal", "shaper", "convolve", "residual_ratio", "UNSHAPED"]


@dataclass(frozen=True)
class Shaper:
    """Impulse times [s] (first 0) and amplitudes [-] (sum 1) of an input shaper."""

    name: str
    times: tuple[float, ...]
    amplitudes: tuple[float, ...]

    @property
    def duration(self) -> float:
        """How much longer the shaped move takes [s]."""
        return self.times[-1]

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Times and amplitudes padded to :data:`~spreadsim.motion.profile.MAX_IMPULSES`
        (made once; treat them as read-only)."""
        return self._padded

    @functools.cached_property
    def _padded(self) -> tuple[np.ndarray, np.ndarray]:
        if len(self.times) > MAX_IMPULSES:
            raise ValueError(f"{self.name}: {len(self.times)} impulses, at most {MAX_IMPULSES}")
        t = np.zeros(MAX_IMPULSES)
        a = np.zeros(MAX_IMPULSES)
        t[: len(self.times)] = self.times
        a[: len(self.amplitudes)] = self.amplitudes
        return t, a


#: The unshaped command: one impulse of 1 at 0.
UNSHAPED = Shaper("none", (0.0,), (1.0,))


def _period_and_decay(frequency_hz: float, damping_ratio: float) -> tuple[float, float]:
    if not (math.isfinite(frequency_hz) and frequency_hz > 0.0):
        raise ValueError(f"shaper frequency must be > 0 Hz (got {frequency_hz!r})")
    if not 0.0 <= damping_ratio < 1.0:
        raise ValueError(f"shaper damping ratio must be in [0, 1) (got {damping_ratio!r})")
    root = math.sqrt(1.0 - damping_ratio**2)
    period = 1.0 / (frequency_hz * root)  # damped period T_d
    decay = math.exp(-damping_ratio * math.pi / root)  # K: amplitude ratio over half a damped period
    return period, decay


def _weighted(name: str, weights: Sequence[float], period: float, decay: float) -> Shaper:
    raw = [w * decay**i for i, w in enumerate(weights)]
    total = sum(raw)
    return Shaper(name, tuple(0.5 * period * i for i in range(len(raw))), tuple(r / total for r in raw))


def zv(frequency_hz: float, damping_ratio: float = 0.0) -> Shaper:
    """Zero-vibration shaper of one mode (Singer & Seering 1990)."""
    period, decay = _period_and_decay(frequency_hz, damping_ratio)
    return _weighted("zv", (1.0, 1.0), period, decay)


def zvd(frequency_hz: float, damping_ratio: float = 0.0) -> Shaper:
    """Zero-vibration-and-derivative shaper of one mode (Singer & Seering 1990)."""
    period, decay = _period_and_decay(frequency_hz, damping_ratio)
    return _weighted("zvd", (1.0, 2.0, 1.0), period, decay)


def ei(frequency_hz: float, damping_ratio: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """Extra-insensitive shaper of one mode with vibration tolerance ``tolerance``
    (Singhose, Seering & Singer 1994)."""
    if not 0.0 < tolerance < 1.0:
        raise ValueError(f"EI tolerance must be in (0, 1) (got {tolerance!r})")
    period, decay = _period_and_decay(frequency_hz, damping_ratio)
    return _weighted("ei", ((1.0 + tolerance) / 4.0, (1.0 - tolerance) / 2.0, (1.0 + tolerance) / 4.0), period, decay)


def optimal(
    frequency_hz: float,
    damping_ratio: float = 0.0,
    band: tuple[float, float] | None = None,
    tolerance: float = 0.05,
    max_impulses: int = 5,
) -> Shaper:
    """The shortest shaper with zero vibration at the design mode and at most
    ``tolerance`` over ``band`` [Hz] (a specified-insensitivity shaper, Singhose, Seering &
    Singer 1997), found by scipy's SLSQP over 2 to ``max_impulses`` positive impulses
    (sampled band, 41 frequencies), started from the ZV, ZVD, EI and two convolved
    shapers; ``band`` None: the design frequency alone (the ZV shaper).

    Raises
    ------
    ValueError
        When no shaper of that many impulses meets the band.
    """
    from scipy.optimize import minimize

    period, _ = _period_and_decay(frequency_hz, damping_ratio)
    lo, hi = band if band is not None else (frequency_hz, frequency_hz)
    if not 0.0 < lo <= frequency_hz <= hi:
        raise ValueError(f"band [{lo:g}, {hi:g}] Hz must contain the design frequency {frequency_hz:g} Hz")
    check = np.linspace(lo, hi, 41)
    best: Shaper | None = None
    starts = [
        zv(frequency_hz, damping_ratio),
        zvd(frequency_hz, damping_ratio),
        ei(frequency_hz, damping_ratio, tolerance),
        convolve(zv(frequency_hz, damping_ratio), ei(frequency_hz, damping_ratio, tolerance)),
        convolve(zvd(frequency_hz, damping_ratio), zvd(frequency_hz, damping_ratio)),
    ]
    for guess in (g for g in starts if len(g.times) <= max_impulses):
        n = len(guess.times)
        t0 = np.asarray(guess.times[1:])
        a0 = np.asarray(guess.amplitudes)

        def unpack(x: np.ndarray, n: int = n) -> Shaper:
            times = np.concatenate([[0.0], np.cumsum(np.abs(x[: n - 1]))])
            amps = np.abs(x[n - 1 :])
            return Shaper("optimal", tuple(times), tuple(amps / amps.sum()))

        def vec(x: np.ndarray, f: float) -> complex:
            sh = unpack(x)
            w = 2 * math.pi * f
            t = np.asarray(sh.times)
            return complex(
                np.sum(
                    np.asarray(sh.amplitudes)
                    * np.exp(damping_ratio * w * (t - t[-1]))
                    * np.exp(1j * w * math.sqrt(1 - damping_ratio**2) * t)
                )
            )

        x0 = np.concatenate([np.diff(np.concatenate([[0.0], t0])), a0])
        cons = [
            {"type": "eq", "fun": lambda x: [vec(x, frequency_hz).real, vec(x, frequency_hz).imag]},
            {"type": "ineq", "fun": lambda x: tolerance - np.abs(residual_ratio(unpack(x), check, damping_ratio))},
        ]
        sol = minimize(
            lambda x, n=n: float(np.sum(np.abs(x[: n - 1]))),
            x0,
            constraints=cons,
            method="SLSQP",
            options={"maxiter": 500, "ftol": 1e-10},
        )
        cand = unpack(sol.x)
        ok = abs(vec(sol.x, frequency_hz)) < 1e-6 and np.all(
            residual_ratio(cand, check, damping_ratio) <= tolerance + 1e-6
        )
        if ok and (best is None or cand.duration < best.duration - 1e-9):
            best = cand
    if best is None:
        raise ValueError(
            f"no shaper of up to {max_impulses} impulses keeps the vibration below {tolerance:g} over "
            f"[{lo:g}, {hi:g}] Hz; widen the tolerance or narrow the band"
        )
    return best


SHAPERS = {"zv": zv, "zvd": zvd, "ei": ei, "optimal": optimal}


def shaper(name: str, frequency_hz: float, damping_ratio: float = 0.0) -> Shaper:
    """The shaper ``name`` (``none``, ``zv``, ``zvd``, ``ei``) of one mode."""
    if name == "none":
        return UNSHAPED
    try:
        return SHAPERS[name](frequency_hz, damping_ratio)
    except KeyError:
        raise ValueError(f"unknown shaper {name!r}; accepted: none, {', '.join(SHAPERS)}") from None


def convolve(first: Shaper, second: Shaper) -> Shaper:
    """The shaper that applies both (for two modes): impulses at all sums of times, with
    the products of the amplitudes; coincident times merged."""
    acc: dict[float, float] = {}
    for t1, a1 in zip(first.times, first.amplitudes):
        for t2, a2 in zip(second.times, second.amplitudes):
            t = round(t1 + t2, 12)
            acc[t] = acc.get(t, 0.0) + a1 * a2
    times = tuple(sorted(acc))
    return Shaper(f"{first.name}*{second.name}", times, tuple(acc[t] for t in times))


def residual_ratio(s: Shaper, frequency_hz: float | np.ndarray, damping_ratio: float = 0.0) -> np.ndarray:
    """Residual vibration of a mode with the shaper, relative to the unshaped command
    (the shaper's vector sum ``V``; Singer & Seering 1990)."""
    f = np.asarray(frequency_hz, dtype=float)
    w = 2.0 * np.pi * f
    wd = w * math.sqrt(1.0 - damping_ratio**2)
    t = np.asarray(s.times)[:, None]
    a = np.asarray(s.amplitudes)[:, None]
    decay = np.exp(damping_ratio * w.reshape(1, -1) * (t - t[-1]))
    return np.abs(np.sum(a * decay * np.exp(1j * wd.reshape(1, -1) * t), axis=0)).reshape(f.shape)
