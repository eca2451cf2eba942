"""``spreadsim equations --model rigid5|flex7 --format latex|json``."""

from __future__ import annotations

import argparse
from pathlib import Path

from spreadsim.model_names import ANALYTIC_MODELS as MODELS


def register(sub: argparse._SubParsersAction) -> None:
    from spreadsim.cli import add_command

    p = add_command(
        sub,
        "equations",
        help="print the derived equations of motion M(q) q'' = f",
        description="Derive the equations of motion of an analytic model with Lagrange's equations (sympy) and print "
        "them: M(q) q'' = f(q, q', t), with the coordinates, parameters and inputs and their meaning.",
        examples=[
            ("spreadsim equations", "the rigid5 model as LaTeX"),
            ("spreadsim equations --model flex7 --format json -o flex7.json", "the flex7 model as JSON, into a file"),
        ],
    )
    p.add_argument(
        "--model",
        choices=MODELS,
        default="rigid5",
        help="analytic model: rigid5 (5-DOF liquid-solid, rigid rails) or flex7 (7-DOF, elastic beams); default rigid5",
    )
    p.add_argument(
        "--format",
        choices=("latex", "json"),
        default="latex",
        help="latex (equations, default) or json (mass matrix, forcing, symbols and their descriptions)",
    )
    p.add_argument("-o", "--output", metavar="FILE", help="write to FILE instead of standard output")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spreadsim.symbolic.export import to_json, to_latex

    text = to_json(args.model) if args.format == "json" else to_latex(args.model)
    if args.output:
        Path(args.output).write_text(text, encoding="utf-8")
    else:
        print(text)
    return 0
