"""``spreadsim init DIR``: write the paper's spreader scenario, with comments."""

from __future__ import annotations

import argparse
from pathlib import Path

from spreadsim.errors import UsageError
from spreadsim.scenario import default_scenario_text


def register(sub: argparse._SubParsersAction) -> None:
    from spreadsim.cli import add_command

    p = add_command(
        sub,
        "init",
        help="write the paper's spreader scenario (commented TOML) into DIR",
        description="Write the scenario of the paper's concrete spreader as a TOML file, every value with a comment "
        "giving its meaning and SI unit. Edit it and pass it as SCENARIO to the other commands "
        "(docs/scenario.md describes every key).",
        examples=[
            ("spreadsim init my_project", "write my_project/scenario.toml"),
            ("spreadsim init my_project --name long_beam.toml", "a second scenario beside it"),
            ("spreadsim run my_project/scenario.toml -o my_project/out --fast", "then run the chain on it"),
        ],
    )
    p.add_argument("directory", metavar="DIR", help="folder of the scenario file (made if it does not exist)")
    p.add_argument("--name", default="scenario.toml", help="file name inside DIR (default scenario.toml)")
    p.add_argument("--force", action="store_true", help="overwrite an existing file of that name")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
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
