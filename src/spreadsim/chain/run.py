"""The chain master of ``spreadsim run``: the loop over the stages, with the result cache.

Every stage of :data:`spreadsim.chain.registry.STAGES` writes ``OUT/<stage>/`` through
:func:`spreadsim.results.atomic_output_dir`, so a folder either is a complete result
(``.complete`` marker, ``.stage.json`` with its cache key) or does not exist. The cache
key of a stage is made from what the stage *used* when it ran, recorded while it ran
(never listed by hand, so it cannot drift from the code):

* the scenario values it read (:mod:`spreadsim.dependencies`), and the content of the
  files named in the scenario that it read (e.g. ``multibody.modal_file``);
* the content hashes of the artifacts of other stages it consumed
  (:mod:`spreadsim.artifacts`), so a change reaches every stage downstream of it that
  takes the changed result;
* ``--fast``, the versions of spreadsim and its libraries, and a fingerprint of the code
  it ran: the source of every ``spreadsim`` module in the import closure of the stage's
  module (:func:`import_closure`).

A stage whose folder holds a result whose recorded reads still have the recorded
values, and whose files still have the SHA-256 recorded when it finished, is reused;
``force`` re-runs it. A result with a file changed, removed or unreadable since runs
again, and the progress display and the stage log say which file
(:func:`~spreadsim.chain.cache.cache_state`). A result that fails one of its own checks
(:mod:`spreadsim.verdicts`) stays in its folder, its summary marked ``status = "failed"``
with the failed checks, and stops the run (:class:`~spreadsim.errors.ChecksFailed`)
unless ``keep_failed``; reused from the cache it stops the run again, so a failed result
is never taken for a good one. Before any stage runs, the work of each stage that will
run is estimated (:mod:`spreadsim.stages.workload`) and refused beyond its limit unless
``allow_large``. The order and selection of the stages and what
each does in a run are planned in :mod:`spreadsim.chain.plan`; each stage runs in the
sandbox of :mod:`spreadsim.chain.sandbox` (its output, log records and progress into
``OUT/logs/<stage>.log``); the terminal shows one progress line for the whole chain
(:mod:`spreadsim.chain.progress`). The chain knows no report: the caller may hand it a
``write_report`` that runs at the end (:func:`spreadsim.report.run.run_chain` does).
"""

from __future__ import annotations

import datetime as _dt
import io
import json
import os
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, TextIO

from spreadsim.artifacts import Artifact, StageInputs
from spreadsim.errors import ChecksFailed, SpreadsimError, StageError, UsageError
from spreadsim.results import (
    check_output_folder,
    clean_stale_partials,
    marker_command,
    name_list,
    provenance,
    read_summary,
    to_jsonable,
    write_marker,
    write_summary,
)
from spreadsim.scenario import Scenario, ScenarioError
from spreadsim.verdicts import judge_failed, mark_summary

from .cache import CacheState, cache_state, code_fingerprint, stored_meta, versions
from .plan import USABLE, Selection, expected_times, next_step, select_stages, stages_to_run, timing_key
from .progress import ProgressDisplay, format_seconds
from .record import StageRecord
from .registry import Stage
from .sandbox import StageJob, locked_output, run_stage

__all__ = ["StageRecord", "ChainResult", "ChainOptions", "ReportWriter", "RUN_FILES", "run_chain"]

#: The files a run writes in its folder besides the stage folders and the stages' logs
#: ``logs/<stage>.log``: a folder that no run wrote and that holds one of them is refused.
RUN_FILES = (
    "summary.json",
    "scenario.json",
    "report.html",
    "report.pdf",
    "report_files",
    "logs/timings.json",
    "logs/report.log",
)

#: Writes the report of the run in the folder (first argument) at the end of a run, also
#: after a failure; says on the stream (second argument) what went wrong, if anything;
#: returns the report's path, or ``None`` if it wrote none.
ReportWriter = Callable[[Path, TextIO], Path | None]


# --------------------------------------------------------------------------- records
@dataclass
class ChainResult:
    """Outcome of :func:`run_chain` (``failed_checks``: the checks that failed in results
    accepted with ``keep_failed``, each in words)."""

    out: Path
    status: str
    records: list[StageRecord]
    wall_time_s: float
    summary_path: Path
    report_path: Path | None = None
    error: StageError | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    failed_checks: list[str] = field(default_factory=list)

    def record(self, name: str) -> StageRecord:
        """The record of stage ``name``."""
        return next(r for r in self.records if r.name == name)


