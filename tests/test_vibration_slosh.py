"""Slosh modes in the linear models: the equivalent spring-mass slosh modes coupled to
the hopper in its own, tilting frame (the hopper hangs from one point and tilts with its
hanger, paper Fig. 3), checked against hand-derived closed forms.

Hand model, one mode n along one axis (tank length W along the axis, B across, fill h,
density rho): k = pi/W, m_n = 8 rho B tanh(kh)/(W k^3), w_n^2 = g k tanh(kh) (Graham &
Rodriguez), the mass at H = h - (2/k) tanh(kh/2) above the floor, c = H - h/2 above the
concrete's centroid. Coordinates (theta, eta) of the held pendulum (length L, mass m):

    T = 1/2 (m L^2 + I) theta'^2 + m_n (L - c) theta' eta' + 1/2 m_n eta'^2,
    V = 1/2 m g L theta^2 + m_n g theta eta + 1/2 m_n w_n^2 eta^2,

with I the concrete's own rotational inertia in potential flow, rho B (I_p - J_t) of the
W x h section (polar moment less the torsion constant; Lamb, Hydrodynamics §72), so
M = [[m L^2 + I, m_n (L - c)], [m_n (L - c), m_n]], K = [[m g L, m_n g], [m_n g, m_n w_n^2]]
and det(K - w^2 M) = 0 is a quadratic in w^2. A free trolley (mass M_t along the axis)
adds the coordinate x with momentum balance (M_t + m) x'' + m L theta'' + m_n eta'' = 0,
which removes x and leaves the same quadratic with M reduced by b b^T/(M_t + m),
b = (m L, m_n).
"""

from __future__ import annotations

import json
import math
import subprocess

import numpy as np
import pytest
import scipy.optimize

from spreadsim.lagrange.linearize import linearize
from spreadsim.linear.modes import damped_modes, normal_modes
from spreadsim.slosh.equivalent import slosh_modes
from spreadsim.vibration.slosh import SLOSH_PART, with_slosh

from .conftest import calibration_source, scenario_with


def _hand_mode(length: float, breadth: float, h: float, rho: float, g: float) -> tuple[float, float, float]:
    """``(m_n, w_n^2, c)`` of the first mode along a tank of ``length``: potential theory
    and the height of its mass above the concrete's centroid."""
    k = math.pi / length
    m_n = 8.0 * rho * breadth * math.tanh(k * h) / (length * k**3)
    w2 = g * k * math.tanh(k * h)
    c = (h - 2.0 / k * math.tanh(0.5 * k * h)) - 0.5 * h
    return m_n, w2, c


def _lid_inertia(length: float, breadth: float, h: float, rho: float) -> float:
    """rho B (I_p - J_t) of the length x h section: the rotational inertia of the liquid
    in a turning closed box (Lamb §72), J_t the rectangle's torsion constant (Timoshenko &
    Goodier, Theory of Elasticity, §109)."""
    a, b = max(length, h), min(length, h)
    series = sum(math.tanh(n * math.pi * a / (2 * b)) / n**5 for n in (1, 3, 5, 7, 9, 11))
    torsion = a * b**3 / 3 * (1 - 192 / math.pi**5 * (b / a) * series)
    return rho * breadth * (a * b * (a * a + b * b) / 12 - torsion)


def test_the_liquids_rotational_inertia_in_a_square_box_is_lambs():
    """Lamb (Hydrodynamics §72): the liquid filling a turning square box has 0.1565 of the
    frozen liquid's rotational inertia; a flat box much more (its liquid must turn with it),
    a very flat one all of it."""
    from spreadsim.slosh.equivalent import EquivalentSloshModel

    square = EquivalentSloshModel(1.0, 1.0, 1.0, 1000.0)
    assert square.pitch_inertia()[1] == pytest.approx(0.1565 * 1000.0 / 6.0, rel=2e-3)
    flat = EquivalentSloshModel(50.0, 1.0, 1.0, 1000.0)
    frozen = 1000.0 * 50.0 * (50.0**2 + 1.0) / 12.0
    assert flat.pitch_inertia()[1] == pytest.approx(frozen, rel=0.02)
    sc = scenario_with()
    geo = sc.machine.hopper.geometry
    paper = EquivalentSloshModel.from_scenario(sc).pitch_inertia()
    assert paper[1] == pytest.approx(_lid_inertia(geo.width, geo.depth, geo.fill_height, sc.concrete.density), rel=1e-5)
    assert paper[0] == pytest.approx(_lid_inertia(geo.depth, geo.width, geo.fill_height, sc.concrete.density), rel=1e-5)


