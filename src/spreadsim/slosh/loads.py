"""Hopper loads for the multibody model: the load-table file and its reader.

File format (``loads.csv``, version 1) -- text, comma-separated, ``#`` header lines::

    # spreadsim slosh loads v1
    # frame: hopper; x = travel direction X, z = up; loads of the concrete ON the hopper walls
    # reference_point_m: <x> <z>      (moments about this point of the hopper section)
    # depth_m: <D>                     (total = per unit depth * D)
    # static_N: <Fx> <Fz> <My>         (loads of the concrete at rest, included in the totals)
    # model: 2d section, totals = per unit depth * depth_m   |   3d box, totals of the box
    t_s,Fx_N,Fz_N,My_Nm,Fx_dyn_N,Fz_dyn_N,My_dyn_Nm
    0.000119,...

Every column is a whole-hopper total [N, N m]; the ``model`` line says how it was made
(a 2D section's per-metre loads times the depth, or the 3D box's own totals). Files
without it (written before the 3D box) are 2D. The 3D box's F_y, M_x, M_z are not in
this file (the multibody model takes X/Z loads): they are in ``slosh.nc``.

Times increase strictly (solver time steps, not uniform). ``*_dyn`` columns are the
totals minus the loads at rest; a multibody model whose hopper mass already contains
the concrete applies the dynamic part only. Moments follow ``M = r x F`` (about +Y).

:func:`read_loads` checks all of this and raises
:class:`~spreadsim.errors.InputFileError` (one line: the file, the line and column at
fault) on a file that breaks it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from spreadsim.errors import InputFileError

__all__ = ["LoadTable", "write_loads", "read_loads", "LOADS_FORMAT"]

LOADS_FORMAT = "spreadsim slosh loads v1"
COLUMNS = ("t_s", "Fx_N", "Fz_N", "My_Nm", "Fx_dyn_N", "Fz_dyn_N", "My_dyn_Nm")


@dataclass(frozen=True)
class LoadTable:
    """Loads of the concrete on the hopper vs time (whole hopper, SI units)."""

    t: np.ndarray
    force: np.ndarray  #: (n, 2) F_x, F_z [N]
    moment: np.ndarray  #: (n,) M_y [N m]
    static: tuple[float, float, float]  #: F_x, F_z, M_y at rest
    reference_point: tuple[float, float]
    depth: float
    model: str = "2d"  #: "2d" (section loads times the depth) or "3d" (totals of the box)

    def dynamic(self) -> tuple[np.ndarray, np.ndarray]:
        """Force (n, 2) and moment (n,) minus the loads at rest."""
        return self.force - np.array(self.static[:2]), self.moment - self.static[2]

    def at(self, t: float, dynamic: bool = True) -> tuple[float, float, float]:
        """``(F_x, F_z, M_y)`` at time ``t`` (linear interpolation, held past the ends)."""
        f, m = self.dynamic() if dynamic else (self.force, self.moment)
        return (
            float(np.interp(t, self.t, f[:, 0])),
            float(np.interp(t, self.t, f[:, 1])),
            float(np.interp(t, self.t, m)),
        )


def write_loads(path: str | Path, table: LoadTable) -> Path:
    """Write ``table`` in the documented ``loads.csv`` format."""
    from spreadsim.results import write_csv

    fd, md = table.dynamic()
    data = np.column_stack([table.t, table.force, table.moment, fd, md])
    header = "\n".join(
        [
            LOADS_FORMAT,
            "frame: hopper; x = travel direction X, z = up; loads of the concrete ON the hopper walls",
            f"reference_point_m: {table.reference_point[0]:.9g} {table.reference_point[1]:.9g}",
            f"depth_m: {table.depth:.9g}",
            "static_N: " + " ".join(f"{v:.9g}" for v in table.static),
            "model: "
            + ("3d box, totals of the box" if table.model == "3d" else "2d section, totals = per unit depth * depth_m"),
        ]
    )
    return write_csv(
        path, {name: data[:, j] for j, name in enumerate(COLUMNS)}, comments=header.splitlines(), fmt="%.9g"
    )


def read_loads(path: str | Path) -> LoadTable:
    """Read and check a ``loads.csv`` file.

    The first line names the format, the ``#`` lines give ``reference_point_m`` (two
    numbers), ``depth_m`` (one, > 0), ``static_N`` (three) and optionally ``model``
    (``2d`` or ``3d``); the header holds exactly :data:`COLUMNS`; every row has seven
    finite numbers; times are >= 0 and increase strictly; the ``*_dyn`` columns are the
    totals minus ``static_N``.

    Raises
    ------
    InputFileError
        One line naming the file and what is wrong with it (the line and column of a bad cell).
    """
    p = Path(path)
    try:
        lines = p.read_text(encoding="utf-8-sig").splitlines()
    except UnicodeDecodeError:
        raise InputFileError(p, f"not text (UTF-8), so not a '{LOADS_FORMAT}' table") from None
    except OSError as exc:
        raise InputFileError(p, f"cannot read the loads table: {exc.strerror or exc}") from None
    if not lines or not lines[0].strip():
        raise InputFileError(p, f"the file is empty, not a '{LOADS_FORMAT}' table")
    if lines[0].strip("# \t") != LOADS_FORMAT:
        raise InputFileError(
            p, f"not a '{LOADS_FORMAT}' table (its first line is {lines[0][:60]!r}, not '# {LOADS_FORMAT}')"
        )
    meta: dict[str, str] = {}
    row = 1
    while row < len(lines) and lines[row].startswith("#"):
        key, _, value = lines[row][1:].partition(":")
        meta[key.strip()] = value.strip()
        row += 1
    if row == len(lines):
        raise InputFileError(p, f"no column header after the '#' lines (expected {','.join(COLUMNS)})")
    header = [c.strip() for c in lines[row].split(",")]
    if header != list(COLUMNS):
        missing = [c for c in COLUMNS if c not in header]
        what = f"missing column(s) {', '.join(missing)}" if missing else f"columns {','.join(header)!r}"
        raise InputFileError(p, f"line {row + 1}: {what}; the header must be {','.join(COLUMNS)}")
    data = _rows(p, lines, row + 1)
    ref = _numbers(p, meta, "reference_point_m", 2)
    static = _numbers(p, meta, "static_N", 3)
    (depth,) = _numbers(p, meta, "depth_m", 1)
    if not depth > 0.0:
        raise InputFileError(p, f"depth_m = {depth:g}: the hopper depth must be positive")
    words = meta.get("model", "").split()
    model = words[0].rstrip(",") if words else "2d"  # files written before the 3D box have no model line
    if model not in ("2d", "3d"):
        raise InputFileError(p, f"model {meta['model']!r}: must start with '2d' or '3d'")
    dyn = data[:, 1:4] - np.array(static)
    scale = 1.0 + np.abs(data[:, 1:4]).max(axis=0) + np.abs(np.array(static))
    off = np.abs(data[:, 4:7] - dyn) > 1e-6 * scale
    if off.any():
        k, j = np.argwhere(off)[0]
        raise InputFileError(
            p,
            f"line {row + 2 + int(k)}: {COLUMNS[4 + j]} = {data[k, 4 + j]:g} is not {COLUMNS[1 + j]} minus "
            f"static_N ({dyn[k, j]:g})",
        )
    return LoadTable(
        t=data[:, 0],
        force=data[:, 1:3],
        moment=data[:, 3],
        static=static,  # type: ignore[arg-type]
        reference_point=ref,  # type: ignore[arg-type]
        depth=depth,
        model=model,
    )


def _rows(p: Path, lines: list[str], first: int) -> np.ndarray:
    """The data rows of a loads table from line index ``first`` on: seven finite numbers
    each, times >= 0 and strictly increasing."""
    rows: list[list[float]] = []
    numbers: list[int] = []
    for index in range(first, len(lines)):
        line = lines[index]
        if not line.strip() or line.startswith("#"):
            continue
        cells = line.split(",")
        if len(cells) != len(COLUMNS):
            raise InputFileError(
                p, f"line {index + 1}: {len(cells)} cells, expected {len(COLUMNS)} ({','.join(COLUMNS)})"
            )
        values = []
        for name, cell in zip(COLUMNS, cells):
            try:
                value = float(cell)
            except ValueError:
                raise InputFileError(p, f"line {index + 1}, column {name}: {cell.strip()!r} is not a number") from None
            if not math.isfinite(value):
                raise InputFileError(p, f"line {index + 1}, column {name}: {cell.strip()} is not a finite number")
            values.append(value)
        if values[0] < 0.0:
            raise InputFileError(p, f"line {index + 1}: t_s = {values[0]:g} is negative")
        if rows and not values[0] > rows[-1][0]:
            raise InputFileError(
                p, f"line {index + 1}: t_s = {values[0]:g} does not increase (line {numbers[-1] + 1}: {rows[-1][0]:g})"
            )
        rows.append(values)
        numbers.append(index)
    if not rows:
        raise InputFileError(p, "no data rows after the column header")
    return np.array(rows, dtype=float)


def _numbers(p: Path, meta: dict[str, str], key: str, count: int) -> tuple[float, ...]:
    """The ``count`` finite numbers of header line ``# key: ...``."""
    if key not in meta:
        raise InputFileError(p, f"no '# {key}:' header line")
    try:
        values = tuple(float(v) for v in meta[key].split())
    except ValueError:
        values = ()
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise InputFileError(p, f"# {key}: {meta[key]!r} must be {count} finite number(s)")
    return values