# --------------------------------------------------------------------------- the chain
@dataclass(frozen=True)
class ChainOptions:
    """How :func:`run_chain` runs: the keyword parameters of the public
    :func:`spreadsim.run_chain`, documented there (``fast``, ``only``, ``skip``, ``force``,
    ``stages``, ``stream``, ``tty``, ``quiet``, ``keep_failed``, ``allow_large``)."""

    fast: bool = False
    only: Sequence[str] = ()
    skip: Sequence[str] = ()
    force: bool = False
    stages: Sequence[Stage] | None = None
    stream: TextIO | None = None
    tty: bool | None = None
    quiet: bool = False
    keep_failed: bool = False
    allow_large: bool = False


def run_chain(
    scenario: Scenario,
    out: str | Path,
    options: ChainOptions | None = None,
    *,
    write_report: ReportWriter | None = None,
) -> ChainResult:
    """Run the chain on ``scenario`` into ``out``, reusing current results.

    ``options`` (:class:`ChainOptions`, default: all defaults) are the keyword parameters
    of the public :func:`spreadsim.run_chain` (:func:`spreadsim.report.run.run_chain`,
    which calls this with them and its report builder), documented there.

    Parameters
    ----------
    write_report
        Called as ``write_report(out, stream)`` at the end, while the run still holds
        ``out``, also after a failure or an interrupt; its path is the result's
        ``report_path``. Default: no report. An exception from it is said on ``stream``
        and does not replace the chain's own outcome.

    Returns
    -------
    ChainResult
        ``status`` ``"complete"``; a failed stage raises instead.

    Raises
    ------
    StageError
        When a stage fails: its name, the reason and the tail of its log. Earlier
        stages' results stay complete and reusable.
    ScenarioError
        When a stage rejects the scenario (bad input, exit code 2 on the command line).
    UsageError
        When ``out`` cannot be written or another run holds it.
    """
    from . import registry as stages_module  # looked up at call time: tests swap the registry's STAGES

    options = ChainOptions() if options is None else options
    chain = stages_module.STAGES if options.stages is None else options.stages
    selection = select_stages(chain, options.only, options.skip)
    out = _check_run_folder(out, selection.chain)
    for stage in selection.chain:  # a stage folder that holds somebody's files stops the run before anything runs
        if stage.name in selection.selected:
            check_output_folder(out / stage.name, stage.name)
    with locked_output(out, options.stream) as terminal:
        return _run_locked(selection, scenario, out, replace(options, stream=terminal), write_report)


def _check_run_folder(out: str | Path, chain: Sequence[Stage]) -> Path:
    """Refuse a run folder that is another command's result, or a folder that no run
    wrote holding a file the run would overwrite (:data:`RUN_FILES`, the stages' logs);
    any other file in it the run keeps.

    Raises
    ------
    UsageError
        One line: what is in the folder and what to do.
    """
    target = check_output_folder(out, "run", force=True, writes=())  # run keeps the files it did not write
    if marker_command(target) == "run" or _written_by_a_run(target):
        return target
    names = [*RUN_FILES, *(f"logs/{stage.name}.log" for stage in chain)]
    theirs = [name for name in names if (target / name).exists() or (target / name).is_symlink()]
    if theirs:
        raise UsageError(
            f"-o {out}: {target} holds {name_list(theirs)}, which no spreadsim run wrote and a run would overwrite; "
            f"move {'it' if len(theirs) == 1 else 'them'} away or choose a new or empty folder"
        )
    return target


def _written_by_a_run(folder: Path) -> bool:
    """Whether ``folder`` is the folder of a run of an older spreadsim (no marker), known
    by its ``summary.json``."""
    try:
        doc = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return False
    return isinstance(doc, dict) and {"status", "run", "stages"} <= set(doc)


