"""The chain master of ``spreadsim run``: stage order, result cache, logs, progress.

Every stage of :data:`spreadsim.stages.STAGES` writes ``OUT/<stage>/`` through
:func:`spreadsim.results.atomic_output_dir`, so a folder either is a complete result
(``.complete`` marker, ``.stage.json`` with its cache key) or does not exist. The cache
key of a stage hashes

* the scenario values it reads (``Stage.reads``; the whole scenario if undeclared),
* the cache keys of its upstream stages (``Stage.after``), which in turn hash their
  inputs, so a change reaches every stage downstream of it,
* ``--fast``, the spreadsim version and the source of the stage's code.

A stage whose folder holds a result with the same key is reused; ``force`` re-runs it.
Each stage's output (Python and subprocess, stdout and stderr) goes to
``OUT/logs/<stage>.log``; the terminal shows one progress line for the whole chain.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import fcntl
import hashlib
import importlib.util
import io
import json
import os
import shutil
import signal
import sys
import threading
import time
import traceback
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, TextIO

from . import __version__
from .errors import SpreadsimError, StageError
from .results import atomic_output_dir, is_complete, provenance, read_summary, to_jsonable, write_summary
from .scenario import Scenario, ScenarioError
from .stages import Stage, StageOptions

__all__ = [
    "StageRecord",
    "ChainResult",
    "order_stages",
    "code_fingerprint",
    "scenario_subset",
    "stage_keys",
    "stored_key",
    "run_chain",
    "ProgressDisplay",
    "versions",
    "STAGE_META",
]

#: Per-stage metadata file inside a completed stage folder (cache key, timing).
STAGE_META = ".stage.json"
LOG_TAIL_LINES = 25
_PACKAGE_DIR = Path(__file__).resolve().parent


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
        For duplicate names, an ``after`` naming no stage, or a dependency cycle.
    """
    names = [s.name for s in stages]
    if len(set(names)) != len(names):
        raise SpreadsimError(f"duplicate stage names in the chain: {names}")
    for s in stages:
        for up in s.after:
            if up not in names:
                raise SpreadsimError(f"stage {s.name!r} runs after {up!r}, which is no stage ({', '.join(names)})")
    done: list[Stage] = []
    left = list(stages)
    while left:
        ready = next((s for s in left if all(u in {d.name for d in done} for u in s.after)), None)
        if ready is None:
            raise SpreadsimError(f"dependency cycle among stages {[s.name for s in left]}")
        done.append(ready)
        left.remove(ready)
    return done


def _module_files(module: str) -> list[Path]:
    """Source files of ``module``: a package's ``.py`` files, or the module's file."""
    if module == "spreadsim" or module.startswith("spreadsim."):
        base = _PACKAGE_DIR.joinpath(*module.split(".")[1:])
        if base.is_dir():
            return sorted(base.rglob("*.py"))
        file = base.with_suffix(".py")
        return [file] if file.is_file() else []
    spec = importlib.util.find_spec(module)
    if spec is None or spec.origin is None:
        return []
    origin = Path(spec.origin)
    if spec.submodule_search_locations:
        return sorted(origin.parent.rglob("*.py"))
    return [origin]


