"""``spreadsim run SCENARIO -o OUT``: every stage of the chain in dependency order.

Results are cached per stage (see :mod:`spreadsim.chain.run`); ``OUT/summary.json``
merges the stages' summaries and ``OUT/report.html`` shows them.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from spreadsim.errors import StageError

from .options import enforce_checks, scenario_from_args


def run(args: argparse.Namespace) -> int:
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