def _run_locked(
    selection: Selection, scenario: Scenario, out: Path, options: ChainOptions, write_report: ReportWriter | None
) -> ChainResult:
    """The run, under the lock of ``out``: the work estimate of the stages to run, the
    stages, then the summary and the report, which are written however the stages ended."""
    t_chain = time.perf_counter()
    started = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    _clean_partials(out, [s.name for s in selection.chain])
    codes = {
        stage.name: code_fingerprint(stage) for stage in selection.chain
    }  # the source does not change during a run
    verified: dict[Path, list[str] | None] = {}  # each stage folder's files are hashed once a run
    fast, stream = options.fast, options.stream
    assert stream is not None  # the lock's terminal
    will_run = stages_to_run(
        selection, options.force, _cache_probe(selection.chain, scenario, out, fast, codes, verified)
    )
    _check_work(will_run, scenario, fast, options.allow_large, stream)  # before anything is written
    _prepare_folder(out, scenario, selection.chain, fast, started)
    timings = _load_timings(out)
    display = ProgressDisplay(
        io.StringIO() if options.quiet else stream,
        expected_times(selection.chain, will_run, timings, fast),
        tty=False if options.quiet else options.tty,
    )  # quiet: no progress lines
    run = _ChainRun(selection, scenario, out, options, codes, display, timings, len(will_run), verified)
    error: StageError | None = None
    status = "complete"
    try:
        run.run_stages()
    except StageError as exc:
        error, status = exc, "failed"
    except ChecksFailed as exc:
        status = "failed"
        failed = run.records[-1]
        error = StageError(failed.name, str(exc))  # for the summary; the run ends with the ChecksFailed
        raise
    except ScenarioError:
        status = "failed"
        raise
    except KeyboardInterrupt:
        status = "interrupted"
        run.mark_interrupted()
        raise
    finally:
        display.close()
        run.record_not_run(status)
        wall = time.perf_counter() - t_chain
        summary_path = _write_chain_summary(
            out, scenario, selection.chain, run.records, status, fast, started, wall, error
        )
        report_path = _write_report_safely(write_report, out, stream) if write_report is not None else None
    result = ChainResult(out, status, run.records, wall, summary_path, report_path, error)
    result.failed_checks = list(run.failed_checks)
    if error is not None:
        raise error
    return result


def _check_work(will_run: Sequence[str], scenario: Scenario, fast: bool, allow_large: bool, stream: TextIO) -> None:
    """Refuse the run before it starts when a stage that will run is estimated beyond a
    limit of :mod:`spreadsim.stages.workload` (unless ``allow_large``); say the estimates'
    warnings on ``stream``, each once."""
    from spreadsim.stages.workload import Estimate, refuse_large, stage_work

    estimate = Estimate()
    for name in will_run:
        try:
            estimate = estimate + stage_work(name, scenario, fast)
        except ScenarioError as exc:  # an estimate that meets a bad input names it
            raise ScenarioError(exc.key, f"{exc.message} (stage {name})") from None
    for warning in refuse_large(estimate, allow_large):
        stream.write(f"spreadsim: warning: {warning}\n")


def _prepare_folder(out: Path, scenario: Scenario, chain: Sequence[Stage], fast: bool, started: str) -> None:
    """Mark ``out`` as a run's folder, write ``scenario.json`` and a summary that says a run
    is writing ``out`` (the leftovers of killed runs are cleaned up before)."""
    if marker_command(out) != "run":  # the folder says from now on that a run writes it
        write_marker(out, "run")
    (out / "scenario.json").write_text(
        json.dumps(scenario.to_dict(record=False), indent=1, sort_keys=True) + "\n", encoding="utf-8"
    )
    # until the chain ends, OUT says that a run is writing it (a killed run leaves this behind)
    _write_chain_summary(out, scenario, chain, [], "running", fast, started, 0.0, None)


def _cache_probe(
    chain: Sequence[Stage],
    scenario: Scenario,
    out: Path,
    fast: bool,
    codes: Mapping[str, str],
    verified: dict[Path, list[str] | None],
) -> Callable[[Stage, frozenset[str]], bool]:
    """The ``is_cached`` of :func:`~spreadsim.chain.plan.stages_to_run`: whether a stage's
    result is current with the artifacts now in the folders of the stages present."""
    offered: dict[str, dict[str, Artifact]] = {}

    def is_cached(stage: Stage, present: frozenset[str]) -> bool:
        available: dict[str, Artifact] = {}
        for s in chain:
            if s.name in present:
                if s.name not in offered:
                    offered[s.name] = _artifacts_of(s, out / s.name)
                available.update(offered[s.name])
        inputs = _inputs_for(stage, available)
        return cache_state(stage, out / stage.name, scenario, fast, inputs, codes[stage.name], verified).current

    return is_cached


