"""Cross-validation of the multibody model (issue 5): statics vs the FE stage and beam
theory, sway vs the analytic rigid5 model, drive force balance."""

from __future__ import annotations

import numpy as np
import pytest

from spreadsim.lagrange.simulation import simulate
from spreadsim.multibody.flexbody import load_flexible_beam
from spreadsim.multibody.simulate import simulate_multibody
from spreadsim.multibody.subsystem import MultibodySubsystem
from spreadsim.section import trolley_wheel_mass

from .test_multibody_helpers import scenario, small_modal_file


@pytest.fixture(scope="module")
def fe(tmp_path_factory):
    return small_modal_file(tmp_path_factory.getbasetemp())


def _parked(fb, *overrides: str) -> MultibodySubsystem:
    s = scenario('drive.x.mode="free"', *overrides)
    sub = MultibodySubsystem(s, [fb, fb], beam_gravity=False)
    sub.init()
    return sub


def test_static_deflection_equals_fe_static_solution(fe):
    """Parked trolley (wheels on rail stations 3.5 and 4.5 m): the rail deflection under the
    wheels equals the full FE model's static solution for the same wheel loads."""
    import exudyn as exu

    from spreadsim.fem import modal

    path, analysis = fe
    fb = load_flexible_beam(path)
    sub = _parked(fb, "initial.x=4.0", "multibody.wheelbase=1.0")
    mbs = sub.model.mbs
    q = np.asarray(mbs.GetNodeOutput(sub.model.beam_modal_nodes[0], exu.OutputVariableType.Coordinates))
    xs = 4.0 + sub.model.wheel_local[:2, 0]
    mb = np.array([fb.rail_deflection(q, x) for x in xs])
    loads = [float(mbs.GetObjectOutput(c, exu.OutputVariableType.Force)[2]) for c in sub.model.contacts[:2]]
    # the two wheels carry a quarter of the trolley and hopper weight each
    weight = (sub.scenario.machine.trolley.mass + sub.scenario.machine.hopper.mass) * sub.scenario.environment.gravity
    assert -np.array(loads) == pytest.approx([weight / 4] * 2, rel=1e-3)
    cm, fem = analysis.supported, analysis.fe
    f = np.zeros(cm.T.shape[0])
    for x, load in zip(xs, loads):
        nodes, w = fb.rail_weights(x)
        f[fem.node_dofs[nodes, 2]] += load * w
    u = cm.node_displacements(modal.ShiftInvert(cm.K, None, 0.0).solve(cm.T.T @ f))
    fe_defl = np.array([fb.rail_weights(x)[1] @ u[fb.rail_weights(x)[0], 2] for x in xs])
    assert mb == pytest.approx(fe_defl, rel=1e-3)
    assert mb.max() < -1e-3


def test_midspan_deflection_vs_analytic_k_of_x(fe):
    """Trolley at mid-span, both wheels of a beam at one point: deflection = weight / k(x) of
    the rigid-flexible model (paper eq. 16, Euler-Bernoulli) plus the shear compliance
    x (r - x) / (r kGA) of a Timoshenko beam, which the FE beam has (about 9 % of the total
    for the paper's 8 m I-beam), within 2 %; the FE beam is softer than Euler-Bernoulli."""
    import exudyn as exu

    from spreadsim.fem import timoshenko
    from spreadsim.symbolic.models import parameter_values

    path, _ = fe
    fb = load_flexible_beam(path)
    sub = _parked(fb, "initial.x=4.0", "multibody.wheelbase=0.001")
    s = sub.scenario
    q = np.asarray(sub.model.mbs.GetNodeOutput(sub.model.beam_modal_nodes[0], exu.OutputVariableType.Coordinates))
    mb = -fb.rail_deflection(q, 4.0)
    p = parameter_values("flex7", s)
    x, r = 4.0, p["r"]
    k = 3 * p["EI"] * r / (x**2 * (r - x) ** 2)
    per_beam = (p["M"] + p["m"]) * p["g"] / 2
    euler = per_beam / k
    bp = timoshenko.beam_properties(s.machine.beams.section, s.machine.beams.material)
    timo = euler + per_beam * x * (r - x) / (r * bp.kGA_z)
    assert mb == pytest.approx(timo, rel=0.02)
    assert 1.02 < mb / euler < 1.15


def _crossings(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    i = np.flatnonzero(np.sign(y[:-1]) != np.sign(y[1:]))
    return t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])


