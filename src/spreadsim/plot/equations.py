"""Typeset equations of motion: LaTeX ``align`` rows split into equations and broken into lines
that matplotlib's mathtext renders as images (for the ``equations`` stage and the report).

The LaTeX is :func:`spreadsim.symbolic.export.to_latex` (what ``spreadsim equations
--format latex`` prints). Each ``align`` row becomes one equation; long rows are broken
at top-level ``+``/``-`` signs and rendered line by line with matplotlib's mathtext, so
the report shows typeset math without a TeX installation or a JavaScript CDN.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Equation", "parse_latex", "break_latex", "mathtext_compatible", "render_latex_lines", "HEADLINE"]

#: The common form of both models, shown above their equations.
HEADLINE = r"M(q)\,\ddot{q} = f(q, \dot{q}, t, u)"

#: Target length of one rendered line, in LaTeX source characters.
LINE_CHARS = 260
#: Shortest line worth breaking off (keeps ``= 0`` with its equation).
MIN_CHARS = 20


@dataclass(frozen=True)
class Equation:
    """One row of the exported ``align`` blocks.

    Attributes
    ----------
    model
        Model name (``rigid5`` or ``flex7``).
    label
        Coordinate of an equation of motion (``x``, ``\\theta_x``, ...) or the energy
        (``T``, ``V``, ``D``).
    kind
        ``"energy"`` or ``"motion"``.
    latex
        The whole row as a single LaTeX math expression (alignment marks removed).
    """

    model: str
    label: str
    kind: str
    latex: str


def parse_latex(model: str, text: str) -> list[Equation]:
    """Split :func:`~spreadsim.symbolic.export.to_latex` output into equations.

    Energy rows ``T &= ...`` are labelled by their left-hand side, equation-of-motion
    rows ``&... = 0 && (q)`` by their coordinate ``q``.
    """
    out: list[Equation] = []
    inside = False
    for raw in text.splitlines():
        line = raw.strip()
        if line.startswith(r"\begin{align"):
            inside = True
            continue
        if line.startswith(r"\end{align"):
            inside = False
            continue
        if not inside or not line or line.startswith("%"):
            continue
        if line.endswith(r"\\"):
            line = line[:-2].rstrip()
        if "&&" in line:
            body, tag = line.split("&&", 1)
            label = tag.strip().removeprefix("(").removesuffix(")").strip()
            out.append(Equation(model, label, "motion", body.replace("&", "").strip()))
        else:
            body = line.replace("&", "")
            label = body.split("=", 1)[0].strip()
            out.append(Equation(model, label, "energy", body.strip()))
    return out


_LEFT = re.compile(r"\\left\b")
_RIGHT = re.compile(r"\\right\b")


def _top_level_breaks(expr: str) -> list[int]:
    """Indices of ``+``/``-`` signs (and ``=``) outside all braces and ``\\left...\\right``."""
    breaks: list[int] = []
    depth = 0
    i = 0
    while i < len(expr):
        if expr.startswith(r"\left", i) and _LEFT.match(expr, i):
            depth += 1
            i += 5
            continue
        if expr.startswith(r"\right", i) and _RIGHT.match(expr, i):
            depth -= 1
            i += 6
            continue
        ch = expr[i]
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        elif depth == 0 and ch in "+-=" and i > 0 and expr[i - 1] == " ":
            breaks.append(i)
        i += 1
    return breaks


def break_latex(expr: str, width: int = LINE_CHARS) -> list[str]:
    """Break ``expr`` at top-level signs into lines of about ``width`` source characters.

    Each line is a complete math expression (a continuation line starts with its sign),
    so it can be typeset on its own.
    """
    if len(expr) <= width:
        return [expr]
    lines: list[str] = []
    start = 0
    last = 0
    for b in _top_level_breaks(expr) + [len(expr)]:
        if b - start > width and last - start >= MIN_CHARS:
            lines.append(expr[start:last].strip())
            start = last
        last = b
    tail = expr[start:].strip()
    if lines and len(tail) < MIN_CHARS:
        lines[-1] = f"{lines[-1]} {tail}"
    else:
        lines.append(tail)
    return [ln for ln in lines if ln]


_ACCENT_ON_SUBSCRIPT = re.compile(r"\\(ddot|dot)\{\\([A-Za-z]+)_([A-Za-z0-9]+)\}")


def mathtext_compatible(expr: str) -> str:
    """Rewrite constructs mathtext typesets poorly: ``\\dot{\\theta_x}`` -> ``\\dot{\\theta}_x``."""
    return _ACCENT_ON_SUBSCRIPT.sub(r"\\\1{\\\2}_\3", expr)


def render_latex_lines(lines: list[str], path: str | Path, fontsize: float = 13.0, dpi: int = 150) -> Path:
    """Typeset math ``lines`` (one expression each) with matplotlib mathtext into a PNG
    and an SVG of the same name (:func:`~spreadsim.plot.save.save_figure`; the report shows the SVG).

    Raises
    ------
    ValueError
        If mathtext cannot parse a line.
    """
    from matplotlib.figure import Figure
    from matplotlib.mathtext import MathTextParser

    parser = MathTextParser("path")
    lines = [mathtext_compatible(line) for line in lines]
    for line in lines:
        parser.parse(f"${line}$", dpi=72, prop=None)  # raises ValueError on unsupported LaTeX
    row = fontsize * 2.1 / 72.0  # line pitch [in]
    fig = Figure(figsize=(12.0, row * len(lines) + 0.1))
    for k, line in enumerate(lines):
        indent = 0.0 if k == 0 else 0.04
        fig.text(indent, 1.0 - (k + 0.5) / len(lines), f"${line}$", fontsize=fontsize, va="center", ha="left")
    from .save import save_figure

    return save_figure(fig, Path(path), dpi=dpi, bbox_inches="tight", pad_inches=0.06, facecolor="white")
