"""Designs of experiments over the design variables: full factorial, Latin hypercube,
scrambled Sobol sequences (:mod:`scipy.stats.qmc`), Saltelli samples for Sobol indices
(SALib) and one-at-a-time sweeps.

Every design is built in the unit hypercube and mapped to variable values by each
variable's distribution (:func:`from_unit`); a design point is a tuple of values in
variable order, identified by :func:`point_key`, a hash of its exact values.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats
from scipy.stats import qmc

from .spec import DesignSpec, SensitivitySpec, Variable

__all__ = [
    "Design",
    "point_key",
    "from_unit",
    "build_design",
    "full_factorial",
    "sample_design",
    "saltelli_design",
    "oat_design",
]

Point = tuple[Any, ...]


@dataclass(frozen=True)
class Design:
    """Design points (tuples in variable order) and, per point, an optional label
    (for one-at-a-time designs: the variable being varied)."""

    points: list[Point]
    labels: list[str] | None = None

    @property
    def keys(self) -> list[str]:
        return [point_key(p) for p in self.points]


def point_key(point: Sequence[Any]) -> str:
    """Stable identifier of a design point: hash of its exact values (floats by repr)."""
    blob = json.dumps([_plain(v) for v in point], separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    return value


def _value(var: Variable, u: float) -> Any:
    """Map ``u`` in [0, 1) to a value of ``var``."""
    if var.levels is not None:
        n = len(var.levels)
        return var.levels[min(int(math.floor(u * n)), n - 1)]
    lo, hi = var.bounds()
    if var.distribution == "uniform":
        x = lo + u * (hi - lo)
    elif var.distribution == "loguniform":
        x = math.exp(math.log(lo) + u * (math.log(hi) - math.log(lo)))
    else:  # truncated normal
        assert var.mean is not None and var.std is not None
        a, b = (lo - var.mean) / var.std, (hi - var.mean) / var.std
        x = float(stats.truncnorm.ppf(u, a, b, loc=var.mean, scale=var.std))
    if var.integer:
        return int(min(max(round(x), math.ceil(lo)), math.floor(hi)))
    return float(min(max(x, lo), hi))


def from_unit(variables: Sequence[Variable], unit: np.ndarray) -> list[Point]:
    """Map rows of a unit-hypercube sample ``(n, d)`` to design points."""
    unit = np.atleast_2d(np.asarray(unit, dtype=float))
    if unit.shape[1] != len(variables):
        raise ValueError(f"sample has {unit.shape[1]} columns for {len(variables)} variables")
    return [tuple(_value(v, float(u)) for v, u in zip(variables, row)) for row in unit]


def _grid(var: Variable, levels: int) -> list[Any]:
    if var.levels is not None:
        return list(var.levels)
    lo, hi = var.bounds()
    if var.distribution == "loguniform":
        values = np.geomspace(lo, hi, levels)
    else:
        values = np.linspace(lo, hi, levels)
    if var.integer:
        return sorted({int(round(v)) for v in values})
    return [float(v) for v in values]


def full_factorial(variables: Sequence[Variable], levels: int) -> Design:
    """Every combination of the variables' levels (ranged variables: ``levels`` equally
    spaced values, geometric for ``loguniform``), last variable fastest."""
    return Design(list(itertools.product(*(_grid(v, levels) for v in variables))))


def sample_design(variables: Sequence[Variable], method: str, samples: int, seed: int, scramble: bool = True) -> Design:
    """``samples`` points of a Latin hypercube (``lhs``), a scrambled Sobol sequence
    (``sobol``; a power of 2 keeps its balance) or plain random sampling (``random``)."""
    d = len(variables)
    if method == "lhs":
        unit = qmc.LatinHypercube(d=d, scramble=scramble, rng=seed).random(samples)
    elif method == "sobol":
        unit = qmc.Sobol(d=d, scramble=scramble, rng=seed).random(samples)
    elif method == "random":
        unit = np.random.default_rng(seed).random((samples, d))
    else:
        raise ValueError(f"unknown sampling method {method!r}")
    return Design(from_unit(variables, unit))


def build_design(variables: Sequence[Variable], spec: DesignSpec, seed: int) -> Design:
    """The design of a study's ``[design]`` table."""
    if spec.method == "full_factorial":
        return full_factorial(variables, spec.levels)
    return sample_design(variables, spec.method, spec.samples, seed, spec.scramble)


def salib_problem(variables: Sequence[Variable]) -> dict[str, Any]:
    """SALib problem over the unit hypercube (values are mapped by :func:`from_unit`, so
    the indices refer to the variables' own distributions)."""
    return {"num_vars": len(variables), "names": [v.key for v in variables], "bounds": [[0.0, 1.0]] * len(variables)}


def saltelli_design(variables: Sequence[Variable], spec: SensitivitySpec, seed: int) -> Design:
    """Saltelli's extension of a Sobol sequence (SALib ``sample.sobol``) for Sobol indices;
    ``N (D + 2)`` points (``N (2 D + 2)`` with second order), in SALib's order."""
    from SALib.sample import sobol as salib_sobol

    unit = salib_sobol.sample(salib_problem(variables), spec.samples, calc_second_order=spec.second_order, seed=seed)
    return Design(from_unit(variables, unit))


def oat_design(variables: Sequence[Variable], steps: int, nominal: Sequence[Any]) -> Design:
    """One-at-a-time: the nominal point, then each variable over its grid (``steps``
    values or its levels) with the others at their nominal values."""
    points: list[Point] = [tuple(nominal)]
    labels = ["nominal"]
    for i, var in enumerate(variables):
        for value in _grid(var, steps):
            p = list(nominal)
            p[i] = value
            points.append(tuple(p))
            labels.append(var.key)
    return Design(points, labels)
