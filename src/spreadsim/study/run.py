"""A whole study: design, sensitivity and optimization phases over one point store,
then the study dataset, the best designs and the constraint status.

``run_study`` computes; ``write_outputs`` writes ``results.parquet``, ``study.nc`` and
``summary.json``; figures are drawn by :mod:`spreadsim.plot.study` from the result.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from ..results import provenance, to_jsonable
from .designs import build_design, oat_design, saltelli_design
from .execute import Executor
from .optimize import constraint_matrix, objective_matrix, optimize_pareto, optimize_single
from .sensitivity import oat_effects, sobol_indices
from .spec import StudySpec, check_variable_keys, study_hash
from .store import PointStore

__all__ = ["StudyResult", "run_study", "write_outputs", "study_dataset"]


@dataclass
class StudyResult:
    """Everything a study computed.

    Attributes
    ----------
    frame : one row per stored design point (key, status, error, phase, variables,
        responses, ``feasible`` and one ``violation:<response>`` column per constraint).
    sensitivity : indices / effects per response (empty without ``[sensitivity]``).
    optimization : optimizer result (empty without ``[optimize]``).
    summary : the content of ``summary.json``.
    """

    spec: StudySpec
    frame: pd.DataFrame
    sensitivity: dict[str, Any] = field(default_factory=dict)
    optimization: dict[str, Any] = field(default_factory=dict)
    summary: dict[str, Any] = field(default_factory=dict)
    lost: dict[str, str] = field(default_factory=dict)


def run_study(spec: StudySpec, out: str | Path, client: Any, resume: bool = False, progress: bool = True) -> StudyResult:
    """Run every phase of ``spec`` on the dask ``client``, storing points in ``out``.

    Raises
    ------
    ScenarioError
        When ``out`` already holds a study and ``resume`` is false, or holds another study.
    """
    start = time.perf_counter()
    check_variable_keys(spec)
    store = PointStore(out, spec.names, spec.responses, study_hash(spec), resume=resume)
    n_before = len(store.done)
    executor = Executor(spec, store, client, progress=progress)
    sensitivity: dict[str, Any] = {}
    optimization: dict[str, Any] = {}
    if spec.design is not None:
        executor.evaluate(build_design(spec.variables, spec.design, spec.seed).points, "design")
    if spec.sensitivity is not None:
        sens = spec.sensitivity
        responses = list(sens.responses or spec.responses)
        if sens.method == "sobol":
            design = saltelli_design(spec.variables, sens, spec.seed)
            rows = executor.evaluate(design.points, "sensitivity")
            sensitivity = {"method": "sobol", "samples": sens.samples, "n_points": len(design.points), "responses": sobol_indices(spec.variables, rows, responses, sens.second_order, spec.seed)}
        else:
            nominal = spec.nominal_point()
            design = oat_design(spec.variables, sens.steps, nominal)
            rows = executor.evaluate(design.points, "sensitivity")
            sensitivity = {"method": "oat", "nominal": dict(zip(spec.names, nominal)), "responses": oat_effects(spec.variables, design, rows, responses)}
    if spec.optimize is not None:
        def evaluate(points: Any) -> pd.DataFrame:
            return executor.evaluate(points, "optimize")

        optimization = optimize_pareto(spec, evaluate) if spec.optimize_method == "nsga2" else optimize_single(spec, evaluate)
    frame = with_constraints(spec, store.frame())
    result = StudyResult(spec, frame, sensitivity, optimization, lost=dict(executor.lost))
    result.summary = _summary(result, computed=executor.computed, reused=n_before, wall=time.perf_counter() - start)
    return result


def with_constraints(spec: StudySpec, frame: pd.DataFrame) -> pd.DataFrame:
    """Add ``violation:<response>`` per constraint and ``feasible`` (status ok and every
    constraint satisfied)."""
    frame = frame.copy()
    violations = constraint_matrix(spec, frame)
    for j, c in enumerate(spec.constraints):
        frame[f"violation:{c.response}"] = violations[:, j]
    ok = (frame["status"] == "ok").to_numpy()
    frame["feasible"] = ok & (violations.sum(axis=1) == 0.0 if violations.size else ok)
    return frame


def best_designs(spec: StudySpec, frame: pd.DataFrame, count: int = 10) -> list[dict[str, Any]]:
    """Best feasible points: by the single objective (``count`` of them), or the
    non-dominated set of the objectives (all of it); without objectives, none."""
    if not spec.objectives:
        return []
    feasible = frame[frame["feasible"]]
    if feasible.empty:
        return []
    f = objective_matrix(spec, feasible)
    if f.shape[1] == 1:
        order = np.argsort(f[:, 0], kind="stable")[:count]
        chosen = feasible.iloc[order]
    else:
        from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

        front = NonDominatedSorting().do(f, only_non_dominated_front=True)
        chosen = feasible.iloc[np.sort(front)]
        chosen = chosen.sort_values(spec.objectives[0].response)
    cols = ["key"] + spec.names + list(spec.responses)
    return [dict(zip(cols, row)) for row in chosen[cols].itertuples(index=False)]


def _constraint_status(spec: StudySpec, frame: pd.DataFrame) -> list[dict[str, Any]]:
    ok = frame[frame["status"] == "ok"]
    status = []
    for c in spec.constraints:
        values = ok[c.response].to_numpy(dtype=float)
        viol = ok[f"violation:{c.response}"].to_numpy(dtype=float)
        status.append({
            "response": c.response, "max": c.max, "min": c.min,
            "satisfied": int((viol == 0).sum()), "violated": int((viol > 0).sum()),
            "range": [float(np.nanmin(values)), float(np.nanmax(values))] if values.size else None,
        })  # fmt: skip
    return status


def _summary(result: StudyResult, computed: int, reused: int, wall: float) -> dict[str, Any]:
    spec, frame = result.spec, result.frame
    counts = frame["status"].value_counts().to_dict()
    failures = frame[frame["status"] != "ok"]
    return {
        "study": spec.name,
        "stage": spec.stage,
        "variables": spec.names,
        "responses": list(spec.responses),
        "n_points": int(len(frame)),
        "n_ok": int(counts.get("ok", 0)),
        "n_invalid": int(counts.get("invalid", 0)),
        "n_failed": int(counts.get("failed", 0)),
        "n_feasible": int(frame["feasible"].sum()),
        "n_lost": len(result.lost),
        "n_computed_this_run": int(computed),
        "n_reused_from_store": int(reused),
        "wall_time_s": wall,
        "failures": [{"key": r.key, "status": r.status, "error": r.error} for r in failures[["key", "status", "error"]].head(50).itertuples(index=False)],
        "constraints": _constraint_status(spec, frame),
        "best_designs": best_designs(spec, frame),
        "sensitivity": result.sensitivity,
        "optimization": result.optimization,
        "provenance": provenance(study_hash=study_hash(spec)),
    }


def study_dataset(result: StudyResult) -> xr.Dataset:
    """The study as an xarray Dataset over ``point`` (key as coordinate)."""
    frame = result.frame
    ds = xr.Dataset(coords={"point": np.arange(len(frame))})
    ds = ds.assign_coords(key=("point", frame["key"].astype(str).to_numpy()))
    for col in frame.columns:
        if col == "key":
            continue
        values = frame[col].to_numpy()
        if values.dtype == object:
            values = values.astype(str)
        ds[col.replace(":", "_")] = ("point", values)
    for name in result.spec.names:
        ds[name.replace(":", "_")].attrs["role"] = "design variable"
    for name in result.spec.responses:
        ds[name.replace(":", "_")].attrs["role"] = "response"
    ds.attrs.update(study=result.spec.name, stage=result.spec.stage, study_hash=study_hash(result.spec))
    return ds


def _atomic_write(path: Path, write: Any) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    write(tmp)
    os.replace(tmp, path)


def write_outputs(result: StudyResult, out: str | Path) -> list[Path]:
    """Write ``results.parquet``, ``results.csv``, ``study.nc`` and ``summary.json``."""
    out = Path(out)
    paths = [out / "results.parquet", out / "results.csv", out / "study.nc", out / "summary.json"]
    _atomic_write(paths[0], lambda p: result.frame.to_parquet(p, index=False))
    _atomic_write(paths[1], lambda p: result.frame.to_csv(p, index=False))
    _atomic_write(paths[2], lambda p: study_dataset(result).to_netcdf(p, engine="h5netcdf"))
    text = json.dumps(to_jsonable(result.summary), indent=2, sort_keys=True) + "\n"
    _atomic_write(paths[3], lambda p: p.write_text(text, encoding="utf-8"))
    return paths
