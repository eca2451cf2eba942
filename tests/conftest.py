from __future__ import annotations

import sys
from dataclasses import dataclass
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


@dataclass(frozen=True)
class ChainRun:
    """One ``spreadsim run paper --fast`` of the test session: its output folder (read
    only: copy it before changing anything), exit code, output and wall time [s]."""

    out: Path
    returncode: int
    stdout: str
    stderr: str
    wall_time_s: float


@pytest.fixture(scope="session")
def fast_chain(tmp_path_factory: pytest.TempPathFactory) -> ChainRun:
    """The fast chain on the paper scenario, run once per test session (shared by the
    xdist workers through a lock file in their common temporary folder)."""
    import fcntl
    import json
    import os
    import subprocess
    import time

    base = tmp_path_factory.getbasetemp()
    root = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    out, record = root / "fast_chain", root / "fast_chain.json"
    with open(root / "fast_chain.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not record.is_file():
            t0 = time.perf_counter()
            proc = subprocess.run(
                [sys.executable, "-m", "spreadsim", "run", "paper", "-o", str(out), "--fast"],
                capture_output=True,
                text=True,
                timeout=900,
            )
            record.write_text(
                json.dumps(
                    {
                        "returncode": proc.returncode,
                        "stdout": proc.stdout,
                        "stderr": proc.stderr,
                        "wall_time_s": time.perf_counter() - t0,
                    }
                )
            )
    return ChainRun(out=out, **json.loads(record.read_text()))


def calibration_source(scenario) -> dict:
    """The ``source`` block a slosh calibration records of its CFD run's concrete and walls
    (what :func:`spreadsim.slosh.selection.select_slosh_model` compares with the scenario),
    for the scenario's own concrete."""
    c = scenario.concrete
    return {
        "rheology": c.rheology,
        "kinematic_viscosity_m2_s": c.viscosity / c.density,
        "yield_stress_pa": c.yield_stress if c.rheology != "newtonian" else 0.0,
        "flow_index": 1.0,
        "wall": scenario.slosh.wall,
    }


def pytest_collection_modifyitems(config, items):
    """Mark every test that is neither ``slow`` nor ``heavy`` as ``quick``: the daily subset
    (``pytest -m quick``); ``make test`` runs everything."""
    quick = pytest.mark.quick
    for item in items:
        if "fast_chain" in getattr(item, "fixturenames", ()):  # runs the whole chain, directly or through a fixture
            item.add_marker(pytest.mark.heavy)
        if item.get_closest_marker("slow") is None and item.get_closest_marker("heavy") is None:
            item.add_marker(quick)
