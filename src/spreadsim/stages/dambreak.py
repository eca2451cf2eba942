"""The dam-break validation stage (``spreadsim slosh --case dambreak``): run the case of
:mod:`spreadsim.slosh.dambreak` (a water column collapsing, against Martin & Moyce 1952),
write its surge front and figure."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from spreadsim.plot.slosh import dambreak_figure
from spreadsim.slosh.dambreak import (
    COLUMN_WIDTH,
    MARTIN_MOYCE_T,
    MARTIN_MOYCE_Z,
    dambreak_case,
    front_positions,
    martin_moyce_comparison,
    scaled_front,
)

__all__ = ["MARTIN_MOYCE_T", "MARTIN_MOYCE_Z", "dambreak_case", "front_positions", "run_dambreak"]


def run_dambreak(folder: Path, progress: bool = True, fast: bool = False, figures: bool = True) -> dict[str, Any]:
    """Run the dam break in ``folder/case``, write ``front.csv`` and (``figures``) a figure; return the summary."""
    from spreadsim.results import write_csv
    from spreadsim.slosh.read import read_field_series
    from spreadsim.slosh.run import progress_printer
    from spreadsim.slosh.solve import solve_slosh

    t0 = time.perf_counter()
    a = COLUMN_WIDTH
    case = dambreak_case(a=a, cells_per_a=10 if fast else 16)
    cb = progress_printer("dam break") if progress else None
    result = solve_slosh(case, Path(folder) / "case", progress=cb)
    t, alpha = read_field_series(Path(folder) / "case", "alpha.concrete")
    x = front_positions(case, t, alpha)
    T, Z = scaled_front(t, x, a, case.gravity)
    write_csv(
        Path(folder) / "front.csv", {"t_s": t, "x_front_m": x, "T_1": T, "Z_1": Z}, fmt="%.8g"
    )  # T, Z: Martin & Moyce's scaled time and front
    summary = {
        "case": "dambreak",
        "column_width_m": a,
        "column_height_m": 2 * a,
        "cells_per_a": case.mesh.cells_x / 5.0,
        "mesh_cells": case.mesh.n_cells,
        **martin_moyce_comparison(T, Z),
        "timing_s": {"solver": result.run.wall_time if result.run else None},
        "volume_change_rel": result.summary.volume_change_rel,
    }
    if figures:
        try:
            dambreak_figure(Path(folder) / "front.png", T, Z, MARTIN_MOYCE_T, MARTIN_MOYCE_Z)
        except ImportError:
            pass
    summary["wall_time_s"] = time.perf_counter() - t0
    return summary
