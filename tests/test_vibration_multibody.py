"""The multibody model's linearization against the analytic one (issue 6)."""

from __future__ import annotations

import json
import subprocess

import pytest

from spreadsim.lagrange.linearize import linearize
from spreadsim.linear.modes import damped_modes
from spreadsim.multibody.linearize import linearized_system

from .conftest import scenario_with

RIGID = ("multibody.beams='rigid'",)


def _frequency(modes, label: str) -> float:
    found = [modes.frequencies_hz[i] for i in modes.oscillatory if modes.labels[i] == label]
    assert len(found) == 1, f"one {label!r} mode expected in {modes.labels}"
    return float(found[0])


@pytest.mark.parametrize("condition", ["servo", "locked"])
def test_multibody_and_rigid5_linearizations_agree(condition):
    """Rigid beams, spring hanger: the X sway (servo-held or locked trolley) and the
    hopper bounce of the exudyn model and of rigid5 agree within 1 %."""
    sc = scenario_with(*RIGID)
    mb = damped_modes(linearized_system(sc, drive_condition=condition))
    an = damped_modes(linearize("rigid5", sc, drive_condition=condition))
    for label in ("sway X", "hopper bounce"):
        assert _frequency(mb, label) == pytest.approx(_frequency(an, label), rel=0.01)


@pytest.mark.heavy
def test_cli_multibody_model(tmp_path, spreadsim_cmd):
    out = tmp_path / "vib"
    cmd = spreadsim_cmd + ["vibration", "paper", "--model", "multibody", "-o", str(out), "--fast", "--set", RIGID[0]]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["model"] == "multibody"
    assert {"sway X", "sway Y", "hopper bounce"} <= set(summary["mode_labels"])
    for name in ("fig12_modes.png", "fig13_frf.png", "fig14_psd.png", "fig15_participation.png", "frequency_maps.png"):
        assert (out / name).stat().st_size > 10_000, name
    # an emptier hopper bounces faster on its hanger (sqrt(k_s / m) grows as m falls)
    low, high = summary["fill_map_range_hz"]["hopper bounce"]
    assert high > 1.5 * low
    # mode shapes for ParaView: the X sway moves the hopper most, along X
    import meshio
    import numpy as np

    pvd = out / summary["mode_shape_files"]
    files = sorted(pvd.parent.glob("mode_*.vtu"))
    assert files and pvd.read_text().count("<DataSet") == len(files)
    mesh = meshio.read(files[0])  # the lowest oscillatory mode: the X sway
    u = mesh.point_data["displacement"]
    assert np.argmax(np.linalg.norm(u, axis=1)) == len(u) - 2  # points: ..., trolley, hopper, cart
    assert abs(u[-2, 0]) == pytest.approx(1.0)


def test_multibody_energy_parts_and_effective_masses():
    """Rigid beams, servo-held trolley: the per-part matrices sum to M, K, C; the effective
    masses of all modes sum to the mass that moves in each direction (cart, beams, trolley
    and hopper; in X also the trolley wheels' spin and the trolley drive line reflected to
    the rack, which turn with the travel); the sway X mode's kinetic energy is in the
    hopper and its potential energy in the hanger (the tension of the hanger is the
    restoring stiffness of a pendulum on a spring)."""
    import numpy as np

    from spreadsim.linear.modal_energy import modal_energy
    from spreadsim.linear.modes import normal_modes
    from spreadsim.multibody.linearize import linearize_multibody
    from spreadsim.section import section_properties

    sc = scenario_with(*RIGID, "drive.y.mode='free'")
    system = linearize_multibody(sc, drive_condition="servo").system
    for parts, whole in (
        (system.mass_parts, system.M),
        (system.stiffness_parts, system.K),
        (system.damping_parts, system.C),
    ):
        assert np.abs(sum(parts.values()) - whole).max() <= 1e-10 * np.abs(whole).max()
    mach, mb = sc.machine, sc.multibody
    beams = 2 * mach.beams.material.rho * section_properties(mach.beams.section).area * mach.beams.span
    moving = mach.trolley.mass + mach.hopper.mass + beams + mach.cart.mass
    from spreadsim.section import trolley_wheel_mass

    pinion = (mb.motor_inertia * mb.gear_ratio**2 + mb.pinion_inertia) / mb.pinion_radius**2
    expected = {"X": moving + 2 * trolley_wheel_mass(sc) + pinion, "Y": moving, "Z": moving}
    normal = normal_modes(system)
    assert set(normal.effective_mass) == {"X", "Y", "Z"}
    for d, m in normal.effective_mass.items():
        assert m.sum() == pytest.approx(expected[d], rel=1e-9), d
    from spreadsim.linear.modes import damped_modes

    modes = damped_modes(system)
    energy = modal_energy(system, modes)
    k = next(i for i in modes.oscillatory if modes.labels[i] == "sway X")
    kin_names, kin = energy["kinetic"]
    pot_names, pot = energy["potential"]
    assert kin[k, kin_names.index("hopper")] / kin[k].sum() > 0.99
    assert pot[k, pot_names.index("hanger")] / pot[k].sum() > 0.95
    b = next(i for i in modes.oscillatory if modes.labels[i] == "hopper bounce")
    assert pot[b, pot_names.index("hanger")] / pot[b].sum() > 0.99