def test_rigid_beams_sway_matches_rigid5():
    """Rigid beams, no slosh, the paper's 4 m move: sway frequency and residual amplitude
    equal rigid5's within 1 %."""
    s = scenario(
        "simulation.t_end=17.0",
        "simulation.output_dt=0.005",
        "machine.trolley.suspension_offset=0.0",
        'multibody.beams="rigid"',
        "multibody.time_step=0.001",
    )
    ds = simulate_multibody(s).dataset
    ref = simulate("rigid5", s).dataset
    t = ds["t"].values
    after = t > 11.5  # the move ends at 11.5 s
    results = []
    for theta in (ds["theta_x"].values, np.interp(t, ref["t"].values, ref["theta_x"].values)):
        z = _crossings(t[after], theta[after])
        results.append((2 * np.mean(np.diff(z)), np.abs(theta[after]).max()))
    (period_mb, amp_mb), (period_r5, amp_r5) = results
    assert period_mb == pytest.approx(period_r5, rel=0.01)
    assert amp_mb == pytest.approx(amp_r5, rel=0.01)
    assert amp_r5 > 0.01  # the move leaves a clear sway
    g, l = s.environment.gravity, s.machine.hopper.length
    assert period_mb == pytest.approx(2 * np.pi * np.sqrt(l / g), rel=0.02)


def test_drive_follows_profile_and_rack_force_balances_momentum():
    """Motor speed follows the trapezoidal profile (within the sway disturbance the 2 Hz loop
    leaves, the same as rigid5's drive within 2 % of v_max); the rack force equals the rate of
    change of the trolley's and hopper's momentum (with the wheels' spin) plus the travel
    resistance within 1 %."""
    from spreadsim.motion.profile import trapezoid

    s = scenario(
        "simulation.t_end=6.0", "simulation.output_dt=0.005", 'multibody.beams="rigid"', "multibody.time_step=0.001"
    )
    ds = simulate_multibody(s).dataset
    t = ds["t"].values
    d = s.drive.x
    v_ref = np.array([trapezoid(tt - d.start_time, d.distance, d.v_max, d.a_max)[1] for tt in t])
    v_motor = ds["motor_speed"].sel(motor="trolley").values * s.multibody.pinion_radius / s.multibody.gear_ratio
    assert np.abs(v_motor - v_ref).max() < 0.05 * d.v_max
    ref = simulate("rigid5", s).dataset
    assert np.abs(v_motor - np.interp(t, ref["t"].values, ref["x_dot"].values)).max() < 0.02 * d.v_max
    M, m = s.machine.trolley.mass, s.machine.hopper.mass
    spin = 2 * trolley_wheel_mass(s)  # the rolling wheels' inertia, 4 x (m r^2 / 2) / r^2
    momentum_rate = (M + spin) * ds["trolley_x_ddot"].values + m * ds["hopper_x_ddot"].values
    resistance = s.machine.damping.x * ds["trolley_x_dot"].values
    rack = ds["rack_force"].sel(motor="trolley").values
    window = (t > 0.6) & (t < 5.9)
    scale = np.abs(rack[window]).max()
    assert scale > 0.5 * (M + m) * d.a_max
    assert np.abs(rack - momentum_rate - resistance)[window].max() < 0.01 * scale
    # the wheels roll without slip: each turned by the travel over its radius
    travel = ds["trolley_x"].values[-1] - ds["trolley_x"].values[0]
    assert ds["wheel_angle"].values[-1] == pytest.approx([travel / s.multibody.trolley_wheel_radius] * 4, rel=1e-6)


def test_oneway_force_table_offsets_the_pendulum():
    """One-way loads from ``excitation.hopper_force_table``: a constant horizontal force F on
    the hopper of the parked machine makes the undamped pendulum swing about tan θ = F / (m g)."""
    F = 2000.0
    s = scenario(
        "simulation.t_end=5.5",
        "simulation.output_dt=0.005",
        'multibody.beams="rigid"',
        "machine.trolley.suspension_offset=0.0",
        "drive.x.distance=0.0",
        f"excitation.hopper_force_table=[[0.0, {F}, 0.0, 0.0], [100.0, {F}, 0.0, 0.0]]",
    )
    ds = simulate_multibody(s, coupling="oneway").dataset
    none = simulate_multibody(s, coupling="none").dataset
    assert np.abs(none["theta_x"].values).max() < 1e-6
    t, th = ds["t"].values, ds["theta_x"].values
    g, l, m = s.environment.gravity, s.machine.hopper.length, s.machine.hopper.mass
    period = 2 * np.pi * np.sqrt(l / g)
    window = t >= t[-1] - 2 * period
    assert th[window].mean() == pytest.approx(np.arctan(F / (m * g)), rel=0.03)
    assert th.max() == pytest.approx(2 * np.arctan(F / (m * g)), rel=0.03)


