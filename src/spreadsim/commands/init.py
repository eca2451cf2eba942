"""``spreadsim init DIR``: write the paper's spreader scenario, with comments."""

from __future__ import annotations

import argparse
from pathlib import Path

from spreadsim.errors import UsageError
from spreadsim.scenario import default_scenario_text


def run(args: argparse.Namespace) -> int:
    folder = Path(args.directory)
    target = folder / args.name
    if folder.exists() and not folder.is_dir():
        raise UsageError(f"{folder} is a file, not a folder")
    if target.is_dir():
        raise UsageError(f"{target} is a folder; choose another --name")
    if target.exists() and not args.force:
        raise UsageError(f"{target} exists; use --force to overwrite it")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        target.write_text(default_scenario_text(), encoding="utf-8")
    except OSError as exc:
        raise UsageError(f"cannot write {target}: {exc.strerror}") from None
    print(f"wrote {target}")
    return 0
