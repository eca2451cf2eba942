"""Compare two run folders of ``spreadsim run`` value by value: are the results identical?

Every result file of folder A is compared with the same file of folder B:

* NetCDF (``.nc``): every variable and coordinate, bit for bit (NaN equal to NaN), and
  every attribute except the provenance ones that name the time of the run;
* ``summary.json`` and other JSON: every value, recursively, bit for bit, except wall
  times and the run's own time stamps (keys listed in ``VOLATILE_KEYS``, and every key
  ending in ``_utc``); a path into the run folder is compared relative to it;
* CSV and other text: line by line, except comment lines that carry the run's time;
* NumPy ``.npz``: every array bit for bit (a JSON text entry, like a modal file's
  ``provenance``, value by value as JSON);
* figures (``.png``, ``.svg``, ``.gif``), logs, the HTML report and the CFD's own case
  folder are not compared (their bytes hold times, paths and the renderer's metadata).

Usage: ``python scripts/compare_runs.py A B`` prints one line per differing file and
exits 1 if any differs, or files are missing on either side.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import xarray as xr

#: keys whose values change from run to run by design: wall times, time stamps, host
VOLATILE_KEYS = {
    "wall_time_s",
    "elapsed_s",
    "created",
    "date_created",
    "history",
    "host",
    "started",
    "finished",
    "duration_s",
    "run_time_s",
    "time_s",
    "log",
    "created_utc",
    "pid",
    "timing_s",
    "started_utc",
    # simulated time over wall time
    "real_time_factor",
    # the content hash of an input artifact: the files hashed hold time stamps (provenance, NetCDF
    # history), so their hashes differ between any two runs; the files themselves are compared
    "sha256",
    # the cache key of a stage in the run's summary: made of the fingerprint of the stage's code
    # and its inputs' hashes, it changes with any change of the code (and with those time stamps)
    "key",
}
SKIPPED_SUFFIXES = {".png", ".svg", ".gif", ".log", ".html", ".pdf", ".complete", ".lock"}


def _volatile(key: str) -> bool:
    return (
        key in VOLATILE_KEYS
        or "wall_time" in key
        or key.endswith("_wall_s")
        or key.startswith("timing")
        or key.endswith("_utc")
    )


#: The two run folders being compared (absolute, as text): a path into each is compared relative to it.
_ROOTS = ("", "")


def _in_run(a: str, b: str) -> bool:
    """Whether ``a`` and ``b`` name the same place relative to their run folders."""
    ra, rb = _ROOTS
    return bool(ra) and a.startswith(ra + "/") and b.startswith(rb + "/") and a[len(ra) :] == b[len(rb) :]


def _compare_values(a: object, b: object, where: str, out: list[str]) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if _volatile(str(key)):
                continue
            if key not in a or key not in b:
                out.append(f"{where}.{key}: only in {'B' if key not in a else 'A'}")
                continue
            _compare_values(a[key], b[key], f"{where}.{key}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{where}: length {len(a)} != {len(b)}")
            return
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _compare_values(x, y, f"{where}[{i}]", out)
    elif isinstance(a, float) and isinstance(b, float) and np.isnan(a) and np.isnan(b):
        return
    elif isinstance(a, str) and isinstance(b, str) and _in_run(a, b):
        return
    elif a != b or type(a) is not type(b):
        out.append(f"{where}: {a!r} != {b!r}")


def _equal_arrays(a: np.ndarray, b: np.ndarray) -> bool:
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if a.dtype.kind in "fc":
        return bool(np.array_equal(a, b, equal_nan=True))
    return bool(np.array_equal(a, b))


def compare_netcdf(a: Path, b: Path) -> list[str]:
    out: list[str] = []
    with xr.open_dataset(a, decode_times=False) as da, xr.open_dataset(b, decode_times=False) as db:
        _compare_values(dict(da.attrs), dict(db.attrs), "attrs", out)
        for name in sorted(set(da.variables) | set(db.variables)):
            if name not in da.variables or name not in db.variables:
                out.append(f"{name}: only in {'B' if name not in da.variables else 'A'}")
                continue
            va, vb = da[name], db[name]
            if va.dims != vb.dims:
                out.append(f"{name}: dims {va.dims} != {vb.dims}")
            elif not _equal_arrays(np.asarray(va.values), np.asarray(vb.values)):
                out.append(f"{name}: values differ")
            _compare_values(dict(va.attrs), dict(vb.attrs), f"{name}.attrs", out)
    return out


def compare_json(a: Path, b: Path) -> list[str]:
    out: list[str] = []
    _compare_values(json.loads(a.read_text()), json.loads(b.read_text()), a.name, out)
    return out


def compare_npz(a: Path, b: Path) -> list[str]:
    out: list[str] = []
    with np.load(a, allow_pickle=False) as za, np.load(b, allow_pickle=False) as zb:
        for key in sorted(set(za.files) | set(zb.files)):
            if key not in za.files or key not in zb.files:
                out.append(f"{key}: only in one file")
            elif za[key].dtype.kind == "U" and za[key].ndim == 0 and zb[key].dtype.kind == "U":
                _compare_text_entry(str(za[key]), str(zb[key]), key, out)
            elif not _equal_arrays(za[key], zb[key]):
                out.append(f"{key}: values differ")
    return out


def _compare_text_entry(a: str, b: str, key: str, out: list[str]) -> None:
    """A text entry of an ``.npz``: as JSON when it is JSON (e.g. a provenance block), else as text."""
    try:
        ja, jb = json.loads(a), json.loads(b)
    except ValueError:
        if a != b:
            out.append(f"{key}: values differ")
        return
    _compare_values(ja, jb, key, out)


def compare_text(a: Path, b: Path) -> list[str]:
    def lines(path: Path) -> list[str]:
        text = path.read_text(errors="replace").splitlines()
        return [line for line in text if not (line.startswith("#") and ("created" in line or "date" in line))]

    la, lb = lines(a), lines(b)
    if la == lb:
        return []
    for i, (x, y) in enumerate(zip(la, lb, strict=False)):
        if x != y:
            return [f"line {i + 1}: {x[:80]!r} != {y[:80]!r}"]
    return [f"{len(la)} lines != {len(lb)} lines"]


def result_files(folder: Path) -> set[Path]:
    files = set()
    for path in folder.rglob("*"):
        rel = path.relative_to(folder)
        if not path.is_file() or path.suffix in SKIPPED_SUFFIXES or path.name.startswith("."):
            continue
        if "case" in rel.parts or "logs" in rel.parts or rel.parts[0] == "scenario_used.toml":
            continue
        files.add(rel)
    return files


def compare_folders(a: Path, b: Path) -> dict[str, list[str]]:
    """Differences of each result file of ``a`` and ``b`` (files named relative to the folders)."""
    global _ROOTS
    _ROOTS = (str(a.resolve()), str(b.resolve()))
    fa, fb = result_files(a), result_files(b)
    report: dict[str, list[str]] = {}
    for rel in sorted(fa ^ fb):
        report[str(rel)] = [f"only in {'A' if rel in fa else 'B'}"]
    for rel in sorted(fa & fb):
        pa, pb = a / rel, b / rel
        if rel.suffix == ".nc":
            diff = compare_netcdf(pa, pb)
        elif rel.suffix == ".json":
            diff = compare_json(pa, pb)
        elif rel.suffix == ".npz":
            diff = compare_npz(pa, pb)
        else:
            diff = compare_text(pa, pb) if pa.read_bytes() != pb.read_bytes() else []
        if diff:
            report[str(rel)] = diff
    return report


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    parser.add_argument("--max-lines", type=int, default=5, help="differences printed per file")
    args = parser.parse_args()
    report = compare_folders(args.a, args.b)
    n = len(result_files(args.a) | result_files(args.b))
    for rel, diffs in report.items():
        print(f"{rel}:")
        for line in diffs[: args.max_lines]:
            print(f"    {line}")
        if len(diffs) > args.max_lines:
            print(f"    ... {len(diffs) - args.max_lines} more")
    print(f"{n} result files compared, {len(report)} differ")
    sys.exit(1 if report else 0)


if __name__ == "__main__":
    main()
