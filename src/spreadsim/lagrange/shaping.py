"""The input shaper of a scenario's drive, designed from the models at the operating point.

The sway mode comes from the rigid5 model linearized here; the concrete's slosh mode is an
input of the design (``slosh_mode``: its frequency and damping ratio for a scenario and an
axis), chosen where the models meet (:func:`spreadsim.machine.shaping.slosh_design_mode`;
:func:`spreadsim.machine.shaping.drive_shaper` designs a scenario's shaper with it).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

import numpy as np

from spreadsim.motion.shapers import UNSHAPED, Shaper, convolve, ei, optimal, residual_ratio, shaper
from spreadsim.scenario import Scenario, ScenarioError

__all__ = [
    "drive_shaper",
    "drive_shapers",
    "design_modes",
    "fill_bands",
    "NO_SHAPING_RESIDUAL",
    "no_shaping_reason",
    "SloshMode",
]

#: ``slosh_mode(scenario, axis) -> (frequency [Hz], damping ratio)``: the concrete's first
#: slosh mode along ``axis``, the design mode of ``shaper_modes = [..., "slosh"]``
SloshMode = Callable[[Any, str], tuple[float, float]]

_log = logging.getLogger(__name__)

#: A shaper that leaves this share of the unshaped move's residual vibration of the mode
#: it should cancel does no shaping: the move is the plain trapezoid in effect.
NO_SHAPING_RESIDUAL = 0.9

_WARNED: set[tuple[str, float]] = set()  # (axis, shaper_frequency) already warned of in this process


def design_modes(scenario: Scenario, axis: str, slosh_mode: SloshMode | None = None) -> list[tuple[str, float, float]]:
    """``(mode, frequency [Hz], damping ratio)`` of each mode in ``drive.<axis>.shaper_modes``.

    The sway: the hopper's pendulum mode along the axis of the rigid5 model linearized
    at the move's start with the servo's position loop as a spring-damper (the loop that
    moves the trolley during the move; the mode is near the held pendulum
    ``sqrt(g / l)``, shifted by the loop's finite stiffness and the hopper/trolley mass
    ratio, so it follows the fill). The slosh mode: ``slosh_mode(scenario, axis)``, the
    concrete's first mode along the axis (:func:`spreadsim.machine.shaping.slosh_design_mode`:
    potential theory of the hopper, damping ``slosh.rom_damping_ratio``); without it a slosh
    mode is refused. ``shaper_frequency`` / ``shaper_damping``, when set, replace the first
    mode's values.

    Raises
    ------
    ScenarioError
        On ``drive.<axis>.shaper_modes`` when it names the slosh mode and no ``slosh_mode`` is given.
    """
    d = getattr(scenario.drive, axis)
    out: list[tuple[str, float, float]] = []
    for k, mode in enumerate(d.shaper_modes):
        if mode == "sway":
            from spreadsim.linear.modes import damped_modes
            from spreadsim.scenario import with_values

            from .linearize import linearize

            x = scenario.initial.x if axis == "x" else None
            plain = with_values(
                scenario, {"drive.x.shaper": "none", "drive.y.shaper": "none"}
            )  # the linear model needs no move
            modes = damped_modes(linearize("rigid5", plain, trolley_position=x, drive_condition="servo"))
            label = f"sway {axis.upper()}"
            found = [i for i in modes.oscillatory if modes.labels[i] == label]
            if not found:
                raise ValueError(f"no {label!r} mode in the linear model to design the shaper on")
            f, zeta = float(modes.frequencies_hz[found[0]]), float(modes.damping_ratios[found[0]])
        else:
            if slosh_mode is None:
                raise ScenarioError(
                    f"drive.{axis}.shaper_modes",
                    "the slosh mode's frequency and damping are an input of the shaper's design, chosen with the "
                    "slosh model: design the shaper with spreadsim.machine.shaping.drive_shaper",
                )
            f, zeta = slosh_mode(scenario, axis)
        if k == 0:
            f = d.shaper_frequency or f
            zeta = d.shaper_damping if d.shaper_damping is not None else zeta
        out.append((mode, f, zeta))
    return out


def fill_bands(scenario: Scenario, axis: str, slosh_mode: SloshMode | None = None) -> list[tuple[float, float]]:
    """Per mode of ``shaper_modes``, the range of its frequency [Hz] over the fills of
    ``vibration.fill_levels`` (the hopper mass of each fill for the sway, the concrete
    depth for the slosh mode, ``slosh_mode`` as in :func:`design_modes`; an empty hopper is
    taken as 5 % of the fill)."""
    from spreadsim.hopper import hopper_mass_at_fill
    from spreadsim.scenario import with_values

    geo = scenario.machine.hopper.geometry
    fills = scenario.vibration.fill_levels or [1.0]
    per_fill = []
    for fill in fills:
        other = with_values(
            scenario,
            {
                "machine.hopper.mass": hopper_mass_at_fill(scenario, fill),
                "machine.hopper.geometry.fill_height": max(fill, 0.05) * geo.fill_height,
                f"drive.{axis}.shaper_frequency": 0.0,
            },
        )
        per_fill.append([f for _m, f, _z in design_modes(other, axis, slosh_mode)])
    freqs = np.array(per_fill)
    return [(float(freqs[:, k].min()), float(freqs[:, k].max())) for k in range(freqs.shape[1])]


def drive_shaper(scenario: Scenario, axis: str, slosh_mode: SloshMode | None = None) -> Shaper:
    """The shaper of ``drive.<axis>``: unshaped unless ``shaper`` is set and the drive
    makes a move; else one shaper per mode of :func:`design_modes` (``slosh_mode``: the
    slosh mode's, there), convolved; the ``optimal`` one keeps ``shaper_tolerance`` over
    each mode's :func:`fill_bands`."""
    d = getattr(scenario.drive, axis)
    if d.shaper == "none" or d.mode != "velocity" or d.distance == 0.0:
        return UNSHAPED
    modes = design_modes(scenario, axis, slosh_mode)
    bands = fill_bands(scenario, axis, slosh_mode) if d.shaper == "optimal" else [None] * len(modes)
    result = None
    for (_mode, f, zeta), band in zip(modes, bands):
        if d.shaper == "optimal":
            lo, hi = band
            s = optimal(f, zeta, (min(lo, f), max(hi, f)), d.shaper_tolerance)
        elif d.shaper == "ei":
            s = ei(f, zeta, d.shaper_tolerance)
        else:
            s = shaper(d.shaper, f, zeta)
        result = s if result is None else convolve(result, s)
    assert result is not None
    out = Shaper(
        d.shaper if len(d.shaper_modes) == 1 else f"{d.shaper} ({'+'.join(d.shaper_modes)})",
        result.times,
        result.amplitudes,
    )
    if d.shaper_frequency and (axis, d.shaper_frequency) not in _WARNED:
        reason = no_shaping_reason(scenario, axis, out, slosh_mode)
        if reason:
            _WARNED.add((axis, d.shaper_frequency))
            _log.warning(reason)
    return out


def no_shaping_reason(scenario: Scenario, axis: str, shaped: Shaper, slosh_mode: SloshMode | None = None) -> str:
    """Why the shaper ``shaped`` of ``drive.<axis>``, designed at its ``shaper_frequency``,
    does no shaping ("" when it does): it leaves at least :data:`NO_SHAPING_RESIDUAL` of
    the unshaped move's residual vibration of the mode it should cancel, the first of
    ``shaper_modes`` at the frequency the linear model gives it (a 1 MHz shaper lasts half
    a microsecond and leaves all of the 0.45 Hz sway: every shaper is then the trapezoid;
    ``slosh_mode`` as in :func:`design_modes`)."""
    from spreadsim.scenario import with_values

    d = getattr(scenario.drive, axis)
    mode, f, zeta = design_modes(with_values(scenario, {f"drive.{axis}.shaper_frequency": 0.0}), axis, slosh_mode)[0]
    left = float(residual_ratio(shaped, f, zeta))
    if left < NO_SHAPING_RESIDUAL:
        return ""
    return (
        f"drive.{axis}.shaper_frequency = {d.shaper_frequency:g} Hz does no shaping: the {mode} mode the "
        f"{d.shaper} shaper should cancel is at {f:.3g} Hz, where a shaper designed at {d.shaper_frequency:g} Hz "
        f"(lasting {shaped.duration:.3g} s) leaves {100 * left:.0f} % of the unshaped move's residual vibration, "
        f"so the move is the plain trapezoid in effect; drive.{axis}.shaper_frequency = 0 designs it on the model"
    )


def drive_shapers(scenario: Scenario, slosh_mode: SloshMode | None = None) -> dict[str, Shaper]:
    """The input shaper of each drive axis (:func:`drive_shaper`)."""
    return {axis: drive_shaper(scenario, axis, slosh_mode) for axis in ("x", "y")}
