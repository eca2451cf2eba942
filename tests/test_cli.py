"""The spreadsim command: outputs, exit codes, one-line errors, atomic result folders."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from spreadsim.results import atomic_output_dir, is_complete

CMD = [sys.executable, "-m", "spreadsim"]


def run(*args: str, cwd: Path | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(CMD + list(args), capture_output=True, text=True, cwd=cwd, timeout=timeout)


def test_init_writes_commented_paper_scenario(tmp_path):
    res = run("init", str(tmp_path / "case"))
    assert res.returncode == 0, res.stderr
    text = (tmp_path / "case" / "scenario.toml").read_text()
    assert "[machine.hopper]" in text and "# " in text and "[paper]" in text
    again = run("init", str(tmp_path / "case"))
    assert again.returncode == 2 and "exists" in again.stderr and "Traceback" not in again.stderr


@pytest.mark.parametrize("model", ["rigid5", "flex7"])
@pytest.mark.heavy
def test_simulate_writes_timeseries_summary_and_figures(tmp_path, model):
    out = tmp_path / "out"
    short = ("--set", "simulation.t_end=6.0", "--set", "drive.x.distance=1.0")  # the 1 m move ends at 4 s
    res = run("simulate", "paper", "--model", model, "-o", str(out), *short)
    assert res.returncode == 0, res.stderr
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    base = ["t_s", "x_m", "y_m", "l_m", "theta_x_rad", "theta_y_rad"]  # every column name ends in its unit
    assert header[: len(base)] == base
    expected = set(base) | {
        "x_dot_m/s",
        "y_dot_m/s",
        "l_dot_m/s",
        "theta_x_dot_rad/s",
        "theta_y_dot_rad/s",
        "f_x_N",
        "f_y_N",
        "kinetic_energy_J",
        "potential_energy_J",
        "hopper_ax_m/s2",
    }
    if model == "flex7":
        expected |= {"z_m", "theta_M_rad", "z_dot_m/s", "theta_M_dot_rad/s", "beam_stiffness_N/m"}
    assert expected <= set(header)
    ds = xr.open_dataset(out / "timeseries.nc", engine="h5netcdf")
    assert ds["theta_x"].attrs["units"] == "rad" and ds["t"].attrs["units"] == "s"
    assert ds["theta_x"].attrs["long_name"] == "sway angle in the XZ plane" and ds.attrs["Conventions"] == "CF-1.10"
    assert f"simulate paper --model {model}" in ds.attrs["history"]
    csv = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    assert np.allclose(csv[:, header.index("theta_x_rad")], ds["theta_x"].values, rtol=1e-9, atol=1e-12)
    summary = json.loads((out / "summary.json").read_text())
    for key in (
        "peak_theta_x_rad",
        "peak_theta_y_rad",
        "residual_sway_amplitude_rad",
        "energy_drift_rel",
        "solver",
        "provenance",
    ):
        assert key in summary
    assert summary["wall_time_s"] > summary["timing_s"]["integration"] > 0
    assert summary["provenance"]["scenario_hash"] and summary["provenance"]["spreadsim_version"]
    assert summary["solver"]["n_accepted"] > 10
    if model == "flex7":
        assert summary["peak_z_m"] > 0
    for fig in ("motion.png", "sway.png", "forces.png"):
        assert (out / fig).stat().st_size > 10_000
    assert is_complete(out)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--set", "machine.hopper.masss=1"], "machine.hopper.masss"),
        (["--set", "machine.hopper.mass='x'"], "machine.hopper.mass"),
        (["--set", "machine.hopper.mass=nan"], "machine.hopper.mass"),
        (["--set", "machine.trolley.mass=0"], "machine.trolley.mass"),
        (["--set", "machine.hopper.length=-1"], "machine.hopper.length"),
        (["--set", "initial.x=7.99"], "initial.x"),
        (["--set", "drive.x.mode=fly"], "drive.x.mode"),
    ],
)
@pytest.mark.heavy
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, args, needle):
    out = tmp_path / "out"
    res = run("simulate", "paper", "-o", str(out), *args)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in res.stderr
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_missing_file_and_toml_syntax_error_exit_2(tmp_path):
    res = run("simulate", str(tmp_path / "missing.toml"), "-o", str(tmp_path / "o"))
    assert res.returncode == 2 and "not found" in res.stderr and len(res.stderr.strip().splitlines()) == 1
    bad = tmp_path / "bad.toml"
    bad.write_text("[machine.trolley]\nmass = = 3\n")
    res = run("simulate", str(bad), "-o", str(tmp_path / "o"))
    assert res.returncode == 2 and "TOML syntax error" in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_integrator_failure_exits_1_with_time_and_writes_nothing(tmp_path):
    out = tmp_path / "out"
    res = run(
        "simulate",
        "paper",
        "--model",
        "flex7",
        "-o",
        str(out),
        "--set",
        "drive.x.mode=free",
        "--set",
        "initial.x_dot=2.0",
        "--set",
        "initial.x=7.0",
    )
    assert res.returncode == 1
    assert "stopped at t = " in res.stderr and "travel range" in res.stderr and "Traceback" not in res.stderr
    assert not out.exists()


def test_log_messages_go_to_the_standard_error_of_the_moment():
    """A caller of main() that swaps sys.stderr between commands gets each command's warnings."""
    import contextlib
    import io
    import logging

    from spreadsim.cli import main

    for k in range(2):
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            assert main(["rheology", "--slump-flow", "600"]) == 0
            logging.getLogger("spreadsim.test").warning("warning %d", k)
        assert f"spreadsim: spreadsim.test: warning {k}" in err.getvalue()


