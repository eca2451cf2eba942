"""``spreadsim slosh SCENARIO -o OUT``: concrete sloshing in the hopper (OpenFOAM interFoam).

``spreadsim slosh --case dambreak -o OUT`` runs the dam-break validation instead.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from spreadsim.results import provenance, write_summary
from spreadsim.scenario import ScenarioError

from .options import check_work, output_folder


def run(args: argparse.Namespace) -> int:
    from .options import scenario_from_args

    if args.case == "dambreak":
        from spreadsim.stages.dambreak import run_dambreak

        with output_folder(args, "slosh-dambreak") as folder:
            summary = run_dambreak(
                folder, progress=not args.quiet, fast=args.fast, figures=not (args.no_plots or args.no_figures)
            )
            summary["provenance"] = provenance(None, stage="slosh-dambreak")
            write_summary(folder, summary)
        print(
            f"dam break: front at T = {summary['T_end']:.2f}: Z = {summary['Z_end']:.2f}; "
            f"RMS deviation from Martin & Moyce (1952) {summary['rms_dZ_vs_martin_moyce']:.3f}; "
            f"wrote {Path(args.output)}"
        )
        return 0
    if args.scenario is None:
        raise ScenarioError("", "spreadsim slosh needs SCENARIO (a TOML file or 'paper') unless --case dambreak")
    scenario = scenario_from_args(args)
    from spreadsim.machine.slosh_case import slosh_case
    from spreadsim.slosh.run import progress_printer
    from spreadsim.stages.slosh import run_case
    from spreadsim.stages.workload import slosh_work

    check_work(slosh_work(scenario, args.fast), args)

    case = slosh_case(scenario, fast=args.fast)
    with output_folder(args, "slosh") as folder:
        summary = run_case(
            case,
            folder,
            progress=None if args.quiet else progress_printer(),
            depth=scenario.machine.hopper.geometry.depth,
            figures=not (args.no_plots or args.no_figures),
            vtk=not (args.no_plots or args.no_vtk),
            max_volume_change=scenario.slosh.max_volume_change,
            scenario=scenario,
        )
        summary["provenance"] = provenance(scenario, stage="slosh")
        write_summary(folder, summary)
    print(
        f"slosh: peak {1000 * summary['peak_height_m']:.1f} mm above the rest level at t = {summary['peak_time_s']:.2f} s "
        f"(observation section x = {summary['observation_x_m']:.3f} m), first mode {summary['first_mode_hz']:.3f} Hz "
        f"(potential theory {summary['first_mode_potential_theory_hz']:.3f} Hz), settle time "
        f"{summary['settle_time_s']:.2f} s, volume change {100 * summary['volume_change_rel']:.3f} %, "
        f"{summary['wall_time_s']:.1f} s wall; wrote {Path(args.output)}"
    )
    return 0
