"""Equivalent mechanical slosh model: potential theory limits and exact macro-stepping (no CFD)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spreadsim.scenario import load_scenario
from spreadsim.slosh import analysis
from spreadsim.slosh.equivalent import EquivalentSloshModel, slosh_modes

W, D, H, RHO, G = 1.6, 2.4, 0.6, 2400.0, 9.80665


def test_mode_frequencies_are_potential_theory_and_shallow_tank_sloshes_whole() -> None:
    modes = slosh_modes(W, D, H, RHO, n_modes=3)
    assert [m.order for m in modes] == [1, 3, 5]
    for m in modes:
        assert m.omega(G, H) / (2 * math.pi) == pytest.approx(analysis.potential_frequency(W, H, G, m.order), rel=1e-12)
    total = RHO * W * D * H
    assert sum(m.mass for m in modes) < total
    # shallow water: all the liquid takes part in the sloshing (sum 8 / (n pi)^2 = 1)
    shallow = slosh_modes(W, D, 1e-4, RHO, n_modes=400)
    assert sum(m.mass for m in shallow) / (RHO * W * D * 1e-4) == pytest.approx(1.0, abs=2e-3)
    # deep tank: the first mode carries 8 tanh(pi h/L) / (pi^3 h/L) of the mass (Dodge 2000)
    assert modes[0].mass / total == pytest.approx(8 * math.tanh(math.pi * H / W) / (math.pi**3 * H / W), rel=1e-12)


def test_steady_acceleration_gives_rigid_inertia_and_the_tilted_surface() -> None:
    a = 0.8
    mdl = EquivalentSloshModel(W, D, H, RHO, G, n_modes=400, damping_ratio=0.3, axes="x")
    mdl.init(0.0, (0.0, 0.0, 0.0))
    mdl.step(60.0, (a, 0.0, 0.0))
    out = mdl.outputs()
    m = RHO * W * D * H
    assert out["force"] == pytest.approx([-m * a, 0.0, -m * G], rel=1e-6, abs=1e-6)
    # surface tilt -a/g: eta at the right wall = -a W / (2 g)
    assert out["eta_right_wall"] == pytest.approx(-a * W / (2 * G), rel=1e-3)
    # moment about the floor centre from the centroid of the tilted concrete:
    # z_c = h/2, x_c = -(a/g) W^2/(12 h), force (-m a, -m g)  =>  M_y = z_c F_x - x_c F_z
    x_c = -(a / G) * W**2 / (12 * H)
    assert out["moment"][1] == pytest.approx(H / 2 * (-m * a) - x_c * (-m * G), rel=1e-6)
    # overdamped modes (the matrix-exponential branch) reach the same steady state
    od = EquivalentSloshModel(W, D, H, RHO, G, n_modes=2, damping_ratio=1.5, axes="x")
    od.init(0.0, (0.0, 0.0, 0.0))
    od.step(200.0, (a, 0.0, 0.0))
    assert od.outputs()["force"][0] == pytest.approx(-m * a, rel=1e-9)
    assert od.outputs()["moment"][1] == pytest.approx(out["moment"][1], rel=1e-9)
    # a vertical acceleration only changes the weight
    mdl.step(61.0, (0.0, 0.0, 2.0))
    assert mdl.outputs()["force"][2] == pytest.approx(-m * (G + 2.0), rel=1e-12)


def test_impulsive_start_oscillates_at_the_first_mode_with_the_linear_amplitude() -> None:
    """Paper's relative start u0: x_1 = (u0 / w1) sin(w1 t) without damping."""
    u0 = -0.4
    mdl = EquivalentSloshModel(W, D, H, RHO, G, n_modes=1, damping_ratio=0.0, axes="x")
    mdl.init(0.0, (0.0, 0.0, 0.0), initial_velocity=(u0, 0.0))
    w1 = mdl.modes[0].omega(G, H)
    t = np.linspace(0.02, 4.0, 200)
    eta = []
    for tn in t:
        mdl.step(float(tn), (0.0, 0.0, 0.0))
        eta.append(mdl.outputs()["eta_left_wall"])
    expected = -mdl.modes[0].wall_gain * u0 / w1 * np.sin(w1 * t)
    np.testing.assert_allclose(eta, expected, atol=1e-9)
    assert max(eta) > 0.05  # the left wall rises first for u0 < 0, as in the paper


