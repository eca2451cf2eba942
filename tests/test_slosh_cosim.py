"""The CFD as a co-simulation subsystem: macro-steps reproduce one continuous run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from spreadsim.scenario import load_scenario
from spreadsim.slosh.case import case_from_scenario
from spreadsim.slosh.cosim import SloshSubsystem
from spreadsim.slosh.solve import solve


def test_macro_steps_match_a_continuous_run_and_respond_to_new_inputs(tmp_path: Path) -> None:
    s = load_scenario(None, ["slosh.cells_x=32", "slosh.cells_z=24", "slosh.n_procs=1", "slosh.t_end=0.8",
                             "slosh.loading='acceleration'", "slosh.acceleration_table=[[0.0, 1.0, 0.0], [10.0, 1.0, 0.0]]"])
    case = case_from_scenario(s)
    ref = solve(case, tmp_path / "ref")
    sub = SloshSubsystem(case.with_(acceleration=()), tmp_path / "cosim", depth=1.0)
    sub.init(0.0, (1.0, 0.0), macro_step=0.2)
    outs = []
    for k in range(1, 5):
        sub.step(0.2 * k, (1.0, 0.0))
        outs.append(sub.outputs())
    last = outs[-1]
    assert last["t"] == pytest.approx(0.8)
    assert last["eta_left_wall"] == pytest.approx(ref.eta["left_wall"][-1], abs=2e-3)
    assert last["F_x"] == pytest.approx(ref.force[-1, 0], rel=0.02)
    # the step means integrate to the impulse of the continuous run
    imp = sum(o["F_x_mean"] * 0.2 for o in outs)
    sel = ref.t_forces <= 0.8
    assert imp == pytest.approx(np.trapezoid(ref.force[sel, 0], ref.t_forces[sel]), rel=0.02)
    # two-way: reversing the acceleration in the next macro-step reverses the load's trend
    sub.step(1.0, (-1.0, 0.0))
    assert sub.outputs()["F_x_mean"] > last["F_x_mean"] + 500.0
    with pytest.raises(ValueError):
        sub.step(0.5, (0.0, 0.0))
