"""The chain master of ``spreadsim run``: stage order, result cache, logs, progress.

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
values is reused; ``force`` re-runs it. Each stage's output (Python and subprocess,
stdout and stderr, the ``spreadsim`` log records from INFO up: solver summaries,
warnings) goes to ``OUT/logs/<stage>.log``, with a progress line every 10 % and, at the
end, the stage's checks and the values its fast mode changed; the terminal shows one
progress line for the whole chain.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import io
import json
import os
import shutil
import sys
import threading
import time
import traceback
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, TextIO

from .. import __version__, dependencies
from ..artifacts import Artifact, StageInputs
from .cache import STAGE_META, code_fingerprint, import_closure, is_current, stage_key, stored_meta, versions
from ..errors import SpreadsimError, StageError, UsageError
from ..interrupts import handling_interrupts, interrupted
from ..results import atomic_output_dir, check_output_folder, clean_stale_partials, folder_lock, provenance, read_summary, to_jsonable, write_summary
from ..scenario import Scenario, ScenarioError
from ..artifacts import StageOptions
from .registry import Stage

__all__ = [
    "StageRecord",
    "ChainResult",
    "order_stages",
    "code_fingerprint",
    "import_closure",
    "stage_key",
    "stored_meta",
    "is_current",
    "run_chain",
    "ProgressDisplay",
    "versions",
    "STAGE_META",
]

LOG_TAIL_LINES = 25


# --------------------------------------------------------------------------- records
@dataclass
class StageRecord:
    """What happened to one stage in one ``spreadsim run``.

    ``status`` is ``"ran"``, ``"cached"`` (reused), ``"kept"`` (not selected, a current
    earlier result exists), ``"skipped"``, ``"not run"``, ``"failed"`` or ``"interrupted"``.
    """

    name: str
    status: str
    key: str
    description: str = ""
    wall_time_s: float | None = None
    message: str = ""
    log: str | None = None


@dataclass
class ChainResult:
    """Outcome of :func:`run_chain`."""

    out: Path
    status: str
    records: list[StageRecord]
    wall_time_s: float
    summary_path: Path
    report_path: Path | None = None
    error: StageError | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def record(self, name: str) -> StageRecord:
        """The record of stage ``name``."""
        return next(r for r in self.records if r.name == name)


# --------------------------------------------------------------------------- order and keys
def order_stages(stages: Sequence[Stage]) -> list[Stage]:
    """Stages in dependency order (declaration order where free).

    Raises
    ------
    SpreadsimError
        For duplicate names, an ``after``/``uses`` naming no stage, or a dependency cycle.
    """
    names = [s.name for s in stages]
    if len(set(names)) != len(names):
        raise SpreadsimError(f"duplicate stage names in the chain: {names}")
    for s in stages:
        for up in s.upstream:
            if up not in names:
                raise SpreadsimError(f"stage {s.name!r} runs after {up!r}, which is no stage ({', '.join(names)})")
    done: list[Stage] = []
    left = list(stages)
    while left:
        ready = next((s for s in left if all(u in {d.name for d in done} for u in s.upstream)), None)
        if ready is None:
            raise SpreadsimError(f"dependency cycle among stages {[s.name for s in left]}")
        done.append(ready)
        left.remove(ready)
    return done


# --------------------------------------------------------------------------- progress
def _fmt_s(seconds: float | None) -> str:
    if seconds is None:
        return "?"
    seconds = max(0.0, seconds)
    if seconds < 60:
        return f"{seconds:.0f} s"
    m, s = divmod(int(round(seconds)), 60)
    if m < 60:
        return f"{m} min {s:02d} s"
    h, m = divmod(m, 60)
    return f"{h} h {m:02d} min"


class ProgressDisplay:
    """One progress line for the whole chain: stage, its progress, elapsed time and ETA.

    On a terminal the line is redrawn twice a second; otherwise (logs, CI) a line is
    printed when a stage starts and ends, and at most every ``interval`` seconds between.

    Parameters
    ----------
    stream
        Where to write (the terminal's stderr).
    estimates
        Expected wall time [s] of each stage that will run, for the ETA.
    tty
        Redraw in place; default: ``stream.isatty()``.
    """

    def __init__(self, stream: TextIO, estimates: Mapping[str, float], tty: bool | None = None, interval: float = 15.0) -> None:
        self.stream = stream
        self.estimates = dict(estimates)
        self.tty = bool(stream.isatty()) if tty is None else tty
        self.interval = interval
        self._lock = threading.Lock()
        self._stage: str | None = None
        self._label = ""
        self._t_stage = 0.0
        self._t_chain = time.perf_counter()
        self._done: tuple[float, float, str] | None = None
        self._remaining: list[str] = list(estimates)
        self._last_print = 0.0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # ---------------------------------------------------------------- public
    def start_stage(self, name: str, label: str) -> None:
        """A stage begins (``label``: e.g. ``"[3/6] slosh"``)."""
        with self._lock:
            self._stage, self._label, self._done = name, label, None
            self._t_stage = time.perf_counter()
        self._write(self._line(), final=not self.tty)
        if self.tty and self._thread is None:
            self._thread = threading.Thread(target=self._tick, name="spreadsim-progress", daemon=True)
            self._thread.start()

    def update(self, done: float, total: float, unit: str) -> None:
        """Progress of the running stage (thread-safe, cheap; the stage may call it often)."""
        with self._lock:
            self._done = (done, total, unit)
        if not self.tty and time.perf_counter() - self._last_print >= self.interval:
            self._write(self._line(), final=True)

    def end_stage(self, text: str) -> None:
        """The running stage ended; ``text`` is its final line."""
        with self._lock:
            if self._stage in self._remaining:
                self._remaining.remove(self._stage)
            self._stage = None
        self._write(text, final=True)

    def message(self, text: str) -> None:
        """A line outside any stage (cache hits, skips)."""
        self._write(text, final=True)

    def close(self) -> None:
        """Stop redrawing."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2)
            self._thread = None

    def eta(self) -> tuple[float | None, float | None]:
        """Estimated remaining time of the running stage and of the whole chain [s]."""
        with self._lock:
            return self._eta_locked()

    # ---------------------------------------------------------------- internals
    def _eta_locked(self) -> tuple[float | None, float | None]:
        elapsed = time.perf_counter() - self._t_stage
        stage_left: float | None = None
        if self._stage is not None:
            frac = None
            if self._done is not None and self._done[1] > 0:
                frac = min(1.0, max(0.0, self._done[0] / self._done[1]))
            expected = self.estimates.get(self._stage)
            if frac is not None and frac > 0.02:
                stage_left = elapsed * (1.0 - frac) / frac
            elif expected is not None:
                stage_left = max(expected - elapsed, 0.1 * expected)
        later = [self.estimates.get(n) for n in self._remaining if n != self._stage]
        if stage_left is None or any(v is None for v in later):
            return stage_left, None
        return stage_left, stage_left + sum(v for v in later if v is not None)

    def _line(self) -> str:
        with self._lock:
            if self._stage is None:
                return ""
            parts = [self._label]
            if self._done is not None:
                done, total, unit = self._done
                pct = 100.0 * done / total if total > 0 else 0.0
                parts.append(f"{done:.4g}/{total:.4g} {unit} ({pct:.0f} %)")
            parts.append(f"{_fmt_s(time.perf_counter() - self._t_stage)} elapsed")
            stage_left, total_left = self._eta_locked()
            parts.append(f"ETA stage {_fmt_s(stage_left)}, chain {_fmt_s(total_left)}")
            return "  ".join(parts)

    def _write(self, text: str, final: bool) -> None:
        with self._lock:
            self._last_print = time.perf_counter()
            if self.tty:
                self.stream.write("\r\x1b[2K" + text + ("\n" if final else ""))
            elif text:
                self.stream.write(text + "\n")
            self.stream.flush()

    def _tick(self) -> None:
        while not self._stop.wait(0.5):
            if self._stage is not None:
                self._write(self._line(), final=False)


# --------------------------------------------------------------------------- logs
#: Format of the ``spreadsim`` log records in a stage log.
LOG_FORMAT = "%(asctime)s %(levelname)s %(name)s: %(message)s"


@contextlib.contextmanager
def _stage_logging(log: TextIO) -> Iterator[None]:
    """Route the ``spreadsim`` loggers' records from INFO up into the stage log ``log``
    (the stages' solver summaries and progress messages; warnings and errors), in place
    of the handlers configured for the terminal, which would print the WARNINGs only."""
    import logging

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

    def __init__(self, display: ProgressDisplay, log: TextIO | None = None, step: float = 0.1, interval: float = 30.0) -> None:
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
            if not (frac >= 1.0 > self._last_frac or frac - self._last_frac >= self.step or now - self._last_t >= self.interval):
                return
            self._last_frac, self._last_t = frac, now
            with contextlib.suppress(OSError, ValueError):
                self.log.write(f"progress: {done:.4g} / {total:.4g} {unit} ({100 * frac:.0f} %), {_fmt_s(now - self._t0)} elapsed\n")


def _log_outcome(log: TextIO, summary: Mapping[str, Any]) -> None:
    """The stage's checks and the values its fast mode changed, at the end of its log."""
    from ..checks import verdict_counts

    checks = [c for c in summary.get("checks") or [] if isinstance(c, dict)]
    if checks:
        n = verdict_counts(checks)
        log.write(f"checks: {n['pass']} pass, {n['fail']} fail, {n['info']} for information\n")
        for c in checks:
            ref = "" if c.get("reference") is None else f" against {c['reference']:.6g}"
            value = "–" if c.get("value") is None else f"{c['value']:.6g}"
            log.write(f"  {c.get('verdict', 'info'):4s}  {c.get('quantity')}: {value}{ref} {c.get('unit', '')}".rstrip() + "\n")
    changes = summary.get("fast_changes") or {}
    if changes:
        log.write("fast mode (--fast) used instead of the scenario's values: "
                  + "; ".join(f"{k} {v[0]} -> {v[1]}" for k, v in changes.items()) + "\n")


def log_tail(path: Path, lines: int = LOG_TAIL_LINES) -> str:
    """The last ``lines`` lines of a log file (carriage-return progress collapsed)."""
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""
    rows = [row.rsplit("\r", 1)[-1] for row in text.splitlines()]
    return "\n".join(rows[-lines:])


def _load_timings(out: Path) -> dict[str, float]:
    try:
        return {k: float(v) for k, v in json.loads((out / "logs" / "timings.json").read_text()).items()}
    except (OSError, ValueError, AttributeError):
        return {}


def _clean_partials(out: Path, names: Sequence[str]) -> None:
    """Remove temporary folders of stages killed mid-way (only under the run lock)."""
    for name in names:
        clean_stale_partials(out / name)


def _artifacts_of(stage: Stage, folder: Path) -> dict[str, Artifact]:
    """The artifacts a finished ``stage`` result in ``folder`` offers (files that exist)."""
    return {f"{stage.name}.{name}": Artifact(f"{stage.name}.{name}", folder / rel, f"stage {stage.name}")
            for name, rel in stage.produces.items() if (folder / rel).is_file()}


# --------------------------------------------------------------------------- the chain
def run_chain(
    scenario: Scenario,
    out: str | Path,
    *,
    fast: bool = False,
    only: Sequence[str] = (),
    skip: Sequence[str] = (),
    force: bool = False,
    stages: Sequence[Stage] | None = None,
    stream: TextIO | None = None,
    tty: bool | None = None,
    report: bool = True,
    quiet: bool = False,
) -> ChainResult:
    """Run the chain on ``scenario`` into ``out``, reusing current results.

    Parameters
    ----------
    scenario
        Validated scenario.
    out
        Output folder; stage ``s`` writes ``out/s/``, its log ``out/logs/s.log``. Files
        in ``out`` that the chain does not write are kept; a folder ``out/s`` that is no
        result of stage ``s`` is refused before anything runs.
    fast
        Coarse meshes and short times (part of the cache key).
    only, skip
        Stage names to run exclusively / to leave out. A stage whose needed upstream
        result (``Stage.after``) is neither produced in this run nor present and current
        in ``out`` is skipped (or, if named in ``only``, an error).
    force
        Re-run the selected stages even if a current result exists.
    stages
        The chain; default :data:`spreadsim.chain.registry.STAGES`.
    stream
        Progress output; default standard error.
    report
        Write ``out/report.html`` at the end (also after a failure).
    quiet
        No progress display (a report that cannot be written is still said on ``stream``).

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

    Examples
    --------
    >>> import tempfile, spreadsim
    >>> with tempfile.TemporaryDirectory() as out:
    ...     chain = spreadsim.run_chain(spreadsim.load_scenario(None), out, only=["simulate_rigid5"], report=False, quiet=True)
    >>> [r.name for r in chain.records if r.status == "ran"]
    ['simulate_rigid5']
    """
    from . import registry as stages_module

    chain = order_stages(stages_module.STAGES if stages is None else stages)
    names = [s.name for s in chain]
    for n in (*only, *skip):
        if n not in names:
            raise SpreadsimError(f"unknown stage {n!r}; the stages are: {', '.join(names)}")
    out = check_output_folder(out, "run", force=True)  # run keeps the files it did not write
    selected = {n for n in names if (not only or n in only) and n not in skip}
    for stage in chain:  # a stage folder that holds somebody's files stops the run before anything runs
        if stage.name in selected:
            check_output_folder(out / stage.name, stage.name)
    own_stream = None
    with folder_lock(out), handling_interrupts():
        out.mkdir(parents=True, exist_ok=True)
        (out / "logs").mkdir(exist_ok=True)
        if stream is None:  # a duplicate of the terminal's stderr: fd 2 itself goes to the stage logs
            try:
                own_stream = stream = open(os.dup(sys.stderr.fileno()), "w", buffering=1, encoding="utf-8", errors="replace")
            except (AttributeError, OSError, ValueError):  # no real file descriptor (e.g. captured)
                stream = sys.stderr
        try:
            return _run_locked(chain, scenario, out, fast, only, skip, selected, force, stream, tty, report, quiet)
        finally:
            if own_stream is not None:
                own_stream.close()


def _run_locked(chain: Sequence[Stage], scenario: Scenario, out: Path, fast: bool, only: Sequence[str], skip: Sequence[str],
                selected: set[str], force: bool, stream: TextIO, tty: bool | None, report: bool, quiet: bool = False) -> ChainResult:
    t_chain = time.perf_counter()
    started = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    _clean_partials(out, [s.name for s in chain])
    codes = {stage.name: code_fingerprint(stage) for stage in chain}  # the source does not change during a run
    (out / "scenario.json").write_text(json.dumps(scenario.to_dict(record=False), indent=1, sort_keys=True) + "\n", encoding="utf-8")
    # until the chain ends, OUT says that a run is writing it (a killed run leaves this behind)
    _write_chain_summary(out, scenario, chain, [], "running", fast, started, 0.0, None)
    # first estimate of what runs (for the ETA): a stage runs if its result is not current
    # with the artifacts there now, or an upstream stage runs
    available: dict[str, Artifact] = {}
    will_run: set[str] = set()
    for stage in chain:
        inputs = _inputs_for(stage, available)
        current = is_current(stage, out / stage.name, scenario, fast, inputs, codes[stage.name])
        if stage.name in selected and (force or not current or any(u in will_run for u in stage.upstream)):
            will_run.add(stage.name)
        if current or stage.name in will_run:
            available.update(_artifacts_of(stage, out / stage.name))
    timings = _load_timings(out)
    mode = "fast" if fast else "full"
    estimates: dict[str, float] = {}
    for stage in chain:
        if stage.name in will_run:
            est = timings.get(f"{stage.name}:{mode}")
            if est is None and stage.estimate_s is not None:
                est = stage.estimate_s[0 if fast else 1]
            estimates[stage.name] = est if est is not None else 30.0
    display = ProgressDisplay(io.StringIO() if quiet else stream, estimates, tty=False if quiet else tty)  # quiet: no progress lines
    records: list[StageRecord] = []
    error: StageError | None = None
    status = "complete"
    n_run, k_run = len(will_run), 0
    available = {}
    done: dict[str, str] = {}  # stage -> its status in this run
    try:
        for stage in chain:
            inputs = _inputs_for(stage, available)
            folder = out / stage.name
            current = is_current(stage, folder, scenario, fast, inputs, codes[stage.name])
            missing = [u for u in stage.after if done.get(u) not in ("ran", "cached", "kept")]
            rec = StageRecord(stage.name, "", "", stage.description)
            records.append(rec)
            if stage.name not in selected:
                why = "--skip" if stage.name in skip else "not in --only"
                rec.status, rec.message = ("kept", f"{why}; current result kept") if current else ("skipped", why)
                if why != "not in --only" and not current:
                    display.message(f"[skipped] {stage.name}: {why}")
            elif missing:
                why = ", ".join(f"{u} ({done.get(u, 'not run')})" for u in missing)
                if only and stage.name in only:
                    raise SpreadsimError(
                        f"stage {stage.name!r} needs the results of {why}, and {out} has none matching this scenario; "
                        f"add --only {' --only '.join(missing)}"
                    )
                rec.status, rec.message = "skipped", f"needs {why}"
                display.message(f"[skipped] {stage.name}: {rec.message}")
            elif current and not force:
                meta = stored_meta(folder) or {}
                rec.status, rec.message = "cached", "inputs unchanged"
                rec.key, rec.wall_time_s, rec.log = str(meta.get("key", "")), meta.get("wall_time_s"), meta.get("log")
                display.message(f"[cached] {stage.name}: result reused ({folder}, computed in {_fmt_s(rec.wall_time_s)})")
            else:
                k_run += 1
                rec.status, rec.message = "ran", ("forced" if current else "inputs changed or no result")
                rec.log = f"logs/{stage.name}.log"
                _run_one(stage, scenario, out, fast, inputs, display, f"[{k_run}/{max(n_run, k_run)}] {stage.name}", rec, codes[stage.name])
                timings[f"{stage.name}:{mode}"] = float(rec.wall_time_s or 0.0)
                (out / "logs" / "timings.json").write_text(json.dumps(timings, indent=1, sort_keys=True) + "\n")
            if rec.status in ("ran", "cached", "kept"):
                if not rec.key:
                    rec.key = str((stored_meta(folder) or {}).get("key", ""))
                available.update(_artifacts_of(stage, folder))
            done[stage.name] = rec.status
    except StageError as exc:
        error, status = exc, "failed"
    except ScenarioError:
        status = "failed"
        raise
    except KeyboardInterrupt:
        status = "interrupted"
        if records:
            records[-1].status = "interrupted"
            records[-1].message = "interrupted; its partial output was removed"
        raise
    finally:
        display.close()
        for stage in chain:  # stages after a failure
            if stage.name not in {r.name for r in records}:
                meta = stored_meta(out / stage.name)
                records.append(StageRecord(stage.name, "not run", "", stage.description,
                                           message=f"chain stopped ({status})" + ("; an earlier result is in its folder" if meta else "")))
        wall = time.perf_counter() - t_chain
        summary_path = _write_chain_summary(out, scenario, chain, records, status, fast, started, wall, error)
        report_path = _build_report_safely(out, stream) if report else None
    result = ChainResult(out, status, records, wall, summary_path, report_path, error)
    if error is not None:
        raise error
    return result


def _inputs_for(stage: Stage, available: Mapping[str, Artifact]) -> StageInputs:
    """The artifacts of ``stage``'s upstream stages among ``available``."""
    ups = set(stage.upstream)
    return StageInputs({name: art for name, art in available.items() if name.split(".", 1)[0] in ups})


def _run_one(stage: Stage, scenario: Scenario, out: Path, fast: bool, inputs: StageInputs,
             display: ProgressDisplay, label: str, rec: StageRecord, code: str) -> None:
    log_path = out / "logs" / f"{stage.name}.log"
    log_path.write_text(
        f"# spreadsim {__version__} stage {stage.name} ({stage.description})\n"
        f"# started {_dt.datetime.now(_dt.timezone.utc).isoformat(timespec='seconds')}, fast={fast}, "
        f"inputs: {', '.join(f'{n} ({a.path})' for n, a in inputs.available.items()) or 'none'}\n",
        encoding="utf-8",
    )
    display.start_stage(stage.name, label)
    t0 = time.perf_counter()
    failure: BaseException | None = None
    try:
        with _capture_output(log_path) as log:
            options = StageOptions(fast=fast, progress=False, inputs=inputs, on_progress=_LoggedProgress(display, log))
            try:
                function = stage.load()
                with atomic_output_dir(out / stage.name, command=stage.name, lock=False) as folder:
                    with dependencies.recording() as used:
                        summary = function(scenario, folder, options)
                    if not isinstance(summary, dict):
                        raise SpreadsimError(f"stage function returned {type(summary).__name__}, not a summary dict")
                    summary = dict(summary)
                    summary.setdefault("provenance", provenance(scenario, stage=stage.name))
                    summary["wall_time_s"] = time.perf_counter() - t0  # the whole stage: the one wall time of its summary
                    summary["inputs"] = {name: {"from": inputs.origin(name), "sha256": digest} for name, digest in sorted(inputs.used.items())}
                    write_summary(folder, summary)
                    _log_outcome(log, summary)
                    log.write(f"finished in {summary['wall_time_s']:.2f} s\n")
                    reads, files, consumed = used.minimal_keys(), sorted(used.files), sorted(inputs.used)
                    rec.key = stage_key(stage, scenario, fast, reads, files, consumed, inputs, code)
                    meta = {"stage": stage.name, "key": rec.key, "fast": fast, "wall_time_s": time.perf_counter() - t0,
                            "finished_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                            "log": f"logs/{stage.name}.log", "code": code, "reads": reads, "files": used.files,
                            "consumed": {n: inputs.used[n] for n in consumed}}
                    (folder / STAGE_META).write_text(json.dumps(meta, indent=1, sort_keys=True) + "\n", encoding="utf-8")
            except Exception as exc:
                if interrupted():  # a solver turned the user's Ctrl-C into its own error
                    raise KeyboardInterrupt from exc
                traceback.print_exc()
                failure = exc
    except KeyboardInterrupt:
        display.end_stage(f"{label}: interrupted after {_fmt_s(time.perf_counter() - t0)}; nothing of it kept")
        raise
    rec.wall_time_s = time.perf_counter() - t0
    if failure is None:
        display.end_stage(f"{label}: done in {_fmt_s(rec.wall_time_s)} -> {out / stage.name}")
        return
    rec.status = "failed"
    if isinstance(failure, ScenarioError):
        rec.message = f"bad input: {failure}"
        display.end_stage(f"{label}: FAILED after {_fmt_s(rec.wall_time_s)}: {rec.message}")
        raise ScenarioError(failure.key, f"{failure.message} (stage {stage.name})") from failure
    if isinstance(failure, StageError):  # raised by the stage itself, with its solver's log tail
        reason, tail = failure.reason, failure.log_tail or log_tail(log_path)
    else:
        reason = str(failure) if isinstance(failure, SpreadsimError) else f"{type(failure).__name__}: {failure}"
        tail = log_tail(log_path)
    rec.message = reason.splitlines()[0] if reason else type(failure).__name__
    display.end_stage(f"{label}: FAILED after {_fmt_s(rec.wall_time_s)} (log: {log_path})")
    raise StageError(stage.name, rec.message, tail) from failure


def _write_chain_summary(out: Path, scenario: Scenario, chain: Sequence[Stage], records: Sequence[StageRecord],
                         status: str, fast: bool, started: str, wall: float, error: StageError | None) -> Path:
    merged: dict[str, Any] = {}
    current = {r.name for r in records if r.status in ("ran", "cached", "kept")}
    for stage in chain:
        if stage.name in current:
            summary = read_summary(out / stage.name)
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


def _build_report_safely(out: Path, stream: TextIO) -> Path | None:
    from ..report import build_report

    try:
        return build_report(out)
    except Exception as exc:  # the report must not hide the chain's own outcome
        stream.write(f"report: could not write {out / 'report.html'}: {type(exc).__name__}: {exc}\n")
        (out / "logs" / "report.log").write_text(traceback.format_exc(), encoding="utf-8")
        return None
