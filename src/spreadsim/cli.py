"""The ``spreadsim`` command: one subcommand per stage, plus ``run`` for the chain.

The subcommands are declared in one table (:mod:`spreadsim.commands.table`), the parser is
made of it by :mod:`spreadsim.commands.parser` and the options every command shares are
:mod:`spreadsim.commands.options`' (re-exported here). This module is the entry point: it
parses the command line, sets up logging and maps errors to exit codes: 2 for bad input
(one line, no traceback), 1 for a run-time failure, 130 when interrupted.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from collections.abc import Sequence
from typing import Any

from .commands.options import (
    ARTIFACT_READERS,
    PAPER_SCENARIO,
    add_allow_large,
    add_command,
    add_deprecated_flag,
    add_keep_failed,
    add_output_arguments,
    add_plots_argument,
    add_scenario_arguments,
    add_verbosity_arguments,
    check_input_file,
    check_work,
    enforce_checks,
    inputs_from_args,
    message_printer,
    output_folder,
    scenario_from_args,
)
from .commands.parser import build_parser
from .commands.table import DESCRIPTION, EXAMPLES, TABLE

__all__ = [
    "main",
    "console",
    "build_parser",
    "COMMANDS",
    "DESCRIPTION",
    "EXAMPLES",
    "PAPER_SCENARIO",
    "ARTIFACT_READERS",
    "add_command",
    "add_scenario_arguments",
    "scenario_from_args",
    "add_output_arguments",
    "add_keep_failed",
    "add_allow_large",
    "output_folder",
    "enforce_checks",
    "check_work",
    "inputs_from_args",
    "check_input_file",
    "add_plots_argument",
    "add_verbosity_arguments",
    "add_deprecated_flag",
    "message_printer",
]

#: The subcommands, in the order ``--help`` lists them.
COMMANDS: tuple[str, ...] = tuple(command.name for command in TABLE)


class _StderrHandler(logging.StreamHandler):  # type: ignore[type-arg]
    """A log handler writing to the ``sys.stderr`` of the moment, not the one it was made
    with: a caller of :func:`main` in the same process that swaps ``sys.stderr`` between
    commands (to capture each command's output) gets each command's warnings with it."""

    def __init__(self) -> None:
        super().__init__(sys.stderr)

    @property  # type: ignore[override]
    def stream(self) -> Any:
        return sys.stderr

    @stream.setter
    def stream(self, value: Any) -> None:  # StreamHandler sets it; the current sys.stderr is used
        pass


def _configure_logging(args: argparse.Namespace) -> None:
    """Log messages of spreadsim's modules on standard error: debug with ``--verbose``,
    errors only with ``--quiet``, else warnings."""
    level = (
        logging.DEBUG
        if getattr(args, "verbose", False)
        else logging.ERROR
        if getattr(args, "quiet", False)
        else logging.WARNING
    )
    log = logging.getLogger("spreadsim")
    log.setLevel(level)
    if not any(getattr(h, "_spreadsim", False) for h in log.handlers):
        handler = _StderrHandler()
        handler.setFormatter(logging.Formatter("spreadsim: %(name)s: %(message)s"))
        handler._spreadsim = True  # type: ignore[attr-defined]
        log.addHandler(handler)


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
                _configure_logging(args)
                code = int(args.func(args) or 0)
                if code != 130:  # a command that said it was interrupted has said so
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
