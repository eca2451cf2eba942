"""Choosing the equivalent slosh model: CFD calibration, "moves with the hopper", or potential
theory with a damping ratio valid for the scenario's concrete (spreadsim.slosh.selection).

Calibration files are written by the tests; one slow test checks the laminar boundary-layer
damping estimate against interFoam for a concrete ten times as viscous as the paper's.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import pytest

from spreadsim.errors import SpreadsimError
from spreadsim.scenario import Scenario, load_scenario
from spreadsim.slosh import analysis
from spreadsim.slosh.calibrate import CalibratedMode, CalibratedSloshModel, calibrate
from spreadsim.slosh.damping import laminar_damping, stokes_layer_thickness
from spreadsim.slosh.selection import (
    SOURCE_CALIBRATION,
    SOURCE_FITTED,
    SOURCE_LAMINAR,
    SOURCE_RIGID,
    SOURCE_SET,
    SloshModelError,
    select_slosh_model,
)

from .conftest import calibration_source

G = 9.80665
NU_PAPER = 20.0 / 2400.0


def calibration(scenario: Scenario, **changes) -> CalibratedSloshModel:
    """An acceptable two-mode calibration of the scenario's hopper and concrete (as the slosh stage writes it)."""
    geo, c = scenario.machine.hopper.geometry, scenario.concrete
    base = CalibratedSloshModel(
        modes=(
            CalibratedMode(1, 0.62, 0.001, 0.05, 0.002, 3146.0, 0.677, 0.635),
            CalibratedMode(3, 1.19, 0.01, 0.11, 0.01, 141.0, 0.45, 1.209),
        ),
        width_m=geo.width,
        depth_m=geo.depth,
        fill_height_m=geo.fill_height,
        density_kg_m3=c.density,
        gravity_m_s2=scenario.environment.gravity,
        loading="initial_velocity",
        acceptable=True,
        regime="oscillating",
        source=calibration_source(scenario),
    )
    return dataclasses.replace(base, **changes)


def write(tmp_path: Path, cal: CalibratedSloshModel, name: str = "slosh_model.json") -> Path:
    return cal.to_json(tmp_path / name)


def test_an_acceptable_calibration_gives_its_modes_and_names_the_file(tmp_path: Path) -> None:
    sc = load_scenario(None)
    path = write(tmp_path, calibration(sc))
    for explicit in (True, False):
        model, src = select_slosh_model(sc, path, explicit=explicit, axes="xy")
        assert src == {"source": SOURCE_CALIBRATION, "reason": None, "file": str(path)}
        x1 = next(m for m in model.modes if m.axis == "x" and m.order == 1)
        assert x1.omega(G, 0.6) / (2 * math.pi) == pytest.approx(0.62)
        assert x1.damping_ratio == pytest.approx(0.05)
        assert len(model.modes) == 2 * sc.slosh.rom_modes
    model, _ = select_slosh_model(sc, path, axes="x", n_modes=2)
    assert [m.axis for m in model.modes] == ["x", "x"]


def test_an_explicit_file_that_is_not_usable_is_an_error_naming_it(tmp_path: Path) -> None:
    sc = load_scenario(None)
    cases = {
        "bad_fit.json": (
            calibration(sc, acceptable=False, reason="the calibrated model misses the CFD F_x by 29.2 % RMS (> 10 %)"),
            "misses the CFD F_x by 29.2 %",
        ),
        "short.json": (
            calibration(sc, modes=(), regime="", acceptable=False, reason="record too short: 1.47 periods"),
            "record too short",
        ),
        "fill.json": (calibration(sc, fill_height_m=0.3), "mean fill depth of 0.3 m"),
        "viscous.json": (
            calibration(sc, source={"rheology": "newtonian", "kinematic_viscosity_m2_s": 200.0 / 2400.0}),
            "kinematic viscosity 0.08333",
        ),
        "slip.json": (calibration(sc, source={**calibration(sc).source, "wall": "slip"}), "slip walls"),
    }
    for name, (cal, why) in cases.items():
        path = write(tmp_path, cal, name)
        with pytest.raises(SloshModelError, match=why) as err:
            select_slosh_model(sc, path, explicit=True)
        text = str(err.value)
        assert str(path) in text and "\n" not in text
        assert isinstance(err.value, SpreadsimError)
    # files that are no calibration at all: an error for the chain's artifact too
    garbage = tmp_path / "garbage.json"
    garbage.write_text("{not json")
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"format": "something else"}))
    for path, why in (
        (garbage, "JSON"),
        (other, "spreadsim slosh model"),
        (tmp_path / "nope.json", "(?i)no such"),
    ):
        for explicit in (True, False):
            with pytest.raises(SloshModelError, match=why):
                select_slosh_model(sc, path, explicit=explicit)


