"""A whole study: design, sensitivity and optimization phases over one point store,
then the study dataset, the best designs and the constraint status.

``run_study`` computes; ``write_outputs`` writes ``results.parquet``, ``results.csv``,
``study.nc`` (CF-1.10: long names and units of variables and responses) and ``summary.json``;
figures are drawn by :mod:`spreadsim.plot.study` from the result.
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

from spreadsim.results import csv_column, csv_column_unit, provenance, to_jsonable, write_netcdf

from .designs import build_design, oat_design, saltelli_design
from .estimate import check_responses, check_stage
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


def run_study(
    spec: StudySpec,
    out: str | Path,
    client: Any,
    resume: bool = False,
    progress: bool = True,
    keep_failed: bool = False,
) -> StudyResult:
    """Run every phase of ``spec`` on the dask ``client``, storing points in ``out``.

    ``keep_failed``: keep the responses of points whose result fails one of its own checks
    (else such a point is ``failed``, its failed checks as its error).

    Raises
    ------
    ScenarioError
        When ``out`` already holds a study and ``resume`` is false, or holds another study;
        when the stage cannot be imported or a response is none of the stage's (before any
        point, or on the first batch of points where the stage does not declare its keys).
    """
    start = time.perf_counter()
    check_variable_keys(spec)
    check_stage(spec)
    check_responses(spec)
    store = PointStore(out, spec.names, spec.responses, study_hash(spec), resume=resume)
    n_before = len(store.done)
    executor = Executor(spec, store, client, progress=progress, keep_failed=keep_failed)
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
            sensitivity = {
                "method": "sobol",
                "samples": sens.samples,
                "n_points": len(design.points),
                "responses": sobol_indices(spec.variables, rows, responses, sens.second_order, spec.seed),
            }
        else:
            nominal = spec.nominal_point()
            design = oat_design(spec.variables, sens.steps, nominal)
            rows = executor.evaluate(design.points, "sensitivity")
            sensitivity = {
                "method": "oat",
                "nominal": dict(zip(spec.names, nominal)),
                "responses": oat_effects(spec.variables, design, rows, responses),
            }
    if spec.optimize is not None:

        def evaluate(points: Any) -> pd.DataFrame:
            return executor.evaluate(points, "optimize")

        optimization = (
            optimize_pareto(spec, evaluate) if spec.optimize_method == "nsga2" else optimize_single(spec, evaluate)
        )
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
        "failures": [
            {"key": r.key, "status": r.status, "error": r.error}
            for r in failures[["key", "status", "error"]].head(50).itertuples(index=False)
        ],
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
    for name, (long_name, units) in _cf_table(result.spec, frame).items():
        if name in ds.variables:
            ds[name].attrs.update(long_name=long_name, units=units)
    return ds


#: CF units of the summary-key suffixes of the stages' responses (``peak_z_m`` -> m)
RESPONSE_UNITS = {
    "m": "m",
    "s": "s",
    "rad": "rad",
    "kg": "kg",
    "hz": "Hz",
    "Hz": "Hz",
    "N": "N",
    "Nm": "N m",
    "Pa": "Pa",
    "J": "J",
    "rel": "1",
    "ratio": "1",
    "percent": "%",
    "m2": "m^2",
    "m3": "m^3",
}


def variable_unit(key: str) -> str | None:
    """CF unit of the scenario value at dotted ``key`` (from its description's ``[unit]``;
    ``-`` is ``1``), or None when the scenario does not say."""
    import typing

    from pydantic import BaseModel

    from spreadsim.scenario import Scenario

    model: Any = Scenario
    field_info = None
    for part in key.split("."):
        fields = getattr(model, "model_fields", {})
        if part not in fields:
            return None
        field_info = fields[part]
        model = next(
            (
                a
                for a in (field_info.annotation, *typing.get_args(field_info.annotation))
                if isinstance(a, type) and issubclass(a, BaseModel)
            ),
            None,
        )
    text = (field_info.description or "") if field_info is not None else ""
    if model is not None or not text.endswith("]"):
        return None
    unit = text.rsplit("[", 1)[1].rstrip("]").split(":")[0].strip()
    return "1" if unit in ("-", "") else unit


def response_unit(name: str) -> str | None:
    """CF unit of a response named ``..._<unit>`` (:data:`RESPONSE_UNITS`), or None."""
    suffix = name.rsplit("_", 1)[-1]
    return RESPONSE_UNITS.get(suffix) if "_" in name else None


def _cf_table(spec: StudySpec, frame: pd.DataFrame) -> dict[str, tuple[str, str]]:
    """Long names and units of the variables of ``study.nc`` (an undeclared unit: ``1``, said in the long name)."""

    def unit_or_note(unit: str | None, long_name: str) -> tuple[str, str]:
        return (long_name, unit) if unit else (f"{long_name} (unit not declared)", "1")

    table = {
        "point": ("design point", "1"),
        "key": ("design point key (hash of its variables)", "1"),
        "status": ("evaluation status (ok, invalid, failed, lost)", "1"),
        "error": ("error message of the point", "1"),
        "phase": ("study phase that asked for the point", "1"),
        "wall_s": ("wall time of the point's evaluation", "s"),
        "feasible": ("all constraints met", "1"),
    }
    for name in spec.names:
        table[name.replace(":", "_")] = unit_or_note(
            None if spec.is_python else variable_unit(name), f"design variable {name}"
        )
    for name in spec.responses:
        table[name.replace(":", "_")] = unit_or_note(response_unit(name), f"response {name}")
    for col in frame.columns:
        if str(col).startswith("violation:"):
            response = str(col).split(":", 1)[1]
            table[str(col).replace(":", "_")] = unit_or_note(
                response_unit(response), f"constraint violation of {response} (> 0: violated)"
            )
    return table


def csv_header(spec: StudySpec, frame: pd.DataFrame) -> dict[str, str]:
    """Column names of ``results.csv``: ``name_unit`` for every number (the units of
    ``study.nc``; ``_1`` when dimensionless or undeclared), unchanged for text and flags
    and for names that already end in their unit (``peak_z_m``). ``results.parquet``
    keeps the plain names."""
    table = _cf_table(spec, frame)
    header = {}
    for col in frame.columns:
        name = str(col)
        if (
            not pd.api.types.is_numeric_dtype(frame[col])
            or pd.api.types.is_bool_dtype(frame[col])
            or csv_column_unit(name) is not None
        ):
            continue
        unit = table.get(name.replace(":", "_"), ("", "1"))[1]
        try:
            header[name] = csv_column(name, unit)
        except ValueError:  # a unit outside the project's CSV spellings: written as it is
            header[name] = f"{name}_{unit.replace(' ', '')}"
    return header


def _atomic_write(path: Path, write: Any) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    write(tmp)
    os.replace(tmp, path)


def _base_scenario(spec: StudySpec) -> Any:
    from spreadsim.scenario import load_scenario

    return load_scenario(
        None if spec.base.scenario == "paper" else Path(spec.folder) / spec.base.scenario, list(spec.base.set)
    )


def write_outputs(result: StudyResult, out: str | Path) -> list[Path]:
    """Write ``results.parquet``, ``results.csv``, ``study.nc`` and ``summary.json``."""
    out = Path(out)
    paths = [out / "results.parquet", out / "results.csv", out / "study.nc", out / "summary.json"]
    _atomic_write(paths[0], lambda p: result.frame.to_parquet(p, index=False))
    _atomic_write(
        paths[1], lambda p: result.frame.rename(columns=csv_header(result.spec, result.frame)).to_csv(p, index=False)
    )
    base = None if result.spec.is_python else _base_scenario(result.spec)
    write_netcdf(
        study_dataset(result),
        paths[2],
        command=f"study {result.spec.name}",
        scenario=base,
        title=f"spreadsim design study {result.spec.name}",
    )
    text = json.dumps(to_jsonable(result.summary), indent=2, sort_keys=True) + "\n"
    _atomic_write(paths[3], lambda p: p.write_text(text, encoding="utf-8"))
    return paths
