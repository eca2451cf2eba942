"""Run an OpenFOAM case: find the installation, run utilities and the solver.

The solver runs as a child process whose log is streamed into ``log.<application>``
and parsed line by line for the simulated time (progress: ``progress(t, t_end, "s
simulated")``, a :data:`~spreadsim.artifacts.ProgressCallback`) and the Courant number
(divergence). Failures raise :class:`spreadsim.errors.StageError` with the tail of
the log: OpenFOAM missing (:class:`OpenFOAMNotFound`), a diverging run
(:class:`SolverDiverged`: Courant blow-up, NaN, floating-point trap), a killed run
(:class:`SolverKilled`) and any other non-zero exit.

foamlib can run cases too, but its progress reporting re-reads ``controlDict`` on
every log line; streaming the log here costs nothing and gives the failure kinds.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from spreadsim.artifacts import ProgressCallback
from spreadsim.errors import StageError

__all__ = [
    "OpenFOAMNotFound",
    "SolverDiverged",
    "SolverKilled",
    "RunInfo",
    "openfoam_environment",
    "check_openfoam",
    "run_utility",
    "run_solver",
    "log_tail",
    "progress_printer",
]

STAGE = "slosh"
#: The unit of the solver's progress: simulated time.
PROGRESS_UNIT = "s simulated"
#: Courant number above which a run counts as diverged.
COURANT_LIMIT = 50.0
_TIME_RE = re.compile(r"^Time = ([-+0-9.eE]+)\s*$")
_DT_RE = re.compile(r"^deltaT = ([-+0-9.eE]+)")
_CO_RE = re.compile(r"^Courant Number mean: (\S+) max: (\S+)")
_NAN_RE = re.compile(r"\b(nan|-nan|inf)\b", re.IGNORECASE)
DEFAULT_WM_PROJECT_DIR = "/usr/share/openfoam"


class OpenFOAMNotFound(StageError):
    """The OpenFOAM executables are not installed or not on PATH."""

    def __init__(self, program: str) -> None:
        super().__init__(
            STAGE,
            f"OpenFOAM executable {program!r} not found: install Debian's 'openfoam' package "
            "(scripts/setup.sh does) or put an OpenFOAM v1912+ installation on PATH",
        )


class SolverDiverged(StageError):
    """The solver blew up (Courant number, NaN or floating-point exception)."""


class SolverKilled(StageError):
    """The solver was ended by a signal before reaching its end time."""


@dataclass
class RunInfo:
    """What a solver run reported."""

    application: str
    n_procs: int
    wall_time: float = 0.0  #: [s]
    t_reached: float = 0.0  #: last simulated time [s]
    n_steps: int = 0
    max_courant: float = 0.0
    last_dt: float = 0.0  #: last time step [s]
    log: Path = field(default_factory=Path)


def openfoam_environment(n_procs: int = 1) -> dict[str, str]:
    """Environment for OpenFOAM binaries (Debian package layout; MPI allowed as root)."""
    env = dict(os.environ)
    env.setdefault("WM_PROJECT_DIR", DEFAULT_WM_PROJECT_DIR)
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    env.setdefault("OMPI_MCA_rmaps_base_oversubscribe", "1")
    env.setdefault("OMPI_MCA_mpi_yield_when_idle", "1")  # do not spin when cores are shared
    env.setdefault("OMP_NUM_THREADS", "1")
    return env


def check_openfoam(programs: Sequence[str] = ("blockMesh", "setFields", "interFoam"), parallel: bool = False) -> None:
    """Raise :class:`OpenFOAMNotFound` unless the programs (and mpirun if ``parallel``) exist."""
    needed = list(programs) + (["decomposePar", "reconstructPar", "mpirun"] if parallel else [])
    for prog in needed:
        if shutil.which(prog) is None:
            raise OpenFOAMNotFound(prog)


def log_tail(path: Path, lines: int = 25) -> str:
    """Last ``lines`` lines of a log file ("" if missing)."""
    try:
        with open(path, errors="replace") as fh:
            return "".join(deque(fh, maxlen=lines)).rstrip()
    except OSError:
        return ""


def run_utility(case: Path, program: str, args: Sequence[str] = (), log_name: str | None = None) -> Path:
    """Run an OpenFOAM utility in ``case``; its output goes to ``log.<program>``.

    Raises
    ------
    StageError
        When it exits non-zero or prints a FATAL error.
    """
    check_openfoam((program,))
    log = case / (log_name or f"log.{program}")
    with open(log, "w") as fh:
        proc = subprocess.run(
            [program, "-case", str(case), *args],
            stdout=fh,
            stderr=subprocess.STDOUT,
            env=openfoam_environment(),
            check=False,
        )
    text = log.read_text(errors="replace")
    if proc.returncode != 0 or "FOAM FATAL" in text:
        raise StageError(STAGE, f"{program} failed (exit code {proc.returncode}), log {log}", log_tail(log))
    return log


def _solver_command(case: Path, application: str, n_procs: int) -> list[str]:
    """The solver's command line; a parallel run's case is decomposed here first."""
    if n_procs > 1:
        run_utility(case, "decomposePar", ["-force"])
        return ["mpirun", "-np", str(n_procs), application, "-case", str(case), "-parallel"]
    return [application, "-case", str(case)]


def _read_log_line(line: str, info: RunInfo, progress: ProgressCallback | None, t_end: float | None) -> str:
    """Take time, step and Courant number from one line of the solver's output into ``info``
    (a new time step is reported as ``progress(t, t_end, "s simulated")``); returns why the
    run diverged ("" while it has not)."""
    m = _TIME_RE.match(line)
    if m:
        info.t_reached = float(m.group(1))
        info.n_steps += 1
        if progress is not None and t_end is not None:
            progress(info.t_reached, t_end, PROGRESS_UNIT)
        return ""
    m = _DT_RE.match(line)
    if m:
        info.last_dt = float(m.group(1))
        return ""
    m = _CO_RE.match(line)
    if m:
        try:
            co = float(m.group(2))
        except ValueError:
            co = float("inf")
        info.max_courant = max(info.max_courant, co)
        if not co < COURANT_LIMIT:
            return f"Courant number blew up ({m.group(2)} > {COURANT_LIMIT:g}) at t = {info.t_reached:g} s"
    elif line.startswith(("Phase-1 volume fraction", "DICPCG", "smoothSolver")) and _NAN_RE.search(line):
        return f"NaN in the solution at t = {info.t_reached:g} s"
    return ""


def _watch_solver(
    cmd: list[str],
    env: dict[str, str],
    log: Path,
    info: RunInfo,
    progress: ProgressCallback | None,
    t_end: float | None,
    timeout: float | None,
) -> tuple[int, str]:
    """Run ``cmd``, writing its output to ``log`` and reading it as it comes (each time step
    reported to ``progress`` against ``t_end``); end it when it diverges or outlives
    ``timeout``. Returns the exit code and why it diverged ("timeout" past the limit, ""
    if it did not)."""
    diverged = ""
    with open(log, "w") as fh:
        proc = subprocess.Popen(
            cmd,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            env=env,
            text=True,
            errors="replace",
            start_new_session=True,
        )
        assert proc.stdout is not None
        timed_out = threading.Event()
        watchdog = None
        if timeout is not None:

            def _expire() -> None:
                timed_out.set()
                _terminate(proc)

            watchdog = threading.Timer(timeout, _expire)
            watchdog.daemon = True
            watchdog.start()
        try:
            for line in proc.stdout:
                fh.write(line)
                diverged = _read_log_line(line, info, progress, t_end)
                if diverged:
                    break
        except BaseException:
            _terminate(proc)
            raise
        finally:
            if watchdog is not None:
                watchdog.cancel()
        if diverged:
            _terminate(proc)
        rc = proc.wait()
        if timed_out.is_set():
            diverged = "timeout"
    return rc, diverged


def _check_run(
    application: str, info: RunInfo, rc: int, diverged: str, timeout: float | None, t_end: float | None
) -> None:
    """Raise the stage error that fits a run that timed out, diverged, was killed, failed or stopped early."""
    text_tail = log_tail(info.log)
    if diverged == "timeout":
        raise SolverKilled(
            STAGE, f"{application} ended after the {timeout:g} s wall-time limit at t = {info.t_reached:g} s", text_tail
        )
    if diverged:
        raise SolverDiverged(
            STAGE, f"{application} diverged: {diverged}; reduce slosh.max_courant or refine the mesh", text_tail
        )
    if "sigFpe" in text_tail or "Floating point exception" in text_tail:
        raise SolverDiverged(
            STAGE, f"{application} diverged: floating-point exception at t = {info.t_reached:g} s", text_tail
        )
    if rc < 0 or rc in (128 + signal.SIGKILL, 128 + signal.SIGTERM, 128 + signal.SIGINT):
        sig = -rc if rc < 0 else rc - 128
        raise SolverKilled(STAGE, f"{application} was killed (signal {sig}) at t = {info.t_reached:g} s", text_tail)
    if rc != 0 or "FOAM FATAL" in text_tail:
        raise StageError(STAGE, f"{application} failed (exit code {rc}) at t = {info.t_reached:g} s", text_tail)
    # OpenFOAM stops once t >= endTime - deltaT / 2
    if t_end is not None and info.t_reached < t_end * (1 - 1e-6) - 0.51 * info.last_dt - 1e-9:
        raise StageError(
            STAGE, f"{application} stopped at t = {info.t_reached:g} s before t_end = {t_end:g} s", text_tail
        )


def run_solver(
    case: Path,
    application: str = "interFoam",
    n_procs: int = 1,
    t_end: float | None = None,
    progress: ProgressCallback | None = None,
    timeout: float | None = None,
) -> RunInfo:
    """Run the solver of ``case`` (in parallel with MPI when ``n_procs > 1``).

    Parameters
    ----------
    case
        Case directory (mesh and initial fields ready; decomposed here if parallel).
    application
        Solver executable.
    n_procs
        MPI ranks.
    t_end
        Expected end time [s]; a run that stops earlier without an error is a failure.
        Needed with ``progress`` (the total it reports against).
    progress
        Called as ``progress(t, t_end, "s simulated")`` after each time step.
    timeout
        Wall-time limit [s]; the run is ended and reported as killed past it.

    Returns
    -------
    RunInfo

    Raises
    ------
    ValueError
        When ``progress`` is given without ``t_end``.
    """
    if progress is not None and t_end is None:
        raise ValueError("run_solver: progress needs t_end, the total it reports the simulated time against")
    check_openfoam((application,), parallel=n_procs > 1)
    env = openfoam_environment(n_procs)
    cmd = _solver_command(case, application, n_procs)
    info = RunInfo(application=application, n_procs=n_procs, log=case / f"log.{application}")
    start = time.perf_counter()
    rc, diverged = _watch_solver(cmd, env, info.log, info, progress, t_end, timeout)
    info.wall_time = time.perf_counter() - start
    _check_run(application, info, rc, diverged, timeout, t_end)
    if n_procs > 1:
        run_utility(case, "reconstructPar", ["-newTimes"])
        for proc_dir in case.glob("processor*"):
            shutil.rmtree(proc_dir, ignore_errors=True)
    return info


def _terminate(proc: subprocess.Popen) -> None:
    """End the solver (and its MPI ranks: its own process group)."""
    if proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=1)  # an interrupted command ends within 2 s
    except (ProcessLookupError, subprocess.TimeoutExpired):
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()


def progress_printer(label: str = "slosh", stream: Any = None) -> ProgressCallback:
    """A progress callback for a CFD run that prints the simulated time, redrawn in place
    at most 4 times a second (and at the end).

    Parameters
    ----------
    label
        What the line calls the run (``"slosh"``, ``"dam break"``).
    stream
        Where the line goes; None: standard error.

    Returns
    -------
    ProgressCallback
        ``show(t, t_end, unit)`` printing ``label: t = t / t_end s (%), wall time``.
    """
    out = stream if stream is not None else sys.stderr
    state = {"last": 0.0}
    start = time.perf_counter()

    def show(t: float, total: float, unit: str) -> None:  # unit: "s simulated", shown as the "s" of t
        now = time.perf_counter()
        if now - state["last"] < 0.25 and t < total:
            return
        state["last"] = now
        pct = 100.0 * min(1.0, t / total) if total > 0 else 100.0
        out.write(f"\r{label}: t = {t:7.3f} / {total:g} s ({pct:5.1f} %), {now - start:6.1f} s wall")
        if t >= total * (1 - 1e-9):
            out.write("\n")
        out.flush()

    return show
