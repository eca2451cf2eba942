"""The parser of ``spreadsim``, made from the table of its subcommands.

Owns the one skeleton every subcommand is registered by (:func:`register`): the subparser
with the command's help, description and examples, its options in the order of
:data:`spreadsim.commands.table.TABLE`, and as ``func`` the command's function, imported
when the command runs (:class:`CommandFunction`). So :func:`build_parser` imports no
command module and nothing heavy: ``spreadsim --help`` starts fast.
"""

from __future__ import annotations

import argparse
import importlib
from dataclasses import dataclass

from spreadsim.version import __version__

from .options import Formatter, Parser, add_command, examples_text, paragraphs
from .table import DESCRIPTION, EXAMPLES, TABLE, Command

__all__ = ["CommandFunction", "register", "build_parser"]


@dataclass(frozen=True)
class CommandFunction:
    """The function of a command (``module:attribute``), looked up when the command runs:
    ``args.func(args)`` imports its module then, and calls it with the parsed arguments."""

    path: str

    def __call__(self, args: argparse.Namespace) -> int | None:
        module, _, attribute = self.path.partition(":")
        return getattr(importlib.import_module(module), attribute)(args)


def register(sub: argparse._SubParsersAction, command: Command) -> argparse.ArgumentParser:
    """Add ``command`` to the subcommands ``sub``: its parser, options and function."""
    parser = add_command(
        sub, command.name, help=command.help, description=command.description, examples=command.examples
    )
    for argument in command.arguments:
        argument.add_to(parser)
    parser.set_defaults(func=CommandFunction(command.function))
    return parser


def build_parser() -> argparse.ArgumentParser:
    """The ``spreadsim`` parser with every subcommand of :data:`~spreadsim.commands.table.TABLE`."""
    parser = Parser(
        prog="spreadsim", description=paragraphs(DESCRIPTION), epilog=examples_text(EXAMPLES), formatter_class=Formatter
    )
    parser.add_argument(
        "--version", action="version", version=f"spreadsim {__version__}", help="print the version and exit"
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser, title="commands", metavar="COMMAND")
    for command in TABLE:
        register(sub, command)
    return parser
