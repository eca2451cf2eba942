"""The chain master of ``spreadsim run`` on cheap fake stages: order, cache keys, partial
re-runs, failures, interruptions, logs, progress and the lock."""

from __future__ import annotations

import fcntl
import io
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from spreadsim.artifacts import StageOptions
from spreadsim.chain import registry as stages_module
from spreadsim.chain.cache import stored_meta
from spreadsim.chain.plan import order_stages
from spreadsim.chain.progress import ProgressDisplay
from spreadsim.chain.registry import Stage
from spreadsim.cli import main
from spreadsim.errors import SpreadsimError, StageError, UsageError
from spreadsim.report.run import run_chain as _run_chain_with_report
from spreadsim.results import is_complete
from spreadsim.scenario import load_scenario


def run_chain(scenario, out, **options):
    """The chain without its report (``spreadsim.run_chain(..., report=False)``)."""
    return _run_chain_with_report(scenario, out, report=False, **options)


REPO = Path(__file__).resolve().parents[1]


# --------------------------------------------------------------------------- fake stages
def _called(name: str) -> None:
    calls = os.environ.get("FAKE_CALLS")
    if calls:
        with open(calls, "a", encoding="utf-8") as fh:
            fh.write(name + "\n")


def _behave(name: str, folder: Path) -> None:
    _called(name)
    print(f"{name}: python stdout line")
    print(f"{name}: python stderr line", file=sys.stderr)
    os.write(1, f"{name}: fd-1 line\n".encode())
    subprocess.run(["sh", "-c", f"echo '{name}: subprocess line'"], check=True)
    (folder / "partial.txt").write_text("half-written\n")
    if os.environ.get("FAKE_FAIL") == name:
        raise RuntimeError(f"{name} diverged at t = 0.42 s")
    if os.environ.get("FAKE_INTERRUPT") == name:
        raise KeyboardInterrupt
    if os.environ.get("FAKE_SLEEP") == name:
        time.sleep(60)


def _write_result(folder: Path, name: str, value) -> None:
    (folder / f"{name}.json").write_text(json.dumps(value))


def fake_drive(scenario, folder: Path, options: StageOptions) -> dict:
    """Reads drive.x.v_max only; produces drive.result."""
    _behave("drive", folder)
    for t in (0.5, 1.0, 2.0):
        if options.on_progress is not None:
            options.on_progress(t, 2.0, "s simulated")
    _write_result(folder, "drive", scenario.drive.x.v_max)
    return {"v_max": scenario.drive.x.v_max}


def fake_beam(scenario, folder: Path, options: StageOptions) -> dict:
    """Reads machine.beams.span only; produces beam.result."""
    _behave("beam", folder)
    _write_result(folder, "beam", scenario.machine.beams.span)
    return {"span": scenario.machine.beams.span, "fast": options.fast}


def fake_join(scenario, folder: Path, options: StageOptions) -> dict:
    """Consumes both upstream results, reads no scenario value."""
    _behave("join", folder)
    up = {name: json.loads(options.inputs.get(f"{name}.result").read_text()) for name in ("drive", "beam")}
    return {"product": up["drive"] * up["beam"]}


def fake_everything(scenario, folder: Path, options: StageOptions) -> dict:
    """Reads the whole scenario."""
    _behave("whole", folder)
    return {"name": scenario.to_dict()["name"]}


FAKES = (
    Stage("join", "needs drive and beam", f"{__name__}:fake_join", after=("drive", "beam")),
    Stage(
        "drive",
        "reads drive.x.v_max",
        f"{__name__}:fake_drive",
        produces={"result": "drive.json"},
        estimate_s=(1.0, 1.0),
    ),
    Stage("beam", "reads machine.beams.span", f"{__name__}:fake_beam", produces={"result": "beam.json"}),
    Stage("whole", "reads everything", f"{__name__}:fake_everything"),
)


