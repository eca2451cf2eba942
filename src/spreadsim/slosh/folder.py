"""A CFD run into a result folder: :func:`run_case` solves a case, checks that it is a
result (:func:`check_cfd_result`), adds its checks and writes its files
(:func:`spreadsim.slosh.outputs.write_outputs`); the slosh stage, ``spreadsim slosh`` and
the CFD check of ``spreadsim plan`` run their cases with it."""

from __future__ import annotations

import logging
import math
import time
from pathlib import Path
from typing import Any

from spreadsim.artifacts import ProgressCallback
from spreadsim.errors import SpreadsimError
from spreadsim.scenario import Scenario

from .case import SloshCase
from .outputs import FigureWriter, write_outputs
from .solve import solve_slosh

__all__ = ["run_case", "check_cfd_result", "log_solver_summary", "COURANT_BLOWUP"]

log = logging.getLogger(__name__)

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
    change = summary.get("volume_change_max_rel")
    if change is None or not math.isfinite(change):
        raise SpreadsimError("slosh: the concrete volume of the CFD run is not finite: the run diverged")
    if change > max_volume_change:
        raise SpreadsimError(
            f"slosh: the concrete volume changed by {100 * change:.3g} % (more than slosh.max_volume_change = "
            f"{100 * max_volume_change:g} %): not a result; lower slosh.max_courant or slosh.max_time_step"
        )
    courant = summary.get("max_courant")
    if courant is not None and math.isfinite(courant) and courant > COURANT_BLOWUP * max_courant:
        raise SpreadsimError(
            f"slosh: the Courant number reached {courant:.3g} (limit slosh.max_courant = {max_courant:g}): the "
            "time step could not follow the flow; lower slosh.max_time_step"
        )
    for key in ("peak_height_m", "max_force_x_N"):
        value = summary.get(key)
        if value is None or not math.isfinite(value):
            raise SpreadsimError(f"slosh: {key} of the CFD run is not finite: the run diverged")


def log_solver_summary(result: Any, summary: dict[str, Any]) -> None:
    """Log (INFO, into the stage log of ``spreadsim run``) what the solver did: time
    steps, Courant number, volume, wall time, and the solver log's last time step."""
    run = getattr(result, "run", None)
    log.info(
        "slosh: interFoam reached t = %.4g s in %s time steps on %s cells (%s rank(s)); largest Courant number %.3g, "
        "largest volume change %.3g (relative); solver %.1f s wall",
        float(result.t[-1]) if len(result.t) else float("nan"),
        summary.get("time_steps"),
        summary.get("mesh_cells"),
        summary.get("n_procs"),
        float(summary.get("max_courant") or float("nan")),
        float(summary.get("volume_change_max_rel") or float("nan")),
        float((summary.get("timing_s") or {}).get("solver", float("nan"))),
    )
    if run is not None and run.log and Path(run.log).is_file():
        from .run import log_tail

        tail = log_tail(Path(run.log), 40).splitlines()
        start = max((i for i, line in enumerate(tail) if line.startswith("Time =")), default=0)
        log.info(
            "slosh: last time step of the solver log %s:\n%s",
            Path(*Path(run.log).parts[-2:]),
            "\n".join("    " + line for line in tail[start:]),
        )


def run_case(
    case: SloshCase,
    folder: Path,
    progress: ProgressCallback | None = None,
    depth: float = 1.0,
    figures: FigureWriter | None = None,
    vtk: bool = True,
    max_volume_change: float = 0.01,
    scenario: Scenario | None = None,
) -> dict[str, Any]:
    """Solve ``case`` with its OpenFOAM case in ``folder/case`` and write the result files.

    ``progress``: called as ``progress(t, case.t_end, "s simulated")`` after each solver
    step (:func:`spreadsim.slosh.run.progress_printer` prints it), or None. The run must pass
    :func:`check_cfd_result`. ``figures``: draws the figures
    (:func:`spreadsim.plot.slosh.result_figures`), None for none; ``scenario``: the scenario
    of ``case`` (named in ``slosh.nc``). Returns the summary dict (without provenance):
    ``wall_time_s`` the whole, ``timing_s`` its parts (``solver``, ``python``: reading the
    results, ``output``: writing the files), ``checks``
    (:func:`~spreadsim.slosh.checks.slosh_checks`).
    """
    t0 = time.perf_counter()
    result = solve_slosh(case, folder / "case", progress=progress, depth=depth)
    summary = result.summary.to_json()  # with its checks (spreadsim.slosh.checks.slosh_checks)
    check_cfd_result(summary, case.max_courant, max_volume_change)
    log_solver_summary(result, summary)
    t1 = time.perf_counter()
    files = write_outputs(result, folder, case_dir=folder / "case", figures=figures, vtk=vtk, scenario=scenario)
    summary.setdefault("timing_s", {})["output"] = time.perf_counter() - t1
    summary["wall_time_s"] = time.perf_counter() - t0
    summary["files"] = files
    return summary
