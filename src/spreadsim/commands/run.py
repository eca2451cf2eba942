"""``spreadsim run SCENARIO -o OUT``: every stage of the chain in dependency order.

Results are cached per stage (see :mod:`spreadsim.orchestrate`); ``OUT/summary.json``
merges the stages' summaries and ``OUT/report.html`` shows them.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .. import stages as stages_module
from ..cli import add_scenario_arguments, scenario_from_args
from ..errors import StageError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run the whole chain (all stages) on a scenario, with caching and a report")
    add_scenario_arguments(p)
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="output folder; each stage writes OUT/<stage>/")
    names = [s.name for s in stages_module.STAGES]
    p.add_argument("--only", action="append", choices=names, default=[], metavar="STAGE", help=f"run only these stages ({', '.join(names)}); repeatable")
    p.add_argument("--skip", action="append", choices=names, default=[], metavar="STAGE", help="skip these stages (and what needs them); repeatable")
    p.add_argument("--fast", action="store_true", help="coarse meshes and short times for a first look")
    p.add_argument("--force", action="store_true", help="re-run the selected stages even if their cached results are current")
    p.add_argument("--no-report", dest="report", action="store_false", help="do not write OUT/report.html")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from ..orchestrate import run_chain

    scenario = scenario_from_args(args)
    out = Path(args.output)
    try:
        result = run_chain(scenario, out, fast=args.fast, only=args.only, skip=args.skip, force=args.force, report=args.report)
    except StageError as exc:
        print(
            f"spreadsim: error: stage {exc.stage!r} failed: {exc.reason}\n"
            f"--- last lines of {out / 'logs' / (exc.stage + '.log')} ---\n{exc.log_tail}\n---\n"
            f"earlier stages' results in {out} are complete and will be reused by the next run",
            file=sys.stderr,
        )
        return 1
    except KeyboardInterrupt:
        print(f"spreadsim: interrupted; the running stage left nothing, completed stages in {out} are kept", file=sys.stderr)
        return 130
    ran = sum(r.status == "ran" for r in result.records)
    cached = sum(r.status == "cached" for r in result.records)
    print(f"chain done in {result.wall_time_s:.1f} s: {ran} stage(s) ran, {cached} reused from the cache; summary: {result.summary_path}")
    if result.report_path is not None:
        print(f"report: {result.report_path}")
    return 0
