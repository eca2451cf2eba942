"""The machine in motion (animation, all-part VTU series) and the beam stress field at the worst instant."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from spreadsim.multibody.flexbody import von_mises
from spreadsim.multibody.scene import PART_IDS, ConcreteSurface, MachineMotion, frame_indices, nice_scale

from .test_multibody_helpers import scenario, small_modal_file
from .test_slosh_fields import nonwhite_share


def test_von_mises_of_known_stress_states() -> None:
    s = 123.0e6
    voigt = np.array(
        [
            [s, 0, 0, 0, 0, 0],  # uniaxial: sigma
            [0, 0, -s, 0, 0, 0],  # uniaxial compression along z: |sigma|
            [0, 0, 0, 0, 0, s],  # pure shear tau_xy: sqrt(3) tau
            [s, s, s, 0, 0, 0],  # hydrostatic: 0
            [s, -s, 0, 0, 0, 0],  # biaxial opposite (= shear s rotated 45 deg): sqrt(3) s
        ]
    )
    assert von_mises(voigt) == pytest.approx([s, s, np.sqrt(3) * s, 0.0, np.sqrt(3) * s], rel=1e-12, abs=1e-3)


def test_frames_and_scale_factors() -> None:
    assert list(frame_indices(251, 60)) == sorted(set(frame_indices(251, 60)))
    assert len(frame_indices(251, 60)) == 60 and frame_indices(251, 60)[-1] == 250
    assert list(frame_indices(5, 60)) == [0, 1, 2, 3, 4]
    assert [nice_scale(v) for v in (0.5, 1.0, 3.0, 19.9, 230.0, 5000.0)] == [1.0, 1.0, 2.0, 10.0, 200.0, 5000.0]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A 1.6 s multibody run of the small beam (the trolley starts its move at 0.5 s) and a
    synthetic tilted concrete surface."""
    from spreadsim.stages.multibody import multibody_results

    path, _ = small_modal_file(tmp_path_factory.getbasetemp())
    s = scenario(f'multibody.modal_file="{path}"', "simulation.t_end=1.6", "simulation.output_dt=0.02")
    results, flex = multibody_results(s, tmp_path_factory.mktemp("mb"), coupling="none")
    x = (np.arange(20) + 0.5) / 20 * s.machine.hopper.geometry.width
    t = np.array([0.0, 0.5, 1.0])
    height = s.machine.hopper.geometry.fill_height + 0.1 * np.outer([0.0, 1.0, -1.0], (x - x.mean()) / x.mean())
    surface = ConcreteSurface(t=t, x=x, height=height, loading="initial_velocity")
    return s, results, flex, surface


@pytest.mark.heavy
def test_stress_field_at_the_worst_instant_has_the_summary_maximum(run, tmp_path) -> None:
    import meshio

    from spreadsim.multibody.stress import stress_at_worst_instant, stress_field, write_stress_vtu
    from spreadsim.plot.stress import stress_figure

    s, results, flex, _ = run
    st = stress_at_worst_instant(flex, results.dataset)
    summary = results.summary.to_json()
    assert st.max_von_mises == pytest.approx(summary["max_stress_Pa"], rel=1e-12)
    assert float(np.max(np.concatenate(st.von_mises))) == pytest.approx(summary["max_stress_Pa"], rel=1e-12)
    assert st.time == pytest.approx(summary["stress"]["time_s"]) and st.element == summary["stress"]["element"]
    assert ("left", "right")[st.beam] == summary["stress"]["beam"]
    assert st.utilization == pytest.approx(summary["stress"]["utilization"], rel=1e-12)
    # linear in q: twice the coordinates, twice the stress
    sigma, vm = stress_field(flex[0], 2.0 * st.q[0])
    assert sigma == pytest.approx(2.0 * st.sigma[0]) and vm == pytest.approx(2.0 * st.von_mises[0])
    motion = MachineMotion(s, results.dataset, flex)
    vtu = write_stress_vtu(st, flex, motion.beam_offset, tmp_path / "stress_worst.vtu")
    mesh = meshio.read(vtu)
    assert len(mesh.points) == sum(len(fb.nodes) for fb in flex)
    vm_cells = mesh.cell_data["von_mises"][0]
    assert len(vm_cells) == sum(len(fb.elements) for fb in flex)
    assert float(vm_cells.max()) == pytest.approx(summary["max_stress_Pa"], rel=1e-12)
    png = stress_figure(st, flex, tmp_path / "stress.png")
    assert nonwhite_share(png) > 0.2


