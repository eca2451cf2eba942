"""``spreadsim multibody SCENARIO -o OUT [--coupling none|oneway|twoway]``."""

from __future__ import annotations

import argparse

from ..cli import add_scenario_arguments, scenario_from_args
from ..results import atomic_output_dir


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("multibody", help="flexible multibody model (exudyn): beams from the modal file, wheels, drives, concrete loads")
    add_scenario_arguments(p)
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="output folder (replaced atomically)")
    p.add_argument(
        "--coupling",
        choices=("none", "oneway", "twoway"),
        default="none",
        help="concrete loads: none, oneway (excitation.hopper_force_table) or twoway (co-simulation with the slosh model)",
    )
    p.add_argument("--fast", action="store_true", help="coarse beam mesh and at most 5 s for a first look")
    p.add_argument("--no-plots", action="store_true", help="skip figures and VTU files")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from ..multibody.stage import run_multibody

    scenario = scenario_from_args(args)
    with atomic_output_dir(args.output) as folder:
        summary = run_multibody(scenario, folder, args.coupling, fast=args.fast, plots=not args.no_plots)
    deflection = summary.get("max_beam_deflection_m")
    rtf = summary.get("real_time_factor")
    print(
        f"multibody ({summary['beams']} beams, coupling {args.coupling}): max deflection "
        f"{'n/a' if deflection is None else f'{deflection * 1e3:.3g} mm'}, "
        f"peak sway {summary['peak_hopper_sway_m']:.3g} m, real-time factor {rtf if rtf is None else f'{rtf:.3g}'} -> {args.output}"
    )
    return 0
