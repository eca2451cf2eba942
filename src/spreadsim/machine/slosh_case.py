"""The slosh case of a scenario: mesh and loading from the scenario's hopper, concrete and
move (:func:`slosh_case`, ``spreadsim.slosh_case``), the move shaped as the
scenario's drives shape it (:mod:`spreadsim.machine.shaping`), with the loading kinematics
from the analytic model when ``slosh.loading = "simulation"``."""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from spreadsim.deprecation import renamed
from spreadsim.scenario import Scenario, ScenarioError
from spreadsim.slosh.case import SloshCase, auto_procs
from spreadsim.slosh.loading import swaying_hopper_frame, trapezoid_acceleration
from spreadsim.slosh.mesh import ColumnMesh, HopperSection
from spreadsim.slosh.rheology import rheology_from_concrete

from .shaping import drive_shaper, drive_shapers

__all__ = ["slosh_case", "acceleration_from_simulation", "cell_counts", "FAST_T_END"]

log = logging.getLogger(__name__)

_Table3 = tuple[tuple[float, float, float], ...]  # rows (t, a_x, a_z) or (t, omega_y, domega_y) of a SloshCase
_Table2 = tuple[tuple[float, float], ...]  # rows (t, a_y)


def acceleration_from_simulation(
    scenario: Scenario, t_end: float, centroid_height: float, width: float, model: str = "rigid5"
) -> tuple[np.ndarray, np.ndarray]:
    """Tables of :func:`swaying_hopper_frame` from a spreadsim simulation of the scenario's move.

    Runs the analytic ``model`` (servo drive, hanger sway) and takes its hopper
    acceleration, sway angle and rates up to ``t_end``: the CFD then sees the trolley's
    real start and stop instead of the ideal trapezoid.
    """
    from spreadsim.lagrange.simulation import simulate

    ds = simulate(model, scenario, drive_shapers(scenario)).dataset
    t = ds["t"].values
    sel = t <= t_end + 1e-9
    if not sel.any() or t[sel][-1] < t_end - 1e-6:
        raise ScenarioError(
            "simulation.t_end", f"must be >= slosh.t_end = {t_end:g} s for slosh.loading = 'simulation'"
        )
    th, thd = ds["theta_x"].values, ds["theta_x_dot"].values
    thdd = np.gradient(thd, t)
    return swaying_hopper_frame(
        t[sel],
        ds["hopper_ax"].values[sel],
        ds["hopper_az"].values[sel],
        th[sel],
        thd[sel],
        thdd[sel],
        width,
        centroid_height,
        scenario.environment.gravity,
    )


#: simulated time of a ``--fast`` run [s]: long enough for the first slosh mode of the paper's
#: hopper (0.46 Hz) to ring more than two periods after the start, so that the equivalent
#: model can be calibrated on it
FAST_T_END = 6.0


def slosh_case(scenario: Scenario, fast: bool = False) -> SloshCase:
    """Build the :class:`SloshCase` of a scenario (``fast``: a third of the cells each way,
    at most :data:`FAST_T_END`).

    ``slosh.dimension = "3d"`` makes the 3D box of the rectangular hopper (``cells_y``
    cells over ``machine.hopper.geometry.depth``; 0: the X cell size) and lets a Y
    acceleration (``slosh.acceleration_table_y`` or the ``drive.y`` trapezoid) act as a
    body force; in 2D the Y direction is not part of the CFD.

    Examples
    --------
    >>> import spreadsim
    >>> case = spreadsim.slosh_case(spreadsim.load_scenario(None))  # spreadsim.slosh_case is this function
    >>> case.t_end, type(case).__name__
    (4.0, 'SloshCase')
    """
    geo = scenario.machine.hopper.geometry
    sl = scenario.slosh
    three_d = getattr(sl, "dimension", "2d") == "3d"
    section = _checked_section(scenario, three_d)
    nx, nz, ny, t_end = cell_counts(sl, geo, fast, three_d)
    try:
        mesh = ColumnMesh(section, nx, nz, depth=geo.depth, cells_y=ny) if three_d else ColumnMesh(section, nx, nz)
    except ValueError as exc:
        if "funnel" not in str(exc):
            raise
        raise ScenarioError("machine.hopper.geometry.funnel_height", str(exc)) from exc
    u0, accel, accel_y, rotation = _loading(scenario, t_end, three_d)
    n_procs = sl.n_procs or auto_procs(mesh.n_cells)
    case = SloshCase(
        mesh=mesh,
        rheology=rheology_from_concrete(scenario.concrete),
        gravity=scenario.environment.gravity,
        initial_velocity=u0,
        acceleration=accel,
        acceleration_y=accel_y,
        rotation=rotation,
        t_end=t_end,
        write_interval=min(sl.write_interval, t_end),
        sample_interval=sl.sample_interval,
        max_courant=sl.max_courant,
        max_time_step=sl.max_time_step,
        wall=sl.wall,
        observation_offset=sl.observation_offset,
        air_density=sl.air_density,
        air_viscosity=sl.air_viscosity,
        surface_tension=sl.surface_tension,
        n_procs=n_procs,
    )
    return case


