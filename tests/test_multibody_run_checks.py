"""The checks every multibody run passes: its energy balance and bounded response.

Valid runs (the paper move on rigid beams, the slosh modes as bodies, flexible beams) pass
every check; a damper that feeds energy in, a resonant hopper load, a drive too weak for
its move, wheels that sink into the rails and a swing beyond 45° each fail theirs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from spreadsim.multibody.energy import multibody_energy_balance
from spreadsim.multibody.results import summarize
from spreadsim.multibody.simulate import simulate_multibody
from spreadsim.multibody.subsystem import MultibodySubsystem
from spreadsim.records import Check
from spreadsim.summaries import MultibodySummary

from .conftest import scenario_with
from .test_multibody_helpers import scenario as small_beam_scenario
from .test_multibody_helpers import small_modal_file

RIGID = "multibody.beams='rigid'"


def _check(summary: MultibodySummary, words: str) -> Check:
    found = [c for c in summary.checks if words in c.quantity]
    assert len(found) == 1, [c.quantity for c in summary.checks]
    return found[0]


def _verdicts(summary: MultibodySummary) -> dict[str, str]:
    return {c.quantity: c.verdict for c in summary.checks}


def test_paper_move_on_rigid_beams_passes_every_check():
    run = simulate_multibody(scenario_with(RIGID))
    assert "fail" not in _verdicts(run.summary).values(), _verdicts(run.summary)
    energy = _check(run.summary, "energy balance")
    assert energy.value < 5e-4  # measured 9.9e-5; the tolerance 1e-2 covers 20 ms output (docs/validation.md)
    account = run.summary.energy_balance
    assert account["supplied_J"]["drive: trolley"] == pytest.approx(1364.0, rel=0.01)
    assert account["dissipated_J"]["trolley wheels on rails"] == pytest.approx(773.4, rel=0.01)  # B_x v² over the move
    assert _check(run.summary, "envelope after the move").value < 1.0  # the sway decays after the move


def test_slosh_modes_as_bodies_are_in_the_account():
    from spreadsim.slosh.equivalent import EquivalentSloshModel

    sc = scenario_with(RIGID)
    run = simulate_multibody(sc, slosh=EquivalentSloshModel.from_scenario(sc))
    assert "fail" not in _verdicts(run.summary).values(), _verdicts(run.summary)
    account = run.summary.energy_balance
    assert account["dissipated_J"]["slosh modes"] > 0.0 and "potential: slosh modes" in account["stored_change_J"]
    assert _check(run.summary, "energy balance").value < 5e-4


def test_flexible_beams_balance_with_the_moving_contact_points(tmp_path_factory):
    """On flexible beams the weight along the deflected rail's slope is work the model's
    contacts do not apply: the account carries it, and the balance closes."""
    from spreadsim.multibody.flexbody import load_flexible_beam

    path, _ = small_modal_file(tmp_path_factory.getbasetemp())
    flex = [load_flexible_beam(path), load_flexible_beam(path)]
    run = simulate_multibody(small_beam_scenario("simulation.t_end=4.0"), flex)
    energy = _check(run.summary, "energy balance")
    assert energy.verdict == "pass" and energy.value < 1e-3, energy
    account = run.summary.energy_balance
    assert account["supplied_J"]["moving wheel-rail contact points"] < -1.0  # rolling into the sag
    assert account["stored_change_J"]["potential: beams (elastic)"] > 1.0
    assert _check(run.summary, "largest beam or trolley deflection").verdict == "pass"


def test_damper_feeding_energy_in_fails_the_balance():
    """A back door: the trolley wheels' travel damping (B_x on the contacts) turned negative
    in the built model. The account takes every damper as passive, so the run's energy
    shows the damper's work twice."""

    def run(flip: bool) -> MultibodySummary:
        sc = scenario_with(RIGID, "simulation.t_end=4.0")
        sub = MultibodySubsystem(sc)
        if flip:
            for c in sub.model.contacts:
                damping = np.array(sub.model.mbs.GetObjectParameter(c, "damping"), dtype=float)
                damping[0] = -damping[0]
                sub.model.mbs.SetObjectParameter(c, "damping", damping.tolist())
        sub.init()
        sub.step(sc.simulation.t_end)
        return MultibodySummary.from_json(summarize(sub, sub.collect(), "none"))

    assert _check(run(False), "energy balance").verdict == "pass"
    record = _check(run(True), "energy balance")
    assert record.verdict == "fail" and record.value > 0.05


