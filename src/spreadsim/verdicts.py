"""Checks a stage makes of its own results, and the values its fast mode changed.

A stage that can compare a result with a reference (the paper, a closed form, a
conservation law, a finer model) puts the comparison in its summary as
``summary["checks"]``, a list of :func:`check` records (:class:`~spreadsim.records.Check`,
written as the JSON object of :meth:`~spreadsim.records.Check.to_json`); the report shows
them in its verdict table without recomputing anything. A stage whose ``--fast`` mode runs with
other values than the scenario's records them in ``summary["fast_changes"]``
(:func:`fast_changes`), which the report lists in its fast-mode banner.

A check record (:class:`~spreadsim.records.Check`; in ``summary.json`` a JSON object) has the fields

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
    What the reference is: ``paper``, ``analytic``, ``conservation``, ``reduction``, ``mesh``, ``cross-check``,
    ``sanity`` (a bound no valid result crosses: bounded response, drive limits, deflection).

The generic parts of the checks every dynamic run passes are here too (the model-specific
energy terms live with the models, :mod:`spreadsim.lagrange.energy` and
:mod:`spreadsim.multibody.energy`): :class:`EnergyBalance` (stored energies, work supplied,
energy dissipated, each over time) and :func:`energy_balance_check`; :func:`cumulative_work`
(trapezoid rule with one-sided values at jumps); the bounded-response checks
:func:`bounded_response_checks` (built of :func:`envelope_amplitudes`, :func:`upper_bound_check`
and :func:`saturation_share`).
A bound check's value is a non-negative number (an angle, a share, a deflection, an
envelope ratio) compared with 0 and an absolute tolerance equal to the bound, so that the
symmetric verdict ``|value - 0| <= bound`` is the one-sided ``value <= bound``.

A result with a check whose verdict is ``fail`` is a failed result: :func:`mark_summary`
marks its summary (``status = "failed"``, ``failed_checks``: each failed check in words),
and :func:`judge_failed` makes the command that wrote it fail (exit code 1, one line naming
the checks) unless the user accepts it (``--keep-failed``). The result stays in its folder
either way, to be inspected.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import ChecksFailed
from .records import CHECK_FIELDS, Check

__all__ = [
    "VERDICTS",
    "CHECK_KEYS",
    "Check",
    "check",
    "verdict_counts",
    "fast_changes",
    "finite_number",
    "failed_checks",
    "describe_check",
    "mark_summary",
    "judge_failed",
    "cumulative_work",
    "EnergyBalance",
    "energy_balance_check",
    "envelope_amplitudes",
    "upper_bound_check",
    "saturation_share",
    "SWAY_LIMIT_RAD",
    "GROWTH_RATIO_LIMIT",
    "GROWTH_FLOOR_FRACTION",
    "DEFLECTION_GROWTH_FLOOR_FRACTION",
    "growth_floors",
    "SATURATION_SHARE_LIMIT",
    "DEFLECTION_SPAN_FRACTION",
    "bounded_response_checks",
]

#: The verdicts a check can have.
VERDICTS: tuple[str, ...] = ("pass", "fail", "info")

#: The keys of every check record (``explanation`` may be empty).
CHECK_KEYS: tuple[str, ...] = CHECK_FIELDS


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
) -> Check:
    """One check record (see the module docstring for its fields).

    Parameters
    ----------
    group
        Kind of reference: ``paper``, ``analytic``, ``conservation``, ``reduction``, ``mesh``, ``cross-check``,
        ``sanity``.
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
    Check
        The record, with ``deviation`` and ``verdict`` computed (``.to_json()``: the
        record of ``summary.json``).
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
    return Check(
        group=group,
        quantity=quantity,
        value=v,
        reference=r,
        unit=unit,
        reference_source=reference_source,
        tolerance=tolerance,
        absolute=bool(absolute),
        deviation=deviation,
        verdict=verdict,
        note=note,
        explanation=explanation,
    )


