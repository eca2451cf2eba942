"""Cache keys of stage results: made from what a stage used, never from a hand-kept list.

A stage's key hashes

* the current values of the scenario keys it read when it ran, and the content of the
  files named in the scenario that it read (recorded by :mod:`spreadsim.dependencies`);
* the content of the artifacts of other stages that it consumed (:mod:`spreadsim.artifacts`);
* ``--fast``, the versions of spreadsim and its libraries, and :func:`code_fingerprint`:
  the source of every ``spreadsim`` module in the static import closure of the stage's
  module (:func:`import_closure`), lazy imports inside functions included.

The reads are recorded during the stage's run and stored beside its result
(``.stage.json``); a later run recomputes the key from the *current* values of those
reads. Same values, same reads: a deterministic stage given the values it read does
the same thing, so a result is reused exactly when it would be computed again.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from spreadsim import __version__, dependencies
from spreadsim.artifacts import StageInputs
from spreadsim.results import is_complete
from spreadsim.scenario import Scenario, dotted_value

from .registry import Stage

__all__ = ["STAGE_META", "import_closure", "code_fingerprint", "stage_key", "stored_meta", "is_current", "versions"]

#: Per-stage metadata file inside a completed stage folder (cache key, reads, timing).
STAGE_META = ".stage.json"
_PACKAGE_DIR = Path(__file__).resolve().parents[1]  # src/spreadsim


def _module_file(module: str, root: Path) -> Path | None:
    """Source file of ``spreadsim`` module ``module`` under package folder ``root``."""
    base = root.joinpath(*module.split(".")[1:])
    if (base / "__init__.py").is_file():
        return base / "__init__.py"
    file = base.with_suffix(".py")
    return file if file.is_file() else None


def _imported_modules(module: str, file: Path) -> set[str]:
    """Absolute names of every module an ``import`` anywhere in ``file`` may load."""
    package = module if file.name == "__init__.py" else module.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(file.read_bytes(), filename=str(file))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base_parts = parts[: len(parts) - node.level + 1]
                base = ".".join(base_parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names)  # `from pkg import submodule`
    return found


def import_closure(module: str, root: Path | None = None) -> list[Path]:
    """The ``spreadsim`` source files that importing ``module`` can execute.

    Static: every ``import`` statement in every reached file counts, also those inside
    functions (the lazy imports of the stages), together with the ``__init__`` of each
    package on the way. ``root``: the ``spreadsim`` package folder (default: this one).
    """
    root = _PACKAGE_DIR if root is None else Path(root)
    seen: set[str] = set()
    files: set[Path] = set()
    todo = [module]
    while todo:
        name = todo.pop()
        if name in seen or not (name == "spreadsim" or name.startswith("spreadsim.")):
            continue
        seen.add(name)
        parts = name.split(".")
        todo.extend(".".join(parts[:i]) for i in range(1, len(parts)))  # parent packages run first
        file = _module_file(name, root)
        if file is None:
            continue
        files.add(file)
        todo.extend(_imported_modules(name, file))
    return sorted(files)


def code_fingerprint(stage: Stage, root: Path | None = None) -> str:
    """Hash of the source of every ``spreadsim`` module in the stage's import closure."""
    root = _PACKAGE_DIR if root is None else Path(root)
    h = hashlib.sha256()
    for f in import_closure(stage.module, root):
        h.update(str(f.relative_to(root)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


_ABSENT = "<absent>"


def _digest_or_none(path: str | Path) -> str | None:
    try:
        return dependencies.file_digest(path)
    except OSError:
        return None


def stage_key(
    stage: Stage,
    scenario: Scenario,
    fast: bool,
    reads: Sequence[str],
    files: Sequence[str],
    consumed: Sequence[str],
    inputs: StageInputs,
    code: str | None = None,
) -> str:
    """Cache key of ``stage`` from what it used: the current values of the scenario keys
    ``reads``, the current content of ``files`` and of the artifacts ``consumed`` (from
    ``inputs``), ``fast``, the versions and the code fingerprint."""
    data = scenario.to_dict(record=False)
    values = {}
    for key in reads:
        value = dotted_value(data, key)
        values[key] = _ABSENT if value is None else value
    artifacts = {
        name: (
            inputs.available[name].digest()
            if name in inputs.available and inputs.available[name].path.is_file()
            else None
        )
        for name in consumed
    }
    payload = {
        "stage": stage.name,
        "target": stage.target,
        "fast": bool(fast),
        "versions": _library_versions(),
        "code": code if code is not None else code_fingerprint(stage),
        "scenario": values,
        "files": {f: _digest_or_none(f) for f in files},
        "artifacts": artifacts,
    }
    blob = json.dumps(payload, sort_keys=True, separators=(",", ":"), default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:20]


def stored_meta(folder: Path) -> dict[str, Any] | None:
    """``.stage.json`` of the completed result in ``folder`` (None: no complete result)."""
    meta = folder / STAGE_META
    if not is_complete(folder) or not meta.is_file() or not (folder / "summary.json").is_file():
        return None
    try:
        data = json.loads(meta.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and {"key", "reads", "files", "consumed"} <= set(data) else None


def is_current(
    stage: Stage, folder: Path, scenario: Scenario, fast: bool, inputs: StageInputs, code: str | None = None
) -> bool:
    """Whether ``folder`` holds a result of ``stage`` whose recorded inputs are unchanged
    (``code``: the stage's :func:`code_fingerprint`, if already known)."""
    meta = stored_meta(folder)
    if meta is None:
        return False
    if any(name not in inputs.available for name in meta["consumed"]):
        return False
    key = stage_key(stage, scenario, fast, meta["reads"], list(meta["files"]), list(meta["consumed"]), inputs, code)
    return key == meta["key"]


@functools.lru_cache(maxsize=1)
def _library_versions() -> tuple[tuple[str, str], ...]:
    return tuple(sorted((k, v) for k, v in versions().items() if k != "platform"))


def versions() -> dict[str, str]:
    """Versions of Python, spreadsim, the libraries of the chain and OpenFOAM."""
    import platform
    from importlib import metadata

    out = {"python": platform.python_version(), "spreadsim": __version__, "platform": platform.platform()}
    for dist in (
        "numpy",
        "scipy",
        "sympy",
        "numba",
        "matplotlib",
        "xarray",
        "pydantic",
        "gmsh",
        "scikit-fem",
        "meshio",
        "foamlib",
        "exudyn",
        "control",
    ):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            continue
    for candidate in ("/usr/lib/openfoam", "/opt/openfoam"):
        p = Path(candidate)
        if p.is_dir():
            found = sorted(x.name for x in p.iterdir() if x.name.startswith("openfoam"))
            if found:
                out["openfoam"] = found[-1]
                break
    return out