def code_fingerprint(stage: Stage) -> str:
    """Hash of the stage's source: the target module and ``stage.code``, or without
    ``stage.code`` the target's whole package (for a module directly in ``spreadsim``:
    the module)."""
    module = stage.target.split(":")[0]
    parts = module.split(".")
    if stage.code:
        modules: tuple[str, ...] = (module, *stage.code)
    else:
        modules = (".".join(parts[:2]) if parts[0] == "spreadsim" and len(parts) > 2 else module,)
    files: set[Path] = set()
    for m in modules:
        files.update(_module_files(m))
    h = hashlib.sha256()
    for f in sorted(files):
        h.update(str(f.relative_to(_PACKAGE_DIR) if f.is_relative_to(_PACKAGE_DIR) else f.name).encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def scenario_subset(scenario: Scenario, keys: Sequence[str] | None) -> dict[str, Any]:
    """The scenario values under dotted ``keys`` (``None``: the whole scenario).

    Raises
    ------
    SpreadsimError
        If a key names no scenario value (a typo in a stage's ``reads``).
    """
    data = scenario.to_dict()
    if keys is None:
        return data
    picked: dict[str, Any] = {}
    for key in keys:
        node: Any = data
        for part in key.split("."):
            if not isinstance(node, dict) or part not in node:
                raise SpreadsimError(f"stage reads {key!r}, which is not a scenario key")
            node = node[part]
        picked[key] = node
    return picked


def stage_keys(stages: Sequence[Stage], scenario: Scenario, fast: bool) -> dict[str, str]:
    """Cache key of every stage (``stages`` in dependency order)."""
    keys: dict[str, str] = {}
    for stage in stages:
        payload = {
            "stage": stage.name,
            "target": stage.target,
            "fast": bool(fast),
            "spreadsim": __version__,
            "code": code_fingerprint(stage),
            "scenario": scenario_subset(scenario, stage.scenario_keys(scenario)),
            "upstream": {u: keys[u] for u in stage.after},
        }
        blob = json.dumps(payload, sort_keys=True, separators=(",", ":")).encode()
        keys[stage.name] = hashlib.sha256(blob).hexdigest()[:20]
    return keys


def stored_key(folder: Path) -> str | None:
    """Cache key of the completed result in ``folder`` (None: no complete result)."""
    meta = folder / STAGE_META
    if not is_complete(folder) or not meta.is_file() or not (folder / "summary.json").is_file():
        return None
    try:
        return str(json.loads(meta.read_text(encoding="utf-8"))["key"])
    except (OSError, ValueError, KeyError):
        return None


def versions() -> dict[str, str]:
    """Versions of Python, spreadsim, the libraries of the chain and OpenFOAM."""
    from importlib import metadata
    import platform

    out = {"python": platform.python_version(), "spreadsim": __version__, "platform": platform.platform()}
    for dist in ("numpy", "scipy", "sympy", "numba", "matplotlib", "xarray", "pydantic", "gmsh", "scikit-fem", "meshio", "foamlib", "exudyn", "control"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            continue
    for candidate in ("/usr/lib/openfoam", "/opt/openfoam"):
        p = Path(candidate)
        if p.is_dir():
            found = sorted(x.name for x in p.iterdir() if x.name.startswith("openfoam"))
            if found:
                out["openfoam"] = found[-1]
                break
    return out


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
@contextlib.contextmanager
def _capture_output(log_path: Path) -> Iterator[TextIO]:
    """Send stdout and stderr, Python's and the file descriptors', to ``log_path``."""
    sys.stdout.flush()
    sys.stderr.flush()
    fd = os.open(log_path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    saved = (os.dup(1), os.dup(2))
    log = io.TextIOWrapper(io.FileIO(os.dup(fd), "w"), encoding="utf-8", errors="replace", line_buffering=True)
    try:
        os.dup2(fd, 1)
        os.dup2(fd, 2)
        with contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
            yield log
    finally:
        with contextlib.suppress(OSError, ValueError):
            log.flush()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for f in (*saved, fd):
            os.close(f)
        log.close()


def log_tail(path: Path, lines: int = LOG_TAIL_LINES) -> str:
    """The last ``lines`` lines of a log file (carriage-return progress collapsed)."""
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""
    rows = [row.rsplit("\r", 1)[-1] for row in text.splitlines()]
    return "\n".join(rows[-lines:])


def _terminated(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """Treat SIGTERM like Ctrl-C while the chain runs, so the running stage cleans up."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def _lock(out: Path) -> Iterator[None]:
    handle = open(out / ".lock", "w")
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise SpreadsimError(f"another spreadsim run is writing {out}; wait for it or choose another -o folder") from None
        yield
    finally:
        handle.close()


def _clean_partials(out: Path, names: Sequence[str]) -> None:
    """Remove temporary folders of stages killed mid-way (only under the run lock)."""
    for name in names:
        for tmp in list(out.glob(f".{name}.partial-*")) + list(out.glob(f".{name}.old-*")):
            shutil.rmtree(tmp, ignore_errors=True)


def _load_timings(out: Path) -> dict[str, float]:
    try:
        return {k: float(v) for k, v in json.loads((out / "logs" / "timings.json").read_text()).items()}
    except (OSError, ValueError, AttributeError):
        return {}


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
) -> ChainResult:
    """Run the chain on ``scenario`` into ``out``, reusing current results.

    Parameters
    ----------
    scenario
        Validated scenario.
    out
        Output folder; stage ``s`` writes ``out/s/``, its log ``out/logs/s.log``.
    fast
        Coarse meshes and short times (part of the cache key).
    only, skip
        Stage names to run exclusively / to leave out. A stage whose upstream result is
        neither produced in this run nor present and current in ``out`` is skipped
        (or, if named in ``only``, an error).
    force
        Re-run the selected stages even if a current result exists.
    stages
        The chain; default :data:`spreadsim.stages.STAGES`.
    stream
        Progress output; default standard error.
    report
        Write ``out/report.html`` at the end (also after a failure).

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
    """
    from . import stages as stages_module

    chain = order_stages(stages_module.STAGES if stages is None else stages)
    names = [s.name for s in chain]
    for n in (*only, *skip):
        if n not in names:
            raise SpreadsimError(f"unknown stage {n!r}; the stages are: {', '.join(names)}")
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    (out / "logs").mkdir(exist_ok=True)
    own_stream = None
    if stream is None:  # a duplicate of the terminal's stderr: fd 2 itself goes to the stage logs
        try:
            own_stream = stream = open(os.dup(sys.stderr.fileno()), "w", buffering=1, encoding="utf-8", errors="replace")
        except (AttributeError, OSError, ValueError):  # no real file descriptor (e.g. captured)
            stream = sys.stderr
    t_chain = time.perf_counter()
    started = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    with _lock(out), _sigterm_as_interrupt():
        _clean_partials(out, names)
        keys = stage_keys(chain, scenario, fast)
        (out / "scenario.json").write_text(json.dumps(scenario.to_dict(), indent=1, sort_keys=True) + "\n", encoding="utf-8")
        selected = {n for n in names if (not only or n in only) and n not in skip}
        # plan: what runs, what is reused, what cannot run
        plan: dict[str, tuple[str, str]] = {}
        for stage in chain:
            current = stored_key(out / stage.name) == keys[stage.name]
            missing = [u for u in stage.after if plan[u][0] not in ("run", "cached", "kept")]
            if stage.name not in selected:
                why = "--skip" if stage.name in skip else "not in --only"
                plan[stage.name] = ("kept", f"{why}; current result kept") if current else ("skipped", why)
            elif missing:
                why = ", ".join(f"{u} ({plan[u][0]})" for u in missing)
                if only and stage.name in only:
                    raise SpreadsimError(
                        f"stage {stage.name!r} needs the results of {why}, and {out} has none matching this scenario; "
                        f"add --only {' --only '.join(missing)}"
                    )
                plan[stage.name] = ("skipped", f"needs {why}")
            elif current and not force:
                plan[stage.name] = ("cached", "inputs unchanged")
            else:
                plan[stage.name] = ("run", "forced" if current else "inputs changed or no result")
        timings = _load_timings(out)
        mode = "fast" if fast else "full"
        estimates: dict[str, float] = {}
        for stage in chain:
            if plan[stage.name][0] == "run":
                est = timings.get(f"{stage.name}:{mode}")
                if est is None and stage.estimate_s is not None:
                    est = stage.estimate_s[0 if fast else 1]
                estimates[stage.name] = est if est is not None else 30.0
        display = ProgressDisplay(stream, estimates, tty=tty)
        records: list[StageRecord] = []
        error: StageError | None = None
        status = "complete"
        n_run = sum(1 for v in plan.values() if v[0] == "run")
        k_run = 0
        try:
            for stage in chain:
                action, why = plan[stage.name]
                rec = StageRecord(stage.name, action if action != "run" else "ran", keys[stage.name], stage.description, message=why)
                records.append(rec)
                if action != "run":
                    if action == "cached":
                        meta = json.loads((out / stage.name / STAGE_META).read_text(encoding="utf-8"))
                        rec.wall_time_s = meta.get("wall_time_s")
                        rec.log = meta.get("log")
                        display.message(f"[cached] {stage.name}: result reused ({out / stage.name}, computed in {_fmt_s(rec.wall_time_s)})")
                    elif action == "skipped" and why != "not in --only":
                        display.message(f"[skipped] {stage.name}: {why}")
                    continue
                k_run += 1
                rec.log = f"logs/{stage.name}.log"
                _run_one(stage, scenario, out, fast, keys, display, f"[{k_run}/{n_run}] {stage.name}", rec)
                timings[f"{stage.name}:{mode}"] = float(rec.wall_time_s or 0.0)
                (out / "logs" / "timings.json").write_text(json.dumps(timings, indent=1, sort_keys=True) + "\n")
        except StageError as exc:
            error, status = exc, "failed"
        except ScenarioError:
            status = "failed"
            raise
        except KeyboardInterrupt:
            status = "interrupted"
            records[-1].status = "interrupted"
            records[-1].message = "interrupted; its partial output was removed"
            raise
        finally:
            display.close()
            for stage in chain:  # stages after a failure
                if stage.name not in {r.name for r in records}:
                    current = stored_key(out / stage.name) == keys[stage.name]
                    records.append(StageRecord(stage.name, "kept" if current else "not run", keys[stage.name], stage.description,
                                               message=f"chain stopped ({status})"))
            wall = time.perf_counter() - t_chain
            summary_path = _write_chain_summary(out, scenario, chain, keys, records, status, fast, started, wall, error)
            report_path = None
            if report and status != "interrupted":
                report_path = _build_report_safely(out, stream)
            if own_stream is not None:
                own_stream.close()
        result = ChainResult(out, status, records, wall, summary_path, report_path, error)
        if error is not None:
            raise error
        return result


def _run_one(stage: Stage, scenario: Scenario, out: Path, fast: bool, keys: Mapping[str, str],
             display: ProgressDisplay, label: str, rec: StageRecord) -> None:
    log_path = out / "logs" / f"{stage.name}.log"
    log_path.write_text(
        f"# spreadsim {__version__} stage {stage.name} ({stage.description})\n"
        f"# started {_dt.datetime.now(_dt.timezone.utc).isoformat(timespec='seconds')}, key {keys[stage.name]}, fast={fast}\n",
        encoding="utf-8",
    )
    display.start_stage(stage.name, label)
    t0 = time.perf_counter()
    options = StageOptions(fast=fast, progress=False, inputs={u: out / u for u in stage.after}, on_progress=display.update)
    failure: BaseException | None = None
    try:
        with _capture_output(log_path):
            try:
                function = stage.load()
                with atomic_output_dir(out / stage.name) as folder:
                    summary = function(scenario, folder, options)
                    if not isinstance(summary, dict):
                        raise SpreadsimError(f"stage function returned {type(summary).__name__}, not a summary dict")
                    summary = dict(summary)
                    summary.setdefault("provenance", provenance(scenario, stage=stage.name))
                    summary["stage_wall_time_s"] = time.perf_counter() - t0
                    write_summary(folder, summary)
                    meta = {"stage": stage.name, "key": keys[stage.name], "fast": fast, "wall_time_s": time.perf_counter() - t0,
                            "finished_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                            "log": f"logs/{stage.name}.log", "upstream": {u: keys[u] for u in stage.after}}
                    (folder / STAGE_META).write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
            except Exception as exc:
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


def _write_chain_summary(out: Path, scenario: Scenario, chain: Sequence[Stage], keys: Mapping[str, str],
                         records: Sequence[StageRecord], status: str, fast: bool, started: str, wall: float,
                         error: StageError | None) -> Path:
    merged: dict[str, Any] = {}
    for stage in chain:
        folder = out / stage.name
        if stored_key(folder) == keys[stage.name]:
            summary = read_summary(folder)
            summary.pop("provenance", None)
            merged[stage.name] = summary
    doc = {
        "status": status,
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
    from .report import build_report

    try:
        return build_report(out)
    except Exception as exc:  # the report must not hide the chain's own outcome
        stream.write(f"report: could not write {out / 'report.html'}: {type(exc).__name__}: {exc}\n")
        (out / "logs" / "report.log").write_text(traceback.format_exc(), encoding="utf-8")
        return None
