"""Evaluation of a batch of design points by a stage: the function a dask task runs.

Three kinds of stage:

* ``simulate_rigid5`` / ``simulate_flex7``: the variants of a batch are integrated
  together by :func:`spreadsim.lagrange.simulation.simulate_batch` (numba ``prange``) when every
  response is one of its metrics (:data:`BATCH_RESPONSES`), else one
  :func:`spreadsim.lagrange.simulation.simulate` per point; the responses carry the names of
  ``simulate``'s ``summary.json`` either way.
* any other stage of :data:`spreadsim.chain.registry.STAGES`: its function runs per point in a
  child process (:mod:`spreadsim.study.child`; its own main thread, which gmsh needs,
  and a crash there fails only that point) in a temporary folder, and its summary
  (nested keys joined by dots) is read.
* ``python:module:function``: ``function(values) -> dict`` with the values keyed by
  variable name; for testing the machinery on analytic functions.

A point whose scenario does not validate is ``invalid`` with the validation error; a
point whose run raises is ``failed`` with the error, and so is one whose result fails one
of its own checks (:mod:`spreadsim.verdicts`) unless the study keeps failed results
(``--keep-failed``); none of them stops the batch.
"""

from __future__ import annotations

import importlib
import math
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from spreadsim.errors import SpreadsimError
from spreadsim.scenario import Scenario, ScenarioError, parse_scenario, set_dotted
from spreadsim.verdicts import describe_check, failed_checks

from .spec import PYTHON_STAGE_PREFIX, SIMULATE_STAGES

__all__ = [
    "PointResult",
    "BatchJob",
    "StageFailure",
    "evaluate_batch",
    "scenario_responses",
    "BATCH_RESPONSES",
    "flatten",
    "UNKNOWN_RESPONSE",
]

STATUS_OK = "ok"
STATUS_INVALID = "invalid"
STATUS_FAILED = "failed"

#: How the error of a point whose stage summary lacks a response begins.
UNKNOWN_RESPONSE = "unknown response"

#: responses available from a vectorized batch (summary key of ``simulate`` -> how)
BATCH_RESPONSES: tuple[str, ...] = (
    "peak_theta_x_rad",
    "peak_theta_y_rad",
    "peak_sway_x_m",
    "residual_theta_x_rad",
    "residual_theta_y_rad",
    "residual_sway_amplitude_rad",
    "residual_sway_amplitude_m",
    "peak_z_m",
    "t_end_s",
    "move_end_s",
    "solver.n_accepted",
)

#: responses computed from the scenario alone, added to every scenario stage's summary
SCENARIO_RESPONSES: tuple[str, ...] = (
    "beam_steel_mass_kg",
    "beam_static_deflection_m",
    "span_over_750_m",
    "move_end_s",
)


class StageFailure(SpreadsimError):
    """A stage raised, or its process died, for one design point (message as stored)."""


@dataclass(frozen=True)
class PointResult:
    """Outcome of one design point: ``status`` ``ok``/``invalid``/``failed``."""

    key: str
    status: str
    responses: dict[str, float] = field(default_factory=dict)
    error: str = ""
    wall_s: float = 0.0


@dataclass(frozen=True)
class BatchJob:
    """A batch of design points for one task (plain data, cheap to ship to a worker)."""

    stage: str
    names: tuple[str, ...]
    responses: tuple[str, ...]
    base: dict[str, Any]
    keys: tuple[str, ...]
    points: tuple[tuple[Any, ...], ...]
    fast: bool = False
    numba_threads: int = 0
    keep_failed: bool = False


