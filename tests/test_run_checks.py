"""The checks every dynamic run passes: energy balance and bounded response (analytic models).

Each check passes on valid machines (the paper's, a 12 m span, a 10 t funnel hopper, a
shaped move) and fails on a broken input: a damper of the wrong sign in the integrated
equations, a resonant hopper load, a beam without stiffness, a drive too weak for its move.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import spreadsim.lagrange.simulation as simulation
from spreadsim.codegen.numba_backend import compiled_model
from spreadsim.lagrange.energy import energy_grid, lagrange_energy_balance
from spreadsim.lagrange.simulation import numeric_inputs, simulate
from spreadsim.symbolic.models import build_model
from spreadsim.verdicts import (
    Check,
    EnergyBalance,
    bounded_response_checks,
    cumulative_work,
    envelope_amplitudes,
    growth_floors,
    saturation_share,
    upper_bound_check,
)

from .conftest import CONSERVATIVE, scenario_with

VALID = {
    "paper": (),
    "span 12 m": ("machine.beams.span=12",),
    "10 t funnel hopper": ("machine.hopper.mass=10000", "machine.hopper.geometry.shape='funnel'"),
    "8 m move on 12 m": ("machine.beams.span=12", "drive.x.distance=8"),
    "ZV-shaped move": ("drive.x.shaper='zv'",),
}


def _by_quantity(checks: tuple[Check, ...], words: str) -> Check:
    found = [c for c in checks if words in c.quantity]
    assert len(found) == 1, [c.quantity for c in checks]
    return found[0]


def _resonant_table(amplitude: float, t_end: float = 20.0) -> str:
    """A hopper force along X at the pendulum frequency of the paper's hanger, over the whole run."""
    w = math.sqrt(9.80665 / 1.2)
    rows = [
        [round(k * 0.05, 2), round(amplitude * math.sin(w * k * 0.05), 3), 0.0, 0.0]
        for k in range(int(t_end / 0.05) + 1)
    ]
    return f"excitation.hopper_force_table={rows}"


# ------------------------------------------------------------------ generic helpers


def test_cumulative_work_takes_both_sides_of_a_jump():
    t = np.array([0.0, 1.0, 2.0])
    after = np.array([2.0, 5.0, 5.0])  # 2 W on [0, 1), 5 W on [1, 2]
    before = np.array([2.0, 2.0, 5.0])
    assert cumulative_work(t, after, before).tolist() == [0.0, 2.0, 7.0]
    assert cumulative_work(t, after).tolist() == [0.0, 3.5, 8.5]  # one value per sample smears the jump


def test_energy_balance_residual_and_scale():
    t = np.linspace(0.0, 1.0, 11)
    stored = {"kinetic": 3.0 * t + 100.0}
    closed = EnergyBalance(t, stored, supplied={"drive": 4.0 * t}, dissipated={"damper": t})
    assert closed.relative_residual() < 1e-13
    assert closed.scale() == pytest.approx(4.0)
    broken = EnergyBalance(t, stored, supplied={"drive": 4.0 * t}, dissipated={"damper": -t})
    assert broken.relative_residual() == pytest.approx(0.5)
    assert broken.summary()["max_residual_time_s"] == pytest.approx(1.0)


def test_envelopes_need_two_windows_and_bounds_fail_on_nan():
    t = np.linspace(0.0, 10.0, 1001)
    assert envelope_amplitudes(t, np.sin(t), 7.0, 2.0) is None
    a0, a1 = envelope_amplitudes(t, np.exp(0.2 * t) * np.sin(2 * np.pi * t), 2.0, 1.0)
    assert a1 / a0 == pytest.approx(math.exp(0.2 * 7.0), rel=0.05)
    assert upper_bound_check("x", float("nan"), 1.0, "s").verdict == "fail"
    assert upper_bound_check("x", None, 1.0, "s").verdict == "info"
    assert upper_bound_check("x", 0.5, 1.0, "s").verdict == "pass"
    assert saturation_share(t, np.where(t < 5.0, 3.0, 1.0), 3.0, 0.0, 10.0) == pytest.approx(0.5, abs=0.01)


def test_growth_check_on_synthetic_series():
    t = np.linspace(0.0, 20.0, 2001)
    swing = np.sin(2 * np.pi * t)
    growing = np.where(t > 10, 1.0 + 0.2 * (t - 10), 1.0) * swing

    def growth(y):
        return bounded_response_checks("m", t, 10.0, 1.0, growth_floors({"y": y}), 0 * t, None, 8.0, {})[0]

    assert growth(swing).verdict == "pass"
    assert growth(np.exp(-0.1 * t) * swing).verdict == "pass"
    assert growth(growing).verdict == "fail"
    tiny_after = np.where(t < 10, 1.0, 1e-4 * (1 + t)) * swing  # grows, but stays below 5 % of the swing
    assert growth(tiny_after).verdict == "pass"


# ------------------------------------------------------------------ analytic runs