def test_worst_instant_is_the_largest_stress_of_every_sample(run) -> None:
    """The worst instant against a sample-by-sample search through :func:`stress_field`
    (a second route through the recovery, one sample at a time)."""
    from spreadsim.multibody.stress import stress_at_worst_instant, stress_field

    _, results, flex, _ = run
    ds = results.dataset
    st = stress_at_worst_instant(flex, ds)
    peaks = [
        (float(np.max(stress_field(fb, ds[f"beam{k}_q"].values[i])[1])), i, k)
        for k, fb in enumerate(flex)
        for i in range(ds.sizes["t"])
    ]
    worst, i, k = max(peaks)
    assert st.max_von_mises == pytest.approx(worst, rel=1e-12)
    assert (st.index, st.beam) == (i, k)


def test_recovered_stresses_carry_the_statics_bending_moment(run) -> None:
    """A static load on the reduced beam: the bending moment the recovered element stresses
    carry through a cross-section, sum(sigma_xx dA (z_c - z)), equals the statics moment
    P x / 2 of a simply supported beam under a mid-span load P, and their axial resultant is
    small (Euler-Bernoulli statics; the torsion and warping of the eccentric rail load are
    self-equilibrated and add no moment). 3 %: element-centroid stresses of the coarse
    test mesh, Craig-Bampton basis (measured 2.1 % at L/4, 0.8 % at 3L/8)."""
    from spreadsim.section import section_properties

    s, _, flex, _ = run
    fb = flex[0]
    span = s.machine.beams.span
    props = section_properties(s.machine.beams.section)
    x_nodes = fb.nodes[:, 0]
    top = np.isclose(fb.nodes[:, 2], fb.nodes[:, 2].max())
    mid = np.isclose(x_nodes, x_nodes[np.argmin(np.abs(x_nodes - span / 2))])
    loaded = np.flatnonzero(top & mid)
    load = 1.0e4
    f = np.zeros(fb.mode_basis.shape[0])
    f[3 * loaded + 2] = -load / len(loaded)
    q = np.linalg.solve(fb.K, fb.mode_basis.T @ f)
    sigma_xx = np.einsum("eiq,q->ei", fb.cb_stress, q)[:, 0]
    corners = fb.nodes[fb.elements]
    centre = corners.mean(axis=1)
    size = corners.max(axis=1) - corners.min(axis=1)
    area = size[:, 1] * size[:, 2]
    columns = np.unique(np.round(centre[:, 0], 9))
    for x_target in (span / 4, 3 * span / 8):
        x = columns[np.argmin(np.abs(columns - x_target))]
        cut = np.isclose(centre[:, 0], x)
        assert area[cut].sum() == pytest.approx(props.area, rel=1e-9)
        moment = float(np.sum(sigma_xx[cut] * area[cut] * (props.centroid_z - centre[cut, 2])))
        assert moment == pytest.approx(load * x / 2, rel=0.03)
        axial = float(np.sum(sigma_xx[cut] * area[cut]))
        assert abs(axial) < 0.1 * moment / s.machine.beams.section.height