def test_macro_step_size_does_not_change_the_result_and_step_means_give_the_impulse() -> None:
    table = [(0.0, 0.5), (1.0, -0.5), (2.0, 0.0), (4.0, 0.0)]

    def accel(t: float) -> float:
        return next(a for t0, a in reversed(table) if t >= t0 - 1e-12)

    runs = {}
    for dt in (0.5, 0.05):
        mdl = EquivalentSloshModel(W, D, H, RHO, G, n_modes=3, damping_ratio=0.05)
        mdl.init(0.0, (0.5, 0.3, 0.0))
        imp = np.zeros(3)
        for k in range(1, int(round(4.0 / dt)) + 1):
            t_prev = (k - 1) * dt
            mdl.step(k * dt, (accel(t_prev), 0.3 * accel(t_prev), 0.0))
            imp += mdl.outputs()["force_mean"] * dt
        runs[dt] = (mdl.outputs(), imp)
    (o1, i1), (o2, i2) = runs[0.5], runs[0.05]
    np.testing.assert_allclose(o1["force"], o2["force"], rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(o1["moment"], o2["moment"], rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(i1, i2, rtol=1e-9, atol=1e-6)
    # the x-impulse equals -(m Delta v_hopper + relative momentum of the slosh masses) = -sum m_n v_n
    mdl = EquivalentSloshModel(W, D, H, RHO, G, n_modes=3, damping_ratio=0.05)
    mdl.init(0.0, (0.0, 0.0, 0.0))
    for k in range(1, 81):
        mdl.step(k * 0.05, (accel((k - 1) * 0.05), 0.0, 0.0))
    rel_momentum = sum(m.mass * v for m, v in zip(mdl.modes, mdl.state[1]) if m.axis == "x")
    assert i2[0] == pytest.approx(-rel_momentum, abs=1e-6 * RHO * W * D * H)


def test_rollback_repeats_a_macro_step_exactly_and_inputs_are_checked() -> None:
    mdl = EquivalentSloshModel(W, D, H, RHO, G)
    mdl.init(0.0, (0.0, 0.0, 0.0))
    mdl.step(0.3, (1.0, 0.0, 0.0))
    first = mdl.outputs()
    mdl.step(0.6, (0.2, 0.5, 0.0))
    mdl.rollback()
    assert mdl.t == 0.3 and mdl.outputs()["force"] == pytest.approx(first["force"])
    mdl.step(0.6, (0.2, 0.5, 0.0))
    again = mdl.outputs()
    mdl.rollback()
    mdl.step(0.6, (0.2, 0.5, 0.0))
    np.testing.assert_array_equal(mdl.outputs()["force"], again["force"])
    mdl.rollback()
    with pytest.raises(RuntimeError):  # only the last step can be undone
        mdl.rollback()
    with pytest.raises(ValueError):
        mdl.step(0.1, (0.0, 0.0, 0.0))
    with pytest.raises(ValueError):
        mdl.step(1.0, (0.0, 0.0))


def test_from_scenario_uses_the_hopper_and_the_fitted_damping() -> None:
    s = load_scenario(None)
    mdl = EquivalentSloshModel.from_scenario(s)
    assert mdl.width == s.machine.hopper.geometry.width and mdl.depth == s.machine.hopper.geometry.depth
    assert len(mdl.modes) == 2 * s.slosh.rom_modes
    assert all(m.damping_ratio == s.slosh.rom_damping_ratio for m in mdl.modes)
    # moment about another reference point: M_ref = M_O - r x F
    ref = EquivalentSloshModel(1.6, 2.4, 0.6, RHO, G, reference_point=(0.8, 1.2, 1.5))
    base = EquivalentSloshModel(1.6, 2.4, 0.6, RHO, G)
    for mdl2 in (ref, base):
        mdl2.init(0.0, (0.0, 0.0, 0.0))
        mdl2.step(0.5, (1.0, -0.5, 0.0))
    f = base.outputs()["force"]
    np.testing.assert_allclose(ref.outputs()["moment"], base.outputs()["moment"] - np.cross([0, 0, 1.5], f))


def test_example_equivalent_model_of_the_paper_move() -> None:
    """examples/slosh_equivalent_model.py: the peak wall elevation of the ideal move against the
    single-mode estimate of a 1 s acceleration ramp, (a/w1^2) 2 sin(w1 T/2) times the wall gain."""
    import re
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "examples" / "slosh_equivalent_model.py"
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    ideal = float(re.search(r"ideal trapezoid: peak wall elevation ([0-9.]+) mm", out.stdout).group(1))
    servo = float(re.search(r"rigid5 run: peak wall elevation ([0-9.]+) mm", out.stdout).group(1))
    m1 = slosh_modes(W, D, H, RHO, 1)[0]
    w1 = m1.omega(G, H)
    estimate = 1000 * m1.wall_gain * 0.4 / w1**2 * 2 * abs(math.sin(w1 * 1.0 / 2))
    assert 0.95 * estimate < ideal < 1.2 * estimate
    assert servo == pytest.approx(ideal, rel=0.2)


def _closed_form(t: np.ndarray, y0: float, v0: float, omega: float, zeta: float) -> tuple[np.ndarray, np.ndarray]:
    """Free response of y'' + 2 zeta omega y' + omega^2 y = 0 at and above critical damping, textbook form:
    critical y = (y0 + (v0 + omega y0) t) e^(-omega t); overdamped y = C1 e^(-r1 t) + C2 e^(-r2 t),
    r_1,2 = omega (zeta -+ sqrt(zeta^2 - 1)), C1 + C2 = y0, -r1 C1 - r2 C2 = v0."""
    if zeta == 1.0:
        e = np.exp(-omega * t)
        y = (y0 + (v0 + omega * y0) * t) * e
        v = (v0 - omega * (v0 + omega * y0) * t) * e
        return y, v
    q = math.sqrt(zeta * zeta - 1.0)
    r1, r2 = omega * (zeta - q), omega * (zeta + q)
    c1, c2 = (v0 + r2 * y0) / (r2 - r1), -(v0 + r1 * y0) / (r2 - r1)
    return c1 * np.exp(-r1 * t) + c2 * np.exp(-r2 * t), -r1 * c1 * np.exp(-r1 * t) - r2 * c2 * np.exp(-r2 * t)


@pytest.mark.parametrize("zeta", [1.0, 1.0 + 1e-9, 1.5, 30.0])
def test_critically_damped_and_overdamped_modes_follow_the_closed_form_response(zeta: float) -> None:
    """Very viscous concrete: the slosh mass creeps back without oscillating. The exact step must
    give the textbook response at zeta = 1 and above, for any macro-step, under a held
    acceleration (about the static deflection -a / omega^2)."""
    a, u0 = 0.6, -0.4
    for dt in (0.01, 0.37):
        mdl = EquivalentSloshModel(W, D, H, RHO, G, n_modes=1, damping_ratio=zeta, axes="x")
        mdl.init(0.0, (a, 0.0, 0.0), initial_velocity=(u0, 0.0))
        w = mdl.modes[0].omega(G, H)
        t = dt * np.arange(1, int(6.0 / dt) + 1)
        x, v = [], []
        for tn in t:
            mdl.step(float(tn), (a, 0.0, 0.0))
            x.append(mdl.state[0][0])
            v.append(mdl.state[1][0])
        xp = -a / w**2
        y_ref, v_ref = _closed_form(t, -xp, u0, w, zeta)
        np.testing.assert_allclose(np.asarray(x) - xp, y_ref, rtol=1e-7, atol=1e-10)
        np.testing.assert_allclose(v, v_ref, rtol=1e-7, atol=1e-10)
        # at and above critical damping the mass never overshoots the static deflection
        # once it moves towards it (one extremum at most: no oscillation)
        d = np.asarray(x) - xp
        assert np.count_nonzero(np.diff(np.sign(d[np.abs(d) > 1e-12]))) <= 1


def test_a_strongly_overdamped_mode_neither_overflows_nor_loses_its_slow_creep() -> None:
    """zeta = 1e4 over a 50 s step: e^(zeta omega dt) is far beyond floating point, the slow
    rate r1 = omega / (zeta + sqrt(zeta^2 - 1)) ~ omega / (2 zeta) must survive."""
    zeta = 1.0e4
    mdl = EquivalentSloshModel(W, D, H, RHO, G, n_modes=1, damping_ratio=zeta, axes="x")
    mdl.init(0.0, (0.0, 0.0, 0.0))
    mdl._x[0] = 0.01  # a displaced slosh mass, released
    mdl.step(50.0, (0.0, 0.0, 0.0))
    w = mdl.modes[0].omega(G, H)
    y_ref, _ = _closed_form(np.array([50.0]), 0.01, 0.0, w, zeta)
    assert np.all(np.isfinite(mdl.state[0])) and np.all(np.isfinite(mdl.outputs()["force"]))
    assert mdl.state[0][0] == pytest.approx(float(y_ref[0]), rel=1e-9)
    assert mdl.state[0][0] == pytest.approx(0.01 * math.exp(-w / (2 * zeta) * 50.0), rel=1e-6)