def _quadratic_frequencies(M: np.ndarray, K: np.ndarray) -> list[float]:
    """The two roots of det(K - w^2 M) = 0 for 2x2 M, K, as frequencies [Hz]:
    a w^4 + b w^2 + c = 0 with a = det M, b = -(K11 M22 + K22 M11 - 2 K12 M12), c = det K."""
    a = M[0, 0] * M[1, 1] - M[0, 1] ** 2
    b = -(K[0, 0] * M[1, 1] + K[1, 1] * M[0, 0] - 2.0 * K[0, 1] * M[0, 1])
    c = K[0, 0] * K[1, 1] - K[0, 1] ** 2
    root = math.sqrt(b * b - 4.0 * a * c)
    return [math.sqrt(w2) / (2.0 * math.pi) for w2 in ((-b - root) / (2.0 * a), (-b + root) / (2.0 * a))]


def _hand_frequencies(sc, axis: str, trolley_mass: float | None) -> list[float]:
    """The two coupled frequencies [Hz] of the pendulum with its first slosh mode along
    ``axis``: held (``trolley_mass`` None) or on a free trolley of that mass along the axis."""
    geo = sc.machine.hopper.geometry
    g, L, m = sc.environment.gravity, sc.machine.hopper.length, sc.machine.hopper.mass
    length, breadth = (geo.width, geo.depth) if axis == "x" else (geo.depth, geo.width)
    m_n, w2, c = _hand_mode(length, breadth, geo.fill_height, sc.concrete.density, g)
    inertia = _lid_inertia(length, breadth, geo.fill_height, sc.concrete.density)
    M = np.array([[m * L**2 + inertia, m_n * (L - c)], [m_n * (L - c), m_n]])
    K = np.array([[m * g * L, m_n * g], [m_n * g, m_n * w2]])
    if trolley_mass is not None:
        b = np.array([m * L, m_n])
        M = M - np.outer(b, b) / (trolley_mass + m)
    return _quadratic_frequencies(M, K)


def _assert_has(frequencies: np.ndarray, expected: list[float], rel: float) -> None:
    for target in expected:
        assert frequencies[np.argmin(np.abs(frequencies - target))] == pytest.approx(target, rel=rel)


@pytest.mark.parametrize("model", ["rigid5", "flex7"])
def test_held_pendulum_with_a_slosh_mode_matches_the_hand_derived_tilting_hopper(model):
    """Trolley and cart locked: each axis is the 2x2 tilting-hopper system of the module
    docstring: 0.4362 / 0.8790 Hz along X on the paper's machine."""
    sc = scenario_with()
    system = with_slosh(linearize(model, sc, drive_condition="locked"), sc, 1)
    f = normal_modes(system).frequencies_hz
    _assert_has(f, _hand_frequencies(sc, "x", None), 1e-6)
    if model == "rigid5":  # flex7's Y pendulum also rolls the trolley (its suspension point is h below it)
        _assert_has(f, _hand_frequencies(sc, "y", None), 1e-6)
    assert system.coordinates[-2:] == ("slosh_x1", "slosh_y1")
    assert damped_modes(system).labels.count("slosh") >= 1


