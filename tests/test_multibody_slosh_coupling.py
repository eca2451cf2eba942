"""Two-way concrete coupling of the multibody model: the equivalent slosh model's modes as
bodies on the hopper against the co-simulation of the same model (an independent
integrator of the oscillators), and against the co-simulation with the CFD itself."""

from __future__ import annotations

import numpy as np
import pytest

from spreadsim.artifacts import StageInputs
from spreadsim.machine.routes import cosimulate_paper
from spreadsim.multibody.simulate import simulate_multibody
from spreadsim.slosh.equivalent import EquivalentSloshModel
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


def _hand_model(m, length, g, mode_mass, omega, c, inertia):
    """Hand model of the hopper in its own frame: held suspension point, pendulum of mass m
    and length L, one slosh mode of mass m_n and frequency w_n whose mass point sits c
    above the hopper centroid (r = L - c from the suspension point), coordinate eta along
    the tilted floor:

        T = (m L² + I) θ'²/2 + m_n r θ' η' + m_n η'²/2,   V = m g L θ²/2 + m_n g θ η + m_n w_n² η²/2

    (I the concrete's own rotational inertia, which turns with the hanger),
    det(K - λ M) = 0 is a λ² + b λ + c0 = 0 with a = m L² + I - m_n r², b = 2 m_n g r
    - (m L² + I) w_n² - m g L, c0 = m g L w_n² - m_n g²; the mode shape is
    eta/θ = (λ r - g)/(w_n² - λ).
    Returns the two frequencies [Hz] and eta/θ of each mode."""
    r = length - c
    j = m * length**2 + inertia
    a = j - mode_mass * r**2
    b = 2 * mode_mass * g * r - j * omega**2 - m * g * length
    c0 = m * g * length * omega**2 - mode_mass * g**2
    lam = np.sort(np.roots([a, b, c0]).real)
    return np.sqrt(lam) / (2 * np.pi), (lam * r - g) / (omega**2 - lam)


def test_coupled_frequencies_and_shapes_of_pendulum_and_slosh_mode_equal_the_hand_model():
    """The multibody model (rigid beams and hanger, a 1e4 t trolley held by its servo, one
    undamped X mode at its mass height above the floor, ``SloshMode.mass_height``), started
    with the concrete displaced, swings in the two modes of the hand model: a least-squares
    fit of two sinusoids to its sway finds both frequencies within 0.2 %, and the slosh
    displacement's share of each, eta/θ, within 3 %. Paper hopper: 0.4362 Hz and 0.8790 Hz
    (rigid concrete: 0.4550 Hz), eta/θ = 0.119 m in the pendulum mode -- where the level
    hopper, the concrete driven by the hopper's acceleration alone, would give more than
    three times as much."""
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
    h = model.fill_height
    omega = mode.omega(g, h)
    freqs, shapes = _hand_model(m, length, g, mode.mass, omega, mode.mass_height(h) - h / 2, model.pitch_inertia()[1])
    t = ds["t"].values
    after = t > 0.5
    y = ds["theta_x"].values[after]
    eta = ds["slosh_displacement"].values[after, 0]

    def two_tones(tt, a1, p1, fa, a2, p2, fb):
        return a1 * np.sin(2 * np.pi * fa * tt + p1) + a2 * np.sin(2 * np.pi * fb * tt + p2)

    amp = np.abs(y).max()
    best = None
    for p1 in (0.0, 2.0, 4.0):
        for p2 in (0.0, 2.0, 4.0):
            try:
                popt, _ = curve_fit(two_tones, t[after], y, p0=[amp, p1, freqs[0] * 1.01, amp, p2, freqs[1] * 0.99])
            except RuntimeError:
                continue
            res = np.sum((two_tones(t[after], *popt) - y) ** 2)
            if best is None or res < best[0]:
                best = (res, popt)
    assert best is not None
    fitted = np.array(sorted([abs(best[1][2]), abs(best[1][5])]))
    assert fitted == pytest.approx(freqs, rel=2e-3)
    # eta and theta projected on each fitted tone: their ratio is the mode shape
    basis = np.column_stack([f(2 * np.pi * fk * t[after]) for fk in fitted for f in (np.sin, np.cos)])
    cy = np.linalg.lstsq(basis, y, rcond=None)[0].reshape(2, 2)
    ce = np.linalg.lstsq(basis, eta, rcond=None)[0].reshape(2, 2)
    ratios = [float(ce[k] @ cy[k] / (cy[k] @ cy[k])) for k in range(2)]
    assert ratios == pytest.approx(list(shapes), rel=0.03)
    level = -length * (2 * np.pi * freqs[0]) ** 2 / (omega**2 - (2 * np.pi * freqs[0]) ** 2)
    assert abs(level) > 3 * abs(shapes[0])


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
    from spreadsim.machine.slosh_case import slosh_case
    from spreadsim.stages.slosh import run_case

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
        slosh_case(s),
        tmp_path / "calibration",
        progress=None,
        depth=s.machine.hopper.geometry.depth,
        figures=False,
        vtk=False,
    )
    assert summary["calibration"]["calibrated"], summary["calibration"]["reason"]
    inputs = StageInputs.from_paths({"slosh.slosh_model": tmp_path / "calibration" / "slosh_model.json"})
    model, _ = multibody_results(s, tmp_path / "model", "twoway", inputs=inputs)
    assert model.summary.slosh_model.source == "CFD calibration"
    (tmp_path / "cfd").mkdir()
    cfd, _ = multibody_results(s, tmp_path / "cfd", "twoway-cfd")
    t = model.dataset["t"].values
    th_model = model.dataset["theta_x"].values
    th_cfd = np.interp(t, cfd.dataset["t"].values, cfd.dataset["theta_x"].values)
    peak = np.abs(th_model).max()
    assert np.abs(th_cfd - th_model).max() < 0.03 * peak
    report = compare_couplings(cfd, model)
    assert abs(report["quantities"]["peak_theta_x_rad"]["difference_rel"]) < 0.03


