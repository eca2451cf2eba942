"""Optimization over the design variables, each evaluation a stage run.

Single objective: ``scipy.optimize.differential_evolution`` with a vectorized objective
(each generation's population is one parallel evaluation) or a local
``scipy.optimize.minimize`` method; constraints enter as a penalty. Several
objectives: NSGA-II (pymoo) with the constraints as inequality constraints, each
generation one parallel evaluation. Points already in the store are not recomputed,
so a resumed optimization replays its earlier generations from the store.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pandas as pd

from .spec import StudySpec

__all__ = ["objective_matrix", "constraint_matrix", "optimize_single", "optimize_pareto"]

Evaluate = Callable[[Sequence[tuple[Any, ...]]], pd.DataFrame]


def objective_matrix(spec: StudySpec, frame: pd.DataFrame) -> np.ndarray:
    """Objectives to minimize, ``(n, n_obj)`` (``max`` objectives negated; NaN where a
    point failed)."""
    cols = [frame[o.response].to_numpy(dtype=float) * (1.0 if o.sense == "min" else -1.0) for o in spec.objectives]
    return np.column_stack(cols) if cols else np.zeros((len(frame), 0))


def constraint_matrix(spec: StudySpec, frame: pd.DataFrame) -> np.ndarray:
    """Constraint violations ``(n, n_con)``, 0 where satisfied (inf where unknown)."""
    cols = []
    for c in spec.constraints:
        values = frame[c.response].to_numpy(dtype=float)
        bounds = {b: frame[b].to_numpy(dtype=float) for b in c.bound_responses}
        cols.append(np.array([c.violation(v, {b: col[i] for b, col in bounds.items()}) for i, v in enumerate(values)]))
    return np.column_stack(cols) if cols else np.zeros((len(frame), 0))


def _penalized(spec: StudySpec, frame: pd.DataFrame) -> np.ndarray:
    assert spec.optimize is not None
    f = objective_matrix(spec, frame)[:, 0]
    violation = constraint_matrix(spec, frame).sum(axis=1)
    big = spec.optimize.penalty
    finite = np.isfinite(f) & np.isfinite(violation)
    return np.where(finite, f + big * np.where(np.isfinite(violation), violation, 0.0), 10.0 * big)


def _points(spec: StudySpec, x: np.ndarray) -> list[tuple[Any, ...]]:
    out = []
    for row in np.atleast_2d(x):
        values = []
        for var, v in zip(spec.variables, row):
            lo, hi = var.bounds()
            v = min(max(float(v), lo), hi)
            values.append(int(round(v)) if var.integer else v)
        out.append(tuple(values))
    return out


def optimize_single(spec: StudySpec, evaluate: Evaluate) -> dict[str, Any]:
    """Minimize the (penalized, sign-adjusted) single objective; returns the best point,
    its objective value, the number of evaluations and the optimizer's message."""
    from scipy.optimize import differential_evolution, minimize

    opt = spec.optimize
    assert opt is not None
    bounds = [var.bounds() for var in spec.variables]
    method = spec.optimize_method
    n_eval = 0

    def objective_columns(xt: np.ndarray) -> np.ndarray:  # (d, S) -> (S,)
        nonlocal n_eval
        x = np.asarray(xt, dtype=float).reshape(len(bounds), -1).T
        n_eval += len(x)
        return _penalized(spec, evaluate(_points(spec, x)))

    if method == "differential_evolution":
        res = differential_evolution(
            objective_columns,
            bounds,
            maxiter=opt.max_iterations,
            popsize=max(1, math.ceil(opt.population / len(bounds))),
            tol=opt.tolerance,
            rng=spec.seed,
            polish=False,
            vectorized=True,
            updating="deferred",
            integrality=[var.integer for var in spec.variables],
        )
    else:
        x0 = np.array([float(v) for v in spec.nominal_point()])
        res = minimize(
            lambda x: float(objective_columns(np.asarray(x)[:, None])[0]),
            x0,
            method="Nelder-Mead" if method == "nelder-mead" else "Powell",
            bounds=bounds,
            options={"maxiter": opt.max_iterations, "xatol": opt.tolerance, "fatol": opt.tolerance}
            if method == "nelder-mead"
            else {"maxiter": opt.max_iterations, "xtol": opt.tolerance, "ftol": opt.tolerance},
        )
    best = _points(spec, res.x)[0]
    row = evaluate([best]).iloc[0]
    sign = 1.0 if spec.objectives[0].sense == "min" else -1.0
    return {
        "method": method,
        "success": bool(res.success),
        "message": str(res.message),
        "n_evaluations": n_eval,
        "best": dict(zip(spec.names, best)),
        "objective": {spec.objectives[0].response: float(row[spec.objectives[0].response])},
        "penalized_objective": float(res.fun) * sign,
        "feasible": bool(constraint_matrix(spec, row.to_frame().T).sum() == 0.0),
    }


def optimize_pareto(spec: StudySpec, evaluate: Evaluate) -> dict[str, Any]:
    """NSGA-II (pymoo) over the objectives with the constraints as ``g <= 0``; returns
    the non-dominated feasible points of the final population."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    opt = spec.optimize
    assert opt is not None
    bounds = np.array([var.bounds() for var in spec.variables], dtype=float)
    n_con = len(spec.constraints)
    counter = {"n": 0}

    class _StudyProblem(Problem):
        def __init__(self) -> None:
            super().__init__(
                n_var=len(bounds), n_obj=len(spec.objectives), n_ieq_constr=n_con, xl=bounds[:, 0], xu=bounds[:, 1]
            )

        def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
            counter["n"] += len(x)
            frame = evaluate(_points(spec, x))
            f = objective_matrix(spec, frame)
            out["F"] = np.where(np.isfinite(f), f, 1e300)
            if n_con:
                g = constraint_matrix(spec, frame)
                out["G"] = np.where(np.isfinite(g), g, 1e300)  # 0 when satisfied: feasible

    res = minimize(
        _StudyProblem(), NSGA2(pop_size=opt.population), ("n_gen", opt.max_iterations), seed=spec.seed, verbose=False
    )
    xs = [] if res.X is None else np.atleast_2d(res.X)
    points = _points(spec, np.asarray(xs)) if len(xs) else []
    frame = evaluate(points) if points else None
    pareto = []
    for i, p in enumerate(points):
        assert frame is not None
        pareto.append(
            {**dict(zip(spec.names, p)), **{o.response: float(frame[o.response].iloc[i]) for o in spec.objectives}}
        )
    return {
        "method": "nsga2",
        "n_evaluations": counter["n"],
        "generations": opt.max_iterations,
        "population": opt.population,
        "pareto": pareto,
    }
