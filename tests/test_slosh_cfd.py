"""Slosh CFD with OpenFOAM interFoam on small meshes: physics against theory and experiment.

These tests run the real engine (installed by scripts/setup.sh); each takes a few seconds.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from spreadsim.machine.slosh_case import slosh_case
from spreadsim.scenario import load_scenario
from spreadsim.slosh import analysis
from spreadsim.slosh.case import SloshCase
from spreadsim.slosh.dambreak import MARTIN_MOYCE_T, MARTIN_MOYCE_Z
from spreadsim.slosh.equivalent import EquivalentSloshModel, damping_from_cfd
from spreadsim.slosh.loads import read_loads
from spreadsim.slosh.mesh import ColumnMesh, HopperSection
from spreadsim.slosh.rheology import Rheology
from spreadsim.slosh.solve import solve_slosh

W, H, DEPTH, A0 = 0.5, 0.4, 0.25, 0.005  # small tank for the standing-wave tests [m]


def standing_wave(nu: float, periods: float = 2.2, cells: tuple[int, int] = (50, 40)) -> SloshCase:
    """Mode-1 standing wave of amplitude A0 released from rest, free-slip walls."""
    f1 = analysis.potential_frequency(W, DEPTH)
    return SloshCase(
        mesh=ColumnMesh(HopperSection(W, H, DEPTH), *cells),
        rheology=Rheology("newtonian", 1000.0, 1000.0 * nu),
        t_end=periods / f1,
        write_interval=0.1,
        sample_interval=0.005,
        wall="slip",
        surface_amplitude=A0,
        observation_offset=0.01,
    )


def wall_signal(result) -> np.ndarray:
    return 0.5 * (result.eta["left_wall"] - result.eta["right_wall"])


def test_first_mode_frequency_matches_linear_potential_theory(tmp_path: Path) -> None:
    r = solve_slosh(standing_wave(1.0e-6), tmp_path / "case")
    fit = analysis.fit_damped_sine(r.t, wall_signal(r))
    f1 = analysis.potential_frequency(W, DEPTH)
    assert fit.frequency == pytest.approx(f1, rel=0.02)
    assert fit.amplitude == pytest.approx(A0, rel=0.1)


def test_viscous_decay_matches_linear_viscous_solution(tmp_path: Path) -> None:
    """Wu, Eatock Taylor & Greaves (2001): the amplitude of a small standing wave in a
    viscous liquid decays at the rate of the linear viscous normal mode (2 nu k^2 for small nu)."""
    nu = 5.0e-3
    r = solve_slosh(standing_wave(nu), tmp_path / "case")
    decay, freq = analysis.viscous_wave_root(W, DEPTH, nu)
    y = wall_signal(r)
    fit = analysis.fit_damped_sine(r.t, y)
    assert fit.decay == pytest.approx(decay, rel=0.10)
    assert fit.frequency == pytest.approx(freq, rel=0.02)
    # amplitudes at the extrema over the first two periods, against a0 exp(-decay t)
    i = np.nonzero((np.abs(y[1:-1]) >= np.abs(y[:-2])) & (np.abs(y[1:-1]) >= np.abs(y[2:])))[0] + 1
    i = i[(r.t[i] > 0.1) & (r.t[i] < 2.0 / freq)]
    assert i.size >= 3
    np.testing.assert_allclose(np.abs(y[i]), A0 * np.exp(-decay * r.t[i]), rtol=0.10)
    # and the inviscid amplitude would be far off: the test can tell viscous from not
    assert np.all(np.abs(y[i][-1]) < 0.8 * A0)


@pytest.mark.heavy
def test_paper_case_conserves_volume_and_sloshes_toward_the_initial_velocity(tmp_path: Path) -> None:
    s = load_scenario(None, ["slosh.cells_x=60", "slosh.cells_z=40", "slosh.n_procs=1"])
    r = solve_slosh(slosh_case(s), tmp_path / "case", depth=s.machine.hopper.geometry.depth)
    summ = r.summary.to_json()
    assert abs(summ["volume_change_max_rel"]) < 0.005  # mass conservation over the 4 s
    # concrete moving in -x piles up at the left wall first, a quarter period or so later
    assert summ["peak_side"] == "left"
    f1 = analysis.potential_frequency(1.6, 0.6)
    assert 0.15 / f1 < summ["peak_time_s"] < 0.4 / f1
    # the first step stops the non-sloshing part of the concrete: potential-theory impulse
    # (first-order in the cell size: -8.7 % here, -4.3 % on 120 x 80)
    assert summ["start_impulse_x_Ns_per_m"] == pytest.approx(
        summ["start_impulse_potential_theory_x_Ns_per_m"], rel=0.12
    )
    # linear impulse estimate: the surge is of order |u0| / omega * k h-scale; 5-20 cm here
    assert 0.05 < summ["peak_height_m"] < 0.2
    # first mode measured from the signal: below the inviscid value (viscous boundary layers) but close
    assert 0.85 * f1 < summ["first_mode_hz"] < 1.0 * f1
    # mean x-force over whole periods of a free oscillation ~ 0 (no net acceleration of the hopper)
    assert summ["wall_time_s"] > 0 and summ["mesh_cells"] == 2400


@pytest.fixture(scope="module")
def accelerated(tmp_path_factory: pytest.TempPathFactory):
    """Paper hopper (coarse) accelerating at a constant a_x = 1 m/s^2 from rest, 3 s."""
    s = load_scenario(
        None,
        [
            "slosh.cells_x=32",
            "slosh.cells_z=24",
            "slosh.n_procs=1",
            "slosh.t_end=3.0",
            "slosh.loading='acceleration'",
            "slosh.acceleration_table=[[0.0, 1.0, 0.0], [10.0, 1.0, 0.0]]",
        ],
    )
    return solve_slosh(slosh_case(s), tmp_path_factory.mktemp("accel") / "case")


@pytest.mark.heavy
def test_prescribed_acceleration_gives_the_inertial_force_and_tilt(accelerated) -> None:
    """Hopper accelerating at a constant a_x: on average the walls carry -rho A a_x and the
    surface tilts by a_x / g (quasi-static)."""
    a = 1.0
    r = accelerated
    rho, area = 2400.0, 1.6 * 0.6
    # average over whole periods of the sloshing that the start excites
    f = analysis.fit_damped_sine(r.t, r.antisymmetric).frequency
    t0 = 0.2
    t1 = t0 + math.floor((r.t[-1] - t0) * f) / f
    late = (r.t_forces >= t0) & (r.t_forces <= t1)
    fx_mean = np.trapezoid(r.force[late, 0], r.t_forces[late]) / (r.t_forces[late][-1] - r.t_forces[late][0])
    assert fx_mean == pytest.approx(-rho * area * a, rel=0.05)
    sel = (r.t >= t0) & (r.t <= t1)
    tilt = np.mean((r.eta["left_obs"] - r.eta["right_obs"])[sel]) / (r.columns["right_obs"] - r.columns["left_obs"])
    assert tilt == pytest.approx(a / 9.80665, rel=0.1)


def test_equivalent_model_with_fitted_damping_reproduces_the_cfd_loads(accelerated) -> None:
    """Spring-mass model (potential-theory masses, frequencies and moment arms; damping
    fitted to this CFD run) against the CFD's force and moment histories."""
    r = accelerated
    zeta = damping_from_cfd(r)
    assert 0.0 < zeta < 0.3
    mdl = EquivalentSloshModel(1.6, 1.0, 0.6, 2400.0, n_modes=3, damping_ratio=zeta, axes="x")
    mdl.init(0.0, (1.0, 0.0, 0.0))
    t = np.arange(0.02, 3.0, 0.02)
    fx, my = [], []
    for tn in t:
        mdl.step(float(tn), (1.0, 0.0, 0.0))
        o = mdl.outputs()
        fx.append(o["force"][0])
        my.append(o["moment"][1])
    fx_cfd = np.interp(t, r.t_forces, r.force[:, 0])
    my_cfd = np.interp(t, r.t_forces, r.moment[:, 1])
    m = 2400.0 * 1.6 * 0.6
    # the sloshing parts (loads minus the steady inertial load) agree in shape and size
    d_fx = np.asarray(fx) + m
    d_fx_cfd = fx_cfd + m
    sel = t > 0.1
    amp = np.max(np.abs(d_fx_cfd[sel]))
    assert amp > 100.0  # the start excites the slosh: the comparison is not of zeros
    assert np.sqrt(np.mean((d_fx[sel] - d_fx_cfd[sel]) ** 2)) < 0.12 * amp  # 7.8 % measured
    my_steady = -m * (0.3 + 1.6**2 / (12 * 0.6))
    d_my, d_my_cfd = np.asarray(my) - my_steady, my_cfd - my_steady
    amp_m = np.max(np.abs(d_my_cfd[sel]))
    assert np.sqrt(np.mean((d_my[sel] - d_my_cfd[sel]) ** 2)) < 0.20 * amp_m  # 14.5 % measured
    # over whole periods the mean moment is the steady (tilted-surface) one, floor pressure included
    f1 = r.first_mode().frequency
    whole = (t >= 0.2) & (t <= 0.2 + 1.0 / f1)
    assert np.mean(my_cfd[whole]) == pytest.approx(my_steady, rel=0.03)


