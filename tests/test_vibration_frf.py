"""Modes, FRF, modal decomposition, state space and PSD on systems with closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spreadsim.linear.frf import frequency_grid, frequency_response, modal_contributions, output_state_matrices, peak
from spreadsim.linear.modes import damped_modes, normal_modes
from spreadsim.linear.psd import interpolated_white_psd, random_force_table, welch_psd
from spreadsim.linear.statespace import read_state_space, state_space, write_state_space
from spreadsim.linear.system import SecondOrderSystem
from spreadsim.scenario import Vibration
from spreadsim.vibration.analysis import vibration_analysis

M1, M2, K1, K2, C1, C2 = 3.0, 1.5, 2.0e4, 8.0e3, 15.0, 6.0


def two_dof() -> SecondOrderSystem:
    """Ground -k1,c1- m1 -k2,c2- m2, force u on m2; outputs x1, x2 and a2."""
    M = np.diag([M1, M2])
    K = np.array([[K1 + K2, -K2], [-K2, K2]])
    C = np.array([[C1 + C2, -C2], [-C2, C2]])
    return SecondOrderSystem(
        M=M, C=C, K=K, B=np.array([[0.0], [1.0]]), coordinates=("x1", "x2"), inputs=("u",), outputs=("x1", "x2", "a2"),
        Cd=np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]), Cv=np.zeros((3, 2)), Ca=np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 1.0]]),
        units={"x1": "m", "x2": "m", "a2": "m/s^2", "u": "N"}, rigid_directions={"X": np.array([1.0, 1.0])},
        mass_parts={"m1": np.diag([M1, 0.0]), "m2": np.diag([0.0, M2])},
        stiffness_parts={"k1": np.diag([K1, 0.0]), "k2": np.array([[K2, -K2], [-K2, K2]])},
        damping_parts={"c1": np.diag([C1, 0.0]), "c2": np.array([[C2, -C2], [-C2, C2]])},
    )  # fmt: skip


def closed_form(f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s = 2j * np.pi * f
    z11 = M1 * s**2 + (C1 + C2) * s + K1 + K2
    z22 = M2 * s**2 + C2 * s + K2
    z12 = -(C2 * s + K2)
    det = z11 * z22 - z12**2
    return -z12 / det, z11 / det  # x1/u, x2/u (Cramer's rule, force on m2)


def test_frf_equals_closed_form():
    f = np.geomspace(0.5, 200.0, 500)
    H = frequency_response(two_dof(), f)
    h1, h2 = closed_form(f)
    np.testing.assert_allclose(H[:, 0, 0], h1, rtol=1e-10)
    np.testing.assert_allclose(H[:, 1, 0], h2, rtol=1e-10)
    np.testing.assert_allclose(H[:, 2, 0], (2j * np.pi * f) ** 2 * h2, rtol=1e-10)


def test_modal_contributions_sum_to_full_response():
    system = two_dof()
    modes = damped_modes(system)
    f = frequency_grid(0.5, 200.0, 300, modes)
    contrib, direct = modal_contributions(system, modes, f)
    H = frequency_response(system, f)
    np.testing.assert_allclose(contrib.sum(axis=0) + direct, H, rtol=1e-9, atol=1e-12 * np.abs(H).max())
    np.testing.assert_allclose(np.abs(direct[:, 2, 0]), 1.0 / M2, rtol=1e-12)  # acceleration feed-through 1/m2
    assert np.all(np.abs(direct[:, :2]) == 0.0)


def test_undamped_frequencies_and_effective_mass():
    system = two_dof()
    # det(K - w^2 M) = 0: M1 M2 w^4 - (M1 K2 + M2 (K1 + K2)) w^2 + K1 K2 = 0
    a, b, c = M1 * M2, -(M1 * K2 + M2 * (K1 + K2)), K1 * K2
    w2 = np.sort(np.roots([a, b, c]).real)
    modes = normal_modes(system)
    np.testing.assert_allclose(modes.frequencies_hz, np.sqrt(w2) / (2 * np.pi), rtol=1e-12)
    assert modes.effective_mass["X"].sum() == pytest.approx(M1 + M2, rel=1e-12)


def test_proportional_damping_ratios():
    alpha, beta = 0.8, 2.0e-4
    base = two_dof()
    system = SecondOrderSystem(M=base.M, C=alpha * base.M + beta * base.K, K=base.K, B=base.B, coordinates=base.coordinates,
                               inputs=base.inputs, outputs=base.outputs, Cd=base.Cd, Cv=base.Cv, Ca=base.Ca)  # fmt: skip
    modes = damped_modes(system)
    w = 2 * np.pi * normal_modes(system).frequencies_hz
    np.testing.assert_allclose(modes.frequencies_hz, w / (2 * np.pi), rtol=1e-10)
    np.testing.assert_allclose(modes.damping_ratios, alpha / (2 * w) + beta * w / 2, rtol=1e-10)


def test_single_dof_peak_closed_form():
    m, k, zeta = 2.0, 5.0e3, 0.03
    c = 2 * zeta * math.sqrt(k * m)
    system = SecondOrderSystem(M=[[m]], C=[[c]], K=[[k]], B=[[1.0]], coordinates=("x",), inputs=("u",), outputs=("x",),
                               Cd=[[1.0]], Cv=[[0.0]], Ca=[[0.0]])  # fmt: skip
    modes = damped_modes(system)
    f = frequency_grid(0.1, 100.0, 50, modes)  # coarse base grid: the refinement must find the peak
    f_peak, h_peak = peak(f, np.abs(frequency_response(system, f)[:, 0, 0]))
    fn = math.sqrt(k / m) / (2 * math.pi)
    assert f_peak == pytest.approx(fn * math.sqrt(1 - 2 * zeta**2), rel=2e-3)
    assert h_peak == pytest.approx(1 / (2 * zeta * math.sqrt(1 - zeta**2) * k), rel=1e-4)


def test_state_space_matches_frf_and_round_trips(tmp_path):
    import control

    system = two_dof()
    ss = state_space(system)
    f = np.geomspace(1.0, 100.0, 40)
    resp = ss.to_control().frequency_response(2 * np.pi * f)
    H = frequency_response(system, f)
    np.testing.assert_allclose(resp.complex[:, 0, :].T, H[:, :, 0], rtol=1e-9)
    write_state_space(ss, tmp_path)
    back = read_state_space(tmp_path)
    for name in "ABCD":
        np.testing.assert_array_equal(getattr(back, name), getattr(ss, name))
    assert back.states == ("x1", "x2", "x1_dot", "x2_dot") and back.outputs == system.outputs
    assert isinstance(back.to_control(), control.StateSpace)


def test_interpolated_white_input_psd_and_variance():
    """Linear interpolation of white samples: PSD S0 sinc^4(f dt), variance S0/(3 dt)."""
    dt, level = 0.01, 4.0
    f = np.linspace(0.0, 2000.0, 400001)
    assert np.trapezoid(interpolated_white_psd(f, level, dt), f) == pytest.approx(level / (3 * dt), rel=1e-3)
    table = random_force_table(2000.0, dt, level, seed=3, component=2)
    t = np.sort(np.random.default_rng(4).uniform(0.0, 2000.0, 400_000))
    samples = np.interp(t, table[:, 0], table[:, 3])
    assert np.var(samples) == pytest.approx(level / (3 * dt), rel=0.02)
    assert np.all(table[:, 1:3] == 0.0)
    np.testing.assert_array_equal(random_force_table(10.0, dt, level, seed=3, component=2), table[:1001])


def test_welch_parseval_on_a_random_response():
    """The integral of the one-sided Welch PSD is the signal's variance (Parseval)."""
    rng = np.random.default_rng(7)
    fs = 200.0
    from scipy.signal import lfilter

    x = lfilter([1.0], [1.0, -1.6, 0.9], rng.standard_normal(200_000))
    w = welch_psd(x, fs, 20.0)
    assert np.trapezoid(w.psd, w.frequencies_hz) == pytest.approx(np.var(x), rel=0.01)


