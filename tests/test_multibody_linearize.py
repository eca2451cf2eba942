"""Linearization of the multibody model with the constraint-stiffness correction (issue 5):
the hanging hopper's pendulum frequencies, free and held trolley, within 0.1 %."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from spreadsim.multibody.flexbody import load_flexible_beam
from spreadsim.multibody.linearize import linearized_system
from spreadsim.section import section_properties, trolley_wheel_mass

from .test_multibody_helpers import scenario, small_modal_file

RIGID = ('multibody.beams="rigid"', 'multibody.hanger="rigid"', "machine.trolley.suspension_offset=0.0")


def _frequencies(system) -> np.ndarray:
    w2 = sla.eigh(system.K, system.M, eigvals_only=True)
    return np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)


def _near(f: np.ndarray, target: float) -> float:
    return float(f[np.argmin(np.abs(f - target))])


def _analytic(s) -> dict[str, float]:
    g, l = s.environment.gravity, s.machine.hopper.length
    M, m = s.machine.trolley.mass, s.machine.hopper.mass
    b = s.machine.beams
    M_cart = M + 2 * b.material.rho * section_properties(b.section).area * b.span + s.machine.cart.mass  # moves in Y
    M_x = M + 2 * trolley_wheel_mass(s)  # the four wheels' spin inertia (rolling) adds to X
    w = np.sqrt(g / l)
    return {
        "held": w / (2 * np.pi),
        "free_x": w * np.sqrt((M_x + m) / M_x) / (2 * np.pi),
        "free_y": w * np.sqrt((M_cart + m) / M_cart) / (2 * np.pi),
    }


@pytest.mark.parametrize("condition", ["free", "locked"])
def test_pendulum_frequencies_with_constraint_correction(condition):
    s = scenario(*RIGID)
    ref = _analytic(s)
    f = _frequencies(linearized_system(s, drive_condition=condition))
    expected = [ref["free_x"] if condition == "free" else ref["held"], ref["free_y"]]
    for target in expected:
        assert _near(f, target) == pytest.approx(target, rel=1e-3)
    # exudyn's plain linearization has no restoring stiffness for the hanging load
    plain = _frequencies(linearized_system(s, drive_condition=condition, correct_constraints=False))
    assert not np.any((plain > 0.1) & (plain < 5.0))


def test_flexible_linear_model_names_inputs_outputs(tmp_path_factory):
    """Flexible beams, spring hanger, servo drive: a stable model whose held-pendulum and
    hanger-bounce modes are where the physics puts them; F_hz drives hopper_z."""
    path, _ = small_modal_file(tmp_path_factory.getbasetemp())
    fb = load_flexible_beam(path)
    s = scenario("machine.trolley.suspension_offset=0.0")
    system = linearized_system(s, flex=[fb, fb], drive_condition="locked")
    assert "hopper.z" in system.coordinates and "beam_left.rail08.uz" in system.coordinates
    assert system.units["hopper.z"] == "m"
    f = _frequencies(system)
    assert np.all(np.isfinite(f))
    w2 = sla.eigh(system.K, system.M, eigvals_only=True)
    assert w2.min() > -1e-6 * w2.max()
    held = _analytic(s)["held"]
    assert _near(f, held) == pytest.approx(held, rel=1e-3)
    # static vertical compliance at the hopper: hanger + beams + contacts, > hanger alone
    k_in = system.input_index("F_hz")
    y = system.output_index("hopper_z")
    x = np.linalg.lstsq(system.K, system.B[:, k_in], rcond=None)[0]
    compliance = float(system.Cd[y] @ x)
    assert compliance > 1.0 / s.machine.hopper.suspension_stiffness
    assert compliance < 1.0 / s.machine.hopper.suspension_stiffness + 1e-5
