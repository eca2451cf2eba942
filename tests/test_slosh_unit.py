"""Slosh stage without the CFD engine: mesh, rheology, slump flow, analysis, loads, runner failures."""

from __future__ import annotations

import math
import os
import stat
from pathlib import Path

import numpy as np
import pytest

from spreadsim.errors import InputFileError, StageError
from spreadsim.machine.slosh_case import slosh_case
from spreadsim.scenario import ScenarioError, load_scenario
from spreadsim.slosh import analysis
from spreadsim.slosh.loading import trapezoid_acceleration
from spreadsim.slosh.loads import LoadTable, read_loads, write_loads
from spreadsim.slosh.mesh import ColumnMesh, HopperSection
from spreadsim.slosh.rheology import Rheology, viscosity_model_dict, yield_stress_from_slump_flow
from spreadsim.slosh.run import OpenFOAMNotFound, SolverDiverged, SolverKilled, run_solver


# --------------------------------------------------------------------------- mesh
@pytest.mark.parametrize("shape", ["rectangular", "funnel"])
def test_full_columns_sum_to_wall_height_and_rest_level_on_faces(shape: str) -> None:
    sec = HopperSection(1.6, 1.2, 0.6, shape, 0.4, 0.4)
    m = ColumnMesh(sec, 24, 17)
    assert m.n_cells == 24 * 17
    np.testing.assert_allclose(m.column_heights(np.ones(m.n_cells)), 1.2, rtol=1e-12)
    assert np.min(np.abs(m.z_faces - 0.6)) < 1e-12  # setFields fills exactly to the rest level
    full = (m.cell_centres[:, 2] < 0.6).astype(float)
    np.testing.assert_allclose(m.column_heights(full), 0.6, rtol=1e-12)


def test_funnel_area_is_trapezoid_plus_rectangle() -> None:
    sec = HopperSection(1.6, 1.2, 0.6, "funnel", 0.4, 0.4)
    expected = 0.5 * (1.6 + 0.4) * 0.4 + 1.6 * 0.2
    assert sec.area_below(0.6) == pytest.approx(expected, rel=1e-6)
    xl, xr = sec.x_bounds(0.0)
    assert float(xr - xl) == pytest.approx(0.4)


def test_block_mesh_patches_of_funnel() -> None:
    m = ColumnMesh(HopperSection(1.6, 1.2, 0.6, "funnel", 0.4, 0.4), 10, 12)
    bd = m.block_mesh_dict()
    names = bd["boundary"][::2]
    assert set(names) == {"leftWall", "rightWall", "leftSlope", "rightSlope", "bottom", "atmosphere", "frontAndBack"}
    assert len(bd["blocks"]) == 5 * len(m.layer_cells)
    assert sum(m.layer_cells) == 12


def test_funnel_cell_order_puts_every_skewed_cell_at_an_even_index() -> None:
    """The v1912 package's fvc::reconstruct is wrong in skewed cells at odd cell indices
    (docs/slosh.md): the funnel is renumbered so that those sit at even indices only."""
    m = ColumnMesh(HopperSection(1.6, 1.2, 0.6, "funnel", 0.4, 0.4), 12, 9)
    order = m.cell_order
    assert order is not None and sorted(order) == list(range(m.n_cells))
    sloped = order < m.n_sloped_cells  # structured order: the trapezoid rows come first
    assert m.n_sloped_cells == 12 * m.layer_cells[0] > 0
    assert np.all(np.nonzero(sloped)[0] % 2 == 0)
    assert np.all(m.cell_centres[order[1::2], 2] > 0.4)  # odd indices: rectangular rows only
    values = np.arange(m.n_cells, dtype=float)
    foam = values[order]  # a structured field written in OpenFOAM order
    np.testing.assert_array_equal(m.to_structured(foam), values)
    assert ColumnMesh(HopperSection(1.6, 1.2, 0.6), 12, 9).cell_order is None


def test_funnel_too_tall_for_the_interleaved_cell_order_is_a_scenario_error() -> None:
    with pytest.raises(ValueError, match="at most half"):
        ColumnMesh(HopperSection(1.6, 1.2, 1.0, "funnel", 0.4, 0.8), 12, 12)
    s = load_scenario(
        None,
        [
            "machine.hopper.geometry.shape='funnel'",
            "machine.hopper.geometry.funnel_height=0.8",
            "machine.hopper.geometry.fill_height=1.0",
        ],
    )
    with pytest.raises(ScenarioError) as info:
        slosh_case(s)
    assert info.value.key == "machine.hopper.geometry.funnel_height"


