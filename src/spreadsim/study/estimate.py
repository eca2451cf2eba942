"""What a study asks for before it starts: its stage can be imported, its responses are
ones the stage gives, and its work — the number of design points times the work of one
point — is within the limits of :mod:`spreadsim.stages.workload` (or ``--allow-large``).

Every check here runs before the cluster starts, so a typo in a response name or a stage
path is one line (exit code 2) instead of a study of failed points.
"""

from __future__ import annotations

import importlib
import math
from typing import Any

from spreadsim.scenario import ScenarioError, parse_scenario
from spreadsim.stages.workload import Estimate, Work, stage_work

from .evaluate import BATCH_RESPONSES, SCENARIO_RESPONSES
from .spec import SIMULATE_STAGES, StudySpec

__all__ = ["check_stage", "check_responses", "study_points", "study_work", "COMPUTE_KINDS"]

#: The kinds of work (:data:`spreadsim.stages.workload.LIMITS`) that add up over the points
#: of a study; the others (output, snapshots) are per point (a point's files are removed
#: when its responses are read).
COMPUTE_KINDS = ("ode", "multibody", "cfd", "fe", "random")


def _stage_function(spec: StudySpec) -> Any:
    """The function the study runs per point, imported (a registry stage's or the Python one)."""
    if spec.is_python:
        _, module, function = spec.stage.split(":")
        target = f"{module}:{function}"
    else:
        from spreadsim.chain.registry import stage_by_name

        target = stage_by_name(spec.stage).target
        module, function = target.split(":")
    try:
        func = getattr(importlib.import_module(module), function)
    except (ImportError, AttributeError) as exc:  # ModuleNotFoundError is an ImportError
        raise ScenarioError("study stage", f"cannot import {target}: {type(exc).__name__}: {exc}") from None
    if not callable(func):
        raise ScenarioError("study stage", f"{target} is not a function")
    return func


def check_stage(spec: StudySpec) -> None:
    """The study's stage can be imported (a registry stage's module and its libraries, or
    the ``python:module:function``).

    Raises
    ------
    ScenarioError
        On ``study stage``, naming what cannot be imported and why.
    """
    _stage_function(spec)


def check_responses(spec: StudySpec) -> None:
    """Every response is one the stage gives: a key of its summary (the first part of a
    dotted key: ``solver.n_accepted``) from the registry's ``Stage.summary_keys``, or a
    response computed from the scenario (:data:`~spreadsim.study.evaluate.SCENARIO_RESPONSES`).
    A Python stage declares its responses as the function's ``responses`` attribute; one
    without it, or a registry stage without ``summary_keys``, is not checked here (an unknown
    response then fails every point, which the study reports as an input error).

    Raises
    ------
    ScenarioError
        On ``study responses``, naming the unknown responses and the accepted ones.
    """
    if spec.is_python:
        declared = getattr(_stage_function(spec), "responses", None)
        if declared is None:
            return
        known = set(declared)
    else:
        from spreadsim.chain.registry import stage_by_name

        keys = stage_by_name(spec.stage).summary_keys
        if not keys:
            return
        known = set(keys) | set(SCENARIO_RESPONSES)
        if spec.stage in SIMULATE_STAGES:
            known |= set(BATCH_RESPONSES)
    unknown = [r for r in spec.responses if r not in known and r.split(".", 1)[0] not in known]
    if unknown:
        raise ScenarioError(
            "study responses",
            f"{', '.join(repr(r) for r in unknown)} {'is' if len(unknown) == 1 else 'are'} no response of stage "
            f"{spec.stage!r}; accepted: {', '.join(sorted(known))} (nested keys joined with dots)",
        )


def study_points(spec: StudySpec) -> int:
    """About how many design points the study computes: its design, its sensitivity
    sampling and its optimizer's evaluations (points shared between phases count once each
    time; the store computes them once)."""
    d = len(spec.variables)
    n = 0
    if spec.design is not None:
        if spec.design.method == "full_factorial":
            n += math.prod(len(v.levels) if v.levels is not None else spec.design.levels for v in spec.variables)
        else:
            n += spec.design.samples
    if spec.sensitivity is not None:
        sens = spec.sensitivity
        if sens.method == "sobol":
            n += sens.samples * ((2 * d + 2) if sens.second_order else (d + 2))
        else:
            n += 1 + sum((len(v.levels) if v.levels is not None else sens.steps) for v in spec.variables)
    if spec.optimize is not None:
        opt, method = spec.optimize, spec.optimize_method
        if method in ("differential_evolution", "nsga2"):
            n += opt.population * (opt.max_iterations + 1)
        else:
            n += opt.max_iterations * (d + 1)
    return max(n, 1)


def study_work(spec: StudySpec) -> Estimate:
    """The study's work: the work of one point of its stage on the base scenario
    (:func:`~spreadsim.stages.workload.stage_work`, ``execution.fast``), its computing
    summed over :func:`study_points` points. Nothing for a Python stage."""
    if spec.is_python:
        return Estimate()
    one = stage_work(spec.stage, parse_scenario(spec.base_scenario_dict()), spec.execution.fast)
    n = study_points(spec)
    works: list[Work] = []
    for w in one.works:
        works.append(w)
        if w.kind in COMPUTE_KINDS and n > 1:
            works.append(w.times(n, f"{n} design points"))
    return Estimate(works, list(one.warnings))
