"""The parser helpers every subcommand shares: the one name and help text of each common option.

Owns the pieces a command's parser is made of (:func:`add_command` with its plain-text
description and examples; ``SCENARIO`` and ``--set``, ``-o/--output`` and ``--force``,
``--keep-failed``, ``--allow-large``, ``--no-plots``, ``-q/--quiet`` and ``-v/--verbose``,
hidden deprecated flags) and the rules every command applies when it runs: its output folder
(:func:`output_folder`), its failed checks (:func:`enforce_checks`), its estimated work
(:func:`check_work`), its input files (:func:`check_input_file`, :func:`inputs_from_args`)
and its scenario (:func:`scenario_from_args`). It imports nothing heavy: building the parser
of ``spreadsim --help`` reads it.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from spreadsim.scenario import Scenario
    from spreadsim.stages.workload import Estimate

__all__ = [
    "PAPER_SCENARIO",
    "ARTIFACT_READERS",
    "Parser",
    "Formatter",
    "paragraphs",
    "examples_text",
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

#: The scenario name of the built-in paper spreader on the command line.
PAPER_SCENARIO = "paper"

#: Width of the help text (argparse's own default: the terminal's width).
_WIDTH = 88


class Formatter(argparse.RawDescriptionHelpFormatter):
    """Descriptions and examples as written (already wrapped), options in a wide column."""

    def __init__(self, prog: str) -> None:
        super().__init__(prog, max_help_position=32, width=min(_WIDTH + 12, max(60, _terminal_width())))


def _terminal_width() -> int:
    import shutil

    return shutil.get_terminal_size().columns


class Parser(argparse.ArgumentParser):
    """The parser of ``spreadsim`` and of each subcommand: a usage error is one line, exit code 2."""

    def error(self, message: str) -> None:  # argparse's own usage errors: exit 2, one line
        self.exit(2, f"{self.prog}: error: {message}\n")


def examples_text(examples: Sequence[tuple[str, str]]) -> str:
    """The ``Examples:`` section of a help text: each command line, its purpose below it."""
    import textwrap

    lines = ["Examples:"]
    for command, purpose in examples:
        lines.append(f"  {command}")
        lines.extend(textwrap.wrap(purpose, _WIDTH, initial_indent="      ", subsequent_indent="      "))
    return "\n".join(lines)


def paragraphs(text: str) -> str:
    """Plain text wrapped to the help width (paragraphs separated by a blank line)."""
    import textwrap

    return "\n\n".join(textwrap.fill(" ".join(par.split()), _WIDTH) for par in text.split("\n\n"))


def add_command(
    sub: argparse._SubParsersAction, name: str, *, help: str, description: str, examples: Sequence[tuple[str, str]]
) -> argparse.ArgumentParser:
    """Add subcommand ``name``: a one-line ``help`` (for ``spreadsim --help``), a
    ``description`` (plain text, paragraphs separated by a blank line) and ``examples``
    (``(command line, what it does)``) shown at the end of ``spreadsim NAME --help``."""
    return sub.add_parser(
        name, help=help, description=paragraphs(description), epilog=examples_text(examples), formatter_class=Formatter
    )


class _Deprecated(argparse.Action):
    """A hidden old flag name: does what it did, after a one-line note naming the new flag."""

    def __init__(
        self, option_strings: Sequence[str], dest: str, replacement: str = "", const: Any = True, **kwargs: Any
    ) -> None:
        kwargs.pop("help", None)
        super().__init__(option_strings, dest, nargs=0, const=const, help=argparse.SUPPRESS, **kwargs)
        self.replacement = replacement

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        print(f"spreadsim: {option_string} is deprecated; use {self.replacement}", file=sys.stderr)
        setattr(namespace, self.dest, self.const)


def add_deprecated_flag(parser: argparse.ArgumentParser, flag: str, replacement: str, dest: str) -> None:
    """Keep an old flag name working (hidden from the help): it sets ``dest`` to True and
    prints that ``replacement`` is the flag to use."""
    parser.add_argument(flag, dest=dest, action=_Deprecated, replacement=replacement, default=False)


def add_plots_argument(parser: argparse.ArgumentParser, what: str = "figures") -> None:
    """Add ``--no-plots`` (the one name, in every command, for skipping figures, animations
    and ParaView files); ``what`` says what the command then leaves out."""
    parser.add_argument("--no-plots", action="store_true", help=f"skip the {what} (faster; the data files are written)")


def add_verbosity_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``-q/--quiet`` and ``-v/--verbose`` (exclusive), the same in every command that computes."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "-q", "--quiet", action="store_true", help="no progress messages (the result line and errors are still printed)"
    )
    group.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="also print spreadsim's debug log messages (solver and cluster details) to standard error",
    )


def message_printer(args: argparse.Namespace) -> Any:
    """``say(message)`` printing a progress message to standard error, or nothing with ``--quiet``."""
    if getattr(args, "quiet", False):
        return lambda _message: None

    def say(message: str) -> None:
        print(f"  {message} ...", file=sys.stderr, flush=True)

    return say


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
    """Add ``--allow-large`` (the one name, in every long-running command): accept work
    estimated beyond the limits of :mod:`spreadsim.stages.workload` (refused by default)."""
    parser.add_argument(
        "--allow-large",
        action="store_true",
        help="accept work estimated beyond the limits of a 2-core machine (time steps, output samples, "
        "CFD cells x steps, snapshot volume; refused by default, docs/run.md)",
    )


def add_keep_failed(parser: argparse.ArgumentParser) -> None:
    """Add ``--keep-failed`` (the one name, in every command that writes checked results):
    accept a result that fails one of its own checks (exit 0 with a warning line instead of 1)."""
    parser.add_argument(
        "--keep-failed",
        action="store_true",
        help="accept a result that fails one of its own checks: exit code 0 with a warning line instead of 1 "
        "(the result is kept and marked failed either way)",
    )


def add_output_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``-o/--output OUT`` and ``--force`` to a subcommand that writes one result folder."""
    parser.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="OUT",
        help="output folder: new, empty, or an earlier result of this command (replaced when done)",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="write into OUT even if it holds other files (they are kept; same-named ones are replaced)",
    )
    add_keep_failed(parser)