def verdict_counts(checks: Iterable[Check | Mapping[str, Any]]) -> dict[str, int]:
    """How many checks have each verdict (``{"pass": n, "fail": n, "info": n}``; records or their JSON)."""
    counts = dict.fromkeys(VERDICTS, 0)
    for c in checks:
        verdict = c.verdict if isinstance(c, Check) else c.get("verdict")
        counts[str(verdict) if verdict in VERDICTS else "info"] += 1
    return counts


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
    """The check records among ``checks`` (records or their JSON) whose verdict is ``fail``,
    as JSON records (other entries ignored)."""
    out = []
    for c in checks or ():
        if isinstance(c, Check):
            if c.failed:
                out.append(c.to_json())
        elif isinstance(c, Mapping) and c.get("verdict") == "fail":
            out.append(dict(c))
    return out


def _number_text(value: Any, unit: str) -> str:
    v = finite_number(value)
    if v is None:
        return "none"
    return f"{v:.4g} {unit}".rstrip() if unit else f"{v:.4g}"


def describe_check(c: Check | Mapping[str, Any]) -> str:
    """One check (a record or its JSON) in words, on one line: quantity, value, reference
    (with its source), deviation and tolerance, e.g. ``beam first torsion: 3D FE against the
    formula = 12.47 Hz, reference 12.28 Hz (Vlasov torsion), deviation +1.5 % (tolerance 5 %)``."""
    if isinstance(c, Check):
        c = c.to_json()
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
    ``summary["checks"]`` failed, else ``"complete"``. Check records
    (:class:`~spreadsim.records.Check`) among ``summary["checks"]`` are replaced by their
    JSON records, as ``summary.json`` holds them.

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
    checks = summary.get("checks")
    if isinstance(checks, (list, tuple)) and any(isinstance(c, Check) for c in checks):
        summary["checks"] = [c.to_json() if isinstance(c, Check) else c for c in checks]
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


# --------------------------------------------------------------------------- checks of a dynamic run


def cumulative_work(t: np.ndarray, power: np.ndarray, power_before: np.ndarray | None = None) -> np.ndarray:
    """Work [J] done from ``t[0]`` to every ``t[k]`` by a power history [W]: the trapezoid rule.

    Parameters
    ----------
    t
        Sample times [s], increasing.
    power
        Power at each sample [W]; at a jump of the power (a step of a drive's command),
        its value just after ``t[k]``.
    power_before
        The power just before each sample (None: the power is continuous, ``power``).
        Each interval ``[t[k], t[k+1]]`` is integrated from ``power[k]`` to
        ``power_before[k+1]``, so a jump on a sample costs nothing.

    Returns
    -------
    numpy.ndarray
        The cumulative work, 0 at ``t[0]``.
    """
    t = np.asarray(t, dtype=float)
    after = np.asarray(power, dtype=float)
    before = after if power_before is None else np.asarray(power_before, dtype=float)
    out = np.zeros_like(t)
    if t.size > 1:
        out[1:] = np.cumsum(0.5 * np.diff(t) * (after[:-1] + before[1:]))
    return out


@dataclass(frozen=True)
class EnergyBalance:
    """The energy account of one run over time: what is stored, supplied and dissipated.

    ``change of stored energy = work supplied - energy dissipated`` at every time; the
    :meth:`residual` is what is left of it.

    Attributes
    ----------
    t : sample times [s]
    stored : energy stored in the system at each time, by part [J] (kinetic, gravity, springs);
        only changes count, so each may carry any constant
    supplied : work done on the system since ``t[0]`` by each source [J] (drives, external loads)
    dissipated : energy dissipated since ``t[0]`` by each damper [J] (positive for a passive damper)
    floor : smallest scale [J] of the relative residual (a run in which nothing moves)
    """

    t: np.ndarray
    stored: Mapping[str, np.ndarray]
    supplied: Mapping[str, np.ndarray] = field(default_factory=dict)
    dissipated: Mapping[str, np.ndarray] = field(default_factory=dict)
    floor: float = 1e-12

    def residual(self) -> np.ndarray:
        """``sum(stored - stored[0]) - sum(supplied) + sum(dissipated)`` at each time [J]."""
        r = np.zeros_like(np.asarray(self.t, dtype=float))
        for e in self.stored.values():
            r = r + (np.asarray(e) - e[0])
        for w in self.supplied.values():
            r = r - np.asarray(w)
        for w in self.dissipated.values():
            r = r + np.asarray(w)
        return r

    def scale(self) -> float:
        """The largest term [J]: the largest change of any stored part, work or dissipation over the run."""
        terms = [np.asarray(e) - e[0] for e in self.stored.values()]
        terms += [np.asarray(w) for w in (*self.supplied.values(), *self.dissipated.values())]
        peaks = [float(np.max(np.abs(a))) for a in terms if np.size(a)]
        return max([self.floor, *peaks])

    def relative_residual(self) -> float:
        """Largest ``|residual|`` over the run divided by :meth:`scale` (NaN/inf if a term is not finite)."""
        r = self.residual()
        return float(np.max(np.abs(r)) / self.scale()) if r.size else 0.0

    def summary(self) -> dict[str, Any]:
        """The account for ``summary.json``: each term at the end of the run [J], the scale,
        the largest residual and when it occurred."""
        r = self.residual()
        i = int(np.argmax(np.abs(r))) if r.size else 0
        return {
            "stored_change_J": {k: float(v[-1] - v[0]) for k, v in self.stored.items()},
            "supplied_J": {k: float(v[-1]) for k, v in self.supplied.items()},
            "dissipated_J": {k: float(v[-1]) for k, v in self.dissipated.items()},
            "scale_J": self.scale(),
            "max_residual_J": float(abs(r[i])) if r.size else 0.0,
            "max_residual_time_s": float(self.t[i]) if r.size else 0.0,
            "relative_residual": self.relative_residual(),
            "samples": int(np.size(self.t)),
        }


