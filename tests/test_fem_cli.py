"""``spreadsim beam``: outputs, summary, moving load, modal-file round trip, bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from spreadsim.errors import SpreadsimError
from spreadsim.fem import timoshenko
from spreadsim.fem.modalfile import OPTIONAL, REQUIRED, read_modal_file, write_modal_file
from spreadsim.fem.moving_load import fryba_daf
from spreadsim.results import is_complete
from spreadsim.scenario import Material, Section

CMD = [sys.executable, "-m", "spreadsim", "beam", "paper"]
SPEED = 40.0  # m/s: alpha = v / (2 f1 L) ~ 0.09, an amplification well above the test tolerances


def run(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(CMD + list(args), capture_output=True, text=True, timeout=timeout)


def run_in_process(capsys, *args: str) -> tuple[int, str]:
    """The same command line through ``spreadsim.cli.main`` (no interpreter start-up)."""
    from spreadsim.cli import main

    code = main(["beam", "paper", *args])
    return code, capsys.readouterr().err


@pytest.fixture(scope="module")
def out(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("beam") / "out"
    res = run("--fast", "-o", str(folder), "--moving-load", str(SPEED), "--set", "machine.beams.damping_ratio=0.0")
    assert res.returncode == 0, res.stderr
    assert "DOFs" in res.stdout and "DAF" in res.stdout
    return folder


@pytest.mark.heavy
def test_outputs_written(out):
    assert is_complete(out)
    summary = json.loads((out / "summary.json").read_text())
    n = len(summary["frequencies_hz"])
    assert n == 10 and len(summary["mode_classes"]) == n
    assert sorted(p.name for p in (out / "modes").glob("*.vtu")) == [f"mode_{k:02d}.vtu" for k in range(1, n + 1)]
    for png in ("modes.png", "moving_load.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert summary["n_dofs"] > 5000 and summary["timing_s"]["modal"] > 0
    assert abs(summary["mesh_volume_relative_error"]) < 1e-9


def test_summary_physics(out):
    """The coarse (--fast) mesh still lands within 1 % of the composite-section Timoshenko
    values; the reduced model within 0.5 % of the full one."""
    s = json.loads((out / "summary.json").read_text())
    first = s["first_frequency_by_class_hz"]
    assert first["vertical_bending"] == pytest.approx(s["analytic_ss_hz"]["vertical_bending_1_hz"], rel=0.01)
    assert first["lateral_bending"] == pytest.approx(s["analytic_ss_hz"]["lateral_bending_1_hz"], rel=0.02)
    assert s["craig_bampton"]["max_relative_error_first_10"] < 0.005
    # the 1D Timoshenko/Vlasov cross-check of the same section
    one_d = dict(zip(reversed(s["timoshenko_1d_classes"]), reversed(s["timoshenko_1d_hz"])))  # first of each class
    assert first["vertical_bending"] == pytest.approx(one_d["vertical_bending"], rel=0.01)
    assert first["lateral_bending"] == pytest.approx(one_d["lateral_bending"], rel=0.02)
    assert first["torsion"] == pytest.approx(one_d["torsion"], rel=0.03)
    # SS first bending modes carry 8/pi^2 of the beam mass in their direction
    kv = s["mode_classes"].index("vertical_bending")
    assert s["effective_mass_kg"]["z"][kv] / s["beam_mass_kg"] == pytest.approx(8 / np.pi**2, rel=0.03)


def test_vtu_files_hold_the_mode_shapes(out):
    import meshio

    data = read_modal_file(out / "beam_modal.npz")
    mesh = meshio.read(out / "mesh.vtu")
    assert np.array_equal(mesh.points, data["nodes"]) and np.array_equal(
        mesh.cells_dict["hexahedron"], data["elements"]
    )
    m3 = meshio.read(out / "modes" / "mode_03.vtu")
    assert np.allclose(m3.point_data["displacement"], data["mode_shapes"][:, :, 2])
    import xml.etree.ElementTree as ET

    sets = ET.parse(out / "modes" / "modes.pvd").getroot().iter("DataSet")
    listed = {d.get("file"): float(d.get("timestep")) for d in sets}
    assert listed["mode_03.vtu"] == pytest.approx(data["frequencies_hz"][2], rel=1e-8)
    assert len(listed) == len(data["frequencies_hz"])


def test_moving_load_csv_and_daf(out):
    s = json.loads((out / "summary.json").read_text())
    with open(out / "moving_load.csv") as fh:
        assert fh.readline().strip() == "t_s,w_mid_m,w_static_mid_m"
    t, w, ws = np.loadtxt(out / "moving_load.csv", delimiter=",", skiprows=1).T
    assert s["moving_load_daf"] == pytest.approx(w.max() / ws.max(), rel=1e-6)
    assert t[-1] == pytest.approx(8.0 / SPEED)
    # static mid-span deflection under the trolley weight: bending + shear of the composite section
    P = 2000 * 9.80665
    assert s["moving_load_force_n"] == pytest.approx(P)
    bp = timoshenko.beam_properties(Section(), Material())
    assert ws.max() == pytest.approx(timoshenko.ss_midspan_deflection(P, 8.0, bp.E, bp.I_yy, bp.kGA_z), rel=0.02)
    f1 = s["first_frequency_by_class_hz"]["vertical_bending"]
    fryba = fryba_daf(SPEED, 8.0, 2 * np.pi * f1)
    assert s["moving_load_daf_fryba_undamped"] == pytest.approx(fryba, rel=1e-9)
    # the shear-flexible I-beam amplifies a little less than Euler-Bernoulli (Fryba)
    assert s["moving_load_daf"] == pytest.approx(fryba, rel=0.02)
    assert s["moving_load_daf"] > 1.03


def test_rail_line_shapes_match_the_1d_beam(out):
    """The 3D model's first vertical mode on the rail line (file entry rail_line_shapes,
    mass-normalized) against the 1D Timoshenko beam's, point by point (2 % of the peak)."""
    from spreadsim.scenario import load_scenario

    d = read_modal_file(out / "beam_modal.npz")
    k = list(d["mode_classes"]).index("vertical_bending")
    x1, _, u1, cls1 = timoshenko.rail_line_modes(load_scenario(None).machine.beams, 6)
    w1 = u1[:, 2, cls1.index("vertical_bending")]
    w3 = d["rail_line_shapes"][:, 2, k]
    w1 = np.interp(d["rail_line_x"], x1, w1) * np.sign(w3 @ np.interp(d["rail_line_x"], x1, w1))
    assert np.abs(w3 - w1).max() < 0.02 * np.abs(w1).max()


