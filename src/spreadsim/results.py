"""Result writing shared by every stage: atomic output folders, summary.json, provenance.

A stage writes everything into a temporary sibling folder, which is renamed onto the
requested output folder only when complete, so an interrupted run never leaves a folder
that looks finished. ``summary.json`` always carries a ``provenance`` block.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import math
import os
import platform
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from .scenario import Scenario, scenario_hash

__all__ = ["atomic_output_dir", "provenance", "write_summary", "read_summary", "to_jsonable"]

COMPLETE_MARKER = ".complete"


@contextlib.contextmanager
def atomic_output_dir(path: str | Path) -> Iterator[Path]:
    """Yield a fresh temporary folder that replaces ``path`` once the block succeeds.

    On an exception (or a kill) the temporary folder is removed/left hidden and
    ``path`` is untouched. A ``.complete`` marker is written last, so readers can tell a
    finished result folder from anything else.
    """
    target = Path(path).resolve()
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.partial-", dir=target.parent))
    try:
        yield tmp
        (tmp / COMPLETE_MARKER).write_text(_dt.datetime.now(_dt.timezone.utc).isoformat() + "\n")
        if target.exists():
            trash = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=target.parent))
            os.replace(target, trash / "old")
            os.replace(tmp, target)
            shutil.rmtree(trash, ignore_errors=True)
        else:
            os.replace(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def is_complete(path: str | Path) -> bool:
    """True when ``path`` is a result folder whose writing finished."""
    return (Path(path) / COMPLETE_MARKER).is_file()


def provenance(scenario: Scenario | None = None, **extra: Any) -> dict[str, Any]:
    """Version, scenario hash, platform and time of a result."""
    info: dict[str, Any] = {
        "spreadsim_version": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "created_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "host": platform.node(),
    }
    if scenario is not None:
        info["scenario_name"] = scenario.name
        info["scenario_hash"] = scenario_hash(scenario)
    info.update(extra)
    return info


def to_jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays and non-finite floats into JSON-safe values (NaN -> None)."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, np.generic):
        return to_jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value


def write_summary(folder: str | Path, summary: dict[str, Any]) -> Path:
    """Write ``summary.json`` (sorted keys, JSON-safe) into ``folder``."""
    path = Path(folder) / "summary.json"
    path.write_text(json.dumps(to_jsonable(summary), indent=2, sort_keys=True) + "\n", encoding="utf-8")
    return path


def read_summary(folder: str | Path) -> dict[str, Any]:
    """Read a folder's ``summary.json``."""
    return json.loads((Path(folder) / "summary.json").read_text(encoding="utf-8"))