# --------------------------------------------------------------------------- rheology
def test_bingham_maps_to_herschel_bulkley_kinematic_parameters() -> None:
    rh = Rheology("bingham", 2400.0, 20.0, yield_stress=48.0, viscosity_cap=0.05)
    d = viscosity_model_dict(rh)
    assert d["transportModel"] == "HerschelBulkley"
    c = d["HerschelBulkleyCoeffs"]
    assert c["n"] == 1.0
    assert c["k"] == pytest.approx(20.0 / 2400.0)
    assert c["tau0"] == pytest.approx(0.02)
    # apparent viscosity: capped at low shear, tends to mu_p/rho at high shear
    assert rh.apparent_viscosity(1e-6) == pytest.approx(0.05)
    assert rh.apparent_viscosity(1e6) == pytest.approx(20.0 / 2400.0, rel=1e-3)
    with pytest.raises(ValueError, match="cap"):
        viscosity_model_dict(Rheology("bingham", 2400.0, 200.0, yield_stress=1.0, viscosity_cap=0.05))


def test_slump_flow_relation_inverts_the_thin_layer_spread_profile() -> None:
    """Integrate the static thin-layer profile h(r) = sqrt(2 tau0 (R - r) / (rho g)) of a
    yield-stress fluid to its volume; the relation must give back tau0."""
    rho, g, tau0, R = 2350.0, 9.81, 40.0, 0.33
    r = np.linspace(0.0, R, 200001)
    h = np.sqrt(2.0 * tau0 * (R - r) / (rho * g))
    volume = float(np.trapezoid(2.0 * np.pi * r * h, r))
    cal = yield_stress_from_slump_flow(2 * R, density=rho, volume=volume, gravity=g)
    assert cal.yield_stress == pytest.approx(tau0, rel=1e-3)
    assert cal.valid
    thick = yield_stress_from_slump_flow(0.35)
    assert not thick.valid


# --------------------------------------------------------------------------- analysis
def test_damped_sine_fit_recovers_frequency_and_decay() -> None:
    t = np.linspace(0, 4, 801)
    y = 0.07 * np.exp(-0.3 * t) * np.cos(2 * np.pi * 0.61 * t + 0.4) + 0.002
    fit = analysis.fit_damped_sine(t, y)
    assert fit.frequency == pytest.approx(0.61, rel=1e-4)
    assert fit.decay == pytest.approx(0.3, rel=1e-3)


def test_settle_time_and_potential_frequency() -> None:
    t = np.linspace(0, 10, 1001)
    y = np.exp(-t) * np.cos(2 * np.pi * t)
    ts = analysis.settle_time(t, y, 0.05)
    assert math.log(1 / 0.05) - 0.5 < ts <= math.log(1 / 0.05) + 0.01
    assert math.isnan(analysis.settle_time(t, np.cos(t)))
    # deep-water limit of the potential-theory frequency: sqrt(g k) / (2 pi)
    assert analysis.potential_frequency(1.0, 50.0, 9.81) == pytest.approx(math.sqrt(9.81 * math.pi) / (2 * math.pi))


def test_trapezoid_acceleration_integrates_to_the_move() -> None:
    tab = trapezoid_acceleration(4.0, 0.4, 0.4, 0.5, 20.0)
    t, a = tab[:, 0], tab[:, 1]
    tt = np.linspace(0, 20, 400001)
    aa = np.interp(tt, t, a)
    v = np.concatenate([[0], np.cumsum(0.5 * (aa[1:] + aa[:-1]) * np.diff(tt))])
    x = np.trapezoid(v, tt)
    assert abs(v[-1]) < 1e-3 and v.max() == pytest.approx(0.4, rel=1e-3)
    assert x == pytest.approx(4.0, rel=2e-3)


