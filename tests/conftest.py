from __future__ import annotations

import sys
from pathlib import Path

import pytest

from spreadsim.scenario import Scenario, load_scenario

ROOT = Path(__file__).resolve().parents[1]


def scenario_with(*overrides: str) -> Scenario:
    """The paper scenario with ``key=value`` overrides."""
    return load_scenario(None, list(overrides))


CONSERVATIVE = (
    "machine.damping.x=0.0",
    "machine.damping.y=0.0",
    "machine.damping.l=0.0",
    "machine.beams.damping_ratio=0.0",
    "drive.x.mode='free'",
    "drive.y.mode='free'",
)


@pytest.fixture
def spreadsim_cmd() -> list[str]:
    return [sys.executable, "-m", "spreadsim"]


def assert_same_expression(a, b, trials: int = 4, seed: int = 1) -> None:
    """Assert two sympy expressions are identical: exactly after expansion, or else at
    random points (all symbols drawn in [0.3, 1.7]) to 1e-10 relative accuracy."""
    import random

    import sympy as sp

    diff = sp.expand(a - b)
    if diff == 0:
        return
    rng = random.Random(seed)
    symbols = sorted(diff.free_symbols | sp.sympify(a).free_symbols, key=lambda s: s.name)
    for _ in range(trials):
        point = {s: rng.uniform(0.3, 1.7) for s in symbols}
        value = complex(diff.evalf(subs=point))
        scale = max(1.0, abs(complex(sp.sympify(a).evalf(subs=point))))
        assert abs(value) <= 1e-10 * scale, f"expressions differ: {sp.sstr(diff)[:300]}"
