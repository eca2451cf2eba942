"""Every example script runs and its key numbers hold (scikit-fem's test_examples idea)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _run(name: str) -> str:
    res = subprocess.run([sys.executable, str(EXAMPLES / name)], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    return res.stdout


def test_sway_frequencies_example():
    out = _run("sway_frequencies.py")
    errors = [float(v) for v in re.findall(r"error ([+-][0-9.]+) %", out)]
    assert len(errors) == 2 and all(abs(e) < 0.1 for e in errors)
    assert re.search(r"residual sway [0-9.]+ mm", out)


@pytest.mark.heavy
def test_beam_deflection_example():
    out = _run("beam_deflection_along_span.py")
    worst = float(re.search(r"largest relative difference: ([0-9.e+-]+)", out).group(1))
    assert worst < 1e-4


def test_every_example_is_run_by_some_test():
    tests_text = "".join(p.read_text() for p in Path(__file__).parent.glob("test_*.py"))
    for example in EXAMPLES.glob("*.py"):
        assert example.name in tests_text, f"no test runs examples/{example.name}"


@pytest.mark.heavy
def test_study_beam_section_example(tmp_path):
    """examples/study_beam_section.toml, cut down with --set: the one-at-a-time sweeps give
    the steel mass slopes of the I-section (web: 2 t_w L rho per metre of height; flange:
    2 (2 b_f - 2 t_w) L rho per metre of thickness) and a deflection falling with height."""
    import json

    from spreadsim.scenario import load_scenario

    cut = ["design.samples=4", "sensitivity.steps=3", "optimize.population=4", "optimize.max_iterations=2"]
    cmd = [
        sys.executable,
        "-m",
        "spreadsim",
        "study",
        str(EXAMPLES / "study_beam_section.toml"),
        "-o",
        str(tmp_path),
        "--workers",
        "2",
        "--quiet",
    ]
    res = subprocess.run(cmd + [a for s in cut for a in ("--set", s)], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["n_ok"] == summary["n_points"] > 0 and summary["n_feasible"] > 0
    beams = load_scenario(None).machine.beams
    sweeps = summary["sensitivity"]["responses"]
    mass = sweeps["beam_steel_mass_kg"]["sweeps"]
    h, m_h = mass["machine.beams.section.height"]["x"], mass["machine.beams.section.height"]["y"]
    slope_h = 2 * beams.section.web_thickness * beams.span * beams.material.rho
    assert (m_h[-1] - m_h[0]) / (h[-1] - h[0]) == pytest.approx(slope_h, rel=1e-9)
    t, m_t = mass["machine.beams.section.flange_thickness"]["x"], mass["machine.beams.section.flange_thickness"]["y"]
    slope_t = 2 * (2 * beams.section.flange_width - 2 * beams.section.web_thickness) * beams.span * beams.material.rho
    assert (m_t[-1] - m_t[0]) / (t[-1] - t[0]) == pytest.approx(slope_t, rel=1e-9)
    z = sweeps["peak_z_m"]["sweeps"]["machine.beams.section.height"]["y"]
    assert z[0] > z[1] > z[2] > 0.0  # deeper beam, stiffer, less deflection
    for figure in ("scatter_matrix.png", "pareto.png", "sensitivity.png"):
        assert (tmp_path / figure).is_file()


def test_sway_vs_servo_bandwidth_example():
    """The parked sway tends to the free-trolley frequency for a soft drive loop and to
    the held pendulum for a stiff one; the damping peaks in between."""
    out = _run("sway_vs_servo_bandwidth.py")
    free, held = (float(v) for v in re.search(r"free trolley ([0-9.]+) Hz, held trolley ([0-9.]+) Hz", out).groups())
    rows = [tuple(float(v) for v in r) for r in re.findall(r"^\s+([0-9.]+)\s+([0-9.]+)\s+([0-9.]+)", out, re.M)]
    assert len(rows) == 9
    assert rows[0][1] == pytest.approx(free, rel=1e-3)
    assert rows[-1][1] == pytest.approx(held, rel=1e-3)
    damping = [r[2] for r in rows]
    assert max(damping) > 10 * max(damping[0], damping[-1])


@pytest.mark.heavy
def test_study_cycle_time_example(tmp_path):
    """examples/study_cycle_time.toml: with the plain trapezoid no acceleration limit of
    the grid meets the 0.01 rad residual sway; every shaped move does, and the fastest
    feasible move is a ZV-shaped one at the highest acceleration (its residual below 5 %
    of the trapezoid's at the same limit: Singer & Seering's zero vibration on the design
    mode, left only with what the nonlinear model adds)."""
    import pandas as pd

    cmd = [
        sys.executable,
        "-m",
        "spreadsim",
        "study",
        str(EXAMPLES / "study_cycle_time.toml"),
        "-o",
        str(tmp_path),
        "--workers",
        "2",
        "--quiet",
    ]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    frame = pd.read_csv(tmp_path / "results.csv").rename(columns={"drive.x.a_max_m/s2": "drive.x.a_max"})
    assert (frame["status"] == "ok").all() and len(frame) == 16
    sway = frame.set_index(["drive.x.shaper", "drive.x.a_max"])["residual_sway_amplitude_rad"]
    assert (sway.loc["none"] > 0.01).all()
    assert (sway.drop("none") <= 0.01).all()
    feasible = frame[frame["residual_sway_amplitude_rad"] <= 0.01]
    fastest = feasible.loc[feasible["move_end_s"].idxmin()]
    assert fastest["drive.x.shaper"] == "zv" and fastest["drive.x.a_max"] == 0.8
    for a_max in (0.2, 0.4, 0.6, 0.8):
        assert sway.loc[("zv", a_max)] < 0.05 * sway.loc[("none", a_max)]
    assert (tmp_path / "pareto.png").is_file()
