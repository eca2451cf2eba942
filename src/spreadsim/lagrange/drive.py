"""The servo drives of the Lagrange models: the mass each axis moves and the gains of its
position loop.

The trolley's X drive moves the trolley and the hopper; the cart's Y drive moves them and
the cart (the beams' own mass is part of the cart in these models). The servo's loop is a
critically damped second-order loop of the drive's bandwidth on that mass (the servo law
itself is :func:`spreadsim.motion.profile.servo_force`).
"""

from __future__ import annotations

from spreadsim.motion.profile import loop_gains
from spreadsim.scenario import Scenario

__all__ = ["feed_masses", "loop_gains"]

# the loop law is the servo's (motion.profile), shared with the multibody drives


def feed_masses(scenario: Scenario) -> dict[str, float]:
    """Mass [kg] each drive axis moves and feeds forward: ``{"x": ..., "y": ...}``."""
    mach = scenario.machine
    moving = mach.trolley.mass + mach.hopper.mass
    return {"x": moving, "y": moving + mach.cart.mass}
