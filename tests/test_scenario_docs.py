"""Every scenario value is documented in docs/scenario.md (value, unit, source, reason)."""

from __future__ import annotations

import re

from spreadsim.scenario import Scenario

from .conftest import ROOT


def _leaf_keys(tree: dict, prefix: str = "") -> list[str]:
    keys = []
    for name, value in tree.items():
        key = f"{prefix}{name}"
        if isinstance(value, dict):
            keys += _leaf_keys(value, key + ".")
        else:
            keys.append(key)
    return keys


def _documented_keys(text: str) -> tuple[set[str], set[str]]:
    """Keys named in the tables' first column; ``a.b.*`` rows cover a whole section."""
    keys, wildcards = set(), set()
    for line in text.splitlines():
        if not line.startswith("| `"):
            continue
        first = line.split("|")[1]
        names = re.findall(r"`([^`]+)`", first)
        parent = ""
        for name in names:
            if "." in name:
                parent = name.rsplit(".", 1)[0]
                full = name
            else:
                full = f"{parent}.{name}" if parent else name
            if full.endswith(".*"):
                wildcards.add(full[:-2])
            else:
                keys.add(full)
        # "`a.b.c` / `d`" and "`a.b.c` / `d` / `e`" name siblings of a.b.c
        for sibling in re.findall(r"/ ([a-z_]+)\b", first):
            if parent:
                keys.add(f"{parent}.{sibling}")
    return keys, wildcards


def test_every_scenario_key_has_a_documented_row():
    text = (ROOT / "docs" / "scenario.md").read_text()
    keys, wildcards = _documented_keys(text)
    leaves = [k for k in _leaf_keys(Scenario().model_dump()) if k not in ("name", "description")]
    missing = [k for k in leaves if k not in keys and not any(k.startswith(w + ".") for w in wildcards)]
    assert not missing, f"docs/scenario.md has no row for: {', '.join(missing)}"
    assert len(leaves) > 100  # the walk found the whole tree
