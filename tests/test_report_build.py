"""The HTML report: built from results only, scenario sources, equations, figures,
comparison with the paper and analytic checks, ``spreadsim report`` rebuild."""

from __future__ import annotations

import io
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from spreadsim import stages as stages_module
from spreadsim.cli import main
from spreadsim.orchestrate import run_chain
from spreadsim.report.build import Check, _sway_frequency
from spreadsim.report.equations import break_latex, mathtext_compatible, parse_latex, render_latex_lines
from spreadsim.report.scenario_table import doc_sources, scenario_rows
from spreadsim.scenario import load_scenario
from spreadsim.stages import Stage

SAMPLE_LATEX = r"""% spreadsim model toy: M(q) \ddot q = f(q, \dot q, t, u)
\begin{align}
T &= \frac{M \dot{x}^{2}}{2} + \frac{m \left(l^{2} \dot{\theta_x}^{2} + 2 l \dot{\theta_x} \dot{x} \cos{\left(\theta_x \right)} + \dot{x}^{2}\right)}{2} \\
V &= - g l m \cos{\left(\theta_x \right)}
\end{align}
\begin{align}
&B_x \dot{x} - f_x + l m \ddot{\theta_x} \cos{\left(\theta_x \right)} - l m \dot{\theta_x}^{2} \sin{\left(\theta_x \right)} + \ddot{x} \left(M + m\right) = 0 && (x) \\
&g l m \sin{\left(\theta_x \right)} + l^{2} m \ddot{\theta_x} + l m \ddot{x} \cos{\left(\theta_x \right)} = 0 && (\theta_x)
\end{align}"""


def _png(path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4, 2.5))
    ax.plot([0, 1, 2], [0, 1, 0])
    ax.set_title(title)
    fig.savefig(path, dpi=60)
    plt.close(fig)


def fake_equations(scenario, folder: Path, options) -> dict:
    eqs = parse_latex("toy", SAMPLE_LATEX)
    records = []
    for k, eq in enumerate(eqs):
        lines = break_latex(eq.latex, width=60)
        render_latex_lines(lines, folder / f"toy_{k}.png")
        records.append({"model": "toy", "label": eq.label, "kind": eq.kind, "latex": eq.latex, "lines": lines, "image": f"toy_{k}.png"})
    render_latex_lines([r"M(q)\,\ddot{q} = f"], folder / "headline.png")
    (folder / "equations.json").write_text(json.dumps({"headline": {"latex": "M", "image": "headline.png"}, "equations": records}))
    return {"n_equations": len(records)}


def fake_slosh(scenario, folder: Path, options) -> dict:
    t = np.arange(0.0, 3.0, 0.005)
    eta = 0.1 * np.exp(-t) * np.cos(2 * np.pi * t)
    np.savetxt(folder / "surface.csv", np.column_stack([t, eta, -eta]), delimiter=",", header="t_s,eta_left_obs_m,eta_right_obs_m", comments="")
    _png(folder / "snapshots.png", "snapshots")
    _png(folder / "peak_map.png", "peak")
    return {"peak_time_s": 0.45, "settle_time_s": None, "t_end_s": 1.0, "peak_height_m": 0.11,
            "first_mode_hz": 0.6, "first_mode_potential_theory_hz": 0.635, "first_mode_damping_ratio": 0.1,
            "volume_change_max_rel": 1e-6,
            "checks": [{"quantity": "wall pressure vs hydrostatic", "ours": 14.2, "reference": 14.1, "unit": "kPa",
                        "tolerance": 0.001, "reference_source": "rho g h"}]}


def fake_rigid5(scenario, folder: Path, options) -> dict:
    t = np.arange(0.0, 30.0, 0.01)
    f = math.sqrt(scenario.environment.gravity / scenario.machine.hopper.length) / (2 * math.pi)
    theta = np.where(t > 5.0, 0.05 * np.sin(2 * math.pi * f * (t - 5.0)), 0.0)
    np.savetxt(folder / "timeseries.csv", np.column_stack([t, theta]), delimiter=",", header="t_s,theta_x_rad", comments="")
    _png(folder / "sway.png", "sway")
    _png(folder / "extra_curve.png", "extra")
    return {"move_end_s": 5.0, "peak_sway_x_m": 0.06, "figures": {"extra_curve.png": "A curve the stage captioned itself."}}


FAKE_STAGES = (
    Stage("equations", "equations (fake)", f"{__name__}:fake_equations"),
    Stage("simulate_rigid5", "rigid5 (fake)", f"{__name__}:fake_rigid5"),
    Stage("slosh", "slosh (fake)", f"{__name__}:fake_slosh"),
)


@pytest.fixture
def built(tmp_path, monkeypatch):
    monkeypatch.setattr(stages_module, "STAGES", (*FAKE_STAGES, Stage("beam", "beam (not run here)", "x:y")))
    out = tmp_path / "out"
    run_chain(load_scenario(None, ["machine.hopper.mass=7500"]), out, skip=["beam"], stream=io.StringIO())
    return out


def _text(html: str) -> str:
    return re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", html))