def test_analysis_variance_shares_sum_to_one():
    system = two_dof()
    settings = Vibration(f_min=0.5, f_max=200.0, frf_input="u", frf_output="x2", psd_output="a2", random_duration=0.0)
    res = vibration_analysis(system, settings)
    total = (
        sum(res.summary.variance_share_by_mode[k]["share"] for k in range(len(res.damped.kinds)))
        + res.summary.variance_share_direct
    )
    assert total == pytest.approx(1.0, rel=1e-9)
    assert len(res.summary.frequencies_hz) == 2
    table = res.energy_table()
    shares = table.groupby(["mode", "family"])["share_percent"].sum()
    np.testing.assert_allclose(shares.values, 100.0, rtol=1e-9)


def test_modal_decomposition_with_a_free_undamped_axis_and_repeated_modes():
    """A free, undamped trolley and cart (double zero eigenvalues, Jordan blocks) and
    equal X / Y sway frequencies (a repeated, semisimple pair): the per-cluster dual
    vectors keep every other mode's term exact, the rigid-body block takes the rest."""
    from spreadsim.lagrange.linearize import linearize

    from .conftest import CONSERVATIVE, scenario_with

    system = linearize("rigid5", scenario_with(*CONSERVATIVE), drive_condition="free")
    modes = damped_modes(system)
    assert modes.condition > 1e12 and len(modes.defective) >= 1
    sway = [k for k, lab in enumerate(modes.labels) if lab.startswith("sway")]
    assert len(sway) == 2 and modes.frequencies_hz[sway[0]] == pytest.approx(modes.frequencies_hz[sway[1]], rel=1e-12)
    f = np.geomspace(0.1, 20.0, 200)
    contrib, direct = modal_contributions(system, modes, f)
    H = frequency_response(system, f)
    np.testing.assert_allclose(contrib.sum(axis=0) + direct, H, rtol=1e-9, atol=1e-12 * np.abs(H).max())
    # the sway term of theta_x under F_hx is the free-trolley pendulum's: its residue
    # pole sits at the sway eigenvalue, so |H_sway| peaks at the sway frequency
    o, i = system.output_index("theta_x"), system.input_index("F_hx")
    term = sum(np.abs(contrib[k][:, o, i]) for k in sway)
    assert f[np.argmax(term)] == pytest.approx(modes.frequencies_hz[sway[0]], rel=0.03)
    rigid = modes.defective[0]
    assert np.all(np.isfinite(contrib[rigid]))


