"""The multibody model's linearization against the analytic one (issue 6)."""

from __future__ import annotations

import json
import subprocess

import pytest

from spreadsim.multibody.linearize import linearized_system
from spreadsim.vibration.linearize import linearize
from spreadsim.vibration.modes import damped_modes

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