def test_items_without_energy_terms_make_the_balance_info(tmp_path_factory):
    """An FFRF beam's kinetic energy depends on its frame's motion, which the account does
    not hold: the balance says so instead of giving a number."""
    from spreadsim.multibody.flexbody import load_flexible_beam

    path, _ = small_modal_file(tmp_path_factory.getbasetemp())
    flex = [load_flexible_beam(path), load_flexible_beam(path)]
    sub = MultibodySubsystem(small_beam_scenario("multibody.beam_formulation='ffrf'", "simulation.t_end=0.05"), flex)
    sub.init()
    sub.step(0.05)
    missing = multibody_energy_balance(sub, sub.energy_sensors)
    assert isinstance(missing, list) and any("FFRF" in m for m in missing)
    record = _check(MultibodySummary.from_json(summarize(sub, sub.collect(), "none")), "energy balance")
    assert record.verdict == "info" and "FFRF" in record.note


def test_resonant_hopper_load_fails_the_growth_check():
    """One-way loads at the pendulum frequency over the whole run keep feeding the sway."""
    w = math.sqrt(9.80665 / 1.2)
    table = [[round(k * 0.05, 2), round(1000.0 * math.sin(w * k * 0.05), 3), 0.0, 0.0] for k in range(401)]
    run = simulate_multibody(scenario_with(RIGID, f"excitation.hopper_force_table={table}"), coupling="oneway")
    growth = _check(run.summary, "envelope after the move")
    assert growth.verdict == "fail" and growth.value > 1.3
    energy = _check(run.summary, "energy balance")
    assert energy.verdict == "pass" and run.summary.energy_balance["supplied_J"]["hopper loads"] > 100.0


@pytest.mark.parametrize(
    ("overrides", "words"),
    [
        (("drive.x.force_limit=2000",), "at the drive's limit"),  # below the 3.7 kN the acceleration needs
        (("multibody.contact_stiffness=1e5", "simulation.t_end=2.0"), "largest beam or trolley deflection"),
        (("initial.theta_x=0.9", "simulation.t_end=2.0"), "angle of the hanger"),
    ],
)
def test_broken_inputs_fail_their_bound(overrides, words):
    run = simulate_multibody(scenario_with(RIGID, *overrides))
    assert _check(run.summary, words).verdict == "fail"


def test_a_repeated_macro_step_is_the_same_step():
    """A co-simulation repeats a macro step from its checkpoint: the set points and loads
    of the checkpoint come back with the state, so the repeated step is the straight one
    (without them the integrator restarted from the later pass's set points, which the
    energy balance showed as a residual of 15 to 23 % of the run's energy)."""
    sc = scenario_with(RIGID, "simulation.t_end=1.0", "multibody.time_step=0.002")
    series = []
    for repeat in (False, True):
        sub = MultibodySubsystem(sc)
        sub.init()
        sub.accumulate = True
        while sub.t < 1.0 - 1e-9:
            if repeat:
                saved = sub.checkpoint()
                sub.step(0.01)
                sub.restore(saved)
            sub.step(0.01)
        series.append({name: np.asarray(sub._sensor(name)) for name in sub.model.sensors})
    for name, straight in series[0].items():
        assert np.array_equal(straight, series[1][name]), name


def test_cosimulated_slosh_model_passes_the_energy_balance():
    from spreadsim.machine.routes import cosimulate_paper

    run = cosimulate_paper(scenario_with(RIGID, "simulation.t_end=4.0"), None)
    energy = _check(run.summary, "energy balance")
    assert energy.verdict == "pass" and energy.value < 5e-3, energy
    assert "hopper loads" in run.summary.energy_balance["supplied_J"]  # the co-simulated concrete's work
