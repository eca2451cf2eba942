"""The concrete's velocity and pressure fields at the paper's Fig. 7 instants: reading, NetCDF, figures."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from spreadsim.machine.slosh_case import slosh_case
from spreadsim.scenario import load_scenario
from spreadsim.slosh.fields import PAPER_FIG7_TIMES, fields_dataset, hydrostatic_pressure, read_section_fields

RHO, RHO_AIR, G = 2400.0, 1.2, 9.80665


def nonwhite_share(path: Path) -> float:
    """Share of the pixels of an image that are not (near) white."""
    from PIL import Image

    a = np.asarray(Image.open(path).convert("RGB"), dtype=float)
    return float(np.mean(a.min(axis=2) < 240))


def test_hydrostatic_pressure_of_a_full_and_a_half_full_column() -> None:
    dz = np.full(10, 0.1)
    full = hydrostatic_pressure(np.ones((10, 1)), dz, RHO, RHO_AIR, G)
    depth = 1.0 - (np.arange(10) + 0.5) * 0.1  # centres below the top face
    assert full[:, 0] == pytest.approx(RHO * G * depth, rel=1e-12)
    half = hydrostatic_pressure(np.vstack([np.ones((5, 2)), np.zeros((5, 2))]), dz, RHO, RHO_AIR, G, p_top=100.0)
    # the air column (0.5 m) above the concrete, then the concrete's weight below its surface
    assert half[4, 1] == pytest.approx(100.0 + RHO_AIR * G * 0.5 + RHO * G * 0.05, rel=1e-12)
    assert half[9, 0] == pytest.approx(100.0 + RHO_AIR * G * 0.05, rel=1e-12)


@pytest.fixture(scope="module")
def short_run(tmp_path_factory: pytest.TempPathFactory):
    """The paper's hopper (coarse), 0.6 s of the paper's initial-velocity case: the Fig. 7
    instants 0 and 0.5 s are inside, 1.5 to 4 s beyond."""
    from spreadsim.slosh.solve import solve_slosh

    s = load_scenario(None, ["slosh.cells_x=24", "slosh.cells_z=16", "slosh.n_procs=1", "slosh.t_end=0.6"])
    case = slosh_case(s)
    folder = tmp_path_factory.mktemp("fields")
    solve_slosh(case, folder / "case", depth=s.machine.hopper.geometry.depth)
    return case, folder / "case"


def test_fields_at_the_paper_instants_inside_the_run(short_run) -> None:
    case, case_dir = short_run
    f = read_section_fields(case_dir, case)
    assert list(f.times) == [0.0, 0.5] and list(f.wanted) == [0.0, 0.5]
    assert f.beyond == tuple(t for t in PAPER_FIG7_TIMES if t > 0.6)
    assert f.u.shape == (2, 16, 24, 2) and f.p.shape == (2, 16, 24)
    concrete = f.alpha[0] > 0.5
    # t = 0: the paper's initial velocity in the concrete, at rest in the air; hydrostatic pressure
    assert f.u[0][concrete][:, 0] == pytest.approx(case.initial_velocity)
    assert np.all(f.u[0][~concrete] == 0.0)
    assert f.hydrostatic_start
    bottom = f.p[0][0]
    assert bottom == pytest.approx(RHO * G * (case.section.fill_height - f.z_centres[0, 0]), rel=0.02)
    # t = 0.5 s: the solver's pressure, still about hydrostatic under the surface of each column
    h = f.surface_z[1]
    assert np.mean(f.p[1][0]) == pytest.approx(RHO * G * np.mean(h - f.z_centres[0, 0]), rel=0.05)
    # the concrete piles up on the left (it moves in -x) and keeps its volume
    assert h[0] > case.section.fill_height > h[-1]
    assert np.mean(h) == pytest.approx(case.section.fill_height, rel=0.01)


def test_fields_netcdf_and_figures(short_run, tmp_path: Path) -> None:
    import xarray as xr

    from spreadsim.plot.slosh import fields_figure
    from spreadsim.results import write_netcdf

    case, case_dir = short_run
    f = read_section_fields(case_dir, case, times=(0.5, 3.5))
    assert list(f.times) == [0.5] and f.beyond == (3.5,) and not f.hydrostatic_start
    path = write_netcdf(fields_dataset(f), tmp_path / "fields.nc", command="test")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert ds["p"].attrs["units"] == "Pa" and ds["u_x"].attrs["units"] == "m s-1"
        assert ds["p"].shape == (1, 16, 24)
        assert ds.attrs["instants_beyond_the_run_s"] == "3.5"
        assert np.asarray(ds["u_z"].values) == pytest.approx(f.u[..., 1])
    full = read_section_fields(case_dir, case)
    for quantity in ("velocity", "pressure"):
        png = fields_figure(full, tmp_path / f"{quantity}.png", quantity)
        assert nonwhite_share(png) > 0.15, quantity
    with pytest.raises(ValueError, match="quantity"):
        fields_figure(full, tmp_path / "x.png", "vorticity")
