"""``spreadsim simulate SCENARIO --model rigid5|flex7 -o OUT``."""

from __future__ import annotations

import argparse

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
from spreadsim.model_names import ANALYTIC_MODELS as MODELS


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(
        sub,
        "simulate",
        help="simulate an analytic Lagrange model (rigid5 or flex7)",
        description="Integrate the equations of motion of an analytic model over simulation.t_end (compiled "
        "Dormand-Prince 5(4)) and write OUT/timeseries.nc and OUT/timeseries.csv (every state, drive "
        "force, energy and hopper position, with units), OUT/summary.json (peak and residual sway, "
        "solver statistics) and figures.",
        examples=[
            ("spreadsim simulate paper -o sim", "the rigid5 model of the paper's spreader"),
            (
                "spreadsim simulate paper --model flex7 -o sim7 --set drive.x.v_max=0.5",
                "the flexible-beam model, slower trolley",
            ),
            ("spreadsim simulate my_scenario.toml --model flex7 -o sim7 --no-plots", "data files only"),
        ],
    )
    add_scenario_arguments(p)
    p.add_argument("--model", choices=MODELS, default="rigid5", help="analytic model (default rigid5)")
    add_output_arguments(p)
    p.add_argument("--fast", action="store_true", help="looser tolerance (rtol >= 1e-6) for a first look")
    add_plots_argument(p, "PNG figures")
    add_verbosity_arguments(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spreadsim.stages import analytic as sim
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