@pytest.mark.slow
def test_a_freely_swinging_hopper_sloshes_in_the_cfd_as_the_hopper_frame_model_says(tmp_path, monkeypatch):
    """No drive, the hopper started swinging (0.1 rad/s), rigid beams, coarse 16 x 12 section
    for 3 s: the two-way co-simulation with interFoam in the swaying frame (rotation terms
    included) follows the two-way model of the slosh modes in the hopper frame within 5 % of
    the sway peak (measured 4.0 %: the model is potential theory with the damping fitted to the
    paper's CFD on a finer mesh, not calibrated on this one), and not the level-hopper model
    (the concrete driven by the hopper's acceleration alone: a tuned-mass damper on the
    pendulum), which departs from it by more than 10 %."""
    import spreadsim.multibody.model as mm

    sets = (
        *RIGID,
        'multibody.hanger="rigid"',
        "simulation.t_end=3.0",
        "slosh.cells_x=16",
        "slosh.cells_z=12",
        "drive.x.distance=0.0",
        "initial.theta_x_dot=0.1",
        "multibody.coupling_dt=0.04",
    )
    s = scenario_with(*sets)
    (tmp_path / "cfd").mkdir()
    cfd, _ = multibody_results(s, tmp_path / "cfd", "twoway-cfd")
    frame = simulate_multibody(s, slosh=EquivalentSloshModel.from_scenario(s)).dataset

    # the level hopper: each mode moved by the hopper centroid's acceleration only, no tilt, no rotation
    def level_rows(axis, length, c):
        tilt, point = np.zeros(6), np.zeros(6)
        point[3 if axis == "x" else 4] = 1.0
        return tilt, point

    monkeypatch.setattr(mm, "slosh_body_rows", level_rows)
    flat = EquivalentSloshModel.from_scenario(s)
    monkeypatch.setattr(flat, "pitch_inertia", lambda: (0.0, 0.0))
    level = simulate_multibody(s, slosh=flat).dataset
    t = frame["t"].values
    th = frame["theta_x"].values
    th_cfd = np.interp(t, cfd.dataset["t"].values, cfd.dataset["theta_x"].values)
    peak = np.abs(th).max()
    assert np.abs(th_cfd - th).max() < 0.05 * peak
    assert np.abs(level["theta_x"].values - th).max() > 0.10 * peak
