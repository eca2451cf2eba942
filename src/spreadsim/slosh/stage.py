"""The ``slosh`` stage of the chain: scenario -> interFoam run -> result files + summary."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..scenario import Scenario
from ..stages import StageOptions
from .case import SloshCase, case_from_scenario
from .outputs import write_outputs
from .solve import solve

__all__ = ["run_stage", "run_case", "progress_printer"]


def progress_printer(t_end: float, label: str = "slosh", stream: Any = None) -> Callable[[float], None]:
    """A progress callback that prints the simulated time at most 4 times a second."""
    out = stream if stream is not None else sys.stderr
    state = {"last": 0.0}
    start = time.perf_counter()

    def show(t: float) -> None:
        now = time.perf_counter()
        if now - state["last"] < 0.25 and t < t_end:
            return
        state["last"] = now
        pct = 100.0 * min(1.0, t / t_end) if t_end > 0 else 100.0
        out.write(f"\r{label}: t = {t:7.3f} / {t_end:g} s ({pct:5.1f} %), {now - start:6.1f} s wall")
        if t >= t_end * (1 - 1e-9):
            out.write("\n")
        out.flush()

    return show


def run_case(case: SloshCase, folder: Path, progress: bool | Callable[[float], None] = True, depth: float = 1.0,
             figures: bool = True, vtk: bool = True) -> dict[str, Any]:
    """Solve ``case`` with its OpenFOAM case in ``folder/case`` and write the result files.

    ``progress``: print the simulated time (True), a ``callback(t)`` instead, or nothing.
    Returns the summary dict (without provenance).
    """
    cb = progress if callable(progress) else (progress_printer(case.t_end) if progress else None)
    t0 = time.perf_counter()
    result = solve(case, folder / "case", progress=cb, depth=depth)
    t1 = time.perf_counter()
    files = write_outputs(result, folder, case_dir=folder / "case", figures=figures, vtk=vtk)
    summary = result.summary()
    summary["output_time_s"] = time.perf_counter() - t1
    summary["total_wall_time_s"] = time.perf_counter() - t0
    summary["files"] = files
    return summary


def run_stage(scenario: Scenario, folder: Path, options: StageOptions) -> dict[str, Any]:
    """Stage entry point for ``spreadsim run`` (``options.fast``: coarse mesh, 1 s)."""
    case = case_from_scenario(scenario, fast=options.fast)
    progress = options.progress_callback(case.t_end, "s simulated") or options.progress
    return run_case(case, Path(folder), progress=progress, depth=scenario.machine.hopper.geometry.depth)
