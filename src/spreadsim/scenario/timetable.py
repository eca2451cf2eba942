"""The time tables of a scenario: rows ``[t, value, ...]``.

Owns :class:`TimeTable` (the columns of a table with their units), :data:`TIME_TABLES`
(every time table of the scenario by dotted key) and :func:`check_time_table` (one
validation for all of them: row width, finite values within their units' limits, times
>= 0 and strictly increasing).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .errors import ScenarioError
from .limits import UNIT_LIMITS

__all__ = ["TimeTable", "TIME_TABLES", "check_time_table"]


@dataclass(frozen=True)
class TimeTable:
    """The shape of a table of rows ``[t, value, ...]``: its column names with units."""

    columns: tuple[str, ...]  #: e.g. ("t [s]", "a_x [m/s^2]", "a_z [m/s^2]")

    @property
    def units(self) -> tuple[str, ...]:
        return tuple(c.rsplit("[", 1)[1].rstrip("]") for c in self.columns)


#: Every time table of the scenario and its columns (one validation for all).
TIME_TABLES: dict[str, TimeTable] = {
    "slosh.acceleration_table": TimeTable(("t [s]", "a_x [m/s^2]", "a_z [m/s^2]")),
    "slosh.acceleration_table_y": TimeTable(("t [s]", "a_y [m/s^2]")),
    "drive.x.force_table": TimeTable(("t [s]", "f [N]")),
    "drive.y.force_table": TimeTable(("t [s]", "f [N]")),
    "excitation.hopper_force_table": TimeTable(("t [s]", "F_x [N]", "F_y [N]", "F_z [N]")),
}


def check_time_table(key: str, rows: Any, spec: TimeTable) -> None:
    """A table ``[[t, ...], ...]``: rows of ``len(spec.columns)`` finite numbers within
    their units' limits, times >= 0 and strictly increasing.

    Raises
    ------
    ScenarioError
        Naming ``key`` and what is wrong.
    """
    if not rows:
        return
    width = len(spec.columns)
    shape = "[" + ", ".join(spec.columns) + "]"
    for i, row in enumerate(rows):
        if not isinstance(row, (list, tuple)) or len(row) != width:
            raise ScenarioError(
                key, f"row {i} has {len(row) if isinstance(row, (list, tuple)) else 1} values; each row must be {shape}"
            )
        for value, unit, column in zip(row, spec.units, spec.columns):
            if not math.isfinite(value):
                raise ScenarioError(key, f"row {i}: {column} is not finite")
            if abs(value) > UNIT_LIMITS.get(unit, 1e12):
                raise ScenarioError(
                    key,
                    f"row {i}: {column} = {value:g} is beyond any machine of this kind (<= {UNIT_LIMITS.get(unit, 1e12):g})",
                )
    times = [row[0] for row in rows]
    if times[0] < 0.0:
        raise ScenarioError(key, "times must be >= 0 s")
    for i, (t0, t1) in enumerate(zip(times, times[1:])):
        if t1 <= t0:
            raise ScenarioError(key, f"times must increase strictly (row {i + 1}: {t1:g} s after {t0:g} s)")