def energy_balance_check(
    label: str, balance: EnergyBalance, tolerance: float, reference_source: str, note: str
) -> Check:
    """The check record of an :class:`EnergyBalance`: its :meth:`~EnergyBalance.relative_residual`
    against 0 within ``tolerance`` (group ``conservation``).

    A run without supplied work or dissipation is checked as plain conservation of its
    energy, any other as the balance ``change of energy = work - dissipation``.

    Parameters
    ----------
    label
        The run (e.g. the model name), first words of the quantity.
    balance
        The run's energy account.
    tolerance
        Largest relative residual that passes.
    reference_source
        The law compared with.
    note
        Why the tolerance (the residual of valid runs, what limits it).
    """
    conservative = not balance.supplied and not balance.dissipated
    what = (
        "energy conservation: largest |E(t) - E(0)| over the run relative to the largest change of an energy part"
        if conservative
        else "energy balance: largest |change of stored energy - work of drives and loads + dissipated energy| over "
        "the run relative to the largest of these terms"
    )
    value = balance.relative_residual()
    return _bound_record("conservation", f"{label}: {what}", value, tolerance, reference_source, "", note)


def envelope_amplitudes(t: np.ndarray, y: np.ndarray, start: float, window: float) -> tuple[float, float] | None:
    """Half the peak-to-peak of ``y`` in the first and the last ``window`` [s] from ``start`` on.

    Returns
    -------
    tuple or None
        ``(right after start, at the end)``, or None when the run ends less than two
        windows after ``start`` (no two separate windows to compare).
    """
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if t.size == 0 or t[-1] - start < 2.0 * window:
        return None
    first = (t >= start) & (t <= start + window)
    last = t >= t[-1] - window
    if first.sum() < 2 or last.sum() < 2:
        return None
    return 0.5 * float(np.ptp(y[first])), 0.5 * float(np.ptp(y[last]))


def upper_bound_check(
    quantity: str, value: Any, bound: float, reference_source: str, unit: str = "", note: str = ""
) -> Check:
    """A non-negative ``value`` that must not exceed ``bound`` (group ``sanity``).

    Recorded as a check against 0 with the absolute tolerance ``bound``; a value that is
    not a finite number (a run that diverged) fails; None (not available) is ``info``.
    """
    return _bound_record("sanity", quantity, value, bound, reference_source, unit, note)


def _bound_record(
    group: str, quantity: str, value: Any, bound: float, reference_source: str, unit: str, note: str
) -> Check:
    """:func:`check` of a non-negative ``value`` against 0 within ``bound``; a value given but
    not finite (NaN, inf) fails with its value left out (JSON has no such numbers)."""
    record = check(group, quantity, value, 0.0, reference_source, unit, bound, absolute=True, note=note)
    if value is not None and finite_number(value) is None:
        note = (note + "; " if note else "") + f"the value is not a finite number ({value!r})"
        record = dataclasses.replace(record, verdict="fail", note=note)
    return record


