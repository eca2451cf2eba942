"""End to end: ``spreadsim run paper --fast`` through every real stage, the cache, a
partial re-run after a drive change, a real stage failure, and the report in Chromium."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from spreadsim.chain.cache import STAGE_META
from spreadsim.chain.plan import order_stages
from spreadsim.chain.registry import STAGES
from spreadsim.machine.slosh_case import FAST_T_END
from spreadsim.results import is_complete
from spreadsim.scenario import load_scenario

from .test_report_browser import assert_page_ok, check_in_browser

CMD = [sys.executable, "-m", "spreadsim"]


def _run(out: Path, *extra: str, env: dict | None = None) -> tuple[subprocess.CompletedProcess, float]:
    t0 = time.perf_counter()
    proc = subprocess.run(
        [*CMD, "run", "paper", "-o", str(out), "--fast", *extra], capture_output=True, text=True, timeout=900, env=env
    )
    return proc, time.perf_counter() - t0


def _reads(out: Path, name: str) -> list[str]:
    return json.loads((out / name / STAGE_META).read_text())["reads"]


def _statuses(out: Path) -> dict[str, str]:
    return {r["name"]: r["status"] for r in json.loads((out / "summary.json").read_text())["run"]}


@pytest.mark.slow
def test_fast_paper_chain_caches_reruns_dependents_and_reports(tmp_path, fast_chain):
    out = tmp_path / "out"
    names = [s.name for s in order_stages(STAGES)]

    # the first run is the session's fast chain (shared with the file-convention tests), copied to be changed here
    first, t_first = fast_chain, fast_chain.wall_time_s
    assert first.returncode == 0, first.stderr[-3000:]
    shutil.copytree(fast_chain.out, out, symlinks=True)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "complete"
    assert set(summary["stages"]) == set(names)  # every stage's summary, merged
    for name in names:
        assert is_complete(out / name) and (out / name / "summary.json").is_file()
        assert (out / "logs" / f"{name}.log").is_file()
    assert set(_statuses(out).values()) == {"ran"}
    assert "ETA" in first.stderr and "report:" in first.stdout

    second, t_second = _run(out)
    assert second.returncode == 0, second.stderr[-3000:]
    assert set(_statuses(out).values()) == {"cached"}
    assert t_second < 0.5 * t_first, (t_first, t_second)

    # one drive parameter: exactly the stages that read it when they ran, and those that
    # consume a changed result of theirs, re-run
    readers = {
        n for n in names if any("drive.x.v_max" == k or "drive.x.v_max".startswith(k + ".") for k in _reads(out, n))
    }
    assert {"simulate_rigid5", "simulate_flex7", "multibody"} <= readers
    assert not {"equations", "slosh", "beam"} & readers
    third, t_third = _run(out, "--set", "drive.x.v_max=0.5")
    assert third.returncode == 0, third.stderr[-3000:]
    statuses = _statuses(out)
    assert {n for n, s in statuses.items() if s == "ran"} == readers
    assert {n for n, s in statuses.items() if s == "cached"} == set(names) - readers
    summary = json.loads((out / "summary.json").read_text())
    faster = summary["stages"]["simulate_rigid5"]
    # the trapezoid's end: start + distance / v_max + v_max / a_max (0.5 + 4 / 0.5 + 0.5 / 0.4 s)
    drive = load_scenario(None).drive.x
    assert faster["move_end_s"] == pytest.approx(drive.start_time + drive.distance / 0.5 + 0.5 / drive.a_max, rel=1e-12)
    slower = json.loads((fast_chain.out / "simulate_rigid5" / "summary.json").read_text())
    assert faster["peak_theta_x_rad"] != pytest.approx(slower["peak_theta_x_rad"], rel=1e-3)

    # the CFD's result reaches the multibody model: a stiffer concrete re-runs the CFD and
    # the multibody stage (its slosh model is calibrated from the CFD), and its results change
    sway = summary["stages"]["multibody"]["peak_hopper_sway_m"]
    viscous, _ = _run(out, "--set", "drive.x.v_max=0.5", "--set", "concrete.viscosity=60")
    assert viscous.returncode == 0, viscous.stderr[-3000:]
    statuses = _statuses(out)
    ran = {n for n, s in statuses.items() if s == "ran"}
    assert {"slosh", "multibody"} <= ran and not {"beam", "equations", "simulate_rigid5", "simulate_flex7"} & ran
    assert ("vibration" in ran) == bool(
        load_scenario(None).vibration.slosh_modes
    )  # it reads the slosh model only with slosh modes
    summary = json.loads((out / "summary.json").read_text())
    mb = summary["stages"]["multibody"]
    assert mb["slosh_model"]["source"] == "CFD calibration", mb["slosh_model"]
    assert mb["peak_hopper_sway_m"] != pytest.approx(sway, rel=1e-6)
    # a deeper beam section: the beam FE and everything fed by the modal file or the section
    deep, _ = _run(
        out, "--set", "drive.x.v_max=0.5", "--set", "concrete.viscosity=60", "--set", "machine.beams.section.height=0.6"
    )
    assert deep.returncode == 0, deep.stderr[-3000:]
    statuses = _statuses(out)
    assert {n for n, s in statuses.items() if s == "ran"} == {"beam", "simulate_flex7", "multibody", "vibration"}
    assert statuses["slosh"] == "cached" and statuses["simulate_rigid5"] == "cached"

    # the report of the complete run, in a real browser
    page = out / "report.html"
    text = page.read_text()
    for caption in ("Fig. 7 analogue", "Fig. 8 analogue", "Fig. 10 analogue", "time of the highest concrete surface"):
        assert caption in text
    n_equations = len(json.loads((out / "equations" / "equations.json").read_text())["equations"])
    info = check_in_browser(page, out / "report_screenshot.png", tmp_path / "chromium-profile")
    n_png = sum(len(list((out / n).glob("*.png"))) for n in names if n != "equations")
    assert_page_ok(info, min_images=n_png + n_equations, min_equations=n_equations)

    # a real stage failure: the CFD cannot start (OpenFOAM not on PATH) after a slosh change
    env = dict(os.environ, PATH=str(Path(sys.executable).parent))
    base = ("--set", "drive.x.v_max=0.5", "--set", "concrete.viscosity=60", "--set", "machine.beams.section.height=0.6")
    failed, _ = _run(out, *base, "--set", "slosh.t_end=0.8", env=env)
    assert failed.returncode == 1
    assert "stage 'slosh' failed" in failed.stderr and "not found" in failed.stderr
    statuses = _statuses(out)
    assert statuses["slosh"] == "failed"
    assert statuses["equations"] == "cached" and statuses["simulate_rigid5"] == "cached"
    assert all(statuses[n] in ("kept", "not run") for n in names[names.index("slosh") + 1 :])
    assert is_complete(out / "slosh")  # the earlier slosh result (fast: the paper's 4 s, at most 6 s) is untouched ...
    assert json.loads((out / "slosh" / "summary.json").read_text())["t_end_s"] == pytest.approx(
        min(load_scenario(None).slosh.t_end, FAST_T_END)
    )
    again, _ = _run(out, *base)  # ... and every earlier result is reused
    assert again.returncode == 0 and set(_statuses(out).values()) == {"cached"}, again.stderr[-3000:]

    print(f"fast chain: first {t_first:.1f} s, cached {t_second:.1f} s, drive change {t_third:.1f} s")