# --------------------------------------------------------------------------- loads file
def test_load_table_round_trip(tmp_path: Path) -> None:
    t = np.array([0.0, 0.1, 0.25])
    tab = LoadTable(
        t=t,
        force=np.array([[1.0, -5.0], [2.0, -6.0], [0.0, -5.5]]),
        moment=np.array([0.5, 0.1, -0.2]),
        static=(0.0, -5.0, 0.0),
        reference_point=(0.8, 0.0),
        depth=2.4,
    )
    back = read_loads(write_loads(tmp_path / "loads.csv", tab))
    np.testing.assert_allclose(back.force, tab.force)
    assert back.reference_point == (0.8, 0.0) and back.depth == 2.4
    assert back.at(0.05) == pytest.approx((1.5, -0.5, 0.3))
    (tmp_path / "bad.csv").write_text("# something else\n")
    with pytest.raises(InputFileError, match="bad.csv: not a 'spreadsim slosh loads v1' table"):
        read_loads(tmp_path / "bad.csv")


# --------------------------------------------------------------------------- scenario
def test_scenario_slosh_section_and_checks() -> None:
    s = load_scenario(None)
    assert s.slosh.initial_velocity == -0.4 and s.slosh.t_end == 4.0
    case = slosh_case(s)
    assert case.initial_velocity == -0.4 and not case.acceleration
    acc = slosh_case(load_scenario(None, ["slosh.loading='acceleration'"]))
    assert acc.initial_velocity == 0.0 and len(acc.acceleration) > 4
    with pytest.raises(ScenarioError, match="slosh.observation_offset"):
        load_scenario(None, ["slosh.observation_offset=0.9"])
    with pytest.raises(ScenarioError, match="slosh.acceleration_table"):
        load_scenario(None, ["slosh.acceleration_table=[[0.0, 1.0]]"])


# --------------------------------------------------------------------------- runner failures
def _fake(bin_dir: Path, name: str, body: str) -> None:
    p = bin_dir / name
    p.write_text("#!/bin/sh\n" + body)
    p.chmod(p.stat().st_mode | stat.S_IEXEC)


