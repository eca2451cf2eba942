"""The CFD as a co-simulation subsystem: macro-steps reproduce one continuous run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from spreadsim.machine.slosh_case import slosh_case
from spreadsim.scenario import load_scenario
from spreadsim.slosh.equivalent import EquivalentSloshModel
from spreadsim.slosh.solve import solve_slosh
from spreadsim.slosh.subsystem import SloshSubsystem


@pytest.mark.heavy
def test_macro_steps_match_a_continuous_run_and_respond_to_new_inputs(tmp_path: Path) -> None:
    s = load_scenario(
        None,
        [
            "slosh.cells_x=32",
            "slosh.cells_z=24",
            "slosh.n_procs=1",
            "slosh.t_end=0.8",
            "slosh.loading='acceleration'",
            "slosh.acceleration_table=[[0.0, 1.0, 0.0], [10.0, 1.0, 0.0]]",
        ],
    )
    case = slosh_case(s)
    ref = solve_slosh(case, tmp_path / "ref")
    depth = 2.0
    sub = SloshSubsystem(case.with_(acceleration=()), tmp_path / "cosim", depth=depth)
    sub.init(0.0, (1.0, 0.0, 0.0), macro_step=0.2)
    at_rest = sub.outputs()
    weight = -2400 * 9.80665 * 1.6 * 0.6 * depth
    assert at_rest["force"] == pytest.approx([0.0, 0.0, weight])
    outs = []
    for k in range(1, 5):
        sub.step(0.2 * k, (1.0, 0.0, 0.0))
        outs.append(sub.outputs())
    last = outs[-1]
    assert last["t"] == pytest.approx(0.8)
    assert last["force"].shape == (3,) and last["moment"].shape == (3,)
    assert last["eta_left_wall"] == pytest.approx(ref.eta["left_wall"][-1], abs=2e-3)
    assert last["force"][0] == pytest.approx(ref.force[-1, 0] * depth, rel=0.02)
    assert last["moment"][1] == pytest.approx(ref.moment[-1, 1] * depth, rel=0.05, abs=50.0)
    # the step means integrate to the impulse of the continuous run
    imp = sum(o["force_mean"][0] * 0.2 for o in outs)
    sel = ref.t_forces <= 0.8 + 1e-9
    dt = np.diff(np.concatenate([[0.0], ref.t_forces[sel]]))
    assert imp == pytest.approx(depth * np.sum(ref.force[sel, 0] * dt), rel=0.02)
    # ... and to -rho A a t (the hopper accelerates the concrete; the slosh part nearly cancels)
    assert imp == pytest.approx(-2400 * 1.6 * 0.6 * depth * 1.0 * 0.8, rel=0.25)
    # no a_y: no Y load; the weight is carried by the floor
    assert abs(last["force"][1]) < 1e-9 and last["force"][2] == pytest.approx(weight, rel=0.05)
    # two-way: reversing the acceleration in the next macro-step reverses the load's trend;
    # a rolled-back and repeated step gives the same loads
    sub.step(1.0, (-1.0, 0.5, 0.0))
    rev = sub.outputs()
    assert rev["force_mean"][0] > last["force_mean"][0] + 500.0 * depth
    sub.rollback()
    assert sub.t == pytest.approx(0.8) and sub.outputs()["force"] == pytest.approx(last["force"])
    sub.step(1.0, (-1.0, 0.5, 0.0))
    again = sub.outputs()
    np.testing.assert_allclose(again["force_mean"], rev["force_mean"], rtol=1e-6)
    # the Y load comes from the equivalent model's Y modes (the 2D section cannot slosh in Y)
    y = EquivalentSloshModel(1.6, depth, 0.6, 2400.0, axes="y")
    y.init(0.0, (0.0, 0.0, 0.0))
    y.step(0.8, (0.0, 0.0, 0.0))
    y.step(1.0, (-1.0, 0.5, 0.0))
    assert again["force"][1] == pytest.approx(y.outputs()["force"][1], rel=1e-9)
    assert again["force"][1] < 0.0
    with pytest.raises(ValueError):
        sub.step(0.5, (0.0, 0.0, 0.0))
    with pytest.raises(ValueError):
        sub.step(1.2, (0.0, 0.0))
