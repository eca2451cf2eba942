"""Changing a scenario's values by dotted key: ``--set key=value`` and the dotted keys of a dict.

Owns :func:`apply_overrides` (the ``--set`` overrides of the command line, values in TOML
syntax, applied to the plain data of a scenario before it is validated) and the dotted keys
of a scenario's nested dict (:func:`dotted_value`, :func:`set_dotted`).
"""

from __future__ import annotations

import copy
import tomllib
from typing import Any

from .errors import ScenarioError

__all__ = ["apply_overrides", "dotted_value", "set_dotted"]


def _parse_override_value(raw: str) -> Any:
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return raw  # bare word such as velocity: the schema decides whether a string is accepted


def apply_overrides(data: dict[str, Any], overrides: list[str] | tuple[str, ...]) -> dict[str, Any]:
    """Return a copy of ``data`` with ``key=value`` overrides applied (values in TOML syntax).

    Each override is one line: a line break in it (which TOML would read as a second
    statement, silently dropped) is refused.

    Raises
    ------
    ScenarioError
        An override that is not ``key=value`` on one line, or whose key runs through a value.
    """
    result = copy.deepcopy(data)  # TOML dates and times are kept for the schema to refuse by name
    for item in overrides:
        if "\n" in item or "\r" in item:
            raise ScenarioError(
                item.split("=", 1)[0].strip() if "=" in item.splitlines()[0] else "",
                f"--set values are one line each; got a line break in {item!r} (give each key its own --set)",
            )
        if "=" not in item:
            raise ScenarioError("", f"--set expects key=value, got {item!r}")
        key, raw = (s.strip() for s in item.split("=", 1))
        if not key or any(not part for part in key.split(".")):
            raise ScenarioError(key, "empty key in --set")
        node = result
        parts = key.split(".")
        for part in parts[:-1]:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise ScenarioError(key, f"{part!r} is a value, not a table")
            node = child
        node[parts[-1]] = _parse_override_value(raw)
    return result


def dotted_value(data: dict[str, Any], key: str) -> Any:
    """``data[a][b]...`` of a nested dict for ``key = "a.b..."``; ``None`` when absent."""
    node: Any = data
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def set_dotted(data: dict[str, Any], key: str, value: Any) -> None:
    """Set ``data[a][b]... = value`` for ``key = "a.b..."``, copying (not modifying) the
    tables on the way, so ``data`` may share every other table with a base scenario."""
    node = data
    parts = key.split(".")
    for part in parts[:-1]:
        child = node.get(part, {})
        if not isinstance(child, dict):
            raise ScenarioError(key, f"{part!r} is a value, not a table")
        child = dict(child)
        node[part] = child
        node = child
    node[parts[-1]] = value