def _checked_section(scenario: Scenario, three_d: bool) -> HopperSection:
    """The hopper's section, refused for a 3D funnel and for a concrete not ten times
    heavier than the CFD's air."""
    geo = scenario.machine.hopper.geometry
    sl = scenario.slosh
    if three_d and geo.shape != "rectangular":
        raise ScenarioError(
            "slosh.dimension", "the 3D box is rectangular only; run the funnel as a 2D section (slosh.dimension = '2d')"
        )
    section = HopperSection.from_geometry(geo)
    if scenario.concrete.density < 10.0 * sl.air_density:
        raise ScenarioError(
            "concrete.density",
            f"{scenario.concrete.density:g} kg/m^3 is not ten times the air's "
            f"{sl.air_density:g} kg/m^3 (slosh.air_density): the CFD needs a liquid that is heavier than its air",
        )
    return section


def cell_counts(sl: Any, geo: Any, fast: bool, three_d: bool) -> tuple[int, int, int, float]:
    """Cells along X, Z and Y (0: no Y, the 2D section) and the simulated time: the
    scenario's, or a third of the cells and at most :data:`FAST_T_END` when ``fast``; the
    3D box without ``cells_y`` gets cells of about the X size over the depth."""
    nx, nz, t_end = sl.cells_x, sl.cells_z, sl.t_end
    ny = getattr(sl, "cells_y", 0)
    if fast:
        nx, nz, t_end = max(8, nx // 3), max(6, nz // 3), min(t_end, FAST_T_END)
        ny = max(4, ny // 3) if ny else 0
    if three_d and not ny:
        ny = max(2, round(geo.depth / (geo.width / nx)))
    return nx, nz, ny, t_end


def _loading(scenario: Scenario, t_end: float, three_d: bool) -> tuple[float, _Table3, _Table2, _Table3]:
    """The case's loading after ``slosh.loading``: initial velocity, acceleration table
    ``(t, a_x, a_z)``, Y acceleration table ``(t, a_y)`` (3D box) and the swaying hopper's
    rotation table (``"simulation"``); the unused ones 0 or empty."""
    geo = scenario.machine.hopper.geometry
    sl = scenario.slosh
    accel: _Table3 = ()
    accel_y: _Table2 = ()
    rotation: _Table3 = ()
    u0 = 0.0
    if sl.loading == "initial_velocity":
        u0 = sl.initial_velocity
    elif sl.loading == "simulation":
        acc_rows, rot_rows = acceleration_from_simulation(
            scenario, t_end, centroid_height=0.5 * geo.fill_height, width=geo.width
        )
        accel = tuple(tuple(float(v) for v in r) for r in acc_rows)  # type: ignore[misc]
        rotation = tuple(tuple(float(v) for v in r) for r in rot_rows)  # type: ignore[misc]
        if three_d:
            log.warning(
                "slosh: 3D box with loading = 'simulation': the swaying-hopper frame is planar (XZ); "
                "no Y body force is applied"
            )
    else:
        accel, accel_y = _acceleration_tables(scenario, t_end, three_d)
    return u0, accel, accel_y, rotation


def _acceleration_tables(scenario: Scenario, t_end: float, three_d: bool) -> tuple[_Table3, _Table2]:
    """``slosh.loading = "acceleration"``: the X table ``(t, a_x, a_z)`` from
    ``slosh.acceleration_table`` or the ``drive.x`` trapezoid (with its shaper), and in the
    3D box the Y table ``(t, a_y)`` from ``slosh.acceleration_table_y`` or the ``drive.y``
    trapezoid of a velocity move (empty otherwise)."""
    sl = scenario.slosh
    accel_y: _Table2 = ()
    if sl.acceleration_table:
        table = np.array(sl.acceleration_table, dtype=float)
    else:
        d = scenario.drive.x
        table = trapezoid_acceleration(
            d.distance, d.v_max, d.a_max, d.start_time, t_end, drive_shaper(scenario, "x"), d.j_max
        )
    accel = tuple((float(r[0]), float(r[1]), float(r[2])) for r in table)
    if three_d:
        table_y = getattr(sl, "acceleration_table_y", [])
        dy = scenario.drive.y
        if table_y:
            accel_y = tuple((float(r[0]), float(r[1])) for r in table_y)
        elif dy.mode == "velocity" and dy.distance != 0.0:
            shaper_y = drive_shaper(scenario, "y")
            ty = trapezoid_acceleration(dy.distance, dy.v_max, dy.a_max, dy.start_time, t_end, shaper_y, dy.j_max)
            accel_y = tuple((float(r[0]), float(r[1])) for r in ty)
    return accel, accel_y


#: the old name, for one release
case_from_scenario = renamed("spreadsim.stages.slosh_case.case_from_scenario", slosh_case)
