"""Readers of an interFoam run: function-object tables and fields, as numpy arrays.

Function-object outputs (``postProcessing/<name>/<startTime>/<file>``) are
whitespace tables with ``#`` comments and vectors in parentheses; a restarted run adds
one folder per start time, which :func:`read_table` joins (later runs override
overlapping times). Fields are read with foamlib.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["read_table", "read_forces", "read_field_series", "field_times"]


def _start_dirs(folder: Path) -> list[Path]:
    dirs = []
    for d in folder.iterdir() if folder.is_dir() else ():
        try:
            dirs.append((float(d.name), d))
        except ValueError:
            continue
    return [d for _, d in sorted(dirs)]


def _parse(path: Path) -> np.ndarray:
    rows = []
    ncol = None
    with open(path) as fh:
        for line in fh:
            if not line.strip() or line.lstrip().startswith("#"):
                continue
            vals = line.replace("(", " ").replace(")", " ").split()
            if ncol is None:
                ncol = len(vals)
            if len(vals) == ncol:  # a partly written last line is dropped
                rows.append(vals)
    if not rows:
        return np.empty((0, 0))
    return np.array(rows, dtype=float)


def read_table(case: Path, function: str, filename: str) -> np.ndarray:
    """Rows ``(time, values...)`` of one function-object output file of ``case``.

    Raises
    ------
    FileNotFoundError
        When the function object wrote nothing.
    """
    base = Path(case) / "postProcessing" / function
    parts = [_parse(d / filename) for d in _start_dirs(base) if (d / filename).is_file()]
    parts = [p for p in parts if p.size]
    if not parts:
        raise FileNotFoundError(f"no output of function object {function!r} ({filename}) in {base}")
    out = parts[0]
    for p in parts[1:]:
        out = np.vstack([out[out[:, 0] < p[0, 0] - 1e-12], p])
    return out


def read_forces(case: Path, function: str = "forces") -> dict[str, np.ndarray]:
    """Force and moment history of a ``forces`` function object.

    Returns
    -------
    dict
        ``t`` (n,), ``force`` and ``moment`` (n, 3) total, ``force_pressure``,
        ``force_viscous`` (n, 3) [N, N m, for the case's thickness].
    """
    f = read_table(case, function, "force.dat")
    m = read_table(case, function, "moment.dat")
    n = min(len(f), len(m))
    return {
        "t": f[:n, 0],
        "force": f[:n, 1:4],
        "force_pressure": f[:n, 4:7],
        "force_viscous": f[:n, 7:10],
        "moment": m[:n, 1:4],
    }


def field_times(case: Path) -> list[str]:
    """Names of the time folders of ``case``, in time order."""
    out = []
    for d in Path(case).iterdir():
        if d.is_dir():
            try:
                out.append((float(d.name), d.name))
            except ValueError:
                continue
    return [name for _, name in sorted(out)]


def read_field_series(case: Path, field: str) -> tuple[np.ndarray, np.ndarray]:
    """A scalar field at every written time.

    Returns
    -------
    times, values
        ``(n_times,)`` and ``(n_times, n_cells)``.
    """
    from foamlib import FoamFieldFile

    times, values = [], []
    for name in field_times(case):
        path = Path(case) / name / field
        if not path.is_file():
            continue
        data = np.asarray(FoamFieldFile(path).internal_field, dtype=float)
        times.append(float(name))
        values.append(data)
    n = max((v.size for v in values), default=0)
    values = [np.full(n, float(v)) if v.size == 1 else v for v in values]
    return np.array(times), np.array(values)
