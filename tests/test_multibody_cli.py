"""``spreadsim multibody``: bad input exits 2; a short run writes the summary the issue asks for."""

from __future__ import annotations

import json

import xarray as xr

from spreadsim.cli import main

from .test_multibody_helpers import SMALL_BEAM, small_modal_file


def test_bad_coupling_and_bad_key_exit_2(tmp_path, capsys):
    try:
        code = main(["multibody", "paper", "-o", str(tmp_path / "a"), "--coupling", "both"])
    except SystemExit as exc:
        code = exc.code
    assert code == 2
    assert main(["multibody", "paper", "-o", str(tmp_path / "b"), "--set", "multibody.wheelbase=-1.0"]) == 2
    assert "multibody.wheelbase" in capsys.readouterr().err
    assert not (tmp_path / "b").exists()


def test_short_run_writes_summary_and_timeseries(tmp_path, tmp_path_factory):
    path, _ = small_modal_file(tmp_path_factory.getbasetemp())
    out = tmp_path / "mb"
    sets = [*SMALL_BEAM, f'multibody.modal_file="{path}"', "simulation.t_end=1.0", "simulation.output_dt=0.02"]
    args = ["multibody", "paper", "-o", str(out), "--no-plots"]
    for item in sets:
        args += ["--set", item]
    assert main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in (
        "max_beam_deflection_m",
        "max_beam_deflection_position_m",
        "max_stress_Pa",
        "max_motor_torque_Nm",
        "peak_hopper_sway_m",
        "real_time_factor",
    ):
        assert key in summary, key
    # trolley near the left support (x = 1 m) plus self-weight: the largest deflection is left of mid-span
    assert 0.0 < summary["max_beam_deflection_position_m"] < 4.0
    assert 1e-4 < summary["max_beam_deflection_m"] < 1e-2
    assert 0.0 < summary["max_stress_Pa"] < 235e6
    assert summary["max_motor_torque_Nm"]["trolley"] > 0.0
    ds = xr.open_dataset(out / "timeseries.nc", engine="h5netcdf")
    assert ds["rail_deflection"].dims == ("t", "beam", "station_x")
    assert float(ds["t"][-1]) == 1.0


def test_a_missing_artifact_file_exits_2_before_any_work(tmp_path, capsys):
    for option in ("--loads", "--modal-file", "--slosh-model"):
        assert (
            main(
                [
                    "multibody",
                    "paper",
                    "-o",
                    str(tmp_path / "c"),
                    "--coupling",
                    "oneway",
                    option,
                    str(tmp_path / "nope.csv"),
                ]
            )
            == 2
        )
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and option in err[0] and "no such file" in err[0]
        assert not (tmp_path / "c").exists()
