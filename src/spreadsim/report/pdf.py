"""``spreadsim report OUT --pdf``: the report page printed to PDF by headless Chromium,
the browser the report tests drive (scripts/debian-packages.txt: ``chromium``)."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from spreadsim.errors import UsageError

__all__ = ["write_pdf", "find_browser", "BROWSERS"]

#: Executable names of headless Chromium, tried in this order.
BROWSERS: tuple[str, ...] = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def find_browser() -> str | None:
    """The first of :data:`BROWSERS` on ``PATH`` (or ``/usr/bin/chromium``), or None."""
    for name in BROWSERS:
        found = shutil.which(name)
        if found:
            return found
    return "/usr/bin/chromium" if Path("/usr/bin/chromium").is_file() else None


def write_pdf(html: str | Path, pdf: str | Path, browser: str | None = None, timeout: float = 180.0) -> Path:
    """Print the page ``html`` to ``pdf`` with headless Chromium.

    The folded parts of the page (``<details>``: the scenario table, the key numbers)
    are printed open; the page's own print style drops the contents list.

    Parameters
    ----------
    html
        The report page (self-contained: nothing is fetched).
    pdf
        The PDF file to write.
    browser
        Chromium executable; default :func:`find_browser`.
    timeout
        Longest time the browser may take [s].

    Returns
    -------
    Path
        ``pdf``.

    Raises
    ------
    UsageError
        No browser, or the browser failed or wrote no PDF.
    """
    exe = browser or find_browser()
    if exe is None:
        raise UsageError(
            "--pdf needs headless Chromium, which is not installed (apt-get install chromium; scripts/setup.sh installs it)"
        )
    html, pdf = Path(html).resolve(), Path(pdf).resolve()
    with tempfile.TemporaryDirectory(prefix="spreadsim-pdf-") as tmp:
        page = Path(tmp) / "report.html"
        page.write_text(html.read_text(encoding="utf-8").replace("<details", "<details open"), encoding="utf-8")
        target = Path(tmp) / "report.pdf"
        cmd = [
            exe,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            f"--user-data-dir={Path(tmp) / 'profile'}",
            "--no-pdf-header-footer",
            "--run-all-compositor-stages-before-draw",
            f"--print-to-pdf={target}",
            page.as_uri(),
        ]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=dict(os.environ, HOME=tmp))
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise UsageError(f"--pdf: {exe} did not print the page: {exc}") from None
        if not target.is_file() or target.stat().st_size == 0:
            tail = (proc.stderr or proc.stdout or "").strip().splitlines()[-1:] or [f"exit code {proc.returncode}"]
            raise UsageError(f"--pdf: {exe} wrote no PDF ({tail[0]})")
        pdf.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(str(target), pdf)
    return pdf
