"""``spreadsim slosh SCENARIO -o OUT``: concrete sloshing in the hopper (OpenFOAM interFoam).

``spreadsim slosh --case dambreak -o OUT`` runs the dam-break validation instead.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from spreadsim.cli import (
    add_allow_large,
    add_command,
    add_deprecated_flag,
    add_output_arguments,
    add_plots_argument,
    add_verbosity_arguments,
    check_work,
    output_folder,
)
from spreadsim.results import provenance, write_summary
from spreadsim.scenario import ScenarioError


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(
        sub,
        "slosh",
        help="free-surface CFD of the concrete in the hopper (interFoam); or --case dambreak",
        description="Simulate the sloshing of the concrete in the hopper during the scenario's move with OpenFOAM's "
        "interFoam (2D section or 3D box, Newtonian or Bingham/Herschel-Bulkley concrete) and write the "
        "surface elevations, wall loads (loads.csv for the multibody model), wall pressures, volume, "
        "OUT/slosh.nc, the equivalent slosh model calibrated on the run (slosh_model.json), figures, VTK "
        "files and OUT/summary.json. Needs OpenFOAM on PATH.\n\n"
        "With --case dambreak it runs the Martin & Moyce (1952) dam-break validation instead (no SCENARIO).",
        examples=[
            ("spreadsim slosh paper -o slosh --fast", "coarse mesh and a short run (under a minute)"),
            ("spreadsim slosh paper -o slosh --set concrete.viscosity=60", "a stiffer concrete, full resolution"),
            ("spreadsim slosh --case dambreak -o dambreak --fast", "the dam-break validation"),
        ],
    )
    p.add_argument(
        "scenario",
        metavar="SCENARIO",
        nargs="?",
        default=None,
        help="scenario TOML file, or 'paper' for the built-in paper spreader",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario value (dotted key, TOML value), repeatable",
    )
    p.add_argument(
        "--case",
        choices=["scenario", "dambreak"],
        default="scenario",
        help="'dambreak': the Martin & Moyce (1952) validation instead of the scenario",
    )
    add_output_arguments(p)
    add_allow_large(p)
    p.add_argument("--fast", action="store_true", help="coarse mesh and a short run (smoke run)")
    add_plots_argument(p, "PNG/GIF figures and the VTK export")
    add_deprecated_flag(p, "--no-figures", "--no-plots (it also skips the VTK export)", dest="no_figures")
    add_deprecated_flag(p, "--no-vtk", "--no-plots (it also skips the figures)", dest="no_vtk")
    add_verbosity_arguments(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spreadsim.cli import scenario_from_args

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
    from spreadsim.machine.slosh_case import case_from_scenario
    from spreadsim.slosh.run import progress_printer
    from spreadsim.stages.slosh import run_case
    from spreadsim.stages.workload import slosh_work

    check_work(slosh_work(scenario, args.fast), args)

    case = case_from_scenario(scenario, fast=args.fast)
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