@pytest.fixture
def fake_path(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    monkeypatch.setenv("PATH", f"{bin_dir}:/usr/bin/nonexistent")
    return bin_dir


def test_missing_openfoam_is_a_clear_error(fake_path: Path, tmp_path: Path) -> None:
    with pytest.raises(OpenFOAMNotFound, match="openfoam"):
        run_solver(tmp_path, "interFoam")


def test_courant_blow_up_is_reported_with_log_tail(fake_path: Path, tmp_path: Path) -> None:
    _fake(fake_path, "interFoam", 'echo "Time = 0.1"\necho "Courant Number mean: 3 max: 1e+05"\n/bin/sleep 5\n')
    case = tmp_path / "case"
    case.mkdir()
    with pytest.raises(SolverDiverged, match="Courant") as info:
        run_solver(case, "interFoam")
    assert "Courant Number mean" in info.value.log_tail


def test_killed_and_short_runs_fail(fake_path: Path, tmp_path: Path) -> None:
    case = tmp_path / "case"
    case.mkdir()
    _fake(fake_path, "interFoam", 'echo "Time = 0.2"\nkill -9 $$\n')
    with pytest.raises(SolverKilled, match="signal 9"):
        run_solver(case, "interFoam")
    _fake(fake_path, "interFoam", 'echo "Time = 0.2"\nexit 0\n')
    with pytest.raises(StageError, match="before t_end"):
        run_solver(case, "interFoam", t_end=4.0)
    _fake(fake_path, "interFoam", 'echo "Time = 0.2"\n/bin/sleep 30\n')
    with pytest.raises(SolverKilled, match="wall-time limit"):
        run_solver(case, "interFoam", timeout=0.5)


def test_creep_relaxation_rate_limits() -> None:
    """Deep layer: g / (2 nu k) for either bottom; shallow no-slip layer: lubrication g k^2 h^3 / (3 nu)."""
    nu, w = 2.0, 0.5
    k = math.pi / w
    for bottom in ("slip", "no_slip"):
        assert analysis.creep_relaxation_rate(w, 20.0, nu, bottom=bottom) == pytest.approx(
            9.80665 / (2 * nu * k), rel=1e-9
        )
    h = 1e-3
    assert analysis.creep_relaxation_rate(w, h, nu, bottom="no_slip") == pytest.approx(
        9.80665 * k**2 * h**3 / (3 * nu), rel=1e-3
    )
    # a free-slip bottom lets a shallow layer stretch instead of shear: much faster creep
    assert analysis.creep_relaxation_rate(w, 0.05, nu) > 5 * analysis.creep_relaxation_rate(
        w, 0.05, nu, bottom="no_slip"
    )


def test_swaying_hopper_frame_cancels_the_lateral_gravity_of_a_quasi_static_pendulum() -> None:
    """A hanger at the steady angle tan(theta) = -a/g of a trolley accelerating at a: the effective
    gravity in the hopper frame is axial (no lateral body force, |g_eff| = sqrt(g^2 + a^2));
    without sway the table is the plain acceleration; a turning frame moves the origin's acceleration."""
    from spreadsim.slosh.loading import swaying_hopper_frame

    g, a = 9.80665, 1.2
    t = np.array([0.0, 1.0])
    th = math.atan(-a / g)
    acc, rot = swaying_hopper_frame(t, np.full(2, a), np.zeros(2), np.full(2, th), np.zeros(2), np.zeros(2), 1.6, 0.3)
    g_eff = np.array([0.0, -g]) - acc[:, 1:]
    np.testing.assert_allclose(g_eff[:, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(g_eff[:, 1], -math.hypot(g, a), rtol=1e-12)
    assert np.all(rot[:, 1:] == 0.0)
    acc0, _ = swaying_hopper_frame(t, np.full(2, a), np.full(2, 0.5), np.zeros(2), np.zeros(2), np.zeros(2), 1.6, 0.3)
    np.testing.assert_allclose(acc0[:, 1:], [[a, 0.5], [a, 0.5]], atol=1e-12)
    # pure angular acceleration about P: the origin (0.8 m left of, 0.3 m below P) accelerates
    # at alpha x r with phi'' = -theta'' : a_O = phi'' (r_z, -r_x) = -2 (-0.3, 0.8)
    accr, rotr = swaying_hopper_frame(t, np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), np.full(2, 2.0), 1.6, 0.3)
    np.testing.assert_allclose(accr[0, 1:], [0.6, -1.6], atol=1e-12)
    assert rotr[0, 2] == -2.0


def test_simulation_loading_takes_the_rigid5_sway_of_the_scenario_move() -> None:
    s = load_scenario(None, ["slosh.loading='simulation'", "slosh.t_end=3.0"])
    case = slosh_case(s)
    acc, rot = np.array(case.acceleration), np.array(case.rotation)
    assert acc.shape == rot.shape and acc[-1, 0] == pytest.approx(3.0)
    assert case.initial_velocity == 0.0
    # at rest before the move starts (drive.x.start_time = 0.5 s): no body force, no rotation
    rest = acc[:, 0] < 0.4
    np.testing.assert_allclose(acc[rest, 1:], 0.0, atol=1e-6)
    # during the ramp the hanger swings back: the lateral body force is far below the trolley's 0.4 m/s^2
    ramp = (acc[:, 0] > 0.6) & (acc[:, 0] < 1.4)
    assert np.max(np.abs(rot[ramp, 1])) > 0.01 and np.max(np.abs(acc[ramp, 1])) < 0.4


def test_automatic_ranks_use_two_cores_only_when_they_are_free(monkeypatch: pytest.MonkeyPatch) -> None:
    from spreadsim.slosh import case as case_mod

    monkeypatch.setattr(os, "getloadavg", lambda: (0.0, 0.0, 0.0))
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1}, raising=False)
    assert case_mod.auto_procs(9600) == 2
    assert case_mod.auto_procs(2400) == 1  # small mesh: decomposition does not pay
    monkeypatch.setattr(os, "getloadavg", lambda: (7.0, 7.0, 7.0))
    assert case_mod.auto_procs(9600) == 1  # cores busy: two ranks would only compete