def test_report_is_self_contained_and_shows_results_scenario_and_checks(built):
    html = (built / "report.html").read_text()
    text = _text(html)
    assert "http://" not in html and "https://" not in html
    images = re.findall(r'<img [^>]*src="([^"]+)"', html)
    assert images and all(src.startswith("data:image/") for src in images)
    # scenario table: sources marked, a changed value highlighted with the paper scenario's value
    assert "badge assumed" in html and "badge paper" in html
    assert re.search(r"<tr class='changed'><td><code>machine.hopper.mass</code></td><td class='num'>7500 .*?paper scenario: 7000", html)
    assert "machine.beams.material.E" in text
    # equations: one image per row of the align blocks, with labels
    assert html.count('class="eqimg"') == 4 + 1
    assert "equation of motion of θ_x" in text
    # figures with captions, the stage's own caption first
    assert "Fig. 7 analogue" in text and "Fig. 8 analogue" in text
    assert "A curve the stage captioned itself." in text
    # a stage that did not run says so
    assert re.search(r"Stage beam did not run in this output folder \(skipped", text)
    # comparison: the paper's 0.5 s peak, the settle time not reached in a 1 s run, the pendulum check
    assert "time of the highest concrete surface" in text and "paper: t = 0.5 s" in text
    assert "not reached: this run simulated 1 s" in text
    ratio = re.search(r"largest surface elevation after 2.5 s / its peak ([0-9.]+)", text)
    assert float(ratio.group(1)) == pytest.approx(math.exp(-2.5), rel=0.02)
    assert re.search(r"residual sway frequency vs pendulum.*?agrees", text)
    assert re.search(r"wall pressure vs hydrostatic 14.2 kPa 14.1 kPa rho g h \+0.71 % differs", text)  # a stage's own check
    # versions and timings
    assert "numpy" in text and "Versions and timings" in text


def test_spreadsim_report_rebuilds_the_page_from_results(built, tmp_path, capsys):
    page = built / "report.html"
    before = _text(page.read_text())
    page.unlink()
    assert main(["report", str(built)]) == 0
    after = _text(page.read_text())
    strip = lambda s: re.sub(r"page built \S+", "", s)  # noqa: E731
    assert strip(after) == strip(before)
    assert main(["report", str(tmp_path / "nothing")]) == 2
    assert "no results" in capsys.readouterr().err


def test_latex_rows_parse_break_and_typeset(tmp_path):
    eqs = parse_latex("toy", SAMPLE_LATEX)
    assert [(e.label, e.kind) for e in eqs] == [("T", "energy"), ("V", "energy"), ("x", "motion"), ("\\theta_x", "motion")]
    assert eqs[2].latex.endswith("= 0") and "&" not in eqs[2].latex
    for eq in eqs:
        lines = break_latex(eq.latex, width=50)
        assert " ".join(lines).split() == eq.latex.split()  # nothing lost or reordered
        for line in lines:
            assert line.count("{") == line.count("}")
            assert len(re.findall(r"\\left\b", line)) == len(re.findall(r"\\right\b", line))
    assert len(break_latex(eqs[2].latex, width=50)) > 1
    assert mathtext_compatible(r"\dot{\theta_x}^{2} + \ddot{\theta_M}") == r"\dot{\theta}_x^{2} + \ddot{\theta}_M"
    png = render_latex_lines(break_latex(eqs[2].latex, width=50), tmp_path / "x.png")
    from PIL import Image

    w, h = Image.open(png).size
    assert w > 200 and h > 40
    with pytest.raises(ValueError):
        render_latex_lines([r"\begin{unsupported} x"], tmp_path / "bad.png")


def test_scenario_sources_come_from_the_docs_tables():
    sources = doc_sources()
    assert sources["machine.beams.material.E"][0] == "paper"
    assert sources["machine.trolley.mass"][0] == "assumed"
    assert sources["concrete.density"][0] == "paper"
    assert "drive.x.force_start" in sources  # a relative name in a multi-key row
    rows = {r.key: r for r in scenario_rows(load_scenario(None, ["drive.x.v_max=0.5"]).to_dict(), sources=sources)}
    assert rows["machine.beams.mesh.elements_along"].source == "assumed"  # via machine.beams.mesh.*
    assert rows["slosh.initial_velocity"].source == "paper"
    assert rows["drive.x.v_max"].changed and not rows["drive.x.a_max"].changed
    assert rows["machine.trolley.mass"].unit == "kg"


def test_check_verdicts_and_sway_frequency_from_a_time_series(tmp_path):
    assert Check("g", "q", 1.02, 1.0, "ref", "Hz", 0.03).verdict == "agrees"
    assert Check("g", "q", 1.05, 1.0, "ref", "Hz", 0.03).verdict == "differs"
    assert Check("g", "q", 0.3, 0.5, "ref", "s", None, True).deviation == pytest.approx(-0.2)
    assert Check("g", "q", None, 0.5, "ref", "s", 0.1, True).verdict == "n/a"
    t = np.arange(0.0, 40.0, 0.01)
    for header in ("t_s,theta_x_rad", "t,theta_x"):  # the columns with their units, and those of results written before
        np.savetxt(tmp_path / "timeseries.csv", np.column_stack([t, 0.1 * np.cos(2 * np.pi * 0.4547 * t)]), delimiter=",", header=header, comments="")
        assert _sway_frequency(tmp_path, 5.0) == pytest.approx(0.4547, rel=2e-3)
