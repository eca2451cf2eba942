"""Linearization of the analytic models against closed-form results."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.optimize
import sympy as sp

from spreadsim.lagrange.linearize import linearize
from spreadsim.lagrange.simulation import simulate
from spreadsim.linear.frf import frequency_response
from spreadsim.linear.modal_energy import modal_energy
from spreadsim.linear.modes import damped_modes, normal_modes
from spreadsim.section import section_properties
from spreadsim.symbolic.models import equations, parameter_values

from .conftest import CONSERVATIVE, scenario_with

G, M_T, M_H, L = 9.80665, 2000.0, 7000.0, 1.2


def _mode(modes, label):
    idx = [i for i, lab in enumerate(modes.labels) if lab == label]
    assert len(idx) == 1, f"expected one {label!r} mode in {modes.labels}"
    return idx[0]


@pytest.mark.parametrize("model", ["rigid5", "flex7"])
def test_free_trolley_pendulum_frequency(model):
    sc = scenario_with(*CONSERVATIVE)
    modes = damped_modes(linearize(model, sc, drive_condition="free"))
    f = modes.frequencies_hz[_mode(modes, "sway X")]
    expected = math.sqrt(G * (M_T + M_H) / (M_T * L)) / (2 * math.pi)
    # flex7 adds a weak restoring stiffness on x, ½ k''(x) w², from the beams' energy
    # (the trolley is pushed towards mid-span): 0.015 % higher at the paper's values
    assert f == pytest.approx(expected, rel=1e-9 if model == "rigid5" else 1e-3)


def test_held_trolley_pendulum_frequency_both_directions():
    modes = damped_modes(linearize("rigid5", scenario_with(*CONSERVATIVE), drive_condition="locked"))
    expected = math.sqrt(G / L) / (2 * math.pi)
    for label in ("sway X", "sway Y"):
        assert modes.frequencies_hz[_mode(modes, label)] == pytest.approx(expected, rel=1e-9)


def test_cart_direction_pendulum_with_cart_mass():
    sc = scenario_with(*CONSERVATIVE, "machine.cart.mass=3000.0")
    modes = damped_modes(linearize("rigid5", sc, drive_condition="free"))
    expected = math.sqrt(G * (5000.0 + M_H) / (5000.0 * L)) / (2 * math.pi)
    assert modes.frequencies_hz[_mode(modes, "sway Y")] == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("x", [2.0, 4.0, 5.5])
def test_flex7_beam_bounce_limit(x):
    """A stiff suspension and a tiny roll arm: M + m bounce on the two beams, sqrt(2k(x)/(M+m))."""
    sc = scenario_with(
        *CONSERVATIVE, "machine.hopper.suspension_stiffness=1e13", "machine.trolley.suspension_offset=0.0"
    )
    modes = damped_modes(linearize("flex7", sc, drive_condition="locked", trolley_position=x))
    ei = sc.machine.beams.material.E * section_properties(sc.machine.beams.section).I_yy
    r = sc.machine.beams.span
    k = 3 * ei * r / (x**2 * (r - x) ** 2)
    expected = math.sqrt(2 * k / (M_T + M_H)) / (2 * math.pi)
    assert modes.frequencies_hz[_mode(modes, "beam bounce")] == pytest.approx(expected, rel=1e-5)


def test_hopper_bounce_on_suspension():
    sc = scenario_with(*CONSERVATIVE)
    modes = damped_modes(linearize("rigid5", sc, drive_condition="locked"))
    assert modes.frequencies_hz[_mode(modes, "hopper bounce")] == pytest.approx(
        math.sqrt(5.0e6 / M_H) / (2 * math.pi), rel=1e-9
    )


def test_energy_hessians_equal_jacobians_of_the_derived_equations():
    """Two routes to K, C, M: Hessians of V, D, T vs -df/dq, -df/dq_dot of M q_ddot = f."""
    sc = scenario_with("drive.x.mode='free'", "drive.y.mode='free'")
    system = linearize("rigid5", sc, drive_condition="free")
    eom = equations("rigid5")
    model = eom.model
    point = {s: float(system.operating_point[f"{s.name}_eq"]) for s in model.coordinates}
    point.update({u: 0.0 for u in model.speeds})
    point.update({sp.Symbol(k): v for k, v in parameter_values("rigid5", sc).items()})
    point.update({i: 0.0 for i in model.inputs})
    f = eom.forcing
    K = -np.array(f.jacobian(sp.Matrix(model.coordinates)).subs(point).evalf(), dtype=float)
    C = -np.array(f.jacobian(sp.Matrix(model.speeds)).subs(point).evalf(), dtype=float)
    M = np.array(eom.mass_matrix.subs(point).evalf(), dtype=float)
    B = np.array(f.jacobian(sp.Matrix(model.inputs)).subs(point).evalf(), dtype=float)
    np.testing.assert_allclose(system.K, K, rtol=1e-10, atol=1e-6)
    np.testing.assert_allclose(system.C, C, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(system.M, M, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(system.B, B, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("model", ["rigid5", "flex7"])
def test_effective_masses_sum_to_moving_mass(model):
    sc = scenario_with("machine.cart.mass=1500.0")
    modes = normal_modes(linearize(model, sc, drive_condition="servo"))
    assert modes.effective_mass["X"].sum() == pytest.approx(M_T + M_H, rel=1e-9)
    assert modes.effective_mass["Y"].sum() == pytest.approx(M_T + M_H + 1500.0, rel=1e-9)
    assert modes.effective_mass["Z"].sum() == pytest.approx(M_H if model == "rigid5" else M_T + M_H, rel=1e-9)


@pytest.mark.parametrize("model", ["rigid5", "flex7"])
def test_energy_parts_sum_to_matrices(model):
    system = linearize(model, scenario_with(), drive_condition="servo")
    for parts, whole in (
        (system.mass_parts, system.M),
        (system.stiffness_parts, system.K),
        (system.damping_parts, system.C),
    ):
        np.testing.assert_allclose(sum(parts.values()), whole, rtol=1e-12, atol=1e-9 * np.abs(whole).max())


def test_energy_shares_of_the_pendulum_modes():
    """Held trolley: the hopper holds all kinetic energy. Free trolley: momentum balance
    M v_t = -m v_h gives the trolley the share m / (M + m)."""
    held = linearize("rigid5", scenario_with(*CONSERVATIVE), drive_condition="locked")
    modes = damped_modes(held)
    names, table = modal_energy(held, modes)["kinetic"]
    k = _mode(modes, "sway X")
    assert table[k, names.index("hopper")] / table[k].sum() == pytest.approx(1.0, rel=1e-12)
    free = linearize("rigid5", scenario_with(*CONSERVATIVE), drive_condition="free")
    modes = damped_modes(free)
    names, table = modal_energy(free, modes)["kinetic"]
    k = _mode(modes, "sway X")
    assert table[k, names.index("trolley")] / table[k].sum() == pytest.approx(M_H / (M_T + M_H), rel=1e-9)


def test_free_decay_matches_linearized_frequency_and_damping():
    """A small release of the sway with damped free trolley travel: the simulated
    decay follows the complex sway mode's frequency and damping ratio."""
    sc = scenario_with("drive.x.mode='free'", "drive.y.mode='free'", "machine.damping.x=3000.0", "initial.x=4.0",
                       "initial.theta_x=0.005", "simulation.t_end=30.0", "simulation.output_dt=0.005",
                       "simulation.rtol=1e-10", "simulation.atol=1e-12")  # fmt: skip
    modes = damped_modes(linearize("rigid5", sc, drive_condition="free", trolley_position=4.0))
    k = _mode(modes, "sway X")
    lam = modes.eigenvalues[k]
    ds = simulate("rigid5", sc).dataset
    t, theta = ds["t"].values, ds["theta_x"].values

    # the release also excites the overdamped travel mode: fit both, starting 10 % off
    def response(t, a, sigma, omega, phase, b, rate):
        return a * np.exp(-sigma * t) * np.cos(omega * t + phase) + b * np.exp(-rate * t)

    guess = (0.005, -1.1 * lam.real, 0.9 * lam.imag, 0.0, 0.0, 0.3)
    fit, _ = scipy.optimize.curve_fit(response, t, theta, p0=guess, maxfev=20000)
    assert fit[2] == pytest.approx(lam.imag, rel=1e-3)
    assert fit[1] == pytest.approx(-lam.real, rel=1e-2)
    assert np.max(np.abs(response(t, *fit) - theta)) < 0.01 * 0.005
    assert modes.damping_ratios[k] > 0.05  # the check has a damping to measure