def test_acceleration_table_is_resampled_uniformly_for_the_openfoam_spline(tmp_path: Path) -> None:
    """interFoam splines the table by row index; on a uniform grid straight pieces stay straight."""
    import re

    from spreadsim.slosh.loading import write_acceleration_table

    tab = trapezoid_acceleration(4.0, 0.4, 0.4, 0.5, 3.0)
    path = write_acceleration_table(tmp_path / "acceleration.dat", tab, (), t_end=3.0)
    rows = [[float(v) for v in re.findall(r"[-+0-9.eE]+", line)] for line in path.read_text().splitlines()[1:-1]]
    data = np.array(rows)
    t = data[:, 0]
    np.testing.assert_allclose(np.diff(t), 1e-3, rtol=1e-6)
    assert t[0] == 0.0 and t[-1] >= 3.0
    np.testing.assert_allclose(data[:, 1], np.interp(t, tab[:, 0], tab[:, 1]), atol=1e-9)  # a_x
    assert np.all(data[t < 0.5, 1] == 0.0) and np.all(data[(t > 0.502) & (t < 1.499), 1] == pytest.approx(0.4))
    # columns: t, (a_x, 0, a_z), (0, omega_y, 0), (0, domega_y, 0)
    assert data.shape[1] == 10 and np.all(data[:, [2, 3, 4, 6, 7, 9]] == 0.0)


# --------------------------------------------------------------------------- 3D box
def test_3d_box_mesh_extrudes_the_section_over_the_depth_with_walls_front_and_back() -> None:
    sec = HopperSection(1.6, 1.2, 0.6)
    m = ColumnMesh(sec, 8, 6, depth=2.4, cells_y=5)
    assert m.is_3d and m.n_cells == 8 * 5 * 6 and m.thickness == pytest.approx(2.4)
    d = m.block_mesh_dict()
    names = d["boundary"][0::2]
    assert "frontAndBack" not in names and {"frontWall", "backWall"} <= set(names)
    assert all(p["type"] == "wall" for n, p in zip(names, d["boundary"][1::2]) if n != "atmosphere")
    assert set(m.wall_patches) == {"leftWall", "rightWall", "bottom", "frontWall", "backWall"}
    assert all(b == [8, 5, n] for b, n in zip(d["blocks"][2::5], m.layer_cells))
    # blockMesh order: x fastest, then y, then z; mid_depth cuts the middle y row out
    c = m.cell_centres
    assert np.allclose(c[m.cell_index(3, 2, 4)], [3.5 * 0.2, 4.5 * 2.4 / 5, m.z_centres[2]])
    row = m.mid_depth(c[:, 1])
    assert row.shape == (8 * 6,) and np.allclose(row, m.y_centres[m.mid_row])
    np.testing.assert_allclose(m.column_heights(m.mid_depth((c[:, 2] < 0.6).astype(float))), 0.6, rtol=1e-12)
    # the 2D section is unchanged: one cell thick, empty front and back
    m2 = ColumnMesh(sec, 8, 6)
    assert not m2.is_3d and m2.n_cells == 48 and "frontAndBack" in m2.block_mesh_dict()["boundary"]
    assert m2.mid_depth(np.arange(48.0)).shape == (48,)


def test_3d_box_refuses_the_funnel_and_y_loads_in_2d() -> None:
    with pytest.raises(ValueError, match="rectangular only"):
        ColumnMesh(HopperSection(1.6, 1.2, 0.6, "funnel", 0.4, 0.4), 8, 6, depth=2.4, cells_y=4)
    with pytest.raises(ScenarioError, match="slosh.dimension"):
        slosh_case(load_scenario(None, ["slosh.dimension='3d'", "machine.hopper.geometry.shape='funnel'"]))
    from spreadsim.slosh.case import SloshCase

    with pytest.raises(ValueError, match="3D box"):
        SloshCase(
            mesh=ColumnMesh(HopperSection(1.6, 1.2, 0.6), 8, 6),
            rheology=Rheology("newtonian", 2400.0, 20.0),
            acceleration_y=((0.0, 1.0), (1.0, 1.0)),
        )