def saturation_share(
    t: np.ndarray, command: np.ndarray, limit: float, start: float, end: float, rel: float = 1e-9
) -> float | None:
    """Share of the samples in ``[start, end]`` at which ``|command|`` is at its ``limit``.

    Parameters
    ----------
    t, command
        Sample times [s] and the drive's force or torque.
    limit
        The saturation limit (same unit); a sample counts from ``(1 - rel) * limit`` on.
    start, end
        The move [s].

    Returns
    -------
    float or None
        The share in [0, 1]; None when no sample lies in the move.
    """
    t, command = np.asarray(t, dtype=float), np.asarray(command, dtype=float)
    inside = (t >= start) & (t <= end)
    if not inside.any():
        return None
    with np.errstate(invalid="ignore"):
        at_limit = ~(np.abs(command[inside]) < (1.0 - rel) * limit)  # a non-finite command counts as saturated
    return float(at_limit.mean())


#: Largest angle of the hanger from the vertical [rad] of a result (45°).
SWAY_LIMIT_RAD = math.pi / 4

#: Largest ratio of an oscillation's envelope at the end of a run to right after the move [-].
GROWTH_RATIO_LIMIT = 1.25

#: A sway envelope below this share of the largest sway's half peak-to-peak never counts as growth [-].
GROWTH_FLOOR_FRACTION = 0.05

#: A deflection's oscillation below this share of the largest deflection never counts as growth [-]
#: (the beams' bounce rides on the static deflection, and exchanges energy with the sway).
DEFLECTION_GROWTH_FLOOR_FRACTION = 0.25

#: Largest share of a move that a drive may spend at its force or torque limit [-].
SATURATION_SHARE_LIMIT = 0.1

#: Largest beam or trolley deflection as a fraction of the span [-].
DEFLECTION_SPAN_FRACTION = 0.01


def growth_floors(
    sways: Mapping[str, np.ndarray], deflections: Mapping[str, np.ndarray] | None = None
) -> dict[str, tuple[np.ndarray, float]]:
    """The ``oscillations`` of :func:`bounded_response_checks` with their floors.

    The sways' floor is :data:`GROWTH_FLOOR_FRACTION` of the largest half peak-to-peak of
    any of them over the run (a sway that stays negligible next to the largest never
    counts: the out-of-plane sway of an in-plane move); the deflections' is
    :data:`DEFLECTION_GROWTH_FLOOR_FRACTION` of the largest magnitude of any of them (a
    bounce about the static deflection counts once it is a sizable part of it).
    """

    def floor(series: Mapping[str, np.ndarray], size: Callable[[np.ndarray], float], fraction: float) -> float:
        with np.errstate(invalid="ignore"):
            sizes = [size(np.asarray(y, dtype=float)) for y in series.values() if np.size(y)]
        return fraction * max(sizes, default=0.0)

    sway_floor = floor(sways, lambda y: 0.5 * float(np.ptp(y)), GROWTH_FLOOR_FRACTION)
    out = {name: (np.asarray(y, dtype=float), sway_floor) for name, y in sways.items()}
    deflections = deflections or {}
    deflection_floor = floor(deflections, lambda y: float(np.max(np.abs(y))), DEFLECTION_GROWTH_FLOOR_FRACTION)
    out.update({name: (np.asarray(y, dtype=float), deflection_floor) for name, y in deflections.items()})
    return out


