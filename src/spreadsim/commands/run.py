"""``spreadsim run SCENARIO -o OUT``: every stage of the chain in dependency order.

Results are cached per stage (see :mod:`spreadsim.chain.run`); ``OUT/summary.json``
merges the stages' summaries and ``OUT/report.html`` shows them.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from spreadsim.chain import registry as stages_module
from spreadsim.cli import (
    add_command,
    add_keep_failed,
    add_scenario_arguments,
    add_verbosity_arguments,
    enforce_checks,
    scenario_from_args,
)
from spreadsim.errors import StageError

#: The help text's description (plain text).
DESCRIPTION = (
    "Run every stage of the chain on a scenario, in dependency order: equations, the rigid5 and flex7 "
    "simulations, the slosh CFD, the beam FE, the multibody model, the vibration analysis and the motion "
    "plan. Each stage writes OUT/<stage>/ (NetCDF, CSV, figures, summary.json) and OUT/logs/<stage>.log; "
    "OUT/summary.json merges the stages' summaries and OUT/report.html shows them.\n\n"
    "Results are cached: a stage runs again only when a scenario value it read, a result it consumed or "
    "its code changed (docs/run.md)."
)


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(
        sub,
        "run",
        help="run the whole chain (all stages) on a scenario, with caching and a report",
        description=DESCRIPTION,
        examples=[
            ("spreadsim run paper -o out --fast", "the paper's spreader, coarse meshes and short times (about 2 min)"),
            ("spreadsim run paper -o out", "full resolution (about 8 min, mostly CFD and multibody)"),
            (
                "spreadsim run paper -o out --fast --set drive.x.v_max=0.5",
                "again with one change: only the stages that read it run",
            ),
            ("spreadsim run paper -o out --only simulate_rigid5 --only simulate_flex7", "two stages only"),
        ],
    )
    add_scenario_arguments(p)
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="output folder; each stage writes OUT/<stage>/")
    names = [s.name for s in stages_module.STAGES]
    p.add_argument(
        "--only",
        action="append",
        choices=names,
        default=[],
        metavar="STAGE",
        help=f"run only these stages ({', '.join(names)}); repeatable",
    )
    p.add_argument(
        "--skip",
        action="append",
        choices=names,
        default=[],
        metavar="STAGE",
        help="skip these stages (and what needs them); repeatable",
    )
    p.add_argument("--fast", action="store_true", help="coarse meshes and short times for a first look")
    p.add_argument(
        "--force", action="store_true", help="re-run the selected stages even if their cached results are current"
    )
    p.add_argument("--no-report", dest="report", action="store_false", help="do not write OUT/report.html")
    add_keep_failed(p)
    add_verbosity_arguments(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spreadsim.report.run import run_chain

    scenario = scenario_from_args(args)
    out = Path(args.output)
    try:
        result = run_chain(
            scenario,
            out,
            fast=args.fast,
            only=args.only,
            skip=args.skip,
            force=args.force,
            report=args.report,
            quiet=args.quiet,
            keep_failed=args.keep_failed,
            allow_large=args.allow_large,
        )
    except StageError as exc:
        print(
            f"spreadsim: error: stage {exc.stage!r} failed: {exc.reason}\n"
            f"--- last lines of {out / 'logs' / (exc.stage + '.log')} ---\n{exc.log_tail}\n---\n"
            f"earlier stages' results in {out} are complete and will be reused by the next run",
            file=sys.stderr,
        )
        return 1
    except KeyboardInterrupt:
        print(
            f"spreadsim: interrupted; the running stage left nothing, completed stages in {out} are kept",
            file=sys.stderr,
        )
        return 130
    enforce_checks(result.failed_checks, args, out)
    ran = sum(r.status == "ran" for r in result.records)
    cached = sum(r.status == "cached" for r in result.records)
    print(
        f"chain done in {result.wall_time_s:.1f} s: {ran} stage(s) ran, {cached} reused from the cache; summary: {result.summary_path}"
    )
    if result.report_path is not None:
        print(f"report: {result.report_path}")
    return 0
