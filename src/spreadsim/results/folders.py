"""Result folders as transactions: atomic output folders, ``.complete`` markers, SHA-256.

Owns :func:`atomic_output_dir`: a stage writes everything into a temporary sibling folder,
which is renamed onto the requested output folder only when complete, so an interrupted run
never leaves a folder that looks finished. Its ``.complete`` marker names the command and
records the SHA-256 of every file of the result, so a later reader can tell whether a file
was changed, truncated or removed since (:func:`result_changes`). An output folder is
replaced only when it is a finished result of the same command, and then only the files
that result wrote; a folder of other files is refused (or, with ``force``, written into
beside its other files, never over one of them); another command's result is refused also
with ``force`` (:func:`check_output_folder`). So ``-o`` never deletes or overwrites a file
it did not write. A writer holds the folder's lock (:func:`folder_lock`) meanwhile.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import fcntl
import json
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from spreadsim import interrupts
from spreadsim.dependencies import file_digest
from spreadsim.errors import SpreadsimError, UsageError
from spreadsim.version import __version__

__all__ = [
    "COMPLETE_MARKER",
    "RESULT_SUMMARY",
    "atomic_output_dir",
    "check_output_folder",
    "check_results_finite",
    "clean_stale_partials",
    "folder_lock",
    "marker_command",
    "write_marker",
    "is_complete",
    "name_list",
    "recorded_files",
    "result_changes",
    "remove_tree",
]

COMPLETE_MARKER = ".complete"

#: The file every result folder holds: a result written with ``force`` into a folder of
#: other files is refused before any work when one of them has this name.
RESULT_SUMMARY = "summary.json"


@contextlib.contextmanager
def folder_lock(target: str | Path, wait: bool = False) -> Iterator[Path]:
    """Hold the write lock of output folder ``target`` (a ``.<name>.lock`` file beside it).

    The lock is an ``flock``: the kernel releases it when its holder dies, so a lock
    left by a killed run (``kill -9``) is free again; the file is removed on release (a
    file left by a kill means nothing).

    Raises
    ------
    UsageError
        When another spreadsim process holds it (and ``wait`` is False).
    """
    target = Path(target).expanduser().resolve()
    lock_path = target.parent / f".{target.name}.lock"
    while True:
        try:
            handle = open(lock_path, "a+", encoding="utf-8")
        except OSError as exc:
            raise UsageError(f"cannot write into {target.parent}: {exc.strerror}") from None
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "another spreadsim process"
            handle.close()
            raise UsageError(
                f"{target} is being written by {holder}; wait for it to finish or choose another -o folder"
            ) from None
        try:  # the holder before us may have removed the file after we opened it: lock the file that is there
            if os.stat(lock_path).st_ino == os.fstat(handle.fileno()).st_ino:
                break
        except FileNotFoundError:
            pass
        handle.close()
    try:
        handle.seek(0)
        handle.truncate()
        handle.write(f"spreadsim pid {os.getpid()} since {_dt.datetime.now(_dt.UTC).isoformat(timespec='seconds')}\n")
        handle.flush()
        yield target
    finally:
        with contextlib.suppress(OSError):
            lock_path.unlink()
        handle.close()


def marker_command(path: str | Path) -> str | None:
    """The command named by the ``.complete`` marker of a result folder (``""``: a marker
    of an older spreadsim that names none; ``None``: no finished result)."""
    if not (Path(path) / COMPLETE_MARKER).is_file():
        return None
    data = _marker(Path(path))
    return str(data.get("command", "")) if isinstance(data, dict) else ""


def write_marker(folder: str | Path, command: str, **extra: Any) -> Path:
    """Write the ``.complete`` marker naming ``command`` into ``folder`` with ``extra``
    entries (a folder that the command keeps writing into, like ``spreadsim run``'s, gets
    one that records no files)."""
    marker = {
        "command": command,
        "spreadsim": __version__,
        "finished_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        **extra,
    }
    path = Path(folder) / COMPLETE_MARKER
    path.write_text(json.dumps(marker) + "\n", encoding="utf-8")
    return path


def _result_files(folder: Path) -> list[str]:
    """Every file under ``folder`` but its marker, as a POSIX path relative to it."""
    return sorted(
        rel for p in folder.rglob("*") if p.is_file() and (rel := p.relative_to(folder).as_posix()) != COMPLETE_MARKER
    )


def recorded_files(path: str | Path) -> dict[str, dict[str, Any]] | None:
    """The files the finished result in ``path`` wrote, as its marker records them:
    relative path -> ``{"sha256": hex digest, "size": bytes}``.

    Returns
    -------
    dict or None
        ``None`` when ``path`` holds no finished result or its marker records no files
        (a result of an older spreadsim, or a folder marker like ``spreadsim run``'s).
    """
    data = _marker(Path(path)) if (Path(path) / COMPLETE_MARKER).is_file() else None
    files = data.get("files") if isinstance(data, dict) else None
    if not isinstance(files, dict):
        return None
    return {str(k): v for k, v in files.items() if isinstance(v, dict) and isinstance(v.get("sha256"), str)}


def result_changes(path: str | Path, names: Iterable[str] | None = None) -> list[str] | None:
    """What happened to the files of the finished result in ``path`` since it was written.

    Every file its marker records (:func:`recorded_files`) is hashed again and compared.

    Parameters
    ----------
    path
        The result folder.
    names
        Check only these files (relative paths); default every recorded file.

    Returns
    -------
    list of str or None
        One line per file that is missing, unreadable or changed (e.g. ``"summary.json
        changed since it was written (its SHA-256 differs)"``); empty: all as written.
        ``None`` when the result records no file hashes.
    """
    folder = Path(path)
    recorded = recorded_files(folder)
    if recorded is None:
        return None
    wanted = None if names is None else set(names)
    problems = []
    for rel, record in sorted(recorded.items()):
        if wanted is not None and rel not in wanted:
            continue
        file = folder / rel
        try:
            size = file.stat().st_size
            digest = file_digest(file)
        except FileNotFoundError:
            problems.append(f"{rel} is missing")
            continue
        except IsADirectoryError:
            problems.append(f"{rel} is a folder now")
            continue
        except OSError as exc:
            problems.append(f"{rel} cannot be read ({exc.strerror or type(exc).__name__})")
            continue
        if digest == record["sha256"]:
            continue
        written = record.get("size")
        if isinstance(written, int) and size < written:
            problems.append(
                f"{rel} is shorter than when it was written ({size} of {written} bytes: truncated or edited)"
            )
        elif isinstance(written, int) and size > written:
            problems.append(f"{rel} changed since it was written ({size} bytes, {written} when written)")
        else:
            problems.append(f"{rel} changed since it was written (its SHA-256 differs)")
    return problems


def name_list(names: Sequence[str], limit: int = 4) -> str:
    """Names for a message: ``"a"``, ``"a and b"``, ``"a, b and c"``; after ``limit``
    names, how many more."""
    shown = list(names[:limit]) + ([f"{len(names) - limit} more"] if len(names) > limit else [])
    return shown[0] if len(shown) == 1 else f"{', '.join(shown[:-1])} and {shown[-1]}"


def check_output_folder(
    path: str | Path, command: str, force: bool = False, writes: Sequence[str] = (RESULT_SUMMARY,)
) -> Path:
    """Refuse an output folder that a result of ``command`` may not be written into.

    Accepted: a new folder, an empty one, or a finished spreadsim result of the same
    command (its ``.complete`` marker says so), whose files the new result replaces.
    A folder holding files of no spreadsim result is refused unless ``force``, which
    writes the result beside them; even then it is refused when one of them has a name
    in ``writes`` (a file every result of the command writes), because the result would
    overwrite it. A folder holding another command's result is refused, ``force`` or not.

    Parameters
    ----------
    path
        The ``-o`` folder.
    command
        The command whose result goes into it (as its marker will name it).
    force
        Accept a folder of other files (``--force``).
    writes
        Files the result certainly writes, refused in a folder of other files.

    Returns
    -------
    Path
        The folder, resolved.

    Raises
    ------
    UsageError
        A file, a folder holding files it may not take, or an unwritable place; one line
        saying what is in the folder and what to do.
    """
    target = Path(path).expanduser().resolve()
    if target.exists() and not target.is_dir():
        raise UsageError(f"-o {path}: {target} is a file, not a folder; choose a folder")
    parent = target.parent
    probe = parent
    while not probe.exists():
        probe = probe.parent
    if not os.access(probe, os.W_OK | os.X_OK):
        raise UsageError(f"-o {path}: {target} cannot be written: {probe} is not writable")
    if not target.is_dir() or not any(target.iterdir()):
        return target
    made_by = marker_command(target)
    what = "a run" if command == "run" else f"the {command} result"
    if made_by not in (None, "", command):
        raise UsageError(
            f"-o {path}: {target} holds a spreadsim {made_by} result, which {what} would overwrite"
            + ("" if command == "run" else " (refused also with --force)")
            + f"; choose a new or empty folder, or delete that {made_by} result first"
        )
    if made_by is None and not force:
        raise UsageError(
            f"-o {path}: {target} holds files and is no spreadsim result; choose a new or empty folder, "
            f"or add --force to write the {command} result into it (other files are kept)"
        )
    theirs = [name for name in writes if (target / name).exists()] if made_by is None else []
    if theirs:
        raise UsageError(
            f"-o {path}: {target} holds {name_list(theirs)}, which no spreadsim {command} result wrote and "
            f"{what} would overwrite, --force or not; move {'it' if len(theirs) == 1 else 'them'} away "
            "or choose a new or empty folder"
        )
    return target


def clean_stale_partials(target: Path) -> None:
    """Remove the hidden temporary folders of earlier writers of ``target`` that died
    (call while holding :func:`folder_lock`, so none of them is still writing), and those
    an interrupted writer left to be removed in the background (:func:`remove_tree`)."""
    for pattern in (f".{target.name}.partial-*", f".{target.name}.old-*", f".{target.name}.removing-*"):
        for tmp in target.parent.glob(pattern):
            shutil.rmtree(tmp, ignore_errors=True)


def remove_tree(folder: Path, background: bool = False) -> None:
    """Remove ``folder``; ``background``: at once out of sight, the deleting left to a process
    of its own.

    An interrupted run must end within a moment, and deleting a partial result can take
    far longer (a CFD case of thousands of time folders: tens of seconds). In the
    background the folder is first renamed to a hidden ``.<name>.removing-<pid>-...``
    sibling (one system call), so that nothing half-written is left under a name any
    reader takes for a result, then ``rm -rf`` deletes it in a session of its own, which
    outlives this process; a name left by a killed ``rm`` is removed by the next writer of
    the folder (:func:`clean_stale_partials`).
    """
    if not background:
        shutil.rmtree(folder, ignore_errors=True)
        return
    name = folder.name.split(".partial-", 1)[0] if ".partial-" in folder.name else f".{folder.name}"
    trash = folder.with_name(f"{name}.removing-{os.getpid()}-{_dt.datetime.now().strftime('%H%M%S%f')}")
    try:
        os.replace(folder, trash)
    except OSError:
        shutil.rmtree(folder, ignore_errors=True)
        return
    import subprocess

    try:
        subprocess.Popen(
            ["rm", "-rf", "--", str(trash)],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,  # a second Ctrl-C on the terminal does not stop it
        )
    except OSError:
        shutil.rmtree(trash, ignore_errors=True)


@contextlib.contextmanager
def atomic_output_dir(path: str | Path, command: str = "", force: bool = False, lock: bool = True) -> Iterator[Path]:
    """Yield a fresh temporary folder whose content becomes ``path`` once the block succeeds.

    ``path`` is checked first (:func:`check_output_folder`): a new or empty folder, or a
    finished result of the same ``command``, whose files are replaced; with ``force`` a
    folder of other files too. No file in ``path`` that this command's results did not
    write is deleted or overwritten: should the finished result have a file of the same
    name as one of them, nothing in ``path`` changes, the result goes into a new sibling
    folder and :class:`UsageError` says where. On an exception (or a kill) the temporary
    folder is removed (a later writer removes one left by a kill) and ``path`` is
    untouched. A ``.complete`` marker naming ``command`` and recording the SHA-256 and
    size of every file is written last, so readers can tell a finished result folder
    from anything else and a changed file from the one written (:func:`result_changes`).
    ``lock``: hold :func:`folder_lock` meanwhile (the chain holds its own lock instead).
    """
    target = check_output_folder(path, command, force)
    with folder_lock(target) if lock else contextlib.nullcontext(target):
        target.parent.mkdir(parents=True, exist_ok=True)
        if lock:
            clean_stale_partials(target)
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.partial-", dir=target.parent))
        try:
            yield tmp
            interrupts.check()  # an interrupt swallowed on the way keeps the result from being made final
            check_results_finite(tmp)
            files = {
                rel: {"sha256": file_digest(tmp / rel), "size": (tmp / rel).stat().st_size}
                for rel in _result_files(tmp)
            }
            entries = sorted(p.name for p in tmp.iterdir())
            write_marker(tmp, command, entries=entries, files=files, dirs=_result_dirs(tmp))
            _install(tmp, target, command)
        except BaseException as exc:
            # after an interrupt the command must end at once: the deleting goes on in the background
            remove_tree(tmp, background=isinstance(exc, KeyboardInterrupt) or interrupts.interrupted())
            raise


def _result_dirs(folder: Path) -> list[str]:
    """Every folder under ``folder``, as a POSIX path relative to it."""
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_dir() and not p.is_symlink())


def _owned(target: Path, command: str) -> tuple[set[str], set[str]]:
    """The files and the folders in ``target`` that the result of ``command`` there before
    wrote (none if another command's: :func:`check_output_folder` refuses those)."""
    previous = _marker(target) if (target / COMPLETE_MARKER).is_file() else None
    if not isinstance(previous, dict) or str(previous.get("command", "")) not in ("", command):
        return set(), set()
    files, dirs = previous.get("files"), previous.get("dirs")
    if isinstance(files, dict):
        return {str(rel) for rel in files}, {str(rel) for rel in dirs} if isinstance(dirs, list) else set()
    owned: set[str] = set()  # an older spreadsim's marker lists only its top-level entries
    folders: set[str] = set()
    for name in previous.get("entries", []):
        entry = target / str(name)
        if entry.parent != target or not (entry.exists() or entry.is_symlink()):
            continue
        if entry.is_dir() and not entry.is_symlink():
            folders.add(str(name))
            for p in entry.rglob("*"):
                rel = p.relative_to(target).as_posix()
                (folders if p.is_dir() and not p.is_symlink() else owned).add(rel)
        else:
            owned.add(str(name))
    return owned, folders


def _blocker(target: Path, rel: str, owned: set[str]) -> str | None:
    """The file in ``target`` (a relative path) that no earlier result of the command
    wrote (none of ``owned``) and that installing the result's file or folder ``rel``
    would overwrite or delete; ``None`` if there is none."""
    parts = rel.split("/")
    for k in range(1, len(parts) + 1):
        here = "/".join(parts[:k])
        path = target / here
        if path.is_symlink() or path.is_file():  # a file where the result has a folder, or its file
            return None if here in owned else here
        if not path.exists():
            return None
    return None  # folders all the way: files of somebody's in a folder where the result has a file are _blocking_in's


def _blocking_in(target: Path, rel: str, owned: set[str]) -> str | None:
    """For the result's file ``rel``: a file of somebody else's under a folder at that place."""
    dest = target / rel
    if not dest.is_dir() or dest.is_symlink():
        return None
    return next(
        (
            q
            for p in sorted(dest.rglob("*"))
            if (p.is_symlink() or not p.is_dir()) and (q := p.relative_to(target).as_posix()) not in owned
        ),
        None,
    )


def _free_sibling(target: Path, command: str) -> Path:
    """A sibling folder of ``target`` that does not exist yet, named after it and ``command``."""
    base = f"{target.name}-{command or 'result'}"
    candidate, n = target.parent / base, 1
    while candidate.exists() or candidate.is_symlink():
        n += 1
        candidate = target.parent / f"{base}-{n}"
    return candidate


def _install(tmp: Path, target: Path, command: str) -> None:
    """Move the finished ``tmp`` onto ``target``.

    A new target is the renamed ``tmp``. Into an existing folder the files are moved one
    by one, after removing those that the result of ``command`` there before had written
    (its marker lists them) and the folders of it left empty, so files a user put beside
    a result, or into its folders, stay; the marker goes last. Should the result have a
    file or folder where ``target`` holds a file that no such result wrote, nothing in
    ``target`` changes: the result becomes a new sibling folder and :class:`UsageError`
    says so.
    """
    if not target.exists():
        os.replace(tmp, target)
        return
    owned, folders = _owned(target, command)
    new, new_dirs = _result_files(tmp), _result_dirs(tmp)
    found = [_blocker(target, rel, owned) for rel in [*new_dirs, *new]]
    found += [_blocking_in(target, rel, owned) for rel in new]
    blocked = sorted({rel for rel in found if rel is not None})
    if blocked:
        kept = _free_sibling(target, command)
        os.rename(tmp, kept)
        whose = f"spreadsim {command} result" if command else "spreadsim result"
        one = len(blocked) == 1
        raise UsageError(
            f"{target} holds {name_list(blocked)}, which no {whose} wrote and the result would overwrite; "
            f"{'it is' if one else 'they are'} kept, and the finished result is in {kept} instead; "
            f"move {'it' if one else 'them'} away or choose a new or empty folder next time"
        )
    (target / COMPLETE_MARKER).unlink(missing_ok=True)
    for rel in sorted(owned):
        old = target / rel
        if old.is_symlink() or old.is_file():
            old.unlink()
    for rel in sorted(folders, key=lambda r: -r.count("/")):  # the old result's folders it left empty
        old = target / rel
        if old.is_dir() and not old.is_symlink() and not any(old.iterdir()):
            old.rmdir()
    for rel in new_dirs:  # folders of the result, empty ones too
        dest = target / rel
        if dest.is_symlink() or dest.is_file():  # a file of the old result
            dest.unlink()
        dest.mkdir(parents=True, exist_ok=True)
    for rel in [*new, COMPLETE_MARKER]:
        dest = target / rel
        dest.parent.mkdir(parents=True, exist_ok=True)
        if dest.is_dir() and not dest.is_symlink():  # holds no file (checked above): empty folders only
            for sub in sorted(dest.rglob("*"), key=lambda p: -len(p.parts)):
                sub.rmdir()
            dest.rmdir()
        os.replace(tmp / rel, dest)
    shutil.rmtree(tmp)


def _marker(folder: Path) -> Any:
    try:
        return json.loads((folder / COMPLETE_MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def check_results_finite(folder: str | Path) -> None:
    """Refuse a result whose data hold NaN or infinity: every numeric variable of every
    NetCDF file under ``folder`` must be finite (a summary's null must be explained by
    the stage instead).

    Raises
    ------
    SpreadsimError
        Naming the file, the variable and the count.
    """
    folder = Path(folder)
    files = sorted(folder.rglob("*.nc"))
    if not files:
        return
    import xarray as xr

    for path in files:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            for name, var in ds.data_vars.items():
                if not (np.issubdtype(var.dtype, np.floating) or np.issubdtype(var.dtype, np.complexfloating)):
                    continue
                values = np.asarray(var.values)
                bad = int(values.size - np.isfinite(values).sum())
                if bad:
                    raise SpreadsimError(
                        f"result check: {path.relative_to(folder)} variable {name!r} holds {bad} NaN/infinite "
                        f"value(s) of {values.size}; the computation diverged or met a singular model"
                    )


def is_complete(path: str | Path) -> bool:
    """True when ``path`` is a result folder whose writing finished."""
    return (Path(path) / COMPLETE_MARKER).is_file()