@pytest.mark.heavy
def test_flexible_mode_shapes_deform_the_beams(tmp_path_factory, tmp_path):
    """Flexible beams: the mode files carry both beam meshes; the first beam mode
    has its largest displacement on a beam vertex near mid-span, and the displacement of
    the beam's rail line equals the beam's own modal deflection of that mode."""
    import meshio
    import numpy as np

    from spreadsim.multibody.flexbody import load_flexible_beam
    from spreadsim.multibody.linearize import linearize_multibody
    from spreadsim.plot.multibody import write_mode_shapes
    from spreadsim.vibration.naming import name_modes, numbered_modes, read_mode_file_name

    from .test_multibody_helpers import scenario as small_scenario
    from .test_multibody_helpers import small_modal_file

    path, _ = small_modal_file(tmp_path_factory.getbasetemp())
    fb = load_flexible_beam(path)
    sc = small_scenario()
    lin = linearize_multibody(sc, flex=[fb, fb], drive_condition="locked")
    damped = damped_modes(lin.system)
    modes = numbered_modes(damped, name_modes(lin.system, damped.shapes, damped.kinds))
    pvd = write_mode_shapes(lin, damped.shapes, modes, tmp_path, max_modes=40)
    files = {read_mode_file_name(p.name)[0]: p for p in pvd.parent.glob("mode_*.vtu")}
    number = next(m.number for m in modes if m.number in files and damped.labels[m.column] == "beam mode")
    mesh = meshio.read(files[number])
    u = mesh.point_data["displacement"]
    n_mesh = 2 * len(fb.nodes)
    top = int(np.argmax(np.linalg.norm(u, axis=1)))
    assert top < n_mesh
    assert 0.2 * fb.span < mesh.points[top, 0] < 0.8 * fb.span
    q = lin.T @ np.real(damped.shapes[:, number - 1])
    for k in range(2):
        modal = (fb.mode_basis @ q[lin.beam_modal_index[k]]).reshape(-1, 3)
        frame = q[lin.beam_frame_index[k]][:3]
        rail = fb.rail_nodes[:, 0]
        written = u[k * len(fb.nodes) + rail]
        expected = modal[rail] + frame + np.cross(q[lin.beam_frame_index[k]][3:6], fb.nodes[rail])
        # the file is scaled to 1 m at the largest point; the shape is the beam's own
        ratio = np.abs(expected).max() / max(np.abs(written).max(), 1e-30)
        assert written * ratio == pytest.approx(expected, abs=1e-9 * np.abs(expected).max() + 1e-15)


def test_multibody_rail_and_ground_inputs_static_limits_and_state_space():
    """Displacement inputs of the multibody model (rigid beams): at 0 Hz a rail raised
    under one wheel line lifts the hopper by half of it, under both by all of it, and the
    frame rails (ground) raised under the cart wheels lift the whole machine; the rate
    terms (contact damping) make the response at 20 Hz differ from the spring-only one;
    the state-space export with rate inputs reproduces the second-order FRF."""
    import dataclasses

    import numpy as np

    from spreadsim.linear.frf import frequency_response
    from spreadsim.linear.statespace import state_space
    from spreadsim.multibody.linearize import linearize_multibody

    sc = scenario_with(*RIGID)
    system = linearize_multibody(sc, parts=False).system
    f = np.array([1e-5, 2.0, 20.0])
    H = frequency_response(system, f)
    o = system.outputs.index("hopper_z")
    left, right, ground = (system.inputs.index(u) for u in ("r_left", "r_right", "ground_z"))
    assert H[0, o, left].real == pytest.approx(0.5, abs=1e-6)
    assert H[0, o, right].real == pytest.approx(0.5, abs=1e-6)
    assert H[0, o, ground].real == pytest.approx(1.0, abs=1e-6)
    assert abs(H[0, system.outputs.index("hopper_x"), ground]) < 1e-6
    springs_only = frequency_response(dataclasses.replace(system, Bv=np.zeros_like(system.Bv)), f)
    assert abs(H[2, o, ground] - springs_only[2, o, ground]) > 1e-3 * abs(H[2, o, ground])
    ss = state_space(system)
    s = 2j * np.pi * f
    H_ss = np.array([ss.C @ np.linalg.solve(si * np.eye(ss.A.shape[0]) - ss.A, ss.B) + ss.D for si in s])
    k = list(ss.inputs).index("ground_z_dot")
    assert H_ss[:, o, k] * s == pytest.approx(H[:, o, ground], rel=1e-7)
