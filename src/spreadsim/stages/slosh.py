"""The ``slosh`` stage of the chain: scenario -> interFoam run -> result files + summary.

The case is the scenario's (:func:`spreadsim.machine.slosh_case.slosh_case`); the
run, its checks and its files are :func:`spreadsim.slosh.folder.run_case`'s, the figures
:func:`spreadsim.plot.slosh.result_figures`'.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from spreadsim.artifacts import ProgressCallback, StageOptions
from spreadsim.machine.slosh_case import slosh_case
from spreadsim.scenario import Scenario
from spreadsim.slosh.case import SloshCase
from spreadsim.slosh.folder import run_case as run_into
from spreadsim.verdicts import fast_changes

__all__ = ["run_stage", "run_case"]


def run_case(
    case: SloshCase,
    folder: Path,
    progress: ProgressCallback | None = None,
    depth: float = 1.0,
    figures: bool = True,
    vtk: bool = True,
    max_volume_change: float = 0.01,
    scenario: Scenario | None = None,
) -> dict[str, Any]:
    """Solve ``case`` in ``folder/case`` and write the result files, with (``figures``) the
    figures (:func:`spreadsim.slosh.folder.run_case`, whose summary it returns)."""
    from spreadsim.plot.slosh import result_figures

    return run_into(
        case,
        folder,
        progress=progress,
        depth=depth,
        figures=result_figures if figures else None,
        vtk=vtk,
        max_volume_change=max_volume_change,
        scenario=scenario,
    )


def run_stage(scenario: Scenario, folder: Path, options: StageOptions) -> dict[str, Any]:
    """Stage entry point for ``spreadsim run`` (``options.fast``: a third of the cells each way,
    at most :data:`~spreadsim.machine.slosh_case.FAST_T_END`, the values changed in ``fast_changes``)."""
    case = slosh_case(scenario, fast=options.fast)
    summary = run_case(
        case,
        Path(folder),
        progress=options.on_progress,
        depth=scenario.machine.hopper.geometry.depth,
        max_volume_change=scenario.slosh.max_volume_change,
        scenario=scenario,
    )
    if options.fast:
        sl = scenario.slosh
        pairs: dict[str, tuple[Any, Any]] = {
            "slosh.cells_x": (sl.cells_x, case.mesh.cells_x),
            "slosh.cells_z": (sl.cells_z, case.mesh.cells_z),
            "slosh.t_end": (sl.t_end, case.t_end),
        }
        if case.mesh.depth is not None and sl.cells_y:
            pairs["slosh.cells_y"] = (sl.cells_y, case.mesh.cells_y)
        summary["fast_changes"] = fast_changes(pairs)
    return summary
