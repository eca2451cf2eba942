"""The ``spreadsim`` command: one subcommand per stage, plus ``run`` for the chain.

Each subcommand lives in ``spreadsim.commands.<name>`` and provides
``register(subparsers)``; this module only builds the parser and maps errors to
exit codes: 2 for bad input (one line, no traceback), 1 for a run-time failure.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from . import __version__

if TYPE_CHECKING:
    from .scenario import Scenario

__all__ = ["main", "console", "add_scenario_arguments", "scenario_from_args", "add_output_arguments", "output_folder", "inputs_from_args"]

#: Subcommand modules in ``spreadsim.commands``, in the order ``--help`` lists them.
COMMANDS: tuple[str, ...] = ("init", "equations", "simulate", "beam", "run", "report", "slosh", "rheology", "study", "vibration", "multibody", "plan")

PAPER_SCENARIO = "paper"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's own usage errors: exit 2, one line
        self.exit(2, f"{self.prog}: error: {message}\n")


def add_scenario_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``SCENARIO`` and repeatable ``--set key=value`` to a subcommand."""
    parser.add_argument(
        "scenario",
        metavar="SCENARIO",
        help=f"scenario TOML file, or '{PAPER_SCENARIO}' for the built-in paper spreader",
    )
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario value (dotted key, TOML value), repeatable",
    )
    add_allow_large(parser)


def add_allow_large(parser: argparse.ArgumentParser) -> None:
    """Add ``--allow-large``: accept work beyond the size estimate of a first look."""
    parser.add_argument("--allow-large", action="store_true",
                        help="accept a CFD or random-response run estimated at hours (refused by default)")


def add_output_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``-o/--output OUT`` and ``--force`` to a subcommand that writes one result folder."""
    parser.add_argument("-o", "--output", required=True, metavar="OUT",
                        help="output folder: new, empty, or an earlier result of this command (replaced when done)")
    parser.add_argument("--force", action="store_true",
                        help="write into OUT even if it holds other files (they are kept; same-named ones are replaced)")


def output_folder(args: argparse.Namespace, command: str) -> Any:
    """The atomic output folder of ``-o`` for ``command`` (checked and locked before any work)."""
    from .results import atomic_output_dir

    return atomic_output_dir(args.output, command=command, force=bool(getattr(args, "force", False)))


def inputs_from_args(options: dict[str, tuple[str, str | None]]) -> Any:
    """Artifacts given on the command line: ``{artifact: (option, path or None)}``.

    Raises
    ------
    UsageError
        When a given file does not exist.
    """
    from pathlib import Path

    from .artifacts import StageInputs
    from .errors import UsageError

    for option, path in options.values():
        if path is not None and not Path(path).is_file():
            raise UsageError(f"{option} {path}: no such file")
    return StageInputs.from_paths({name: path for name, (option, path) in options.items()}, origin="command line")


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """Load the scenario named on the command line, with its ``--set`` overrides."""
    from .scenario import load_scenario

    path = None if args.scenario == PAPER_SCENARIO else args.scenario
    return load_scenario(path, args.overrides, allow_large=bool(getattr(args, "allow_large", False)))


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="spreadsim", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"spreadsim {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"spreadsim.commands.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``spreadsim`` console script; returns the exit code.

    0 done, 1 a run-time failure (one line), 2 bad input (one line naming the key or the
    option), 130 interrupted (Ctrl-C or SIGTERM: nothing half-written is left).
    """
    from .interrupts import check as interrupted_check
    from .interrupts import handling_interrupts, interrupted

    try:
        with handling_interrupts():
            from .errors import SpreadsimError, UsageError
            from .scenario import ScenarioError

            try:
                parser = build_parser()
                args = parser.parse_args(argv)
                from .results import set_command_line

                set_command_line(sys.argv[1:] if argv is None else argv)
                code = int(args.func(args) or 0)
                interrupted_check()
                return code
            except (ScenarioError, UsageError) as exc:
                if interrupted():
                    raise KeyboardInterrupt from exc
                print(f"spreadsim: error: {exc}", file=sys.stderr)
                return 2
            except SpreadsimError as exc:
                if interrupted():
                    raise KeyboardInterrupt from exc
                print(f"spreadsim: error: {exc}", file=sys.stderr)
                return 1
            except Exception:
                if interrupted():
                    raise KeyboardInterrupt from None
                raise
    except KeyboardInterrupt:
        print("spreadsim: interrupted; nothing half-written is kept (finished results are)", file=sys.stderr)
        return 130


def console() -> None:
    """The ``spreadsim`` console script: :func:`main`, then exit with its code. After an
    interrupt the process ends at once (everything of it is cleaned up by then), so that
    no library's exit handler can turn the exit code 130 into a death by the signal."""
    code = main()
    if code == 130:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(130)
    sys.exit(code)


if __name__ == "__main__":
    console()
