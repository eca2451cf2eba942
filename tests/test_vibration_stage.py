"""The vibration stage end to end: random-response PSD check, maps, CLI outputs."""

from __future__ import annotations

import json
import math
import subprocess

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from spreadsim.artifacts import StageOptions
from spreadsim.hopper import hopper_mass_at_fill
from spreadsim.stages.vibration import vibration_results

from .conftest import scenario_with


def test_linear_psd_agrees_with_welch_of_the_simulated_response():
    """rigid5 under a white vertical hopper force: the simulated hopper acceleration's
    Welch PSD lies in its 99 % confidence band around |H|² S_u in ~99 % of bins, its
    integral is the signal variance (Parseval), and the linear variance matches."""
    sc = scenario_with("vibration.random_duration=200.0", "vibration.campbell_positions=0", "vibration.fill_levels=[]")
    check = vibration_results("rigid5", sc).summary.random_response_check
    assert check["performed"] and check["bins_compared"] > 300
    assert check["fraction_outside_99pct_band"] < 0.05
    assert check["parseval_error"] < 0.01
    assert check["variance_ratio_linear_to_signal"] == pytest.approx(1.0, abs=0.08)


def test_undamped_free_trolley_vibration_run_completes_at_the_pendulum_frequency():
    """rigid5, no damping, drives free: the random-response check is driven by its hopper
    force, so it is no undriven run whose energy must be conserved; it runs, and the X sway
    of the point-mass hopper on the free trolley is sqrt(g (M + m) / (M l)) / 2 pi."""
    sc = scenario_with(
        "machine.damping.x=0.0", "machine.damping.y=0.0", "machine.damping.l=0.0",
        "vibration.drive_condition='free'", "vibration.campbell_positions=0", "vibration.fill_levels=[]",
    )  # fmt: skip
    res = vibration_results("rigid5", sc, fast=True)
    assert res.summary.random_response_check["performed"]
    g, M, m, l = sc.environment.gravity, sc.machine.trolley.mass, sc.machine.hopper.mass, sc.machine.hopper.length
    expected = math.sqrt(g * (M + m) / (M * l)) / (2 * math.pi)
    normal = res.normal
    (sway,) = [f for f, lab in zip(normal.frequencies_hz, normal.labels) if lab == "sway X"]
    assert sway == pytest.approx(expected, rel=1e-6)


def test_frequency_maps_follow_beam_stiffness_and_fill():
    sc = scenario_with(
        "vibration.random_duration=0.0", "vibration.campbell_positions=9", "vibration.fill_levels=[0.0, 0.5, 1.0]"
    )
    res = vibration_results("flex7", sc)
    pos = res.maps["position"]
    labels = list(pos["mode_label"].values[0])
    bounce = pos["natural_frequency"].values[:, labels.index("beam bounce")]
    # k(x) = 3 EI r / (x² (r - x)²) is symmetric about mid-span and softest there
    np.testing.assert_allclose(bounce, bounce[::-1], rtol=1e-8)
    assert np.argmin(bounce) == len(bounce) // 2
    rigid = vibration_results("rigid5", sc).maps
    fill = rigid["fill"]
    labels = list(fill["mode_label"].values[0])
    hop = fill["natural_frequency"].values[:, labels.index("hopper bounce")]
    masses = np.array([hopper_mass_at_fill(sc, f) for f in (0.0, 0.5, 1.0)])
    np.testing.assert_allclose(hop, np.sqrt(sc.machine.hopper.suspension_stiffness / masses) / (2 * math.pi), rtol=2e-3)
    held = rigid["position"]["natural_frequency"].values
    np.testing.assert_allclose(held, held[:1].repeat(len(held), axis=0), rtol=1e-9)  # rigid beams: no x dependence


@pytest.mark.heavy
def test_cli_writes_summary_tables_figures(tmp_path, spreadsim_cmd):
    out = tmp_path / "vib"
    cmd = spreadsim_cmd + [
        "vibration",
        "paper",
        "--model",
        "flex7",
        "-o",
        str(out),
        "--fast",
        "--set",
        "vibration.random_duration=40.0",
    ]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    for key in ("frequencies_hz", "damping_ratios", "mode_labels", "frf_peak_frequency_hz", "frf_peak_magnitude"):
        assert key in summary
    assert summary["mode_labels"][:2] == ["sway X", "sway Y"]
    assert "beam bounce" in summary["mode_labels"]
    assert len(summary["frequencies_hz"]) == len(summary["damping_ratios"]) == len(summary["mode_labels"])
    for name in (
        "fig12_modes.png",
        "fig13_frf.png",
        "fig14_psd.png",
        "fig15_participation.png",
        "modal_energy.png",
        "frequency_maps.png",
    ):
        assert (out / name).stat().st_size > 10_000, name
    modes = pd.read_csv(out / "modes.csv")
    assert {"mode", "natural_frequency_Hz", "damping_ratio_1", "label"} <= set(modes.columns)
    mass = pd.read_csv(out / "effective_mass.csv")
    assert mass["effective_mass_Z_kg"].sum() == pytest.approx(9000.0, rel=1e-9)
    with xr.open_dataset(out / "vibration.nc", engine="h5netcdf") as ds:
        assert ds["frf_magnitude"].dims == ("frequency", "output", "input")
        assert ds["natural_frequency"].attrs["units"] == "Hz"
    meta = json.loads((out / "statespace.json").read_text())
    with np.load(out / "statespace.npz") as arrays:
        assert arrays["A"].shape == (len(meta["states"]),) * 2
        assert arrays["B"].shape[1] == len(meta["inputs"])


