"""The report in a real browser (headless Chromium): every image loads, is visible and
shows something, equations render, nothing is wider than the page, the verdict table with
its overall line leads, the scenario table comes folded after the results; ``--pdf``.

:func:`check_in_browser` is shared with the end-to-end test of ``spreadsim run``.
"""

from __future__ import annotations

import base64
import io
import os
import re
import shutil
from pathlib import Path

import pytest

from spreadsim.chain import registry as stages_module
from spreadsim.chain.registry import Stage
from spreadsim.report.run import run_chain
from spreadsim.scenario import load_scenario

from .test_report_build import FAKE_STAGES

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"
CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
    "--disable-sync", "--no-first-run", "--disable-default-apps", "--window-size=1280,1400",
)  # fmt: skip


def check_in_browser(page: Path, screenshot: Path, profile: Path) -> dict:
    """Open ``page`` in headless Chromium, return what the page shows, save a screenshot.

    Returns a dict with ``images`` (``[complete, naturalWidth, className, alt]`` per
    ``<img>``), ``drawn`` (per image: laid-out width and height [px], visible, share of
    its pixels that differ from its background colour, alt), ``equations`` (rendered
    equation images), ``latex_fallbacks`` (equations shown as source), ``title``,
    ``sections`` (titles in page order), ``section_ids``, ``overall`` (the verdict
    table's overall line), ``scenario_folded`` (the scenario table is a closed
    ``<details>``), ``overflow_px`` (how much wider than the window the page is).
    Chromium and chromedriver are stopped before return.
    """
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    assert Path(CHROMIUM).is_file() and Path(CHROMEDRIVER).is_file(), (
        "headless Chromium needed: apt-get install chromium chromium-driver (scripts/debian-packages.txt)"
    )
    profile.mkdir(parents=True, exist_ok=True)
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in (*CHROMIUM_FLAGS, f"--user-data-dir={profile}"):
        options.add_argument(flag)
    os.environ.setdefault("SE_AVOID_STATS", "true")
    driver = webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=options)
    try:
        driver.set_page_load_timeout(60)
        driver.get(page.resolve().as_uri())
        driver.execute_async_script(
            "const done = arguments[arguments.length - 1];"
            "Promise.all(Array.from(document.images).map(i => i.complete ? 0 : new Promise(r => { i.onload = i.onerror = r; })))"
            ".then(() => done(0));"
        )
        info = driver.execute_script(
            "return {title: document.title,"
            " images: Array.from(document.images).map(i => [i.complete, i.naturalWidth, i.className, i.alt.slice(0, 60)]),"
            " equations: document.querySelectorAll('.eq img').length,"
            " latex_fallbacks: document.querySelectorAll('pre.latex').length,"
            " sections: Array.from(document.querySelectorAll('section h2')).map(h => h.textContent),"
            " section_ids: Array.from(document.querySelectorAll('section')).map(s => s.id),"
            " overall: (document.getElementById('overall-verdict') || {textContent: null}).textContent,"
            " scenario_folded: (() => { const d = document.getElementById('scenario-table');"
            "   return !!d && d.tagName === 'DETAILS' && !d.open && !!d.closest('#scenario'); })(),"
            " overflow_px: document.documentElement.scrollWidth - window.innerWidth,"
            " external: performance.getEntriesByType('resource').map(e => e.name)"
            ".filter(n => !n.startsWith('data:') && !n.startsWith('file:'))};"
        )
        info["drawn"] = driver.execute_script(DRAWN_IMAGES)
        shot = driver.execute_cdp_cmd("Page.captureScreenshot", {"format": "png"})
        screenshot.write_bytes(base64.b64decode(shot["data"]))
    finally:
        driver.quit()
    return info


#: Per ``<img>``: its laid-out size, whether it is visible, and the share of its pixels
#: (drawn onto a canvas, at most 400 px wide) that differ from the colour of its corner.
DRAWN_IMAGES = """
return Array.from(document.images).map(i => {
  const r = i.getBoundingClientRect(), cs = getComputedStyle(i);
  let filled = -1;
  try {
    const w = Math.max(1, Math.min(i.naturalWidth, 400)), h = Math.max(1, Math.round(i.naturalHeight * w / Math.max(1, i.naturalWidth)));
    const c = document.createElement('canvas'); c.width = w; c.height = h;
    const g = c.getContext('2d'); g.drawImage(i, 0, 0, w, h);
    const d = g.getImageData(0, 0, w, h).data; let n = 0;
    for (let k = 0; k < d.length; k += 4)
      if (Math.abs(d[k] - d[0]) + Math.abs(d[k + 1] - d[1]) + Math.abs(d[k + 2] - d[2]) + Math.abs(d[k + 3] - d[3]) > 48) n++;
    filled = n / (w * h);
  } catch (e) { filled = -2; }
  return [r.width, r.height, r.width > 0 && r.height > 0 && cs.visibility !== 'hidden' && cs.display !== 'none', \
filled, i.alt.slice(0, 60)];
});
"""

