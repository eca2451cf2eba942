"""Two-way co-simulation master (issue 5) against the exact coupled answer: a held-trolley
hopper pendulum carrying the equivalent spring-mass slosh model (linear theory)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from spreadsim.cosim.master import cosimulate
from spreadsim.multibody.subsystem import MultibodySubsystem
from spreadsim.slosh.equivalent import EquivalentSloshModel

from .test_multibody_helpers import scenario

THETA0 = 0.01


def _setup(*extra: str):
    # five multibody steps per 0.01 s macro-step, as the co-simulation of a scenario takes them
    s = scenario(
        'multibody.beams="rigid"',
        'drive.x.mode="free"',
        "machine.trolley.suspension_offset=0.0",
        f"initial.theta_x={THETA0}",
        "multibody.time_step=0.002",
        *extra,
    )
    mb = MultibodySubsystem(s, None, hold_trolley=True)
    mb.init()
    geo = s.machine.hopper.geometry
    slosh = EquivalentSloshModel(
        geo.width,
        geo.depth,
        geo.fill_height,
        s.concrete.density,
        s.environment.gravity,
        n_modes=2,
        damping_ratio=0.0,
        axes="x",
    )
    return s, mb, slosh


def _exact(s, slosh, t: np.ndarray) -> np.ndarray:
    """Hopper X relative to the suspension: m X'' + m g/l X = -sum m_n x_n'', x_n'' + w_n^2 x_n = -X''."""
    m, g, l = s.machine.hopper.mass, s.environment.gravity, s.machine.hopper.length
    mn = np.array([md.mass for md in slosh.modes])
    wn = np.array([md.omega(g, slosh.fill_height) for md in slosh.modes])
    n = len(mn)
    M = np.zeros((n + 1, n + 1))
    M[0, 0] = m
    M[0, 1:] = M[1:, 0] = mn
    M[1:, 1:] = np.diag(mn)
    K = np.diag(np.r_[m * g / l, mn * wn**2])
    w2, V = sla.eigh(K, M)
    q0 = np.r_[l * np.sin(THETA0), np.zeros(n)]
    c = V.T @ M @ q0
    return (V[0] * c) @ np.cos(np.outer(np.sqrt(w2), t))


def test_two_way_coupling_matches_the_coupled_linear_solution():
    s, mb, slosh = _setup()
    log = cosimulate(
        mb,
        slosh,
        4.0,
        macro_step=0.01,
        tolerance=1e-3,
        max_iterations=10,
        concrete_mass=slosh.mass,
        gravity=s.environment.gravity,
    )
    ds = log.to_xarray()
    t = ds["t"].values
    x = ds["hopper_position"].sel(axis="x").values - s.initial.x
    exact = _exact(s, slosh, t)
    amplitude = s.machine.hopper.length * THETA0
    assert np.abs(x - exact).max() < 0.03 * amplitude
    assert ds["coupling_error"].max() <= 1e-3 + 1e-12
    # without the slosh load the pendulum would run at sqrt(g/l): the coupling matters here
    rigid = amplitude * np.cos(np.sqrt(s.environment.gravity / s.machine.hopper.length) * t)
    assert np.abs(rigid - exact).max() > 0.2 * amplitude


def test_explicit_gauss_seidel_reports_a_larger_coupling_error():
    s, mb, slosh = _setup()
    explicit = cosimulate(
        mb,
        slosh,
        1.0,
        macro_step=0.01,
        tolerance=1e-3,
        max_iterations=6,
        concrete_mass=slosh.mass,
        gravity=s.environment.gravity,
        iterate=False,
    )
    s2, mb2, slosh2 = _setup()
    iterated = cosimulate(
        mb2,
        slosh2,
        1.0,
        macro_step=0.01,
        tolerance=1e-3,
        max_iterations=6,
        concrete_mass=slosh2.mass,
        gravity=s2.environment.gravity,
    )
    assert max(explicit.iterations) == 1
    assert max(iterated.iterations) > 1
    assert max(explicit.error) > max(iterated.error)


@pytest.mark.heavy
def test_oneway_holds_for_a_light_concrete_and_fails_for_the_papers():
    """The paper's one-way route (the slosh model's loads on the hopper motion of the run
    with rigid concrete, in the hopper frame) follows the two-way run within 2 % of the
    sway peak for a light concrete (240 kg/m³: 1.4 % measured) and departs from it by more
    than 5 % for the paper's (79 % of the hopper mass), as the hand model's criterion says:
    the concrete's own rotational inertia and its slosh modes shift the pendulum by -0.50 %
    and -4.1 % (first order -0.51 %, -5.1 %). The same loads replayed on the two-way run's
    own motion give the two-way sway back within 1 % for both (the load transfer, the
    couple through the hanger included)."""
    from spreadsim.machine.routes import oneway_validity, oneway_vs_twoway
    from spreadsim.slosh.equivalent import EquivalentSloshModel

    base = ('multibody.beams="rigid"', "simulation.t_end=20.0", "simulation.output_dt=0.01")
    light_s, paper_s = scenario(*base, "concrete.density=240.0"), scenario(*base)
    light, paper = oneway_vs_twoway(light_s), oneway_vs_twoway(paper_s)
    assert light["max_difference_oneway_twoway_rel"] < 0.02
    assert paper["max_difference_oneway_twoway_rel"] > 0.05
    for r in (light, paper):
        assert r["max_difference_replay_twoway_rel"] < 0.01
    # the hand model's exact shift against its first-order form -(mu/2) (c/L)^2 w_p^2 / (w_n^2 - w_p^2),
    # closer the lighter the concrete; the criterion calls the light concrete's route valid
    v_light = oneway_validity(light_s, EquivalentSloshModel.from_scenario(light_s), 20.0, 0.05)
    v_paper = oneway_validity(paper_s, EquivalentSloshModel.from_scenario(paper_s), 20.0, 0.05)
    assert v_light["frequency_shift_rel"] == pytest.approx(v_light["frequency_shift_first_order_rel"], rel=0.05)
    assert v_paper["frequency_shift_rel"] == pytest.approx(v_paper["frequency_shift_first_order_rel"], rel=0.25)
    assert v_paper["frequency_shift_rel"] < v_light["frequency_shift_rel"] < 0.0


def test_hopper_frame_turns_the_hanger_towards_the_hopper():
    """The hopper frame of the co-simulation maps the hopper's down axis onto the hanger's
    direction (sin θx cos θy, sin θy, -cos θx cos θy) of paper eq. 2, and is a rotation."""
    from spreadsim.cosim.master import hopper_frame

    for tx, ty in ((0.1, 0.0), (0.0, 0.1), (0.3, -0.2)):
        R = hopper_frame(tx, ty)
        down = R @ np.array([0.0, 0.0, -1.0])
        assert down == pytest.approx([np.sin(tx) * np.cos(ty), np.sin(ty), -np.cos(tx) * np.cos(ty)], abs=1e-12)
        assert R.T @ R == pytest.approx(np.eye(3), abs=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)


def test_two_way_run_keeps_the_whole_sensor_series():
    """The two-way co-simulation's result holds the multibody sensor series over all
    macro-steps (repeated steps dropped), sampled like a monolithic run: with the slosh
    coupling switched off (iterations accepted, the slosh model's mass made negligible)
    it equals the monolithic run of the same move (within 1 % of the swing: each macro-step
    restarts the generalized-alpha integrator, measured 0.26 %)."""
    from spreadsim.machine.routes import cosimulate_paper
    from spreadsim.multibody.simulate import simulate_multibody

    s = scenario(
        'multibody.beams="rigid"', "simulation.t_end=2.0", "simulation.output_dt=0.01", "concrete.density=1e-3"
    )
    two = cosimulate_paper(s, None)
    one = simulate_multibody(s)
    t2, t1 = two.dataset["t"].values, one.dataset["t"].values
    assert len(t2) == len(t1) and np.all(np.diff(t2) > 0)
    assert np.abs(t2 - t1).max() < 1e-9
    for name in ("trolley_x", "theta_x", "hopper_z"):
        a, b = two.dataset[name].values, one.dataset[name].values
        assert np.abs(a - b).max() <= 1e-2 * max(np.abs(b - b[0]).max(), 1e-6), name
    assert two.summary.extra["max_coupling_error"] <= s.multibody.coupling_tolerance
    assert "coupling_error" in two.dataset and two.dataset.sizes["t_macro"] == round(2.0 / s.multibody.coupling_dt)


def test_extrapolated_first_guess_needs_fewer_passes():
    """Starting each macro-step from the linear extrapolation of the last two steps' mean
    hopper acceleration (a second-order predictor) meets the same tolerance in fewer
    Gauss-Seidel passes than the zero-order guess (the last step's mean)."""
    runs = {}
    for predict in (False, True):
        s, mb, slosh = _setup()
        runs[predict] = cosimulate(
            mb,
            slosh,
            2.0,
            macro_step=0.01,
            tolerance=1e-3,
            max_iterations=10,
            concrete_mass=slosh.mass,
            gravity=s.environment.gravity,
            predict=predict,
        )
    for log in runs.values():
        assert max(log.error) <= 1e-3 + 1e-12
    assert np.mean(runs[True].iterations) < 0.8 * np.mean(runs[False].iterations)
