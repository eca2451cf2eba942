"""``spreadsim beam SCENARIO -o OUT``: the beam FE chain (mesh, modes, Craig-Bampton, modal file)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from spreadsim.cli import (
    add_command,
    add_output_arguments,
    add_plots_argument,
    add_scenario_arguments,
    add_verbosity_arguments,
    check_work,
    output_folder,
    scenario_from_args,
)
from spreadsim.results import write_summary
from spreadsim.scenario import ScenarioError


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(
        sub,
        "beam",
        help="hex mesh, modes, Craig-Bampton reduction and open modal file of a cart beam",
        description="Mesh the cart beam (I-beam + guide rail + rack) with HexS2 solids, compute its modes, "
        "reduce it (Craig-Bampton) and write OUT/beam_modal.npz (the modal file of the multibody model, "
        "docs/modal-file.md), VTU files for ParaView, figures and OUT/summary.json.",
        examples=[
            ("spreadsim beam paper -o beam --fast", "coarse mesh, a first look (seconds)"),
            (
                "spreadsim beam paper -o beam --moving-load 0.5",
                "also the trolley crossing at 0.5 m/s (dynamic amplification)",
            ),
            (
                "spreadsim beam paper -o beam --set machine.beams.section.height=0.6 --no-plots",
                "a deeper section, data files only",
            ),
        ],
    )
    add_scenario_arguments(p)
    add_output_arguments(p)
    p.add_argument(
        "--moving-load",
        type=float,
        default=None,
        metavar="SPEED",
        help="also run the trolley weight across the simply supported beam at SPEED [m/s] (OUT/moving_load.csv)",
    )
    p.add_argument("--fast", action="store_true", help="coarse mesh for a quick look")
    add_plots_argument(p, "PNG figures")
    add_verbosity_arguments(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    speed = args.moving_load
    if speed is not None and not (math.isfinite(speed) and speed > 0):
        raise ScenarioError("--moving-load", f"speed must be a finite number > 0 m/s (got {speed!r})")
    from spreadsim.fem.beam import analyse_beam
    from spreadsim.stages.fem import write_beam_outputs
    from spreadsim.stages.workload import beam_work

    check_work(beam_work(scenario, args.fast), args)

    out = Path(args.output)
    with output_folder(args, "beam") as folder:
        result = analyse_beam(scenario, fast=args.fast, moving_load_speed=speed)
        summary = write_beam_outputs(result, folder, plots=not args.no_plots)
        write_summary(folder, summary)
    f = ", ".join(f"{x:.2f}" for x in summary["frequencies_hz"][:6])
    print(f"beam: {summary['n_dofs']} DOFs, first modes [Hz]: {f} -> {out}")
    if speed is not None:
        print(f"beam: moving load at {speed:g} m/s, DAF = {summary['moving_load_daf']:.4f}")
    return 0