def test_modal_file_round_trip(out, tmp_path):
    data = read_modal_file(out / "beam_modal.npz")
    assert set(REQUIRED) | set(OPTIONAL) <= set(data)
    again = read_modal_file(write_modal_file(tmp_path / "copy.npz", data))
    assert set(again) == set(data)
    for key, value in data.items():
        if isinstance(value, dict):
            assert again[key] == value, key
        else:
            assert again[key].dtype == value.dtype and np.array_equal(again[key], value), key
    # readable without spreadsim or pickle
    with np.load(out / "beam_modal.npz", allow_pickle=False) as z:
        assert str(z["format"]) == "spreadsim-modal" and json.loads(str(z["units"]))["length"] == "m"
    # a broken file is refused with the entry's name
    broken = dict(data)
    del broken["reduced_mass"]
    with pytest.raises(SpreadsimError, match="reduced_mass"):
        write_modal_file(tmp_path / "broken.npz", broken)
    bad = dict(data, cb_shapes=data["cb_shapes"][:, :, :-1])
    with pytest.raises(SpreadsimError, match="cb_shapes"):
        write_modal_file(tmp_path / "bad.npz", bad)
    bad = dict(data, cb_modal_stress=data["cb_modal_stress"][:-1])
    with pytest.raises(SpreadsimError, match="cb_modal_stress"):
        write_modal_file(tmp_path / "bad.npz", bad)
    # an optional entry may be absent
    lean = {k: v for k, v in data.items() if k != "cb_modal_stress"}
    assert "cb_modal_stress" not in read_modal_file(write_modal_file(tmp_path / "lean.npz", lean))


