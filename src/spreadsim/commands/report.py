"""``spreadsim report OUT``: rebuild ``OUT/report.html`` from the results in ``OUT``."""

from __future__ import annotations

import argparse
from pathlib import Path

from spreadsim.errors import UsageError


def register(sub: argparse._SubParsersAction) -> None:
    from spreadsim.cli import add_command

    p = add_command(
        sub,
        "report",
        help="rebuild OUT/report.html from the results of 'spreadsim run'",
        description="Rebuild the HTML report of a chain run from the files in its output folder (summaries, figures, "
        "equations), without running any stage. 'spreadsim run' writes it anyway; this is for a page "
        "elsewhere or after a run with --no-report.",
        examples=[
            ("spreadsim report out", "rewrite out/report.html"),
            ("spreadsim report out --html /tmp/spreader.html", "the page somewhere else"),
            ("spreadsim report out --pdf", "also print it to out/report.pdf (headless Chromium)"),
        ],
    )
    p.add_argument("output", metavar="OUT", help="output folder of 'spreadsim run'")
    p.add_argument("--html", metavar="FILE", help="write the page here instead of OUT/report.html")
    p.add_argument(
        "--pdf",
        action="store_true",
        help="also print the page to OUT/report.pdf (beside --html FILE: FILE with .pdf) with headless Chromium, "
        "folded parts open",
    )
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    import json

    from spreadsim.report import build_report
    from spreadsim.results import marker_command

    out = Path(args.output)
    made_by = marker_command(out)
    if made_by not in (None, "", "run"):
        raise UsageError(
            f"{out} holds a spreadsim {made_by} result, not the results of 'spreadsim run'; "
            "give the folder of a 'spreadsim run' (its -o)"
        )
    if not (out / "summary.json").is_file():
        raise UsageError(f"{out} holds no results of 'spreadsim run' (no summary.json)")
    try:
        doc = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise UsageError(
            f"{out / 'summary.json'} is not a readable spreadsim summary ({exc}); run spreadsim run again"
        ) from None
    if not isinstance(doc, dict):
        raise UsageError(f"{out / 'summary.json'} is not a spreadsim summary (a JSON object); run spreadsim run again")
    html = Path(args.html) if args.html else out / "report.html"
    if html.exists() and html.is_dir():
        raise UsageError(f"--html {html}: is a folder")
    path = build_report(out, html)
    print(f"report: {path}")
    if args.pdf:
        from spreadsim.report.pdf import write_pdf

        print(f"report: {write_pdf(path, path.with_suffix('.pdf'))}")
    return 0