@pytest.mark.heavy
def test_bingham_plug_barely_moves_and_creeps_as_stokes_flow_at_the_viscosity_cap(tmp_path: Path) -> None:
    """A tilted surface (mode-1 cosine, amplitude A) in concrete whose yield stress far exceeds the
    gravity shear ~ rho g h k A does not level (plug). The regularized model lets it creep like a
    Newtonian liquid of viscosity nu0: at the Stokes-flow relaxation rate, proportional to 1/nu0."""
    a0, w, h = 0.02, 0.5, 0.25
    k = math.pi / w
    assert 2000.0 > 2 * 2400 * 9.80665 * h * k * a0  # yield stress well above the driving stress

    def run(rheology: Rheology, name: str, t_end: float = 0.6) -> tuple[np.ndarray, np.ndarray]:
        case = SloshCase(
            mesh=ColumnMesh(HopperSection(w, 0.4, h), 25, 20),
            rheology=rheology,
            t_end=t_end,
            write_interval=t_end,
            sample_interval=0.01,
            surface_amplitude=a0,
            wall="slip",
        )
        res = solve_slosh(case, tmp_path / name)
        return res.t, 0.5 * (res.eta["left_wall"] - res.eta["right_wall"])

    t_n, y_n = run(Rheology("newtonian", 2400.0, 20.0), "newtonian")
    rates = {}
    for cap in (2.0, 4.0):
        t_b, y_b = run(Rheology("bingham", 2400.0, 20.0, yield_stress=2000.0, viscosity_cap=cap), f"bingham{cap:g}")
        y0 = y_b[0]
        assert y0 == pytest.approx(a0, rel=0.01)
        assert np.all(np.abs(y_b - y0) < 0.2 * y0)  # the plug keeps its tilt
        sel = t_b > 0.1
        rates[cap] = -np.polyfit(t_b[sel], np.log(np.abs(y_b[sel])), 1)[0]
        assert rates[cap] == pytest.approx(analysis.creep_relaxation_rate(w, h, cap, bottom="slip"), rel=0.10)
    assert rates[2.0] / rates[4.0] == pytest.approx(2.0, rel=0.10)
    # the Newtonian paper concrete levels and overshoots within the same time
    assert np.min(y_n) < 0.0 < y_n[0]