@pytest.fixture
def fakes(monkeypatch, tmp_path):
    monkeypatch.setattr(stages_module, "STAGES", FAKES)
    calls = tmp_path / "calls.txt"
    monkeypatch.setenv("FAKE_CALLS", str(calls))
    for var in ("FAKE_FAIL", "FAKE_INTERRUPT", "FAKE_SLEEP"):
        monkeypatch.delenv(var, raising=False)

    def read_calls() -> list[str]:
        text = calls.read_text() if calls.exists() else ""
        calls.write_text("")
        return text.split()

    return read_calls


def _chain(out: Path, overrides: tuple[str, ...] = (), **kw):
    return run_chain(load_scenario(None, list(overrides)), out, stream=io.StringIO(), **kw)


def _key(out: Path, name: str) -> str | None:
    meta = stored_meta(out / name)
    return None if meta is None else meta["key"]


# --------------------------------------------------------------------------- order and keys
def test_stages_run_in_dependency_order_and_bad_graphs_are_refused():
    assert [s.name for s in order_stages(FAKES)] == ["drive", "beam", "join", "whole"]
    with pytest.raises(SpreadsimError, match="cycle"):
        order_stages((Stage("a", "", "m:f", after=("b",)), Stage("b", "", "m:f", uses=("a",))))
    with pytest.raises(SpreadsimError, match="'nope', which is no stage"):
        order_stages((Stage("a", "", "m:f", after=("nope",)),))
    with pytest.raises(SpreadsimError, match="duplicate"):
        order_stages((Stage("a", "", "m:f"), Stage("a", "", "m:f")))


def test_the_recorded_reads_are_what_the_stage_read(fakes, tmp_path):
    out = tmp_path / "out"
    _chain(out)
    assert stored_meta(out / "drive")["reads"] == ["drive.x.v_max"]
    assert stored_meta(out / "beam")["reads"] == ["machine.beams.span"]
    assert stored_meta(out / "join")["reads"] == [] and sorted(stored_meta(out / "join")["consumed"]) == [
        "beam.result",
        "drive.result",
    ]
    assert set(stored_meta(out / "whole")["reads"]) == set(load_scenario(None).to_dict(record=False)) - {
        "name",
        "description",
    }


def test_real_stages_declare_existing_upstreams_and_artifacts():
    chain = order_stages(stages_module.STAGES)  # raises on unknown upstream names
    names = {s.name for s in chain}
    produced = {f"{s.name}.{a}" for s in chain for a in s.produces}
    assert {"beam.modal_file", "slosh.loads", "slosh.slosh_model", "slosh.summary"} <= produced
    for stage in chain:
        assert set(stage.upstream) <= names


# --------------------------------------------------------------------------- caching
def test_second_run_reuses_every_stage_and_a_change_reruns_only_dependents(fakes, tmp_path):
    out = tmp_path / "out"
    first = _chain(out)
    assert sorted(fakes()) == ["beam", "drive", "join", "whole"]
    assert {r.status for r in first.records} == {"ran"}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stages"]["join"]["product"] == pytest.approx(0.4 * 8.0)
    assert summary["stages"]["join"]["inputs"]["drive.result"]["from"] == "stage drive"
    assert all(is_complete(out / n) for n in ("drive", "beam", "join", "whole"))

    second = _chain(out)
    assert fakes() == []
    assert {r.status for r in second.records} == {"cached"}

    third = _chain(out, ("drive.x.v_max=0.5",))
    assert sorted(fakes()) == ["drive", "join", "whole"]  # join through the changed artifact
    assert third.record("beam").status == "cached"
    assert json.loads((out / "summary.json").read_text())["stages"]["join"]["product"] == pytest.approx(0.5 * 8.0)

    _chain(out, ("drive.x.v_max=0.5", "drive.x.a_max=0.3"))  # a value nobody but 'whole' reads
    assert fakes() == ["whole"]

    forced = _chain(out, ("drive.x.v_max=0.5", "drive.x.a_max=0.3"), force=True)
    assert sorted(fakes()) == ["beam", "drive", "join", "whole"]
    assert {r.status for r in forced.records} == {"ran"}

    _chain(out, ("drive.x.v_max=0.5", "drive.x.a_max=0.3"), fast=True)  # --fast results are different results
    assert sorted(fakes()) == ["beam", "drive", "join", "whole"]


