"""``spreadsim equations --model rigid5|flex7 --format latex|json``."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from spreadsim.errors import UsageError
from spreadsim.model_names import ANALYTIC_MODELS as MODELS


def run(args: argparse.Namespace) -> int:
    from spreadsim.symbolic.export import to_json, to_latex

    if args.output:
        _check_output_file(Path(args.output))
    text = to_json(args.model) if args.format == "json" else to_latex(args.model)
    if args.output:
        try:
            Path(args.output).write_text(text, encoding="utf-8")
        except OSError as exc:
            raise UsageError(f"-o {args.output}: cannot write the file: {exc.strerror or exc}") from None
    else:
        print(text)
    return 0


#: The first line of the LaTeX output (:func:`spreadsim.symbolic.export.to_latex`).
LATEX_START = "% spreadsim model "
#: The ``form`` entry of the JSON output (:func:`spreadsim.symbolic.export.as_dict`).
JSON_FORM = "mass_matrix * [coordinate second derivatives] = forcing"


def _check_output_file(path: Path) -> None:
    """``-o FILE`` names a file that can be written: not a folder, in a folder that exists,
    new or an earlier output of this command (no other file is overwritten).

    Raises
    ------
    UsageError
        One line naming ``-o`` and what is wrong.
    """
    if path.is_dir():
        raise UsageError(
            f"-o {path}: is a folder; -o of 'spreadsim equations' names a file, e.g. {path / 'equations.tex'}"
        )
    if not path.parent.is_dir():
        raise UsageError(f"-o {path}: the folder {path.parent} does not exist")
    if (path.exists() or path.is_symlink()) and not _written_by_equations(path):
        raise UsageError(
            f"-o {path}: the file exists and is no output of 'spreadsim equations', which would overwrite it; "
            "choose another file name, or move the file away"
        )


def _written_by_equations(path: Path) -> bool:
    """Whether ``path`` is a regular file that ``spreadsim equations`` wrote: LaTeX that starts
    with :data:`LATEX_START`, or JSON whose ``form`` is :data:`JSON_FORM`."""
    if path.is_symlink() or not path.is_file():
        return False
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return False
    if text.startswith(LATEX_START):
        return True
    try:
        doc = json.loads(text)
    except ValueError:
        return False
    return isinstance(doc, dict) and doc.get("form") == JSON_FORM and doc.get("model") in MODELS
