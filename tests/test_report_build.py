"""The HTML report: built from results only, the verdict table of the stages' own
checks, the fast-mode banner, scenario sources, equations, figures (SVG beside PNG),
``spreadsim report`` rebuild, and the summary keys the report reads."""

from __future__ import annotations

import io
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from spreadsim.chain import registry as stages_module
from spreadsim.chain.registry import Stage
from spreadsim.cli import main
from spreadsim.plot.equations import break_latex, mathtext_compatible, parse_latex, render_latex_lines
from spreadsim.records import Check, MissingFields, Summary
from spreadsim.report.build import STAGE_RECORDS, VerdictRow, overall_verdict, stage_record
from spreadsim.report.run import run_chain
from spreadsim.report.scenario_table import doc_sources, scenario_rows
from spreadsim.scenario import load_scenario
from spreadsim.slosh.checks import slosh_checks
from spreadsim.stages.simulate import residual_sway_frequency
from spreadsim.summaries import MultibodySummary, SloshSummary, VibrationStageSummary, VibrationSummary
from spreadsim.verdicts import CHECK_KEYS, check, fast_changes, verdict_counts

SAMPLE_LATEX = (
    r"""% spreadsim model toy: M(q) \ddot q = f(q, \dot q, t, u)
\begin{align}
T &= \frac{M \dot{x}^{2}}{2} + \frac{m \left(l^{2} \dot{\theta_x}^{2} + 2 l \dot{\theta_x} \dot{x}"""
    r""" \cos{\left(\theta_x \right)} + \dot{x}^{2}\right)}{2} \\
V &= - g l m \cos{\left(\theta_x \right)}
\end{align}
\begin{align}
&B_x \dot{x} - f_x + l m \ddot{\theta_x} \cos{\left(\theta_x \right)} - l m \dot{\theta_x}^{2}"""
    r""" \sin{\left(\theta_x \right)} + \ddot{x} \left(M + m\right) = 0 && (x) \\
&g l m \sin{\left(\theta_x \right)} + l^{2} m \ddot{\theta_x} + l m \ddot{x} \cos{\left(\theta_x \right)} = 0 && (\theta_x)
\end{align}"""
)


