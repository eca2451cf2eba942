"""The README's quickstart stays two commands, and `make run` is `spreadsim run` on the paper scenario."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_quickstart_is_make_run_and_make_test():
    text = (REPO / "README.md").read_text(encoding="utf-8")
    first_block = re.search(r"```[^\n]*\n(.*?)```", text, re.S).group(1)
    assert first_block.split("\n")[:-1] == ["make run", "make test"]


def test_make_run_calls_spreadsim_run_on_the_paper_scenario():
    makefile = (REPO / "Makefile").read_text(encoding="utf-8")
    recipe = re.search(r"^run:.*\n\t(.*)$", makefile, re.M).group(1)
    assert re.fullmatch(r"\$\(VENV\)/bin/spreadsim run paper -o \$\(OUT\)( \$\(RUN_ARGS\))?", recipe)
    assert re.search(r"^OUT \?= out$", makefile, re.M)
    assert re.search(r"^RUN_ARGS \?= --fast$", makefile, re.M)
    assert "make test" in (REPO / ".ci" / "run").read_text(encoding="utf-8")
