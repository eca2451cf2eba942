"""Every model result follows one protocol (:class:`spreadsim.records.Result`): a dataset,
a typed summary record, its checks, ``to_xarray()`` and ``write(folder)``; the record's
JSON parses back into the same record, from memory and from the written ``summary.json``.
The old access paths (the summary as a dict, ``SloshResult.summary()``, check records
indexed by key) still work, with a DeprecationWarning."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from spreadsim.records import Check, Result, Summary
from spreadsim.results import to_jsonable
from spreadsim.scenario import load_scenario, with_values

from .test_multibody_helpers import small_modal_file
from .test_slosh_calibrate import synthetic_run


def assert_follows_the_protocol(result: object, folder: Path) -> Summary:
    """``result`` is a :class:`Result` whose summary round-trips through its JSON and its file."""
    assert isinstance(result, Result), type(result).__name__
    assert isinstance(result.to_xarray(), xr.Dataset) and isinstance(result.dataset, xr.Dataset)
    summary = result.summary
    assert isinstance(summary, Summary)
    assert isinstance(result.checks, tuple) and all(isinstance(c, Check) for c in result.checks)
    assert result.checks == (summary.checks or ())
    record = type(summary)
    again = record.from_json(summary.to_json())
    assert again == summary and again.to_json() == summary.to_json()
    folder.mkdir(parents=True, exist_ok=True)
    result.write(folder)
    written = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    from_file = record.from_json(written, strict=True)
    assert from_file == record.from_json(to_jsonable(summary.to_json()))  # NaN is null in the file
    assert from_file.to_json() == written
    return summary


def test_simulation_results(tmp_path):
    from spreadsim.lagrange.simulation import simulate
    from spreadsim.summaries import SimulationSummary

    run = simulate("flex7", load_scenario(None))
    summary = assert_follows_the_protocol(run, tmp_path / "flex7")
    assert isinstance(summary, SimulationSummary) and summary.peak_z_m > 0 and len(run.checks) >= 5
    assert "peak_z_m" not in simulate("rigid5", load_scenario(None)).summary.to_json()  # flex7's only


def test_multibody_results(tmp_path):
    from spreadsim.multibody.simulate import simulate_multibody
    from spreadsim.summaries import MultibodySummary

    sc = with_values(load_scenario(None), {"multibody.beams": "rigid", "simulation.t_end": 2.0})
    summary = assert_follows_the_protocol(simulate_multibody(sc), tmp_path / "mb")
    assert isinstance(summary, MultibodySummary) and summary.n_ode2 == 20 and summary.routes is None


def test_vibration_results(tmp_path):
    from spreadsim.lagrange.linearize import linearize
    from spreadsim.summaries import ModeRow, VibrationSummary
    from spreadsim.vibration.analysis import vibration_analysis

    sc = load_scenario(None)
    system = linearize("rigid5", sc)
    assert system.operating_point.hopper_mass_kg == sc.machine.hopper.mass  # typed, not a dict entry
    assert system.operating_point["hopper_mass_kg"] == sc.machine.hopper.mass  # and still the mapping it reads as
    results = vibration_analysis(system, sc.vibration.model_copy(update={"random_duration": 0.0}))
    summary = assert_follows_the_protocol(results, tmp_path / "rigid5")
    assert isinstance(summary, VibrationSummary) and all(isinstance(r, ModeRow) for r in summary.mode_table)
    assert summary.operating_point.trolley_position_m == pytest.approx(0.5 * sc.machine.beams.span)
    assert {"vibration.nc", "modes.csv", "statespace.json"} <= {p.name for p in (tmp_path / "rigid5").iterdir()}
    assert "map_mode" not in results.to_xarray().dims  # no frequency maps computed here


def test_slosh_result(tmp_path):
    from spreadsim.summaries import SloshSummary

    run = synthetic_run(0.05)
    right = run.eta["right_obs"]
    run = dataclasses.replace(
        run,
        eta={**run.eta, "left_wall": -1.2 * right, "right_wall": 1.2 * right},
        columns={"left_obs": 0.05, "right_obs": 1.55, "left_wall": 0.0, "right_wall": 1.6},
    )
    summary = assert_follows_the_protocol(run, tmp_path / "slosh")
    assert isinstance(summary, SloshSummary) and summary.box is None and summary.run is None
    assert summary.depth_m == 2.4 and [c.group for c in run.checks][:2] == ["paper", "paper"]
    assert (tmp_path / "slosh" / "slosh.nc").is_file()
    with pytest.warns(DeprecationWarning, match=r"SloshResult.summary\(\) is deprecated"):
        old = run.summary()  # the method of before: the dict
    assert to_jsonable(old) == to_jsonable(summary.to_json()) and isinstance(old["checks"][0], dict)


def test_beam_analysis(tmp_path_factory):
    from spreadsim.summaries import BeamSummary

    _, beam = small_modal_file(tmp_path_factory.getbasetemp())
    folder = tmp_path_factory.mktemp("beam_protocol")
    summary = assert_follows_the_protocol(beam, folder)
    assert isinstance(summary, BeamSummary) and summary.moving_load is None
    ds = beam.to_xarray()
    assert np.allclose(ds["natural_frequency"].values, beam.frequencies_hz)
    assert summary.timoshenko_1d_classes == beam.beam1d_classes and len(beam.checks) == 5


def test_the_old_dict_access_still_works_with_a_warning():
    from spreadsim.lagrange.simulation import simulate
    from spreadsim.verdicts import check

    run = simulate("rigid5", load_scenario(None))
    with pytest.warns(DeprecationWarning, match="summary.peak_theta_x_rad"):
        assert run.summary["peak_theta_x_rad"] == run.summary.peak_theta_x_rad
    with pytest.warns(DeprecationWarning):
        assert run.summary.get("no such key", 3) == 3
    with pytest.warns(DeprecationWarning):
        assert isinstance(run.summary["checks"][0], dict)  # the JSON of a typed field
    with pytest.warns(DeprecationWarning):
        run.summary["mine"] = 1  # an untyped key: kept in extra, written
    assert run.summary.extra == {"mine": 1} and run.summary.to_json()["mine"] == 1
    c = check("analytic", "q", 1.0, 1.0, "ref", "Hz", 0.01)
    with pytest.warns(DeprecationWarning, match="check.verdict"):
        assert c["verdict"] == "pass"