def bounded_response_checks(
    label: str,
    t: np.ndarray,
    move_end: float,
    window: float,
    oscillations: Mapping[str, tuple[np.ndarray, float]],
    hanger_angle: np.ndarray,
    deflection: float | None,
    span: float,
    saturation: Mapping[str, float | None],
) -> list[Check]:
    """The bounded-response checks of one run of a gantry with a hanging load (group ``sanity``).

    * the oscillations do not grow after the move: the largest ratio over ``oscillations``
      of the envelope at the end to right after the move (:func:`envelope_amplitudes`),
      the one right after at least the series' floor, within :data:`GROWTH_RATIO_LIMIT`;
    * the hanger stays within :data:`SWAY_LIMIT_RAD` of the vertical;
    * no drive spends more than :data:`SATURATION_SHARE_LIMIT` of its move at its limit;
    * the largest deflection stays within :data:`DEFLECTION_SPAN_FRACTION` of the span.

    Parameters
    ----------
    label
        The run (model name), first words of every quantity.
    t
        Sample times [s].
    move_end
        End of the last move [s]: the envelopes are compared from here on.
    window
        Length of the two envelope windows [s] (a sway period: each holds a full swing).
    oscillations
        Name -> (series whose envelope must not grow, its floor: an envelope below it never
        counts as growth), e.g. from :func:`growth_floors`.
    hanger_angle
        Angle of the hanger from the vertical at each sample [rad].
    deflection
        Largest beam or trolley deflection of the run [m]; None: the model has none.
    span
        Beam span [m].
    saturation
        Drive name -> share of its move at its limit (:func:`saturation_share`; None: no
        sample in the move).
    """
    t = np.asarray(t, dtype=float)
    ratios: list[tuple[float, str, tuple[float, float]]] = []
    for name, (y, floor) in oscillations.items():
        amps = envelope_amplitudes(t, y, move_end, window)
        if amps is None:
            continue
        floor = floor if math.isfinite(floor) and floor > 0.0 else 1e-300
        with np.errstate(invalid="ignore", divide="ignore"):
            ratios.append((amps[1] / max(amps[0], floor), name, amps))
    growth_note = (
        f"{GROWTH_RATIO_LIMIT:g}: after its move a machine without loads only loses energy (the drives hold their "
        f"set points), so an envelope grows by no more than the energy its modes exchange allows; windows of one "
        f"sway period ({window:.3g} s); an envelope below {GROWTH_FLOOR_FRACTION:.0%} of the largest sway's swing, or "
        f"below {DEFLECTION_GROWTH_FLOOR_FRACTION:.0%} of the largest deflection, never counts"
    )
    quantity = f"{label}: envelope after the move, end of the run / right after the move ({', '.join(oscillations)})"
    source = "passivity: no energy enters after the move"
    if not ratios:
        growth = check(
            "sanity",
            quantity,
            None,
            0.0,
            source,
            "",
            GROWTH_RATIO_LIMIT,
            absolute=True,
            note=growth_note + f"; not evaluated: the run ends less than two windows of {window:.3g} s after the "
            f"move (t = {move_end:.3g} s)",
        )
    else:
        ratio, name, (a0, a1) = max(ratios, key=lambda r: r[0] if math.isfinite(r[0]) else math.inf)
        growth = _bound_record(
            "sanity",
            quantity,
            ratio,
            GROWTH_RATIO_LIMIT,
            source,
            "",
            growth_note + f"; largest: {name}, half peak-to-peak {a0:.3g} right after, {a1:.3g} at the end",
        )
    angle = np.asarray(hanger_angle, dtype=float)
    records = [
        growth,
        upper_bound_check(
            f"{label}: largest angle of the hanger from the vertical",
            float(np.max(angle)) if angle.size and np.all(np.isfinite(angle)) else float("nan"),
            SWAY_LIMIT_RAD,
            "the hanger's working range",
            "rad",
            "45°: a hopper hung below its suspension point swings a few degrees in service; at 45° its upper edge "
            "has risen to the suspension level for a hopper as wide as twice its depth below the suspension, "
            "so the run no longer describes a swing but a collision with the trolley",
        ),
    ]
    for name, share in saturation.items():
        records.append(
            upper_bound_check(
                f"{label}: share of the {name} move at the drive's limit",
                share,
                SATURATION_SHARE_LIMIT,
                "the drive's rated force or torque (drive.*.force_limit)",
                "",
                f"{SATURATION_SHARE_LIMIT:.0%}: a drive held at its limit does not follow the planned move, so the run "
                "is not the move asked for; a short saturation at a corner of the profile is allowed",
            )
        )
    if deflection is not None:
        records.append(
            upper_bound_check(
                f"{label}: largest beam or trolley deflection",
                deflection,
                DEFLECTION_SPAN_FRACTION * span,
                f"span / {1 / DEFLECTION_SPAN_FRACTION:.0f}",
                "m",
                f"span / {1 / DEFLECTION_SPAN_FRACTION:.0f} ({DEFLECTION_SPAN_FRACTION * span:.3g} m): six times the "
                "serviceability limit span / 600 of EN 1993-6 for crane runway beams, far beyond any beam that "
                "carries the machine; a larger deflection means a beam without stiffness, not a result",
            )
        )
    return records
