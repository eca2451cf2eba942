"""The scenario table of the report: every value with its unit, meaning and source.

Sources come from the tables of ``docs/scenario.md`` (``paper`` / ``assumed`` /
``standard`` and the reason) where that file is available (a source checkout), and
from the schema's field descriptions (``[paper]`` tags, units in brackets) otherwise.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel

from spreadsim.scenario import Scenario, dotted_value

__all__ = ["ScenarioRow", "scenario_rows", "doc_sources", "DOCS_SCENARIO"]

#: ``docs/scenario.md`` of a source checkout (absent in an installed wheel).
DOCS_SCENARIO = Path(__file__).resolve().parents[3] / "docs" / "scenario.md"

_TICKED = re.compile(r"`([^`]+)`")
_UNIT = re.compile(r"\[([^\]]*)\]\s*$")


@dataclass(frozen=True)
class ScenarioRow:
    """One scenario value for the report (``source``: paper, assumed, standard or ``""``)."""

    key: str
    value: Any
    default: Any
    unit: str
    description: str
    source: str
    reason: str

    @property
    def changed(self) -> bool:
        """True if the value differs from the built-in paper scenario."""
        return self.value != self.default


def doc_sources(path: Path = DOCS_SCENARIO) -> dict[str, tuple[str, str]]:
    """``key`` (or ``prefix.*``) -> ``(source, reason)`` from the tables of ``docs/scenario.md``."""
    out: dict[str, tuple[str, str]] = {}
    try:
        text = path.read_text(encoding="utf-8")
    except OSError:
        return out
    for line in text.splitlines():
        if not line.startswith("|") or line.startswith("|---"):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 5 or cells[0] == "key":
            continue
        names = _TICKED.findall(cells[0])
        if not names:
            continue
        source, reason = cells[3].strip().lower(), cells[4].strip()
        first = names[0]
        parent = first.rsplit(".", 1)[0] if "." in first else ""
        for name in names:
            full = name if name.count(".") >= first.count(".") or not parent else f"{parent}.{name.split('.')[-1]}"
            out[full] = (source if source not in ("–", "-") else "", reason)
    return out


def _lookup(key: str, sources: dict[str, tuple[str, str]]) -> tuple[str, str] | None:
    if key in sources:
        return sources[key]
    parts = key.split(".")
    for n in range(len(parts) - 1, 0, -1):
        wild = ".".join(parts[:n]) + ".*"
        if wild in sources:
            return sources[wild]
    return None


def _leaves(model: type[BaseModel], prefix: str = "") -> list[tuple[str, str]]:
    rows: list[tuple[str, str]] = []
    for name, info in model.model_fields.items():
        key = f"{prefix}{name}"
        ann = info.annotation
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            rows.extend(_leaves(ann, key + "."))
        else:
            rows.append((key, info.description or ""))
    return rows


def scenario_rows(
    values: dict[str, Any], defaults: dict[str, Any] | None = None, sources: dict[str, tuple[str, str]] | None = None
) -> list[ScenarioRow]:
    """Rows for every leaf of the scenario ``values`` (a ``Scenario.to_dict()``)."""
    from spreadsim.scenario import load_scenario

    if defaults is None:
        defaults = load_scenario(None).to_dict()
    if sources is None:
        sources = doc_sources()
    rows = []
    for key, desc in _leaves(Scenario):
        if key in ("name", "description"):
            continue
        m = _UNIT.search(desc)
        tag = ""
        unit = ""
        text = desc
        if m:
            inner = m.group(1)
            if inner.startswith("paper"):
                tag = "paper"
                text = desc[: m.start()].rstrip()
                m2 = _UNIT.search(text)
                if m2:
                    unit, text = m2.group(1), text[: m2.start()].rstrip()
            else:
                unit, text = inner, desc[: m.start()].rstrip()
        found = _lookup(key, sources)
        source, reason = found if found is not None else (tag, "")
        rows.append(
            ScenarioRow(key, dotted_value(values, key), dotted_value(defaults, key), unit, text, source, reason)
        )
    return rows
