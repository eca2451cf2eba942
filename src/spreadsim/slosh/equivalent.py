"""Equivalent mechanical slosh model: one spring-mass oscillator per slosh mode.

The cheap stand-in for the CFD in the co-simulation slot (same ``init / step /
outputs`` as :class:`~spreadsim.slosh.subsystem.SloshSubsystem`). It is linear potential
theory of a rectangular tank (width ``W`` along X, depth ``D`` along Y, fill ``h``)
written as oscillators (Graham & Rodriguez 1952; Dodge 2000, *The new "Dynamic
Behavior of Liquids in Moving Containers"*, §3): for the antisymmetric modes
``n = 1, 3, 5, ...`` along a tank length ``L`` (``L = W`` for X, ``L = D`` for Y)

    k_n = n pi / L,   omega_n^2 = g_eff k_n tanh(k_n h),
    m_n = 8 rho B tanh(k_n h) / (L k_n^3)          (B: the tank's other dimension),

and the relative displacement ``x_n`` of mass ``m_n`` obeys

    x_n'' + 2 zeta_n omega_n x_n' + omega_n^2 x_n = -a,

with ``a`` the hopper acceleration along ``L`` and ``g_eff = g + a_z``. The loads of the
concrete on the hopper follow from its momentum and the linear wall and floor
pressures (derivation in ``docs/slosh.md``), about the floor centre:

    F_x = -(m a_x + sum m_n x_n''),          F_z = -m (g + a_z),
    M_y = -m a_x (h/2 + W^2 / (12 h)) - sum m_n x_n'' H_n,
    H_n = h - (1 - 2 sech(k_n h)) / (k_n tanh(k_n h)),

(``M_x`` likewise from the Y modes with the opposite sign, as ``M_x = y F_z - z F_y``),
which includes the floor pressure (Dodge's "IBP" moment arm). The wall elevation is
``eta(x = W) = sum 4 tanh(k_n h) / (k_n W) x_n``; a steady ``a_x`` tilts the surface by
exactly ``-a_x / g``. The damping ratio is not from potential theory: fit it to a CFD run
with :func:`damping_from_cfd` (the paper case gives the default
``slosh.rom_damping_ratio``), or calibrate frequencies and damping ratios per mode on the
CFD run with :func:`spreadsim.slosh.calibrate.calibrate` and build the model with
:meth:`EquivalentSloshModel.from_calibration` (per-mode ``frequencies_hz`` replace the
potential-theory ``omega_n`` at the gravity ``g``; under ``g_eff`` they scale as
``sqrt(g_eff / g)`` like the theory).

Any ``zeta_n >= 0`` is allowed: underdamped, critically damped (``zeta_n = 1``) and
overdamped (``zeta_n > 1``: very viscous concrete, whose surface creeps back without
oscillating). Within a macro-step the acceleration is held constant and the oscillators
are advanced exactly (the closed-form solution of each regime), so the result does not
depend on the macro-step; the ``*_mean`` outputs are exact step averages (impulse / step).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from spreadsim.scenario import Scenario

    from .slosh_model import CalibratedSloshModel

__all__ = ["SloshMode", "EquivalentSloshModel", "slosh_modes", "damping_from_cfd"]


@dataclass(frozen=True)
class SloshMode:
    """One antisymmetric slosh mode of a rectangular tank along ``axis``."""

    axis: str  #: "x" or "y"
    order: int  #: n = 1, 3, 5, ... (half-wavelengths across the tank)
    length: float  #: tank length along the axis L [m]
    wavenumber: float  #: k_n = n pi / L [1/m]
    mass: float  #: m_n [kg]
    arm: float  #: H_n: moment arm of m_n x_n'' above the floor, floor pressure included [m]
    wall_gain: float  #: eta at the far wall per unit x_n [-]
    damping_ratio: float  #: zeta_n [-]
    #: measured / potential-theory frequency (1: potential theory; set by ``frequencies_hz``)
    frequency_scale: float = 1.0

    def omega(self, gravity: float, fill_height: float) -> float:
        """Natural circular frequency with the effective gravity [rad/s] (times :attr:`frequency_scale`)."""
        k = self.wavenumber
        return self.frequency_scale * math.sqrt(max(gravity, 0.0) * k * math.tanh(k * fill_height))

    def mass_height(self, fill_height: float) -> float:
        """Height of ``m_n`` above the floor in a tilting tank [m]: ``h − (2/k_n) tanh(k_n h/2)``.

        Equal to :attr:`arm` ``− g/ω_n²`` (potential theory): :attr:`arm` includes the floor
        pressure and with it the hydrostatic moment ``m_n g x_n`` of the displaced surface,
        which a model of the mass on the tilted floor carries as the potential
        ``m_n g θ x_n``; with this height, the mass's moment on the tank under translation is
        ``−m_n H_n x_n''`` as above (``Σ_n m_n g/ω_n² = m W²/(12 h)`` is the rigid arm's
        ``W²/(12 h)``), and the linear potential flow of a pitching tank gives the same
        coupling, ``x_n'' + ω_n² x_n = −(a_p + g θ)`` with ``a_p`` the acceleration of the
        tank's point at this height.
        """
        k = self.wavenumber
        return fill_height - 2.0 * math.tanh(0.5 * k * fill_height) / k


def slosh_modes(
    length: float,
    breadth: float,
    fill_height: float,
    density: float,
    n_modes: int = 3,
    damping_ratio: float | Sequence[float] = 0.05,
    axis: str = "x",
) -> list[SloshMode]:
    """The first ``n_modes`` antisymmetric modes (orders 1, 3, 5, ...) along one axis.

    Parameters
    ----------
    length
        Tank length along the axis L [m].
    breadth
        Tank length across (the other horizontal dimension) B [m].
    fill_height
        Liquid depth h [m].
    density
        [kg/m^3].
    n_modes
        Number of modes.
    damping_ratio
        One zeta for all modes, or one per mode [-].
    axis
        "x" or "y" (label only).
    """
    if n_modes < 1:
        raise ValueError("n_modes must be >= 1")
    if min(length, breadth, fill_height, density) <= 0:
        raise ValueError("length, breadth, fill_height and density must be > 0")
    zetas = [float(damping_ratio)] * n_modes if np.isscalar(damping_ratio) else [float(z) for z in damping_ratio]  # type: ignore[arg-type]
    if len(zetas) != n_modes or any(z < 0 for z in zetas):
        raise ValueError("damping_ratio: one value >= 0, or one per mode")
    h = fill_height
    out = []
    for j in range(n_modes):
        n = 2 * j + 1
        k = n * math.pi / length
        th = math.tanh(k * h)
        out.append(
            SloshMode(
                axis=axis,
                order=n,
                length=length,
                wavenumber=k,
                mass=8.0 * density * breadth * th / (length * k**3),
                arm=h - (1.0 - 2.0 * _sech(k * h)) / (k * th),
                wall_gain=4.0 * th / (k * length),
                damping_ratio=zetas[j],
            )
        )
    return out


def _sech(x: float) -> float:
    e = math.exp(-abs(x))
    return 2.0 * e / (1.0 + e * e)


def damping_from_cfd(result: Any) -> float:
    """Damping ratio of the first mode measured in a CFD run (:class:`SloshResult`).

    The antisymmetric surface elevation of the run is fitted by a damped sine
    (:meth:`SloshResult.first_mode`); its ``decay / omega`` is the ratio.

    Raises
    ------
    ValueError
        When the run's signal cannot be fitted.
    """
    fit = result.first_mode()
    if fit is None or not math.isfinite(fit.damping_ratio):
        raise ValueError("the CFD run has no fittable first-mode oscillation")
    return float(max(fit.damping_ratio, 0.0))


def _free_response(omega: np.ndarray, zeta: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Decay factors of y'' + 2 zeta omega y' + omega^2 y = 0 over ``dt``, for any zeta >= 0.

    Returns ``(C, S)`` with ``y(dt) = C y0 + S (v0 + zeta omega y0)`` and
    ``v(dt) = C v0 - S (zeta omega v0 + omega^2 y0)``, i.e. ``C = e^(-zeta omega dt) cosh(mu dt)``
    and ``S = e^(-zeta omega dt) sinh(mu dt) / mu`` with ``mu = omega sqrt(zeta^2 - 1)``:

    * underdamped (zeta < 1): ``mu = i omega_d``, ``C = e cos(omega_d dt)``, ``S = e sin(omega_d dt) / omega_d``;
    * critically damped (zeta = 1): ``C = e``, ``S = e dt``;
    * overdamped (zeta > 1): the two real rates ``r1,2 = omega (zeta -+ sqrt(zeta^2 - 1))``,
      ``C = (e^(-r1 dt) + e^(-r2 dt)) / 2``, ``S = e^(-r1 dt) (1 - e^(-2 mu dt)) / (2 mu)``, written
      so that a large ``zeta omega dt`` neither overflows nor cancels (``r1 = omega / (zeta +
      sqrt(zeta^2 - 1))`` without subtraction, ``expm1`` for ``1 - e^(-2 mu dt)``).
    """
    lam = zeta * omega
    e = np.exp(-lam * dt)
    c = np.empty_like(omega)
    s = np.empty_like(omega)
    under = zeta < 1.0
    over = zeta > 1.0
    crit = ~(under | over)
    if np.any(under):
        wd = omega[under] * np.sqrt((1.0 - zeta[under]) * (1.0 + zeta[under]))
        c[under] = e[under] * np.cos(wd * dt)
        s[under] = e[under] * np.sin(wd * dt) / wd
    if np.any(crit):
        c[crit] = e[crit]
        s[crit] = e[crit] * dt
    if np.any(over):
        w, z = omega[over], zeta[over]
        mu = w * np.sqrt((z - 1.0) * (z + 1.0))
        r1 = w / (z + np.sqrt((z - 1.0) * (z + 1.0)))  # slow rate, = w (z - sqrt(z^2 - 1))
        e1 = np.exp(-r1 * dt)
        e2 = np.exp(-(lam[over] + mu) * dt)
        c[over] = 0.5 * (e1 + e2)
        s[over] = e1 * (-np.expm1(-2.0 * mu * dt)) / (2.0 * mu)
    return c, s