def test_the_chain_artifact_that_is_not_usable_is_replaced_by_a_model_for_this_concrete(tmp_path: Path) -> None:
    sc = load_scenario(None)
    # not acceptable, paper concrete in the paper hopper: the fitted slosh.rom_damping_ratio
    bad = write(tmp_path, calibration(sc, acceptable=False, reason="the calibrated model misses the CFD F_x by 29 %"))
    model, src = select_slosh_model(sc, bad)
    assert src["source"] == SOURCE_FITTED and src["file"] is None
    assert str(bad) in src["reason"] and "misses the CFD F_x" in src["reason"]
    assert all(m.damping_ratio == sc.slosh.rom_damping_ratio for m in model.modes)
    # the vibration stage's other fill: the nominal calibration does not fit it; 0.056 belongs to
    # the 0.6 m fill, the 0.3 m fill gets the laminar estimate (CFD of that fill: zeta 0.098 on 32 x 24)
    low = load_scenario(None, ["machine.hopper.geometry.fill_height=0.3"])
    model, src = select_slosh_model(low, write(tmp_path, calibration(sc), "nominal.json"))
    assert src["source"] == SOURCE_LAMINAR and "mean fill depth of 0.6 m" in src["reason"]
    z1 = model.modes[0].damping_ratio
    assert z1 == pytest.approx(laminar_damping(1.6, 2.4, 0.3, NU_PAPER).damping_ratio[0])
    assert 0.07 < z1 < 0.11
    # a calibration of another concrete is never used for this one
    thick = load_scenario(None, ["concrete.viscosity=200"])
    model, src = select_slosh_model(thick, write(tmp_path, calibration(sc), "paper_concrete.json"))
    assert src["source"] == SOURCE_LAMINAR and "kinematic viscosity" in src["reason"]
    assert model.modes[0].damping_ratio > 4 * 0.056


def test_potential_theory_damping_belongs_to_the_paper_concrete_others_get_their_own() -> None:
    paper = load_scenario(None)
    model, src = select_slosh_model(paper, axes="xy")
    assert src["source"] == SOURCE_FITTED and src["file"] is None
    assert all(m.damping_ratio == pytest.approx(0.056) for m in model.modes)
    # the laminar estimate for the paper concrete in the real (3D) hopper is close to the CFD fit:
    # 0.0528 against the fitted 0.056 (-6 %): Stokes layers on floor, end and side walls + interior
    est = laminar_damping(1.6, 2.4, 0.6, NU_PAPER)
    assert est.damping_ratio[0] == pytest.approx(0.056, rel=0.10)
    # 200 Pa s: zeta_x1 = 0.277; the wall part scales as sqrt(nu) (Stokes layers), the interior as nu
    thick = load_scenario(None, ["concrete.viscosity=200"])
    model, src = select_slosh_model(thick, axes="xy")
    assert src["source"] == SOURCE_LAMINAR and "Keulegan 1959" in src["reason"]
    x1 = next(m for m in model.modes if m.axis == "x" and m.order == 1)
    y1 = next(m for m in model.modes if m.axis == "y" and m.order == 1)
    w1 = x1.omega(G, 0.6)
    k = math.pi / 1.6
    interior = 2 * NU_PAPER * k * k / w1
    wall_paper = est.damping_ratio[0] - interior
    assert x1.damping_ratio == pytest.approx(wall_paper * math.sqrt(10) + 10 * interior, rel=1e-9)
    assert x1.damping_ratio == pytest.approx(0.277, abs=0.001)
    assert y1.damping_ratio == pytest.approx(laminar_damping(2.4, 1.6, 0.6, 200 / 2400, axis="y").damping_ratio[0])
    # the frequencies stay potential theory
    assert w1 / (2 * math.pi) == pytest.approx(analysis.potential_frequency(1.6, 0.6))
    # a damping ratio set in the scenario is the user's word for this concrete
    model, src = select_slosh_model(load_scenario(None, ["concrete.viscosity=200", "slosh.rom_damping_ratio=0.3"]))
    assert src["source"] == SOURCE_SET and all(m.damping_ratio == 0.3 for m in model.modes)


def test_concrete_too_viscous_for_the_boundary_layer_estimate_is_refused_without_a_calibration(
    tmp_path: Path,
) -> None:
    """500 Pa s: the Stokes layer sqrt(2 nu / w1) = 0.32 m is 0.63 of the depth the mode reaches
    (1 / k1 = 0.51 m): the thin-layer theory (zeta 0.59) no longer holds (the CFD of the 2D
    section gave 0.84 there, 62 % above its 2D theory)."""
    sc = load_scenario(None, ["concrete.viscosity=500"])
    w1 = 2 * math.pi * analysis.potential_frequency(1.6, 0.6)
    assert stokes_layer_thickness(500 / 2400, w1) / (1.6 / math.pi) == pytest.approx(0.634, abs=0.002)
    with pytest.raises(SloshModelError, match=r"concrete.viscosity = 500 Pa s.*Stokes layer"):
        select_slosh_model(sc)
    # ... but its own CFD calibration, overdamped or not, is used
    overdamped = calibration(
        sc,
        modes=(CalibratedMode(1, 0.635, math.nan, 1.6, 0.16, 3146.0, 0.677, 0.635),),
        regime="overdamped",
        regime_reason="the antisymmetric elevation does not cross its equilibrium level: overdamped, zeta = 1.6",
    )
    assert overdamped.source["kinematic_viscosity_m2_s"] == pytest.approx(500 / 2400)
    model, src = select_slosh_model(sc, write(tmp_path, overdamped))
    assert src["source"] == SOURCE_CALIBRATION and "overdamped" in src["reason"]
    assert all(m.damping_ratio == pytest.approx(1.6) for m in model.modes)  # X and Y modes take mode 1's


