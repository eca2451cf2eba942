"""Sensitivity of the responses to the design variables: Sobol indices (SALib) and
one-at-a-time effects."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from .designs import Design, salib_problem
from .spec import Variable

__all__ = ["sobol_indices", "oat_effects"]


def sobol_indices(
    variables: Sequence[Variable], frame: pd.DataFrame, responses: Sequence[str], second_order: bool, seed: int
) -> dict[str, dict[str, Any]]:
    """First-order (``S1``) and total (``ST``) Sobol indices with 95 % bootstrap
    confidence half-widths, per response, from the rows of a Saltelli design in design
    order (SALib ``analyze.sobol``). A response with any non-finite value (failed
    points) gets ``{"error": ...}`` instead."""
    from SALib.analyze import sobol as salib_sobol

    problem = salib_problem(variables)
    names = [v.key for v in variables]
    out: dict[str, dict[str, Any]] = {}
    for response in responses:
        y = frame[response].to_numpy(dtype=float)
        bad = int((~np.isfinite(y)).sum())
        if bad:
            out[response] = {
                "error": f"{bad} of {len(y)} points have no finite value (failed or invalid); Sobol indices need all"
            }
            continue
        if float(np.var(y)) == 0.0:
            out[response] = {"error": "response is constant over the design"}
            continue
        res = salib_sobol.analyze(problem, y, calc_second_order=second_order, seed=seed, print_to_console=False)
        entry: dict[str, Any] = {
            "variables": names,
            "S1": [float(v) for v in res["S1"]],
            "S1_conf": [float(v) for v in res["S1_conf"]],
            "ST": [float(v) for v in res["ST"]],
            "ST_conf": [float(v) for v in res["ST_conf"]],
        }
        if second_order:
            entry["S2"] = np.nan_to_num(res["S2"], nan=0.0).tolist()
        out[response] = entry
    return out


def oat_effects(
    variables: Sequence[Variable], design: Design, frame: pd.DataFrame, responses: Sequence[str]
) -> dict[str, dict[str, Any]]:
    """One-at-a-time effects: for each response and variable, the response at the
    nominal point and its minimum, maximum and range (max - min) over the variable's
    sweep, plus the values along the sweep."""
    if design.labels is None:
        raise ValueError("oat_effects needs a one-at-a-time design")
    labels = np.asarray(design.labels)
    out: dict[str, dict[str, Any]] = {}
    for response in responses:
        y = frame[response].to_numpy(dtype=float)
        entry: dict[str, Any] = {
            "nominal": float(y[0]),
            "variables": [v.key for v in variables],
            "min": [],
            "max": [],
            "range": [],
            "sweeps": {},
        }
        for i, var in enumerate(variables):
            rows = np.flatnonzero(labels == var.key)
            values = y[rows]
            finite = values[np.isfinite(values)]
            lo = float(finite.min()) if finite.size else float("nan")
            hi = float(finite.max()) if finite.size else float("nan")
            entry["min"].append(lo)
            entry["max"].append(hi)
            entry["range"].append(hi - lo)
            entry["sweeps"][var.key] = {"x": [design.points[r][i] for r in rows], "y": [float(v) for v in values]}
        out[response] = entry
    return out