def test_vtu_series_holds_every_part(run, tmp_path) -> None:
    import meshio

    from spreadsim.plot.multibody import write_vtu_series

    s, results, flex, surface = run
    motion = MachineMotion(s, results.dataset, flex, surface, max_frames=12)
    pvd = write_vtu_series(motion, tmp_path / "vtu")
    files = sorted(pvd.parent.glob("machine_*.vtu"))
    assert len(files) == len(motion.frames) == 12
    assert pvd.read_text().count("<DataSet") == 12
    i = int(motion.frames[-1])
    mesh = meshio.read(files[-1])
    n_cols = len(surface.x)
    n_beam_pts = sum(len(fb.nodes) for fb in flex)
    # beams, trolley box 8 + wheels 4, hopper box 8, hanger 2, concrete 4 rows of column faces, cart 4 + wheels 4, rails 4
    assert len(mesh.points) == n_beam_pts + 8 + 4 + 8 + 2 + 4 * (n_cols + 1) + 4 + 4 + 4
    blocks = {c.type: len(c.data) for c in mesh.cells}
    assert blocks == {"hexahedron": sum(len(fb.elements) for fb in flex) + 2 + n_cols, "line": 5, "vertex": 8}
    parts = np.concatenate(mesh.cell_data["part"])
    assert set(parts.tolist()) == set(PART_IDS.values())
    # the beams true to scale: mesh + frame offset + the cart's and their own displacement
    u = motion.elastic(0, i)
    cart = np.array([0.0, results.dataset["cart_y"].values[i] - s.initial.y, results.dataset["cart_z"].values[i]])
    assert mesh.points[: len(flex[0].nodes)] == pytest.approx(
        flex[0].nodes + motion.beam_offset[0] + cart + u, abs=1e-9
    )
    assert mesh.point_data["elastic_displacement"][: len(u)] == pytest.approx(u)
    vm = np.concatenate(mesh.cell_data["von_mises"])
    beam = np.isin(parts, [PART_IDS["beam left"], PART_IDS["beam right"]])
    assert np.all(np.isfinite(vm[beam])) and np.all(np.isnan(vm[~beam]))
    # the trolley where the run has it
    trolley = mesh.cells_dict["hexahedron"][parts[: blocks["hexahedron"]] == PART_IDS["trolley"]][0]
    ds = results.dataset
    pitch = ds["trolley_pitch"].values[i]  # the box centre is 0.15 m above the trolley's reference point
    assert mesh.points[trolley].mean(axis=0) == pytest.approx(
        [ds["trolley_x"].values[i] + 0.15 * pitch, ds["trolley_y"].values[i], ds["trolley_z"].values[i] + 0.15],
        abs=1e-5,
    )


def test_drawing_scales_the_small_displacements_only(run) -> None:
    s, results, flex, surface = run
    motion = MachineMotion(s, results.dataset, flex, surface)
    assert motion.scale >= 10.0 and motion.scale * motion.largest_small_displacement() <= 0.06 * 10.0
    i = int(motion.frames[-1])
    true, big = motion.sketch(i, scale=1.0), motion.sketch(i, scale=50.0)
    rest = motion.sketch(i, scale=0.0)
    # beam deformation x 50; travel of the trolley and the hopper's sway unchanged
    top = (true.lines["beam left"][0] - rest.lines["beam left"][0])[:, 2]
    assert (big.lines["beam left"][0] - rest.lines["beam left"][0])[:, 2] == pytest.approx(
        50.0 * top, rel=1e-9, abs=1e-12
    )
    assert np.abs(top).max() > 1e-5
    centre = [np.mean(sk.lines["hopper"][0][[0, 1, 2, 3, 5, 6, 7, 8]], axis=0) for sk in (true, big)]  # box corners
    x_hopper = results.dataset["hopper_x"].values[i]
    assert centre[0] == pytest.approx(
        np.array([x_hopper, results.dataset["hopper_y"].values[i], results.dataset["hopper_z"].values[i]]), abs=1e-9
    )
    # drawn 50 times tilted, the trolley carries the suspension point (h below it) along by h (50 - 1) pitch
    pitch = results.dataset["trolley_pitch"].values[i]
    assert abs(pitch) > 1e-5
    assert centre[1][0] == pytest.approx(x_hopper - s.machine.trolley.suspension_offset * 49.0 * pitch, abs=1e-5)
    # the concrete of the CFD snapshot nearest the sample, in the hopper (floor at its bottom)
    heights, t_cfd = surface.at(float(motion.t[i]))
    assert t_cfd == 1.0 and motion.t[i] > 1.0
    w, d, h = motion.hopper_size
    upright = motion.concrete_outline(i, np.zeros(3), np.eye(3))
    assert upright[:2, 2] == pytest.approx([-0.5 * h, -0.5 * h]) and upright[:, 1] == pytest.approx(-0.5 * d)
    assert upright[3:-2, 2][::-1] == pytest.approx(heights - 0.5 * h)  # the surface, right to left
    assert upright[:, 0].min() == pytest.approx(-0.5 * w) and upright[:, 0].max() == pytest.approx(0.5 * w)
    # in the drawing: the same outline, turned with the hanger (a rigid motion keeps the distances)
    outline = true.lines["concrete"][0]
    assert np.linalg.norm(outline[:, None] - outline[None], axis=2) == pytest.approx(
        np.linalg.norm(upright[:, None] - upright[None], axis=2), abs=1e-9
    )