def test_free_trolley_pendulum_with_a_slosh_mode_matches_the_hand_derived_tilting_hopper():
    """rigid5 with free drives: X on the trolley (mass M), Y on the cart carrying the
    trolley (M + M_c); x, y eliminated by momentum balance (their rigid-body modes at 0 Hz)."""
    sc = scenario_with()
    system = with_slosh(linearize("rigid5", sc, drive_condition="free"), sc, 1)
    f = normal_modes(system).frequencies_hz
    M_t, M_c = sc.machine.trolley.mass, sc.machine.cart.mass
    _assert_has(f, _hand_frequencies(sc, "x", M_t), 1e-6)
    _assert_has(f, _hand_frequencies(sc, "y", M_t + M_c), 1e-6)
    assert np.sum(f == 0.0) == 2


def _tall_hopper_with_the_mass_at_the_centroid() -> tuple[object, float]:
    """A tall hopper filled to the depth at which the first X mode's mass sits at the
    concrete's centroid (c = 0: h/2 = (2/k) tanh(kh/2), i.e. kh/2 = s with s = 2 tanh s),
    and that depth [m]."""
    s = scipy.optimize.brentq(lambda s: s - 2.0 * math.tanh(s), 1.0, 3.0)
    width = 1.6
    h = 2.0 * s / (math.pi / width)
    sc = scenario_with(
        "machine.hopper.geometry.height=2.5",
        f"machine.hopper.geometry.fill_height={h!r}",
        "machine.hopper.mass=30000.0",
    )
    return sc, h


def test_a_pure_pendulum_swing_does_not_drive_a_slosh_mass_at_the_centroid():
    """Held pendulum, dynamic stiffness Z = K - w^2 M at the pendulum's own w^2 = g/L: the
    coupling entry is m_n g - (g/L) m_n (L - c) = m_n g c / L, which vanishes for a mode
    whose mass is at the centroid (c = 0): the concrete of a point pendulum feels gravity
    along the hanger only. A level hopper (K12 = 0, M12 = m_n L) would give -m_n g."""
    sc = scenario_with()
    system = with_slosh(linearize("rigid5", sc, drive_condition="locked"), sc, 1)
    g, L = sc.environment.gravity, sc.machine.hopper.length
    geo = sc.machine.hopper.geometry
    m_n, _, c = _hand_mode(geo.width, geo.depth, geo.fill_height, sc.concrete.density, g)
    Z = system.K - (g / L) * system.M
    i, j = system.coordinates.index("theta_x"), system.coordinates.index("slosh_x1")
    assert Z[i, j] == pytest.approx(m_n * g * c / L, rel=1e-9)

    tall, h = _tall_hopper_with_the_mass_at_the_centroid()
    system = with_slosh(linearize("rigid5", tall, drive_condition="locked"), tall, 1)
    m_n, w2, c = _hand_mode(1.6, tall.machine.hopper.geometry.depth, h, tall.concrete.density, g)
    assert abs(c) < 1e-12
    Z = system.K - (g / L) * system.M
    i, j = system.coordinates.index("theta_x"), system.coordinates.index("slosh_x1")
    assert abs(Z[i, j]) <= 1e-9 * m_n * g
    # so the swing theta = cos(w t) forces eta with -Z[j, i] / Z[j, j] = 0
    assert abs(Z[j, i] / Z[j, j]) <= 1e-9 * L


def test_the_mass_height_is_the_equivalent_models_arm_less_g_over_w2():
    """The moment arm H_n of the equivalent model includes the floor pressure, with it the
    hydrostatic moment m_n g eta of the displaced surface, which the tilted floor's potential
    m_n g theta eta carries: the mass sits at H_n - g/w_n^2 = h - (2/k) tanh(kh/2). Summed over
    all modes, m_n g/w_n^2 is the rigid concrete's extra arm: sum = rho B W^3 / 12."""
    W, B, h, rho, g = 1.6, 2.4, 0.6, 2400.0, 9.81
    modes = slosh_modes(W, B, h, rho, n_modes=400)
    for md in modes[:5]:
        k = md.wavenumber
        assert md.mass_height(h) == pytest.approx(h - 2.0 / k * math.tanh(0.5 * k * h), rel=1e-12)
        assert md.mass_height(h) == pytest.approx(md.arm - g / md.omega(g, h) ** 2, rel=1e-12)
    assert sum(md.mass * g / md.omega(g, h) ** 2 for md in modes) == pytest.approx(rho * B * W**3 / 12.0, rel=1e-9)


