"""``spreadsim beam SCENARIO -o OUT``: the beam FE chain (mesh, modes, Craig-Bampton, modal file)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from spreadsim.results import write_summary
from spreadsim.scenario import ScenarioError

from .options import check_work, output_folder, scenario_from_args


def run(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    speed = args.moving_load
    if speed is not None and not (math.isfinite(speed) and speed > 0):
        raise ScenarioError("--moving-load", f"speed must be a finite number > 0 m/s (got {speed!r})")
    from spreadsim.fem.beam import beam_modes
    from spreadsim.stages.fem import write_beam_outputs
    from spreadsim.stages.workload import beam_work

    check_work(beam_work(scenario, args.fast), args)

    out = Path(args.output)
    with output_folder(args, "beam") as folder:
        result = beam_modes(scenario, fast=args.fast, moving_load_speed=speed)
        summary = write_beam_outputs(result, folder, plots=not args.no_plots)
        write_summary(folder, summary)
    f = ", ".join(f"{x:.2f}" for x in summary["frequencies_hz"][:6])
    print(f"beam: {summary['n_dofs']} DOFs, first modes [Hz]: {f} -> {out}")
    if speed is not None:
        print(f"beam: moving load at {speed:g} m/s, DAF = {summary['moving_load_daf']:.4f}")
    return 0
