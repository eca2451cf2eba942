"""``spreadsim report OUT``: rebuild ``OUT/report.html`` from the results in ``OUT``."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

from spreadsim.errors import UsageError


def run(args: argparse.Namespace) -> int:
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
    if args.html and _someone_elses(html, _is_report_html):
        raise UsageError(
            f"--html {html}: the file exists and is no spreadsim report, which the report would overwrite; "
            "choose another file name, or move the file away"
        )
    pdf = html.with_suffix(".pdf")
    if args.pdf and (pdf.is_dir() or _someone_elses(pdf, _is_report_pdf)):
        raise UsageError(
            f"--pdf: {pdf} exists and is no spreadsim report, which the printed report would overwrite; "
            + ("choose another --html file name" if args.html else "move it away")
        )
    path = build_report(out, html)
    print(f"report: {path}")
    if args.pdf:
        from spreadsim.report.pdf import write_pdf

        print(f"report: {write_pdf(path, path.with_suffix('.pdf'))}")
    return 0


#: What the head of every page of :func:`spreadsim.report.build_report` holds.
REPORT_TITLE = "<title>spreadsim report"
#: The title of the printed page (``spreadsim report ...``) in a PDF's information
#: dictionary: a PDF string, as text or in UTF-16 (hex digits after the byte-order mark).
PDF_TITLES = (
    b"/Title (spreadsim report",
    b"/Title <FEFF" + "spreadsim report".encode("utf-16-be").hex().upper().encode(),
)


def _someone_elses(path: Path, ours: Callable[[bytes], bool]) -> bool:
    """Whether ``path`` exists (a link counts) and is not a file that ``ours`` recognizes
    from its first and last 64 kB: the command would overwrite a file it did not write."""
    if not (path.exists() or path.is_symlink()):
        return False
    if path.is_symlink() or not path.is_file():
        return True
    try:
        with open(path, "rb") as fh:
            head = fh.read(65536)
            fh.seek(max(len(head), path.stat().st_size - 65536))
            tail = fh.read(65536)
    except OSError:
        return True
    return not ours(head + tail)


def _is_report_html(data: bytes) -> bool:
    """A page of :func:`spreadsim.report.build_report` (its title in the head)."""
    return REPORT_TITLE.encode() in data[:4096]


def _is_report_pdf(data: bytes) -> bool:
    """A report printed by :func:`spreadsim.report.pdf.write_pdf` (its title in the PDF's information)."""
    return data.startswith(b"%PDF-") and any(title in data for title in PDF_TITLES)