#: Smallest share of an image's pixels that must differ from its background (an equation's glyphs: a few per cent).
MIN_FILLED = 0.002


def assert_page_ok(info: dict, min_images: int, min_equations: int) -> None:
    """Every image decoded, visible and not empty (pixels other than its background),
    equations rendered as images, nothing wider than the window, nothing fetched from the network."""
    broken = [img for img in info["images"] if not (img[0] and img[1] > 0)]
    assert not broken, f"images that did not load: {broken}"
    hidden = [img for img in info["drawn"] if not img[2]]
    assert not hidden, f"images not visible on the page: {hidden}"
    empty = [img for img in info["drawn"] if img[3] < MIN_FILLED]
    assert not empty, f"images that show nothing but their background (or could not be read back): {empty}"
    assert len(info["images"]) >= min_images
    assert info["equations"] >= min_equations
    assert info["latex_fallbacks"] == 0
    assert info["overflow_px"] <= 0, f"the page is {info['overflow_px']} px wider than the window"
    assert info["external"] == []


def assert_report_layout(info: dict) -> None:
    """The verdict table with its overall line leads the results; the scenario table is
    folded (a closed ``<details>``) after every stage's results."""
    ids = info["section_ids"]
    assert ids[:2] == ["run", "verdicts"], ids
    assert info["overall"] and info["overall"].startswith("Overall:"), info["overall"]
    stage_sections = [i for i, s in enumerate(ids) if s.startswith("stage-")]
    assert stage_sections and ids.index("scenario") > max(stage_sections), ids
    assert info["scenario_folded"]


@pytest.mark.heavy
def test_report_renders_in_headless_chromium(tmp_path, monkeypatch):
    monkeypatch.setattr(stages_module, "STAGES", (*FAKE_STAGES, Stage("not_run", "a stage skipped here", "x:y")))
    out = tmp_path / "out"
    run_chain(load_scenario(None), out, skip=["not_run"], stream=open(os.devnull, "w"), keep_failed=True)
    page = out / "report.html"
    text = page.read_text()
    assert "http://" not in text and "https://" not in text
    info = check_in_browser(page, tmp_path / "report.png", tmp_path / "chromium-profile")
    assert_page_ok(info, min_images=4, min_equations=3)
    assert_report_layout(info)
    assert "not_run" in " ".join(info["sections"])
    assert any(
        src.startswith("data:image/svg+xml") for src in re.findall(r'<img [^>]*src="([^"]+)"', text)
    )  # figures as SVG
    assert (tmp_path / "report.png").stat().st_size > 10_000
    # a broken image is detected (the check can fail)
    first = re.search(r'src="data:image/[a-z+]+;base64,', text).group(0)
    page.write_text(text.replace(first, first + "AAAA", 1))
    info = check_in_browser(page, tmp_path / "broken.png", tmp_path / "chromium-profile")
    with pytest.raises(AssertionError, match="did not load"):
        assert_page_ok(info, min_images=4, min_equations=3)
    # ... and so is an image that loads but shows nothing (a blank white picture)
    page.write_text(re.sub(r'src="data:image/svg\+xml;base64,[^"]+"', f'src="{_blank_png()}"', text, count=1))
    info = check_in_browser(page, tmp_path / "blank.png", tmp_path / "chromium-profile")
    with pytest.raises(AssertionError, match="show nothing"):
        assert_page_ok(info, min_images=4, min_equations=3)
    # ... and a scenario table before the results, or unfolded
    page.write_text(text.replace("<details id='scenario-table'>", "<details id='scenario-table' open>"))
    info = check_in_browser(page, tmp_path / "open.png", tmp_path / "chromium-profile")
    with pytest.raises(AssertionError):
        assert_report_layout(info)


def _blank_png() -> str:
    """A data URI of a white 200 x 100 PNG."""
    from PIL import Image

    buffer = io.BytesIO()
    Image.new("RGB", (200, 100), "white").save(buffer, format="PNG")
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


def test_report_pdf_through_headless_chromium(tmp_path, monkeypatch, capsys):
    from spreadsim.cli import main
    from spreadsim.report import pdf as pdf_module

    monkeypatch.setattr(stages_module, "STAGES", FAKE_STAGES)
    out = tmp_path / "out"
    run_chain(load_scenario(None), out, stream=open(os.devnull, "w"), keep_failed=True)  # the fake slosh fails a check
    assert main(["report", str(out), "--pdf"]) == 0
    pdf = (out / "report.pdf").read_bytes()
    assert pdf.startswith(b"%PDF") and len(pdf) > 20_000
    assert (
        pdf.count(b"/Type /Page") - pdf.count(b"/Type /Pages") >= 2
    )  # more than one page: the whole report, details open
    assert f"report: {out / 'report.pdf'}" in capsys.readouterr().out
    # without a browser: one line saying what to install, exit code 2
    monkeypatch.setattr(pdf_module, "find_browser", lambda: None)
    assert main(["report", str(out), "--pdf"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "needs headless Chromium" in err[0] and "apt-get install chromium" in err[0]