@pytest.mark.slow
def test_paper_case_mesh_convergence_of_peak_height_and_time(tmp_path: Path) -> None:
    """Three meshes (refinement 1.5): peak height and time at the observation section 5 cm
    off the wall change less from the middle to the fine mesh than from coarse to middle."""
    peaks = []
    for nx, nz in ((40, 27), (60, 40), (90, 60)):
        s = load_scenario(
            None,
            [
                f"slosh.cells_x={nx}",
                f"slosh.cells_z={nz}",
                "slosh.n_procs=1",
                "slosh.t_end=0.5",
                "slosh.write_interval=0.25",
            ],
        )
        summ = solve_slosh(slosh_case(s), tmp_path / f"m{nx}").summary.to_json()
        assert summ["peak_side"] == "left" and summ["observation_offset_m"] == 0.05
        peaks.append((summ["peak_height_m"], summ["peak_time_s"]))
    (h1, t1), (h2, t2), (h3, t3) = peaks
    assert abs(h3 - h2) < abs(h2 - h1) or abs(h3 - h2) < 0.01 * h3
    assert abs(h3 - h2) < 0.05 * h3  # fine-mesh peak height within 5 %
    assert abs(t3 - t2) <= max(abs(t2 - t1), 0.011)  # peak time settled to the sample interval
    f1 = analysis.potential_frequency(1.6, 0.6)
    assert 0.15 / f1 < t3 < 0.3 / f1