def _advance_modes(
    x: np.ndarray, v: np.ndarray, omega: np.ndarray, zeta: np.ndarray, a: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Exact step of x'' + 2 zeta omega x' + omega^2 x = -a (a held) for arrays of modes, any zeta >= 0.

    ``omega = 0`` (no restoring force: free fall, ``x'' = -a``) is handled too.
    """
    x_new = np.empty_like(x)
    v_new = np.empty_like(v)
    free = omega <= 0.0
    if np.any(free):
        x_new[free] = x[free] + v[free] * dt - 0.5 * a[free] * dt * dt
        v_new[free] = v[free] - a[free] * dt
    osc = ~free
    if np.any(osc):
        w, z = omega[osc], zeta[osc]
        xp = -a[osc] / w**2  # particular solution: the static deflection under the held a
        y0, v0 = x[osc] - xp, v[osc]
        c, s = _free_response(w, z, dt)
        lam = z * w
        x_new[osc] = c * y0 + s * (v0 + lam * y0) + xp
        v_new[osc] = c * v0 - s * (lam * v0 + w * w * y0)
    return x_new, v_new


def _advance(x: float, v: float, omega: float, zeta: float, a: float, dt: float) -> tuple[float, float]:
    """Exact step of x'' + 2 zeta omega x' + omega^2 x = -a with constant a (any zeta >= 0; one mode)."""
    xn, vn = _advance_modes(
        np.array([x], dtype=float),
        np.array([v], dtype=float),
        np.array([omega], dtype=float),
        np.array([zeta], dtype=float),
        np.array([a], dtype=float),
        dt,
    )
    return float(xn[0]), float(vn[0])


class EquivalentSloshModel:
    """Spring-mass slosh model of the hopper concrete, advanced by a master in macro-steps.

    Parameters
    ----------
    width, depth
        Inner hopper size along X and Y [m].
    fill_height
        Concrete depth at rest [m].
    density
        Concrete density [kg/m^3].
    gravity
        [m/s^2].
    n_modes
        Modes per horizontal axis.
    damping_ratio
        zeta >= 0 of every mode, or one per mode (see :func:`damping_from_cfd`); values of 1
        and above are critically damped and overdamped modes.
    reference_point
        Moment reference ``(x, y, z)`` in the hopper frame (origin: floor corner at the
        left wall X = 0, front wall Y = 0) [m]; ``None``: the floor centre.
    axes
        Horizontal axes that slosh: ``"xy"`` (default), ``"x"`` (the concrete moves with
        the hopper along Y) or ``"y"`` (the Y modes only, which the 2D CFD section lacks).
    frequencies_hz
        Natural frequencies of the X modes n = 1, 3, 5, ... at the gravity ``gravity``
        [Hz], in order, replacing potential theory (``None`` entries and modes past the
        list keep it); e.g. measured in a CFD run (:meth:`from_calibration`). Under an
        effective gravity ``g_eff = g + a_z`` each scales as ``sqrt(g_eff / g)``, as the
        theory does.
    damping_ratio_y
        zeta of the Y modes (one, or one per mode); ``None``: ``damping_ratio``.

    Notes
    -----
    Linear theory: valid while the wall elevation stays well below the fill height and
    the freeboard; the nonlinear (wave steepening, run-up) and yield-stress effects that
    the CFD shows are not represented. A funnel hopper is approximated by a rectangle of
    the same width and volume.
    """

    def __init__(
        self,
        width: float,
        depth: float,
        fill_height: float,
        density: float,
        gravity: float = 9.80665,
        n_modes: int = 3,
        damping_ratio: float | Sequence[float] = 0.05,
        reference_point: tuple[float, float, float] | None = None,
        axes: str = "xy",
        frequencies_hz: Sequence[float | None] | None = None,
        damping_ratio_y: float | Sequence[float] | None = None,
    ) -> None:
        if axes not in ("x", "y", "xy"):
            raise ValueError("axes must be 'x', 'y' or 'xy'")
        self.width, self.depth, self.fill_height = float(width), float(depth), float(fill_height)
        self.density, self.gravity = float(density), float(gravity)
        self.mass = density * width * depth * fill_height
        self.reference_point = reference_point if reference_point is not None else (0.5 * width, 0.5 * depth, 0.0)
        self.axes = axes
        self.modes: list[SloshMode] = []
        if "x" in axes:
            x_modes = slosh_modes(width, depth, fill_height, density, n_modes, damping_ratio, "x")
            freqs = list(frequencies_hz) if frequencies_hz is not None else []
            if len(freqs) > n_modes:
                raise ValueError(f"frequencies_hz: {len(freqs)} values for {n_modes} X modes")
            for j, f in enumerate(freqs):
                if f is None:
                    continue
                if not (math.isfinite(f) and f > 0.0):
                    raise ValueError(f"frequencies_hz[{j}] = {f!r} must be finite and > 0")
                f_theory = x_modes[j].omega(self.gravity, fill_height) / (2.0 * math.pi)
                x_modes[j] = replace(x_modes[j], frequency_scale=float(f) / f_theory)
            self.modes += x_modes
        elif frequencies_hz is not None and any(f is not None for f in frequencies_hz):
            raise ValueError("frequencies_hz are X-mode frequencies: axes must include 'x'")
        if "y" in axes:
            zy = damping_ratio if damping_ratio_y is None else damping_ratio_y
            self.modes += slosh_modes(depth, width, fill_height, density, n_modes, zy, "y")
        # per-mode constants as arrays (the step is vectorized over the modes)
        self._is_x = np.array([md.axis == "x" for md in self.modes], dtype=bool)
        self._mass_n = np.array([md.mass for md in self.modes])
        self._arm_n = np.array([md.arm for md in self.modes])
        #: height of each mode's mass point above the concrete's centroid in a tilting tank [m]
        self._height_n = np.array([md.mass_height(self.fill_height) - 0.5 * self.fill_height for md in self.modes])
        self._pitch_inertia = self.pitch_inertia()
        self._alpha = np.zeros(3)
        self._gain_n = np.array([md.wall_gain for md in self.modes])
        self._zeta_n = np.array([md.damping_ratio for md in self.modes])
        self._ktanh_n = np.array(
            [md.frequency_scale**2 * md.wavenumber * math.tanh(md.wavenumber * self.fill_height) for md in self.modes]
        )
        self.t = 0.0
        self._x = np.zeros(len(self.modes))
        self._v = np.zeros(len(self.modes))
        self._acc = np.zeros(3)
        self._saved: tuple[float, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]] | None = None
        self._last: dict[str, Any] = {}

    @classmethod
    def from_scenario(
        cls,
        scenario: Scenario,
        damping_ratio: float | Sequence[float] | None = None,
        n_modes: int | None = None,
        axes: str = "xy",
        damping_ratio_y: float | Sequence[float] | None = None,
    ) -> EquivalentSloshModel:
        """Build the model of a scenario's hopper (``slosh.rom_*`` keys unless given).

        ``damping_ratio`` (X modes, and the Y modes unless ``damping_ratio_y`` is given) is
        ``slosh.rom_damping_ratio`` when None -- the value fitted to the paper concrete in
        the paper hopper; :func:`spreadsim.slosh.selection.select_slosh_model` chooses the
        damping for other concretes.
        """
        geo = scenario.machine.hopper.geometry
        sl = scenario.slosh
        from .mesh import HopperSection

        sec = HopperSection.from_geometry(geo)
        h = sec.area_below(sec.fill_height) / sec.width  # same volume
        return cls(
            geo.width,
            geo.depth,
            h,
            scenario.concrete.density,
            scenario.environment.gravity,
            n_modes=n_modes if n_modes is not None else sl.rom_modes,
            damping_ratio=damping_ratio if damping_ratio is not None else sl.rom_damping_ratio,
            axes=axes,
            damping_ratio_y=damping_ratio_y,
        )

    @classmethod
    def from_calibration(
        cls,
        model: CalibratedSloshModel,
        scenario: Scenario,
        axes: str = "xy",
        n_modes: int | None = None,
        reference_point: tuple[float, float, float] | None = None,
    ) -> EquivalentSloshModel:
        """The scenario's hopper with the frequencies and damping ratios calibrated on a CFD run.

        Parameters
        ----------
        model
            Calibration of a CFD run of this hopper (:func:`spreadsim.slosh.calibrate.calibrate`).
        scenario
            Scenario with the same hopper geometry, fill, density and gravity as the CFD run.
        axes
            ``"xy"``, ``"x"`` or ``"y"`` as in the constructor.
        n_modes
            Modes per axis; ``None``: ``slosh.rom_modes`` (at least the calibrated ones).
        reference_point
            Moment reference as in the constructor.

        Returns
        -------
        EquivalentSloshModel
            X modes with the calibrated orders take the CFD frequency and damping ratio
            (masses and arms stay potential theory); X modes above the calibrated ones keep
            the potential-theory frequency and take the damping ratio of the highest
            calibrated mode. The **Y modes** (the 2D CFD section has none) keep the
            potential-theory frequencies and take the fitted **mode-1** damping ratio.

        Raises
        ------
        ValueError
            If the calibration is not usable (``model.calibrated`` is False; the concrete
            moving with the hopper, ``model.rides_rigidly``, has no modes either) or was made on
            another hopper section (width, mean fill depth, density or gravity differ by
            more than 0.1 %).
        """
        if model.rides_rigidly:
            raise ValueError(
                f"the slosh calibration is not usable: the concrete moves with the hopper ({model.regime_reason})"
            )
        if not model.calibrated:
            raise ValueError(f"the slosh calibration is not usable: {model.reason}")
        geo = scenario.machine.hopper.geometry
        base = cls.from_scenario(scenario, n_modes=n_modes, axes="x")
        mine = {
            "width_m": base.width,
            "fill_height_m": base.fill_height,
            "density_kg_m3": base.density,
            "gravity_m_s2": base.gravity,
        }
        theirs = {
            "width_m": model.width_m,
            "fill_height_m": model.fill_height_m,
            "density_kg_m3": model.density_kg_m3,
            "gravity_m_s2": model.gravity_m_s2,
        }
        for key, v in mine.items():
            if abs(v - theirs[key]) > 1e-3 * abs(v):
                raise ValueError(f"the slosh calibration is for {key} = {theirs[key]:g}, the scenario has {v:g}")
        n = n_modes if n_modes is not None else scenario.slosh.rom_modes
        by_order = {md.order: md for md in model.modes}
        n = max(n, max(by_order) // 2 + 1)
        freqs: list[float | None] = []
        zetas: list[float] = []
        last_zeta = model.modes[0].damping_ratio
        for j in range(n):
            md = by_order.get(2 * j + 1)
            if md is not None:
                freqs.append(md.frequency_hz)
                last_zeta = md.damping_ratio
            else:
                freqs.append(None)
            zetas.append(max(float(last_zeta), 0.0))
        return cls(
            geo.width,
            geo.depth,
            base.fill_height,
            base.density,
            base.gravity,
            n_modes=n,
            damping_ratio=zetas,
            reference_point=reference_point,
            axes=axes,
            frequencies_hz=freqs if "x" in axes else None,
            damping_ratio_y=max(float(model.modes[0].damping_ratio), 0.0),
        )

    def pitch_inertia(self) -> tuple[float, float]:
        """The concrete's own rotational inertia in a turning tank [kg m^2], about the hopper's
        X and Y axes through the concrete's centroid: ``(I_x, I_y)``.

        In potential flow the liquid of a turning closed rectangle of sides ``a``, ``b`` does
        not turn with it; its kinetic energy is that of a body of rotational inertia
        ``rho (I_p - J_t)`` per unit length (Lamb 1932, *Hydrodynamics*, §72: 0.1565 of the
        frozen liquid's for a square), ``I_p = a b (a^2 + b^2) / 12`` the polar moment and
        ``J_t = (a b^3 / 3) [1 - (192 / pi^5) (b / a) sum_{n odd} tanh(n pi a / (2 b)) / n^5]``
        (``a >= b``) the torsion constant of the section -- the relative motion's stream
        function solves the same Poisson problem as Prandtl's torsion function. With the
        free surface the slosh modes, their masses at :meth:`SloshMode.mass_height`, add
        the rest of the open tank's inertia. Y modes turn about X (section depth × fill),
        X modes about Y (section width × fill).
        """
        rho, h = self.density, self.fill_height

        def per_length(a: float, b: float) -> float:
            a, b = max(a, b), min(a, b)
            series = sum(math.tanh(n * math.pi * a / (2.0 * b)) / n**5 for n in range(1, 40, 2))
            torsion = a * b**3 / 3.0 * (1.0 - 192.0 / math.pi**5 * (b / a) * series)
            return a * b * (a * a + b * b) / 12.0 - torsion

        return rho * self.width * per_length(self.depth, h), rho * self.depth * per_length(self.width, h)

    @property
    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Relative displacements ``x_n`` [m] and velocities ``x_n'`` [m/s] of the slosh masses (copies)."""
        return self._x.copy(), self._v.copy()

    # ------------------------------------------------------------------ protocol
    def init(
        self,
        t0: float = 0.0,
        acceleration: Sequence[float] = (0.0, 0.0, 0.0),
        macro_step: float = 0.05,
        initial_velocity: Sequence[float] = (0.0, 0.0),
        angular_velocity: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        """Start at rest relative to the hopper at time ``t0`` [s].

        ``acceleration`` is the hopper acceleration ``(a_x, a_y, a_z)`` [m/s^2] at ``t0``
        (sets the initial outputs); ``initial_velocity`` a uniform concrete velocity
        ``(u_x, u_y)`` relative to the hopper at ``t0`` (the paper's relative method: each
        slosh mass starts with it). ``macro_step`` and the hopper frame's
        ``angular_velocity`` are accepted for the protocol (the oscillators are advanced
        exactly for any step; linear, they do not feel the frame's rate).
        """
        self.t = float(t0)
        self._acc = self._vector(acceleration)
        self._x[:] = 0.0
        for j, m in enumerate(self.modes):
            self._v[j] = float(initial_velocity[0] if m.axis == "x" else initial_velocity[1])
        self._saved = None
        self._last = self._loads(self._acc, np.zeros(len(self.modes)), np.zeros(len(self.modes)))
        self._last.update(self._mean_keys(self._last))
        self._last["sloshing_moment_mean"] = np.zeros(3)

    def step(
        self, t_next: float, acceleration: Sequence[float], angular_acceleration: Sequence[float] | None = None
    ) -> None:
        """Advance to ``t_next`` [s] with the hopper acceleration ``(a_x, a_y, a_z)`` [m/s^2] held.

        ``angular_acceleration``: the hopper's ``(alpha_x, alpha_y, alpha_z)`` [rad/s^2] in its
        own axes, held too (a hopper tilting on its hanger); each mode's mass point, at its
        height ``c_n`` above the centroid (:meth:`SloshMode.mass_height`), then accelerates
        by ``a + alpha x (0, 0, c_n)``. None: the tank does not turn.
        """
        dt = float(t_next) - self.t
        if dt <= 0.0:
            raise ValueError(f"t_next = {t_next:g} must exceed the current time {self.t:g}")
        acc = self._vector(acceleration)
        alpha = np.zeros(3) if angular_acceleration is None else self._vector(angular_acceleration)
        self._alpha = alpha
        self._saved = (self.t, self._x.copy(), self._v.copy(), self._acc.copy(), dict(self._last))
        g_eff = self.gravity + acc[2]
        x0, v0 = self._x.copy(), self._v.copy()
        om = np.sqrt(max(g_eff, 0.0) * self._ktanh_n)
        zeta = self._zeta_n
        a_axis = np.where(self._is_x, acc[0] + self._height_n * alpha[1], acc[1] - self._height_n * alpha[0])
        self._x, self._v = _advance_modes(self._x, v0, om, zeta, a_axis, dt)
        xdd = -a_axis - om**2 * self._x - 2.0 * zeta * om * self._v
        xdd_mean = (self._v - v0) / dt
        self.t = float(t_next)
        self._acc = acc
        out = self._loads(acc, xdd, self._x)
        mean = self._loads(acc, xdd_mean, self._x)
        out["force_mean"], out["moment_mean"] = mean["force"], mean["moment"]
        out["sloshing_moment_mean"] = self._sloshing_moment(xdd_mean, 0.5 * (x0 + self._x), g_eff)
        self._last = out

    def _sloshing_moment(self, xdd: np.ndarray, x: np.ndarray, g_eff: float) -> np.ndarray:
        """Moment [N m] about the centroid, hopper axes, of the concrete beyond a particle at
        its centroid: the inertia force ``-m_n x_n''`` at each mode's mass point ``c_n``
        above the centroid, the weight ``m_n g`` displaced by ``x_n`` along the floor, and
        the concrete's own rotational inertia (:meth:`pitch_inertia`) against the hopper's
        angular acceleration of the step (the loads the hopper particle, which carries the
        whole concrete at its centroid, does not get from its force)."""
        m_n, c_n, is_x = self._mass_n, self._height_n, self._is_x
        inertia_x, inertia_y = self._pitch_inertia
        my = float((-m_n * c_n * xdd + m_n * g_eff * x)[is_x].sum()) - inertia_y * self._alpha[1]
        mx = float((m_n * c_n * xdd - m_n * g_eff * x)[~is_x].sum()) - inertia_x * self._alpha[0]
        return np.array([mx, my, 0.0])

    def rollback(self) -> None:
        """Undo the last :meth:`step` (for a master that iterates a macro-step)."""
        if self._saved is None:
            raise RuntimeError("nothing to roll back: no step since init or the last rollback")
        self.t, self._x, self._v, self._acc, self._last = self._saved
        self._saved = None

    def outputs(self) -> dict[str, Any]:
        """Loads of the concrete on the hopper (whole hopper, hopper frame X, Y, Z).

        Keys: ``t`` [s]; ``force``, ``force_mean`` (step average) [N] and ``moment``,
        ``moment_mean`` [N m] about :attr:`reference_point`, arrays of 3, weight included;
        ``force_static``, ``moment_static`` (at rest); ``sloshing_moment_mean``: the step
        average of the sloshing masses' moment about the centroid beyond the rigid concrete
        (:meth:`_sloshing_moment`) [N m]; ``eta_left_wall``, ``eta_right_wall`` (X walls) [m].
        """
        return {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in self._last.items()}

    # ------------------------------------------------------------------ helpers
    @staticmethod
    def _vector(acceleration: Sequence[float]) -> np.ndarray:
        a = np.asarray(acceleration, dtype=float).reshape(-1)
        if a.size != 3 or not np.all(np.isfinite(a)):
            raise ValueError("acceleration must be 3 finite components (a_x, a_y, a_z) [m/s^2]")
        return a

    @staticmethod
    def _mean_keys(out: dict[str, Any]) -> dict[str, Any]:
        return {"force_mean": out["force"].copy(), "moment_mean": out["moment"].copy()}

    def _loads(self, acc: np.ndarray, xdd: np.ndarray, x: np.ndarray) -> dict[str, Any]:
        m, h, w, d = self.mass, self.fill_height, self.width, self.depth
        is_x = self._is_x
        mx_n = self._mass_n * xdd
        fx = -(m * acc[0] + float(mx_n[is_x].sum()))
        fy = -(m * acc[1] + float(mx_n[~is_x].sum()))
        fz = -m * (self.gravity + acc[2])
        # about the floor centre O
        my = -m * acc[0] * (h / 2 + w * w / (12 * h)) - float((mx_n * self._arm_n)[is_x].sum())
        mx = m * acc[1] * (h / 2 + d * d / (12 * h)) + float((mx_n * self._arm_n)[~is_x].sum())
        rx, ry, rz = (self.reference_point[0] - 0.5 * w, self.reference_point[1] - 0.5 * d, self.reference_point[2])
        # M_ref = M_O - r_ref x F
        moment = np.array([mx - (ry * fz - rz * fy), my - (rz * fx - rx * fz), -(rx * fy - ry * fx)])
        force = np.array([fx, fy, fz])
        static_f = np.array([0.0, 0.0, -m * self.gravity])
        eta_r = float((self._gain_n * x)[is_x].sum())
        return {
            "t": self.t,
            "force": force,
            "moment": moment,
            "force_static": static_f,
            "moment_static": np.array([ry * m * self.gravity, -rx * m * self.gravity, 0.0]),
            "eta_left_wall": -eta_r,
            "eta_right_wall": eta_r,
        }