def _tamper_run(out: Path, **kw):
    stream = io.StringIO()
    res = run_chain(load_scenario(None), out, stream=stream, **kw)
    return res, stream.getvalue()


@pytest.mark.parametrize(
    ("stage", "tamper", "why"),
    [
        (
            "beam",
            lambda f: (f / "beam.json").write_text("9.0"),  # a hand-edited artifact
            "its result beam.json changed since it was written (its SHA-256 differs)",
        ),
        (
            "drive",
            lambda f: (f / "summary.json").write_text((f / "summary.json").read_text().replace("0.4", "0.7")),
            "its result summary.json changed since it was written (its SHA-256 differs)",  # an edited value
        ),
        (
            "drive",
            lambda f: (f / "drive.json").write_bytes((f / "drive.json").read_bytes()[:1]),  # truncated
            "its result drive.json is shorter than when it was written (1 of 3 bytes: truncated or edited)",
        ),
        ("beam", lambda f: (f / "beam.json").unlink(), "its result beam.json is missing"),
        (
            "beam",
            lambda f: ((f / "partial.txt").unlink(), (f / "partial.txt").mkdir()),  # no longer readable as a file
            "its result partial.txt is a folder now",
        ),
        (
            "whole",
            lambda f: (f / ".stage.json").write_text("{"),  # the cache record itself
            "its result .stage.json is shorter than when it was written",
        ),
    ],
)
def test_a_result_file_changed_since_it_was_written_reruns_its_stage_and_says_why(fakes, tmp_path, stage, tamper, why):
    out = tmp_path / "out"
    _chain(out)
    fakes()
    tamper(out / stage)
    res, shown = _tamper_run(out)
    assert fakes() == [stage]  # only the stage whose file changed; its consumers find the same artifacts again
    assert res.record(stage).status == "ran" and res.record(stage).message.startswith(why)
    assert f"[rerun] {stage}: {why}" in shown and "it runs again" in shown
    assert f"# runs because: {why}" in (out / "logs" / f"{stage}.log").read_text()
    assert all(r.status == "cached" for r in res.records if r.name != stage)
    again = _chain(out)  # the rerun's files are recorded again: reused from now on
    assert fakes() == [] and {r.status for r in again.records} == {"cached"}


def test_a_corrupted_stage_summary_reruns_the_stage_instead_of_breaking_the_run(fakes, tmp_path):
    out = tmp_path / "out"
    _chain(out)
    fakes()
    (out / "beam" / "summary.json").write_text('{"span": 8.0,')  # not JSON any more
    res, shown = _tamper_run(out)
    assert fakes() == ["beam"] and res.status == "complete"
    assert "[rerun] beam: its result summary.json is shorter than when it was written" in shown
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stages"]["beam"]["span"] == 8.0 and summary["status"] == "complete"


def test_restoring_the_written_content_makes_a_result_current_again(fakes, tmp_path):
    out = tmp_path / "out"
    _chain(out)
    fakes()
    original = (out / "drive" / "drive.json").read_bytes()
    (out / "drive" / "drive.json").write_bytes(b"0.5")
    (out / "drive" / "drive.json").write_bytes(original)  # new mtime, same content
    res, shown = _tamper_run(out)
    assert fakes() == [] and "[rerun]" not in shown and res.record("drive").status == "cached"


