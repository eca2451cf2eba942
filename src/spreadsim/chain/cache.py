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
the same thing, so a result is reused exactly when it would be computed again, and
when its files are still the ones it wrote: the ``.complete`` marker of the result
records the SHA-256 of every file (:func:`spreadsim.results.result_changes`), and a
file changed, truncated, removed or unreadable since makes the stage run again
(:func:`cache_state` says which file).
"""

from __future__ import annotations

import ast
import functools
import hashlib
import json
from collections.abc import MutableMapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from spreadsim import dependencies
from spreadsim.artifacts import StageInputs
from spreadsim.results import is_complete, result_changes
from spreadsim.scenario import Scenario, dotted_value
from spreadsim.version import __version__

from .registry import Stage

__all__ = [
    "STAGE_META",
    "CacheState",
    "import_closure",
    "code_fingerprint",
    "stage_key",
    "stored_meta",
    "cache_state",
    "is_current",
    "versions",
]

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


@dataclass(frozen=True)
class CacheState:
    """Whether the result in a stage's folder can be reused, and if not, why.

    Attributes
    ----------
    current
        The result is there, its recorded inputs are unchanged and its files are the
        ones the stage wrote.
    reason
        Why it is not current (``""`` when it is), e.g. ``"its result summary.json
        changed since it was written (its SHA-256 differs)"``.
    damaged
        A finished result is there, but a file of it was changed, removed or cannot
        be read since the stage wrote it (or its cache record was).
    """

    current: bool
    reason: str = ""
    damaged: bool = False


def _changes(folder: Path, verified: MutableMapping[Path, list[str] | None] | None) -> list[str] | None:
    """:func:`~spreadsim.results.result_changes` of ``folder``, once per ``verified`` memo."""
    if verified is not None and folder in verified:
        return verified[folder]
    changes = result_changes(folder)
    if verified is not None:
        verified[folder] = changes
    return changes


def _damage(changes: list[str]) -> CacheState:
    listed = "; ".join(changes[:3]) + (f"; and {len(changes) - 3} more" if len(changes) > 3 else "")
    return CacheState(False, f"its result {listed}", damaged=True)


def cache_state(
    stage: Stage,
    folder: Path,
    scenario: Scenario,
    fast: bool,
    inputs: StageInputs,
    code: str | None = None,
    verified: MutableMapping[Path, list[str] | None] | None = None,
) -> CacheState:
    """Whether ``folder`` holds a reusable result of ``stage``, and if not, why.

    Reusable: a finished result whose recorded inputs have their recorded values (the
    key of :func:`stage_key`) and whose files all have the SHA-256 recorded when the
    stage finished.

    Parameters
    ----------
    stage
        The stage.
    folder
        Its result folder, ``OUT/<stage>``.
    scenario
        The scenario of this run.
    fast
        Whether this run is a ``--fast`` one.
    inputs
        The artifacts of its upstream stages there now.
    code
        The stage's :func:`code_fingerprint`, if already known.
    verified
        A memo of the file checks by folder, for a run that asks twice about one folder
        (the files are hashed once).

    Returns
    -------
    CacheState
        Current, or the reason it is not.
    """
    if not folder.is_dir():
        return CacheState(False, "no earlier result in its folder")
    if not is_complete(folder):
        return CacheState(False, "its folder holds no finished result")
    meta = stored_meta(folder)
    if meta is None:  # a removed or edited cache record or summary is a changed file of the result
        changes = _changes(folder, verified)
        return _damage(changes) if changes else CacheState(False, f"its cache record {STAGE_META} cannot be read")
    gone = [name for name in meta["consumed"] if name not in inputs.available]
    if gone:
        what = "results it used are" if len(gone) > 1 else "a result it used is"
        return CacheState(False, f"{what} not there: {', '.join(gone)}")
    if code is None:
        code = code_fingerprint(stage)
    key = stage_key(stage, scenario, fast, meta["reads"], list(meta["files"]), list(meta["consumed"]), inputs, code)
    if key != meta["key"]:
        if meta.get("code") not in (None, code):
            return CacheState(False, "its code changed")
        if meta.get("fast") not in (None, bool(fast)):
            return CacheState(False, "it ran " + ("without" if fast else "with") + " --fast before")
        return CacheState(False, "inputs changed")
    changes = _changes(folder, verified)
    if changes is None:
        return CacheState(False, "its result records no file hashes (written by an older spreadsim)")
    return _damage(changes) if changes else CacheState(True)


def is_current(
    stage: Stage, folder: Path, scenario: Scenario, fast: bool, inputs: StageInputs, code: str | None = None
) -> bool:
    """Whether ``folder`` holds a reusable result of ``stage`` (:func:`cache_state`;
    ``code``: the stage's :func:`code_fingerprint`, if already known)."""
    return cache_state(stage, folder, scenario, fast, inputs, code).current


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
