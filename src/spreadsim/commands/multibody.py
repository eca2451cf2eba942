"""``spreadsim multibody SCENARIO -o OUT [--coupling twoway|none|oneway|twoway-cfd]``."""

from __future__ import annotations

import argparse
from pathlib import Path

from spreadsim.cli import (
    add_command,
    add_output_arguments,
    add_plots_argument,
    add_scenario_arguments,
    add_verbosity_arguments,
    check_input_file,
    check_work,
    inputs_from_args,
    message_printer,
    output_folder,
    scenario_from_args,
)


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(
        sub,
        "multibody",
        help="flexible multibody model (exudyn): beams from the modal file, wheels, drives, concrete loads",
        description="Simulate the spreader as a flexible multibody system with exudyn: the cart beams as reduced "
        "flexible bodies from the beam FE's modal file, trolley and cart on wheels with rail contact, "
        "rack-and-pinion drives with their speed controllers, the hanging hopper and the concrete's loads "
        "(none, one-way, or two-way coupled). Writes OUT/timeseries.nc, OUT/summary.json, figures and "
        "VTU files (docs/multibody.md).",
        examples=[
            ("spreadsim multibody paper -o mb --fast", "coarse beams and at most 5 s, the concrete riding rigidly"),
            (
                "spreadsim multibody paper -o mb --coupling oneway --modal-file beam/beam_modal.npz --loads slosh/loads.csv",
                "the CFD's wall loads on the hopper, beams of an earlier 'spreadsim beam'",
            ),
            (
                "spreadsim multibody paper -o mb2 --coupling twoway --slosh-model slosh/slosh_model.json",
                "the calibrated slosh model's modes as bodies on the hopper",
            ),
        ],
    )
    add_scenario_arguments(p)
    add_output_arguments(p)
    p.add_argument(
        "--coupling",
        choices=("none", "oneway", "twoway", "twoway-cfd"),
        default="twoway",
        help="concrete loads: twoway (default: the equivalent slosh model's modes as bodies in the frame of the hopper "
        "on its hanger, --slosh-model if given); none (rigid concrete); oneway (the paper's route: --loads, else "
        "excitation.hopper_force_table, else the equivalent slosh model driven by the two-way run's hopper motion); "
        "twoway-cfd (co-simulation with the CFD itself in the hopper frame, slow: for short runs)",
    )
    p.add_argument(
        "--modal-file",
        metavar="FILE",
        default=None,
        help="beam modal file (beam_modal.npz of 'spreadsim beam'); without it (and multibody.modal_file) "
        "the beam FE is computed into OUT/beam",
    )
    p.add_argument(
        "--loads",
        metavar="FILE",
        default=None,
        help="CFD wall loads (loads.csv of 'spreadsim slosh' with slosh.loading = 'acceleration') for --coupling oneway",
    )
    p.add_argument(
        "--slosh-model",
        metavar="FILE",
        default=None,
        help="calibrated slosh model (slosh_model.json of 'spreadsim slosh')",
    )
    p.add_argument("--fast", action="store_true", help="coarse beam mesh and at most 5 s for a first look")
    add_plots_argument(p, "figures and VTU files")
    add_verbosity_arguments(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spreadsim.stages.workload import multibody_work

    scenario = scenario_from_args(args)
    if scenario.multibody.modal_file:  # it takes the place of --modal-file: checked the same way
        check_input_file("multibody.modal_file", Path(scenario.multibody.modal_file).expanduser(), "beam.modal_file")
    check_work(multibody_work(scenario, args.fast, args.coupling, modal_file=args.modal_file is not None), args)
    from spreadsim.standalone import run_multibody

    inputs = inputs_from_args(
        {
            "beam.modal_file": ("--modal-file", args.modal_file),
            "slosh.loads": ("--loads", args.loads),
            "slosh.slosh_model": ("--slosh-model", args.slosh_model),
        }
    )
    with output_folder(args, "multibody") as folder:
        summary = run_multibody(
            scenario,
            folder,
            args.coupling,
            fast=args.fast,
            plots=not args.no_plots,
            inputs=inputs,
            say=message_printer(args),
        )
    deflection = summary.get("max_beam_deflection_m")
    rtf = summary.get("real_time_factor")
    print(
        f"multibody ({summary['beams']} beams, coupling {args.coupling}): max deflection "
        f"{'n/a' if deflection is None else f'{deflection * 1e3:.3g} mm'}, "
        f"peak sway {summary['peak_hopper_sway_m']:.3g} m, real-time factor {rtf if rtf is None else f'{rtf:.3g}'} -> {args.output}"
    )
    return 0