def _png(path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from spreadsim.plot.save import save_figure

    fig, ax = plt.subplots(figsize=(4, 2.5))
    ax.plot([0, 1, 2], [0, 1, 0])
    ax.set_title(title)
    save_figure(fig, path)  # PNG at 150 dpi and its SVG
    plt.close(fig)


def fake_equations(scenario, folder: Path, options) -> dict:
    eqs = parse_latex("toy", SAMPLE_LATEX)
    records = []
    for k, eq in enumerate(eqs):
        lines = break_latex(eq.latex, width=60)
        render_latex_lines(lines, folder / f"toy_{k}.png")
        records.append(
            {
                "model": "toy",
                "label": eq.label,
                "kind": eq.kind,
                "latex": eq.latex,
                "lines": lines,
                "image": f"toy_{k}.png",
            }
        )
    render_latex_lines([r"M(q)\,\ddot{q} = f"], folder / "headline.png")
    (folder / "equations.json").write_text(
        json.dumps({"headline": {"latex": "M", "image": "headline.png"}, "equations": records})
    )
    return {"n_equations": len(records)}


def fake_slosh(scenario, folder: Path, options) -> dict:
    t = np.arange(0.0, 3.0, 0.005)
    eta = 0.1 * np.exp(-t) * np.cos(2 * np.pi * t)
    _png(folder / "snapshots.png", "snapshots")
    _png(folder / "peak_map.png", "peak")
    summary = {
        "peak_time_s": 0.45,
        "settle_time_s": None,
        "settle_time_fit_s": 7.2,
        "t_end_s": 1.0,
        "peak_height_m": 0.11,
        "first_mode_hz": 0.6,
        "first_mode_potential_theory_hz": 0.635,
        "first_mode_damping_ratio": 0.1,
        "volume_change_max_rel": 1e-6,
    }
    summary["checks"] = [
        *slosh_checks(SloshSummary.from_json(summary), t, eta),
        check("analytic", "wall pressure vs hydrostatic", 14.2, 14.1, "rho g h", "kPa", 0.001),
    ]
    if options.fast:
        summary["fast_changes"] = fast_changes(
            {"slosh.cells_x": (scenario.slosh.cells_x, 40), "slosh.t_end": (scenario.slosh.t_end, scenario.slosh.t_end)}
        )
    return summary


def fake_rigid5(scenario, folder: Path, options) -> dict:
    t = np.arange(0.0, 30.0, 0.01)
    f = math.sqrt(scenario.environment.gravity / scenario.machine.hopper.length) / (2 * math.pi)
    theta = np.where(t > 5.0, 0.05 * np.sin(2 * math.pi * f * (t - 5.0)), 0.0)
    np.savetxt(
        folder / "timeseries.csv", np.column_stack([t, theta]), delimiter=",", header="t_s,theta_x_rad", comments=""
    )
    _png(folder / "sway.png", "sway")
    _png(folder / "extra_curve.png", "extra")
    f_pendulum = math.sqrt(scenario.environment.gravity / scenario.machine.hopper.length) / (2 * math.pi)
    return {
        "move_end_s": 5.0,
        "peak_sway_x_m": 0.06,
        "figures": {"extra_curve.png": "A curve the stage captioned itself."},
        "checks": [
            check(
                "analytic",
                "rigid5: residual sway frequency after the move against the pendulum",
                residual_sway_frequency(t, theta, 6.0),
                f_pendulum,
                "pendulum",
                "Hz",
                0.03,
            )
        ],
    }


FAKE_STAGES = (
    Stage("equations", "equations (fake)", f"{__name__}:fake_equations"),
    Stage("simulate_rigid5", "rigid5 (fake)", f"{__name__}:fake_rigid5"),
    Stage("slosh", "slosh (fake)", f"{__name__}:fake_slosh"),
)


@pytest.fixture
def built(tmp_path, monkeypatch):
    monkeypatch.setattr(stages_module, "STAGES", (*FAKE_STAGES, Stage("beam", "beam (not run here)", "x:y")))
    out = tmp_path / "out"
    # the fake slosh stage fails a check, which the report shows: accepted, as with --keep-failed
    run_chain(
        load_scenario(None, ["machine.hopper.mass=7500"]), out, skip=["beam"], stream=io.StringIO(), keep_failed=True
    )
    return out


def _text(html: str) -> str:
    return re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", html))


def _section_order(html: str) -> list[str]:
    return re.findall(r'<section id="([^"]+)">', html)


def test_report_is_self_contained_and_shows_results_scenario_and_checks(built):
    html = (built / "report.html").read_text()
    text = _text(html)
    assert "http://" not in html and "https://" not in html
    images = re.findall(r'<img [^>]*src="([^"]+)"', html)
    assert images and all(src.startswith("data:image/") for src in images)
    # figures saved as PNG (150 dpi) + SVG are shown once, as SVG; the PNG stays the file named in the caption
    assert (built / "slosh" / "snapshots.svg").is_file() and (built / "slosh" / "snapshots.png").is_file()
    assert sum(src.startswith("data:image/svg+xml") for src in images) >= 4
    assert text.count("(slosh/snapshots.png)") == 1 and "snapshots.svg" not in text
    # the order: overview, verdicts, equations, the stages' results, the scenario (folded), versions
    order = _section_order(html)
    assert order[:3] == ["run", "verdicts", "equations"] and order[-2:] == ["scenario", "versions"]
    assert all(order.index(s) < order.index("scenario") for s in order if s.startswith("stage-"))
    assert re.search(r"<section id=\"scenario\">.*?<details id='scenario-table'><summary>", html, re.S)
    # scenario table: sources marked, a changed value highlighted with the paper scenario's value
    assert "badge assumed" in html and "badge paper" in html
    assert re.search(
        r"<tr class='changed'><td><code>machine.hopper.mass</code></td><td class='num'>7500 .*?paper scenario: 7000",
        html,
    )
    assert "machine.beams.material.E" in text
    # equations: one image per row of the align blocks, with labels
    assert html.count('class="eqimg"') == 4 + 1
    assert "equation of motion of θ_x" in text
    # figures with captions, the stage's own caption first
    assert "Fig. 7 analogue" in text and "Fig. 8 analogue" in text
    assert "A curve the stage captioned itself." in text
    # a stage that did not run says so
    assert re.search(r"Stage beam did not run in this output folder \(skipped", text)
    # verdicts, from the stages' own checks: the paper's 0.5 s peak (±0.25 s), the flat surface (information), the pendulum
    assert re.search(
        r"time of the highest concrete surface \(observation section\) \(slosh\).*?0.45 s 0.5 s paper §7, Fig. 7.*?-0.05 s ±0.25 s pass",
        text,
    )
    ratio = re.search(
        r"largest surface elevation after 2.5 s relative to its peak \(slosh\).*? ([0-9.]+) – paper", text
    )
    assert float(ratio.group(1)) == pytest.approx(math.exp(-2.5), rel=0.02)
    assert "the fitted decay reaches 5 % at t ≈ 7.2 s" in text
    assert re.search(
        r"residual sway frequency after the move against the pendulum \(simulate_rigid5\).*?±3 % pass", text
    )
    assert re.search(r"wall pressure vs hydrostatic \(slosh\) 14.2 kPa 14.1 kPa rho g h \+0.71 % ±0.1 % fail", text)
    assert "Overall: 1 of 5 checks FAIL: wall pressure vs hydrostatic (slosh); 4 pass; 2 shown for information" in text
    assert html.index("id='overall-verdict'") < html.index('<section id="stage-simulate_rigid5">')
    # the paper differences are explained, linked from their rows
    link = re.search(r"<a href='#(why-\d+)'>why it differs from the paper</a>", html)
    assert link and f"<li id='{link.group(1)}'><b>time of the highest concrete surface" in html
    assert "class='fast-banner'" not in html  # a full run has no fast-mode banner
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
    assert [(e.label, e.kind) for e in eqs] == [
        ("T", "energy"),
        ("V", "energy"),
        ("x", "motion"),
        ("\\theta_x", "motion"),
    ]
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


def test_check_verdicts_overall_line_and_sway_frequency_from_a_time_series():
    assert check("analytic", "q", 1.02, 1.0, "ref", "Hz", 0.03).verdict == "pass"
    assert check("analytic", "q", 1.05, 1.0, "ref", "Hz", 0.03).verdict == "fail"
    assert check("paper", "q", 0.3, 0.5, "ref", "s", None, absolute=True).deviation == pytest.approx(-0.2)
    assert check("paper", "q", 0.3, 0.5, "ref", "s", None, absolute=True).verdict == "info"  # no tolerance
    assert check("paper", "q", None, 0.5, "ref", "s", 0.1, absolute=True).verdict == "info"  # no number
    assert check("paper", "q", float("nan"), 0.5, "ref", "s", 0.1).value is None
    c = check("paper", "q", 0.3, 0.5, "ref", "s", 0.25, absolute=True, note="n", explanation="e")
    assert Check.from_json(c.to_json()) == c and list(c.to_json()) == list(CHECK_KEYS)
    rows = [VerdictRow("s", check("analytic", f"q{k}", 1.0 + 0.02 * k, 1.0, "ref", "", 0.03)) for k in range(3)]
    assert verdict_counts(r.check for r in rows) == {"pass": 2, "fail": 1, "info": 0}
    assert verdict_counts(r.check.to_json() for r in rows) == {"pass": 2, "fail": 1, "info": 0}  # the JSON too
    assert overall_verdict(rows) == ("Overall: 1 of 3 checks FAIL: q2 (s); 2 pass.", "bad")
    assert overall_verdict(rows[:2])[1] == "ok"
    t = np.arange(0.0, 40.0, 0.01)
    assert residual_sway_frequency(t, 0.1 * np.cos(2 * np.pi * 0.4547 * t), 5.0) == pytest.approx(0.4547, rel=2e-3)
    assert residual_sway_frequency(t, np.zeros_like(t), 5.0) is None
    assert fast_changes({"a.b": (120, 40), "a.c": (4.0, 4.0)}) == {"a.b": [120, 40]}


def test_fast_report_lists_every_value_the_fast_mode_changed(tmp_path, monkeypatch):
    monkeypatch.setattr(stages_module, "STAGES", FAKE_STAGES)
    out = tmp_path / "out"
    run_chain(
        load_scenario(None), out, fast=True, stream=io.StringIO(), keep_failed=True
    )  # the fake slosh fails a check
    html = (out / "report.html").read_text()
    text = _text(html)
    full = load_scenario(None).slosh.cells_x
    assert re.search(rf"Fast mode.*?1 value\(s\) differ from the scenario table.*?slosh slosh.cells_x {full} 40", text)
    assert "Stages that ran with the scenario's values: equations, simulate_rigid5." in text
    # the scenario table shows the value used beside the scenario's and counts it
    assert re.search(
        rf"<tr class='fast'><td><code>slosh.cells_x</code></td><td class='num'>{full}<br><span class='badge fast'>fast</span> <b>40</b>",
        html,
    )
    assert "1 value(s) were replaced by the fast mode in this run" in text
    # the stage log holds the stage's checks and fast changes (its own output), not only its header
    log = (out / "logs" / "slosh.log").read_text()
    assert "checks: 3 pass, 1 fail, 2 for information" in log and "fail  wall pressure vs hydrostatic" in log
    assert "fast mode (--fast) used instead of the scenario's values: slosh.cells_x" in log and "finished in" in log


def test_stage_summaries_are_read_into_their_records():
    """The report reads each stage's summary as its typed record: known fields as
    attributes, the rest kept as written; a summary without a field its record always has
    parses leniently (the field reads as None and stays missing) or, strictly, fails."""
    slosh = stage_record("slosh", {"t_end_s": 4.0, "mine": [1, 2]})
    assert isinstance(slosh, SloshSummary) and slosh.t_end_s == 4.0 and slosh.peak_time_s is None
    assert slosh.extra == {"mine": [1, 2]} and slosh.to_json() == {"t_end_s": 4.0, "mine": [1, 2]}
    other = stage_record(
        "fatigue", {"checks": [check("sanity", "q", 0.1, 0.0, "ref", "", 1.0, absolute=True).to_json()], "x": 1}
    )
    assert type(other) is Summary and other.checks[0].verdict == "pass" and other.extra == {"x": 1}
    with pytest.raises(MissingFields, match="SloshSummary: summary without .*peak_height_m"):
        stage_record("slosh", {"t_end_s": 4.0}, strict=True)
    assert set(STAGE_RECORDS) == {s.name for s in stages_module.STAGES}


@pytest.mark.slow
def test_the_fast_chain_summaries_parse_into_their_records(fast_chain):
    """Every stage summary of the fast chain parses strictly into its typed record (a key
    renamed in a stage is a missing field here instead of a silently empty row of the
    report), gives its JSON back unchanged, and has what the report reads."""
    assert fast_chain.returncode == 0, fast_chain.stderr[-3000:]
    stages = json.loads((fast_chain.out / "summary.json").read_text())["stages"]
    records = {}
    for stage in stages:
        own = json.loads((fast_chain.out / stage / "summary.json").read_text())
        record = stage_record(stage, own, strict=True)  # MissingFields names a missing field
        assert type(record) is STAGE_RECORDS[stage], stage
        assert record.to_json() == own, stage
        records[stage] = record
    for stage in ("simulate_rigid5", "simulate_flex7", "slosh", "beam", "vibration"):
        assert records[stage].checks and all(c.verdict in ("pass", "fail", "info") for c in records[stage].checks)
    for stage in ("simulate_rigid5", "simulate_flex7", "slosh", "beam", "multibody", "vibration"):
        assert records[stage].fast_changes, stage
    assert all(r.inputs is not None for r in records.values())
    # what the report reads beyond the fields every record has
    assert isinstance(records["slosh"], SloshSummary) and records["slosh"].t_end_s is not None
    mb = records["multibody"]
    assert isinstance(mb, MultibodySummary) and mb.routes.rows and mb.concrete_loads and mb.slosh_model is not None
    vib = records["vibration"]
    assert isinstance(vib, VibrationStageSummary)
    for model, info in vib.models.items():
        assert isinstance(info, VibrationSummary), model
        assert info.mode_table and info.modes_above_band is not None and info.slosh_model is not None, model
        assert info.position_map_events is not None and info.fill_map_events is not None, model
    sl = records["slosh"]
    assert sl.fast_changes["slosh.cells_x"] == [load_scenario(None).slosh.cells_x, sl.mesh_cells_x]
