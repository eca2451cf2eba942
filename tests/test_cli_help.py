"""The command line reads like the ecosystem's: every subcommand has a description, every
option a help text, plain text (no reStructuredText), an Examples section whose command
lines parse, one name per common flag, old flag names kept as hidden deprecated aliases,
and no heavy module imported to build the parser."""

from __future__ import annotations

import argparse
import re
import shlex
import subprocess
import sys

import pytest

from spreadsim.cli import COMMANDS, build_parser

#: markup of docstrings that must not reach a help text
RST = re.compile(r"``|:(func|class|mod|meth|data|attr):|`")

#: commands that write figures or ParaView files, and commands that compute (and report progress)
PLOTTING = {"simulate", "beam", "slosh", "study", "vibration", "multibody", "plan"}
COMPUTING = PLOTTING | {"run"}

#: the one name of each common flag; any other option about these ideas is an error
COMMON = {"--no-plots", "-q", "--quiet", "-v", "--verbose"}
IDEAS = re.compile(r"plot|figure|vtk|vtu|progress|quiet|verbose|silent")


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


@pytest.fixture(scope="module")
def parser() -> argparse.ArgumentParser:
    return build_parser()


def _visible(p: argparse.ArgumentParser) -> list[argparse.Action]:
    return [a for a in p._actions if a.help != argparse.SUPPRESS and not isinstance(a, argparse._SubParsersAction)]


def _examples(text: str) -> list[str]:
    assert "\nExamples:\n" in text, "no Examples section"
    block = text.split("\nExamples:\n", 1)[1]
    return [line.strip() for line in block.splitlines() if line.startswith("  spreadsim")]


@pytest.mark.parametrize("name", COMMANDS)
def test_every_subcommand_has_a_description_help_texts_and_plain_text(parser, name):
    sub = _subparsers(parser)[name]
    assert sub.description and len(sub.description) > 60, name
    text = sub.format_help()
    assert not RST.search(text), f"{name}: markup in the help: {RST.search(text).group(0)!r}"
    for action in _visible(sub):
        assert action.help and action.help.strip(), f"{name}: {action.option_strings or action.dest} has no help text"
    assert len(_examples(text)) >= 2, name


@pytest.mark.parametrize("name", COMMANDS)
def test_every_example_parses(parser, name):
    examples = [shlex.split(line) for line in _examples(_subparsers(parser)[name].format_help())]
    assert examples[0][:2] == ["spreadsim", name]
    for argv in examples:  # a later example may show the next step with another command
        args = parser.parse_args(argv[1:])
        assert argv[0] == "spreadsim" and args.command == argv[1] and callable(args.func)


def test_top_level_help_has_a_description_the_commands_and_examples(parser):
    text = parser.format_help()
    assert parser.description and not RST.search(text)
    assert all(name in text for name in COMMANDS)
    examples = _examples(text)
    assert examples and all(parser.parse_args(shlex.split(e)[1:]) for e in examples if "COMMAND" not in e)


def test_common_flags_have_one_name_in_every_command(parser):
    subs = _subparsers(parser)
    for name, sub in subs.items():
        options = {o for a in _visible(sub) for o in a.option_strings}
        about = {o for o in options if IDEAS.search(o)}
        assert about <= COMMON, f"{name}: {sorted(about - COMMON)} name an idea that has one name: {sorted(COMMON)}"
        if name in PLOTTING:
            assert "--no-plots" in options, name
        if name in COMPUTING:
            assert {"-q", "--quiet", "-v", "--verbose"} <= options, name
            with pytest.raises(SystemExit):  # quiet and verbose exclude each other
                sub.parse_args(["--quiet", "--verbose"])


@pytest.mark.parametrize(
    ("argv", "dest", "new"),
    [
        (["slosh", "paper", "-o", "x", "--no-figures"], "no_figures", "--no-plots"),
        (["slosh", "paper", "-o", "x", "--no-vtk"], "no_vtk", "--no-plots"),
        (["study", "s.toml", "-o", "x", "--no-progress"], "quiet", "--quiet"),
    ],
)
def test_old_flag_names_still_work_hidden_with_a_deprecation_note(parser, capsys, argv, dest, new):
    args = parser.parse_args(argv)
    assert getattr(args, dest) is True
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and argv[-1] in err[0] and "deprecated" in err[0] and new in err[0]
    assert argv[-1] not in _subparsers(parser)[argv[0]].format_help()
    quiet = parser.parse_args(argv[:-1])
    assert getattr(quiet, dest) is False and not capsys.readouterr().err


def test_the_new_flags_reach_the_commands(parser):
    slosh = parser.parse_args(["slosh", "paper", "-o", "x", "--no-plots", "-q"])
    assert slosh.no_plots and slosh.quiet and not slosh.no_figures and not slosh.no_vtk
    study = parser.parse_args(["study", "s.toml", "-o", "x", "--verbose"])
    assert study.verbose and not study.quiet


def test_building_the_parser_imports_no_heavy_module():
    heavy = (
        "xarray",
        "matplotlib",
        "exudyn",
        "numba",
        "sympy",
        "scipy",
        "pandas",
        "dask",
        "gmsh",
        "skfem",
        "foamlib",
        "h5netcdf",
    )
    code = (
        "import sys; from spreadsim.cli import build_parser; build_parser(); "
        f"print(sorted({{m.split('.')[0] for m in sys.modules}} & set({heavy!r})))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]", done.stdout
