"""The sandbox one stage of ``spreadsim run`` runs in.

The output folder of a run is locked and SIGINT/SIGTERM become ``KeyboardInterrupt`` for
the whole run (:func:`locked_output`). Inside it, each stage (:func:`run_stage`) writes
``OUT/<stage>/`` through :func:`spreadsim.results.atomic_output_dir`, so that an
interrupted or failed stage leaves no result; its output (Python and subprocess, stdout
and stderr, the ``spreadsim`` log records from INFO up) goes to ``OUT/logs/<stage>.log``
after a header saying why it runs, with a progress line every 10 % and, at the end, the stage's checks and the values its
fast mode changed; the terminal keeps the chain's progress line only.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import io
import json
import logging
import os
import sys
import threading
import time
import traceback
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn, TextIO

from spreadsim import dependencies
from spreadsim.artifacts import StageInputs, StageOptions
from spreadsim.errors import SpreadsimError, StageError
from spreadsim.interrupts import handling_interrupts, interrupted
from spreadsim.results import atomic_output_dir, folder_lock, provenance, write_summary
from spreadsim.scenario import Scenario, ScenarioError
from spreadsim.verdicts import mark_summary
from spreadsim.version import __version__

from .cache import STAGE_META, stage_key
from .progress import ProgressDisplay, format_seconds
from .record import StageRecord
from .registry import Stage

__all__ = ["LOG_FORMAT", "LOG_TAIL_LINES", "StageJob", "locked_output", "log_tail", "run_stage"]

#: Lines of a failed stage's log shown on the terminal and kept in its error.
LOG_TAIL_LINES = 25

#: Format of the ``spreadsim`` log records in a stage log.
LOG_FORMAT = "%(asctime)s %(levelname)s %(name)s: %(message)s"


def _utc_now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


# --------------------------------------------------------------------------- the run's folder
@contextlib.contextmanager
def locked_output(out: Path, stream: TextIO | None) -> Iterator[TextIO]:
    """Hold the write lock of ``out`` and turn SIGINT/SIGTERM into ``KeyboardInterrupt``
    for the whole run; make ``out`` and ``out/logs``.

    Parameters
    ----------
    out
        The run's output folder.
    stream
        Where the progress goes; ``None``: the terminal's standard error.

    Yields
    ------
    TextIO
        ``stream``, or for ``None`` a duplicate of the terminal's stderr (closed at the
        end): while a stage runs, file descriptor 2 itself goes to the stage's log.
        ``out`` and ``out/logs``, made here, are removed again at the end while they are
        empty (a run refused before it wrote anything).

    Raises
    ------
    UsageError
        When ``out`` cannot be written or another run holds it.
    """
    own_stream = None
    with folder_lock(out), handling_interrupts():
        made = [p for p in (out, out / "logs") if not p.exists()]
        out.mkdir(parents=True, exist_ok=True)
        (out / "logs").mkdir(exist_ok=True)
        if stream is None:
            try:
                own_stream = stream = open(
                    os.dup(sys.stderr.fileno()), "w", buffering=1, encoding="utf-8", errors="replace"
                )
            except (AttributeError, OSError, ValueError):  # no real file descriptor (e.g. captured)
                stream = sys.stderr
        try:
            yield stream
        finally:
            if own_stream is not None:
                own_stream.close()
            for folder in reversed(made):  # a run refused before it wrote anything leaves no empty folder
                with contextlib.suppress(OSError):
                    folder.rmdir()


# --------------------------------------------------------------------------- the stage log
@contextlib.contextmanager
def _stage_logging(log: TextIO) -> Iterator[None]:
    """Route the ``spreadsim`` loggers' records from INFO up into the stage log ``log``
    (the stages' solver summaries and progress messages; warnings and errors), in place
    of the handlers configured for the terminal, which would print the WARNINGs only."""
    logger = logging.getLogger("spreadsim")
    handler = logging.StreamHandler(log)
    handler.setFormatter(logging.Formatter(LOG_FORMAT, datefmt="%H:%M:%S"))
    saved, level = list(logger.handlers), logger.level
    for h in saved:
        logger.removeHandler(h)
    logger.addHandler(handler)
    if logger.getEffectiveLevel() > logging.INFO:
        logger.setLevel(logging.INFO)
    try:
        yield
    finally:
        logger.removeHandler(handler)
        for h in saved:
            logger.addHandler(h)
        logger.setLevel(level)


@contextlib.contextmanager
def _capture_output(log_path: Path) -> Iterator[TextIO]:
    """Send stdout and stderr, Python's and the file descriptors', and spreadsim's log
    records (INFO and up) to ``log_path``."""
    sys.stdout.flush()
    sys.stderr.flush()
    fd = os.open(log_path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    saved = (os.dup(1), os.dup(2))
    log = io.TextIOWrapper(io.FileIO(os.dup(fd), "w"), encoding="utf-8", errors="replace", line_buffering=True)
    try:
        os.dup2(fd, 1)
        os.dup2(fd, 2)
        with contextlib.redirect_stdout(log), contextlib.redirect_stderr(log), _stage_logging(log):
            yield log
    finally:
        with contextlib.suppress(OSError, ValueError):
            log.flush()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for f in (*saved, fd):
            os.close(f)
        log.close()


class _LoggedProgress:
    """The progress sink of a running stage: the chain's progress display, and a line in
    the stage log at the start, every ``step`` of the total (10 %) or ``interval`` seconds, and at the end."""

    def __init__(
        self, display: ProgressDisplay, log: TextIO | None = None, step: float = 0.1, interval: float = 30.0
    ) -> None:
        self.display, self.log, self.step, self.interval = display, log, step, interval
        self._lock = threading.Lock()
        self._t0 = time.perf_counter()
        self._last_frac = -1.0
        self._last_t = -float("inf")

    def __call__(self, done: float, total: float, unit: str) -> None:
        self.display.update(done, total, unit)
        if self.log is None:
            return
        frac = done / total if total > 0 else 0.0
        now = time.perf_counter()
        with self._lock:
            if not (
                frac >= 1.0 > self._last_frac
                or frac - self._last_frac >= self.step
                or now - self._last_t >= self.interval
            ):
                return
            self._last_frac, self._last_t = frac, now
            with contextlib.suppress(OSError, ValueError):
                self.log.write(
                    f"progress: {done:.4g} / {total:.4g} {unit} ({100 * frac:.0f} %), {format_seconds(now - self._t0)} elapsed\n"
                )


def _log_outcome(log: TextIO, summary: Mapping[str, Any]) -> None:
    """The stage's checks and the values its fast mode changed, at the end of its log."""
    from spreadsim.verdicts import verdict_counts

    checks = [c for c in summary.get("checks") or [] if isinstance(c, dict)]
    if checks:
        n = verdict_counts(checks)
        log.write(f"checks: {n['pass']} pass, {n['fail']} fail, {n['info']} for information\n")
        for c in checks:
            ref = "" if c.get("reference") is None else f" against {c['reference']:.6g}"
            value = "–" if c.get("value") is None else f"{c['value']:.6g}"
            log.write(
                f"  {c.get('verdict', 'info'):4s}  {c.get('quantity')}: {value}{ref} {c.get('unit', '')}".rstrip()
                + "\n"
            )
    changes = summary.get("fast_changes") or {}
    if changes:
        log.write(
            "fast mode (--fast) used instead of the scenario's values: "
            + "; ".join(f"{k} {v[0]} -> {v[1]}" for k, v in changes.items())
            + "\n"
        )


def log_tail(path: Path, lines: int = LOG_TAIL_LINES) -> str:
    """The last ``lines`` lines of a log file (carriage-return progress collapsed).

    Parameters
    ----------
    path
        The log file; one that cannot be read gives ``""``.
    lines
        How many lines.

    Returns
    -------
    str
        The lines, each as a terminal would show it last.
    """
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""
    rows = [row.rsplit("\r", 1)[-1] for row in text.splitlines()]
    return "\n".join(rows[-lines:])


def _start_log(log_path: Path, stage: Stage, fast: bool, inputs: StageInputs, why: str = "") -> None:
    """A new stage log that says which run of which stage on which inputs it is from, and
    ``why`` it runs (e.g. which file of its earlier result changed)."""
    log_path.write_text(
        f"# spreadsim {__version__} stage {stage.name} ({stage.description})\n"
        f"# started {_utc_now()}, fast={fast}, "
        f"inputs: {', '.join(f'{n} ({a.path})' for n, a in inputs.available.items()) or 'none'}\n"
        + (f"# runs because: {why}\n" if why else ""),
        encoding="utf-8",
    )


# --------------------------------------------------------------------------- one stage
@dataclass(frozen=True)
class StageJob:
    """One stage to run: the stage, its scenario, the run's folder, whether fast, its
    inputs, its record and the fingerprint of its code (the parameters of :func:`run_stage`)."""

    stage: Stage
    scenario: Scenario
    out: Path
    fast: bool
    inputs: StageInputs
    rec: StageRecord
    code: str


def run_stage(job: StageJob, display: ProgressDisplay, label: str) -> None:
    """Run ``stage`` into ``out/<stage>/``, its output into ``out/logs/<stage>.log``.

    Parameters
    ----------
    job
        The stage (:class:`StageJob`): its scenario (validated), the run's output folder
        (locked by :func:`locked_output`), fast or not, the artifacts of its upstream
        stages, its record -- whose message says why it runs (written at the top of the
        log), and which gets the stage's cache key and wall time, and on a failure its
        status ``"failed"`` and the reason -- and the fingerprint of its code
        (:func:`spreadsim.chain.cache.code_fingerprint`).
    display
        The chain's progress line; told when the stage starts, progresses and ends.
    label
        The stage on the progress line, e.g. ``"[3/6] slosh"``.

    Raises
    ------
    StageError
        When the stage fails: the reason and the tail of its log.
    ScenarioError
        When the stage rejects the scenario.
    KeyboardInterrupt
        On Ctrl-C or SIGTERM, also one a solver turned into its own error.
    """
    stage, out, rec = job.stage, job.out, job.rec
    log_path = out / "logs" / f"{stage.name}.log"
    _start_log(log_path, stage, job.fast, job.inputs, rec.message)
    display.start_stage(stage.name, label)
    t0 = time.perf_counter()
    try:
        failure = _run_captured(job, display, log_path, t0)
    except KeyboardInterrupt:
        display.end_stage(f"{label}: interrupted after {format_seconds(time.perf_counter() - t0)}; nothing of it kept")
        raise
    rec.wall_time_s = time.perf_counter() - t0
    if failure is None:
        display.end_stage(f"{label}: done in {format_seconds(rec.wall_time_s)} -> {out / stage.name}")
        return
    _raise_failure(failure, stage, display, label, rec, log_path)


def _run_captured(job: StageJob, display: ProgressDisplay, log_path: Path, t0: float) -> Exception | None:
    """Run the stage with its output in its log; the error it failed with, if any (its
    traceback goes to the log, where the tail shown on the terminal comes from)."""
    with _capture_output(log_path) as log:
        options = StageOptions(fast=job.fast, inputs=job.inputs, on_progress=_LoggedProgress(display, log))
        try:
            _write_result(job, options, log, t0)
        except Exception as exc:
            if interrupted():  # a solver turned the user's Ctrl-C into its own error
                raise KeyboardInterrupt from exc
            traceback.print_exc()
            return exc
    return None


def _write_result(job: StageJob, options: StageOptions, log: TextIO, t0: float) -> None:
    """Call the stage function into a temporary folder that becomes ``out/<stage>/`` with
    its summary and cache record (:data:`~spreadsim.chain.cache.STAGE_META`) only if all
    of it was written."""
    stage, scenario, fast, inputs, rec, code = job.stage, job.scenario, job.fast, job.inputs, job.rec, job.code
    function = stage.load()
    with atomic_output_dir(job.out / stage.name, command=stage.name, lock=False) as folder:
        with dependencies.recording() as used:
            summary = function(scenario, folder, options)
        if not isinstance(summary, dict):
            raise SpreadsimError(f"stage function returned {type(summary).__name__}, not a summary dict")
        summary = dict(summary)
        summary.setdefault("provenance", provenance(scenario, stage=stage.name))
        summary["wall_time_s"] = time.perf_counter() - t0  # the whole stage: the one wall time of its summary
        summary["inputs"] = {
            name: {"from": inputs.origin(name), "sha256": digest} for name, digest in sorted(inputs.used.items())
        }
        mark_summary(summary, where=stage.name)  # status, failed_checks: the chain judges them
        write_summary(folder, summary)
        _log_outcome(log, summary)
        log.write(f"finished in {summary['wall_time_s']:.2f} s\n")
        reads, files, consumed = used.minimal_keys(), sorted(used.files), sorted(inputs.used)
        rec.key = stage_key(stage, scenario, fast, reads, files, consumed, inputs, code)
        meta = {
            "stage": stage.name,
            "key": rec.key,
            "fast": fast,
            "wall_time_s": time.perf_counter() - t0,
            "finished_utc": _utc_now(),
            "log": f"logs/{stage.name}.log",
            "code": code,
            "reads": reads,
            "files": used.files,
            "consumed": {n: inputs.used[n] for n in consumed},
        }
        (folder / STAGE_META).write_text(json.dumps(meta, indent=1, sort_keys=True) + "\n", encoding="utf-8")


def _raise_failure(
    failure: Exception, stage: Stage, display: ProgressDisplay, label: str, rec: StageRecord, log_path: Path
) -> NoReturn:
    """Record the failure, end the progress line with it and raise it as the chain's error:
    a bad input as the :class:`ScenarioError` it is (exit code 2), anything else as a
    :class:`StageError` with the tail of the stage log."""
    rec.status = "failed"
    if isinstance(failure, ScenarioError):
        rec.message = f"bad input: {failure}"
        display.end_stage(f"{label}: FAILED after {format_seconds(rec.wall_time_s)}: {rec.message}")
        raise ScenarioError(failure.key, f"{failure.message} (stage {stage.name})") from failure
    if isinstance(failure, StageError):  # raised by the stage itself, with its solver's log tail
        reason, tail = failure.reason, failure.log_tail or log_tail(log_path)
    else:
        reason = str(failure) if isinstance(failure, SpreadsimError) else f"{type(failure).__name__}: {failure}"
        tail = log_tail(log_path)
    rec.message = reason.splitlines()[0] if reason else type(failure).__name__
    display.end_stage(f"{label}: FAILED after {format_seconds(rec.wall_time_s)} (log: {log_path})")
    raise StageError(stage.name, rec.message, tail) from failure
