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


#: A CFD run whose largest Courant number exceeds its limit by this factor blew up.
COURANT_BLOWUP = 2.0


def check_cfd_result(summary: dict[str, Any], max_courant: float, max_volume_change: float = 0.01) -> None:
    """A CFD run is a result only if it kept its concrete and its time step.

    Raises
    ------
    SpreadsimError
        When the concrete volume changed by more than ``max_volume_change`` (relative;
        ``slosh.max_volume_change``) or the Courant number exceeded ``COURANT_BLOWUP``
        times its limit, or a headline value is not finite.
    """
    import math

    from ..errors import SpreadsimError

    change = summary.get("volume_change_max_rel")
    if change is None or not math.isfinite(change):
        raise SpreadsimError("slosh: the concrete volume of the CFD run is not finite: the run diverged")
    if change > max_volume_change:
        raise SpreadsimError(f"slosh: the concrete volume changed by {100 * change:.3g} % (more than slosh.max_volume_change = "
                             f"{100 * max_volume_change:g} %): not a result; lower slosh.max_courant or slosh.max_time_step")
    courant = summary.get("max_courant")
    if courant is not None and math.isfinite(courant) and courant > COURANT_BLOWUP * max_courant:
        raise SpreadsimError(f"slosh: the Courant number reached {courant:.3g} (limit slosh.max_courant = {max_courant:g}): the "
                             "time step could not follow the flow; lower slosh.max_time_step")
    for key in ("peak_height_m", "max_force_x_N"):
        value = summary.get(key)
        if value is None or not math.isfinite(value):
            raise SpreadsimError(f"slosh: {key} of the CFD run is not finite: the run diverged")


def run_case(case: SloshCase, folder: Path, progress: bool | Callable[[float], None] = True, depth: float = 1.0,
             figures: bool = True, vtk: bool = True, max_volume_change: float = 0.01, scenario: Scenario | None = None) -> dict[str, Any]:
    """Solve ``case`` with its OpenFOAM case in ``folder/case`` and write the result files.

    ``progress``: print the simulated time (True), a ``callback(t)`` instead, or nothing.
    The run must pass :func:`check_cfd_result`. ``scenario``: the scenario of ``case``
    (named in ``slosh.nc``). Returns the summary dict (without provenance): ``wall_time_s``
    the whole, ``timing_s`` its parts (``solver``, ``python``: reading the results, ``output``: writing the files).
    """
    cb = progress if callable(progress) else (progress_printer(case.t_end) if progress else None)
    t0 = time.perf_counter()
    result = solve(case, folder / "case", progress=cb, depth=depth)
    summary = result.summary()
    check_cfd_result(summary, case.max_courant, max_volume_change)
    t1 = time.perf_counter()
    files = write_outputs(result, folder, case_dir=folder / "case", figures=figures, vtk=vtk, scenario=scenario)
    summary.setdefault("timing_s", {})["output"] = time.perf_counter() - t1
    summary["wall_time_s"] = time.perf_counter() - t0
    summary["files"] = files
    return summary


def run_stage(scenario: Scenario, folder: Path, options: StageOptions) -> dict[str, Any]:
    """Stage entry point for ``spreadsim run`` (``options.fast``: coarse mesh, 1 s)."""
    case = case_from_scenario(scenario, fast=options.fast)
    progress = options.progress_callback(case.t_end, "s simulated") or options.progress
    return run_case(case, Path(folder), progress=progress, depth=scenario.machine.hopper.geometry.depth,
                    max_volume_change=scenario.slosh.max_volume_change, scenario=scenario)