class _ChainRun:
    """The stages of one run, one after the other, and what became of each."""

    def __init__(
        self,
        selection: Selection,
        scenario: Scenario,
        out: Path,
        options: ChainOptions,
        codes: Mapping[str, str],
        display: ProgressDisplay,
        timings: dict[str, float],
        n_run: int,
        verified: dict[Path, list[str] | None],
    ) -> None:
        self.selection, self.scenario, self.out = selection, scenario, out
        self.fast, self.force, self.keep_failed = options.fast, options.force, options.keep_failed
        self.codes, self.display, self.timings, self.verified = codes, display, timings, verified
        self.damage: dict[str, str] = {}  # stage -> what was wrong with the files of its earlier result
        self.failed_checks: list[str] = []  # the failed checks of results accepted with keep_failed
        self.n_run, self.k_run = n_run, 0  # the first estimate of the stages to run, and how many did
        self.records: list[StageRecord] = []
        self.available: dict[str, Artifact] = {}  # the artifacts of the stages done so far
        self.done: dict[str, str] = {}  # stage -> its status in this run

    def run_stages(self) -> None:
        """Each stage in turn; a failure raises and ends the run."""
        for stage in self.selection.chain:
            self._take_turn(stage)

    def _take_turn(self, stage: Stage) -> None:
        inputs = _inputs_for(stage, self.available)
        folder = self.out / stage.name
        # current with the artifacts there now: a stage whose upstream ran again on the same
        # inputs found the same artifacts and is still reused
        state = cache_state(stage, folder, self.scenario, self.fast, inputs, self.codes[stage.name], self.verified)
        step = next_step(stage, self.selection, self.force, state.current, self.done, state.reason)
        rec = StageRecord(stage.name, "", "", stage.description)
        self.records.append(rec)
        if step.status == "refused":
            damaged = "".join(f"; {u}: {self.damage[u]}" for u in step.missing if u in self.damage)
            raise SpreadsimError(
                f"stage {stage.name!r} needs the results of {step.message}, and {self.out} has none matching "
                f"this scenario{damaged}; add --only {' --only '.join(step.missing)}"
            )
        rec.status, rec.message = step.status, step.message
        self._say_damage(stage, state, rec, step.shown)
        if step.status == "cached":
            self._reuse(stage, folder, rec)
        elif step.status == "ran":
            self._run(stage, inputs, rec)
        if step.status in ("cached", "ran"):
            self._judge(stage, folder, rec)
        if rec.status in USABLE:
            if not rec.key:
                rec.key = str((stored_meta(folder) or {}).get("key", ""))
            self.available.update(_artifacts_of(stage, folder))
        self.done[stage.name] = rec.status

    def _judge(self, stage: Stage, folder: Path, rec: StageRecord) -> None:
        """A result that fails one of its own checks stops the run (it stays in its folder,
        marked failed), also when it is reused: unless ``keep_failed``, which accepts it."""
        rec.failed_checks = _failed_checks(stage, folder)
        if not rec.failed_checks:
            return
        if self.keep_failed:
            self.failed_checks.extend(rec.failed_checks)
            rec.message = f"{len(rec.failed_checks)} check(s) failed; accepted with --keep-failed"
            self.display.message(f"[failed checks] {stage.name}: {rec.message}")
            return
        rec.status = "failed checks"
        rec.message = "; ".join(rec.failed_checks)
        self.display.message(f"[failed checks] {stage.name}: {len(rec.failed_checks)} check(s) failed")
        judge_failed(rec.failed_checks, keep_failed=False, where=str(folder))  # raises ChecksFailed

    def _say_damage(self, stage: Stage, state: CacheState, rec: StageRecord, shown: bool) -> None:
        """Tell the terminal that a stage is skipped, and, when its earlier result had a
        file changed since it was written, that it runs again (or is not kept) and why."""
        if state.damaged:
            self.damage[stage.name] = state.reason
            if rec.status == "ran":
                self.display.message(f"[rerun] {stage.name}: {state.reason}; it runs again")
                return
            if rec.status == "skipped":
                rec.message = f"{rec.message}; its earlier result is not used: {state.reason}"
                shown = True
        if shown:
            self.display.message(f"[skipped] {stage.name}: {rec.message}")

    def _reuse(self, stage: Stage, folder: Path, rec: StageRecord) -> None:
        meta = stored_meta(folder) or {}
        rec.key, rec.wall_time_s, rec.log = str(meta.get("key", "")), meta.get("wall_time_s"), meta.get("log")
        self.display.message(
            f"[cached] {stage.name}: result reused ({folder}, computed in {format_seconds(rec.wall_time_s)})"
        )

    def _run(self, stage: Stage, inputs: StageInputs, rec: StageRecord) -> None:
        self.k_run += 1
        rec.log = f"logs/{stage.name}.log"
        label = f"[{self.k_run}/{max(self.n_run, self.k_run)}] {stage.name}"
        job = StageJob(stage, self.scenario, self.out, self.fast, inputs, rec, self.codes[stage.name])
        run_stage(job, self.display, label)
        # the next run's ETA: the time of this one, kept even if a later stage fails
        self.timings[timing_key(stage.name, self.fast)] = float(rec.wall_time_s or 0.0)
        (self.out / "logs" / "timings.json").write_text(json.dumps(self.timings, indent=1, sort_keys=True) + "\n")

    def mark_interrupted(self) -> None:
        """The stage running when the user interrupted the run was interrupted."""
        if self.records:
            self.records[-1].status = "interrupted"
            self.records[-1].message = "interrupted; its partial output was removed"

    def record_not_run(self, status: str) -> None:
        """Records of the stages after the one the run stopped at (``status`` of the run)."""
        for stage in self.selection.chain:
            if stage.name not in {r.name for r in self.records}:
                meta = stored_meta(self.out / stage.name)
                self.records.append(
                    StageRecord(
                        stage.name,
                        "not run",
                        "",
                        stage.description,
                        message=f"chain stopped ({status})" + ("; an earlier result is in its folder" if meta else ""),
                    )
                )