def test_a_changed_result_that_is_not_selected_is_not_kept_and_only_says_why(fakes, tmp_path):
    out = tmp_path / "out"
    _chain(out)
    fakes()
    (out / "drive" / "drive.json").write_text("0.9")
    with pytest.raises(
        SpreadsimError,
        match=r"needs the results of drive \(skipped\).*; drive: its result drive.json changed since it was written"
        r".*add --only drive",
    ):
        _chain(out, only=["join"])
    assert fakes() == []
    res, shown = _tamper_run(out, only=["beam"])
    assert fakes() == []  # beam is current
    assert res.record("drive").status == "skipped"
    assert "its earlier result is not used: its result drive.json changed" in res.record("drive").message
    assert "[skipped] drive: not in --only; its earlier result is not used: its result drive.json changed" in shown


def test_a_result_without_file_hashes_runs_again(fakes, tmp_path):
    """A result of an older spreadsim records no hashes of its files: it cannot be verified."""
    out = tmp_path / "out"
    _chain(out)
    fakes()
    marker = json.loads((out / "beam" / ".complete").read_text())
    assert set(marker["files"]) == {".stage.json", "beam.json", "partial.txt", "summary.json"}
    assert all(len(v["sha256"]) == 64 and v["size"] > 0 for v in marker["files"].values())
    del marker["files"], marker["dirs"]
    (out / "beam" / ".complete").write_text(json.dumps(marker))
    res, _ = _tamper_run(out)
    assert fakes() == ["beam"]
    assert res.record("beam").message == "its result records no file hashes (written by an older spreadsim)"


def test_only_and_skip(fakes, tmp_path):
    out = tmp_path / "out"
    with pytest.raises(SpreadsimError, match=r"needs the results of drive \(skipped\), beam \(skipped\)"):
        _chain(out, only=["join"])
    assert fakes() == []
    res = _chain(out, skip=["drive"])
    assert sorted(fakes()) == ["beam", "whole"]
    assert res.record("join").status == "skipped" and "needs drive" in res.record("join").message
    assert not (out / "join").exists()
    res = _chain(out, only=["drive"])
    assert fakes() == ["drive"]
    assert res.record("beam").status == "kept"
    res = _chain(out, only=["join"])  # upstream results now present and current
    assert fakes() == ["join"]
    with pytest.raises(
        SpreadsimError, match=r"needs the results of drive \(skipped\)"
    ):  # ... but not for another speed
        _chain(out, ("drive.x.v_max=0.5",), only=["join"])
    assert fakes() == []


# --------------------------------------------------------------------------- failures
def test_failure_stops_the_chain_with_reason_and_log_tail_and_keeps_earlier_results(
    fakes, tmp_path, monkeypatch, capsys
):
    out = tmp_path / "out"
    monkeypatch.setenv("FAKE_FAIL", "join")
    with pytest.raises(StageError) as info:
        _chain(out)
    err = info.value
    assert err.stage == "join"
    assert "RuntimeError: join diverged at t = 0.42 s" in err.reason
    assert "join: subprocess line" in err.log_tail and "Traceback" in err.log_tail
    assert sorted(fakes()) == ["beam", "drive", "join"]  # 'whole' did not run after the failure
    assert not (out / "join").exists() and not list(out.glob(".join.*"))
    assert _key(out, "drive") is not None and _key(out, "beam") is not None
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["error"]["stage"] == "join"
    assert set(summary["stages"]) == {"drive", "beam"}

    # the command line: exit code 1, stage, reason and log tail on stderr
    code = main(["run", "paper", "-o", str(out), "--no-report"])
    assert code == 1
    stderr = capsys.readouterr().err
    assert "stage 'join' failed: RuntimeError: join diverged at t = 0.42 s" in stderr
    assert "join: python stderr line" in stderr and "reused" in stderr
    assert fakes() == ["join"]  # drive and beam came from the cache

    monkeypatch.delenv("FAKE_FAIL")
    res = _chain(out)
    assert sorted(fakes()) == ["join", "whole"]
    assert res.record("drive").status == "cached" and res.record("join").status == "ran"


