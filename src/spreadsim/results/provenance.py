"""Where a result comes from: the ``provenance`` block and the command line of this process.

Owns :func:`provenance` (the version of spreadsim and numpy, the scenario's name and hash,
the host and the time of a result, for every ``summary.json``) and the command line of the
``spreadsim`` process (:func:`set_command_line`, :func:`command_line`) that the NetCDF files'
``history`` names.
"""

from __future__ import annotations

import datetime as _dt
import platform
import shlex
from collections.abc import Sequence
from typing import Any

import numpy as np

from spreadsim.scenario import Scenario, scenario_hash
from spreadsim.version import __version__

__all__ = ["provenance", "set_command_line", "command_line"]


def provenance(scenario: Scenario | None = None, **extra: Any) -> dict[str, Any]:
    """Version, scenario hash, platform and time of a result."""
    info: dict[str, Any] = {
        "spreadsim_version": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "host": platform.node(),
    }
    if scenario is not None:
        info["scenario_name"] = scenario.name
        info["scenario_hash"] = scenario_hash(scenario)
    info.update(extra)
    return info


_COMMAND_LINE: list[str] | None = None


def set_command_line(argv: Sequence[str]) -> None:
    """Record the arguments of the ``spreadsim`` command of this process (for ``history``)."""
    global _COMMAND_LINE
    _COMMAND_LINE = [str(a) for a in argv]


def command_line() -> str:
    """The ``spreadsim`` command line of this process, or a note that spreadsim was called from Python."""
    if _COMMAND_LINE is None:
        return "spreadsim Python API"
    return shlex.join(["spreadsim", *_COMMAND_LINE])
