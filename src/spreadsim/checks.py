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

A result with a check whose verdict is ``fail`` is a failed result: :func:`mark_summary`
marks its summary (``status = "failed"``, ``failed_checks``: each failed check in words),
and :func:`judge_failed` makes the command that wrote it fail (exit code 1, one line naming
the checks) unless the user accepts it (``--keep-failed``). The result stays in its folder
either way, to be inspected.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from functools import reduce
from typing import Any

from .errors import ChecksFailed

__all__ = [
    "VERDICTS",
    "CHECK_KEYS",
    "check",
    "verdict_counts",
    "fast_changes",
    "scenario_value",
    "finite_number",
    "failed_checks",
    "describe_check",
    "mark_summary",
    "judge_failed",
]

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


def failed_checks(checks: Iterable[Any] | None) -> list[dict[str, Any]]:
    """The check records among ``checks`` whose verdict is ``fail`` (other entries ignored)."""
    return [dict(c) for c in checks or () if isinstance(c, Mapping) and c.get("verdict") == "fail"]


def _number_text(value: Any, unit: str) -> str:
    v = finite_number(value)
    if v is None:
        return "none"
    return f"{v:.4g} {unit}".rstrip() if unit else f"{v:.4g}"


def describe_check(c: Mapping[str, Any]) -> str:
    """One check in words, on one line: quantity, value, reference (with its source),
    deviation and tolerance, e.g. ``beam first torsion: 3D FE against the formula = 12.47 Hz,
    reference 12.28 Hz (Vlasov torsion), deviation +1.5 % (tolerance 5 %)``."""
    unit = str(c.get("unit") or "")
    absolute = bool(c.get("absolute"))
    deviation, tolerance = finite_number(c.get("deviation")), finite_number(c.get("tolerance"))
    source = " ".join(str(c.get("reference_source") or "").split())
    text = (
        f"{' '.join(str(c.get('quantity') or 'check').split())} = {_number_text(c.get('value'), unit)}, "
        f"reference {_number_text(c.get('reference'), unit)}" + (f" ({source})" if source else "")
    )
    if deviation is not None:
        text += f", deviation {_number_text(deviation, unit)}" if absolute else f", deviation {100 * deviation:+.3g} %"
    if tolerance is not None:
        text += f" (tolerance {_number_text(tolerance, unit)})" if absolute else f" (tolerance {100 * tolerance:.3g} %)"
    return text


def mark_summary(summary: dict[str, Any], where: str = "") -> list[dict[str, Any]]:
    """Mark a result's summary by its checks, in place: ``status`` ``"failed"`` with
    ``failed_checks`` (each failed check in words, :func:`describe_check`) when a check of
    ``summary["checks"]`` failed, else ``"complete"``.

    Parameters
    ----------
    summary
        The summary of one result (a stage's or a command's).
    where
        Prefixed to each failed check's words (e.g. the stage name); empty: nothing.

    Returns
    -------
    list of dict
        The failed check records (empty: the result passed its checks).
    """
    failed = failed_checks(summary.get("checks"))
    if failed:
        summary["status"] = "failed"
        summary["failed_checks"] = [(f"{where}: " if where else "") + describe_check(c) for c in failed]
    else:
        summary["status"] = "complete"
        summary.pop("failed_checks", None)
    return failed


def judge_failed(reasons: Sequence[str], *, keep_failed: bool, where: str) -> str | None:
    """What a command does with a result that failed its own checks.

    Parameters
    ----------
    reasons
        Each failed check in words (``summary["failed_checks"]``); empty: nothing failed.
    keep_failed
        The user accepts a failed result (``--keep-failed``).
    where
        The folder holding the result.

    Returns
    -------
    str or None
        None when nothing failed; with ``keep_failed`` the warning line to show.

    Raises
    ------
    ChecksFailed
        When a check failed and ``keep_failed`` is not given: one line naming the checks.
    """
    if not reasons:
        return None
    n = len(reasons)
    what = f"{n} check{'s' if n > 1 else ''} failed: " + "; ".join(reasons)
    if keep_failed:
        return f"{what} (accepted with --keep-failed; the result in {where} is marked failed)"
    raise ChecksFailed(
        f"{what}. The result is kept in {where}, marked failed, for inspection; --keep-failed accepts it",
        list(reasons),
    )
