"""What the probes of ``scripts/`` share: one command line through :func:`spreadsim.cli.main`
in this process, with what it printed (Python's streams and the file descriptors), its
exit code and any exception that escaped it; and the files of folders, to tell what a
command wrote, changed or removed.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import sys
import tempfile
import time
import traceback
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from spreadsim.cli import main

# the study probes run the analytic test functions of tests/study_functions.py (python:tests.study_functions:...)
_SOURCE_TREE = str(Path(__file__).resolve().parent.parent)
if _SOURCE_TREE not in sys.path:
    sys.path.append(_SOURCE_TREE)

__all__ = ["Call", "FolderChange", "call", "snapshot", "compare", "in_folder"]


@dataclass(frozen=True)
class Call:
    """One command line and what became of it.

    Attributes
    ----------
    args
        The command line (without ``spreadsim``).
    code
        The exit code; None when an exception escaped :func:`~spreadsim.cli.main` or one of
        ``stops`` ended the command.
    stdout, stderr
        What it printed, Python's stream and the file descriptor's together.
    error
        The traceback of an exception that escaped, ``""`` if none did.
    stopped
        One of the ``stops`` of :func:`call` ended it: the command reached the work it
        stands for.
    seconds
        Wall time.
    """

    args: tuple[str, ...]
    code: int | None
    stdout: str
    stderr: str
    error: str = ""
    stopped: bool = False
    seconds: float = 0.0

    @property
    def traceback(self) -> bool:
        """An exception escaped, or the output shows a traceback."""
        return bool(self.error) or "Traceback" in self.stdout or "Traceback" in self.stderr

    @property
    def lines(self) -> list[str]:
        """The non-blank lines of standard error."""
        return [line.strip() for line in self.stderr.splitlines() if line.strip()]


@contextlib.contextmanager
def _descriptors_to(path: Path) -> Iterator[None]:
    """File descriptors 1 and 2 into ``path`` (what C code and subprocesses print)."""
    sys.stdout.flush()
    sys.stderr.flush()
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    saved = (os.dup(1), os.dup(2))
    try:
        os.dup2(fd, 1)
        os.dup2(fd, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for f in (fd, *saved):
            os.close(f)


def call(args: Sequence[str], stops: tuple[type[BaseException], ...] = ()) -> Call:
    """Run ``spreadsim ARGS`` in this process and return what became of it.

    Parameters
    ----------
    args
        The command line.
    stops
        Exceptions that stand for the command's work (a probe's trap): raised, they end
        the command as ``stopped``.

    Returns
    -------
    Call
        The exit code (``SystemExit`` of the argument parser included), the output and
        any escaped exception.
    """
    out, err = io.StringIO(), io.StringIO()
    code: int | None = None
    error = ""
    stopped = False
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="probe-fd-") as tmp:
        raw = Path(tmp) / "fd.txt"
        with _descriptors_to(raw), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(list(args))
            except SystemExit as exc:  # the argument parser's own exit
                code = exc.code if isinstance(exc.code, int) else 2
            except stops:
                stopped = True
            except Exception:  # noqa: BLE001 - a traceback is what the probe counts
                error = traceback.format_exc()
        printed = raw.read_text(encoding="utf-8", errors="replace")
    return Call(
        tuple(args), code, out.getvalue(), err.getvalue() + printed, error, stopped, time.perf_counter() - start
    )


@dataclass(frozen=True)
class FolderChange:
    """What changed among the files of a snapshot: paths relative to its root (POSIX)."""

    new: list[str] = field(default_factory=list)
    changed: list[str] = field(default_factory=list)
    vanished: list[str] = field(default_factory=list)

    def __bool__(self) -> bool:
        return bool(self.new or self.changed or self.vanished)

    def describe(self, limit: int = 4) -> str:
        """The changes in words, at most ``limit`` paths per kind."""
        parts = []
        for what, paths in (("new", self.new), ("changed", self.changed), ("gone", self.vanished)):
            if paths:
                more = f" and {len(paths) - limit} more" if len(paths) > limit else ""
                parts.append(f"{what}: {', '.join(paths[:limit])}{more}")
        return "; ".join(parts)


def snapshot(root: Path) -> dict[str, str]:
    """Every file and folder under ``root``: the SHA-256 of each file's bytes (``"dir"`` for
    a folder), by path relative to ``root``."""
    found: dict[str, str] = {}
    if not root.exists():
        return found
    for path in sorted(root.rglob("*")):
        rel = path.relative_to(root).as_posix()
        if path.is_dir() and not path.is_symlink():
            found[rel] = "dir"
        elif path.is_file():
            found[rel] = hashlib.sha256(path.read_bytes()).hexdigest()
    return found


def compare(before: dict[str, str], after: dict[str, str]) -> FolderChange:
    """What changed between two :func:`snapshot` s of one folder."""
    return FolderChange(
        new=sorted(set(after) - set(before)),
        changed=sorted(p for p in before.keys() & after.keys() if before[p] != after[p]),
        vanished=sorted(set(before) - set(after)),
    )


@contextlib.contextmanager
def in_folder(folder: Path) -> Iterator[Path]:
    """Work in ``folder`` (made if needed), then go back."""
    folder.mkdir(parents=True, exist_ok=True)
    with contextlib.chdir(folder):
        yield folder
