"""``spreadsim run`` stages ``simulate_rigid5`` and ``simulate_flex7``: the compiled Lagrange
model of :mod:`spreadsim.lagrange.simulation` run on the scenario, its check against the
pendulum, its files and figures."""

from __future__ import annotations

import logging
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from spreadsim.artifacts import StageOptions
from spreadsim.lagrange.simulation import SimulationResults, check_move_ends, simulate
from spreadsim.machine.shaping import drive_shapers
from spreadsim.plot.timeseries import plot_simulation
from spreadsim.scenario import Scenario, with_values
from spreadsim.verdicts import Check, check, fast_changes

__all__ = ["FAST_RTOL", "residual_sway_frequency", "simulation_checks", "run_simulation", "stage_rigid5", "stage_flex7"]

#: Loosest relative tolerance of a fast run (``--fast``) [-].
FAST_RTOL = 1e-6


def residual_sway_frequency(t: np.ndarray, theta: np.ndarray, after: float) -> float | None:
    """Frequency [Hz] of the sway angle ``theta`` after time ``after`` [s], from its upward
    zero crossings about the mean (None: fewer than three crossings)."""
    t, theta = np.asarray(t, dtype=float), np.asarray(theta, dtype=float)
    keep = t > after
    if keep.sum() < 10:
        return None
    t, th = t[keep], theta[keep] - np.mean(theta[keep])
    s = np.sign(th)
    idx = np.nonzero((s[:-1] < 0) & (s[1:] >= 0))[0]
    if idx.size < 3:
        return None
    tc = t[idx] - th[idx] * (t[idx + 1] - t[idx]) / (th[idx + 1] - th[idx])
    return float((idx.size - 1) / (tc[-1] - tc[0]))


def simulation_checks(model: str, scenario: Scenario, results: SimulationResults) -> list[Check]:
    """The simulate stage's check: the residual sway after the move against the pendulum
    on a held trolley, ``sqrt(g/l)/(2 pi)``."""

    ds = results.dataset
    after = float(results.summary.move_end_s or 0.0) + 1.0
    f = residual_sway_frequency(ds["t"].values, ds["theta_x"].values, after)
    length, g = scenario.machine.hopper.length, scenario.environment.gravity
    return [
        check(
            "analytic",
            f"{model}: residual sway frequency after the move against the pendulum",
            f,
            math.sqrt(g / length) / (2 * math.pi),
            "pendulum on a held trolley, f = √(g/l)/(2π)",
            "Hz",
            0.03,
            note="3 %: the servo holds the trolley through a finite bandwidth, so the trolley gives a little and the "
            "sway is slightly slower than on a fixed point (the free trolley would be √((M+m)/M) faster)"
            + ("" if f is not None else f"; fewer than three sway periods after t = {after:g} s"),
        )
    ]


def run_simulation(
    model: str, scenario: Scenario, folder: Path, fast: bool = False, plots: bool = True
) -> dict[str, Any]:
    """Simulate ``model`` and write its results (and, with ``plots``, its figures) into
    ``folder``; returns the summary (``fast``: a looser tolerance, rtol >= :data:`FAST_RTOL`,
    recorded in ``fast_changes``) with its ``checks``: the run's own (energy balance, bounded response) and
    :func:`simulation_checks`. A move that does not end before ``simulation.t_end`` is refused
    (:func:`~spreadsim.lagrange.simulation.check_move_ends`); the drives are shaped by the
    scenario's shapers (:func:`~spreadsim.machine.shaping.drive_shapers`)."""
    t0 = time.perf_counter()
    changes: dict[str, list[Any]] = {}
    if fast:
        rtol = scenario.simulation.rtol
        changes = fast_changes({"simulation.rtol": (rtol, max(rtol, FAST_RTOL))})
        scenario = with_values(scenario, {"simulation.rtol": max(rtol, FAST_RTOL)})
    shapers = drive_shapers(scenario)
    check_move_ends(scenario, shapers)
    results = simulate(model, scenario, shapers)
    results.summary.add_checks(simulation_checks(model, scenario, results))
    if fast:
        results.summary.fast_changes = changes
    solver = results.summary.solver or {}
    logging.getLogger(__name__).info(
        "%s: %s; %s, %s accepted / %s rejected steps, %s right-hand sides, rtol %g, atol %g; simulated %g s",
        model,
        solver.get("method"),
        solver.get("message"),
        solver.get("n_accepted"),
        solver.get("n_rejected"),
        solver.get("n_rhs"),
        solver.get("rtol", float("nan")),
        solver.get("atol", float("nan")),
        results.summary.t_end_s,
    )
    if plots:
        plot_simulation(results.dataset, folder)
    results.summary.wall_time_s = time.perf_counter() - t0
    results.write(folder)
    return results.summary.to_json()


def stage_rigid5(scenario: Scenario, folder: Path, options: StageOptions) -> dict[str, Any]:
    """``spreadsim run`` stage: simulate rigid5 and write its results and figures."""
    return run_simulation("rigid5", scenario, folder, options.fast)


def stage_flex7(scenario: Scenario, folder: Path, options: StageOptions) -> dict[str, Any]:
    """``spreadsim run`` stage: simulate flex7 and write its results and figures."""
    return run_simulation("flex7", scenario, folder, options.fast)