# --------------------------------------------------------------------------- rail / ground excitation (flex7)
def _beam(sc, x):
    """k(x) = 3EIr/(x²(r−x)²), its derivative k·(2/(r−x) − 2/x) and c(x) = 2ζ sqrt(k(M+m)/2), by hand."""
    ei = sc.machine.beams.material.E * section_properties(sc.machine.beams.section).I_yy
    r = sc.machine.beams.span
    k = 3 * ei * r / (x**2 * (r - x) ** 2)
    dk = k * (2 / (r - x) - 2 / x)
    c = 2 * sc.machine.beams.damping_ratio * math.sqrt(k * (M_T + M_H) / 2)
    return k, dk, c


def test_flex7_rail_input_matrices_by_hand():
    """B_r = k ∂w/∂q + k′(x) w₀ e_x, Bv_r = c ∂w/∂q with w = z ∓ (b/2) sin θM, away from
    mid-span (where k′ ≠ 0); the deflection outputs are w − r; rigid5 has no rail inputs."""
    sc = scenario_with()
    x = 2.5
    system = linearize("flex7", sc, drive_condition="servo", trolley_position=x)
    k, dk, c = _beam(sc, x)
    half = sc.machine.beams.gauge / 2
    w0 = system.operating_point["z_eq"]
    assert system.operating_point["theta_M_eq"] == pytest.approx(0.0, abs=1e-12)
    iz, it, ix = (system.coordinates.index(n) for n in ("z", "theta_M", "x"))
    for name, sign in (("r_left", -1.0), ("r_right", 1.0)):
        j = system.input_index(name)
        expected_b = np.zeros(system.n)
        expected_b[[iz, it, ix]] = k, sign * k * half, dk * w0
        expected_bv = np.zeros(system.n)
        expected_bv[[iz, it]] = c, sign * c * half
        np.testing.assert_allclose(system.B[:, j], expected_b, rtol=1e-9, atol=1e-9 * k)
        np.testing.assert_allclose(system.Bv[:, j], expected_bv, rtol=1e-9, atol=1e-9 * c)
        assert system.units[name] == "m"
        d = system.output_index(f"deflection_{name[2:]}")
        assert system.Du[d, j] == -1.0 and system.Du[system.output_index("deflection_at_trolley"), j] == -0.5
    assert abs(dk * w0) > 1e3  # the k′ w₀ term matters here
    forces = [system.input_index(n) for n in ("f_x", "f_y", "F_hx", "F_hy", "F_hz")]
    assert not system.Bv[:, forces].any() and not system.Du[:, forces].any()
    assert system.rate_inputs == (system.input_index("r_left"), system.input_index("r_right"))
    rigid = linearize("rigid5", sc, drive_condition="servo")
    assert "r_left" not in rigid.inputs and not rigid.Bv.any()


