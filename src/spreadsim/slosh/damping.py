"""Slosh damping of a concrete without its own CFD calibration, and when concrete rides rigidly.

Two pieces of physics that the choice of the equivalent slosh model
(:mod:`spreadsim.slosh.selection`) and the calibration on a CFD run
(:mod:`spreadsim.slosh.calibrate`) share:

* **Laminar boundary-layer damping** (:func:`laminar_damping`) of a Newtonian concrete in
  the rectangular hopper: the energy method of Case & Parkinson (1957, *J. Fluid Mech.* 2,
  172-184) and Keulegan (1959, *J. Fluid Mech.* 6, 33-50) -- Stokes layers on the floor,
  the two end walls and the two side walls of the potential-flow mode, plus the interior
  dissipation (Lamb 1932, *Hydrodynamics*, section 348), see
  :func:`spreadsim.slosh.analysis.boundary_layer_damping`:

      sigma_n = sqrt(nu w_n / 2) k_n [1/sinh(2 k_n h) + (1 - 2 k_n h / sinh(2 k_n h)) / (k_n L)
                                      + 1 / (k_n B)] + 2 nu k_n^2,      zeta_n = sigma_n / w_n,

  with ``k_n = n pi / L``, ``w_n^2 = g k_n tanh(k_n h)``, L the hopper length along the
  sloshing axis and B across. It assumes Stokes layers ``delta = sqrt(2 nu / w_1)`` thin
  against the depth the mode reaches, ``l = min(h, 1 / k_1, B / 2)``;
  :data:`LAYER_RATIO_LIMIT` bounds ``delta / l`` (checked against interFoam in
  ``docs/slosh.md``: within the CFD's known excess at 200 Pa s in the paper hopper,
  ``delta / l = 0.40``; 60 % below the CFD at 500 Pa s, ``delta / l = 0.63``).

* **The yield criterion** (:func:`yield_check`): a yield-stress concrete flows only where
  the stress exceeds ``tau_0``. The stress a slosh wave of amplitude ``A`` (wall elevation of
  mode 1) puts on the concrete is the hydrostatic shear of the tilted surface, the floor
  shear that holds a layer of depth ``h`` with the surface slope ``k_1 A`` (the shallow-layer
  momentum balance; Coussot 2005, *Rheometry of Pastes, Suspensions and Granular
  Materials*, ch. 2, for the static Bingham layer):

      tau_wave = rho g h k_1 A,     k_1 = pi / L.

  With ``tau_0 >= tau_wave`` for the largest wave the loading could raise (undamped
  potential theory, :func:`mode1_response_amplitude`: an upper estimate, any dissipation
  makes the wave smaller) the concrete does not yield: it moves with the hopper and has no
  slosh modes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .analysis import boundary_layer_damping

__all__ = [
    "LAYER_RATIO_LIMIT",
    "LaminarDamping",
    "laminar_damping",
    "stokes_layer_thickness",
    "YieldCheck",
    "yield_check",
    "wave_shear_stress",
    "mode1_response_amplitude",
]

#: Largest Stokes-layer thickness sqrt(2 nu / w_1) of the laminar damping estimate, as a
#: fraction of the depth the mode reaches, min(h, 1 / k_1, B / 2) [-].
LAYER_RATIO_LIMIT = 0.45


def stokes_layer_thickness(kinematic_viscosity: float, omega: float) -> float:
    """Thickness ``sqrt(2 nu / w)`` of the oscillating (Stokes) boundary layer [m]."""
    return math.sqrt(2.0 * kinematic_viscosity / omega)


@dataclass(frozen=True)
class LaminarDamping:
    """Laminar boundary-layer damping ratios of the modes along one axis (:func:`laminar_damping`)."""

    axis: str  #: "x" or "y"
    orders: tuple[int, ...]  #: n = 1, 3, 5, ...
    damping_ratio: tuple[float, ...]  #: zeta_n [-]
    layer_thickness_m: float  #: Stokes layer of mode 1, sqrt(2 nu / w_1) [m]
    layer_ratio: float  #: layer_thickness_m / min(h, 1 / k_1, B / 2) [-]
    valid: bool  #: layer_ratio <= LAYER_RATIO_LIMIT
    reason: str | None  #: why not valid (None when valid)


def laminar_damping(
    length: float,
    breadth: float,
    fill_height: float,
    kinematic_viscosity: float,
    gravity: float = 9.80665,
    n_modes: int = 3,
    axis: str = "x",
) -> LaminarDamping:
    """Damping ratios of the antisymmetric slosh modes of a Newtonian liquid in a closed rectangular tank.

    Laminar Stokes layers on the floor, both end walls and both side walls (no-slip walls
    all round, as in the real hopper) plus the interior dissipation, by the energy method
    of Case & Parkinson (1957) and Keulegan (1959) -- the formula in the module docstring,
    :func:`spreadsim.slosh.analysis.boundary_layer_damping` with ``breadth = B``.

    Parameters
    ----------
    length
        Tank length L along the sloshing axis [m].
    breadth
        Tank length B across it [m].
    fill_height
        Liquid depth h [m].
    kinematic_viscosity
        nu [m^2/s].
    gravity
        [m/s^2].
    n_modes
        Modes n = 1, 3, 5, ...
    axis
        "x" or "y" (label).

    Returns
    -------
    LaminarDamping
        ``valid`` is False (and ``reason`` says why) when the Stokes layer of mode 1 is
        thicker than :data:`LAYER_RATIO_LIMIT` times ``min(h, 1 / k_1, B / 2)``: the
        thin-layer theory no longer holds there (the concrete is then close to or beyond
        critical damping, which only a CFD calibration measures). Mode 1 decides: it
        carries most of the sloshing mass (57 % of the concrete in the paper hopper,
        mode 3 2 %); the higher modes take the same formula.
    """
    if n_modes < 1:
        raise ValueError("n_modes must be >= 1")
    if min(length, breadth, fill_height, kinematic_viscosity, gravity) <= 0:
        raise ValueError("length, breadth, fill_height, kinematic_viscosity and gravity must be > 0")
    orders = tuple(2 * j + 1 for j in range(n_modes))
    zetas = tuple(
        boundary_layer_damping(length, fill_height, kinematic_viscosity, gravity, mode=n, breadth=breadth)
        for n in orders
    )
    k1 = math.pi / length
    w1 = math.sqrt(gravity * k1 * math.tanh(k1 * fill_height))
    delta = stokes_layer_thickness(kinematic_viscosity, w1)
    ratio = delta / min(fill_height, 1.0 / k1, 0.5 * breadth)
    valid = ratio <= LAYER_RATIO_LIMIT
    reason = (
        None
        if valid
        else (
            f"its Stokes layer sqrt(2 nu / w1) = {delta:.3f} m is {ratio:.2f} of the depth the mode reaches "
            f"min(h, 1/k1, B/2) (> {LAYER_RATIO_LIMIT:g}): beyond the laminar boundary-layer damping "
            f"(Keulegan 1959), which would give zeta1 = {zetas[0]:.3g}"
        )
    )
    return LaminarDamping(axis, orders, zetas, delta, ratio, valid, reason)


def wave_shear_stress(density: float, gravity: float, fill_height: float, length: float, amplitude: float) -> float:
    """Hydrostatic shear ``rho g h k_1 A`` [Pa] of a mode-1 wave of wall elevation ``A`` [m] (``k_1 = pi / L``)."""
    return density * gravity * fill_height * (math.pi / length) * abs(amplitude)


@dataclass(frozen=True)
class YieldCheck:
    """Yield stress of the concrete against the shear of the largest slosh wave (:func:`yield_check`)."""

    yield_stress_pa: float  #: tau_0 [Pa]
    wave_shear_pa: float  #: rho g h k_1 A [Pa]
    wave_amplitude_m: float  #: A: mode-1 wall elevation of undamped potential theory [m]
    what: str  #: the loading that raises the wave (for the text)

    @property
    def holds(self) -> bool:
        """True when the concrete has a yield stress and it reaches the wave's shear (``tau_0 >= tau_wave``)."""
        return self.yield_stress_pa > 0.0 and self.yield_stress_pa >= self.wave_shear_pa

    def text(self) -> str:
        """One sentence with the numbers."""
        verb = "does not yield" if self.holds else "yields"
        rel = ">=" if self.holds else "<"
        return (
            f"the concrete {verb}: yield stress {self.yield_stress_pa:.4g} Pa {rel} the hydrostatic shear "
            f"rho g h k1 A = {self.wave_shear_pa:.4g} Pa of the largest wave ({1000 * self.wave_amplitude_m:.3g} mm "
            f"at the wall, undamped potential theory) under {self.what}"
        )

    def as_dict(self) -> dict[str, float | str | bool]:
        return {
            "yield_stress_pa": self.yield_stress_pa,
            "wave_shear_pa": self.wave_shear_pa,
            "wave_amplitude_m": self.wave_amplitude_m,
            "loading": self.what,
            "yield_stress_holds": self.holds,
        }


