"""The layering of the packages (docs/architecture.md) holds, and its check fails when an
import breaks it: the import-linter contracts of pyproject.toml, run on the real package
and on copies with one wrong import added."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINT_IMPORTS = Path(sys.executable).parent / "lint-imports"


def _lint(package_parent: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(package_parent)}
    return subprocess.run(
        [str(LINT_IMPORTS), "--config", str(ROOT / "pyproject.toml"), "--no-cache"],
        capture_output=True,
        text=True,
        env=env,
        cwd=package_parent,
        timeout=120,
    )


def _copy_with(tmp_path: Path, module: str, added: str) -> Path:
    """A copy of the package with ``added`` appended to ``module`` (a path inside it)."""
    parent = tmp_path / "src"
    shutil.copytree(ROOT / "src" / "spreadsim", parent / "spreadsim", ignore=shutil.ignore_patterns("__pycache__"))
    target = parent / "spreadsim" / module
    target.write_text(target.read_text() + "\n\n" + added + "\n")
    return parent


def test_the_package_keeps_both_contracts():
    result = _lint(ROOT / "src")
    assert result.returncode == 0, result.stdout[-3000:]
    assert "2 kept, 0 broken" in result.stdout


@pytest.mark.parametrize(
    ("module", "added", "expected"),
    [
        # a domain package reaching up into the report, lazily inside a function
        (
            "slosh/case.py",
            "def _peek():\n    from spreadsim.report import build\n\n    return build",
            "spreadsim.slosh is not allowed to import spreadsim.report",
        ),
        # the bottom layer importing a domain
        (
            "linear/system.py",
            "def _peek():\n    from spreadsim.vibration import analysis\n\n    return analysis",
            "spreadsim.linear is not allowed to import spreadsim.vibration",
        ),
        # an import for type checkers only counts too
        (
            "linear/system.py",
            "from typing import TYPE_CHECKING\n\nif TYPE_CHECKING:\n    from spreadsim.report import build",
            "spreadsim.linear is not allowed to import spreadsim.report",
        ),
        # two modules of one package importing each other
        (
            "linear/system.py",
            "def _peek():\n    from spreadsim.linear import modes\n\n    return modes",
            "No cycles are allowed in spreadsim.linear",
        ),
    ],
)
def test_one_wrong_import_breaks_the_check(tmp_path, module, added, expected):
    result = _lint(_copy_with(tmp_path, module, added))
    assert result.returncode != 0
    assert expected in result.stdout, result.stdout[-3000:]