def test_interrupted_stage_leaves_nothing_complete(fakes, tmp_path, monkeypatch):
    out = tmp_path / "out"
    monkeypatch.setenv("FAKE_INTERRUPT", "beam")
    with pytest.raises(KeyboardInterrupt):
        _chain(out)
    assert not (out / "beam").exists() and not list(out.glob(".beam.*"))
    assert is_complete(out / "drive")
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"
    monkeypatch.delenv("FAKE_INTERRUPT")
    fakes()
    _chain(out)
    assert sorted(fakes()) == ["beam", "join", "whole"]


def test_killed_run_leaves_no_result_a_later_run_takes_as_complete(tmp_path):
    out = tmp_path / "out"
    script = tmp_path / "chain.py"
    script.write_text(
        textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(REPO)!r})
        from spreadsim.chain import registry as stages
        import tests.test_run_chain as fakes
        stages.STAGES = fakes.FAKES
        from spreadsim.cli import main
        sys.exit(main(["run", "paper", "-o", {str(out)!r}, "--no-report"]))
    """)
    )
    env = dict(os.environ, FAKE_SLEEP="beam", FAKE_CALLS=str(tmp_path / "calls.txt"))
    proc = subprocess.Popen(
        [sys.executable, str(script)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    try:
        deadline = time.time() + 120
        while time.time() < deadline and not list(out.glob(".beam.partial-*/partial.txt")):
            time.sleep(0.05)
        assert list(out.glob(".beam.partial-*/partial.txt")), "the fake beam stage never started"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    assert not (out / "beam").exists()
    assert is_complete(out / "drive")
    # the killed run's summary still says "running"; the report tells that its process is gone
    assert json.loads((out / "summary.json").read_text())["status"] == "running"
    from spreadsim.report.build import _chain_status

    assert _chain_status(json.loads((out / "summary.json").read_text())).startswith("incomplete")
    env.pop("FAKE_SLEEP")
    (tmp_path / "calls.txt").write_text("")
    done = subprocess.run([sys.executable, str(script)], env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert sorted((tmp_path / "calls.txt").read_text().split()) == ["beam", "join", "whole"]
    assert not list(out.glob(".beam.*"))  # the killed run's temporary folder was cleaned up
    # the progress line goes to the terminal's stderr, the stage output to the stage log only
    assert "ETA" in done.stderr and "beam: done in" in done.stderr and "beam: python stderr line" not in done.stderr
    log = (out / "logs" / "beam.log").read_text()
    assert "beam: python stderr line" in log and "ETA" not in log


# --------------------------------------------------------------------------- logs, progress, lock
def test_each_stage_logs_its_python_fd_and_subprocess_output(fakes, tmp_path):
    out = tmp_path / "out"
    stream = io.StringIO()
    run_chain(load_scenario(None), out, stream=stream)
    log = (out / "logs" / "drive.log").read_text()
    for line in ("python stdout line", "python stderr line", "fd-1 line", "subprocess line"):
        assert f"drive: {line}" in log
        assert line not in stream.getvalue()  # the terminal shows progress, not stage output
    assert "beam:" not in log
    shown = stream.getvalue()
    assert "[1/4] drive" in shown and "done in" in shown and "ETA" in shown


def test_progress_eta_uses_the_stage_progress_then_the_estimates():
    stream = io.StringIO()
    display = ProgressDisplay(stream, {"a": 10.0, "b": 20.0}, tty=False)
    display.start_stage("a", "[1/2] a")
    display._t_stage -= 4.0  # 4 s into stage a
    stage_left, total_left = display.eta()
    assert stage_left == pytest.approx(6.0, abs=0.1)  # from the estimate
    assert total_left == pytest.approx(26.0, abs=0.1)
    display.update(2.0, 4.0, "s simulated")  # half done after 4 s
    stage_left, total_left = display.eta()
    assert stage_left == pytest.approx(4.0, abs=0.1)
    assert total_left == pytest.approx(24.0, abs=0.1)
    display.end_stage("[1/2] a: done")
    display.close()
    assert "[1/2] a" in stream.getvalue()


def test_a_second_concurrent_run_on_the_same_folder_is_refused(fakes, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    with open(tmp_path / ".out.lock", "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        with pytest.raises(UsageError, match="is being written by"):
            _chain(out)
    assert fakes() == []


def test_progress_redraws_one_line_on_a_terminal():
    stream = io.StringIO()
    display = ProgressDisplay(stream, {"slosh": 10.0}, tty=True)
    display.start_stage("slosh", "[1/1] slosh")
    display.update(1.0, 4.0, "s simulated")
    time.sleep(1.2)  # the redraw thread ticks twice a second
    display.end_stage("[1/1] slosh: done in 1 s")
    display.close()
    text = stream.getvalue()
    assert text.count("\r\x1b[2K") >= 3  # start, at least one redraw, end
    assert "1/4 s simulated (25 %)" in text
    assert text.endswith("[1/1] slosh: done in 1 s\n")
    assert display._thread is None


def test_terminated_run_cleans_up_the_running_stage(tmp_path):
    out = tmp_path / "out"
    script = tmp_path / "chain.py"
    script.write_text(
        textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(REPO)!r})
        from spreadsim.chain import registry as stages
        import tests.test_run_chain as fakes
        stages.STAGES = fakes.FAKES
        from spreadsim.cli import main
        sys.exit(main(["run", "paper", "-o", {str(out)!r}, "--no-report"]))
    """)
    )
    env = dict(os.environ, FAKE_SLEEP="beam", FAKE_CALLS=str(tmp_path / "calls.txt"))
    proc = subprocess.Popen(
        [sys.executable, str(script)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    try:
        deadline = time.time() + 120
        while time.time() < deadline and not list(out.glob(".beam.partial-*/partial.txt")):
            time.sleep(0.05)
        assert list(out.glob(".beam.partial-*/partial.txt")), "the fake beam stage never started"
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130
    assert "interrupted" in err
    assert not (out / "beam").exists() and not list(out.glob(".beam.*"))  # cleaned up at once
    assert is_complete(out / "drive")
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"


# --------------------------------------------------------------------------- the report of a touched folder
def test_report_says_which_stage_summaries_it_cannot_read(fakes, tmp_path, capsys):
    from spreadsim.report.run import run_chain as run_with_report

    out = tmp_path / "out"
    run_with_report(load_scenario(None), out, stream=io.StringIO())
    fakes()
    (out / "beam" / "summary.json").write_text('{"span": 8.0,')  # corrupted after the run
    (out / "drive" / "summary.json").unlink()
    (out / "join" / "summary.json").write_text('{"product": 99.0}')  # edited: still readable
    assert main(["report", str(out)]) == 0
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 3, err  # one line each, the unreadable ones in the chain's order, then the changed one
    assert err[0].startswith("report: drive/summary.json is missing; the drive section is left empty")
    assert err[1].startswith("report: beam/summary.json cannot be read (JSONDecodeError: ")
    assert err[1].endswith(f"the beam section is left empty; the next spreadsim run on {out} runs the stage again")
    assert err[2].startswith("report: join/summary.json changed since the stage wrote it (its SHA-256 differs)")
    html = (out / "report.html").read_text()
    assert "Files of this folder the report could not use as written" in html
    assert "This stage's result cannot be shown: beam/summary.json cannot be read" in html
    assert "99" in html  # the edited summary is shown as it is
    # the next run reruns exactly the touched stages and the report reads them all again
    stream = io.StringIO()
    res = run_with_report(load_scenario(None), out, stream=stream)
    assert sorted(fakes()) == ["beam", "drive", "join"] and res.record("whole").status == "cached"
    assert "report:" not in stream.getvalue()
    assert "could not use as written" not in (out / "report.html").read_text()
