"""Modes named from where their energy is, the table of modes, tracked frequency maps of
the multibody model, and the mode shapes drawn on the machine (Figs. 9, 11, 12)."""

from __future__ import annotations

import numpy as np
import pytest

from spreadsim.lagrange.linearize import linearize
from spreadsim.linear.frequency_map import frequency_map
from spreadsim.linear.modes import damped_modes, normal_modes
from spreadsim.multibody.flexbody import load_flexible_beam
from spreadsim.multibody.linearize import linearize_multibody
from spreadsim.multibody.shapes import MultibodyShapes
from spreadsim.vibration.naming import match_normal_modes, mode_table, name_modes, unique_names
from spreadsim.vibration.sketch import analytic_sketch

from .conftest import scenario_with
from .test_multibody_helpers import scenario as small_scenario
from .test_multibody_helpers import small_modal_file


@pytest.fixture(scope="module")
def flexible(tmp_path_factory):
    """The small flexible-beam multibody model, servo-held, with its per-part matrices."""
    path, _ = small_modal_file(tmp_path_factory.getbasetemp())
    fb = load_flexible_beam(path)
    sc = small_scenario()
    lin = linearize_multibody(sc, flex=[fb, fb], drive_condition="servo")
    return sc, [fb, fb], lin


def _named(modes, names, label):
    found = [names.names[i] for i in modes.oscillatory if modes.labels[i] == label]
    assert len(found) == 1, (label, modes.labels)
    return found[0]


def test_unique_names_number_the_repeats_only():
    assert unique_names(["a", "b", "a", "a"]) == ("a", "b", "a (2)", "a (3)")


def test_paper_multibody_model_names_its_modes_by_their_energy():
    """Rigid beams, spring hanger: the pendulum modes are the hopper's sway, the hanger
    mode its bounce; every name is unique; the kinetic energy of the sway X is in the
    hopper and its potential energy in the hanger."""
    sc = scenario_with("multibody.beams='rigid'")
    system = linearize_multibody(sc, drive_condition="servo").system
    modes = damped_modes(system)
    names = name_modes(system, modes.shapes, modes.kinds)
    assert _named(modes, names, "sway X") == "hopper sway X"
    assert _named(modes, names, "hopper bounce") == "hopper bounce Z"
    assert len(set(names.names)) == len(names.names)
    k = next(i for i in modes.oscillatory if modes.labels[i] == "sway X")
    assert names.kinetic_part[k] == "hopper" and names.potential_part[k] == "hanger"


def test_analytic_models_name_the_same_modes_alike():
    for model in ("rigid5", "flex7"):
        system = linearize(model, scenario_with())
        modes = damped_modes(system)
        names = name_modes(system, modes.shapes, modes.kinds)
        assert _named(modes, names, "sway X") == "hopper sway X", model
        assert _named(modes, names, "sway Y") == "hopper sway Y", model  # the pendulum, though the trolley moves most
        assert _named(modes, names, "hopper bounce") == "hopper bounce Z", model
    assert "trolley roll" in name_modes(system, modes.shapes, modes.kinds).names  # flex7


@pytest.mark.heavy
def test_flexible_beam_modes_are_named_by_their_fe_class(flexible):
    """The beams' deformation projected on the FE modes names them: a mode whose energy is
    in the beams is 'beams <class> <order>, in phase|anti-phase' or one beam's; the
    table of modes gives each damped mode its undamped twin's effective masses."""
    sc, _, lin = flexible
    shapes = MultibodyShapes(lin, sc)
    modes = damped_modes(lin.system)
    names = name_modes(lin.system, modes.shapes, modes.kinds, shapes.describe)
    beam = [names.names[i] for i in modes.oscillatory if modes.labels[i] == "beam mode"]
    assert beam and all(n.startswith(("beams ", "beam left ", "beam right ", "cart ")) for n in beam), beam
    assert any(("bending Z" in n or "bending Y" in n or "torsion" in n) for n in beam)
    assert _named(modes, names, "sway X") == "hopper sway X"
    normal = normal_modes(lin.system)
    rows = mode_table(lin.system, modes, normal, names, band_hz=30.0)
    assert [r["mode"] for r in rows] == list(range(1, len(rows) + 1))
    index, mac = match_normal_modes(lin.system, modes, normal)
    low = [i for i in modes.oscillatory if modes.frequencies_hz[i] <= 30.0]
    assert np.all(mac[low] > 0.9)  # light damping in the band: each mode has its undamped twin
    total_x = sum(r["effective_mass_X_kg"] or 0.0 for r in rows)
    assert total_x == pytest.approx(float(normal.effective_mass["X"][np.unique(index[index >= 0])].sum()))


