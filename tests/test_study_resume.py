"""Interrupted studies: a worker killed while the study runs, and the whole command
killed; ``--resume`` then completes the study, every design point present exactly once
with the values an uninterrupted evaluation gives."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import psutil
import pytest

from spreadsim.study import load_study, open_client
from spreadsim.study.designs import build_design, point_key
from tests.study_functions import ishigami

N_POINTS = 320
STUDY = f"""
name = "resume"
stage = "python:tests.study_functions:ishigami_slow"
seed = 5
responses = ["f", "x1_sq"]

[variables.x1]
range = [-3.14159, 3.14159]
[variables.x2]
range = [-3.14159, 3.14159]
[variables.x3]
range = [-3.14159, 3.14159]

[design]
method = "lhs"
samples = {N_POINTS}

[execution]
batch_size = 8
"""


def _cli(*args: str, **kwargs):
    cmd = [sys.executable, "-m", "spreadsim", "study", *args, "--quiet", "--no-plots"]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


def _stored_keys(out: Path) -> list[str]:
    return [k for p in sorted((out / "points").glob("*.parquet")) for k in pd.read_parquet(p, columns=["key"])["key"]]


def _wait_for_parts(out: Path, n: int, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    end = time.monotonic() + timeout
    while len(list((out / "points").glob("*.parquet"))) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < end, "study did not start storing points"
        time.sleep(0.02)


def _check_complete(study: Path, out: Path) -> pd.DataFrame:
    """Every design point exactly once, values equal to a direct evaluation."""
    spec = load_study(study)
    design_keys = build_design(spec.variables, spec.design, spec.seed).keys
    stored = _stored_keys(out)
    assert len(stored) == len(set(stored)) == N_POINTS
    assert set(stored) == set(design_keys)
    frame = pd.read_parquet(out / "results.parquet")
    assert len(frame) == N_POINTS and frame["key"].is_unique and (frame["status"] == "ok").all()
    for row in frame.itertuples(index=False):
        values = {"x1": row.x1, "x2": row.x2, "x3": row.x3}
        assert point_key((row.x1, row.x2, row.x3)) == row.key
        assert (row.f, row.x1_sq) == tuple(ishigami(values).values())  # bitwise identical
    return frame


@pytest.fixture
def study_file(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text(STUDY, encoding="utf-8")
    return path


@pytest.mark.heavy
def test_killed_worker_is_replaced_and_resume_recomputes_nothing(study_file, tmp_path):
    out = tmp_path / "out"
    with open_client(n_workers=2) as client:
        proc = _cli(str(study_file), "-o", str(out), "--scheduler", client.scheduler.address)
        try:
            _wait_for_parts(out, 3, proc)
            pids = client.run(os.getpid)
            victim = next(iter(pids.values()))
            os.kill(victim, signal.SIGKILL)  # a worker dies mid-study; its nanny restarts it
            n_at_kill = len(_stored_keys(out))
            stdout, stderr = proc.communicate(timeout=180)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        assert proc.returncode == 0, stderr
        assert n_at_kill < N_POINTS, "the study had finished before the worker was killed"
        assert victim not in client.run(os.getpid).values()
        first = _check_complete(study_file, out)
        resumed = subprocess.run(
            [
                sys.executable,
                "-m",
                "spreadsim",
                "study",
                str(study_file),
                "-o",
                str(out),
                "--resume",
                "--no-plots",
                "--quiet",
                "--scheduler",
                client.scheduler.address,
            ],
            capture_output=True,
            text=True,
            timeout=180,
        )
    assert resumed.returncode == 0, resumed.stderr
    assert f"computed 0, reused {N_POINTS}" in resumed.stdout
    second = _check_complete(study_file, out)
    pd.testing.assert_frame_equal(
        first.sort_values("key").reset_index(drop=True), second.sort_values("key").reset_index(drop=True)
    )


@pytest.mark.heavy
def test_killed_command_resumes_computing_only_the_missing_points(study_file, tmp_path):
    out = tmp_path / "out"
    proc = _cli(str(study_file), "-o", str(out), "--workers", "2", start_new_session=True)
    family: list[psutil.Process] = []
    try:
        _wait_for_parts(out, 4, proc)
        family = [psutil.Process(proc.pid), *psutil.Process(proc.pid).children(recursive=True)]
        os.killpg(proc.pid, signal.SIGKILL)  # the command, its scheduler and its workers
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        _, alive = psutil.wait_procs(family, timeout=10)
        for p in alive:  # processes this test started; none may outlive it
            p.kill()
    n_done = len(_stored_keys(out))
    assert 0 < n_done < N_POINTS, "the kill did not interrupt the study"
    assert not (out / "results.parquet").exists()
    resumed = subprocess.run(
        [
            sys.executable,
            "-m",
            "spreadsim",
            "study",
            str(study_file),
            "-o",
            str(out),
            "--resume",
            "--workers",
            "2",
            "--no-plots",
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert resumed.returncode == 0, resumed.stderr
    assert f"computed {N_POINTS - n_done}, reused {n_done}" in resumed.stdout
    _check_complete(study_file, out)