def test_multibody_held_pendulum_with_a_slosh_mode_matches_the_hand_model():
    """The exudyn model (rigid beams, rigid hanger, trolley held): its hanger's tilt rows
    (hopper minus suspension marker over L) couple the same slosh mode; X as by hand to 1e-3."""
    pytest.importorskip("exudyn")
    from spreadsim.multibody.linearize import linearized_system

    sc = scenario_with("multibody.beams='rigid'", "multibody.hanger='rigid'")
    system = with_slosh(linearized_system(sc, drive_condition="locked", parts=False), sc, 1)
    _assert_has(normal_modes(system).frequencies_hz, _hand_frequencies(sc, "x", None), 1e-3)


def test_slosh_parts_and_effective_masses():
    """Parts still sum to M, K, C; the total moving mass (effective-mass sums) is
    unchanged, since a rigid translation leaves the concrete at rest in the hopper; the
    coupled mode that the slosh coordinate dominates has most of its kinetic energy in
    the sloshing concrete."""
    sc = scenario_with("vibration.slosh_modes=1")
    base = linearize("flex7", sc)
    system = with_slosh(base, sc, 1)
    for parts, whole in (
        (system.mass_parts, system.M),
        (system.stiffness_parts, system.K),
        (system.damping_parts, system.C),
    ):
        assert np.abs(sum(parts.values()) - whole).max() <= 1e-10 * np.abs(whole).max()
    before = normal_modes(base).effective_mass
    after = normal_modes(system).effective_mass
    for d in before:
        assert after[d].sum() == pytest.approx(before[d].sum(), rel=1e-9)
    from spreadsim.linear.modal_energy import modal_energy

    modes = damped_modes(system)
    names, kinetic = modal_energy(system, modes)["kinetic"]
    k = next(i for i in modes.oscillatory if modes.labels[i] == "slosh")
    assert kinetic[k, names.index(SLOSH_PART)] / kinetic[k].sum() > 0.5
    # the output is the oscillators' force on the hopper: spring plus damper
    row = system.outputs.index("slosh_force_x")
    i = system.coordinates.index("slosh_x1")
    assert system.Cd[row, i] > 0 and system.Cv[row, i] > 0


def test_too_much_sloshing_mass_is_refused():
    sc = scenario_with("machine.hopper.mass=3000.0")
    with pytest.raises(ValueError, match="exceeds the hopper mass"):
        with_slosh(linearize("rigid5", sc), sc, 1)


def test_a_system_without_the_hoppers_tilt_is_refused():
    """The slosh modes live in the tilting hopper's frame: a system with hopper positions but
    no sway angles cannot carry them."""
    from dataclasses import replace

    sc = scenario_with()
    base = linearize("rigid5", sc)
    keep = [i for i, o in enumerate(base.outputs) if not o.startswith("theta")]
    no_tilt = replace(
        base,
        outputs=tuple(base.outputs[i] for i in keep),
        Cd=base.Cd[keep],
        Cv=base.Cv[keep],
        Ca=base.Ca[keep],
        Du=base.Du[keep],
    )
    with pytest.raises(ValueError, match="theta_x / theta_y"):
        with_slosh(no_tilt, sc, 1)