def test_modal_file_reduced_model_is_consistent(out):
    """The file alone rebuilds the supported frequencies: drop the support DOFs named in
    boundary_labels from the reduced K and M."""
    import scipy.linalg as sla

    d = read_modal_file(out / "beam_modal.npz")
    labels = list(d["boundary_labels"])
    drop = {"left.ux", "left.uy", "left.uz", "left.rx", "right.uy", "right.uz", "right.rx"}
    keep = [k for k in range(d["reduced_stiffness"].shape[0]) if k >= len(labels) or labels[k] not in drop]
    w2 = sla.eigh(d["reduced_stiffness"][np.ix_(keep, keep)], d["reduced_mass"][np.ix_(keep, keep)], eigvals_only=True)
    f = np.sqrt(np.abs(w2[:10])) / (2 * np.pi)
    assert np.allclose(f, d["frequencies_hz"][:10], rtol=0.005)
    assert d["modal_stress"].shape == (d["elements"].shape[0], 6, len(d["frequencies_hz"]))
    # stress recovery from the file: 10 kN on the mid-span rail station, bending stress of
    # the bottom flange next to mid-span = M (z_c - z) / I (beam theory, 3 %)
    k = labels.index("rail09.uz")
    assert abs(d["interface_coords"][list(d["interface_names"]).index("rail09"), 0] - 4.0) < 1e-9
    q = np.zeros(d["reduced_stiffness"].shape[0])
    f = np.zeros_like(q)
    f[k] = -1.0e4
    q[keep] = np.linalg.solve(d["reduced_stiffness"][np.ix_(keep, keep)], f[keep])
    sxx = d["cb_modal_stress"][:, 0, :] @ q
    centre = d["nodes"][d["elements"]].mean(axis=1)
    flange = np.flatnonzero(
        (d["element_part"] == list(d["part_names"]).index("bottom_flange")) & (np.abs(centre[:, 0] - 4.0) < 0.5)
    )
    bp = timoshenko.beam_properties(Section(), Material())
    moment = 1.0e4 * np.minimum(centre[flange, 0], 8.0 - centre[flange, 0]) / 2
    expected = moment * (bp.props.centroid_z - centre[flange, 2]) / bp.I_yy
    assert np.mean(sxx[flange]) == pytest.approx(np.mean(expected), rel=0.03)


@pytest.mark.parametrize(
    ("sets", "key"),
    [
        (["machine.beams.section.web_thickness=0.3"], "web_thickness"),
        (["machine.beams.section.flange_thickness=-0.02"], "flange_thickness"),
        (["machine.beams.section.flange_thickness=0.3"], "flange_thickness"),
        (["machine.beams.section.rail_offset=0.2"], "rail_offset"),
        (["machine.beams.mesh.elements_along=0"], "elements_along"),
    ],
)
def test_impossible_sections_refused(tmp_path, capsys, sets, key):
    args = [a for s in sets for a in ("--set", s)]
    code, err = run_in_process(capsys, "-o", str(tmp_path / "o"), *args)
    assert code == 2 and key in err and err.count("\n") == 1
    assert not (tmp_path / "o").exists()


def test_mesh_too_large_refused_with_estimate(tmp_path, capsys):
    code, err = run_in_process(
        capsys,
        "-o",
        str(tmp_path / "o"),
        "--set",
        "machine.beams.mesh.elements_along=4000",
        "--set",
        "machine.beams.mesh.flange_elements_width=100",
        "--set",
        "machine.beams.mesh.web_elements_height=100",
        "--set",
        "machine.beams.mesh.thickness_elements=4",
        "--allow-large",  # past the work limit, the memory of the machine still refuses it
    )
    assert code == 2, err
    assert "machine.beams.mesh" in err and "DOFs" in err and "GiB" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("args", "key"),
    [
        (["--moving-load", "-3"], "--moving-load"),
        (["--moving-load", "5", "--set", "machine.beams.support=free_free"], "support"),
        (
            ["--set", "machine.beams.interface_stations=500", "--set", "machine.beams.mesh.elements_along=40"],
            "interface_stations",
        ),
    ],
)
def test_bad_beam_options_refused(tmp_path, capsys, args, key):
    code, err = run_in_process(capsys, "--fast", "-o", str(tmp_path / "o"), *args)
    assert code == 2 and key in err, err
    assert not (tmp_path / "o").exists()
