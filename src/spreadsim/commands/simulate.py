"""``spreadsim simulate SCENARIO --model rigid5|flex7 -o OUT``."""

from __future__ import annotations

import argparse

from .options import check_work, output_folder, scenario_from_args


def run(args: argparse.Namespace) -> int:
    from spreadsim.stages import simulate as sim
    from spreadsim.stages.workload import simulation_work

    scenario = scenario_from_args(args)
    check_work(simulation_work(scenario, args.model, args.fast), args)
    with output_folder(args, "simulate") as folder:
        summary = sim.run_simulation(args.model, scenario, folder, fast=args.fast, plots=not args.no_plots)
    res = summary.get("residual_sway_amplitude_rad")
    print(
        f"{args.model}: {summary['solver']['n_accepted']} steps, peak theta_x {summary['peak_theta_x_rad']:.4g} rad, "
        f"residual sway {res if res is None else f'{res:.4g}'} rad -> {args.output}"
    )
    return 0