def test_yield_stress_concrete_moves_with_the_hopper_when_the_move_cannot_yield_it(tmp_path: Path) -> None:
    """Bingham concrete: the paper move (a = 0.4 m/s^2, unshaped trapezoid) raises at most an 86 mm
    wave in undamped potential theory, whose hydrostatic shear rho g h k1 A is 2.38 kPa."""
    stiff = load_scenario(
        None, ["concrete.rheology='bingham'", "concrete.yield_stress=3000", "concrete.viscosity_cap=2.0"]
    )
    model, src = select_slosh_model(stiff, axes="xy")
    assert model is None and src["source"] == SOURCE_RIGID and "does not yield" in src["reason"]
    amp_mm = float(src["reason"].split("largest wave (")[1].split(" mm")[0])
    assert 2400 * G * 0.6 * (math.pi / 1.6) * amp_mm / 1000 == pytest.approx(2384, rel=0.01)
    # a yielding one has no linear damping estimate: refused, not given the paper's 0.056
    soft = load_scenario(None, ["concrete.rheology='bingham'", "concrete.yield_stress=60"])
    with pytest.raises(SloshModelError, match="yield stress 60 Pa < the hydrostatic shear"):
        select_slosh_model(soft)
    # ... unless its CFD calibration is there
    model, src = select_slosh_model(soft, write(tmp_path, calibration(soft)))
    assert src["source"] == SOURCE_CALIBRATION and model is not None
    # and a calibration that found the concrete riding rigidly gives no model either
    rigid = calibration(
        stiff, modes=(), regime="rigid", regime_reason="moves with the hopper: the concrete does not yield"
    )
    for explicit in (True, False):
        model, src = select_slosh_model(stiff, write(tmp_path, rigid, "rigid.json"), explicit=explicit)
        assert model is None and src["source"] == SOURCE_RIGID and src["file"].endswith("rigid.json")
    # a power-law concrete has no constant viscosity for the estimate
    with pytest.raises(SloshModelError, match="power-law"):
        select_slosh_model(load_scenario(None, ["concrete.rheology='herschel_bulkley'", "concrete.flow_index=0.6"]))


@pytest.mark.slow
def test_laminar_damping_estimate_against_the_cfd_of_a_concrete_ten_times_as_viscous(
    tmp_path_factory: pytest.TempPathFactory,
) -> None:
    """200 Pa s, 1 cm mode-1 wave in the paper hopper's 2D section (no front and back walls),
    no-slip walls, 32 x 24, 5 s: CFD zeta 0.284 +- 0.013 against the boundary-layer theory of the
    section, 0.234 (+21 %). The paper concrete's CFD lies 19 % above its theory on the same mesh
    (0.0468 / 0.0393, the no-slip contact line, docs/slosh.md): the estimate keeps its accuracy
    up to here, and at 500 Pa s (CFD 0.84, theory 0.52) it does not -- the selection refuses it."""
    from spreadsim.machine.slosh_case import slosh_case
    from spreadsim.slosh.solve import solve_slosh

    s = load_scenario(None, ["slosh.cells_x=32", "slosh.cells_z=24", "slosh.n_procs=1", "concrete.viscosity=200"])
    case = slosh_case(s).with_(initial_velocity=0.0, surface_amplitude=0.01, t_end=5.0)
    cal = calibrate(solve_slosh(case, tmp_path_factory.mktemp("mu200") / "case"))
    assert cal.regime == "oscillating" and cal.acceptable, cal.reason
    z_cfd = cal.modes[0].damping_ratio
    theory_2d = analysis.boundary_layer_damping(1.6, 0.6, 200.0 / 2400.0)
    print(f"200 Pa s: CFD zeta {z_cfd:.4f} +- {cal.modes[0].damping_ratio_sigma:.4f}, 2D theory {theory_2d:.4f}")
    assert theory_2d < z_cfd < 1.35 * theory_2d


def test_a_replaced_chain_calibration_with_no_valid_fallback_names_both(tmp_path: Path) -> None:
    """The vibration stage's fill variation of a 500 Pa s concrete: the nominal calibration is
    for 0.6 m, the 0.3 m fill has no damping estimate either -- one error saying both."""
    nominal = load_scenario(None, ["concrete.viscosity=500"])
    path = write(tmp_path, calibration(nominal))
    low = load_scenario(None, ["concrete.viscosity=500", "machine.hopper.geometry.fill_height=0.3"])
    with pytest.raises(
        SloshModelError, match=r"calibration .*slosh_model.json is not used .*mean fill depth.*Stokes layer"
    ):
        select_slosh_model(low, path)
    assert select_slosh_model(nominal, path)[1]["source"] == SOURCE_CALIBRATION
