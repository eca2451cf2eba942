"""The ``summary.json`` of a result: JSON-safe values, written sorted, marked by its checks.

Owns :func:`write_summary` and :func:`read_summary`, :func:`to_jsonable` (numpy values and
non-finite floats as JSON: NaN is ``null``) and :func:`mark_result` (``status`` and
``failed_checks`` of a summary from its checks, :func:`spreadsim.verdicts.mark_summary`).
``summary.json`` always carries a ``provenance`` block (:mod:`spreadsim.results.provenance`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from spreadsim.verdicts import mark_summary

__all__ = ["to_jsonable", "write_summary", "read_summary", "mark_result"]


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


def mark_result(folder: str | Path, where: str = "") -> list[str]:
    """Mark the ``summary.json`` in ``folder`` by its checks
    (:func:`spreadsim.verdicts.mark_summary`: ``status``, ``failed_checks``) and write it back.

    Parameters
    ----------
    folder
        A result folder (a command's, before it is made final); one without a
        ``summary.json`` (a result without checks) is left as it is.
    where
        Prefixed to each failed check's words (e.g. the stage name).

    Returns
    -------
    list of str
        Each failed check in words (empty: none failed).
    """
    path = Path(folder) / "summary.json"
    if not path.is_file():
        return []
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return []
    if not isinstance(summary, dict):
        return []
    mark_summary(summary, where)
    write_summary(folder, summary)
    return list(summary.get("failed_checks") or [])
