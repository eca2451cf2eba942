"""The multibody stage's cross-model checks against the Lagrange models' results: they
pass on agreeing results and fail on a broken one (each check must be able to fail)."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import xarray as xr

from spreadsim.artifacts import StageInputs
from spreadsim.results import write_netcdf
from spreadsim.section import section_properties
from spreadsim.stages.multibody import FE_SHEAR_SOFTENING, cross_model_checks
from spreadsim.summaries import MultibodySummary

from .conftest import scenario_with


def _swing(t: np.ndarray, period: float, amplitude: float) -> np.ndarray:
    return amplitude * np.sin(2 * np.pi * t / period) * (t > 1.0)


def _inputs(tmp_path, period: float, peak: float, min_z: float) -> StageInputs:
    t = np.arange(0.0, 20.0, 0.01)
    ds = xr.Dataset({"theta_x": (("t",), _swing(t, period, peak), {"units": "rad", "long_name": "sway"})}, {"t": t})
    ds["t"].attrs.update(units="s", long_name="time")
    write_netcdf(ds, tmp_path / "r5.nc", command="test")
    (tmp_path / "r5.json").write_text(json.dumps({"peak_theta_x_rad": peak, "move_end_s": 1.0}))
    (tmp_path / "f7.json").write_text(json.dumps({"min_z_m": min_z}))
    return StageInputs.from_paths(
        {
            "simulate_rigid5.summary": tmp_path / "r5.json",
            "simulate_rigid5.timeseries": tmp_path / "r5.nc",
            "simulate_flex7.summary": tmp_path / "f7.json",
        }
    )


def test_cross_model_checks_pass_on_agreement_and_fail_on_a_broken_result(tmp_path):
    sc = scenario_with()
    beams = sc.machine.beams
    props = section_properties(beams.section)
    own = (
        5
        * beams.material.rho
        * props.area
        * sc.environment.gravity
        * beams.span**4
        / (384 * beams.material.E * props.I_yy)
    )
    t = np.arange(0.0, 20.0, 0.01)
    z = -2.5e-3
    deflection = abs(z) * (1 + FE_SHEAR_SOFTENING) + own
    rigid = SimpleNamespace(
        dataset=xr.Dataset({"theta_x": (("t",), _swing(t, 2.237, 0.14))}, {"t": t}),
        summary=MultibodySummary.from_json({"peak_theta_x_rad": 0.14, "max_beam_deflection_m": deflection}),
    )
    (tmp_path / "ok").mkdir()
    good = cross_model_checks(sc, rigid, _inputs(tmp_path / "ok", 2.237, 0.14, z))
    assert [c.verdict for c in good] == ["pass", "pass", "pass"]
    (tmp_path / "bad").mkdir()
    bad = cross_model_checks(sc, rigid, _inputs(tmp_path / "bad", 2.237 * 1.03, 0.14 * 1.05, z * 1.3))
    assert [c.verdict for c in bad] == ["fail", "fail", "fail"]
    assert cross_model_checks(sc, rigid, StageInputs()) == []
