"""Signal analysis of slosh results: peak, settle time, frequency and damping, theory.

All functions are pure numpy/scipy on arrays; no OpenFOAM involved.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "potential_frequency",
    "peak",
    "settle_time",
    "DampedSine",
    "fit_damped_sine",
    "viscous_wave_root",
    "creep_relaxation_rate",
    "boundary_layer_damping",
]


def potential_frequency(width: float, depth: float, gravity: float = 9.80665, mode: int = 1) -> float:
    """Linear potential-theory sloshing frequency of a rectangular tank [Hz].

    f_n = (1 / 2 pi) sqrt(g k tanh(k h)), k = n pi / L.
    """
    k = mode * math.pi / width
    return math.sqrt(gravity * k * math.tanh(k * depth)) / (2.0 * math.pi)


def peak(t: np.ndarray, eta: np.ndarray, t_min: float = 0.0) -> tuple[float, float]:
    """Largest elevation ``eta`` and its time, for ``t >= t_min``."""
    t = np.asarray(t)
    eta = np.asarray(eta)
    sel = t >= t_min
    if not sel.any():
        return float("nan"), float("nan")
    j = int(np.argmax(eta[sel]))
    return float(eta[sel][j]), float(t[sel][j])


def settle_time(t: np.ndarray, eta: np.ndarray, fraction: float = 0.05) -> float:
    """Time after which ``|eta|`` stays below ``fraction`` of its peak ``max |eta|``.

    Returns NaN when the signal has not settled by its last sample.
    """
    t = np.asarray(t)
    a = np.abs(np.asarray(eta))
    if a.size == 0:
        return float("nan")
    limit = fraction * a.max()
    above = np.nonzero(a > limit)[0]
    if above.size == 0:
        return float(t[0])
    j = above[-1]
    if j == a.size - 1:
        return float("nan")
    return float(t[j + 1])


@dataclass(frozen=True)
class DampedSine:
    """``y = amplitude * exp(-decay t) * cos(2 pi frequency t + phase) + offset``."""

    frequency: float  #: damped frequency [Hz]
    decay: float  #: amplitude decay rate [1/s]
    amplitude: float
    phase: float
    offset: float
    rms_error: float

    @property
    def damping_ratio(self) -> float:
        w = 2 * math.pi * self.frequency
        return self.decay / math.hypot(w, self.decay)

    def __call__(self, t: np.ndarray) -> np.ndarray:
        return (
            self.amplitude * np.exp(-self.decay * t) * np.cos(2 * math.pi * self.frequency * t + self.phase)
            + self.offset
        )


def _crossing_frequency(t: np.ndarray, y: np.ndarray) -> float:
    yc = y - np.mean(y)
    s = np.sign(yc)
    idx = np.nonzero(s[1:] * s[:-1] < 0)[0]
    if idx.size >= 2:
        tc = t[idx] - yc[idx] * (t[idx + 1] - t[idx]) / (yc[idx + 1] - yc[idx])  # interpolated crossings
        return 0.5 / float(np.mean(np.diff(tc)))
    spec = np.abs(np.fft.rfft((y - y.mean()) * np.hanning(y.size)))
    freqs = np.fft.rfftfreq(y.size, d=float(np.mean(np.diff(t))))
    return float(freqs[1 + int(np.argmax(spec[1:]))]) if spec.size > 1 else float("nan")


def fit_damped_sine(t: np.ndarray, y: np.ndarray, t_min: float = 0.0, t_max: float | None = None) -> DampedSine:
    """Least-squares fit of a damped cosine to ``y(t)`` on ``[t_min, t_max]``.

    Started from the zero-crossing frequency; used for the measured first mode
    (``first_mode_hz``) and its damping.
    """
    from scipy.optimize import least_squares

    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    sel = (t >= t_min) & (t <= (t_max if t_max is not None else t[-1]))
    t, y = t[sel], y[sel]
    if t.size < 8:
        raise ValueError("too few samples to fit a damped sine")
    t0 = t[0]
    tt = t - t0
    f0 = _crossing_frequency(tt, y)
    if not math.isfinite(f0) or f0 <= 0:
        f0 = 1.0 / max(tt[-1], 1e-9)
    amp0 = 0.5 * (y.max() - y.min())
    best = None
    for phase0 in np.linspace(0, 2 * math.pi, 8, endpoint=False):

        def resid(p: np.ndarray) -> np.ndarray:
            a, sig, f, ph, c = p
            return a * np.exp(-sig * tt) * np.cos(2 * math.pi * f * tt + ph) + c - y

        sol = least_squares(
            resid,
            [amp0, 0.1, f0, phase0, float(np.mean(y))],
            bounds=([0, -5, 0.2 * f0, -10, -np.inf], [np.inf, 50, 5 * f0, 20, np.inf]),
        )
        if best is None or sol.cost < best.cost:
            best = sol
    a, sig, f, ph, c = best.x
    # express relative to absolute time
    amp = a * math.exp(sig * t0)
    phase = ph - 2 * math.pi * f * t0
    rms = float(np.sqrt(np.mean(best.fun**2)))
    return DampedSine(float(f), float(sig), float(amp), float(phase), float(c), rms)


def viscous_wave_root(
    width: float, depth: float, kinematic_viscosity: float, gravity: float = 9.80665, mode: int = 1
) -> tuple[float, float]:
    """Decay rate [1/s] and frequency [Hz] of a linear viscous standing wave, free-slip walls.

    Solves Lamb's (1932, §349) dispersion relation of the linearized Navier-Stokes
    free-surface problem, ``(s + 2 nu k^2)^2 + w0^2 = 4 nu^2 k^3 sqrt(k^2 + s / nu)``, whose
    roots are the normal modes of the viscous initial-value solution of Wu, Eatock Taylor &
    Greaves (2001); ``w0^2 = g k tanh(k h)`` carries the finite depth (exact for deep
    water, a close approximation for k h >~ 1). For small ``nu k^2 / w0`` the decay rate
    tends to ``2 nu k^2``.
    """
    import cmath

    from scipy.optimize import fsolve

    nu = kinematic_viscosity
    k = mode * math.pi / width
    w02 = gravity * k * math.tanh(k * depth)

    def resid(v: np.ndarray) -> list[float]:
        s = complex(v[0], v[1])
        r = (s + 2 * nu * k * k) ** 2 + w02 - 4 * nu * nu * k**3 * cmath.sqrt(k * k + s / nu)
        return [r.real, r.imag]

    re, im = fsolve(resid, [-2 * nu * k * k, math.sqrt(w02)], xtol=1e-12)
    return float(-re), float(abs(im) / (2 * math.pi))


def creep_relaxation_rate(
    width: float,
    depth: float,
    kinematic_viscosity: float,
    gravity: float = 9.80665,
    mode: int = 1,
    bottom: str = "slip",
) -> float:
    """Decay rate [1/s] of a mode-``n`` surface tilt of a creeping (Stokes-flow) layer.

    Inertia-free linear solution for a liquid layer of depth ``h`` and viscosity ``nu``
    with free-slip side walls (the cosine modes fit them exactly), a stress-free surface
    and a free-slip (``"slip"``) or no-slip bottom, ``k = n pi / W``:

        slip:     sigma = g / (2 nu k) * (cosh 2kh - 1) / (sinh 2kh + 2kh)
        no_slip:  sigma = g / (2 nu k) * (sinh 2kh - 2kh) / (cosh 2kh + 2 (kh)^2 + 1)

    Both tend to ``g / (2 nu k)`` for deep layers; the no-slip one to the lubrication
    result ``g k^2 h^3 / (3 nu)`` for shallow ones. It is the creep of "unyielded"
    Bingham concrete in the regularized model, whose viscosity there is the cap ``nu0``.
    Valid when ``nu k^2`` far exceeds the inviscid frequency (overdamped).
    """
    k = mode * math.pi / width
    x = 2.0 * k * depth
    if bottom == "slip":
        shape = (math.cosh(x) - 1.0) / (math.sinh(x) + x)
    elif bottom == "no_slip":
        shape = (math.sinh(x) - x) / (math.cosh(x) + 0.5 * x * x + 1.0)
    else:
        raise ValueError("bottom must be 'slip' or 'no_slip'")
    return gravity / (2.0 * kinematic_viscosity * k) * shape


def boundary_layer_damping(
    width: float,
    depth: float,
    kinematic_viscosity: float,
    gravity: float = 9.80665,
    mode: int = 1,
    breadth: float | None = None,
    interior: bool = True,
) -> float:
    """Damping ratio of a standing slosh mode from laminar wall boundary layers (no-slip walls).

    Energy method of Case & Parkinson (1957, *J. Fluid Mech.* 2, 172-184; circular
    cylinder) and Keulegan (1959, *J. Fluid Mech.* 6, 33-50; rectangular basins): the
    potential-flow mode ``eta = a cos(k x) cos(w t)``, ``k = n pi / L``,
    ``w^2 = g k tanh(k h)`` slips along the walls, and a Stokes layer of thickness
    ``sqrt(2 nu / w)`` on each wetted wall dissipates ``(1/2) rho U0^2 sqrt(nu w / 2)`` per
    unit area (``U0``: the amplitude of the potential-flow slip velocity). Integrated over
    the floor, the two end walls (normal to the sloshing axis) and, for a 3D tank of
    breadth ``B``, the two side walls, and divided by twice the mode energy
    ``rho g a^2 L B / 4``, the amplitude decay rate is

        sigma_BL = sqrt(nu w / 2) k [1 / sinh(2 k h)                 (floor)
                                     + (1 - 2 k h / sinh(2 k h)) / (k L)   (end walls)
                                     + 1 / (k B)]                     (side walls, 3D),

    and ``interior`` adds the dissipation of the irrotational motion itself, ``2 nu k^2``
    (Lamb 1932, section 348). Returns ``zeta = sigma / w``, which scales as
    ``sqrt(nu / w)``.

    Parameters
    ----------
    width
        Tank length L along the sloshing axis [m].
    depth
        Liquid depth h [m].
    kinematic_viscosity
        nu [m^2/s].
    gravity
        [m/s^2].
    mode
        n = 1, 2, 3, ...
    breadth
        Tank breadth B across the axis [m]; ``None``: no side walls (a 2D section, whose
        front and back are not walls).
    interior
        Add the interior (free-slip) dissipation ``2 nu k^2``.

    Notes
    -----
    Linear, laminar, thin layers (``sqrt(2 nu / w)`` well below ``h`` and ``L``); no
    meniscus or contact-line dissipation (no surface tension in the CFD).
    """
    k = mode * math.pi / width
    w = math.sqrt(gravity * k * math.tanh(k * depth))
    x = 2.0 * k * depth
    bracket = 1.0 / math.sinh(x) + (1.0 - x / math.sinh(x)) / (k * width)
    if breadth is not None:
        bracket += 1.0 / (k * breadth)
    sigma = math.sqrt(kinematic_viscosity * w / 2.0) * k * bracket
    if interior:
        sigma += 2.0 * kinematic_viscosity * k * k
    return sigma / w