def test_flex7_excitation_energies_reduce_to_the_model_at_zero_rail():
    from spreadsim.symbolic.models import build_model

    model = build_model("flex7")
    ex = model.excitation
    zero = {s: 0 for s in (*ex.inputs, *ex.rates)}
    assert sp.simplify(ex.V.subs(zero) - model.V) == 0
    assert sp.simplify(ex.D.subs(zero) - model.D) == 0
    for name, expr in ex.outputs.items():
        assert sp.simplify(expr.subs(zero) - model.extra_outputs[name]) == 0
    assert build_model("rigid5").excitation is None


@pytest.mark.parametrize("x", [2.5, 4.0])
def test_flex7_constant_rail_displacement_lifts_the_machine(x):
    """r_left = r_right = δ, static: the whole machine rises by δ (trolley_z, hopper_z → 1),
    the beams do not deflect more (w − r → 0) and nothing moves sideways — which needs the
    k′(x) w₀ term of B in the x row off mid-span."""
    system = linearize("flex7", scenario_with(), drive_condition="servo", trolley_position=x)
    H0 = frequency_response(system, np.array([1e-6]))[0]
    both = H0[:, system.input_index("r_left")] + H0[:, system.input_index("r_right")]
    for name, value in (("trolley_z", 1.0), ("hopper_z", 1.0), ("deflection_left", 0.0), ("deflection_right", 0.0),
                        ("deflection_at_trolley", 0.0), ("hopper_x", 0.0), ("theta_x", 0.0)):  # fmt: skip
        assert both[system.output_index(name)] == pytest.approx(value, abs=1e-9), name
    # one rail alone lifts the trolley by δ/2 and rolls it by δ/b
    left = H0[:, system.input_index("r_left")]
    assert left[system.output_index("trolley_z")] == pytest.approx(0.5, abs=1e-9)


def test_flex7_beam_bounce_transmissibility_limit():
    """Stiff suspension, no roll arm, drives locked: M + m on the two beams' springs 2k and
    dampers 2c driven by a common rail/ground motion r is the base-excited oscillator with
    ω_n = sqrt(2k/(M+m)) and ζ = ζ_b: |Z/R| = sqrt((1 + (2ζρ)²) / ((1 − ρ²)² + (2ζρ)²))."""
    x = 3.0
    # k_s = 1e16 N/m: the hanger's own mode (190 kHz) changes H by (f / 190 kHz)² < 1e-6 up to 200 Hz
    sc = scenario_with(
        "machine.hopper.suspension_stiffness=1e16",
        "machine.trolley.suspension_offset=0.0",
        "machine.beams.damping_ratio=0.05",
    )
    system = linearize("flex7", sc, drive_condition="locked", trolley_position=x)
    k, _, _ = _beam(sc, x)
    wn = math.sqrt(2 * k / (M_T + M_H))
    zeta = sc.machine.beams.damping_ratio
    assert zeta == 0.05
    f = np.geomspace(0.5, 200.0, 120)
    rho = 2 * np.pi * f / wn
    H = frequency_response(system, f)
    common = H[:, :, system.input_index("r_left")] + H[:, :, system.input_index("r_right")]
    expected = (1 + 2j * zeta * rho) / (1 - rho**2 + 2j * zeta * rho)
    np.testing.assert_allclose(np.abs(common[:, system.output_index("trolley_z")]),
                               np.sqrt((1 + (2 * zeta * rho) ** 2) / ((1 - rho**2) ** 2 + (2 * zeta * rho) ** 2)), rtol=1e-5)  # fmt: skip
    np.testing.assert_allclose(common[:, system.output_index("trolley_z")], expected, rtol=1e-5)
    np.testing.assert_allclose(
        common[:, system.output_index("trolley_az")], -((2 * np.pi * f) ** 2) * expected, rtol=1e-5
    )
    np.testing.assert_allclose(
        common[:, system.output_index("deflection_at_trolley")], expected - 1.0, rtol=1e-5, atol=1e-9
    )
