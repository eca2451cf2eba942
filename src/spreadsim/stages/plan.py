"""The ``plan`` stage of the chain: when the scenario shapes a move, the move's profiles
(trapezoid and shapers) compared on flex7, for the report."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING, Any

from spreadsim.artifacts import StageInputs, StageOptions

if TYPE_CHECKING:
    from spreadsim.scenario import Scenario

__all__ = ["run_stage", "write_plan", "profile_column", "FIGURE_CAPTIONS"]

FIGURE_CAPTIONS = {
    "moves.png": (
        "Move profiles of the shaped axis on the flex7 model: "
        "command speed and hopper sway of the plain trapezoid and each input shaper."
    ),
    "sensitivity.png": (
        "Residual vibration of each shaper against the ratio of the mode's frequency to the design frequency "
        "(Singer & Seering 1990)."
    ),
    "fill.png": "Residual sway of each shaper, designed at the scenario's fill, over the hopper's fill levels.",
}


def write_plan(
    scenario: Scenario,
    axis: str,
    profiles: list[str],
    checks: list[str],
    folder: Path,
    say: Any = None,
    plots: bool = True,
    inputs: StageInputs | None = None,
) -> dict[str, Any]:
    """Run :func:`~spreadsim.machine.move_plan.plan_moves` and write ``profiles.csv`` (the rows'
    keys with their unit: :func:`profile_column`) and (``plots``) the figures into ``folder``; returns
    the summary (``profiles`` rows, ``checked_on``: the models ``checks`` the moves ran on, ``figures``).
    The multibody model's flexible beams (``checks`` with ``multibody``) need the modal file,
    ``multibody.modal_file`` or the artifact ``beam.modal_file`` of ``inputs``
    (``spreadsim plan`` obtains it by running the chain's ``beam`` stage:
    :func:`spreadsim.standalone.write_plan`)."""
    import numpy as np

    from spreadsim.machine.beams import modal_file_path
    from spreadsim.machine.move_plan import fill_sensitivity, plan_moves, sensitivity
    from spreadsim.plot.plan import plot_plan
    from spreadsim.results import write_csv

    flexible = "multibody" in checks and scenario.multibody.beams == "flexible"
    modal = modal_file_path(scenario, inputs) if flexible else None
    results = plan_moves(scenario, axis, profiles, checks, folder, say=say or (lambda _m: None), modal_file=modal)
    rows = [r.row for r in results]
    columns = list(dict.fromkeys(k for row in rows for k in row))
    write_csv(
        folder / "profiles.csv",
        {profile_column(k): np.array([row.get(k) for row in rows], dtype=object) for k in columns},
    )
    figures = []
    if plots:
        ratios = np.linspace(0.5, 1.5, 201)
        sens = sensitivity(scenario, axis, profiles, ratios)
        fills = scenario.vibration.fill_levels
        fill = fill_sensitivity(scenario, axis, [p for p in profiles if p != "trapezoid"], fills) if fills else None
        figures = plot_plan(results, sens, ratios, fill, fills, axis, folder)
    return {
        "axis": axis,
        "profiles": rows,
        "checked_on": checks,
        "figures": {p.name: FIGURE_CAPTIONS[p.name] for p in figures if p.name in FIGURE_CAPTIONS},
    }


def profile_column(key: str) -> str:
    """The ``profiles.csv`` column of a plan row's key: the key where it ends in its unit,
    else the key with its unit (``peak_jerk_m_s3`` -> ``peak_jerk_m/s3``, counts and
    ratios ``_1``)."""
    from spreadsim.results import csv_column_unit

    if key == "peak_jerk_m_s3":
        return "peak_jerk_m/s3"
    if key in ("profile", "name") or csv_column_unit(key) is not None:
        return key
    return f"{key}_1"  # shaper_impulses, *_vs_trapezoid: dimensionless


def run_stage(scenario: Scenario, folder: Path, options: StageOptions) -> dict[str, Any]:
    """``spreadsim run`` stage: nothing to compare unless a drive names a shaper; then
    that axis's scenario shaper against the trapezoid and the other shapers on flex7."""
    shaped = [axis for axis in ("x", "y") if getattr(scenario.drive, axis).shaper != "none"]
    if not shaped:
        note = "no drive names an input shaper (drive.x.shaper, drive.y.shaper): the moves are the plain trapezoid"
        logging.getLogger(__name__).info("plan: %s; nothing to compare", note)
        return {"shaped_axes": [], "note": note}
    axis = shaped[0]
    chosen = getattr(scenario.drive, axis).shaper
    profiles = list(dict.fromkeys(["trapezoid", chosen, "zv", "zvd", "ei"]))
    summary = write_plan(scenario, axis, profiles, ["flex7"], Path(folder), say=logging.getLogger(__name__).info)
    summary["shaped_axes"] = shaped
    summary["scenario_shaper"] = chosen
    return summary