def _calibration_with_three_orders(sc, path):
    """A slosh_model.json for the scenario's hopper with X modes 1, 3 and 5 fitted (more than
    vibration.slosh_modes = 2): potential-theory frequencies, 5 % damping."""
    from spreadsim.slosh.calibrate import CalibratedMode, CalibratedSloshModel

    geo = sc.machine.hopper.geometry
    g = sc.environment.gravity
    modes = slosh_modes(geo.width, geo.depth, geo.fill_height, sc.concrete.density, 3, 0.05, "x")
    fitted = tuple(
        CalibratedMode(
            md.order, md.omega(g, geo.fill_height) / (2 * math.pi), 1e-3, 0.05, 1e-3, md.mass, md.arm,
            md.omega(g, geo.fill_height) / (2 * math.pi),
        )
        for md in modes
    )  # fmt: skip
    CalibratedSloshModel(
        fitted,
        geo.width,
        geo.depth,
        geo.fill_height,
        sc.concrete.density,
        g,
        "initial_velocity",
        acceptable=True,
        source=calibration_source(sc),
    ).to_json(path)
    return path


def test_fill_map_with_two_slosh_modes_runs_and_leaves_out_the_empty_and_the_unstable_fills(tmp_path, spreadsim_cmd):
    """``spreadsim vibration paper --model rigid5 --set vibration.slosh_modes=2`` with a CFD
    calibration that fitted three X modes: every fill has the same two slosh modes per
    axis. The empty hopper has no concrete to slosh, and a fill f is unstable exactly where
    the free surface's heeling stiffness sum_n m_n g^2/w_n^2 (hand, over the two modes)
    exceeds the pendulum's m(f) g L along X or Y: both left out with their reasons."""
    from spreadsim.hopper import hopper_mass_at_fill

    sc = scenario_with()
    cal = _calibration_with_three_orders(sc, tmp_path / "slosh_model.json")
    out = tmp_path / "vib"
    cmd = spreadsim_cmd + [
        "vibration", "paper", "--model", "rigid5", "--fast", "--no-plots", "-o", str(out),
        "--set", "vibration.slosh_modes=2", "--set", "vibration.campbell_positions=0", "--slosh-model", str(cal),
    ]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["slosh_model"]["source"] == "CFD calibration"
    assert summary["operating_point"]["slosh_modes_per_axis"] == 2
    geo = sc.machine.hopper.geometry
    g, L = sc.environment.gravity, sc.machine.hopper.length

    def unstable(f: float) -> bool:
        h = f * geo.fill_height
        for length, breadth in ((geo.width, geo.depth), (geo.depth, geo.width)):
            heel = 0.0
            for n in (1, 3):
                k = n * math.pi / length
                m_n = 8.0 * sc.concrete.density * breadth * math.tanh(k * h) / (length * k**3)
                heel += m_n / (k * math.tanh(k * h))  # m_n g / w_n^2
            if heel * g > hopper_mass_at_fill(sc, f) * L * g:
                return True
        return False

    fills = sc.vibration.fill_levels
    expected_out = [f for f in fills if f == 0.0 or unstable(f)]
    left_out = summary["fill_map_left_out"]
    assert [e["fill"] for e in left_out] == expected_out
    assert "empty hopper" in left_out[0]["reason"]
    # an unstable fill may already be left out for want of a slosh damping valid at its depth
    assert all("free surface" in e["reason"] or "no slosh model for this fill" in e["reason"] for e in left_out[1:])
    assert 0.0 < len(expected_out) < len(fills)
    assert "sway X" in summary["fill_map_range_hz"]


@pytest.mark.slow
def test_the_chain_runs_the_vibration_stage_with_two_slosh_modes(tmp_path, spreadsim_cmd):
    """``spreadsim run paper --fast --only beam --only vibration --set vibration.slosh_modes=2``:
    the chain's vibration stage (every model, the fill map of every fill) completes with
    two slosh modes per axis, its fills without slosh modes left out with their reasons."""
    out = tmp_path / "run"
    cmd = spreadsim_cmd + [
        "run", "paper", "-o", str(out), "--fast", "--only", "beam", "--only", "vibration", "-q",
        "--set", "vibration.slosh_modes=2",
    ]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-2000:]
    summary = json.loads((out / "vibration" / "summary.json").read_text())
    for info in summary["models"].values():
        assert info["operating_point"]["slosh_modes_per_axis"] == 2
        assert any(e["fill"] == 0.0 for e in info["fill_map_left_out"])