# --------------------------------------------------------------------------- the folder's files
def _inputs_for(stage: Stage, available: Mapping[str, Artifact]) -> StageInputs:
    """The artifacts of ``stage``'s upstream stages among ``available``."""
    ups = set(stage.upstream)
    return StageInputs({name: art for name, art in available.items() if name.split(".", 1)[0] in ups})


def _artifacts_of(stage: Stage, folder: Path) -> dict[str, Artifact]:
    """The artifacts a finished ``stage`` result in ``folder`` offers (files that exist)."""
    return {
        f"{stage.name}.{name}": Artifact(f"{stage.name}.{name}", folder / rel, f"stage {stage.name}")
        for name, rel in stage.produces.items()
        if (folder / rel).is_file()
    }


def _failed_checks(stage: Stage, folder: Path) -> list[str]:
    """The failed checks, in words, of the result of ``stage`` in ``folder`` (also of a
    result written before summaries were marked)."""
    try:
        summary = read_summary(folder)
    except (OSError, ValueError):
        return []
    if not isinstance(summary, dict):
        return []
    mark_summary(summary, where=stage.name)
    return list(summary.get("failed_checks") or [])


def _load_timings(out: Path) -> dict[str, float]:
    try:
        return {k: float(v) for k, v in json.loads((out / "logs" / "timings.json").read_text()).items()}
    except (OSError, ValueError, AttributeError):
        return {}


def _clean_partials(out: Path, names: Sequence[str]) -> None:
    """Remove temporary folders of stages killed mid-way (only under the run lock)."""
    for name in names:
        clean_stale_partials(out / name)


def _write_chain_summary(
    out: Path,
    scenario: Scenario,
    chain: Sequence[Stage],
    records: Sequence[StageRecord],
    status: str,
    fast: bool,
    started: str,
    wall: float,
    error: StageError | None,
) -> Path:
    merged: dict[str, Any] = {}
    current = {r.name for r in records if r.status in (*USABLE, "failed checks")}
    for stage in chain:
        if stage.name in current:
            try:
                summary = read_summary(out / stage.name)
            except (OSError, ValueError):  # verified when reused; the report says which it cannot read
                continue
            if isinstance(summary, dict):
                summary.pop("provenance", None)
                merged[stage.name] = summary
    doc = {
        "status": status,
        "pid": os.getpid(),
        "fast": fast,
        "started_utc": started,
        "wall_time_s": wall,
        "provenance": provenance(scenario),
        "versions": versions(),
        "run": [asdict(r) for r in records],
        "stages": merged,
    }
    if error is not None:
        doc["error"] = {"stage": error.stage, "reason": error.reason, "log_tail": error.log_tail}
    return write_summary(out, to_jsonable(doc))


def _write_report_safely(write_report: ReportWriter, out: Path, stream: TextIO) -> Path | None:
    """``write_report(out, stream)``, which runs in the ``finally`` of the run: an exception
    from it would replace the stage failure or the interrupt the run ends with."""
    try:
        return write_report(out, stream)
    except Exception as exc:  # noqa: BLE001 - a report must not hide the chain's own outcome
        stream.write(f"report: not written: {type(exc).__name__}: {exc}\n")
        (out / "logs" / "report.log").write_text(traceback.format_exc(), encoding="utf-8")
        return None
