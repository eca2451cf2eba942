"""Study files: the TOML description of a design study, validated into a frozen spec.

A study names a base scenario, the design variables (dotted scenario keys with a range
and a distribution, or a list of levels), the stage to run per design point, the
responses to collect (keys of that stage's ``summary.json``, nested keys joined with
dots), constraints on responses, objectives, and the analyses to run (a design of
experiments, a sensitivity analysis, an optimization). See ``docs/study.md``.
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from spreadsim.errors import InputFileError
from spreadsim.scenario import ScenarioError, apply_overrides, dotted_value, load_scenario

__all__ = [
    "Variable",
    "Constraint",
    "Objective",
    "DesignSpec",
    "SensitivitySpec",
    "OptimizeSpec",
    "ExecutionSpec",
    "StudySpec",
    "load_study",
    "parse_study",
    "check_variable_keys",
    "study_hash",
    "PYTHON_STAGE_PREFIX",
    "SIMULATE_STAGES",
]

#: ``stage = "python:module:function"`` runs a plain Python callable (no scenario).
PYTHON_STAGE_PREFIX = "python:"

#: Stages evaluated in vectorized batches with :func:`spreadsim.lagrange.simulation.simulate_batch`.
SIMULATE_STAGES: dict[str, str] = {"simulate_rigid5": "rigid5", "simulate_flex7": "flex7"}


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Variable(_Section):
    """One design variable.

    ``key`` is the dotted scenario key (for a Python stage: the argument name). Either
    ``range = [low, high]`` (with ``distribution``) or ``levels = [...]`` is given.
    ``distribution`` ``uniform`` and ``loguniform`` use the range; ``normal`` uses
    ``mean`` and ``std`` and is truncated to the range when a range is given.
    """

    key: str
    range: tuple[float, float] | None = None
    levels: tuple[float | int | str | bool, ...] | None = None
    distribution: Literal["uniform", "loguniform", "normal"] = "uniform"
    mean: float | None = None
    std: float | None = Field(None, gt=0.0)
    integer: bool = False
    nominal: float | int | str | bool | None = None

    @model_validator(mode="after")
    def _check(self) -> Variable:
        if (self.range is None) == (self.levels is None):
            raise ValueError("give either range = [low, high] or levels = [...]")
        if self.range is not None:
            lo, hi = self.range
            if not hi > lo:
                raise ValueError(f"range must be [low, high] with high > low (got {list(self.range)})")
            if self.distribution == "loguniform" and lo <= 0.0:
                raise ValueError("loguniform needs a range with low > 0")
        if self.levels is not None and len(self.levels) < 1:
            raise ValueError("levels must not be empty")
        if self.distribution == "normal" and (self.mean is None or self.std is None):
            raise ValueError("distribution 'normal' needs mean and std")
        return self

    @property
    def is_continuous(self) -> bool:
        return self.range is not None

    def bounds(self) -> tuple[float, float]:
        """``(low, high)`` of a ranged variable."""
        if self.range is not None:
            return self.range
        raise ValueError(f"variable {self.key!r} has levels, not a range")

    def nominal_value(self, base: Any = None) -> Any:
        """The value held fixed in one-at-a-time studies: ``nominal``, else the base
        scenario's value when it lies in the range, else the mid-range / middle level."""
        if self.nominal is not None:
            return self.nominal
        if self.range is not None:
            lo, hi = self.range
            if isinstance(base, (int, float)) and not isinstance(base, bool) and lo <= base <= hi:
                return base
            mid = self.mean if self.distribution == "normal" and self.mean is not None else 0.5 * (lo + hi)
            return round(mid) if self.integer else mid
        assert self.levels is not None
        if base in self.levels:
            return base
        return self.levels[len(self.levels) // 2]


class Constraint(_Section):
    """A bound on a response: ``min <= response <= max`` (either or both). A bound is a
    number or the name of another response, e.g. ``max = "span_over_750_m"`` for a
    deflection limit that follows the span of each design point."""

    response: str
    max: float | str | None = None
    min: float | str | None = None

    @model_validator(mode="after")
    def _check(self) -> Constraint:
        if self.max is None and self.min is None:
            raise ValueError("a constraint needs max or min")
        return self

    @property
    def bound_responses(self) -> list[str]:
        """Responses the bounds refer to."""
        return [b for b in (self.max, self.min) if isinstance(b, str)]

    def violation(self, value: float, row: dict[str, float] | None = None) -> float:
        """Amount by which ``value`` violates the constraint (0 when satisfied, inf when
        the value or a bound is NaN); ``row`` holds the responses a bound refers to."""

        def bound(b: float | str) -> float:
            return float(row[b]) if isinstance(b, str) and row is not None else float(b)

        if value is None or not math.isfinite(value):
            return math.inf
        v = 0.0
        for b, sign in ((self.max, 1.0), (self.min, -1.0)):
            if b is None:
                continue
            limit = bound(b)
            if not math.isfinite(limit):
                return math.inf
            v = max(v, sign * (value - limit))
        return v


class Objective(_Section):
    response: str
    sense: Literal["min", "max"] = "min"


class DesignSpec(_Section):
    """Design of experiments: ``full_factorial``, ``lhs`` (Latin hypercube), ``sobol``
    (scrambled Sobol sequence) or ``random``; ``samples`` points (not for full factorial,
    where ranged variables get ``levels`` equally spaced values)."""

    method: Literal["full_factorial", "lhs", "sobol", "random"] = "lhs"
    samples: int = Field(64, ge=1, le=10_000_000)
    levels: int = Field(3, ge=2, le=1000)
    scramble: bool = True


class SensitivitySpec(_Section):
    """``sobol``: Saltelli/Sobol sampling and Sobol indices (SALib) with ``samples`` base
    points (a power of 2; N(D+2) runs, N(2D+2) with second order). ``oat``: one variable
    at a time over ``steps`` values (or its levels), the others at their nominal value."""

    method: Literal["sobol", "oat"] = "sobol"
    samples: int = Field(1024, ge=2, le=10_000_000)
    steps: int = Field(5, ge=2, le=1000)
    second_order: bool = False
    responses: tuple[str, ...] | None = None

    @model_validator(mode="after")
    def _check(self) -> SensitivitySpec:
        if self.method == "sobol" and self.samples & (self.samples - 1):
            raise ValueError(f"samples must be a power of 2 for Sobol indices (got {self.samples})")
        return self


class OptimizeSpec(_Section):
    """Single objective: ``differential_evolution`` (population evaluated in parallel) or a
    local ``scipy.optimize.minimize`` method (``nelder-mead``, ``powell``). Several
    objectives: ``nsga2`` (pymoo), giving the Pareto set."""

    method: Literal["differential_evolution", "nelder-mead", "powell", "nsga2"] | None = None
    max_iterations: int = Field(50, ge=1, le=100_000)
    population: int = Field(16, ge=4, le=100_000)
    tolerance: float = Field(1e-6, ge=0.0)
    penalty: float = Field(1e6, ge=0.0)


class ExecutionSpec(_Section):
    """``batch_size`` points per dask task (0: chosen from the stage and the design size)."""

    batch_size: int = Field(0, ge=0, le=1_000_000)
    fast: bool = False


class Base(_Section):
    scenario: str = "paper"
    set: tuple[str, ...] = ()


class StudySpec(_Section):
    """A validated study file. ``folder`` is where relative paths are resolved from."""

    name: str = "study"
    description: str = ""
    stage: str
    seed: int = 0
    base: Base = Base()
    variables: tuple[Variable, ...]
    responses: tuple[str, ...]
    constraints: tuple[Constraint, ...] = ()
    objectives: tuple[Objective, ...] = ()
    design: DesignSpec | None = None
    sensitivity: SensitivitySpec | None = None
    optimize: OptimizeSpec | None = None
    execution: ExecutionSpec = ExecutionSpec()
    folder: str = "."

    @model_validator(mode="after")
    def _check(self) -> StudySpec:
        keys = [v.key for v in self.variables]
        if not keys:
            raise ValueError("at least one design variable is needed")
        if len(set(keys)) != len(keys):
            raise ValueError("design variables must be distinct")
        if not self.responses:
            raise ValueError("at least one response is needed")
        for item in list(self.constraints) + list(self.objectives):
            if item.response not in self.responses:
                raise ValueError(f"{item.response!r} is not among responses {list(self.responses)}")
        for c in self.constraints:
            for b in c.bound_responses:
                if b not in self.responses:
                    raise ValueError(f"constraint bound {b!r} is not among responses {list(self.responses)}")
        constrained = [c.response for c in self.constraints]
        if len(set(constrained)) != len(constrained):
            raise ValueError("one constraint per response (give min and max in the same table)")
        if self.sensitivity is not None:
            for r in self.sensitivity.responses or ():
                if r not in self.responses:
                    raise ValueError(f"sensitivity response {r!r} is not among responses")
            if self.sensitivity.method == "sobol" and not all(v.is_continuous for v in self.variables):
                raise ValueError("Sobol indices need ranged variables (no levels)")
        if self.optimize is not None:
            if not self.objectives:
                raise ValueError("[optimize] needs objectives = [{response = ..., sense = 'min'}]")
            if not all(v.is_continuous for v in self.variables):
                raise ValueError("optimization needs ranged variables (no levels)")
            method = self.optimize.method
            if len(self.objectives) > 1 and method not in (None, "nsga2"):
                raise ValueError(
                    f"method {method!r} is single-objective; use 'nsga2' for {len(self.objectives)} objectives"
                )
        if self.design is None and self.sensitivity is None and self.optimize is None:
            raise ValueError("nothing to do: give [design], [sensitivity] or [optimize]")
        if not (self.stage.startswith(PYTHON_STAGE_PREFIX) or self.stage in _stage_names()):
            raise ValueError(
                f"unknown stage {self.stage!r}; accepted: {', '.join(_stage_names())} or python:module:function"
            )
        if self.stage.startswith(PYTHON_STAGE_PREFIX) and self.stage.count(":") != 2:
            raise ValueError("a Python stage is written 'python:module:function'")
        return self

    @property
    def names(self) -> list[str]:
        return [v.key for v in self.variables]

    @property
    def is_python(self) -> bool:
        return self.stage.startswith(PYTHON_STAGE_PREFIX)

    @property
    def optimize_method(self) -> str | None:
        if self.optimize is None:
            return None
        if self.optimize.method is not None:
            return self.optimize.method
        return "nsga2" if len(self.objectives) > 1 else "differential_evolution"

    def nominal_point(self) -> list[Any]:
        """Each variable's nominal value (:meth:`Variable.nominal_value`, against the base
        scenario's value at its key): the fixed point of one-at-a-time sweeps and the
        start of the local optimizers."""
        base = self.base_scenario_dict()
        return [var.nominal_value(dotted_value(base, var.key)) for var in self.variables]

    def base_scenario_dict(self) -> dict[str, Any]:
        """The validated base scenario as a nested dict (``{}`` for a Python stage)."""
        if self.is_python:
            return {}
        path = None if self.base.scenario == "paper" else Path(self.folder) / self.base.scenario
        return load_scenario(path, list(self.base.set)).to_dict()


def _stage_names() -> list[str]:
    from spreadsim.chain.registry import STAGES

    return [s.name for s in STAGES]


def _normalize(data: dict[str, Any]) -> dict[str, Any]:
    """Accept ``[variables."a.b"]`` tables as well as ``[[variables]] key = ...``."""
    data = dict(data)
    variables = data.get("variables")
    if isinstance(variables, dict):
        data["variables"] = [
            {"key": key, **(value if isinstance(value, dict) else {"levels": value})}
            for key, value in variables.items()
        ]
    return data


def parse_study(data: dict[str, Any], folder: str | Path = ".") -> StudySpec:
    """Validate a study table into a :class:`StudySpec`.

    Raises
    ------
    ScenarioError
        Naming the offending key of the study file.
    """
    if not isinstance(data, dict):
        raise ScenarioError("", "a study must be a table of keys")
    try:
        spec = StudySpec.model_validate({**_normalize(data), "folder": str(folder)})
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = list(err["loc"])
        variables = _normalize(data).get("variables")
        if (
            len(loc) >= 2
            and loc[0] == "variables"
            and isinstance(loc[1], int)
            and isinstance(variables, list)
            and loc[1] < len(variables)
        ):
            loc[1] = repr(variables[loc[1]].get("key", loc[1])) if isinstance(variables[loc[1]], dict) else loc[1]
        key = ".".join(str(p) for p in loc)
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "extra_forbidden":
            msg = "unknown key"
        raise ScenarioError(f"study {key}" if key else "study", msg) from None
    return spec


def load_study(path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> StudySpec:
    """Read and validate a study TOML file; also validates its base scenario.

    The file is UTF-8 text (a leading byte-order mark is accepted) in TOML; its tables are
    checked by :func:`parse_study` and its variable keys against the base scenario
    (:func:`check_variable_keys`).

    Parameters
    ----------
    path
        The study file; relative paths in it are resolved from its folder.
    overrides
        ``key=value`` strings (dotted study keys, TOML values) applied after reading,
        e.g. ``design.samples=8`` to cut a study down.

    Raises
    ------
    InputFileError
        One line naming the study file and what is wrong with it (a folder, unreadable,
        not TOML, or a study table that :func:`parse_study` or :func:`check_variable_keys` refuses).
    ScenarioError
        When the file does not exist, a ``--set`` override is malformed, or the base
        scenario is invalid (naming the scenario key).
    """
    p = Path(path)
    if p.is_dir():
        raise InputFileError(p, "is a folder, not a study file (a TOML file, see docs/study.md)")
    if not p.is_file():
        raise ScenarioError("", f"study file not found: {p}")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8-sig"))
    except UnicodeDecodeError:
        raise InputFileError(p, "not text (UTF-8), so not a study file") from None
    except OSError as exc:
        raise InputFileError(p, f"cannot read the study file: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputFileError(p, f"TOML syntax error: {exc}") from None
    if overrides:
        data = apply_overrides(data, list(overrides))
    try:
        spec = parse_study(data, p.resolve().parent)
    except ScenarioError as exc:
        raise InputFileError(p, str(exc)) from None
    try:
        check_variable_keys(spec)  # also fails early on a bad base scenario
    except ScenarioError as exc:
        if not exc.key.startswith("study "):
            raise  # the base scenario's own key
        raise InputFileError(p, str(exc)) from None
    return spec


_MISSING = object()


def check_variable_keys(spec: StudySpec) -> None:
    """Every design variable of a scenario stage must name a value of the base scenario
    (a typo would make every design point invalid).

    Raises
    ------
    ScenarioError
        Naming the variable and the keys accepted at the level where it goes wrong.
    """
    if spec.is_python:
        return
    base = spec.base_scenario_dict()
    for key in spec.names:
        node: Any = base
        for depth, part in enumerate(key.split(".")):
            if not isinstance(node, dict) or node.get(part, _MISSING) is _MISSING:
                where = ".".join(key.split(".")[:depth]) or "the scenario"
                accepted = ", ".join(sorted(node)) if isinstance(node, dict) else "none (a value, not a table)"
                raise ScenarioError(
                    f"study variables.{key!r}", f"{part!r} is not a key of {where}; accepted: {accepted}"
                )
            node = node[part]
        if isinstance(node, dict):
            raise ScenarioError(f"study variables.{key!r}", "names a table, not a value")


def study_hash(spec: StudySpec) -> str:
    """Hash of what determines the value of a design point: stage, base scenario,
    variable keys and responses (not the design or the analyses, so adding points to a
    study reuses the points already computed)."""
    blob = {
        "stage": spec.stage,
        "base": spec.base_scenario_dict(),
        "variables": spec.names,
        "responses": list(spec.responses),
        "fast": spec.execution.fast,
    }
    return hashlib.sha256(json.dumps(blob, sort_keys=True).encode()).hexdigest()[:16]
