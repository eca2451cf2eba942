"""The servo drives of the Lagrange models: the mass each axis moves and the gains of its
position loop.

The trolley's X drive moves the trolley and the hopper; the cart's Y drive moves them and
the cart (the beams' own mass is part of the cart in these models). The servo's loop is a
critically damped second-order loop of the drive's bandwidth on that mass (the servo law
itself is :func:`spreadsim.motion.profile.servo_force`).
"""

from __future__ import annotations

import math

from spreadsim.scenario import Scenario

__all__ = ["feed_masses", "loop_gains"]


def feed_masses(scenario: Scenario) -> dict[str, float]:
    """Mass [kg] each drive axis moves and feeds forward: ``{"x": ..., "y": ...}``."""
    mach = scenario.machine
    moving = mach.trolley.mass + mach.hopper.mass
    return {"x": moving, "y": moving + mach.cart.mass}


def loop_gains(feed_mass: float, bandwidth: float) -> tuple[float, float]:
    """Stiffness [N/m] and damping [N s/m] of the position loop of ``bandwidth`` [Hz] on
    ``feed_mass`` [kg]: ``m w²`` and ``2 m w`` with ``w = 2 pi bandwidth`` (critical damping)."""
    omega = 2.0 * math.pi * bandwidth
    return feed_mass * omega**2, 2.0 * feed_mass * omega