def test_multibody_maps_keep_their_coordinates_and_follow_the_modes(flexible):
    """The kept independent coordinates are the same at every trolley position (tie-break
    of the constraint elimination), so the map's tracks are one mode each: the sway X
    stays the sway X everywhere, named after the operating point."""
    sc, flex, lin = flexible
    ref_modes = normal_modes(lin.system)
    ref_names = name_modes(lin.system, ref_modes.shapes, describe=MultibodyShapes(lin, sc).describe).names
    x0 = lin.system.operating_point["x"]
    positions = np.linspace(*sc.travel_range, 4)
    systems = {}

    def at(x):
        systems[x] = linearize_multibody(sc, x=x, flex=flex, drive_condition="servo", parts=False).system
        return systems[x]

    m = frequency_map(at, positions, "position", "m", (ref_modes.shapes, lin.system.M, ref_names), x0)
    assert len({s.coordinates for s in systems.values()}) == 1
    names = list(m["position_track_name"].values)
    assert len(set(names)) == len(names)
    j = names.index("hopper sway X")
    f = m["natural_frequency"].values[:, j]
    assert np.ptp(f) < 0.02 * f.mean()  # the held pendulum does not care where the trolley is
    assert m["position_tracking_mac"].values[1:, j].min() > 0.95


def test_mode_shapes_on_the_machine(flexible, tmp_path):
    """The sway X moves the hopper along X more than anything else moves; the machine
    picture and a mode figure are drawn (not empty)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from spreadsim.plot.machine import draw_machine, machine_figure

    sc, _, lin = flexible
    shapes = MultibodyShapes(lin, sc)
    modes = damped_modes(lin.system)
    k = next(i for i in modes.oscillatory if modes.labels[i] == "sway X")
    disp = shapes.displacement(modes.shapes[:, k])
    hopper = disp["hopper"][0]
    largest = max(float(np.abs(d).max()) for polys in disp.values() for d in polys)
    assert abs(hopper[0, 0]) == pytest.approx(largest)
    assert np.abs(hopper[:, 1:]).max() < 0.05 * largest
    assert set(shapes.sketch.lines) >= {
        "beam left",
        "beam right",
        "trolley",
        "hanger",
        "hopper",
        "cart (supporting beams)",
    }
    png = machine_figure(shapes.sketch, tmp_path / "machine.png", plt)
    assert png.stat().st_size > 20_000
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    scale = draw_machine(ax, shapes.sketch, modes.shapes[:, k])
    assert scale > 0
    fig.savefig(tmp_path / "mode.png")
    plt.close(fig)
    assert (tmp_path / "mode.png").stat().st_size > 10_000


def test_analytic_sketch_moves_the_hopper_with_the_outputs():
    system = linearize("flex7", scenario_with())
    modes = damped_modes(system)
    sketch = analytic_sketch(system, scenario_with())
    k = next(i for i in modes.oscillatory if modes.labels[i] == "beam bounce")
    disp = sketch.displacement(modes.shapes[:, k])
    # the trolley bounces on the beams: the beams' rail line deflects most under it
    top = disp["beam left"][0][:, 2]
    assert abs(top).argmax() == pytest.approx(len(top) // 2, abs=1)
    assert np.all(np.abs(disp["frame rails"][0]) == 0)


@pytest.mark.heavy
def test_one_number_and_one_name_per_mode_in_every_file(tmp_path_factory, tmp_path):
    """The multibody model with flexible beams, written by the vibration stage: ``modes.csv``,
    ``mode_table.csv``, ``vibration.nc`` and the ``mode_shapes/*.vtu`` file names give every
    mode the same (number, name, frequency); the mode-shape files are the first oscillatory
    modes, the collection says the same, the summary's table (the
    report's) is part of it, and an undamped normal mode carries the name of the damped mode
    it is named after in ``effective_mass.csv``."""
    import meshio
    import pandas as pd
    import xarray as xr

    from spreadsim.stages.vibration import vibration_results, write_vibration
    from spreadsim.vibration.naming import read_mode_file_name

    path, _ = small_modal_file(tmp_path_factory.getbasetemp())
    sc = small_scenario(f"multibody.modal_file='{path}'", "vibration.campbell_positions=0", "vibration.fill_levels=[]")
    summary = write_vibration(vibration_results("multibody", sc, fast=True), tmp_path, sc)

    def key(number, name, frequency):
        return int(number), str(name), f"{float(frequency):.4g}"

    modes = pd.read_csv(tmp_path / "modes.csv")
    table = pd.read_csv(tmp_path / "mode_table.csv")
    with xr.open_dataset(tmp_path / "vibration.nc") as ds:
        nc = list(zip(ds["mode"].values, ds["mode_name"].values, ds["natural_frequency"].values))
        nc_frequency = ds["natural_frequency"].values
    in_csv = [key(*r) for r in zip(modes["mode"], modes["name"], modes["natural_frequency_Hz"])]
    assert [n for n, _, _ in in_csv] == list(range(1, len(in_csv) + 1))
    assert len({name for _, name, _ in in_csv}) == len(in_csv)
    assert in_csv == [key(*r) for r in zip(table["mode"], table["name"], table["frequency_Hz"])]
    assert in_csv == [key(*r) for r in nc]
    assert modes["natural_frequency_Hz"].to_numpy() == pytest.approx(nc_frequency, rel=1e-13)
    assert table["frequency_Hz"].to_numpy() == pytest.approx(nc_frequency, rel=1e-13)
    assert any("," in name for _, name, _ in in_csv)  # the beams' names survive the file names

    files = sorted((tmp_path / "mode_shapes").glob("*.vtu"))
    in_files = [key(*read_mode_file_name(p.name)) for p in files]
    oscillatory = [k for k, kind in zip(in_csv, modes["kind"]) if kind == "oscillatory"]
    assert in_files == oscillatory[: len(files)] and len(files) == min(20, len(oscillatory))
    pvd = (tmp_path / "mode_shapes" / "modes.pvd").read_text()
    import re

    listed = [(int(t), f, n) for t, f, n in re.findall(r'timestep="(\d+)" part="0" file="([^"]+)" name="([^"]+)"', pvd)]
    assert [(n, f) for n, f, _ in listed] == [(k[0], p.name) for k, p in zip(in_files, files)]
    assert [name for _, _, name in listed] == [k[1] for k in in_files]
    assert meshio.read(files[0]).point_data["displacement"].shape[1] == 3

    assert {key(r["mode"], r["name"], r["frequency_hz"]) for r in summary["mode_table"]} <= set(in_csv)
    named = dict((k[1], k[0]) for k in in_csv)
    assert [named[n] for n in summary["mode_names"]] == [k[0] for k in oscillatory]
    mass = pd.read_csv(tmp_path / "effective_mass.csv")
    twins = mass.dropna(subset=["complex_mode"])
    for number, name in zip(twins["complex_mode"], twins["name"]):
        assert named[name] == int(number)
    in_table = {
        int(m): int(n) for m, n, kind in zip(table["mode"], table["normal_mode"], table["kind"]) if kind != "overdamped"
    }
    assert {int(m): int(n) for n, m in zip(twins["normal_mode"], twins["complex_mode"])} == in_table
    assert not set(mass.loc[mass["complex_mode"].isna(), "name"]) & set(named)  # no name for two modes
    energy = pd.read_csv(tmp_path / "modal_energy.csv")
    assert {(int(n), str(name)) for n, name in zip(energy["mode"], energy["name"])} == {k[:2] for k in in_csv}
