"""``spreadsim plan SCENARIO -o OUT``: anti-sway motion planning of one axis's move."""

from __future__ import annotations

import argparse

from spreadsim.scenario import ScenarioError

from .options import check_work, message_printer, output_folder, scenario_from_args
from .table import DEFAULT_PROFILES


def run(args: argparse.Namespace) -> int:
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
    from spreadsim.lagrange.simulation import check_move_ends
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