@pytest.mark.heavy
def test_animation_frames_show_the_machine_and_print_the_scale(run, tmp_path) -> None:
    from PIL import Image

    from spreadsim.plot.machine_motion import _concrete_text, _Frames, _plt
    from spreadsim.plot.multibody import write_machine_outputs

    s, results, flex, surface = run
    info = write_machine_outputs(s, results.dataset, flex, tmp_path, surface)
    assert set(info["files"]) == {"machine.gif", "vtu/machine.pvd", "stress.png", "vtu/stress_worst.vtu"}
    assert info["stress_max_Pa"] == pytest.approx(results.summary.max_stress_Pa, rel=1e-12)
    gif = Image.open(tmp_path / "machine.gif")
    assert gif.n_frames == info["frames"] == len(frame_indices(len(results.dataset["t"])))
    gif.seek(0)
    a = np.asarray(gif.convert("RGB"), dtype=float)
    gif.seek(gif.n_frames - 1)
    b = np.asarray(gif.convert("RGB"), dtype=float)
    assert np.mean(a.min(axis=2) < 240) > 0.05 and np.mean(b.min(axis=2) < 240) > 0.05
    assert np.mean(np.abs(a - b).max(axis=2) > 30) > 0.002  # the machine moved (and the clock)
    motion = MachineMotion(s, results.dataset, flex, surface)
    frames = _Frames(motion, _plt(), 50, [int(motion.frames[-1])])
    texts = [t.get_text() for t in frames.fig.texts]
    frames.close()
    assert any(f"× {motion.scale:g}" in t for t in texts)
    assert "not this move" in _concrete_text(motion, int(motion.frames[-1]))
    assert "record ends at 1 s" in _concrete_text(motion, int(motion.frames[-1]))


def test_the_multibody_stage_takes_the_slosh_surface_as_an_artifact(run, tmp_path) -> None:
    import xarray as xr

    from spreadsim.artifacts import ARTIFACT_DESCRIPTIONS, StageInputs
    from spreadsim.chain.registry import stage_by_name
    from spreadsim.stages.multibody import concrete_surface_of

    s, _, _, surface = run
    assert stage_by_name("slosh").produces["netcdf"] == "slosh.nc" and "slosh.netcdf" in ARTIFACT_DESCRIPTIONS
    assert "slosh" in stage_by_name("multibody").uses
    assert concrete_surface_of(s, StageInputs()) is None
    fill = s.machine.hopper.geometry.fill_height
    nc = tmp_path / "slosh.nc"
    xr.Dataset(
        {"eta_profile": (("t_field", "x"), surface.height - fill)}, coords={"t_field": surface.t, "x": surface.x}
    ).to_netcdf(nc, engine="h5netcdf")
    (tmp_path / "summary.json").write_text(json.dumps({"loading": "acceleration"}))
    inputs = StageInputs.from_paths({"slosh.netcdf": nc, "slosh.summary": tmp_path / "summary.json"})
    got = concrete_surface_of(s, inputs)
    assert got is not None and got.follows_move
    assert got.height == pytest.approx(surface.height) and got.x == pytest.approx(surface.x)
    assert set(inputs.used) == {"slosh.netcdf", "slosh.summary"}  # the cache keys on both


def test_rigid_beams_still_make_an_animation_and_parts(tmp_path) -> None:
    from spreadsim.stages.multibody import multibody_results

    s = scenario("multibody.beams='rigid'", "simulation.t_end=0.4", "simulation.output_dt=0.02")
    results, flex = multibody_results(s, tmp_path, coupling="none")
    assert flex is None
    motion = MachineMotion(s, results.dataset, None)
    points, cells, cell_data, _ = motion.mesh(int(motion.frames[-1]))
    assert {c for c, _ in cells} == {"hexahedron", "line", "vertex"}
    assert PART_IDS["beam left"] not in np.concatenate(cell_data["part"])
    from spreadsim.plot.multibody import write_machine_outputs

    info = write_machine_outputs(s, results.dataset, None, tmp_path)
    assert info["files"] == ["machine.gif", "vtu/machine.pvd"] and "stress_max_Pa" not in info
    assert Path(tmp_path / "machine.gif").stat().st_size > 10_000