def flatten(summary: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested summary dict -> ``{"a.b": value}``."""
    out: dict[str, Any] = {}
    for key, value in summary.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, name + "."))
        else:
            out[name] = value
    return out


def _number(value: Any) -> float:
    if value is None:
        return math.nan
    if isinstance(value, bool):
        return float(value)
    return float(value)


def point_scenario(base: dict[str, Any], names: Sequence[str], point: Sequence[Any]) -> Scenario:
    """The base scenario with the design variables set to ``point``, validated
    (``base`` is not modified)."""
    data = dict(base)
    for key, value in zip(names, point):
        set_dotted(data, key, value)
    return parse_scenario(data)


def scenario_responses(scenario: Scenario) -> dict[str, float]:
    """Responses that follow from the scenario alone: steel mass of the two cart beams
    [kg], static midspan deflection under trolley + hopper weight split on the two beams
    (simply supported, 48 EI) [m], the deflection limit span/750 [m] and the move end [s]."""
    from spreadsim.machine.shaping import drive_shapers
    from spreadsim.motion.moves import move_end_time
    from spreadsim.section import beam_steel_mass, section_properties

    beams = scenario.machine.beams
    props = section_properties(beams.section)
    weight = (scenario.machine.trolley.mass + scenario.machine.hopper.mass) * scenario.environment.gravity
    EI = beams.material.E * props.I_yy
    return {
        "beam_steel_mass_kg": 2.0 * beam_steel_mass(beams),
        "beam_static_deflection_m": 0.5 * weight * beams.span**3 / (48.0 * EI),
        "span_over_750_m": beams.span / 750.0,
        "move_end_s": move_end_time(scenario, drive_shapers(scenario)),
    }


def _pick(summary: dict[str, Any], responses: Sequence[str]) -> dict[str, float]:
    flat = flatten(summary)
    missing = [r for r in responses if r not in flat]
    if missing:
        available = ", ".join(sorted(k for k, v in flat.items() if isinstance(v, (int, float)) or v is None))
        raise SpreadsimError(
            f"{UNKNOWN_RESPONSE} {', '.join(missing)}: not in the stage summary; available: {available}"
        )
    return {r: _number(flat[r]) for r in responses}


def _error_text(exc: BaseException) -> str:
    if isinstance(exc, ScenarioError):
        return f"invalid scenario: {exc}"
    if isinstance(exc, StageFailure) or str(exc).startswith(UNKNOWN_RESPONSE):
        return str(exc)
    return f"{type(exc).__name__}: {exc}"


def _load_callable(stage: str) -> Callable[[dict[str, Any]], dict[str, Any]]:
    _, module, function = stage.split(":")
    return getattr(importlib.import_module(module), function)


def _evaluate_python(job: BatchJob) -> list[PointResult]:
    func = _load_callable(job.stage)
    out = []
    for key, point in zip(job.keys, job.points):
        start = time.perf_counter()
        try:
            result = func(dict(zip(job.names, point)))
            out.append(PointResult(key, STATUS_OK, _pick(result, job.responses), wall_s=time.perf_counter() - start))
        except ScenarioError as exc:
            out.append(PointResult(key, STATUS_INVALID, error=_error_text(exc)))
        except Exception as exc:  # a failing point is recorded, not raised
            out.append(PointResult(key, STATUS_FAILED, error=_error_text(exc), wall_s=time.perf_counter() - start))
    return out


def _validated(job: BatchJob) -> tuple[list[PointResult], list[tuple[str, Scenario]]]:
    invalid, valid = [], []
    for key, point in zip(job.keys, job.points):
        try:
            valid.append((key, point_scenario(job.base, job.names, point)))
        except ScenarioError as exc:
            invalid.append(PointResult(key, STATUS_INVALID, error=_error_text(exc)))
    return invalid, valid


def _batch_group(scenario: Scenario) -> tuple[Any, ...]:
    sim = scenario.simulation
    tables = (tuple(map(tuple, scenario.drive.x.force_table)), tuple(map(tuple, scenario.drive.y.force_table)))
    return (sim.t_end, sim.output_dt, sim.rtol, sim.atol, tables)


def _simulate_batched(model: str, job: BatchJob, valid: list[tuple[str, Scenario]]) -> list[PointResult]:
    from spreadsim.lagrange.simulation import STATUS_TEXT, simulation_metrics
    from spreadsim.machine.models import simulate_batch

    groups: dict[tuple[Any, ...], list[tuple[str, Scenario]]] = {}
    for key, scenario in valid:
        groups.setdefault(_batch_group(scenario), []).append((key, scenario))
    out = []
    for members in groups.values():
        start = time.perf_counter()
        ds = simulate_batch(model, [s for _, s in members])
        wall = (time.perf_counter() - start) / len(members)
        # every per-variant metric of the batch kernel (its BATCH_METRICS), by the name it gives it
        metrics = {name: ds[name].values for name, var in ds.data_vars.items() if var.dims == ("variant",)}
        for b, (key, scenario) in enumerate(members):
            m = {name: float(values[b]) for name, values in metrics.items()}
            if m["status"] != 0:
                text = STATUS_TEXT.get(int(m["status"]), "unknown failure")
                out.append(
                    PointResult(
                        key,
                        STATUS_FAILED,
                        error=f"SimulationError: {model} integration stopped at t = {m['t_reached']:.6g} s: {text}",
                        wall_s=wall,
                    )
                )
                continue
            derived = scenario_responses(scenario)
            values = {
                **simulation_metrics(
                    scenario.machine.hopper.length,
                    m["t_reached"],
                    derived["move_end_s"],
                    m["peak_theta_x"],
                    m["peak_theta_y"],
                    m["residual_theta_x"],
                    m["residual_theta_y"],
                    m["peak_abs_z"] if model == "flex7" else None,
                ),
                "t_end_s": m["t_reached"],
                "solver.n_accepted": m["n_accepted"],
                **derived,
            }
            # a metric the model lacks (rigid5: peak_z_m) or a run without a residual phase: NaN
            out.append(PointResult(key, STATUS_OK, {r: _number(values.get(r)) for r in job.responses}, wall_s=wall))
    return out


def _run_per_point(
    job: BatchJob, valid: list[tuple[str, Scenario]], run: Callable[[Scenario], dict[str, Any]]
) -> list[PointResult]:
    out = []
    for key, scenario in valid:
        start = time.perf_counter()
        try:
            summary = {**scenario_responses(scenario), **run(scenario)}
            failed = failed_checks(summary.get("checks"))
            if failed and not job.keep_failed:
                error = "checks failed: " + "; ".join(describe_check(c) for c in failed)
                out.append(PointResult(key, STATUS_FAILED, error=error, wall_s=time.perf_counter() - start))
                continue
            out.append(PointResult(key, STATUS_OK, _pick(summary, job.responses), wall_s=time.perf_counter() - start))
        except ScenarioError as exc:
            out.append(PointResult(key, STATUS_INVALID, error=_error_text(exc)))
        except Exception as exc:  # a failing point is recorded, not raised
            out.append(PointResult(key, STATUS_FAILED, error=_error_text(exc), wall_s=time.perf_counter() - start))
    return out


def _stage_runner(job: BatchJob) -> Callable[[Scenario], dict[str, Any]]:
    """Run the registry stage ``job.stage`` per scenario in a child process
    (:mod:`spreadsim.study.child`): its own main thread, and a crash there fails only
    that point."""
    import pickle
    import subprocess
    import sys

    from spreadsim.chain.registry import stage_by_name

    target = stage_by_name(job.stage).target

    def run(scenario: Scenario) -> dict[str, Any]:
        with tempfile.TemporaryDirectory(prefix="spreadsim-point-") as tmp:
            job_path, result_path = Path(tmp) / "job.pkl", Path(tmp) / "result.pkl"
            job_path.write_bytes(pickle.dumps((target, scenario.to_dict(), job.fast)))
            proc = subprocess.run(
                [sys.executable, "-m", "spreadsim.study.child", str(job_path), str(result_path)],
                capture_output=True,
                text=True,
            )
            if proc.returncode != 0 or not result_path.is_file():
                how = f"signal {-proc.returncode}" if proc.returncode < 0 else f"exit code {proc.returncode}"
                tail = " | ".join(proc.stderr.strip().splitlines()[-3:])
                raise StageFailure(f"stage {job.stage!r} process died ({how}){': ' + tail if tail else ''}")
            status, value = pickle.loads(result_path.read_bytes())
        if status == "invalid":
            raise ScenarioError("", value)
        if status == "error":
            raise StageFailure(value)
        return value

    return run


def evaluate_batch(job: BatchJob) -> list[PointResult]:
    """Evaluate every point of ``job``; never raises for a single point's failure."""
    if job.numba_threads > 0:
        import numba

        numba.set_num_threads(min(job.numba_threads, numba.config.NUMBA_NUM_THREADS))
    if job.stage.startswith(PYTHON_STAGE_PREFIX):
        return _evaluate_python(job)
    invalid, valid = _validated(job)
    if not valid:
        return invalid
    model = SIMULATE_STAGES.get(job.stage)
    if model is not None:
        if set(job.responses) <= set(BATCH_RESPONSES) | set(SCENARIO_RESPONSES):
            return invalid + _simulate_batched(model, job, valid)
        from spreadsim.machine.models import simulate

        return invalid + _run_per_point(job, valid, lambda s: simulate(model, s).summary.to_json())
    return invalid + _run_per_point(job, valid, _stage_runner(job))
