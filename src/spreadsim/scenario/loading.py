"""Making a scenario: from a TOML file, from a nested dict, or from another scenario.

Owns :func:`load_scenario` (a TOML file or the built-in paper scenario, with its ``--set``
overrides), :func:`parse_scenario` (a nested dict validated by the schema, the first error
described by its dotted key, then :func:`~spreadsim.scenario.physics.check_consistency`),
:func:`with_values` (a scenario with changed values, validated again),
:func:`default_scenario_text` (the commented paper scenario of ``spreadsim init``) and
:func:`scenario_hash` (the provenance hash of a scenario or part of it).
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from spreadsim import dependencies

from .errors import ScenarioError
from .overrides import apply_overrides, set_dotted
from .physics import check_consistency
from .schema import Scenario

__all__ = ["default_scenario_text", "parse_scenario", "load_scenario", "with_values", "scenario_hash"]


def default_scenario_text() -> str:
    """Text of the commented paper-spreader scenario written by ``spreadsim init``."""
    return resources.files("spreadsim").joinpath("data/paper_spreader.toml").read_text(encoding="utf-8")


def _accepted_keys(model: type[BaseModel], loc: tuple[Any, ...]) -> list[str]:
    cls: Any = model
    for part in loc[:-1]:
        field = cls.model_fields.get(part) if isinstance(part, str) else None
        if field is None or not (isinstance(field.annotation, type) and issubclass(field.annotation, BaseModel)):
            return []
        cls = field.annotation
    return sorted(cls.model_fields)


def _describe(error: dict[str, Any]) -> tuple[str, str]:
    loc = tuple(error["loc"])
    key = ".".join(p if isinstance(p, str) and p.isidentifier() else repr(p) for p in loc)
    kind = error["type"]
    if kind == "extra_forbidden":
        accepted = _accepted_keys(Scenario, loc)
        return key, "unknown key; accepted here: " + ", ".join(accepted)
    got = error.get("input")
    got_text = repr(got)
    if len(got_text) > 60:
        got_text = got_text[:57] + "..."
    ctx = error.get("ctx") or {}
    if kind == "literal_error":
        return key, f"must be one of {ctx.get('expected')} (got {got_text})"
    if kind == "missing":
        return key, "missing value"
    return key, f"{error['msg'].rstrip('.').lower()} (got {got_text})"


def parse_scenario(data: dict[str, Any]) -> Scenario:
    """Validate a nested dict into a :class:`Scenario`.

    Raises
    ------
    ScenarioError
        Naming the first offending dotted key and what it accepts.

    Examples
    --------
    >>> import spreadsim
    >>> spreadsim.parse_scenario({"machine": {"hopper": {"mass": 6000}}}).machine.hopper.mass
    6000.0
    """
    if not isinstance(data, dict):
        raise ScenarioError("", "scenario must be a table of keys")
    with dependencies.paused():  # validating a (derived) scenario is not a read of its values
        try:
            scenario = Scenario.model_validate(data)
        except ValidationError as exc:
            key, message = _describe(exc.errors()[0])
            raise ScenarioError(key, message) from None
        check_consistency(scenario)
    return scenario


def load_scenario(path: str | Path | None = None, overrides: list[str] | tuple[str, ...] = ()) -> Scenario:
    """Load and validate a scenario TOML file (``None``: the paper's spreader).

    Parameters
    ----------
    path
        TOML file, or ``None`` for the built-in paper scenario.
    overrides
        ``key=value`` strings (TOML value syntax) applied after loading.

    The size of the work a scenario asks for is not checked here but by the command that
    does it, before it starts (:mod:`spreadsim.stages.workload`).

    Examples
    --------
    >>> import spreadsim
    >>> scenario = spreadsim.load_scenario(None, ["machine.hopper.mass=6000"])  # the paper's spreader
    >>> scenario.machine.hopper.mass, scenario.drive.x.distance
    (6000.0, 4.0)
    """
    if path is None:
        text, origin = default_scenario_text(), "<paper scenario>"
    else:
        p = Path(path)
        if p.is_dir():
            hint = f"; did you mean {p / 'scenario.toml'}?" if (p / "scenario.toml").is_file() else ""
            raise ScenarioError("", f"{p} is a folder, not a scenario file{hint}")
        if not p.is_file():
            raise ScenarioError("", f"scenario file not found: {p}")
        try:
            text = p.read_text(encoding="utf-8-sig")  # a byte-order mark (some Windows editors) is skipped
        except (OSError, UnicodeDecodeError) as exc:
            raise ScenarioError("", f"cannot read scenario file {p}: {exc}") from None
        origin = str(p)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError("", f"TOML syntax error in {origin}: {exc}") from None
    if not data:
        raise ScenarioError(
            "", f"{origin} holds no scenario values; start from 'spreadsim init DIR' (the paper's spreader)"
        )
    return parse_scenario(apply_overrides(data, list(overrides)))


def with_values(scenario: Scenario, values: dict[str, Any]) -> Scenario:
    """``scenario`` with the dotted keys of ``values`` set, validated again (reading the
    copy records its reads; making it reads nothing).

    Examples
    --------
    >>> import spreadsim
    >>> lighter = spreadsim.with_values(spreadsim.load_scenario(None), {"machine.hopper.mass": 6000.0})
    >>> lighter.machine.hopper.mass
    6000.0
    """
    data = scenario.to_dict(record=False)
    for key, value in values.items():
        set_dotted(data, key, value)
    return parse_scenario(data)


def scenario_hash(scenario: Scenario, keys: tuple[str, ...] | None = None) -> str:
    """SHA-256 (hex, 16 chars) of the scenario's canonical JSON, optionally of a subset of
    top-level dotted sub-trees ``keys`` (e.g. ``("machine.beams",)``). Provenance, not a
    read of the values.

    Examples
    --------
    >>> import spreadsim
    >>> scenario = spreadsim.load_scenario(None)
    >>> len(spreadsim.scenario_hash(scenario)), spreadsim.scenario_hash(scenario) == spreadsim.scenario_hash(spreadsim.load_scenario(None))
    (16, True)
    """
    data = scenario.to_dict(record=False)
    if keys is not None:
        picked = {}
        for key in keys:
            node: Any = data
            for part in key.split("."):
                node = node[part]
            picked[key] = node
        data = picked
    blob = json.dumps(data, sort_keys=True, separators=(",", ":")).encode()
    return hashlib.sha256(blob).hexdigest()[:16]
