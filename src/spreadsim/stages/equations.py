"""The ``equations`` stage: the derived equations of motion of every Lagrange model as LaTeX
(:func:`spreadsim.symbolic.export.to_latex`, what ``spreadsim equations --format latex``
prints) and as images typeset by :mod:`spreadsim.plot.equations`, so the report shows
the math without a TeX installation or a JavaScript CDN."""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path
from typing import Any

from spreadsim.artifacts import StageOptions
from spreadsim.plot.equations import HEADLINE, break_latex, parse_latex, render_latex_lines
from spreadsim.scenario import Scenario
from spreadsim.symbolic.export import to_latex
from spreadsim.symbolic.models import MODELS

__all__ = ["run_stage"]


def run_stage(scenario: Scenario, folder: Path, options: StageOptions) -> dict[str, Any]:
    """Stage entry point: write ``<model>.tex``, one PNG and SVG per equation and ``equations.json``.

    The equations do not depend on scenario values (they are symbolic in the parameters).
    """
    folder = Path(folder)
    t0 = time.perf_counter()
    records: list[dict[str, Any]] = []
    texts = {}
    for model in MODELS:
        texts[model] = to_latex(model)
        (folder / f"{model}.tex").write_text(texts[model] + "\n", encoding="utf-8")
    t_derive = time.perf_counter() - t0
    equations = [eq for model in MODELS for eq in parse_latex(model, texts[model])]
    render_latex_lines([HEADLINE], folder / "headline.png", fontsize=15)
    failed = 0
    for k, eq in enumerate(equations, 1):
        lines = break_latex(eq.latex)
        image = f"{eq.model}_{k:02d}.png"
        try:
            render_latex_lines(lines, folder / image)
        except ValueError as exc:  # unsupported construct: the report shows the LaTeX source instead
            image, failed = None, failed + 1
            print(f"equations: mathtext cannot typeset {eq.model} ({eq.label}): {exc}")
        records.append(
            {"model": eq.model, "label": eq.label, "kind": eq.kind, "latex": eq.latex, "lines": lines, "image": image}
        )
    (folder / "equations.json").write_text(
        json.dumps({"headline": {"latex": HEADLINE, "image": "headline.png"}, "equations": records}, indent=1),
        encoding="utf-8",
    )
    logging.getLogger(__name__).info(
        "equations: %d equations of %s derived in %.2f s and typeset in %.2f s (%d shown as LaTeX source)",
        len(records),
        ", ".join(MODELS),
        t_derive,
        time.perf_counter() - t0 - t_derive,
        failed,
    )
    return {
        "models": list(MODELS),
        "n_equations": len(records),
        "n_equations_of_motion": sum(r["kind"] == "motion" for r in records),
        "n_render_failures": failed,
        "renderer": "matplotlib mathtext (PNG and SVG)",
        "timing_s": {"derive": t_derive, "render": time.perf_counter() - t0 - t_derive},
        "wall_time_s": time.perf_counter() - t0,
    }
