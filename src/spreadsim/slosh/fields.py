"""The concrete's velocity and pressure fields in the hopper section at chosen instants.

interFoam writes its fields (``U``, ``p``, ``alpha.concrete``) every
``slosh.write_interval`` (0.05 s by default, so every instant of the paper's Fig. 7 is
a write time). :func:`read_section_fields` reads them at the write times nearest to the
instants asked for (the paper's six by default; instants after the end of the run are
listed, not read) as structured ``(rows, columns)`` arrays of the 2D section (the
mid-depth row of a 3D box); :func:`fields_dataset` makes a CF NetCDF dataset of them.
No plotting here (:func:`spreadsim.plot.slosh.fields_figure`).

At the start time the solver has written no ``p`` (only its initial ``p_rgh``); that
instant's pressure is the hydrostatic pressure of the initial fill, ``p = 0`` at the top
of the hopper (the solver's level: its air pressure is within a few tens of Pa of 0).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .case import ALPHA, SloshCase
from .read import field_times

__all__ = ["PAPER_FIG7_TIMES", "SectionFields", "read_section_fields", "hydrostatic_pressure", "fields_dataset"]

#: Instants of the paper's Fig. 7 (fluid motion in the hopper) [s].
PAPER_FIG7_TIMES = (0.0, 0.5, 1.5, 2.5, 3.5, 4.0)


@dataclass(frozen=True)
class SectionFields:
    """Fields of the hopper section at some write times (SI units, structured order).

    Attributes
    ----------
    times : (n_t,)
        Write times read [s].
    wanted : (n_t,)
        The instant asked for that each write time stands for [s].
    beyond : tuple of float
        Instants asked for that lie after the end of the run (not read) [s].
    t_end : float
        End of the run [s].
    x_vertices, z_vertices : (n_z + 1, n_x + 1)
        Cell corner coordinates of the section [m] (x across, z up from the floor).
    x_centres, z_centres : (n_z, n_x)
        Cell centres [m].
    alpha, p : (n_t, n_z, n_x)
        Concrete phase fraction [1] and pressure [Pa].
    u : (n_t, n_z, n_x, 2)
        Velocity ``(u_x, u_z)`` [m/s].
    surface_x, surface_z : (n_x,), (n_t, n_x)
        The free surface: column centres [m] and the concrete height in each column
        (column sum of the phase fraction) [m].
    fill_height : float
        Rest level [m].
    hydrostatic_start : bool
        ``p`` at ``times[0] = 0`` is the hydrostatic pressure of the initial fill (the
        solver writes none at its start time).
    section_note : str
        Which section (``""``: the 2D section; the mid-depth row of a 3D box).
    """

    times: np.ndarray
    wanted: np.ndarray
    beyond: tuple[float, ...]
    t_end: float
    x_vertices: np.ndarray
    z_vertices: np.ndarray
    x_centres: np.ndarray
    z_centres: np.ndarray
    alpha: np.ndarray
    p: np.ndarray
    u: np.ndarray
    surface_x: np.ndarray
    surface_z: np.ndarray
    fill_height: float
    hydrostatic_start: bool
    section_note: str = ""

    @property
    def speed(self) -> np.ndarray:
        """Velocity magnitude ``|u|`` (n_t, n_z, n_x) [m/s]."""
        return np.hypot(self.u[..., 0], self.u[..., 1])


def hydrostatic_pressure(
    alpha: np.ndarray, dz: np.ndarray, rho_liquid: float, rho_air: float, g: float, p_top: float = 0.0
) -> np.ndarray:
    """Hydrostatic pressure at the cell centres of columns of phase fraction ``alpha``.

    Parameters
    ----------
    alpha : (n_z, n_x)
        Phase fraction, rows from the floor up.
    dz : (n_z,)
        Row heights [m].
    rho_liquid, rho_air
        Densities of the two phases [kg/m^3].
    g
        Gravity [m/s^2].
    p_top
        Pressure at the top face [Pa].

    Returns
    -------
    (n_z, n_x)
        ``p = p_top + g ∫ ρ dz`` from the top face down to each centre [Pa].
    """
    rho = np.asarray(alpha) * rho_liquid + (1.0 - np.asarray(alpha)) * rho_air
    weight = rho * np.asarray(dz)[:, None] * g  # [Pa] of each cell
    above = np.cumsum(weight[::-1], axis=0)[::-1] - weight  # cells above each row
    return p_top + above + 0.5 * weight


def _read(path: Path) -> np.ndarray:
    from foamlib import FoamFieldFile

    return np.asarray(FoamFieldFile(path).internal_field, dtype=float)


def read_section_fields(
    case_dir: str | Path, case: SloshCase, times: Sequence[float] = PAPER_FIG7_TIMES
) -> SectionFields:
    """Velocity, pressure and phase fraction at the write times nearest to ``times``.

    Parameters
    ----------
    case_dir
        The OpenFOAM case of a finished run.
    case
        Its :class:`~spreadsim.slosh.case.SloshCase` (mesh, densities, gravity).
    times
        Instants wanted [s]; those after the run's last write time are listed in
        ``beyond``, not read.

    Raises
    ------
    FileNotFoundError
        No time folder holds the fields, or a later write time lacks ``U`` or ``p``.
    """
    case_dir = Path(case_dir)
    names = [n for n in field_times(case_dir) if (case_dir / n / ALPHA).is_file() and (case_dir / n / "U").is_file()]
    if not names:
        raise FileNotFoundError(f"no written fields (U, {ALPHA}) in {case_dir}")
    written = np.array([float(n) for n in names])
    tol = 1e-9 + 1e-6 * max(1.0, float(written[-1]))
    inside = [float(t) for t in times if t <= written[-1] + tol]
    beyond = tuple(float(t) for t in times if t > written[-1] + tol)
    m = case.mesh
    nz, nx = m.cells_z, m.cells_x

    def section(values: np.ndarray) -> np.ndarray:
        """Cell values in OpenFOAM order (a uniform field: a scalar) -> (n_z, n_x) of the section."""
        v = np.full(m.n_cells, float(values)) if values.ndim == 0 else values
        return m.mid_depth(m.to_structured(v)).reshape(nz, nx)

    picked, wanted, alpha, p, u = [], [], [], [], []
    hydro = False
    for t in inside:
        j = int(np.argmin(np.abs(written - t)))
        folder = case_dir / names[j]
        a = section(_read(folder / ALPHA))
        vel = _read(folder / "U")
        vel = np.broadcast_to(vel, (m.n_cells, 3)) if vel.ndim == 1 else vel
        ux, uz = section(np.ascontiguousarray(vel[:, 0])), section(np.ascontiguousarray(vel[:, 2]))
        if (folder / "p").is_file():
            pp = section(_read(folder / "p"))
        elif j == 0:
            pp = hydrostatic_pressure(a, m.dz, case.rheology.density, case.air_density, case.gravity)
            hydro = True
        else:
            raise FileNotFoundError(f"no pressure p in {folder}")
        picked.append(written[j])
        wanted.append(t)
        alpha.append(a)
        p.append(pp)
        u.append(np.stack([ux, uz], axis=-1))
    zf = m.z_faces
    xl, xr = case.section.x_bounds(zf)
    frac = np.arange(nx + 1) / nx
    x_vert = xl[:, None] + frac[None, :] * (xr - xl)[:, None]
    z_vert = np.repeat(zf[:, None], nx + 1, axis=1)
    zc = m.z_centres
    x_cent = m.column_x(zc)
    z_cent = np.repeat(zc[:, None], nx, axis=1)
    alpha_a = np.array(alpha).reshape(len(picked), nz, nx)
    heights = m.column_heights(alpha_a.reshape(len(picked), nz * nx)) if picked else np.empty((0, nx))
    note = f"mid-depth y = {m.y_centres[m.mid_row]:.3f} m of the 3D box" if m.is_3d else ""
    return SectionFields(
        times=np.array(picked),
        wanted=np.array(wanted),
        beyond=beyond,
        t_end=float(written[-1]),
        x_vertices=x_vert,
        z_vertices=z_vert,
        x_centres=x_cent,
        z_centres=z_cent,
        alpha=alpha_a,
        p=np.array(p).reshape(len(picked), nz, nx),
        u=np.array(u).reshape(len(picked), nz, nx, 2),
        surface_x=m.column_x(case.section.fill_height),
        surface_z=np.asarray(heights),
        fill_height=case.section.fill_height,
        hydrostatic_start=hydro,
        section_note=note,
    )


def fields_dataset(fields: SectionFields) -> Any:
    """The fields as an :class:`xarray.Dataset` (dimensions ``t``, ``z``, ``x_index``) with
    long names and units, for :func:`spreadsim.results.write_netcdf`."""
    import xarray as xr

    dims = ("t", "z", "x_index")
    ds = xr.Dataset(
        {
            "alpha": (dims, fields.alpha, {"long_name": "concrete phase fraction", "units": "1"}),
            "u_x": (dims, fields.u[..., 0], {"long_name": "velocity along X", "units": "m s-1"}),
            "u_z": (dims, fields.u[..., 1], {"long_name": "velocity along Z", "units": "m s-1"}),
            "p": (dims, fields.p, {"long_name": "pressure", "units": "Pa"}),
            "surface_height": (
                ("t", "x_index"),
                fields.surface_z,
                {"long_name": "free surface height above the floor (column sum of the phase fraction)", "units": "m"},
            ),
        },
        coords={
            "t": ("t", fields.times, {"long_name": "time of the field snapshot", "units": "s"}),
            "t_wanted": (
                "t",
                fields.wanted,
                {"long_name": "instant the snapshot stands for (paper Fig. 7)", "units": "s"},
            ),
            "z": (
                "z",
                fields.z_centres[:, 0],
                {"long_name": "height of the cell centres above the floor", "units": "m"},
            ),
            "x_index": (
                "x_index",
                np.arange(fields.x_centres.shape[1]),
                {"long_name": "column of the section", "units": "1"},
            ),
            "x": (
                ("z", "x_index"),
                fields.x_centres,
                {"long_name": "x of the cell centres across the hopper", "units": "m"},
            ),
            "surface_x": (
                "x_index",
                fields.surface_x,
                {"long_name": "x of the column centres at the rest level", "units": "m"},
            ),
        },
    )
    ds.attrs["pressure_at_start"] = (
        "hydrostatic pressure of the initial fill (the solver writes no p at its start time)"
        if fields.hydrostatic_start
        else "solver output"
    )
    ds.attrs["instants_beyond_the_run_s"] = ", ".join(f"{t:g}" for t in fields.beyond) or "none"
    if fields.section_note:
        ds.attrs["section"] = fields.section_note
    return ds
