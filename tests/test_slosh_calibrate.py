"""The equivalent slosh model calibrated on the CFD run: multi-mode fit, uncertainties, loads.

Synthetic signals with known modes check the fit and its error bars; short coarse
interFoam runs of the paper's rectangular hopper check the fitted frequencies against
potential theory, the calibrated model's loads against the CFD, the consistency of
short and long records, and the damping against laminar boundary-layer theory.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from spreadsim.machine.slosh_case import slosh_case
from spreadsim.scenario import load_scenario
from spreadsim.slosh import analysis
from spreadsim.slosh.calibrate import CalibratedSloshModel, calibrate, fit_damped_modes, load_errors
from spreadsim.slosh.equivalent import EquivalentSloshModel
from spreadsim.slosh.solve import solve_slosh

from .conftest import calibration_source

NU = 20.0 / 2400.0  # paper concrete, kinematic viscosity [m^2/s]


def two_mode_signal(t: np.ndarray, rng: np.random.Generator, noise: float) -> np.ndarray:
    f1, z1, f3, z3 = 0.62, 0.05, 1.20, 0.11
    y = 0.004
    for f, z, a, ph in ((f1, z1, 0.08, 0.3), (f3, z3, 0.02, -1.1)):
        w = 2 * math.pi * f
        y = y + a * np.exp(-z * w * t) * np.cos(w * math.sqrt(1 - z * z) * t + ph)
    return y + noise * rng.standard_normal(t.size)


TRUE = ((0.62, 0.05), (1.20, 0.11))


def test_multi_mode_fit_recovers_known_modes_within_its_uncertainty() -> None:
    t = np.arange(0.0, 6.0, 0.01)
    inside1 = inside3 = 0
    trials = 16
    for seed in range(trials):
        y = two_mode_signal(t, np.random.default_rng(seed), noise=0.004)
        fit = fit_damped_modes(t, [y], [0.635, 1.209])
        assert fit.ok, fit.reason
        for m, (f, z) in zip(fit.modes, TRUE):
            assert abs(m.frequency_hz - f) < 4 * m.frequency_sigma_hz
            assert abs(m.damping_ratio - z) < 4 * m.damping_ratio_sigma
        inside1 += abs(fit.modes[0].frequency_hz - TRUE[0][0]) < fit.modes[0].frequency_sigma_hz
        inside3 += abs(fit.modes[1].damping_ratio - TRUE[1][1]) < fit.modes[1].damping_ratio_sigma
    # 1-sigma error bars: about 68 % of the trials inside (binomial spread over 16 trials)
    assert 0.4 * trials <= inside1 <= 0.95 * trials
    assert 0.4 * trials <= inside3 <= 0.95 * trials
    # small errors on a clean record
    fit = fit_damped_modes(t, [two_mode_signal(t, np.random.default_rng(99), 1e-4)], [0.635, 1.209])
    assert fit.modes[0].frequency_hz == pytest.approx(0.62, rel=1e-3)
    assert fit.modes[1].damping_ratio == pytest.approx(0.11, rel=0.02)


def test_multi_mode_fit_refuses_a_record_shorter_than_two_periods() -> None:
    t = np.arange(0.0, 3.0, 0.005)
    y = two_mode_signal(t, np.random.default_rng(1), noise=0.001)
    fit = fit_damped_modes(t, [y], [0.635, 1.209], t_min=0.1)
    assert not fit.ok and not fit.modes
    assert "too short" in fit.reason
    # correlated residuals inflate the error bars instead of hiding behind many samples
    yc = two_mode_signal(t, np.random.default_rng(1), noise=0.0) + 0.002 * np.sin(2 * math.pi * 3.1 * t)
    fit = fit_damped_modes(t, [yc], [0.635, 1.209], min_periods=1.0)
    assert fit.ok and fit.correlation_factor > 5


def test_equivalent_model_takes_per_mode_frequencies_and_keeps_the_gravity_scaling() -> None:
    f_set = 0.60  # potential theory 0.635 Hz for the paper hopper
    mdl = EquivalentSloshModel(
        1.6, 1.0, 0.6, 2400.0, n_modes=2, damping_ratio=[0.0, 0.0], axes="x", frequencies_hz=[f_set, None]
    )
    assert mdl.modes[0].omega(9.80665, 0.6) / (2 * math.pi) == pytest.approx(f_set)
    assert mdl.modes[1].omega(9.80665, 0.6) / (2 * math.pi) == pytest.approx(
        analysis.potential_frequency(1.6, 0.6, mode=3)
    )
    for a_z, f_expected in ((0.0, f_set), (3.0, f_set * math.sqrt((9.80665 + 3.0) / 9.80665))):
        mdl.init(0.0, (0.0, 0.0, a_z), initial_velocity=(0.1, 0.0))
        t = np.arange(0.01, 6.0, 0.01)
        x = []
        for tn in t:
            mdl.step(float(tn), (0.0, 0.0, a_z))
            x.append(mdl.state[0][0])
        fit = fit_damped_modes(t, [np.asarray(x)], [f_expected], min_periods=1.0)
        assert fit.modes[0].frequency_hz == pytest.approx(f_expected, rel=1e-4)


def test_from_calibration_uses_the_fitted_modes_and_potential_theory_across(tmp_path: Path) -> None:
    sc = load_scenario(None, ["slosh.rom_modes=3"])
    geo = sc.machine.hopper.geometry
    cal = CalibratedSloshModel(
        modes=tuple(dataclasses.replace(m) for m in _fake_modes()),
        width_m=geo.width,
        depth_m=geo.depth,
        fill_height_m=geo.fill_height,
        density_kg_m3=sc.concrete.density,
        gravity_m_s2=sc.environment.gravity,
        loading="initial_velocity",
        acceptable=True,
    )
    cal.to_json(tmp_path / "slosh_model.json")
    again = CalibratedSloshModel.from_json(tmp_path / "slosh_model.json")
    assert again.to_dict() == cal.to_dict() and again.modes == cal.modes
    mdl = EquivalentSloshModel.from_calibration(again, sc)
    g, h = sc.environment.gravity, geo.fill_height
    fx = [m for m in mdl.modes if m.axis == "x"]
    fy = [m for m in mdl.modes if m.axis == "y"]
    assert [m.order for m in fx] == [1, 3, 5]
    assert fx[0].omega(g, h) / (2 * math.pi) == pytest.approx(0.62)
    assert fx[1].omega(g, h) / (2 * math.pi) == pytest.approx(1.19)
    assert fx[2].frequency_scale == 1.0 and fx[2].damping_ratio == pytest.approx(0.11)  # past the fit
    assert [m.damping_ratio for m in fx[:2]] == pytest.approx([0.05, 0.11])
    # Y modes: potential theory with the mode-1 damping ratio
    assert fy[0].omega(g, h) / (2 * math.pi) == pytest.approx(analysis.potential_frequency(geo.depth, h))
    assert all(m.damping_ratio == pytest.approx(0.05) for m in fy)
    # another fill: refused (the vibration stage then falls back to potential theory)
    with pytest.raises(ValueError, match="fill_height"):
        EquivalentSloshModel.from_calibration(cal, load_scenario(None, ["machine.hopper.geometry.fill_height=0.3"]))


def test_a_broken_slosh_model_file_raises_an_input_file_error_not_a_value_error(tmp_path: Path) -> None:
    """A stage that falls back to potential theory on a ``ValueError`` of an unusable
    calibration must never mistake a broken file for one; a failed calibration's record
    (no modes, its reason) is a valid file."""
    import json

    from spreadsim.errors import InputFileError

    sc = load_scenario(None)
    geo = sc.machine.hopper.geometry
    base = dict(
        width_m=geo.width,
        depth_m=geo.depth,
        fill_height_m=geo.fill_height,
        density_kg_m3=sc.concrete.density,
        gravity_m_s2=sc.environment.gravity,
        loading="initial_velocity",
    )
    good = CalibratedSloshModel(modes=_fake_modes(), acceptable=True, **base).to_dict()
    cases = {
        "list": [good],
        "no_density": {k: v for k, v in good.items() if k != "density_kg_m3"},
        "zero_gravity": {**good, "gravity_m_s2": 0.0},
        "text_frequency": {**good, "modes": [{**good["modes"][0], "frequency_hz": "0.62"}]},
        "repeated_order": {**good, "modes": [good["modes"][0], good["modes"][0]]},
    }
    for name, data in cases.items():
        path = tmp_path / f"{name}.json"
        path.write_text(json.dumps(data))
        with pytest.raises(InputFileError) as info:
            CalibratedSloshModel.from_json(path)
        assert not isinstance(info.value, ValueError)
        assert str(info.value).startswith(f"{path}: ") and "\n" not in str(info.value), name
    failed = CalibratedSloshModel(modes=(), reason="record too short", **base)
    again = CalibratedSloshModel.from_json(failed.to_json(tmp_path / "failed.json"))
    assert not again.calibrated and again.reason == "record too short"
    with pytest.raises(ValueError, match="record too short"):  # the stages' documented fallback
        EquivalentSloshModel.from_calibration(again, sc)


def test_with_slosh_records_which_slosh_model_it_used() -> None:
    from spreadsim.lagrange.linearize import linearize
    from spreadsim.vibration.slosh import SOURCE_CALIBRATION, SOURCE_THEORY, slosh_model_source, with_slosh

    sc = load_scenario(None)
    geo = sc.machine.hopper.geometry
    concrete = calibration_source(sc)
    base = linearize("rigid5", sc)
    plain = with_slosh(base, sc, 2)
    assert slosh_model_source(plain)["source"] == SOURCE_THEORY
    cal = CalibratedSloshModel(
        modes=_fake_modes(),
        width_m=geo.width,
        depth_m=geo.depth,
        fill_height_m=geo.fill_height,
        density_kg_m3=sc.concrete.density,
        gravity_m_s2=sc.environment.gravity,
        loading="initial_velocity",
        acceptable=True,
        source=concrete,
    )
    calibrated = with_slosh(base, sc, 2, calibration=cal)
    assert slosh_model_source(calibrated) == {"source": SOURCE_CALIBRATION, "reason": None}
    assert calibrated.operating_point["slosh_x1_hz"] == pytest.approx(0.62)
    i = calibrated.coordinates.index("slosh_x1")
    w1 = 2 * math.pi * 0.62
    assert calibrated.K[i, i] / w1**2 == pytest.approx(
        plain.K[i, i] / (2 * math.pi * plain.operating_point["slosh_x1_hz"]) ** 2
    )
    assert calibrated.C[i, i] == pytest.approx(2 * 0.05 * calibrated.K[i, i] / w1)
    w_plain = 2 * math.pi * plain.operating_point["slosh_x1_hz"]
    assert plain.C[i, i] == pytest.approx(2 * sc.slosh.rom_damping_ratio * plain.K[i, i] / w_plain)
    not_calibrated = CalibratedSloshModel(
        modes=(),
        width_m=geo.width,
        depth_m=geo.depth,
        fill_height_m=geo.fill_height,
        density_kg_m3=sc.concrete.density,
        gravity_m_s2=sc.environment.gravity,
        loading="initial_velocity",
        reason="record too short",
        source=concrete,
    )
    fallback = with_slosh(base, sc, 2, calibration=not_calibrated)
    src = slosh_model_source(fallback)
    assert src["source"] == SOURCE_THEORY and "record too short" in src["reason"]


def _fake_modes():
    from spreadsim.slosh.calibrate import CalibratedMode

    return (
        CalibratedMode(1, 0.62, 0.001, 0.05, 0.002, 3146.0, 0.677, 0.635),
        CalibratedMode(3, 1.19, 0.01, 0.11, 0.01, 141.0, 0.45, 1.209),
    )


# --------------------------------------------------------------------------- CFD
def truncated(r, t_end: float):
    """The record of ``r`` up to ``t_end`` (the run is causal: the same as a run stopped there)."""
    s, sf = r.t <= t_end + 1e-9, r.t_forces <= t_end + 1e-9
    return dataclasses.replace(
        r,
        t=r.t[s],
        eta={k: v[s] for k, v in r.eta.items()},
        t_forces=r.t_forces[sf],
        force=r.force[sf],
        moment=r.moment[sf],
        case=r.case.with_(t_end=t_end),
        section_depth=r.depth,
    )


def paper_run(tmp_path_factory: pytest.TempPathFactory, name: str, *overrides: str):
    s = load_scenario(None, ["slosh.cells_x=32", "slosh.cells_z=24", "slosh.n_procs=1", "slosh.t_end=8.0", *overrides])
    return solve_slosh(slosh_case(s), tmp_path_factory.mktemp(name) / "case", depth=s.machine.hopper.geometry.depth)


@pytest.fixture(scope="module")
def paper_8s(tmp_path_factory: pytest.TempPathFactory):
    """The paper case (rectangular hopper 1.6 m, fill 0.6 m, -0.4 m/s), 32 x 24 cells, 8 s."""
    return paper_run(tmp_path_factory, "paper8")


@pytest.fixture(scope="module")
def fill03_8s(tmp_path_factory: pytest.TempPathFactory):
    """The same hopper filled to 0.3 m (the record that gave 0.464 Hz over 3 s and 0.480 Hz over 8 s)."""
    return paper_run(tmp_path_factory, "fill03", "machine.hopper.geometry.fill_height=0.3")


@pytest.mark.slow
def test_calibrated_mode_1_is_potential_theory_and_the_model_reproduces_the_cfd_force(paper_8s) -> None:
    cal = calibrate(paper_8s)
    assert cal.calibrated and cal.acceptable, cal.reason
    m1 = cal.modes[0]
    f1 = analysis.potential_frequency(1.6, 0.6)
    # viscous boundary layers lower it a little: -1.7 % measured on 32 x 24
    assert m1.frequency_hz == pytest.approx(f1, rel=0.04)
    assert m1.frequency_hz < f1
    assert m1.mass_kg == pytest.approx(0.57 * 2400 * 1.6 * 0.6 * 2.4, rel=0.02)  # potential theory: 57 % sloshes
    # the calibrated spring-mass model under the same initial velocity: F_x within 10 % RMS (3.6 % measured)
    assert cal.fx_rms_rel < 0.10
    assert abs(cal.fx_peak_rel) < 0.10
    assert cal.my_rms_rel < 0.20  # 13 % measured: the floor shear is in F_x but not in M_y
    # better than the hand-set model (potential-theory frequencies, slosh.rom_damping_ratio)
    hand = load_errors(paper_8s, None, 0.056, n_modes=3)
    assert cal.fx_rms_rel < 0.6 * hand.fx_rms_rel
    # the summary carries it, first_mode_* from the multi-mode fit
    summ = paper_8s.summary.to_json()
    assert summ["first_mode_hz"] == m1.frequency_hz
    assert summ["calibration"]["acceptable"] is True
    assert summ["calibration"]["modes"][0]["frequency_sigma_hz"] > 0


@pytest.mark.slow
def test_short_and_long_records_give_the_same_first_mode_within_their_uncertainty(paper_8s, fill03_8s) -> None:
    # measured (32 x 24): 0.3 m fill 0.4917 +- 0.0006 Hz (5 s) vs 0.4922 +- 0.0004 Hz (8 s);
    # 0.6 m fill 0.6234 +- 0.0004 Hz (3.5 s) vs 0.6244 +- 0.0001 Hz (8 s). The damping ratio
    # drifts by ~2 sigma (0.101 -> 0.098): the larger early amplitudes damp a little more.
    for r, t_short in ((fill03_8s, 5.0), (paper_8s, 3.5)):
        short, long_ = calibrate(truncated(r, t_short)), calibrate(r)
        assert short.calibrated and long_.calibrated, (short.reason, long_.reason)
        a, b = short.modes[0], long_.modes[0]
        assert abs(a.frequency_hz - b.frequency_hz) < 3 * math.hypot(a.frequency_sigma_hz, b.frequency_sigma_hz)
        assert abs(a.damping_ratio - b.damping_ratio) < 3 * math.hypot(a.damping_ratio_sigma, b.damping_ratio_sigma)
        assert a.frequency_sigma_hz < 0.003 * a.frequency_hz
    # the single damped sine of the same records disagrees by far more (0.464 vs 0.482 Hz)
    single = [
        analysis.fit_damped_sine(x.t, x.antisymmetric, t_min=0.05).frequency
        for x in (truncated(fill03_8s, 3.0), fill03_8s)
    ]
    assert single[1] - single[0] > 0.01
    # and 3 s (1.5 periods of the 0.3 m fill) is refused, not fitted
    too_short = calibrate(truncated(fill03_8s, 3.0))
    assert not too_short.calibrated and "too short" in too_short.reason
    assert math.isnan(truncated(fill03_8s, 3.0).summary.to_json()["first_mode_hz"])


def standing_wave_run(tmp_path_factory: pytest.TempPathFactory, wall: str, viscosity: float):
    """Small (1 cm) mode-1 standing wave in the paper hopper, released from rest: linear."""
    s = load_scenario(
        None,
        [
            "slosh.cells_x=32",
            "slosh.cells_z=24",
            "slosh.n_procs=1",
            f"slosh.wall='{wall}'",
            f"concrete.viscosity={viscosity}",
        ],
    )
    case = slosh_case(s).with_(initial_velocity=0.0, surface_amplitude=0.01, t_end=5.0)
    return solve_slosh(case, tmp_path_factory.mktemp(f"sw_{wall}_{viscosity:g}") / "case")


@pytest.mark.slow
def test_damping_against_laminar_boundary_layer_theory(tmp_path_factory: pytest.TempPathFactory) -> None:
    """Free-slip walls: only the interior dissipation 2 nu k^2 (Lamb 1932). No-slip walls: plus
    the Stokes layers on floor and end walls (Case & Parkinson 1957; Keulegan 1959), which
    scale as sqrt(nu / omega): a quarter of the viscosity halves them."""
    k = math.pi / 1.6
    w = 2 * math.pi * analysis.potential_frequency(1.6, 0.6)
    slip = calibrate(standing_wave_run(tmp_path_factory, "slip", 20.0))
    # 0.0173 on 32 x 24 (+7 %: numerical damping), 0.0160 on 64 x 48 (-0.6 %), theory 0.0161
    assert slip.modes[0].damping_ratio == pytest.approx(2 * NU * k * k / w, rel=0.12)
    walls = {}
    for mu in (20.0, 5.0):
        nu = mu / 2400.0
        z = calibrate(standing_wave_run(tmp_path_factory, "no_slip", mu)).modes[0].damping_ratio
        walls[mu] = z - 2 * nu * k * k / w  # the wall part
        theory = analysis.boundary_layer_damping(1.6, 0.6, nu, interior=False)
        # the CFD's wall dissipation lies above the thin-layer theory (+33 % on 32 x 24 at 20 Pa s):
        # the no-slip contact line barely moves on the mesh (docs/slosh.md)
        print(f"mu = {mu:g} Pa s: wall part of zeta {walls[mu]:.4f}, boundary-layer theory {theory:.4f}")
        assert theory < walls[mu] < 1.6 * theory
    assert walls[20.0] / walls[5.0] == pytest.approx(2.0, rel=0.2)


# --------------------------------------------------------------------------- regimes (synthetic records)
def synthetic_run(zeta: float, *overrides: str, amplitude: float = 0.01, noise: float = 2e-5, t_end: float = 5.0):
    """A SloshResult of the paper hopper's 2D section whose records are the equivalent model's
    mode 1 (damping ratio ``zeta``) released from an initial mode-1 surface of ``amplitude``:
    what a CFD of that concrete would show if the model held exactly, plus white noise."""
    from spreadsim.slosh.result import SloshResult

    s = load_scenario(None, ["slosh.cells_x=16", "slosh.cells_z=12", *overrides])
    case = slosh_case(s).with_(initial_velocity=0.0, surface_amplitude=amplitude, t_end=t_end)
    sec = case.section
    xr, zr = case.reference_point
    mdl = EquivalentSloshModel(
        1.6, 1.0, 0.6, s.concrete.density, n_modes=1, damping_ratio=zeta, axes="x", reference_point=(xr, 0.5, zr)
    )
    mdl.init(0.0, (0.0, 0.0, 0.0))
    md = mdl.modes[0]
    mdl._x[0] = -amplitude / md.wall_gain  # surface a cos(pi x / W): the left wall high
    dt = case.sample_interval
    t = dt * np.arange(0, int(round(t_end / dt)) + 1)
    x1, fx, my = [mdl.state[0][0]], [0.0], [mdl.outputs()["moment"][1]]
    for tn in t[1:]:
        mdl.step(float(tn), (0.0, 0.0, 0.0))
        o = mdl.outputs()
        x1.append(mdl.state[0][0])
        fx.append(o["force"][0])
        my.append(o["moment"][1])
    rng = np.random.default_rng(7)
    right = md.wall_gain * np.asarray(x1) * math.cos(math.pi / 1.6 * case.observation_offset)
    right = right + noise * rng.standard_normal(t.size)
    fx = np.asarray(fx) + 0.1 * rng.standard_normal(t.size)  # 0.1 N/m of pressure noise
    m = s.concrete.density * sec.width * 0.6
    zero = np.zeros(0)
    return SloshResult(
        case=case,
        t=t,
        eta={"left_obs": -right, "right_obs": right},
        columns={},
        t_fields=zero,
        x_profile=zero,
        eta_profile=np.zeros((0, 0)),
        alpha_fields=np.zeros((0, 0, 0)),
        t_forces=t,
        force=np.column_stack([fx, np.full(t.size, -m * 9.80665)]),
        moment=np.column_stack([np.zeros(t.size), np.asarray(my), np.zeros(t.size)]),
        force_left=np.zeros((t.size, 2)),
        force_right=np.zeros((t.size, 2)),
        t_volume=t,
        volume=np.full(t.size, sec.width * 0.6),
        t_pressure=zero,
        z_pressure=zero,
        p_left=np.zeros((0, 0)),
        p_right=np.zeros((0, 0)),
        section_depth=2.4,
    )


@pytest.mark.parametrize("zeta", [1.0, 3.0, 20.0])
def test_a_record_without_zero_crossing_calibrates_as_an_overdamped_mode(zeta: float) -> None:
    """Very viscous concrete: the surface creeps back without crossing its rest level. The
    calibration fits zeta >= 1 to the decay (potential-theory frequency, which an overdamped
    record does not show) instead of refusing, and the model reproduces the loads."""
    cal = calibrate(synthetic_run(zeta))
    assert cal.regime == "overdamped" and cal.acceptable, (cal.reason, cal.regime_reason)
    assert cal.criterion["zero_crossings"] == 0
    m1 = cal.modes[0]
    assert m1.damping_ratio >= 1.0
    assert m1.damping_ratio == pytest.approx(zeta, rel=0.02)
    assert abs(m1.damping_ratio - zeta) < 4 * m1.damping_ratio_sigma + 1e-6 * zeta
    assert m1.frequency_hz == pytest.approx(analysis.potential_frequency(1.6, 0.6))
    # judged against the undamped sloshing force (the CFD's own is small: at zeta = 20 the
    # 0.1 N/m noise is most of it)
    assert cal.criterion["fx_rms_rel_undamped"] < 0.01
    # the file keeps the regime; the equivalent model takes zeta >= 1 as it is
    again = CalibratedSloshModel.from_dict(cal.to_dict())
    assert again.regime == "overdamped" and again.criterion["zero_crossings"] == 0
    mdl = EquivalentSloshModel.from_calibration(again, load_scenario(None), axes="x")
    assert mdl.modes[0].damping_ratio == pytest.approx(m1.damping_ratio)


def test_an_oscillating_record_stays_an_oscillating_calibration() -> None:
    cal = calibrate(synthetic_run(0.05), n_modes=1)
    assert cal.regime == "oscillating" and cal.acceptable, cal.reason
    assert cal.criterion["zero_crossings"] >= 6  # 4.9 s of a 0.635 Hz mode: 6 crossings
    assert cal.modes[0].damping_ratio == pytest.approx(0.05, rel=0.02)


def test_concrete_that_does_not_relax_or_does_not_yield_moves_with_the_hopper() -> None:
    # zeta = 5000: the surface relaxes by 0.5 % over the 4.9 s window -> rides with the hopper
    cal = calibrate(synthetic_run(5000.0))
    assert cal.rides_rigidly and cal.acceptable and not cal.calibrated
    assert cal.criterion["relaxation"] < 0.05 and "relaxes by" in cal.regime_reason
    # a Bingham concrete whose yield stress exceeds the hydrostatic shear of the wave,
    # rho g h k1 A = 2400 * 9.81 * 0.6 * (pi / 1.6) * 0.01 m = 277 Pa: no flow, whatever the
    # regularized CFD (its plug creeps at the viscosity cap) shows
    shear = 2400 * 9.80665 * 0.6 * math.pi / 1.6 * 0.01
    held = calibrate(
        synthetic_run(0.05, "concrete.rheology='bingham'", "concrete.yield_stress=300", "concrete.viscosity_cap=0.5")
    )
    assert held.rides_rigidly and not held.modes, held.regime_reason
    assert held.criterion["wave_shear_pa"] == pytest.approx(shear, rel=1e-3)
    assert "does not yield" in held.regime_reason
    flows = calibrate(
        synthetic_run(0.05, "concrete.rheology='bingham'", "concrete.yield_stress=250", "concrete.viscosity_cap=0.5"),
        n_modes=1,
    )
    assert flows.regime == "oscillating" and flows.criterion["yield_stress_holds"] is False
    # a CFD concrete that barely moves (0.1 mm against potential theory's 10 mm): rides with the hopper
    tiny = synthetic_run(0.05, amplitude=0.01)
    tiny.eta["left_obs"] *= 0.01
    tiny.eta["right_obs"] *= 0.01
    cal = calibrate(tiny)
    assert cal.rides_rigidly and cal.criterion["amplitude_ratio"] == pytest.approx(0.01, rel=0.05)
    # the JSON file says so
    back = CalibratedSloshModel.from_dict(cal.to_dict())
    assert back.rides_rigidly and back.acceptable and back.regime_reason == cal.regime_reason
    with pytest.raises(ValueError, match="not usable"):
        EquivalentSloshModel.from_calibration(back, load_scenario(None))


@pytest.mark.slow
def test_very_viscous_concrete_calibrates_as_an_overdamped_mode(tmp_path_factory: pytest.TempPathFactory) -> None:
    """1000 Pa s concrete (nu = 0.42 m^2/s), 1 cm mode-1 wave released in the paper hopper, no-slip
    walls, 32 x 24: the surface creeps back without crossing the rest level (measured: zeta 1.76
    +- 0.24, slow rate 1.2 1/s; the old calibration refused it, the damping ratio at its bound).
    The creep is slower than that of the layer with free-slip end walls (Stokes flow, no-slip floor,
    analysis.creep_relaxation_rate: 1.9 1/s): the no-slip end walls only add drag."""
    from spreadsim.slosh.calibrate import slow_decay_rate

    cal = calibrate(standing_wave_run(tmp_path_factory, "no_slip", 1000.0))
    assert cal.regime == "overdamped" and cal.acceptable, (cal.reason, cal.regime_reason)
    m1 = cal.modes[0]
    assert m1.damping_ratio > 1.0
    rate = slow_decay_rate(m1.frequency_hz, m1.damping_ratio)
    creep = analysis.creep_relaxation_rate(1.6, 0.6, 1000.0 / 2400.0, bottom="no_slip")
    print(
        f"zeta {m1.damping_ratio:.3f} +- {m1.damping_ratio_sigma:.3f}, slow rate {rate:.3f} 1/s, creep {creep:.3f} 1/s"
    )
    assert 0.3 * creep < rate < creep
    assert cal.criterion["fx_rms_rel_undamped"] < 0.10
