"""Files of a slosh result folder: CSV tables, loads, NetCDF, figures and VTK.

Layout written by :func:`write_outputs` (all SI units; the figures are drawn by the
``figures`` writer it is given, :func:`spreadsim.plot.slosh.result_figures`)::

    surface.csv        t_s + elevation above the rest level at the sampled columns [m]
    loads.csv          hopper loads for the multibody model (format: spreadsim.slosh.loads)
    wall_pressure.csv  t_s + p at the left / right wall sample heights [Pa]
    volume.csv         t_s, area_m2 (concrete volume per unit depth; 3D box: volume_m3), change_1 (relative)
    slosh.nc           everything above plus the surface profile eta(t, x) (CF-1.10)
    slosh_model.json   equivalent slosh model calibrated on this run (spreadsim.slosh.calibrate)
    fields.nc          velocity (u_x, u_z), pressure p, phase fraction and free surface of the
                       section at the paper's Fig. 7 instants (spreadsim.slosh.fields)
    snapshots.png      Fig. 7-like phase fraction at 0, 0.5, 1.5, 2.5, 3.5, 4 s
    velocity.png       Fig. 7 instants: the concrete's velocity (magnitude, vectors), free surface
    pressure.png       Fig. 7 instants: the concrete's pressure (isobars), free surface
    peak_map.png       Fig. 8-like surface at the peak with the observation section
    series.png         elevations, loads and volume vs time
    slosh.gif          animation of the phase fraction
    vtk/               foamToVTK output at the snapshot times (ParaView)
    case/              the OpenFOAM case with its logs
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from spreadsim.results import write_csv, write_netcdf

from .loads import LoadTable, write_loads
from .result import SloshResult
from .run import run_utility

if TYPE_CHECKING:
    from spreadsim.scenario import Scenario

__all__ = ["write_outputs", "load_table", "FigureWriter"]

#: ``figures(result, fields, folder) -> {name: file}``: draws a result's figures into
#: ``folder`` (``fields``: the section fields of :mod:`spreadsim.slosh.fields`, or None
#: without the case folder), e.g. :func:`spreadsim.plot.slosh.result_figures`
FigureWriter = Callable[[SloshResult, Any, Path], dict[str, str]]


def load_table(result: SloshResult) -> LoadTable:
    """Whole-hopper load table of a result.

    2D section: the per-metre loads times the hopper depth; 3D box: the box's totals.
    """
    tot = result.total_factor
    c = result.case
    rho, g = c.rheology.density, c.gravity
    volume0 = float(result.volume[0]) * tot
    xr, zr = c.reference_point
    # concrete at rest: its weight on the walls (the lateral pressures cancel); the
    # section is symmetric about x = W/2, so the weight's moment is (x_c - x_ref) * F_z
    x_c = 0.5 * c.section.width
    weight = -rho * g * volume0
    static = (0.0, weight, -(x_c - xr) * weight)
    return LoadTable(
        t=result.t_forces,
        force=result.force * tot,
        moment=result.moment[:, 1] * tot,
        static=static,
        reference_point=(xr, zr),
        depth=result.depth,
        model="2d" if result.per_unit_depth else "3d",
    )


def write_outputs(
    result: SloshResult,
    folder: str | Path,
    case_dir: Path | None = None,
    figures: FigureWriter | None = None,
    vtk: bool = True,
    scenario: Scenario | None = None,
) -> dict[str, str]:
    """Write the result files into ``folder``; returns name -> relative path.

    ``figures``: draws the figures (None: no figures); ``vtk``: the ``foamToVTK`` export of
    the case in ``case_dir``; ``scenario``: the scenario of the run (its hash and name go
    into ``slosh.nc``).
    """
    out = Path(folder)
    files: dict[str, str] = {}
    names = list(result.eta)
    write_csv(out / "surface.csv", {"t_s": result.t, **{f"eta_{n}_m": result.eta[n] for n in names}}, fmt="%.9g")
    files["surface"] = "surface.csv"
    write_loads(out / "loads.csv", load_table(result))
    files["loads"] = "loads.csv"
    zs = result.z_pressure
    write_csv(
        out / "wall_pressure.csv",
        {
            "t_s": result.t_pressure,
            **{f"p_left_z{z:.3f}_Pa": result.p_left[:, j] for j, z in enumerate(zs)},
            **{f"p_right_z{z:.3f}_Pa": result.p_right[:, j] for j, z in enumerate(zs)},
        },
        fmt="%.7g",
    )
    files["wall_pressure"] = "wall_pressure.csv"
    v0 = result.volume[0]
    vol_col = "area_m2" if result.per_unit_depth else "volume_m3"
    write_csv(
        out / "volume.csv", {"t_s": result.t_volume, vol_col: result.volume, "change_1": (result.volume - v0) / v0}
    )
    files["volume"] = "volume.csv"
    write_netcdf(
        result.to_xarray(),
        out / "slosh.nc",
        command="slosh",
        scenario=scenario,
        title="spreadsim slosh CFD (OpenFOAM interFoam)",
    )
    files["netcdf"] = "slosh.nc"
    result.calibration().to_json(out / "slosh_model.json")
    files["slosh_model"] = "slosh_model.json"
    fields = None
    if case_dir is not None:
        from .fields import fields_dataset, read_section_fields

        fields = read_section_fields(case_dir, result.case)
        write_netcdf(
            fields_dataset(fields),
            out / "fields.nc",
            command="slosh",
            scenario=scenario,
            title="spreadsim slosh CFD: velocity, pressure and phase fraction at the paper's Fig. 7 instants",
        )
        files["fields"] = "fields.nc"
    if figures is not None:
        files.update(figures(result, fields, out))
    if vtk and case_dir is not None and shutil.which("foamToVTK"):
        times = ",".join(
            f"{result.t_fields[j]:g}"
            for j in sorted({int(np.argmin(np.abs(result.t_fields - t))) for t in (0, 0.5, 1.5, 2.5, 3.5, 4.0)})
        )
        run_utility(case_dir, "foamToVTK", ["-time", times, "-fields", "(alpha.concrete p U)"])
        if (case_dir / "VTK").is_dir():
            shutil.move(str(case_dir / "VTK"), str(out / "vtk"))
            files["vtk"] = "vtk/"
    return files