def test_output_samples_unchanged_by_the_energy_grid():
    sc = scenario_with("simulation.t_end=3.0")
    inputs = numeric_inputs("flex7", sc)
    kernel = compiled_model("flex7")
    plain = np.zeros((inputs.t_out.size, inputs.state0.size))
    kernel.integrate(
        inputs.state0, 0.0, inputs.t_out, inputs.params, inputs.drive, inputs.tables, inputs.loads,
        inputs.limits, inputs.breaks, inputs.rtol, inputs.atol, inputs.max_steps, plain, np.zeros(5),
    )  # fmt: skip
    run = simulate("flex7", sc)
    assert np.array_equal(run.dataset["theta_x"].values, plain[:, 3])
    grid, index = energy_grid(inputs.t_out, inputs.breaks)
    assert np.array_equal(grid[index], inputs.t_out) and np.max(np.diff(grid)) <= 1e-3 + 1e-12


@pytest.mark.parametrize("model", ["rigid5", "flex7"])
def test_kinetic_energy_from_the_mass_matrix_is_the_models(model):
    sc = scenario_with("simulation.t_end=4.0")
    run = simulate(model, sc)
    inputs = numeric_inputs(model, sc)
    names = [c.name for c in build_model(model).coordinates]
    s = np.column_stack([run.dataset[n].values for n in names] + [run.dataset[f"{n}_dot"].values for n in names])
    balance = lagrange_energy_balance(model, sc, inputs, run.dataset["t"].values, s)
    kinetic = run.dataset["kinetic_energy"].values
    assert np.max(np.abs(balance.stored["kinetic"] - kinetic)) <= 1e-9 * kinetic.max()


@pytest.mark.parametrize("model", ["rigid5", "flex7"])
@pytest.mark.parametrize("machine", list(VALID))
def test_valid_machines_pass_every_check(model, machine):
    run = simulate(model, scenario_with(*VALID[machine]))
    verdicts = {c.quantity: c.verdict for c in run.summary.checks}
    assert "fail" not in verdicts.values(), verdicts
    energy = _by_quantity(run.summary.checks, "energy balance")
    assert energy.value < 5e-5  # the tolerance 1e-3 leaves a margin of 20 (docs/validation.md)
    assert set(run.summary.energy_balance["dissipated_J"]) >= {"trolley travel", "suspension"}


@pytest.mark.parametrize("model", ["rigid5", "flex7"])
def test_conservative_run_is_checked_as_conservation(model):
    run = simulate(model, scenario_with(*CONSERVATIVE, "initial.theta_x=0.1", "initial.x=4.0", "simulation.t_end=10"))
    record = _by_quantity(run.summary.checks, "energy conservation")
    assert record.verdict == "pass" and record.value < 1e-6


@pytest.mark.parametrize(
    ("parameter", "overrides"),
    [
        ("B_x", ()),  # the trolley's travel resistance, in the paper move
        (
            "B_l",
            ("initial.l_offset=0.005", "simulation.t_end=2.0"),
        ),  # the hanger's, on its axial mode (short: it grows)
    ],
)
@pytest.mark.parametrize("model", ["rigid5", "flex7"])
def test_energy_balance_fails_with_a_damper_of_the_wrong_sign(monkeypatch, model, parameter, overrides):
    """The kernel integrates equations whose damper has the wrong sign (a back door: the
    kernel's parameter vector); the energy terms come from the scenario, so the balance
    shows the damper's work twice."""
    sc = scenario_with(*overrides)
    assert _by_quantity(simulate(model, sc).summary.checks, "energy balance").verdict == "pass"
    real = simulation.numeric_inputs
    index = [p.name for p in build_model(model).parameters].index(parameter)

    def flipped(name, scenario, shapers=None):
        inputs = real(name, scenario, shapers)
        params = inputs.params.copy()
        params[index] = -params[index]
        return dataclasses.replace(inputs, params=params)

    monkeypatch.setattr(simulation, "numeric_inputs", flipped)
    record = _by_quantity(simulate(model, sc).summary.checks, "energy balance")
    assert record.verdict == "fail" and record.value > 1e-2


@pytest.mark.parametrize("model", ["rigid5", "flex7"])
def test_resonant_hopper_load_fails_the_growth_check(model):
    run = simulate(model, scenario_with(_resonant_table(1000.0)))
    growth = _by_quantity(run.summary.checks, "envelope after the move")
    assert growth.verdict == "fail" and growth.value > 1.3
    assert _by_quantity(run.summary.checks, "energy balance").verdict == "pass"  # the physics is right


def test_beam_without_stiffness_fails_the_deflection_check():
    run = simulate("flex7", scenario_with("machine.beams.material.E=1e3"))
    record = _by_quantity(run.summary.checks, "largest beam or trolley deflection")
    assert record.verdict == "fail" and record.value > 1e3  # the trolley falls kilometres


def test_weak_drive_fails_the_saturation_check():
    run = simulate(
        "rigid5", scenario_with("drive.x.force_limit=2000")
    )  # below the 3.6 kN the move's acceleration needs
    record = _by_quantity(run.summary.checks, "at the drive's limit")
    assert record.verdict == "fail" and record.value > 0.5


def test_swing_beyond_45_degrees_fails_the_hanger_check():
    run = simulate("rigid5", scenario_with("initial.theta_x=0.9", "simulation.t_end=4.0"))
    record = _by_quantity(run.summary.checks, "angle of the hanger")
    assert record.verdict == "fail" and record.value >= 0.9
