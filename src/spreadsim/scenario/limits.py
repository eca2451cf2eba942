"""The magnitudes a scenario value may have, by its unit.

Owns :data:`UNIT_LIMITS` and :data:`UNIT_FLOORS` (the largest and the smallest positive
magnitude that make sense on a gantry machine, by unit: beyond them a value is a typo or an
overflow probe) and :data:`RANGES` (single quantities where the unit alone says too little),
read by the physics checks (:mod:`spreadsim.scenario.physics`) and the time tables
(:mod:`spreadsim.scenario.timetable`).
"""

from __future__ import annotations

__all__ = ["UNIT_LIMITS", "UNIT_FLOORS", "RANGES"]

#: Largest magnitude that makes sense on a gantry machine, by unit (a value beyond it is
#: a typo or an overflow probe, and would overflow or stall a solver); checked for every
#: number of the scenario whose description names the unit.
UNIT_LIMITS: dict[str, float] = {
    "m": 1e4,
    "s": 1e10,
    "kg": 1e10,
    "kg m^2": 1e8,
    "N": 1e9,
    "N s/m": 1e12,
    "N/m": 1e18,
    "Pa": 1e15,
    "Pa s": 1e7,
    "kg/m^3": 3e4,
    "m/s": 1e3,
    "m/s^2": 1e3,
    "m/s^3": 1e4,
    "rad/s": 1e3,
    "m^2/s": 1e3,
    "Hz": 1e6,
    "N^2/Hz": 1e20,
    "m^2/Hz": 1.0,
    "-": 1e9,
    "state units": 1e3,
}

#: Smallest positive value that makes sense, by unit, for quantities that must be > 0
#: (1e-300 kg of trolley or m/s^2 of gravity is no machine).
UNIT_FLOORS: dict[str, float] = {
    "kg": 1e-3,
    "kg m^2": 1e-6,
    "kg/m^3": 1e-6,
    "Pa": 1.0,
    "N/m": 1e-3,
    "m": 1e-6,
    "Pa s": 1e-6,
    "m^2/s": 1e-12,
}

#: Ranges of single quantities where the unit alone says too little [min, max].
RANGES: dict[str, tuple[float, float]] = {
    "environment.gravity": (
        0.5,
        30.0,
    ),  # from the Moon (1.6) to well beyond Jupiter's 24.8; a spreader is on Earth (9.81)
}


def _unit(description: str | None) -> str | None:
    if not description or not description.endswith("]"):
        return None
    unit = description.rsplit("[", 1)[1].rstrip("]")
    return unit.split(":")[0].strip() if unit.split(":")[0].strip() in UNIT_LIMITS else None
