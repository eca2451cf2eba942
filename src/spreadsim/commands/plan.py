"""``spreadsim plan SCENARIO -o OUT``: anti-sway motion planning of one axis's move."""

from __future__ import annotations

import argparse

from spreadsim.cli import (
    add_command,
    add_output_arguments,
    add_plots_argument,
    add_scenario_arguments,
    add_verbosity_arguments,
    check_work,
    message_printer,
    output_folder,
    scenario_from_args,
)
from spreadsim.scenario import ScenarioError

#: the default of --profiles (kept here so that --help imports no model)
DEFAULT_PROFILES = ("trapezoid", "zv", "zvd", "ei", "optimal")


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(
        sub,
        "plan",
        help="compare move profiles (trapezoid, ZV, ZVD, EI and optimal input shapers) for residual sway on the models",
        description="Shape the scenario's move with input shapers designed on the hopper's sway mode and compare move time "
        "and residual sway (and slosh) on flex7 and, with --check, the multibody model and the CFD. Writes "
        "OUT/profiles.csv, figures and OUT/summary.json (docs/motion.md).",
        examples=[
            ("spreadsim plan paper -o plan", "every profile on flex7"),
            (
                "spreadsim plan paper -o plan --profiles trapezoid,zv --check flex7,multibody",
                "two profiles, also on the multibody model",
            ),
            ("spreadsim plan paper -o plan_y --axis y", "the cart's move instead of the trolley's"),
        ],
    )
    add_scenario_arguments(p)
    add_output_arguments(p)
    p.add_argument(
        "--axis", choices=("x", "y"), default="x", help="the drive whose move is shaped (default x, the trolley)"
    )
    p.add_argument(
        "--profiles",
        default=",".join(DEFAULT_PROFILES),
        metavar="LIST",
        help="comma-separated profiles among trapezoid, zv, zvd, ei, optimal (default all)",
    )
    p.add_argument(
        "--check",
        default="flex7",
        metavar="LIST",
        help="comma-separated models among flex7, multibody, slosh (default flex7; the CFD takes minutes per profile)",
    )
    add_plots_argument(p, "PNG figures")
    add_verbosity_arguments(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    import time

    import numpy as np

    from spreadsim.results import provenance, write_summary
    from spreadsim.stages.workload import plan_work
    from spreadsim.standalone import write_plan

    t0 = time.perf_counter()
    scenario = scenario_from_args(args)
    profiles = [p.strip() for p in args.profiles.split(",") if p.strip()]
    checks = [c.strip() for c in args.check.split(",") if c.strip()]
    if not profiles:
        raise ScenarioError(
            "--profiles", f"names no profile (got {args.profiles!r}); give some of {', '.join(DEFAULT_PROFILES)}"
        )
    if not checks:
        raise ScenarioError("--check", f"names no model (got {args.check!r}); give some of flex7, multibody, slosh")
    from spreadsim.analytic.simulation import check_move_ends
    from spreadsim.motion.shapers import UNSHAPED

    check_move_ends(scenario, {"x": UNSHAPED, "y": UNSHAPED}, axes=(args.axis,))  # the plain move, before its estimate
    check_work(plan_work(scenario, args.axis, profiles, checks), args)
    with output_folder(args, "plan") as folder:
        summary = write_plan(
            scenario, args.axis, profiles, checks, folder, say=message_printer(args), plots=not args.no_plots
        )
        summary["provenance"] = provenance(scenario, command="plan")
        summary["wall_time_s"] = time.perf_counter() - t0
        write_summary(folder, summary)
    for row in summary["profiles"]:
        residual = row.get("flex7_residual_sway_rad")
        print(
            f"{row['profile']:>9}: move {row['move_time_s']:.2f} s"
            + (f", residual sway {np.degrees(residual):.3f} deg (flex7)" if residual is not None else "")
        )
    print(f"plan -> {args.output}")
    return 0
