"""Concrete content of the dispersing device: volume and mass for a fill height."""

from __future__ import annotations

from .scenario import HopperGeometry, Scenario, ScenarioError

__all__ = ["concrete_volume", "concrete_mass", "hopper_mass_at_fill"]


def _section_area(geo: HopperGeometry, height: float) -> float:
    """Area [m²] of the XZ cross-section filled up to ``height`` above the bottom."""
    if geo.shape == "rectangular":
        return geo.width * height
    # funnel: the width grows linearly from the outlet to the full width over funnel_height
    h_f = geo.funnel_height
    if height <= h_f:
        top = geo.outlet_width + (geo.width - geo.outlet_width) * height / h_f
        return 0.5 * (geo.outlet_width + top) * height
    return 0.5 * (geo.outlet_width + geo.width) * h_f + geo.width * (height - h_f)


def concrete_volume(geo: HopperGeometry, fill_height: float | None = None) -> float:
    """Volume [m³] of concrete filled to ``fill_height`` (default: the geometry's fill height)."""
    h = geo.fill_height if fill_height is None else fill_height
    if not 0.0 <= h <= geo.height:
        raise ValueError(f"fill height {h:g} m outside [0, {geo.height:g}] m")
    return _section_area(geo, h) * geo.depth


def concrete_mass(scenario: Scenario) -> float:
    """Mass [kg] of the scenario's concrete fill (density × fill volume)."""
    return scenario.concrete.density * concrete_volume(scenario.machine.hopper.geometry)


def hopper_mass_at_fill(scenario: Scenario, fraction: float) -> float:
    """Dispersing-device mass [kg] when it holds ``fraction`` of the scenario's concrete.

    ``machine.hopper.mass`` is the loaded mass; the empty mass is that minus the
    concrete of the fill volume, which must leave a positive steel mass.
    """
    if not 0.0 <= fraction <= 1.0:
        raise ValueError(f"fill fraction {fraction:g} outside [0, 1]")
    loaded = scenario.machine.hopper.mass
    concrete = concrete_mass(scenario)
    if concrete >= loaded:
        raise ScenarioError(
            "machine.hopper.mass",
            f"loaded mass {loaded:g} kg must exceed the concrete fill mass {concrete:.4g} kg (density × fill volume)",
        )
    return loaded - (1.0 - fraction) * concrete
