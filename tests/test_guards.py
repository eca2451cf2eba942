"""Guards of every command: a result that fails its own checks fails the command (exit
1, one line; ``--keep-failed`` accepts it), absurd inputs are refused before the work
(exit 2, one line naming the key), work estimated beyond its limit is refused unless
``--allow-large``, and an interrupt ends a command at once without a traceback."""

from __future__ import annotations

import json
import logging
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from spreadsim import results
from spreadsim.cli import main
from spreadsim.errors import ChecksFailed
from spreadsim.results import atomic_output_dir, clean_stale_partials, is_complete
from spreadsim.scenario import load_scenario, with_values
from spreadsim.stages.workload import LIMITS, refuse_large, slosh_work, stage_work
from spreadsim.verdicts import check, describe_check, judge_failed, mark_summary

ROOT = Path(__file__).resolve().parents[1]

#: The beam's Poisson ratio at the incompressible limit: the HexS2 elements lock, so the
#: torsion frequency and the Craig-Bampton reduction fail their checks.
LOCKING = "machine.beams.material.nu=0.4999999"


class Reached(Exception):
    """The command started its work."""


@pytest.fixture
def trap(monkeypatch):
    """Any command that gets as far as making its output folder raises :class:`Reached`."""

    def refuse(*args, **kwargs):
        raise Reached("the command started its work")

    monkeypatch.setattr(results, "atomic_output_dir", refuse)
    import spreadsim.report.run as run_with_report

    monkeypatch.setattr(run_with_report, "run_chain", refuse)