@contextlib.contextmanager
def output_folder(args: argparse.Namespace, command: str) -> Iterator[Path]:
    """The atomic output folder of ``-o`` for ``command`` (checked and locked before any work).

    When the command's block is done, its ``summary.json`` is marked by its checks
    (``status``, ``failed_checks``: :func:`spreadsim.results.mark_result`) and the
    folder is made final; then a failed check fails the command (:func:`enforce_checks`).
    """
    from spreadsim.results import atomic_output_dir, mark_result

    failed: list[str] = []
    with atomic_output_dir(args.output, command=command, force=bool(getattr(args, "force", False))) as folder:
        yield folder
        failed = mark_result(folder)
    enforce_checks(failed, args, args.output)


def enforce_checks(failed: Sequence[str], args: argparse.Namespace, where: str | Path) -> None:
    """The one rule of every command for a result that fails its own checks: exit code 1
    with one line naming the checks (:class:`~spreadsim.errors.ChecksFailed`), or with
    ``--keep-failed`` a warning line and on.

    Parameters
    ----------
    failed
        Each failed check in words (empty: nothing to do).
    args
        The command line (``keep_failed``).
    where
        The folder that holds the result, marked failed.

    Raises
    ------
    ChecksFailed
        When a check failed and ``--keep-failed`` was not given.
    """
    from spreadsim.verdicts import judge_failed

    warning = judge_failed(list(failed), keep_failed=bool(getattr(args, "keep_failed", False)), where=str(where))
    if warning is not None:
        print(f"spreadsim: warning: {warning}", file=sys.stderr)


def check_work(works: Estimate, args: argparse.Namespace) -> None:
    """The one rule of every long-running command for its estimated work: refuse work beyond
    its limit before it starts (exit code 2, one line with the estimate and the limit)
    unless ``--allow-large``; say each warning of the estimate once.

    Parameters
    ----------
    works
        The estimates (:mod:`spreadsim.stages.workload`).
    args
        The command line (``allow_large``, ``quiet``).

    Raises
    ------
    WorkTooLarge
        The first estimate beyond its limit, without ``--allow-large``.
    """
    from spreadsim.stages.workload import refuse_large

    for warning in refuse_large(works, allow_large=bool(getattr(args, "allow_large", False))):
        print(f"spreadsim: warning: {warning}", file=sys.stderr)


#: The reader of each artifact a command takes as a file (``module:function``, dotted
#: attributes allowed): it checks the whole file, so a bad one is refused before any work.
ARTIFACT_READERS: dict[str, str] = {
    "beam.modal_file": "spreadsim.fem.modalfile:read_modal_file",
    "slosh.loads": "spreadsim.slosh.loads:read_loads",
    "slosh.slosh_model": "spreadsim.slosh.calibrate:CalibratedSloshModel.from_json",
}


def check_input_file(option: str, path: str | os.PathLike[str], artifact: str) -> None:
    """Read ``path`` with the reader of ``artifact`` (:data:`ARTIFACT_READERS`), before any work.

    Raises
    ------
    UsageError
        One line naming ``option`` and the file: not a file, or what its reader found wrong.
    """
    from pathlib import Path

    from spreadsim.errors import InputFileError, UsageError

    p = Path(path)
    if p.is_dir():
        raise UsageError(f"{option} {path}: is a folder, not a file")
    if not p.is_file():
        raise UsageError(f"{option} {path}: no such file")
    module, _, attribute = ARTIFACT_READERS[artifact].partition(":")
    reader: Any = importlib.import_module(module)
    for part in attribute.split("."):
        reader = getattr(reader, part)
    try:
        reader(p)
    except InputFileError as exc:
        raise UsageError(f"{option} {exc}") from None


def inputs_from_args(options: dict[str, tuple[str, str | None]]) -> Any:
    """Artifacts given on the command line: ``{artifact: (option, path or None)}``, each
    file checked by its reader (:func:`check_input_file`).

    Raises
    ------
    UsageError
        When a given file does not exist or is not a valid file of its kind (one line
        naming the option, the file and what is wrong).
    """
    from spreadsim.artifacts import StageInputs

    for artifact, (option, path) in options.items():
        if path is not None:
            check_input_file(option, path, artifact)
    return StageInputs.from_paths({name: path for name, (option, path) in options.items()}, origin="command line")


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """Load the scenario named on the command line, with its ``--set`` overrides."""
    from spreadsim.scenario import load_scenario

    path = None if args.scenario == PAPER_SCENARIO else args.scenario
    return load_scenario(path, args.overrides)