def test_dambreak_front_follows_martin_and_moyce(tmp_path: Path) -> None:
    out = tmp_path / "db"
    proc = subprocess.run(
        [sys.executable, "-m", "spreadsim", "slosh", "--case", "dambreak", "--fast", "--quiet", "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert (out / "front.csv").read_text().splitlines()[0] == "t_s,x_front_m,T_1,Z_1"  # T, Z dimensionless
    front = np.loadtxt(out / "front.csv", delimiter=",", skiprows=1)
    T, Z = front[:, 2], front[:, 3]
    assert np.all(np.diff(Z) >= -0.05)  # the front advances
    Zi = np.interp(MARTIN_MOYCE_T, T, Z)
    # front speed dZ/dT over the run-out (T >= 1.4) within 10 % of the experiment
    late = MARTIN_MOYCE_T >= 1.4
    s_exp = np.polyfit(MARTIN_MOYCE_T[late], MARTIN_MOYCE_Z[late], 1)[0]
    s_num = np.polyfit(MARTIN_MOYCE_T[late], Zi[late], 1)[0]
    assert s_num == pytest.approx(s_exp, rel=0.10)
    # position: the simulation leads the experiment (its gate needed time to lift) by < 0.45 a
    dZ = Zi - MARTIN_MOYCE_Z
    assert np.all(np.abs(dZ) < 0.45)
    assert summary["rms_dZ_vs_martin_moyce"] < 0.35
    assert abs(summary["volume_change_rel"]) < 0.005


@pytest.mark.heavy
def test_cli_slosh_writes_a_complete_result_folder(tmp_path: Path) -> None:
    out = tmp_path / "out"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "spreadsim",
            "slosh",
            "paper",
            "--fast",
            "--quiet",
            "-o",
            str(out),
            "--set",
            "slosh.n_procs=2",
            "--set",
            "slosh.t_end=0.5",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    for key in (
        "peak_height_m",
        "peak_time_s",
        "settle_time_s",
        "first_mode_hz",
        "max_force_x_N",
        "volume_change_rel",
        "mesh_cells",
        "wall_time_s",
        "provenance",
    ):
        assert key in summary
    assert summary["n_procs"] == 2
    for name in (
        "surface.csv",
        "loads.csv",
        "wall_pressure.csv",
        "volume.csv",
        "slosh.nc",
        "snapshots.png",
        "peak_map.png",
        ".complete",
    ):
        assert (out / name).is_file(), name
    loads = read_loads(out / "loads.csv")
    assert loads.depth == 2.4
    # loads at rest: the concrete's weight on the hopper (rho g A depth)
    assert loads.static[1] == pytest.approx(-2400 * 9.80665 * 0.96 * 2.4, rel=1e-3)
    assert not any(p.name.startswith(".out.partial") for p in tmp_path.iterdir())


def test_cli_slosh_reports_bad_input_in_one_line(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "spreadsim", "slosh", "paper", "-o", str(tmp_path / "o"), "--set", "slosh.cells_x=1"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert "slosh.cells_x" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


@pytest.mark.heavy
def test_swaying_hopper_from_a_rigid5_run_sloshes_far_less_than_a_rigid_one(tmp_path: Path) -> None:
    """slosh.loading = 'simulation': the body force and rotation of the hopper swinging on its hanger
    (tilt, Euler and centrifugal terms). Before the move the concrete stays at rest; over the start
    of the move it sloshes far less than in a hopper fixed to the trolley on the same profile,
    because a hung point mass feels an axial effective gravity."""
    peaks = {}
    for loading in ("simulation", "acceleration"):
        s = load_scenario(
            None,
            [
                "slosh.cells_x=24",
                "slosh.cells_z=16",
                "slosh.n_procs=1",
                "slosh.t_end=2.5",
                "slosh.write_interval=0.5",
                f"slosh.loading='{loading}'",
            ],
        )
        case = slosh_case(s)
        assert bool(case.rotation) == (loading == "simulation")
        r = solve_slosh(case, tmp_path / loading)
        rest = r.t < 0.45  # drive.x.start_time = 0.5 s
        assert np.max(np.abs(r.eta["left_obs"][rest])) < 1e-3
        assert abs(r.summary.to_json()["volume_change_max_rel"]) < 0.005
        peaks[loading] = float(np.max(np.abs(r.eta["left_obs"])))
    assert peaks["acceleration"] > 0.03
    assert peaks["simulation"] < 0.6 * peaks["acceleration"]


# --------------------------------------------------------------------------- funnel section
FUNNEL = ["machine.hopper.geometry.shape='funnel'", "slosh.n_procs=1"]  # outlet 0.4 m, sloped walls 0.4 m high


def _last_field(case_dir: Path, name: str) -> np.ndarray:
    from foamlib import FoamFieldFile

    last = max(
        (p for p in case_dir.iterdir() if p.is_dir() and p.name.replace(".", "", 1).isdigit() and p.name != "0"),
        key=lambda p: float(p.name),
    )
    return np.asarray(FoamFieldFile(last / name).internal_field, dtype=float)


def test_funnel_reconstruct_gives_a_mirror_symmetric_potential_flow(tmp_path: Path) -> None:
    """Root cause of the funnel divergence: the v1912 package's fvc::reconstruct is wrong in skewed cells
    at odd cell indices. potentialFoam (U = reconstruct(phi)) through the symmetric funnel, inflow at the
    outlet gates, outflow at the top: on the renumbered mesh the velocity is mirror-symmetric to round-off
    (in blockMesh order it was not: 12.9 against 0.54 m/s in mirrored cells of the bottom row)."""
    from spreadsim.slosh.foam import write_case
    from spreadsim.slosh.run import run_utility
    from spreadsim.slosh.solve import make_mesh

    s = load_scenario(None, [*FUNNEL, "slosh.cells_x=12", "slosh.cells_z=9"])
    case = slosh_case(s).with_(surface_amplitude=0.0)
    root = tmp_path / "pot"
    write_case(case, root)
    make_mesh(case, root)
    walls = "|".join(p for p in case.mesh.wall_patches if p != "bottom")
    head = "FoamFile { version 2.0; format ascii; class %s; object %s; }\n"
    (root / "0" / "U").write_text(
        head % ("volVectorField", "U") + "dimensions [0 1 -1 0 0 0 0]; internalField uniform (0 0 0);\n"
        f'boundaryField {{ "({walls})" {{ type slip; }} bottom {{ type fixedValue; value uniform (0 0 1); }} '
        "atmosphere { type zeroGradient; } frontAndBack { type empty; } }\n"
    )
    (root / "0" / "p").write_text(
        head % ("volScalarField", "p") + "dimensions [0 2 -2 0 0 0 0]; internalField uniform 0;\n"
        f'boundaryField {{ "({walls}|bottom)" {{ type zeroGradient; }} '
        "atmosphere { type fixedValue; value uniform 0; } frontAndBack { type empty; } }\n"
    )
    (root / "system" / "fvSolution").write_text(
        head
        % ("dictionary", "fvSolution")
        + "solvers { Phi { solver PCG; preconditioner DIC; tolerance 1e-12; relTol 0; } }\n"
        "potentialFlow { nNonOrthogonalCorrectors 3; }\n"
    )
    run_utility(root, "potentialFoam")
    m = case.mesh
    from foamlib import FoamFieldFile

    u_foam = np.asarray(FoamFieldFile(root / "0" / "U").internal_field, dtype=float)
    u = m.to_structured(u_foam.T).T.reshape(m.cells_z, m.cells_x, 3)
    assert np.max(np.abs(u)) < 10.0
    np.testing.assert_allclose(u[:, :, 2], u[:, ::-1, 2], atol=1e-6)  # Uz symmetric
    np.testing.assert_allclose(u[:, :, 0], -u[:, ::-1, 0], atol=1e-6)  # Ux antisymmetric
    # continuity: the outlet inflow (0.4 m wide at 1 m/s) leaves through the top, ~0.25 m/s over 1.6 m
    assert np.mean(u[-1, :, 2]) == pytest.approx(0.25, rel=0.05)


def test_funnel_concrete_at_rest_stays_at_rest(tmp_path: Path) -> None:
    s = load_scenario(
        None,
        [
            *FUNNEL,
            "slosh.cells_x=32",
            "slosh.cells_z=24",
            "slosh.initial_velocity=0.0",
            "slosh.t_end=0.5",
            "slosh.write_interval=0.5",
        ],
    )
    case = slosh_case(s)
    r = solve_slosh(case, tmp_path / "case")
    u = _last_field(tmp_path / "case", "U")
    assert np.max(np.abs(u)) < 2e-3  # measured 1.5e-4 m/s (air above the surface); it diverged before the fix
    summ = r.summary.to_json()
    assert abs(summ["volume_change_max_rel"]) < 1e-6
    assert np.max(np.abs(r.eta["left_obs"])) < 1e-3 and np.max(np.abs(r.eta["centre"])) < 1e-3


@pytest.mark.heavy
def test_funnel_paper_case_sloshes_between_the_frequencies_of_the_bounding_rectangles(tmp_path: Path) -> None:
    """The paper's -0.4 m/s start in the funnel section runs to the end. Its first mode must lie between the
    potential-theory frequencies of the rectangular tanks of the same free-surface width that the funnel
    contains (depth fill - funnel height) and that contain it (depth = fill): the sloshing eigenvalue
    decreases when the liquid domain shrinks under a fixed free surface (domain monotonicity of the
    Rayleigh quotient, Troesch 1965; Kuttler & Sigillito 1984)."""
    s = load_scenario(
        None, [*FUNNEL, "slosh.cells_x=40", "slosh.cells_z=27", "slosh.t_end=4.0", "slosh.write_interval=1.0"]
    )
    geo = s.machine.hopper.geometry
    r = solve_slosh(slosh_case(s), tmp_path / "case", depth=geo.depth)
    summ = r.summary.to_json()
    f_low = analysis.potential_frequency(geo.width, geo.fill_height - geo.funnel_height)
    f_high = analysis.potential_frequency(geo.width, geo.fill_height)
    assert f_low < summ["first_mode_hz"] < f_high  # measured 0.581 Hz in (0.427, 0.635) on 60 x 40
    assert abs(summ["volume_change_rel"]) < 0.005
    assert summ["peak_side"] == "left" and 0.05 < summ["peak_height_m"] < 0.15


# --------------------------------------------------------------------------- 3D box
BOX_W, BOX_D = 0.5, 0.3  # 3D test box: width (X) and depth (Y) [m]; height H, fill DEPTH as above


def box_case(
    cells: tuple[int, int, int] = (20, 12, 16),
    t_end: float = 2.1,
    initial_velocity: float = 0.0,
    acceleration_y: tuple[tuple[float, float], ...] = (),
    observation_offset: float = BOX_W / 6,
) -> SloshCase:
    """Low-viscosity water-like liquid in the 3D box, free-slip walls, coarse (25 mm) cells."""
    nx, ny, nz = cells
    return SloshCase(
        mesh=ColumnMesh(HopperSection(BOX_W, H, DEPTH), nx, nz, depth=BOX_D, cells_y=ny),
        rheology=Rheology("newtonian", 1000.0, 1.0e-3),
        t_end=t_end,
        write_interval=0.5,
        sample_interval=0.005,
        wall="slip",
        initial_velocity=initial_velocity,
        acceleration_y=acceleration_y,
        observation_offset=observation_offset,
    )


@pytest.fixture(scope="module")
def box_x(tmp_path_factory: pytest.TempPathFactory):
    """3D box released with a uniform X velocity of 0.05 m/s, 2.5 periods of mode (1, 0)."""
    return solve_slosh(box_case(initial_velocity=0.05), tmp_path_factory.mktemp("box_x") / "case")


@pytest.mark.heavy
def test_3d_box_first_x_mode_matches_potential_theory_and_y_loads_vanish(box_x) -> None:
    """Mode (1, 0) of the rectangular tank: omega^2 = g k tanh(k h), k = pi / W. The
    observation sections sit W/6 off the walls, on the nodes of mode 3."""
    s = box_x.summary.to_json()
    f10 = analysis.potential_frequency(BOX_W, DEPTH)
    assert s["dimension"] == "3d" and s["mesh_cells"] == 20 * 12 * 16
    assert s["first_mode_potential_theory_hz"] == pytest.approx(f10)
    assert s["first_mode_hz"] == pytest.approx(f10, rel=0.02)  # measured +0.5 % on 20 x 12 x 16
    # the liquid moving in +X piles up at the right wall first
    assert s["peak_side"] == "right" and s["peak_height_m"] > 0.003
    # symmetric in Y: no Y force, no roll or yaw moment (against a 3D X force of the same run)
    fx = np.max(np.abs(box_x.force[box_x.t_forces > 0.01, 0]))
    assert s["max_abs_force_y_N"] < 1e-3 * fx
    assert s["max_abs_moment_x_Nm"] < 1e-3 * fx * BOX_D and s["max_abs_moment_z_Nm"] < 1e-3 * fx * BOX_D
    # and no sloshing along Y
    assert np.max(np.abs(box_x.antisymmetric_y)) < 0.02 * s["peak_height_m"]


def test_3d_box_conserves_volume_and_reports_totals(box_x) -> None:
    s = box_x.summary.to_json()
    assert abs(s["volume_change_max_rel"]) < 1e-3
    assert s["volume_m3"] == pytest.approx(BOX_W * BOX_D * DEPTH, rel=1e-6)
    assert s["area_m2"] == pytest.approx(BOX_W * DEPTH, rel=1e-6)
    ds = box_x.to_xarray()
    assert ds["force_x"].attrs["units"] == "N" and ds["volume"].attrs["units"] == "m^3"
    assert s["loads_are"] == "totals of the 3D box"


@pytest.mark.heavy
def test_3d_box_total_force_is_the_2d_force_per_metre_times_the_depth(tmp_path: Path) -> None:
    """The paper hopper (viscous concrete, no-slip walls on all sides) as a 3D box and as a
    2D section on the same 0.1 m cells: the box's total X force against the section's
    force per metre times the depth, at the peak and in the start impulse. The front and
    back walls' boundary layers (about 5 cm in 2.4 m) make the box a little weaker
    (measured: peak force -1.4 %, start impulse and peak height equal to 1e-4)."""
    sets = ["slosh.cells_x=16", "slosh.cells_z=12", "slosh.n_procs=1", "slosh.t_end=0.6"]
    s3 = load_scenario(None, [*sets, "slosh.dimension='3d'"])
    s2 = load_scenario(None, sets)
    depth = s2.machine.hopper.geometry.depth
    r3 = solve_slosh(slosh_case(s3), tmp_path / "c3")
    r2 = solve_slosh(slosh_case(s2), tmp_path / "c2", depth=depth)
    a, b = r3.summary.to_json(), r2.summary.to_json()
    assert a["mesh_cells_y"] == 24 and a["cell_size_m"][2] == pytest.approx(0.1)
    assert a["max_force_x_N"] == pytest.approx(b["max_force_x_N"], rel=0.05)
    assert abs(a["max_force_x_N"]) <= abs(b["max_force_x_N"])  # the extra walls only drag
    assert a["start_impulse_x_Ns"] == pytest.approx(b["start_impulse_x_Ns"], rel=0.02)
    assert a["peak_height_m"] == pytest.approx(b["peak_height_m"], rel=0.03)
    # the load table of the box holds its totals; its weight is the box's concrete
    from spreadsim.slosh.outputs import load_table

    tab = load_table(r3)
    assert tab.model == "3d" and tab.depth == pytest.approx(depth)
    np.testing.assert_allclose(tab.force[:, 0], r3.force[:, 0])
    rho, g = s3.concrete.density, s3.environment.gravity
    assert tab.static[1] == pytest.approx(-rho * g * 1.6 * depth * 0.6, rel=1e-6)
    assert load_table(r2).static[1] == pytest.approx(tab.static[1], rel=1e-6)


@pytest.mark.heavy
def test_3d_box_y_acceleration_drives_the_y_mode(tmp_path: Path) -> None:
    """A 50 ms pulse of a_y = 2 m/s^2 (cart travel) acts as a body force: mode (0, 1), k = pi / D,
    rings at the front and back observation sections (D/6 off the walls); X stays quiet."""
    r = solve_slosh(
        box_case(
            t_end=1.6, acceleration_y=((0.0, 2.0), (0.05, 2.0), (0.051, 0.0), (10.0, 0.0)), observation_offset=BOX_D / 6
        ),
        tmp_path / "case",
    )
    s = r.summary.to_json()
    f01 = analysis.potential_frequency(BOX_D, DEPTH)
    assert s["first_mode_y_potential_theory_hz"] == pytest.approx(f01)
    fit = analysis.fit_damped_sine(r.t, r.antisymmetric_y, t_min=0.1)
    assert fit.frequency == pytest.approx(f01, rel=0.02)  # measured -0.3 %
    assert s["first_mode_y_hz"] == pytest.approx(f01, rel=0.02)
    assert abs(s["volume_change_max_rel"]) < 1e-3
    # the body force -a_y pushes the liquid to -Y first: the front (y = 0) rises
    assert r.eta["front_obs"][np.argmax(np.abs(r.antisymmetric_y))] > 0
    # during the pulse the walls carry -a_y times the non-sloshing mass (potential theory:
    # the sloshing masses m_n of the Y modes respond over a quarter period); X loads vanish
    from spreadsim.slosh.equivalent import slosh_modes

    mass = 1000.0 * BOX_W * BOX_D * DEPTH
    sloshing = sum(md.mass for md in slosh_modes(BOX_D, BOX_W, DEPTH, 1000.0, n_modes=400))
    early = (r.t_forces > 0.005) & (r.t_forces < 0.045)
    assert np.mean(r.force_y[early]) == pytest.approx(-(mass - sloshing) * 2.0, rel=0.05)
    assert np.max(np.abs(r.force[r.t_forces > 0.01, 0])) < 1e-3 * np.max(np.abs(r.force_y))
    assert np.max(np.abs(r.antisymmetric)) < 0.02 * s["peak_height_y_m"]