def test_equations_json_and_latex():
    res = run("equations", "--model", "flex7", "--format", "json")
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    assert data["coordinates"] == ["x", "y", "l", "theta_x", "theta_y", "z", "theta_M"]
    assert len(data["mass_matrix"]) == 7 and len(data["forcing"]) == 7
    tex = run("equations", "--model", "rigid5", "--format", "latex")
    assert tex.returncode == 0 and r"\begin{align}" in tex.stdout


def test_atomic_output_dir_leaves_nothing_on_error(tmp_path):
    target = tmp_path / "result"
    with pytest.raises(RuntimeError):
        with atomic_output_dir(target) as folder:
            (folder / "half.csv").write_text("1,2\n")
            raise RuntimeError("boom")
    assert not target.exists() and list(tmp_path.iterdir()) == []
    with atomic_output_dir(target) as folder:
        (folder / "a.txt").write_text("first")
    with atomic_output_dir(target) as folder:
        (folder / "b.txt").write_text("second")
    assert sorted(p.name for p in target.iterdir()) == [".complete", "b.txt"]


def test_killed_run_leaves_no_folder_that_looks_finished(tmp_path):
    out = tmp_path / "out"
    env = dict(os.environ)
    proc = subprocess.Popen(
        CMD + ["simulate", "paper", "-o", str(out), "--set", "simulation.t_end=3000",
               "--set", "simulation.rtol=1e-12", "--set", "simulation.output_dt=0.001", "--allow-large"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
    )  # fmt: skip
    deadline = time.time() + 60
    while time.time() < deadline and not any(p.name.startswith(".out.partial") for p in tmp_path.iterdir()):
        time.sleep(0.05)
    time.sleep(0.3)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert not out.exists()
    assert not any(is_complete(p) for p in tmp_path.iterdir())


@pytest.mark.heavy
def test_run_executes_every_registered_analytic_stage(tmp_path):
    out = tmp_path / "chain"
    res = run(
        "run",
        "paper",
        "-o",
        str(out),
        "--only",
        "simulate_rigid5",
        "--only",
        "simulate_flex7",
        "--set",
        "simulation.t_end=5.0",
        "--set",
        "drive.x.distance=1.0",  # a move that ends before t_end (at 4 s)
    )
    assert res.returncode == 0, res.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["stages"]) == {"simulate_rigid5", "simulate_flex7"}
    assert is_complete(out / "simulate_rigid5") and is_complete(out / "simulate_flex7")