def _one_line(err: str, prefix: str = "spreadsim: error: ") -> str:
    lines = [line for line in err.strip().splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith(prefix) and "Traceback" not in err, err
    return lines[0]


# --------------------------------------------------------------------------- failed checks
def test_a_failed_check_is_described_on_one_line_and_marks_the_summary():
    good = check("analytic", "sway frequency", 0.45, 0.455, "pendulum", "Hz", 0.03)
    bad = check("analytic", "torsion\nfrequency", 12.56, 11.68, "Vlasov", "Hz", 0.05)
    summary = {"checks": [good, bad]}
    failed = mark_summary(summary, where="beam")
    assert [c["quantity"] for c in failed] == ["torsion\nfrequency"]
    assert summary["status"] == "failed"
    (text,) = summary["failed_checks"]
    assert text == describe_check(bad).join(["beam: ", ""]) and "\n" not in text
    assert (
        "12.56 Hz" in text and "reference 11.68 Hz (Vlasov)" in text and "+7.53 %" in text and "tolerance 5 %" in text
    )
    assert mark_summary({"checks": [good]}) == [] and judge_failed([], keep_failed=False, where="x") is None
    with pytest.raises(ChecksFailed) as info:
        judge_failed(summary["failed_checks"], keep_failed=False, where="out")
    assert "\n" not in str(info.value) and "--keep-failed" in str(info.value) and info.value.failed == [text]
    warning = judge_failed(summary["failed_checks"], keep_failed=True, where="out")
    assert warning is not None and "accepted with --keep-failed" in warning


@pytest.mark.heavy
def test_a_result_that_fails_its_checks_fails_the_command_and_stays_marked_failed(tmp_path, capsys):
    out = tmp_path / "beam"
    code = main(["beam", "paper", "--fast", "--no-plots", "--set", LOCKING, "-o", str(out)])
    line = _one_line(capsys.readouterr().err)
    assert code == 1
    assert "2 checks failed" in line and "first torsion" in line and "Craig-Bampton" in line
    assert "tolerance 7 %" in line and "--keep-failed" in line and str(out) in line
    assert is_complete(out)  # kept for inspection
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and len(summary["failed_checks"]) == 2

    code = main(["beam", "paper", "--fast", "--no-plots", "--set", LOCKING, "-o", str(out), "--keep-failed"])
    captured = capsys.readouterr()
    warning = _one_line(captured.err, "spreadsim: warning: ")
    assert code == 0 and "accepted with --keep-failed" in warning and "DOFs" in captured.out
    assert json.loads((out / "summary.json").read_text())["status"] == "failed"


@pytest.mark.heavy
def test_the_chain_stops_at_a_failed_result_also_when_it_is_reused(tmp_path, capsys):
    out = tmp_path / "chain"
    args = ["run", "paper", "--fast", "--only", "beam", "--no-report", "--set", LOCKING, "-o", str(out)]
    assert main([a for a in args if a != "--no-report"]) == 1
    html = (out / "report.html").read_text()
    assert "checks FAIL" in html and "beam first torsion" in html  # the report shows the failed result
    err = capsys.readouterr().err
    line = next(x for x in err.splitlines() if x.startswith("spreadsim: error:"))
    assert "2 checks failed" in line and "beam: beam first torsion" in line and "Traceback" not in err
    doc = json.loads((out / "summary.json").read_text())
    (beam,) = [r for r in doc["run"] if r["name"] == "beam"]
    assert doc["status"] == "failed" and beam["status"] == "failed checks" and len(beam["failed_checks"]) == 2
    assert doc["stages"]["beam"]["status"] == "failed"  # the report shows its failed checks
    assert is_complete(out / "beam")

    assert main(args) == 1  # reused from the cache: still failed, not taken for a good result
    assert "[cached] beam" in capsys.readouterr().err
    assert main([*args, "--keep-failed"]) == 0
    err = capsys.readouterr().err
    assert "spreadsim: warning: 2 checks failed" in err and "accepted with --keep-failed" in err
    doc = json.loads((out / "summary.json").read_text())
    assert doc["status"] == "complete" and doc["stages"]["beam"]["status"] == "failed"


# --------------------------------------------------------------------------- absurd inputs
@pytest.mark.parametrize(
    ("value", "key", "words"),
    [
        ("drive.x.j_max=1e-4", "drive.x.j_max", "a_max / j_max = 4000 s"),
        ("drive.x.start_time=100", "drive.x.start_time", "starts at 100 s"),
        ("simulation.t_end=6", "simulation.t_end", "ends at 11.5 s"),
    ],
)
def test_a_move_that_does_not_end_before_t_end_is_refused_naming_its_cause(value, key, words, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["simulate", "paper", "--no-plots", "--set", value, "-o", str(out)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert line.startswith(f"spreadsim: error: {key}: ") and words in line
    assert not out.exists() and not list(tmp_path.iterdir())


def test_the_plan_blames_a_tiny_jerk_limit_not_the_simulated_time(tmp_path, capsys, trap):
    assert main(["plan", "paper", "--set", "drive.x.j_max=1e-6", "-o", str(tmp_path / "p")]) == 2
    assert _one_line(capsys.readouterr().err).startswith("spreadsim: error: drive.x.j_max: ")


@pytest.mark.parametrize(("option", "value"), [("--profiles", ""), ("--profiles", " , "), ("--check", "")])
def test_an_empty_plan_list_is_an_input_error(option, value, tmp_path, capsys, trap):
    assert main(["plan", "paper", option, value, "-o", str(tmp_path / "p")]) == 2
    assert _one_line(capsys.readouterr().err).startswith(f"spreadsim: error: {option}: names no")


def test_a_shaper_that_does_no_shaping_is_a_warning_with_the_reason(caplog):
    from spreadsim.lagrange import shaping

    shaping._WARNED.clear()  # warned once per process: start afresh
    base = load_scenario(None, ["drive.x.shaper='zv'"])
    with caplog.at_level(logging.WARNING, logger="spreadsim.lagrange.shaping"):
        shaped = shaping.drive_shaper(with_values(base, {"drive.x.shaper_frequency": 0.46}), "x")
        assert shaped.duration > 1.0 and not caplog.records  # detuned by 3 %: it still shapes
        degenerate = shaping.drive_shaper(with_values(base, {"drive.x.shaper_frequency": 1e6}), "x")
        shaping.drive_shaper(with_values(base, {"drive.x.shaper_frequency": 1e6, "drive.x.shaper": "zvd"}), "x")
    assert degenerate.duration < 1e-5
    (record,) = caplog.records  # once, for every shaper at that frequency
    text = record.getMessage()
    assert "drive.x.shaper_frequency = 1e+06 Hz does no shaping" in text and "0.447 Hz" in text
    assert "plain trapezoid" in text


def test_an_empty_fill_list_means_no_fill_map():
    from spreadsim.stages.vibration import vibration_results

    scenario = load_scenario(
        None, ["vibration.fill_levels=[]", "vibration.random_duration=0", "vibration.campbell_positions=0"]
    )
    res = vibration_results("rigid5", scenario, fast=True)
    assert "fill" not in res.maps and res.summary.fill_map == "none: vibration.fill_levels is empty"


# --------------------------------------------------------------------------- work
@pytest.mark.parametrize(
    ("command", "sets", "key", "kind"),
    [
        (
            ["slosh", "paper", "--fast"],
            ["slosh.write_interval=1e-7", "slosh.sample_interval=1e-7"],
            "slosh.write_interval",
            "cfd",
        ),
        (
            ["slosh", "paper"],
            ["slosh.write_interval=1e-4", "slosh.sample_interval=1e-4"],
            "slosh.write_interval",
            "snapshots",
        ),
        (["multibody", "paper", "--fast"], ["multibody.time_step=1e-9"], "multibody.time_step", "multibody"),
        (["simulate", "paper"], ["simulation.output_dt=5e-6"], "simulation.output_dt", "output"),
        (["beam", "paper"], ["machine.beams.mesh.elements_along=2000"], "machine.beams.mesh.elements_along", "fe"),
        (["vibration", "paper", "--model", "rigid5"], ["vibration.random_dt=1e-5"], "vibration.random_dt", "random"),
        (["plan", "paper"], ["simulation.output_dt=2e-5"], "simulation.output_dt", "output"),
    ],
    ids=["slosh-steps", "slosh-snapshots", "multibody", "simulate", "beam", "vibration", "plan"],
)
def test_work_beyond_its_limit_is_refused_before_it_starts_unless_allowed(
    command, sets, key, kind, tmp_path, capsys, trap
):
    out = tmp_path / "out"
    args = [*command, "-o", str(out), *(a for s in sets for a in ("--set", s))]
    assert main(args) == 2
    line = _one_line(capsys.readouterr().err)
    limit = LIMITS[kind]
    assert line.startswith(f"spreadsim: error: {key}: ") and "estimated at" in line and "--allow-large" in line
    assert f"beyond the limit of {limit.amount:.3g} {limit.unit} ({limit.reason})" in line
    assert not out.exists()
    with pytest.raises(Reached):  # --allow-large: the work starts
        main([*args, "--allow-large"])


@pytest.mark.heavy
def test_the_chain_refuses_a_stage_beyond_its_limit_before_any_stage_runs(tmp_path, capsys, monkeypatch):
    from spreadsim.chain.registry import Stage

    def refuse(self):
        raise Reached(f"stage {self.name} started")

    monkeypatch.setattr(Stage, "load", refuse)
    out = tmp_path / "chain"
    args = ["run", "paper", "--fast", "--no-report", "--set", "multibody.time_step=1e-9", "-o", str(out)]
    assert main(args) == 2
    line = _one_line(capsys.readouterr().err)
    assert line.startswith("spreadsim: error: multibody.time_step: ") and "coordinate-steps" in line
    assert not out.exists() and not (tmp_path / ".chain.lock").exists()  # nothing written, no empty folder left
    assert main([*args, "--allow-large"]) == 1  # --allow-large: the first stage starts
    assert "stage equations started" in capsys.readouterr().err


def test_the_paper_scenario_is_within_every_limit():
    scenario = load_scenario(None)
    for stage in ("simulate_rigid5", "simulate_flex7", "slosh", "beam", "multibody", "vibration", "plan"):
        for fast in (False, True):
            assert refuse_large(stage_work(stage, scenario, fast)) == [], stage


def test_more_mpi_ranks_than_cores_warn_once(tmp_path, capsys, trap):
    ranks = (os.cpu_count() or 1) + 1
    estimate = slosh_work(load_scenario(None, [f"slosh.n_procs={ranks}"]))
    assert refuse_large(estimate + estimate) == estimate.warnings and len(estimate.warnings) == 1
    with pytest.raises(Reached):
        main(["slosh", "paper", "--fast", "--set", f"slosh.n_procs={ranks}", "-o", str(tmp_path / "s")])
    warning = _one_line(capsys.readouterr().err, "spreadsim: warning: ")
    assert f"slosh.n_procs = {ranks} MPI ranks on a machine with {ranks - 1} cores" in warning


STUDY = """
stage = "{stage}"
responses = [{responses}]
[base]
set = ["simulation.rtol=1e-6"]
[variables."drive.x.a_max"]
range = [0.2, 0.8]
[design]
method = "lhs"
samples = {samples}
"""


@pytest.mark.parametrize(
    ("stage", "responses", "samples", "key", "words"),
    [
        ("simulate_flex7", '"peak_theta_x_radd"', 4, "study responses", "'peak_theta_x_radd' is no response"),
        ("python:no_such_module_xyz:f", '"y"', 4, "study stage", "cannot import no_such_module_xyz:f"),
        ("beam", '"frequencies_hz"', 100000, "machine.beams.mesh.elements_along", "100000 design points"),
    ],
    ids=["unknown-response", "unimportable-stage", "too-much-work"],
)
def test_a_study_that_cannot_give_its_responses_is_refused_before_any_work(
    stage, responses, samples, key, words, tmp_path, capsys
):
    spec = tmp_path / "study.toml"
    spec.write_text(STUDY.format(stage=stage, responses=responses, samples=samples))
    out = tmp_path / "out"
    assert main(["study", str(spec), "-o", str(out), "--quiet"]) == 2
    line = _one_line(capsys.readouterr().err)
    assert line.startswith(f"spreadsim: error: {key}: ") and words in line
    assert not out.exists()


# --------------------------------------------------------------------------- interrupts
def test_an_interrupted_result_is_out_of_sight_at_once_and_removed_in_the_background(tmp_path):
    target = tmp_path / "out"
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt), atomic_output_dir(target, "simulate") as folder:
        for i in range(200):
            (folder / f"{i:04d}").mkdir()
            (folder / f"{i:04d}" / "U").write_bytes(b"0" * 4096)
        raise KeyboardInterrupt
    assert time.perf_counter() - t0 < 2.0
    names = [p.name for p in tmp_path.iterdir()]
    assert not target.exists() and not [n for n in names if ".partial-" in n or n.endswith(".lock")], names
    deadline = time.time() + 20
    while time.time() < deadline and any(".removing-" in p.name for p in tmp_path.iterdir()):
        time.sleep(0.05)
    assert not list(tmp_path.iterdir())
    (tmp_path / ".out.removing-1-2").mkdir()  # left by a killed remover: the next writer removes it
    clean_stale_partials(target)
    assert not list(tmp_path.iterdir())


def _interrupt_group(args: list[str], wait_for, tmp_path: Path) -> tuple[int, str, float]:
    """Run ``spreadsim ARGS`` in a process group of its own, wait until ``wait_for()`` holds,
    then send SIGINT to the whole group (as Ctrl-C on a terminal does); exit code, standard
    error and the seconds from the signal to the exit."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "spreadsim", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        cwd=tmp_path,
    )
    try:
        deadline = time.time() + 180
        while time.time() < deadline and proc.poll() is None and not wait_for():
            time.sleep(0.1)
        assert proc.poll() is None, proc.stderr.read()[-2000:]
        time.sleep(2.0)
        t0 = time.perf_counter()
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        return proc.returncode, err, time.perf_counter() - t0
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)


@pytest.mark.slow
def test_ctrl_c_of_a_cfd_writing_thousands_of_snapshots_ends_within_2_s(tmp_path):
    out = tmp_path / "slosh"
    sets = ["slosh.write_interval=1e-6", "slosh.sample_interval=1e-6", "slosh.t_end=0.1"]
    args = ["slosh", "paper", "--fast", "--quiet", "--no-plots", "--allow-large", "-o", str(out)]
    args += [a for s in sets for a in ("--set", s)]

    def many_snapshots() -> bool:
        return sum(1 for _ in tmp_path.glob(".slosh.partial-*/case/0.*")) > 2000

    code, err, seconds = _interrupt_group(args, many_snapshots, tmp_path)
    assert code == 130 and seconds < 2.0, (seconds, err[-2000:])
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "interrupted" in lines[0] and "Traceback" not in err, err[-2000:]
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if ".partial-" in p.name or p.name.endswith(".lock")]


@pytest.mark.slow
def test_ctrl_c_of_a_study_is_one_line_without_the_workers_tracebacks(tmp_path):
    out = tmp_path / "study"
    args = ["study", str(ROOT / "examples" / "study_beam_section.toml"), "--quiet", "-o", str(out)]
    code, err, seconds = _interrupt_group(args, lambda: (out / "points").is_dir(), tmp_path)
    assert code == 130 and seconds < 2.0, (seconds, err[-3000:])
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err[-3000:]
    lines = [line for line in err.splitlines() if line.startswith("spreadsim:")]
    assert len(lines) == 1 and "interrupted" in lines[0] and "--resume" in lines[0], err[-3000:]
