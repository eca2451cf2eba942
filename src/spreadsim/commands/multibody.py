"""``spreadsim multibody SCENARIO -o OUT [--coupling twoway|none|oneway|twoway-cfd]``."""

from __future__ import annotations

import argparse
from pathlib import Path

from .options import check_input_file, check_work, inputs_from_args, message_printer, output_folder, scenario_from_args


def run(args: argparse.Namespace) -> int:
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