# --------------------------------------------------------------------------- base (support) excitation
SDOF_M, SDOF_K, SDOF_ZETA = 40.0, 1.6e5, 0.07


def base_excited_sdof() -> SecondOrderSystem:
    """Mass m on a spring k and damper c to a support moved by r: m ẍ + c ẋ + k x = k r + c ṙ.

    Outputs: absolute displacement x, absolute acceleration ẍ (improper in r: c ṙ/m
    at once) and the spring's stretch x − r (a direct term −1).
    """
    c = 2.0 * SDOF_ZETA * math.sqrt(SDOF_K * SDOF_M)
    return SecondOrderSystem(
        M=[[SDOF_M]], C=[[c]], K=[[SDOF_K]], B=[[SDOF_K]], Bv=[[c]], coordinates=("x",), inputs=("r",), outputs=("x", "a", "stretch"),
        Cd=[[1.0], [0.0], [1.0]], Cv=[[0.0], [0.0], [0.0]], Ca=[[0.0], [1.0], [0.0]], Du=[[0.0], [0.0], [-1.0]],
        units={"x": "m", "r": "m", "a": "m/s^2", "stretch": "m"},
    )  # fmt: skip


def two_dof_base() -> SecondOrderSystem:
    """two_dof() with its ground moved by r (through k1 and c1) besides the force u on m2."""
    base = two_dof()
    return SecondOrderSystem(
        M=base.M, C=base.C, K=base.K, B=np.array([[0.0, K1], [1.0, 0.0]]), Bv=np.array([[0.0, C1], [0.0, 0.0]]),
        coordinates=base.coordinates, inputs=("u", "r"), outputs=("x1", "x2", "a1", "a2", "v1"),
        Cd=np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]), Cv=np.array([[0.0, 0.0]] * 4 + [[1.0, 0.0]]),
        Ca=np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]), units={"u": "N", "r": "m"},
    )  # fmt: skip