def test_cli_rejects_unknown_output_with_exit_2(tmp_path, spreadsim_cmd):
    cmd = spreadsim_cmd + [
        "vibration",
        "paper",
        "--model",
        "rigid5",
        "-o",
        str(tmp_path / "v"),
        "--set",
        "vibration.frf_output='nope'",
    ]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 2
    assert "vibration.frf_output" in done.stderr and "hopper_z" in done.stderr
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "v").exists()


@pytest.mark.heavy
def test_rail_input_end_to_end_flex7_and_skipped_for_rigid5(tmp_path, monkeypatch):
    """frf_input = r_left: flex7 analyses it (hopper bounce peak ≈ 1/(2ζ) of the half lift,
    the Welch check declined with a reason, the export in the rate convention); rigid5
    has no rail input: a clear error alone, a skipped entry in the run stage."""
    from spreadsim.scenario import ScenarioError
    from spreadsim.stages import vibration as stage

    monkeypatch.setattr(stage, "_multibody_available", lambda: False)  # the analytic models only

    sc = scenario_with(
        "vibration.frf_input='r_left'",
        "vibration.campbell_positions=0",
        "vibration.fill_levels=[]",
        "vibration.random_duration=40.0",
    )
    res = vibration_results("flex7", sc)
    s = res.summary
    assert s.frf_peak_unit == "m/m" and s.input_psd_level == sc.vibration.rail_psd
    hop = [k for k, lab in enumerate(res.damped.labels) if lab == "hopper bounce"][0]
    assert s.frf_peak_frequency_hz == pytest.approx(res.damped.frequencies_hz[hop], rel=0.01)
    assert s.frf_peak_magnitude == pytest.approx(0.5 / (2 * res.damped.damping_ratios[hop]), rel=0.15)
    assert not s.random_response_check["performed"] and "rail" in s.random_response_check["reason"]
    assert res.state_space.rate_inputs == {"r_left_dot": "r_left", "r_right_dot": "r_right"}
    with pytest.raises(ScenarioError, match="flex7"):
        vibration_results("rigid5", sc)
    summary = stage.run_stage(sc, tmp_path, StageOptions(fast=True))
    assert "skipped" in summary["models"]["rigid5"] and summary["frf_peak_unit"] == "m/m"
    assert (tmp_path / "flex7" / "summary.json").is_file() and not (tmp_path / "rigid5").exists()


UNDAMPED_FREE = (
    "machine.damping.x=0.0",
    "machine.damping.y=0.0",
    "machine.damping.l=0.0",
    "drive.x.mode='free'",
    "drive.y.mode='free'",
    "vibration.campbell_positions=0",
    "vibration.fill_levels=[]",
    "vibration.random_duration=0.0",
)


def test_an_undamped_model_gives_a_finite_frf_and_says_its_peak_is_unbounded():
    """Rigid5 without any damping and with free drives: rigid-body modes at 0 Hz, the
    FRF evaluated beside the undamped poles (finite everywhere), the peak and the PSD
    variance reported as unbounded with a note instead of a number."""
    res = vibration_results("rigid5", scenario_with(*UNDAMPED_FREE), fast=True)
    s = res.summary
    assert np.all(np.isfinite(res.dataset["frf_magnitude"].values))
    assert math.isnan(s.frf_peak_magnitude) and "undamped" in s.notes["frf_peak_magnitude"]
    assert math.isnan(s.psd_output_rms) and "unbounded" in s.notes["psd_output_rms"]
    assert {m["label"] for m in s.undamped_modes} >= {"hopper bounce"}
    locked = vibration_results(
        "rigid5", scenario_with("vibration.drive_condition='locked'", *UNDAMPED_FREE[5:]), fast=True
    )
    assert math.isfinite(
        locked.summary.frf_peak_magnitude
    )  # the held trolley (a grid point on a pole used to be singular)


def test_an_unstable_operating_point_is_one_error_naming_what_to_change():
    from spreadsim.scenario import ScenarioError

    sc = scenario_with(
        *UNDAMPED_FREE[:5],
        "vibration.campbell_positions=5",
        "vibration.fill_levels=[]",
        "vibration.random_duration=0.0",
    )
    with pytest.raises(ScenarioError, match="unstable") as info:
        vibration_results("flex7", sc, fast=True)
    assert info.value.key == "vibration.campbell_positions" and "drive_condition" in info.value.message