def test_3d_scenario_mesh_table_y_and_slow_warning() -> None:
    from spreadsim.slosh.case import three_d_warning

    s = load_scenario(
        None,
        [
            "slosh.dimension='3d'",
            "slosh.cells_x=16",
            "slosh.cells_z=12",
            "slosh.n_procs=1",
            "slosh.loading='acceleration'",
            "slosh.acceleration_table_y=[[0.0, 0.5], [9.0, 0.5]]",
        ],
    )
    c = slosh_case(s)
    assert (c.mesh.cells_x, c.mesh.cells_y, c.mesh.cells_z) == (16, 24, 12)  # cells_y = 0: the X cell size
    assert c.acceleration_y == ((0.0, 0.5), (9.0, 0.5)) and c.acceleration  # drive.x trapezoid in X
    w = three_d_warning(c)
    assert "4608 cells" in w and "slow" in w and "\n" not in w
    # no Y table: the drive.y move in velocity mode; the 2D section never takes Y
    s = load_scenario(
        None,
        [
            "slosh.dimension='3d'",
            "slosh.cells_x=16",
            "slosh.cells_z=12",
            "slosh.loading='acceleration'",
            "drive.y.mode='velocity'",
            "drive.y.distance=2.0",
            "drive.y.a_max=0.3",
        ],
    )
    ay = np.array(slosh_case(s).acceleration_y)
    assert ay[:, 1].max() == pytest.approx(0.3) and ay[:, 1].min() == pytest.approx(-0.3)
    s2 = load_scenario(None, ["slosh.loading='acceleration'", "slosh.acceleration_table_y=[[0.0, 0.5], [9.0, 0.5]]"])
    assert slosh_case(s2).acceleration_y == ()
    # a given X table and the drive.y move: the Y table is still the drive.y trapezoid
    s3 = load_scenario(
        None,
        [
            "slosh.dimension='3d'",
            "slosh.cells_x=16",
            "slosh.cells_z=12",
            "slosh.loading='acceleration'",
            "slosh.acceleration_table=[[0.0, 0.2, 0.0], [9.0, 0.2, 0.0]]",
            "drive.y.mode='velocity'",
            "drive.y.distance=2.0",
            "drive.y.a_max=0.3",
        ],
    )
    c3 = slosh_case(s3)
    assert c3.acceleration == ((0.0, 0.2, 0.0), (9.0, 0.2, 0.0))
    assert np.array_equal(np.array(c3.acceleration_y), ay)


def test_acceleration_table_carries_a_y_in_3d_and_zero_in_2d(tmp_path: Path) -> None:
    from spreadsim.slosh.case import SloshCase
    from spreadsim.slosh.foam import write_case

    rh = Rheology("newtonian", 2400.0, 20.0)
    sec = HopperSection(1.6, 1.2, 0.6)
    c3 = SloshCase(
        mesh=ColumnMesh(sec, 8, 6, depth=2.4, cells_y=4),
        rheology=rh,
        t_end=0.01,
        acceleration_y=((0.0, 0.7), (1.0, 0.7)),
    )
    write_case(c3, tmp_path / "c3")
    rows = (tmp_path / "c3" / "constant" / "acceleration.dat").read_text().splitlines()
    assert rows[1] == "(0 ((0 0.7 0) (0 0 0) (0 0 0)))"
    fo = (tmp_path / "c3" / "system" / "functions").read_text()
    assert "CofR (0.8 1.2 0.0)" in fo  # moments about the floor centre of the box
    u = (tmp_path / "c3" / "0" / "U").read_text()
    assert "frontWall" in u and "empty" not in u
    c2 = SloshCase(mesh=ColumnMesh(sec, 8, 6), rheology=rh, t_end=0.01, acceleration=((0.0, 1.0, 0.0), (1.0, 1.0, 0.0)))
    write_case(c2, tmp_path / "c2")
    rows = (tmp_path / "c2" / "constant" / "acceleration.dat").read_text().splitlines()
    assert rows[1] == "(0 ((1 0 0) (0 0 0) (0 0 0)))"
    assert "empty" in (tmp_path / "c2" / "0" / "U").read_text()


def test_load_table_file_says_whether_it_is_a_2d_or_3d_total(tmp_path: Path) -> None:
    t = np.array([0.1, 0.2])
    for model in ("2d", "3d"):
        tab = LoadTable(
            t=t,
            force=np.array([[1.0, -5.0], [2.0, -6.0]]),
            moment=np.array([0.5, 0.1]),
            static=(0.0, -5.0, 0.0),
            reference_point=(0.8, 0.0),
            depth=2.4,
            model=model,
        )
        path = write_loads(tmp_path / f"{model}.csv", tab)
        assert read_loads(path).model == model
        assert ("totals of the box" in path.read_text()) == (model == "3d")