def test_base_excitation_transmissibility_closed_form():
    """Textbook base excitation (e.g. Rao, Mechanical Vibrations §3.6): with r = ω/ω_n,
    |X/R| = sqrt((1 + (2ζr)²) / ((1 − r²)² + (2ζr)²)), phase −atan(2ζr³ / (1 − r² + (2ζr)²)),
    absolute acceleration −ω² X/R, relative motion (X − R)/R = r² / (1 − r² + 2iζr)."""
    system = base_excited_sdof()
    f = np.geomspace(0.05, 500.0, 400)
    w = 2 * np.pi * f
    ratio = w / math.sqrt(SDOF_K / SDOF_M)
    H = frequency_response(system, f)
    two_zr = 2 * SDOF_ZETA * ratio
    magnitude = np.sqrt((1 + two_zr**2) / ((1 - ratio**2) ** 2 + two_zr**2))
    phase = -np.arctan2(2 * SDOF_ZETA * ratio**3, 1 - ratio**2 + two_zr**2)
    np.testing.assert_allclose(np.abs(H[:, 0, 0]), magnitude, rtol=1e-12)
    np.testing.assert_allclose(np.angle(H[:, 0, 0]), phase, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(H[:, 1, 0], -(w**2) * magnitude * np.exp(1j * phase), rtol=1e-10)
    np.testing.assert_allclose(H[:, 2, 0], ratio**2 / (1 - ratio**2 + 1j * two_zr), rtol=1e-10)
    # the improper part: ẍ → (c/m) ṙ at high frequency, so |H_a| / ω → c / m
    _, _, _, E = output_state_matrices(system)
    assert E[1, 0] == pytest.approx(2 * SDOF_ZETA * math.sqrt(SDOF_K / SDOF_M), rel=1e-12)
    assert E[0, 0] == 0.0 and E[2, 0] == 0.0


@pytest.mark.parametrize("make", [base_excited_sdof, two_dof_base])
def test_modal_contributions_sum_to_full_response_with_input_rate(make):
    """Σ_k H_k + D + iωE = H when the input enters through a damper (Bv ≠ 0)."""
    system = make()
    modes = damped_modes(system)
    f = frequency_grid(0.05, 500.0, 300, modes)
    contrib, direct = modal_contributions(system, modes, f)
    H = frequency_response(system, f)
    scale = np.abs(H).max(axis=0, keepdims=True)
    np.testing.assert_allclose((contrib.sum(axis=0) + direct) / scale, H / scale, rtol=0, atol=1e-10)
    o, i = system.output_index("a1" if "a1" in system.outputs else "a"), system.input_index("r")
    one, direct_one = modal_contributions(system, modes, f, o, i)
    np.testing.assert_allclose(one.sum(axis=0) + direct_one, H[:, o, i], rtol=1e-9)
    assert np.abs(direct_one[-1]) > 0.5 * np.abs(H[-1, o, i])  # the iωE term carries the high-frequency response


@pytest.mark.parametrize("make", [base_excited_sdof, two_dof_base])
def test_state_space_rate_convention_reproduces_frf(make, tmp_path):
    """Inputs with Bv ≠ 0 are exported by their rate ṙ with r as an integrator state:
    the exported transfer function times s is the second-order H from r; forces are
    unchanged. Proper (finite D), round trip through the files, python-control agrees."""
    system = make()
    ss = state_space(system)
    assert ss.rate_inputs == {"r_dot": "r"} and ss.states[-1] == "r" and ss.inputs[-1] == "r_dot"
    assert ss.A.shape == (2 * system.n + 1, 2 * system.n + 1)
    assert ss.units["r_dot"] == "m/s"
    f = np.geomspace(0.05, 500.0, 200)
    s = 2j * np.pi * f
    H = frequency_response(system, f)
    A, B, C, D = ss.A, ss.B, ss.C, ss.D
    eye = np.eye(A.shape[0])
    H_ss = np.array([C @ np.linalg.solve(sk * eye - A, B) + D for sk in s])
    r_ss, r_sys = ss.inputs.index("r_dot"), system.input_index("r")
    rel = np.abs(H_ss[:, :, r_ss] * s[:, None] - H[:, :, r_sys]) / np.abs(H[:, :, r_sys]).max(axis=0)
    assert rel.max() < 1e-9
    for j, name in enumerate(ss.inputs):
        if name in system.inputs:
            k = system.input_index(name)
            np.testing.assert_allclose(H_ss[:, :, j], H[:, :, k], rtol=1e-9, atol=1e-12 * np.abs(H[:, :, k]).max())
    write_state_space(ss, tmp_path)
    back = read_state_space(tmp_path)
    assert back.rate_inputs == ss.rate_inputs and back.states == ss.states
    resp = back.to_control().frequency_response(2 * np.pi * f).complex  # (n_y, n_u, n_f)
    np.testing.assert_allclose(
        resp[:, r_ss, :].T * s[:, None], H[:, :, r_sys], rtol=1e-8, atol=1e-12 * np.abs(H[:, :, r_sys]).max()
    )


def test_input_rate_and_direct_matrices_default_to_zero_and_are_checked():
    system = two_dof()
    assert system.Bv.shape == (2, 1) and not system.Bv.any() and system.rate_inputs == ()
    assert system.Du.shape == (3, 1) and not system.Du.any()
    with pytest.raises(ValueError, match="Bv"):
        SecondOrderSystem(M=[[1.0]], C=[[0.0]], K=[[1.0]], B=[[1.0]], Bv=[[1.0, 0.0]], coordinates=("x",), inputs=("u",),
                          outputs=("x",), Cd=[[1.0]], Cv=[[0.0]], Ca=[[0.0]])  # fmt: skip
    with pytest.raises(ValueError, match="Du"):
        SecondOrderSystem(M=[[1.0]], C=[[0.0]], K=[[1.0]], B=[[1.0]], Du=[[1.0], [0.0]], coordinates=("x",), inputs=("u",),
                          outputs=("x",), Cd=[[1.0]], Cv=[[0.0]], Ca=[[0.0]])  # fmt: skip


def test_rail_input_psd_uses_the_displacement_level():
    """A displacement input takes vibration.rail_psd [m²/Hz]; the variance shares still sum to 1
    with the frequency-dependent direct term of an improper acceleration output."""
    system = base_excited_sdof()
    settings = Vibration(
        f_min=0.5, f_max=200.0, frf_input="r", frf_output="x", psd_output="a", random_duration=0.0, rail_psd=2.0e-9
    )
    res = vibration_analysis(system, settings)
    assert res.summary.input_psd_level == 2.0e-9 and res.summary.input_psd_unit == "m^2/Hz"
    np.testing.assert_allclose(
        res.dataset["input_psd"].values,
        interpolated_white_psd(res.dataset["frequency"].values, 2.0e-9, settings.random_dt),
    )
    total = sum(m["share"] for m in res.summary.variance_share_by_mode) + res.summary.variance_share_direct
    assert total == pytest.approx(1.0, rel=1e-9)
    assert res.summary.frf_peak_frequency_hz == pytest.approx(math.sqrt(SDOF_K / SDOF_M) / (2 * math.pi), rel=0.02)
