"""Analytic functions with known answers, as ``python:`` stages of a study.

They test the study machinery (designs, sensitivity, optimization, resume) without
the physics: ``stage = "python:tests.study_functions:ishigami"``.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path
from typing import Any

__all__ = ["ishigami", "ishigami_slow", "ishigami_exact", "schaffer", "failing_half", "crashing_top", "weight_stage"]

ISHIGAMI_A = 7.0
ISHIGAMI_B = 0.1


def ishigami(values: dict[str, Any]) -> dict[str, float]:
    """Ishigami function ``f = sin x1 + a sin^2 x2 + b x3^4 sin x1`` (a = 7, b = 0.1) of
    ``x1, x2, x3`` uniform in [-pi, pi]; minimum ``-1 - b pi^4`` at ``x1 = -pi/2``,
    ``x3 = +-pi``, ``sin x2 = 0``."""
    x1, x2, x3 = float(values["x1"]), float(values["x2"]), float(values["x3"])
    f = math.sin(x1) + ISHIGAMI_A * math.sin(x2) ** 2 + ISHIGAMI_B * x3**4 * math.sin(x1)
    return {"f": f, "x1_sq": x1 * x1}


def ishigami_slow(values: dict[str, Any]) -> dict[str, float]:
    """:func:`ishigami` taking 20 ms, to interrupt a study while it runs."""
    time.sleep(0.02)
    return ishigami(values)


def ishigami_exact(a: float = ISHIGAMI_A, b: float = ISHIGAMI_B) -> dict[str, tuple[float, float, float]]:
    """Exact first-order and total Sobol indices of the Ishigami function."""
    pi = math.pi
    v1 = 0.5 * (1.0 + b * pi**4 / 5.0) ** 2
    v2 = a**2 / 8.0
    v13 = b**2 * pi**8 * (1.0 / 18.0 - 1.0 / 50.0)
    total = v1 + v2 + v13
    return {"S1": (v1 / total, v2 / total, 0.0), "ST": ((v1 + v13) / total, v2 / total, v13 / total)}


def schaffer(values: dict[str, Any]) -> dict[str, float]:
    """Schaffer's bi-objective problem: ``f1 = x^2``, ``f2 = (x - 2)^2``; Pareto set
    ``0 <= x <= 2``, front ``f2 = (sqrt(f1) - 2)^2``."""
    x = float(values["x"])
    return {"f1": x * x, "f2": (x - 2.0) ** 2}


def failing_half(values: dict[str, Any]) -> dict[str, float]:
    """``f = x`` for ``x < 0.5``; raises for ``x >= 0.5`` (a failing design point)."""
    x = float(values["x"])
    if x >= 0.5:
        raise ValueError(f"x = {x:g} is out of this function's domain")
    return {"f": x}


def crashing_top(values: dict[str, Any]) -> dict[str, float]:
    """``f = x`` for ``x < 0.95``; for ``x >= 0.95`` the process dies at once
    (``os._exit``), as a segfaulting native solver would: a point that kills its worker."""
    x = float(values["x"])
    if x >= 0.95:
        os._exit(3)
    return {"f": x}


def weight_stage(scenario: Any, folder: Path, options: Any) -> dict[str, Any]:
    """A stage in the form of :data:`spreadsim.chain.registry.STAGES` (``run(scenario, folder,
    options) -> summary``) with a nested summary: the weight of trolley and hopper [N],
    whether it ran in a main thread, its process id. A hopper mass of 5000 kg or more
    kills the process (a crashing native solver). Lets tests add a stage to the registry
    and study it like any other."""
    import threading

    mach = scenario.machine
    if mach.hopper.mass >= 5000.0:
        os._exit(7)
    g = scenario.environment.gravity
    (Path(folder) / "weight.txt").write_text(f"{(mach.trolley.mass + mach.hopper.mass) * g}\n", encoding="utf-8")
    return {
        "weight": {"trolley_N": mach.trolley.mass * g, "hopper_N": mach.hopper.mass * g},
        "label": scenario.name,
        "main_thread": threading.current_thread() is threading.main_thread(),
        "pid": os.getpid(),
    }
