"""Checks a stage makes of its own results, and the values its fast mode changed.

A stage that can compare a result with a reference (the paper, a closed form, a
conservation law, a finer model) puts the comparison in its summary as
``summary["checks"]``, a list of :func:`check` records; the report shows them in its
verdict table without recomputing anything. A stage whose ``--fast`` mode runs with
other values than the scenario's records them in ``summary["fast_changes"]``
(:func:`fast_changes`), which the report lists in its fast-mode banner.

A check record (a JSON object) has the keys

``quantity``
    What is compared, in words.
``value``, ``reference``, ``unit``
    Our number, the reference number [SI unit]; None when there is none.
``reference_source``
    Where the reference comes from (paper section or figure, formula, standard).
``tolerance``, ``absolute``
    The deviation counted as agreement: relative (``|value/reference - 1|``) or, with
    ``absolute``, in the unit of the value; None: no tolerance (shown for information).
``deviation``
    ``value/reference - 1`` (relative) or ``value - reference`` (absolute), or None.
``verdict``
    ``"pass"``, ``"fail"`` or ``"info"`` (no tolerance, or a number missing).
``note``
    Why the tolerance, or why a number is missing.
``explanation``
    Optional: why our number differs from the paper's (the report links it from the row).
``group``
    What the reference is: ``paper``, ``analytic``, ``conservation``, ``reduction``, ``mesh``, ``cross-check``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from functools import reduce
from typing import Any

__all__ = ["VERDICTS", "CHECK_KEYS", "check", "verdict_counts", "fast_changes", "scenario_value", "finite_number"]

#: The verdicts a check can have.
VERDICTS: tuple[str, ...] = ("pass", "fail", "info")

#: The keys of every check record (``explanation`` may be empty).
CHECK_KEYS: tuple[str, ...] = (
    "group",
    "quantity",
    "value",
    "reference",
    "unit",
    "reference_source",
    "tolerance",
    "absolute",
    "deviation",
    "verdict",
    "note",
    "explanation",
)


def finite_number(value: Any) -> float | None:
    """``value`` as a float, or None when it is not a finite number (missing, text, NaN)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def check(
    group: str,
    quantity: str,
    value: Any,
    reference: Any,
    reference_source: str,
    unit: str = "",
    tolerance: float | None = None,
    *,
    absolute: bool = False,
    note: str = "",
    explanation: str = "",
) -> dict[str, Any]:
    """One check record (see the module docstring for its keys).

    Parameters
    ----------
    group
        Kind of reference: ``paper``, ``analytic``, ``conservation``, ``reduction``, ``mesh``, ``cross-check``.
    quantity
        What is compared.
    value, reference
        Our number and the reference (None or non-finite: not available).
    reference_source
        Where the reference comes from.
    unit
        SI unit of ``value`` and ``reference`` (empty: dimensionless).
    tolerance
        Largest deviation that passes, relative or (``absolute``) in ``unit``; None: information only.
    note
        Why this tolerance, or why a number is missing.
    explanation
        Why our number differs from the paper's (paper checks).

    Returns
    -------
    dict
        The record, with ``deviation`` and ``verdict`` computed.
    """
    v, r = finite_number(value), finite_number(reference)
    deviation: float | None = None
    if v is not None and r is not None:
        if absolute:
            deviation = v - r
        elif r != 0.0:
            deviation = v / r - 1.0
    if tolerance is None or deviation is None:
        verdict = "info"
    else:
        verdict = "pass" if abs(deviation) <= tolerance else "fail"
    return {
        "group": group,
        "quantity": quantity,
        "value": v,
        "reference": r,
        "unit": unit,
        "reference_source": reference_source,
        "tolerance": tolerance,
        "absolute": bool(absolute),
        "deviation": deviation,
        "verdict": verdict,
        "note": note,
        "explanation": explanation,
    }


def verdict_counts(checks: Iterable[Mapping[str, Any]]) -> dict[str, int]:
    """How many checks have each verdict (``{"pass": n, "fail": n, "info": n}``)."""
    counts = dict.fromkeys(VERDICTS, 0)
    for c in checks:
        counts[str(c.get("verdict", "info")) if c.get("verdict") in VERDICTS else "info"] += 1
    return counts


def scenario_value(scenario: Any, key: str) -> Any:
    """The value of the dotted ``key`` of ``scenario`` (attribute access: only this key
    counts as read for the cache)."""
    return reduce(getattr, key.split("."), scenario)


def fast_changes(pairs: Mapping[str, Sequence[Any]]) -> dict[str, list[Any]]:
    """``{key: [scenario value, value used]}`` of the ``pairs`` whose values differ.

    Parameters
    ----------
    pairs
        Scenario key (dotted) -> (the scenario's value, the value the fast mode used).

    Returns
    -------
    dict
        The changed ones only, JSON-ready (for ``summary["fast_changes"]``).
    """
    out: dict[str, list[Any]] = {}
    for key, (full, used) in pairs.items():
        if full != used:
            out[key] = [full, used]
    return out
