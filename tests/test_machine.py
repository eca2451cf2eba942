"""The machine of a scenario (``spreadsim.machine``): the cross-model decisions are made
there once, the models take them as inputs, and no stage runs another stage's work."""

from __future__ import annotations

import math

import pytest

from spreadsim.errors import SpreadsimError
from spreadsim.scenario import ScenarioError, load_scenario, with_values

SLOSH_SHAPED = ["drive.x.shaper='zv'", "drive.x.shaper_modes=['sway', 'slosh']"]


def test_the_slosh_mode_of_a_shaper_is_an_input_of_its_design():
    """analytic designs the sway mode itself and refuses a slosh mode it is not given; the
    machine gives it: the first potential-theory mode, damping slosh.rom_damping_ratio."""
    from spreadsim.lagrange import shaping
    from spreadsim.machine.shaping import design_modes, drive_shaper, slosh_design_mode
    from spreadsim.slosh.equivalent import EquivalentSloshModel

    sc = load_scenario(None, SLOSH_SHAPED)
    with pytest.raises(ScenarioError, match="slosh mode") as err:
        shaping.drive_shaper(sc, "x")
    assert err.value.key == "drive.x.shaper_modes"
    model = EquivalentSloshModel.from_scenario(sc, n_modes=1, axes="x")
    f = model.modes[0].omega(sc.environment.gravity, model.fill_height) / (2.0 * math.pi)
    assert slosh_design_mode(sc, "x") == (f, sc.slosh.rom_damping_ratio)
    (sway, *_), (slosh, f_slosh, zeta) = design_modes(sc, "x")
    assert (sway, slosh, f_slosh, zeta) == ("sway", "slosh", f, sc.slosh.rom_damping_ratio)
    shaper = drive_shaper(sc, "x")
    assert len(shaper.times) == 4  # two ZV shapers convolved
    sway_only = load_scenario(None, ["drive.x.shaper='zv'"])
    assert shaping.drive_shaper(sway_only, "x") == drive_shaper(sway_only, "x")


def test_the_multibody_model_takes_its_drive_shapers_as_an_input():
    from spreadsim.machine.shaping import drive_shapers
    from spreadsim.motion.shapers import UNSHAPED
    from spreadsim.multibody.drive import given_shapers

    paper = load_scenario(None)
    assert given_shapers(paper, None) == {"x": UNSHAPED, "y": UNSHAPED}
    shaped = with_values(paper, {"drive.x.shaper": "zv"})
    with pytest.raises(SpreadsimError, match="drive.x.shaper = 'zv'.*no shapers"):
        given_shapers(shaped, None)
    designed = drive_shapers(shaped)
    assert given_shapers(shaped, designed) == designed and designed["x"] != UNSHAPED
    parked = with_values(shaped, {"drive.x.distance": 0.0})  # no move: nothing to shape
    assert given_shapers(parked, None)["x"] == UNSHAPED


def test_no_stage_imports_another_stage():
    import grimp

    graph = grimp.build_graph("spreadsim", exclude_type_checking_imports=True)
    stages = {m for m in graph.modules if m.startswith("spreadsim.stages.")}
    for module in sorted(stages):
        assert not graph.find_modules_directly_imported_by(module) & stages, module


def test_the_multibody_stage_computes_no_beam_fe(tmp_path):
    """Flexible beams without a modal file are refused; the stage never runs the FE."""
    from spreadsim.stages.multibody import multibody_results

    with pytest.raises(SpreadsimError, match="flexible beams need a modal file"):
        multibody_results(load_scenario(None), tmp_path, "none")
    assert not any(tmp_path.iterdir())


def test_a_standalone_command_needs_the_beam_stage_only_for_flexible_beams_without_a_modal_file(tmp_path):
    from spreadsim.artifacts import StageInputs
    from spreadsim.standalone import with_modal_file

    given = StageInputs.from_paths({"beam.modal_file": tmp_path / "x.npz"}, origin="command line")
    rigid = load_scenario(None, ["multibody.beams='rigid'"])
    said: list[str] = []
    assert with_modal_file(rigid, None, tmp_path / "beam", say=said.append) is None
    assert with_modal_file(load_scenario(None), given, tmp_path / "beam", say=said.append) is given
    assert not said and not (tmp_path / "beam").exists()


@pytest.mark.slow
def test_a_standalone_command_runs_the_chain_s_beam_stage_with_its_cache(tmp_path):
    """Without a modal file the chain's beam stage runs into the folder and its modal file
    is handed on as the artifact; a second time the chain's cache has it."""
    from spreadsim.standalone import with_modal_file

    said: list[str] = []
    inputs = with_modal_file(load_scenario(None), None, tmp_path / "beam", fast=True, say=said.append)
    modal = inputs.get("beam.modal_file")
    assert modal == (tmp_path / "beam" / "beam" / "beam_modal.npz").resolve() and modal.is_file()
    assert "running the chain's beam stage" in said[0] and said[1].startswith("beam stage ran in")
    again = with_modal_file(load_scenario(None), None, tmp_path / "beam", fast=True, say=said.append)
    assert again.get("beam.modal_file") == modal and said[3].startswith("beam stage cached")
