"""Every example script runs and its key numbers hold (scikit-fem's test_examples idea)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _run(name: str) -> str:
    res = subprocess.run([sys.executable, str(EXAMPLES / name)], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    return res.stdout


def test_sway_frequencies_example():
    out = _run("sway_frequencies.py")
    errors = [float(v) for v in re.findall(r"error ([+-][0-9.]+) %", out)]
    assert len(errors) == 2 and all(abs(e) < 0.1 for e in errors)
    assert re.search(r"residual sway [0-9.]+ mm", out)


def test_beam_deflection_example():
    out = _run("beam_deflection_along_span.py")
    worst = float(re.search(r"largest relative difference: ([0-9.e+-]+)", out).group(1))
    assert worst < 1e-4


def test_every_example_is_run_by_some_test():
    tests_text = "".join(p.read_text() for p in Path(__file__).parent.glob("test_*.py"))
    for example in EXAMPLES.glob("*.py"):
        assert example.name in tests_text, f"no test runs examples/{example.name}"
