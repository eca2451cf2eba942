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
    the hopper frame follows the two-way co-simulation with the same spring-mass model in
    the tilting frame (its oscillators advanced exactly, Gauss-Seidel macro-steps of
    0.01 s) within 1.5 % of the peak."""
    s = scenario_with(*RIGID, "simulation.t_end=8.0")
    inside = simulate_multibody(s, slosh=EquivalentSloshModel.from_scenario(s)).dataset["theta_x"].values
    cosim = cosimulate_paper(s, None, slosh=EquivalentSloshModel.from_scenario(s)).dataset["theta_x"].values
    peak = np.abs(cosim).max()
    assert np.abs(inside - cosim).max() < 0.015 * peak


#: a pendulum that only swings: the trolley 1e4 t (its servo holds it), no damping, one X mode
FREE_SWING = (
    *RIGID,
    'multibody.hanger="rigid"',
    "simulation.output_dt=0.005",
    "drive.x.distance=0.0",
    "machine.trolley.mass=1e7",
    "machine.damping.l=0.0",
    "machine.damping.x=0.0",
)


def _one_mode(s):
    return EquivalentSloshModel.from_scenario(s, n_modes=1, axes="x", damping_ratio=0.0)


def _slosh_index(mbs, node):
    """Index of a one-coordinate node in the system's ODE2 coordinates."""
    return int(mbs.GetNodeODE2Index(node))


def _zero_crossing_period(t, y):
    k = np.where(np.diff(np.sign(y)) > 0)[0]
    crossings = t[k] - y[k] * (t[k + 1] - t[k]) / (y[k + 1] - y[k])
    return float(np.diff(crossings).mean())


def test_a_swinging_hopper_does_not_slosh_its_concrete():
    """Hand model of the hopper in its own frame (held suspension point, one slosh mode of
    mass m_n and frequency w_n at the hopper centroid, pendulum of mass m and length L):
    T = m L² θ'²/2 + m_n L θ' η' + m_n η'²/2, V = m g L θ²/2 + m_n g θ η + m_n w_n² η²/2.
    Its η equation, η'' + w_n² η = -(L θ'' + g θ), is not driven by the pendulum's own
    swing θ'' = -g θ / L: the pendulum mode keeps η = 0 and the period 2π sqrt(L/g)
    exactly. The multibody model, started swinging, keeps the concrete still to 1e-3 of
    the hopper's swing L θ and the period to 0.1 % -- where a level hopper (the concrete
    driven by the hopper's acceleration alone) sloshes by more than its swing."""
    s = scenario_with(*FREE_SWING, "simulation.t_end=12.0", "initial.theta_x_dot=0.1")
    ds = simulate_multibody(s, slosh=_one_mode(s)).dataset
    theta, eta, t = ds["theta_x"].values, ds["slosh_displacement"].values[:, 0], ds["t"].values
    length, g = s.machine.hopper.length, s.environment.gravity
    assert np.abs(eta).max() < 1e-3 * length * np.abs(theta).max()
    assert _zero_crossing_period(t, theta) == pytest.approx(2 * np.pi * np.sqrt(length / g), rel=1e-3)
    # the level hopper's oscillator under the same swing: eta'' + w^2 eta = -L theta''
    w = _one_mode(s).modes[0].omega(g, _one_mode(s).fill_height)
    wp = np.sqrt(g / length)
    level_amplitude = length * wp**2 * np.abs(theta).max() / abs(w**2 - wp**2)
    assert level_amplitude > length * np.abs(theta).max()


def test_coupled_frequencies_of_pendulum_and_slosh_mode_equal_the_hand_model():
    """The hand model above has det(K - λ M) = m_n (g - λ L) [m L (w_n² - λ) - m_n (g - λ L)]:
    λ1 = g / L (the pendulum, unchanged) and λ2 = (m L w_n² - m_n g) / (L (m - m_n)) (the
    slosh mode with the hopper following it). Started with the concrete displaced, the
    multibody model swings in both; a least-squares fit of two sinusoids to its sway finds
    them within 0.2 %."""
    import exudyn as exu
    from scipy.optimize import curve_fit

    from spreadsim.multibody.subsystem import MultibodySubsystem

    s = scenario_with(*FREE_SWING, "simulation.t_end=20.0")
    model = _one_mode(s)
    sub = MultibodySubsystem(s, None, slosh=_one_mode(s))
    sub.init()
    mbs = sub.model.mbs
    state = mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Initial)
    state[_slosh_index(mbs, sub.model.slosh_nodes[0])] = 0.02
    mbs.systemData.SetODE2Coordinates(state, configuration=exu.ConfigurationType.Initial)
    sub.step(s.simulation.t_end)
    ds = sub.collect()
    m, length, g = s.machine.hopper.mass, s.machine.hopper.length, s.environment.gravity
    mode = model.modes[0]
    w2 = mode.omega(g, model.fill_height) ** 2
    f1 = np.sqrt(g / length) / (2 * np.pi)
    f2 = np.sqrt((m * length * w2 - mode.mass * g) / (length * (m - mode.mass))) / (2 * np.pi)
    t = ds["t"].values
    after = t > 0.5
    y = ds["theta_x"].values[after]

    def two_tones(tt, a1, p1, fa, a2, p2, fb):
        return a1 * np.sin(2 * np.pi * fa * tt + p1) + a2 * np.sin(2 * np.pi * fb * tt + p2)

    amp = np.abs(y).max()
    best = None
    for p1 in (0.0, 2.0, 4.0):
        for p2 in (0.0, 2.0, 4.0):
            try:
                popt, _ = curve_fit(two_tones, t[after], y, p0=[amp, p1, f1 * 1.01, amp / 10, p2, f2 * 0.99])
            except RuntimeError:
                continue
            res = np.sum((two_tones(t[after], *popt) - y) ** 2)
            if best is None or res < best[0]:
                best = (res, popt)
    assert best is not None
    fitted = sorted([abs(best[1][2]), abs(best[1][5])])
    assert fitted[0] == pytest.approx(f1, rel=2e-3)
    assert fitted[1] == pytest.approx(f2, rel=2e-3)


def test_sloshing_masses_heavier_than_the_hopper_are_refused():
    s = scenario_with(*RIGID, "machine.hopper.mass=3000.0")
    with pytest.raises(Exception, match="sloshing masses"):
        simulate_multibody(s, slosh=EquivalentSloshModel.from_scenario(s))


@pytest.mark.slow
def test_twoway_with_the_cfd_agrees_with_twoway_with_the_model_calibrated_on_it(tmp_path):
    """Coarse 2D section (16 x 12 cells), rigid beams, a 1 m/s^2 start: two-way coupling
    with interFoam itself (restarted every 0.04 s) and with the equivalent model calibrated
    on a free-decay CFD run of the same mesh give sway histories within 3 % of the peak of
    each other, both in the frame of the hopper on its hanger."""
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
    t = model.dataset["t"].values
    th_model = model.dataset["theta_x"].values
    th_cfd = np.interp(t, cfd.dataset["t"].values, cfd.dataset["theta_x"].values)
    peak = np.abs(th_model).max()
    assert np.abs(th_cfd - th_model).max() < 0.03 * peak
    report = compare_couplings(cfd, model)
    assert abs(report["quantities"]["peak_theta_x_rad"]["difference_rel"]) < 0.03
