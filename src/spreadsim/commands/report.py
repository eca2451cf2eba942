"""``spreadsim report OUT``: rebuild ``OUT/report.html`` from the results in ``OUT``."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import SpreadsimError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="rebuild OUT/report.html from the results of 'spreadsim run'")
    p.add_argument("output", metavar="OUT", help="output folder of 'spreadsim run'")
    p.add_argument("--html", metavar="FILE", help="write the page here instead of OUT/report.html")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from ..report import build_report

    out = Path(args.output)
    if not (out / "summary.json").is_file():
        raise SpreadsimError(f"{out} holds no results of 'spreadsim run' (no summary.json)")
    path = build_report(out, Path(args.html) if args.html else None)
    print(f"report: {path}")
    return 0
