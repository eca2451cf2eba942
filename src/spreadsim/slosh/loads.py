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
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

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
    """Read a ``loads.csv`` file (raises ``ValueError`` on another format)."""
    p = Path(path)
    meta: dict[str, str] = {}
    with open(p) as fh:
        first = fh.readline()
        if first.strip("# \n") != LOADS_FORMAT:
            raise ValueError(f"{p}: not a '{LOADS_FORMAT}' file")
        for line in fh:
            if not line.startswith("#"):
                if line.strip().split(",") != list(COLUMNS):
                    raise ValueError(f"{p}: unexpected columns {line.strip()!r}")
                break
            key, _, value = line[1:].partition(":")
            meta[key.strip()] = value.strip()
    data = _load(p)
    ref = tuple(float(v) for v in meta["reference_point_m"].split())
    static = tuple(float(v) for v in meta["static_N"].split())
    return LoadTable(
        t=data[:, 0],
        force=data[:, 1:3],
        moment=data[:, 3],
        static=static,  # type: ignore[arg-type]
        reference_point=ref,
        depth=float(meta["depth_m"]),  # type: ignore[arg-type]
        model=meta.get("model", "2d").split()[0],
    )


def _load(p: Path) -> np.ndarray:
    rows = [line for line in p.read_text().splitlines() if line and not line.startswith("#")]
    return np.array([[float(v) for v in r.split(",")] for r in rows[1:]], dtype=float).reshape(-1, len(COLUMNS))
