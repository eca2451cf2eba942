"""Two-way concrete coupling of the multibody model: the equivalent slosh model's modes as
bodies on the hopper against the co-simulation of the same model (an independent
integrator of the oscillators), and against the co-simulation with the CFD itself."""

from __future__ import annotations

import numpy as np
import pytest

from spreadsim.artifacts import StageInputs
from spreadsim.multibody.simulate import simulate_multibody
from spreadsim.slosh.equivalent import EquivalentSloshModel
from spreadsim.stages.cosim import cosimulate_paper
from spreadsim.stages.multibody import compare_couplings, multibody_results

from .conftest import scenario_with

RIGID = ('multibody.beams="rigid"', "simulation.output_dt=0.01")


def test_slosh_bodies_in_the_model_equal_the_cosimulated_slosh_model():
    """Rigid beams, the paper move for 8 s: the sway with the slosh modes as bodies in
    the model follows the two-way co-simulation with the same spring-mass model (its
    oscillators advanced exactly, Gauss-Seidel macro-steps of 0.01 s) within 1.5 % of the
    peak, while the concrete's sloshing itself changes the sway by more than 50 % of it."""
    s = scenario_with(*RIGID, "simulation.t_end=8.0")
    slosh = EquivalentSloshModel.from_scenario(s)
    inside = simulate_multibody(s, slosh=slosh).dataset["theta_x"].values
    cosim = cosimulate_paper(s, None, slosh=EquivalentSloshModel.from_scenario(s)).dataset["theta_x"].values
    rigid = simulate_multibody(s).dataset["theta_x"].values
    peak = np.abs(cosim).max()
    assert np.abs(inside - cosim).max() < 0.015 * peak
    assert np.abs(rigid - cosim).max() > 0.5 * peak


def test_sloshing_masses_heavier_than_the_hopper_are_refused():
    s = scenario_with(*RIGID, "machine.hopper.mass=3000.0")
    with pytest.raises(Exception, match="sloshing masses"):
        simulate_multibody(s, slosh=EquivalentSloshModel.from_scenario(s))


@pytest.mark.slow
def test_twoway_with_the_cfd_agrees_with_twoway_with_the_model_calibrated_on_it(tmp_path):
    """Coarse 2D section (16 x 12 cells), rigid beams, a 1 m/s^2 start: two-way coupling
    with interFoam itself (restarted every 0.04 s) and with the equivalent model calibrated
    on a free-decay CFD run of the same mesh give sway histories within 3 % of the peak of
    each other, where the concrete's sloshing changes the sway by more than 30 % of it."""
    from spreadsim.stages.slosh import run_case
    from spreadsim.stages.slosh_case import case_from_scenario

    sets = (
        *RIGID,
        "simulation.t_end=2.0",
        "slosh.cells_x=16",
        "slosh.cells_z=12",
        "drive.x.start_time=0.1",
        "drive.x.a_max=1.0",
        "multibody.coupling_dt=0.04",
    )
    s = scenario_with(*sets, "slosh.t_end=8.0")
    summary = run_case(
        case_from_scenario(s),
        tmp_path / "calibration",
        progress=None,
        depth=s.machine.hopper.geometry.depth,
        figures=False,
        vtk=False,
    )
    assert summary["calibration"]["calibrated"], summary["calibration"]["reason"]
    inputs = StageInputs.from_paths({"slosh.slosh_model": tmp_path / "calibration" / "slosh_model.json"})
    model, _ = multibody_results(s, tmp_path / "model", "twoway", inputs=inputs)
    assert model.summary["slosh_model"]["source"] == "CFD calibration"
    (tmp_path / "cfd").mkdir()
    cfd, _ = multibody_results(s, tmp_path / "cfd", "twoway-cfd")
    rigid, _ = multibody_results(s, tmp_path / "rigid", "none")
    t = model.dataset["t"].values
    th_model = model.dataset["theta_x"].values
    th_cfd = np.interp(t, cfd.dataset["t"].values, cfd.dataset["theta_x"].values)
    peak = np.abs(th_model).max()
    assert np.abs(th_cfd - th_model).max() < 0.03 * peak
    assert np.abs(rigid.dataset["theta_x"].values - th_model).max() > 0.3 * peak
    report = compare_couplings(cfd, model)
    assert abs(report["quantities"]["peak_theta_x_rad"]["difference_rel"]) < 0.03