@pytest.mark.parametrize("unilateral", [True, False])
def test_wheel_lift_off_under_an_upward_hopper_load(unilateral):
    """An upward pull on the hopper of 1.5x the weight on the wheels for 0.1 s: with the
    unilateral contact the wheels lift (normal force exactly 0, trolley rises, reported);
    the bilateral spring instead goes into tension and holds the trolley down."""
    W = (2000.0 + 7000.0) * 9.80665
    table = f"[[0.2, 0.0, 0.0, 0.0], [0.21, 0.0, 0.0, {1.5 * W}], [0.3, 0.0, 0.0, {1.5 * W}], [0.31, 0.0, 0.0, 0.0]]"
    s = scenario(
        "simulation.t_end=0.6",
        "simulation.output_dt=0.005",
        'multibody.beams="rigid"',
        'drive.x.mode="free"',
        f"multibody.unilateral_contact={'true' if unilateral else 'false'}",
        f"excitation.hopper_force_table={table}",
    )
    r = simulate_multibody(s, coupling="oneway")
    f = r.dataset["wheel_force_z"].values
    assert r.summary.wheel_lift_off
    if unilateral:
        assert f.min() >= 0.0
        assert r.summary.wheel_lift_off_time_s >= 0.1
        assert r.dataset["trolley_z"].values.max() > 0.01  # thrown up by the hanger
    else:
        assert f.min() < -0.2 * W / 4
        assert r.dataset["trolley_z"].values.max() < 1e-3


def test_cart_drive_two_motors_share_the_move():
    """The cart's two servo motors (one per frame rail) move it by drive.y.distance and
    share the torque equally."""
    s = scenario(
        "simulation.t_end=4.0",
        "simulation.output_dt=0.005",
        'multibody.beams="rigid"',
        'drive.x.mode="free"',
        'drive.y.mode="velocity"',
        "drive.y.distance=0.5",
        "drive.y.start_time=0.2",
    )
    ds = simulate_multibody(s).dataset
    assert float(ds["cart_y"].values[-1]) == pytest.approx(s.initial.y + 0.5, abs=5e-3)
    left, right = (ds["motor_torque"].sel(motor=n).values for n in ("cart_left", "cart_right"))
    assert np.abs(left - right).max() < 1e-9 + 1e-6 * np.abs(left).max()
    assert np.abs(left).max() > 1.0


def test_cart_wheel_loads_follow_the_lever_rule(fe):
    """Parked trolley at x = 2 m of the 8 m span, beams with their own weight: the four cart
    wheels on the frame rails carry the whole weight, split between the beam ends by the
    lever rule (statics of the cart on two wheel lines), and nearly equally left/right (the
    two beams are the same, not mirrored, section: its centroid off the rail line shifts the
    weight slightly)."""
    import exudyn as exu

    path, _ = fe
    fb = load_flexible_beam(path)
    s = scenario('drive.x.mode="free"', "initial.x=2.0")
    sub = MultibodySubsystem(s, [fb, fb])
    sub.init()
    mbs = sub.model.mbs
    f = np.array([-mbs.GetObjectOutput(c, exu.OutputVariableType.Force)[2] for c in sub.model.cart_contacts])
    g = s.environment.gravity
    payload = (s.machine.trolley.mass + s.machine.hopper.mass) * g
    beams = 2.0 * fb.mass * g
    x, r = 2.0, s.machine.beams.span
    assert f.sum() == pytest.approx(payload + beams, rel=1e-6)
    start, end = f[0] + f[1], f[2] + f[3]
    assert start == pytest.approx(beams / 2 + payload * (1 - x / r), rel=1e-3)
    assert end == pytest.approx(beams / 2 + payload * x / r, rel=1e-3)
    assert f[0] == pytest.approx(f[1], rel=1e-2) and f[2] == pytest.approx(f[3], rel=1e-2)
