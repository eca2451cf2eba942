"""The equivalent slosh model calibrated on a CFD run: the regime and the load judgement.

Owns :func:`calibrate`: which of three regimes a CFD run is in (below), the fit of that
regime's modes (:mod:`spreadsim.slosh.modefit`) and the judgement of the calibrated model
by its wall loads (:func:`load_errors`). The fit takes the part of the record where the
loading is constant (after the initial-velocity start or the last change of the hopper
acceleration) and fits the antisymmetric surface elevation at the observation sections and
the wall force ``F_x(t)`` of a :class:`~spreadsim.slosh.result.SloshResult` together, the
antisymmetric modes n = 1, 3 (, 5, ...) started from potential theory
(:func:`spreadsim.slosh.equivalent.slosh_modes`). The model it returns is the record of
:mod:`spreadsim.slosh.slosh_model`; the public names of both modules are re-exported here.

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
* ``"oscillating"``: damped cosines with shared frequencies and damping ratios
  (:func:`fit_damped_modes`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .damping import mode1_response_amplitude, yield_check
from .modefit import (
    FIT_DAMPING_RANGE,
    MIN_PERIODS,
    ModeEstimate,
    MultiModeFit,
    fit_damped_modes,
    fit_overdamped_mode,
    slow_decay_rate,
    zero_crossings,
)
from .slosh_model import MODEL_FORMAT, CalibratedMode, CalibratedSloshModel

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


#: Start window after the start of a free oscillation (impulse, nonlinear transient) [s].
START_WINDOW = 0.1
#: Largest F_x relative RMS error of an acceptable calibrated model.
MAX_FX_RMS_REL = 0.10
#: Below this fraction of undamped potential theory's antisymmetric elevation the CFD's
#: concrete counts as moving with the hopper [-].
RIGID_AMPLITUDE = 0.02
#: A non-oscillating record that relaxes by less than this fraction over the fit window
#: (``1 - exp(-r_1 T)``, ``r_1`` the slow rate of the overdamped fit) moves with the hopper [-].
RIGID_RELAXATION = 0.05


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
