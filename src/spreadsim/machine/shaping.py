"""The input shaper of each drive of a scenario: designed on the linear rigid5 model
(:mod:`spreadsim.lagrange.shaping`) with the concrete's first slosh mode from the slosh
model (:func:`slosh_design_mode`), the one design every model of the scenario is driven with
(the analytic models, the multibody model, the CFD's loading)."""

from __future__ import annotations

import math

from spreadsim.lagrange import shaping
from spreadsim.motion.shapers import Shaper
from spreadsim.scenario import Scenario

__all__ = ["slosh_design_mode", "design_modes", "drive_shaper", "drive_shapers"]


def slosh_design_mode(scenario: Scenario, axis: str) -> tuple[float, float]:
    """Frequency [Hz] and damping ratio of the concrete's first slosh mode along ``axis``
    that a shaper of ``shaper_modes = [..., "slosh"]`` cancels: potential theory of the
    scenario's hopper (:meth:`~spreadsim.slosh.equivalent.EquivalentSloshModel.from_scenario`,
    one mode), damping ``slosh.rom_damping_ratio``."""
    from spreadsim.slosh.equivalent import EquivalentSloshModel

    model = EquivalentSloshModel.from_scenario(scenario, n_modes=1, axes=axis)
    f = model.modes[0].omega(scenario.environment.gravity, model.fill_height) / (2.0 * math.pi)
    return f, scenario.slosh.rom_damping_ratio


def design_modes(scenario: Scenario, axis: str) -> list[tuple[str, float, float]]:
    """``(mode, frequency [Hz], damping ratio)`` of each mode the shaper of ``drive.<axis>``
    cancels (:func:`spreadsim.lagrange.shaping.design_modes` with :func:`slosh_design_mode`)."""
    return shaping.design_modes(scenario, axis, slosh_design_mode)


def drive_shaper(scenario: Scenario, axis: str) -> Shaper:
    """The input shaper of ``drive.<axis>`` (:func:`spreadsim.lagrange.shaping.drive_shaper`
    with :func:`slosh_design_mode`)."""
    return shaping.drive_shaper(scenario, axis, slosh_design_mode)


def drive_shapers(scenario: Scenario) -> dict[str, Shaper]:
    """The input shaper of each drive axis (:func:`drive_shaper`), as the models take them."""
    return {axis: drive_shaper(scenario, axis) for axis in ("x", "y")}