def yield_check(
    yield_stress: float,
    density: float,
    gravity: float,
    fill_height: float,
    length: float,
    amplitude: float,
    what: str = "the loading",
) -> YieldCheck:
    """Whether a yield stress ``tau_0`` [Pa] holds the concrete against a mode-1 wave of wall elevation ``amplitude`` [m].

    The criterion ``tau_0 >= rho g h k_1 A`` (module docstring): the hydrostatic shear of the
    largest wave the loading could raise does not reach the yield stress.
    """
    return YieldCheck(
        float(yield_stress),
        wave_shear_stress(density, gravity, fill_height, length, amplitude),
        abs(float(amplitude)),
        what,
    )


def mode1_response_amplitude(
    length: float,
    fill_height: float,
    gravity: float = 9.80665,
    *,
    initial_velocity: float = 0.0,
    surface_amplitude: float = 0.0,
    acceleration: Sequence[Sequence[float]] = (),
    margin_periods: float = 1.5,
) -> float:
    """Largest wall elevation [m] of the undamped potential-theory mode 1 under a loading.

    The oscillator ``x'' + w1^2 x = -a(t)`` (``w1^2 = g k1 tanh(k1 h)``, wall elevation
    ``4 tanh(k1 h) / (k1 L) x``; :mod:`spreadsim.slosh.equivalent`) started with
    ``x' = initial_velocity`` (the paper's relative start) and the wall elevation
    ``surface_amplitude``, driven by the rows ``(t, a, ...)`` of ``acceleration`` (linear in
    between, held after the last row), run up to ``margin_periods`` periods past the last row.
    Without damping this is an upper estimate of the real wave.
    """
    from .equivalent import _advance_modes

    k = math.pi / length
    th = math.tanh(k * fill_height)
    w = math.sqrt(gravity * k * th)
    gain = 4.0 * th / (k * length)
    x = np.array([surface_amplitude / gain])
    v = np.array([float(initial_velocity)])
    rows = np.asarray(acceleration, dtype=float) if len(acceleration) else np.zeros((0, 2))
    t_end = (float(rows[-1, 0]) if rows.size else 0.0) + margin_periods * 2.0 * math.pi / w
    dt = min(0.005, 2.0 * math.pi / w / 100.0)
    n = max(1, int(math.ceil(t_end / dt)))
    tt = np.arange(n) * dt
    a_mid = np.interp(tt + 0.5 * dt, rows[:, 0], rows[:, 1]) if rows.size else np.zeros(n)
    best = abs(float(x[0]))
    om, ze = np.array([w]), np.array([0.0])
    for a in a_mid:
        x, v = _advance_modes(x, v, om, ze, np.array([a]), dt)
        best = max(best, abs(float(x[0])))
    return gain * best
