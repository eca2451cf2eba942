"""Physics of the simulated analytic models against closed-form results."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spreadsim.lagrange.simulation import simulate, simulate_batch
from spreadsim.section import section_properties

from .conftest import CONSERVATIVE, scenario_with


def _frequency_from_zero_crossings(t: np.ndarray, signal: np.ndarray) -> float:
    s = signal - signal.mean()
    idx = np.nonzero((s[:-1] < 0) & (s[1:] >= 0))[0]
    crossings = t[idx] - s[idx] * (t[idx + 1] - t[idx]) / (s[idx + 1] - s[idx])
    return (len(crossings) - 1) / (crossings[-1] - crossings[0])


@pytest.mark.parametrize("model", ["rigid5", "flex7"])
def test_energy_conserved_without_damping_and_drive(model):
    sc = scenario_with(
        *CONSERVATIVE, "initial.theta_x=0.2", "initial.theta_y=-0.1", "initial.x_dot=0.05", "initial.x=4.0",
        "initial.l_offset=0.002", "simulation.t_end=20.0", "simulation.rtol=1e-12", "simulation.atol=1e-13",
    )  # fmt: skip
    res = simulate(model, sc)
    assert res.summary.energy_drift_rel < 1e-8
    assert float(np.ptp(res.dataset["kinetic_energy"].values)) > 1e3  # energy does slosh between T and V


def test_a_run_driven_by_a_hopper_force_is_not_held_to_energy_conservation():
    """Undamped, free drives, but a hopper force history: the force does work
    (W = F_x x_h at the end of a constant push from rest), so E(t) changes by that work and
    no energy balance of an undriven run is asked of it; without the force it is."""
    base = (*CONSERVATIVE, "simulation.t_end=2.0", "simulation.rtol=1e-10", "simulation.atol=1e-12")
    driven = simulate(
        "rigid5", scenario_with(*base, "excitation.hopper_force_table=[[0.0, 500.0, 0.0, 0.0], [2.0, 500.0, 0.0, 0.0]]")
    )
    assert driven.summary.energy_drift_rel is None
    ds = driven.dataset
    energy = ds["kinetic_energy"].values + ds["potential_energy"].values
    work = 500.0 * (ds["hopper_x"].values[-1] - ds["hopper_x"].values[0])
    assert energy[-1] - energy[0] == pytest.approx(work, rel=1e-6)
    assert simulate("rigid5", scenario_with(*base, "initial.theta_x=0.01")).summary.energy_drift_rel < 1e-6


@pytest.mark.parametrize("model", ["rigid5", "flex7"])
def test_sway_frequency_free_trolley(model):
    sc = scenario_with(
        *CONSERVATIVE,
        "initial.theta_x=0.002",
        "initial.x=4.0",
        "simulation.t_end=30.0",
        "simulation.rtol=1e-10",
        "simulation.atol=1e-12",
        "simulation.output_dt=0.002",
    )
    res = simulate(model, sc)
    M, m, l, g = 2000.0, 7000.0, 1.2, 9.80665
    expected = math.sqrt(g * (M + m) / (M * l)) / (2 * math.pi)
    f = _frequency_from_zero_crossings(res.dataset["t"].values, res.dataset["theta_x"].values)
    assert f == pytest.approx(expected, rel=1e-3)


def test_sway_frequency_held_trolley():
    """A trolley far heavier than the load is 'held': omega^2 = g / l."""
    sc = scenario_with(
        *CONSERVATIVE,
        "machine.trolley.mass=1e9",
        "initial.theta_y=0.002",
        "simulation.t_end=30.0",
        "simulation.rtol=1e-10",
        "simulation.atol=1e-12",
        "simulation.output_dt=0.002",
    )
    res = simulate("rigid5", sc)
    expected = math.sqrt(9.80665 / 1.2) / (2 * math.pi)
    for angle in ("theta_y",):
        f = _frequency_from_zero_crossings(res.dataset["t"].values, res.dataset[angle].values)
        assert f == pytest.approx(expected, rel=1e-3)


def test_sway_frequency_cart_direction_with_held_cart_mass():
    """In Y the cart mass adds to the trolley: omega^2 = g (M + M_c + m) / ((M + M_c) l)."""
    sc = scenario_with(
        *CONSERVATIVE,
        "machine.cart.mass=3000.0",
        "initial.theta_y=0.002",
        "simulation.t_end=30.0",
        "simulation.rtol=1e-10",
        "simulation.atol=1e-12",
        "simulation.output_dt=0.002",
    )
    res = simulate("rigid5", sc)
    expected = math.sqrt(9.80665 * (5000.0 + 7000.0) / (5000.0 * 1.2)) / (2 * math.pi)
    f = _frequency_from_zero_crossings(res.dataset["t"].values, res.dataset["theta_y"].values)
    assert f == pytest.approx(expected, rel=1e-3)


@pytest.mark.parametrize("x", [1.0, 2.5, 4.0, 6.5])
@pytest.mark.heavy
def test_flex7_static_deflection_equals_weight_share_over_k(x):
    """Released from undeflected beams, the trolley settles at z = -(M+m) g / (2 k(x))."""
    sc = scenario_with(
        "drive.x.mode='free'", "machine.damping.x=1e9", f"initial.x={x}", "initial.settle=false",
        "machine.beams.damping_ratio=0.3", "machine.damping.l=2e5", "simulation.t_end=4.0",
    )  # fmt: skip
    res = simulate("flex7", sc)
    props = section_properties(sc.machine.beams.section)
    r = sc.machine.beams.span
    k = 3 * sc.machine.beams.material.E * props.I_yy * r / (x**2 * (r - x) ** 2)
    expected = -(2000.0 + 7000.0) * 9.80665 / (2 * k)
    assert res.dataset["z"].values[0] == 0.0
    assert res.dataset["z"].values[-1] == pytest.approx(expected, rel=1e-4)


def test_flex7_bounce_frequency():
    """Small vertical oscillation at sqrt(2 k (x) / (M + m)) with the load rigidly following
    (stiff suspension) -- the beam-bounce limit."""
    sc = scenario_with(
        *CONSERVATIVE,
        "machine.hopper.suspension_stiffness=1e12",
        "initial.x=4.0",
        "initial.settle=false",
        "simulation.t_end=3.0",
        "simulation.rtol=1e-10",
        "simulation.atol=1e-13",
        "simulation.output_dt=0.0005",
    )
    res = simulate("flex7", sc)
    props = section_properties(sc.machine.beams.section)
    k = 3 * 212e9 * props.I_yy * 8.0 / (4.0**2 * 4.0**2)
    expected = math.sqrt(2 * k / 9000.0) / (2 * math.pi)
    f = _frequency_from_zero_crossings(res.dataset["t"].values, res.dataset["z"].values)
    assert f == pytest.approx(expected, rel=2e-3)


def test_flex7_approaches_rigid5_for_stiff_beams():
    base = ("simulation.t_end=12.0", "simulation.rtol=1e-9")
    rigid = simulate("rigid5", scenario_with(*base))
    errors = []
    for factor in (1.0, 100.0):
        flex = simulate("flex7", scenario_with(*base, f"machine.beams.material.E={212e9 * factor}"))
        errors.append(float(np.abs(flex.dataset["theta_x"].values - rigid.dataset["theta_x"].values).max()))
    assert errors[1] < errors[0] / 20
    assert errors[1] < 1e-4 * float(np.abs(rigid.dataset["theta_x"]).max()) * 100


def test_velocity_drive_follows_trapezoid_and_force_balance():
    light = simulate(
        "rigid5",
        scenario_with("simulation.t_end=15.0", "machine.hopper.mass=1.0", "machine.hopper.suspension_stiffness=1e4"),
    ).dataset
    # with a negligible load the servo tracks the trapezoid: 4 m at 0.4 m/s, 0.4 m/s^2
    assert float(light["x"].values[-1]) == pytest.approx(5.0, abs=1e-4)
    assert float(light["x_dot"].max()) == pytest.approx(0.4, rel=1e-3)
    sc = scenario_with("simulation.t_end=20.0", "simulation.output_dt=0.001")
    ds = simulate("rigid5", sc).dataset
    tail = ds["t"].values > 12.0  # the move ends at 11.5 s
    assert float(ds["x"].values[tail].mean()) == pytest.approx(5.0, abs=2e-3)  # sways about the target
    # momentum balance of the whole machine in X: M x_dot + m hopper_x_dot = integral of (f_x - B_x x_dot)
    from scipy.integrate import cumulative_trapezoid

    t = ds["t"].values
    momentum = 2000.0 * ds["x_dot"].values + 7000.0 * np.gradient(ds["hopper_x"].values, t)
    impulse = cumulative_trapezoid(ds["f_x"].values - 500.0 * ds["x_dot"].values, t, initial=0.0)
    assert np.abs(momentum - impulse).max() < 2e-3 * np.abs(momentum).max()  # quadrature error ~ output_dt


def test_travel_beyond_beam_raises_readable_error():
    from spreadsim.errors import SimulationError

    sc = scenario_with("drive.x.mode='free'", "initial.x_dot=1.0", "initial.x=7.0", "simulation.t_end=5.0")
    with pytest.raises(SimulationError, match=r"stopped at t = 0\.[45]\d* s .*travel range"):
        simulate("flex7", sc)


def test_observed_convergence_as_rtol_decreases():
    base = ("simulation.t_end=10.0", "simulation.atol=1e-13")
    ref = simulate("rigid5", scenario_with(*base, "simulation.rtol=1e-12")).dataset
    errors = []
    rtols = [1e-4, 1e-6, 1e-8]
    for rtol in rtols:
        ds = simulate("rigid5", scenario_with(*base, f"simulation.rtol={rtol}")).dataset
        errors.append(float(np.abs(ds["theta_x"].values - ref["theta_x"].values).max()))
    assert all(e2 < e1 for e1, e2 in zip(errors, errors[1:]))
    slope = np.polyfit(np.log10(rtols), np.log10(errors), 1)[0]
    assert 0.7 < slope < 1.3  # a tolerance-proportional integrator


def test_batch_matches_single_runs():
    scenarios = [scenario_with("simulation.t_end=8.0", f"drive.x.a_max={a}") for a in (0.2, 0.3, 0.5)]
    batch = simulate_batch("flex7", scenarios)
    for b, sc in enumerate(scenarios):
        single = simulate("flex7", sc)
        assert float(batch["status"][b]) == 0
        assert float(batch["peak_theta_x"][b]) == pytest.approx(single.summary.peak_theta_x_rad, rel=1e-9)
        assert float(batch["peak_abs_z"][b]) == pytest.approx(single.summary.peak_z_m, rel=1e-9)
