"""The cart beams' moving-load amplification through the multibody model at its default
time step, against the FE stage's moving load and Fryba's series (docs/multibody.md,
"Time step")."""

from __future__ import annotations

import pytest

from spreadsim.fem.beam import beam_modes
from spreadsim.machine.beams import beams_for
from spreadsim.machine.shaping import drive_shapers
from spreadsim.multibody.moving_load import multibody_moving_load
from spreadsim.scenario import Multibody, load_scenario
from spreadsim.stages.fem import write_beam_outputs

#: largest difference of the dynamic amplification factors [-] (docs/multibody.md, "Time step")
DAF_TOLERANCE = 1e-3


@pytest.mark.slow
def test_multibody_daf_at_the_default_step_matches_the_fe_stage(tmp_path):
    """The paper's trolley crossing the beams at its travel speed (0.4 m/s), on the ``--fast``
    beam: the FE stage's moving constant force and the multibody model's trolley (four wheels
    on the flexible beams of the same modal file, the hopper on its hanger, the default
    ``multibody.time_step``) amplify the static mid-span deflection alike, within 0.1 %, and
    both within 0.1 % of Fryba's undamped series for the first vertical bending mode
    (α = v / 2f₁L = 9e-4: the crossing is quasi-static)."""
    sc = load_scenario(None)
    assert sc.multibody.time_step == Multibody().time_step
    speed = sc.drive.x.v_max
    fe = beam_modes(sc, fast=True, moving_load_speed=speed)
    write_beam_outputs(fe, tmp_path, plots=False)
    mb = multibody_moving_load(sc, beams_for(sc, tmp_path / "beam_modal.npz"), speed, drive_shapers)
    assert mb.w_static > 0 and mb.daf >= 1.0 - DAF_TOLERANCE
    assert mb.daf == pytest.approx(fe.moving_load.daf, abs=DAF_TOLERANCE)
    assert fe.moving_load_fryba_daf is not None
    for daf in (mb.daf, fe.moving_load.daf):
        assert daf == pytest.approx(fe.moving_load_fryba_daf, abs=DAF_TOLERANCE)
