"""How long a drive's move lasts and when the last move of a scenario ends, for a given
input shaper of each axis (the shapers are an input: they are designed on the models,
:mod:`spreadsim.lagrange.shaping`, :mod:`spreadsim.machine.shaping`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from .profile import jerk_time, move_phases
from .shapers import UNSHAPED, Shaper

if TYPE_CHECKING:
    from spreadsim.scenario import Drive, Scenario

__all__ = ["move_duration", "move_end_time"]


def move_duration(d: Drive, shaper: Shaper = UNSHAPED) -> float:
    """Duration [s] of the drive's move from its start, with ``shaper``'s impulses and the jerk ramps (0: no move)."""
    t_a, t_c, _ = move_phases(d.distance, d.v_max, d.a_max)
    return 2.0 * t_a + t_c + shaper.duration + jerk_time(d.a_max, d.j_max) if d.distance != 0.0 else 0.0


def move_end_time(scenario: Scenario, shapers: Mapping[str, Shaper]) -> float:
    """Time [s] after which no drive of ``scenario`` changes its command any more (end of the
    last move), each velocity move shaped by ``shapers[axis]``."""
    ends = [0.0]
    for axis in ("x", "y"):
        d = getattr(scenario.drive, axis)
        if d.mode == "velocity":
            ends.append(d.start_time + move_duration(d, shapers[axis]))
        elif d.mode == "force":
            ends.append(d.force_table[-1][0] if d.force_table else d.force_end)
    return max(ends)
