"""OpenFOAM ``interFoam`` case for concrete sloshing in the hopper: specification and writer.

:class:`SloshCase` is the plain-data description of one CFD run (section, mesh,
rheology, loading, times); :func:`case_from_scenario` builds it from a scenario and
:func:`write_case` writes the OpenFOAM case directory: ``blockMeshDict``,
``setFieldsDict``, initial fields, transport properties, the optional
``tabulatedAccelerationSource`` (``constant/fvOptions``) and the function objects in
``system/functions`` (``#include``-d from ``controlDict``, so that readers of
``controlDict`` do not parse hundreds of probe points). Dictionaries are serialized
with foamlib.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from .mesh import ColumnMesh, HopperSection
from .rheology import Rheology, rheology_from_concrete, viscosity_model_dict

__all__ = [
    "SloshCase",
    "case_from_scenario",
    "write_case",
    "trapezoid_acceleration",
    "swaying_hopper_frame",
    "acceleration_from_simulation",
    "three_d_warning",
    "PHASE",
]

log = logging.getLogger(__name__)

#: Name of the concrete phase (field ``alpha.concrete``).
PHASE = "concrete"
ALPHA = f"alpha.{PHASE}"
#: Wall-pressure sample points per vertical wall.
WALL_PRESSURE_POINTS = 24
#: Extra sampled columns of the 3D box (centre column, along Y).
Y_COLUMNS = ("front_wall", "front_obs", "back_obs", "back_wall")
#: Measured interFoam cost of the 3D box [s per cell and time step] (serial, loaded 2-core machine; docs/slosh.md).
COST_3D_PER_CELL_STEP = 4.0e-6


@dataclass(frozen=True)
class SloshCase:
    """Everything one interFoam run needs (SI units, hopper frame: x across, z up).

    Parameters
    ----------
    mesh
        Section and cell counts.
    rheology
        Concrete rheology.
    gravity
        g [m/s^2].
    initial_velocity
        Uniform concrete velocity in x at t = 0 [m/s] (the paper's relative method).
    acceleration
        Hopper acceleration table, rows ``(t, a_x, a_z)`` [s, m/s^2]; empty: none.
        Applied as the body force ``-a`` in the hopper frame (interFoam's gravity becomes
        ``g - a``), linear between rows.
    acceleration_y
        Hopper acceleration along Y (cart travel), rows ``(t, a_y)`` [s, m/s^2], applied
        like ``acceleration``; 3D box only (the 2D section cannot slosh along Y).
    rotation
        Rotation of the hopper frame about +Y on the same rows, ``(t, omega_y, domega_y)``
        [s, rad/s, rad/s^2] (Coriolis, centrifugal and Euler terms about the mesh origin,
        the floor corner at the left wall); empty: no rotation.
    t_end, write_interval, sample_interval
        End time, field-snapshot interval, probe interval [s].
    max_courant
        Adaptive time-step limit [-].
    wall
        ``"no_slip"`` or ``"slip"``.
    observation_offset
        Distance of the observation sections from the walls [m].
    surface_amplitude, surface_mode
        Initial free surface ``fill + a cos(n pi x / W)`` (a = 0: flat, set by setFields).
    fill_width
        Concrete only for ``x <= fill_width`` at t = 0 (dam break); ``None``: full width.
    air_density, air_viscosity, surface_tension
        Air phase and interface.
    n_procs
        MPI ranks (1 = serial).
    time_scheme
        ``"euler"`` (implicit Euler; clean impulsive starts) or ``"crank_nicolson"``
        (CrankNicolson 0.9: second order, allows ~5x larger steps for viscous decay, but
        rings for several steps after the impulsive start of the paper's loading).
    max_time_step
        Upper limit of the adaptive time step [s]; the implicit-Euler damping error of a
        viscous wave grows with it (see docs/slosh.md).
    moment_reference
        Moment reference point ``(x, z)`` [m]; ``None``: centre of the floor.
    """

    mesh: ColumnMesh
    rheology: Rheology
    gravity: float = 9.80665
    initial_velocity: float = 0.0
    acceleration: tuple[tuple[float, float, float], ...] = ()
    acceleration_y: tuple[tuple[float, float], ...] = ()
    rotation: tuple[tuple[float, float, float], ...] = ()
    t_end: float = 4.0
    write_interval: float = 0.05
    sample_interval: float = 0.005
    max_courant: float = 0.5
    wall: str = "no_slip"
    observation_offset: float = 0.05
    surface_amplitude: float = 0.0
    surface_mode: int = 1
    fill_width: float | None = None
    air_density: float = 1.2
    air_viscosity: float = 1.5e-5
    surface_tension: float = 0.0
    n_procs: int = 1
    time_scheme: str = "euler"
    max_time_step: float = 0.002
    moment_reference: tuple[float, float] | None = None
    extra: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.acceleration_y and not self.mesh.is_3d:
            raise ValueError("acceleration_y needs the 3D box: the 2D section cannot slosh along Y")

    @property
    def section(self) -> HopperSection:
        return self.mesh.section

    @property
    def has_acceleration(self) -> bool:
        """True when a body force (X/Z or Y table) is applied."""
        return bool(self.acceleration or self.acceleration_y)

    @property
    def reference_point(self) -> tuple[float, float]:
        """Moment reference ``(x, z)`` [m]."""
        if self.moment_reference is not None:
            return self.moment_reference
        return (0.5 * self.section.width, 0.0)

    @property
    def observation_x(self) -> tuple[float, float]:
        """x of the left and right observation sections [m]."""
        return (self.observation_offset, self.section.width - self.observation_offset)

    def sample_columns(self) -> dict[str, int]:
        """Columns sampled at every ``sample_interval``: walls, observation sections, centre.

        Values are x column indices. In the 3D box the X columns lie at mid-depth
        (:attr:`ColumnMesh.mid_row`) and the Y columns ``front_wall``, ``front_obs``,
        ``back_obs``, ``back_wall`` (walls at y = 0 and y = depth, observation sections
        ``observation_offset`` off them) in the centre column; :meth:`sample_rows`
        gives their y rows.
        """
        m = self.mesh
        zf = self.section.fill_height
        xl, xr = (float(v) for v in self.section.x_bounds(zf))
        cols = {
            "left_wall": 0,
            "left_obs": m.column_of(xl + self.observation_offset, zf),
            "centre": m.cells_x // 2,
            "right_obs": m.column_of(xr - self.observation_offset, zf),
            "right_wall": m.cells_x - 1,
        }
        if m.is_3d:
            cols.update({name: m.cells_x // 2 for name in Y_COLUMNS})
        return cols

    def sample_rows(self) -> dict[str, int]:
        """y row index of every column of :meth:`sample_columns` (0 in the 2D section)."""
        m = self.mesh
        rows = {name: m.mid_row for name in self.sample_columns()}
        if m.is_3d:
            rows.update({"front_wall": 0, "front_obs": m.row_of(self.observation_offset),
                         "back_obs": m.row_of(m.thickness - self.observation_offset), "back_wall": m.cells_y - 1})
        return rows

    @property
    def uses_set_fields(self) -> bool:
        """True when ``setFields`` makes the initial fields (flat rest level)."""
        return self.surface_amplitude == 0.0

    def with_(self, **changes: Any) -> SloshCase:
        """Copy with fields replaced."""
        return replace(self, **changes)


def trapezoid_acceleration(distance: float, v_max: float, a_max: float, start_time: float, t_end: float,
                           shaper: Any = None, j_max: float = 0.0) -> np.ndarray:
    """Acceleration table ``(t, a_x, a_z)`` of the drive's move: the trapezoidal (or
    triangular) speed profile, jerk-limited by ``j_max`` [m/s^3] (0: none) and convolved
    with ``shaper``'s impulses when given (:func:`spreadsim.motion.profile.shaped_move`,
    the profile the drives follow).

    Parameters
    ----------
    distance
        Signed travel distance [m].
    v_max, a_max
        Speed and acceleration limits [m/s, m/s^2].
    start_time
        Start of the move [s].
    t_end
        Last time of the table [s].
    shaper
        A :class:`~spreadsim.motion.shapers.Shaper`; None: the plain move.
    j_max
        Jerk limit [m/s^3]; 0: acceleration steps (the table ramps them over 0.1 ms).
    """
    from ..motion.profile import jerk_time, move_corners, shaped_move
    from ..motion.shapers import UNSHAPED

    shaper = UNSHAPED if shaper is None else shaper
    if distance == 0.0:
        return np.array([[0.0, 0.0, 0.0], [max(t_end, 1e-6), 0.0, 0.0]])
    times, amps = shaper.arrays()
    t_jerk = jerk_time(a_max, j_max)
    corners = [start_time + c for c in move_corners(distance, v_max, a_max, shaper.times, t_jerk)]
    eps = 1e-4  # the acceleration steps over eps at each corner (a table interpolates linearly)
    rows = [(0.0, 0.0)]
    for c in corners:
        before = shaped_move(c - start_time - 1e-9, distance, v_max, a_max, times, amps, t_jerk)[2]
        after = shaped_move(c - start_time + 1e-9, distance, v_max, a_max, times, amps, t_jerk)[2]
        rows.append((c, before))
        if abs(after - before) > 1e-12 * max(a_max, 1.0):
            rows.append((c + eps, after))
    if rows[-1][0] < t_end:
        rows.append((t_end, 0.0))
    out, last = [], -1.0
    for t, v in rows:
        if t >= 0.0 and t > last + 1e-12:
            out.append((t, v, 0.0))
            last = t
    return np.array(out)


def swaying_hopper_frame(t: np.ndarray, a_x: np.ndarray, a_z: np.ndarray, theta: np.ndarray, theta_dot: np.ndarray,
                         theta_ddot: np.ndarray, width: float, centroid_height: float,
                         gravity: float = 9.80665) -> tuple[np.ndarray, np.ndarray]:
    """interFoam acceleration and rotation tables of a hopper swaying on its hanger.

    The hopper is the mass point ``P`` of a pendulum at sway angle ``theta`` (paper
    models: ``hopper = trolley + l (sin theta, -cos theta)`` in XZ), rigidly fixed to its
    hanger, so its frame turns by ``phi = -theta`` about +Y. ``P`` sits at
    ``(width / 2, centroid_height)`` in the section (the concrete's centroid); the mesh
    origin ``O`` (left floor corner) accelerates at
    ``a_O = a_P + phi'' (r_z, -r_x) - phi'^2 r`` with ``r = R (O - P)``. interFoam applies
    ``g - acc`` without rotating g, so the table holds ``acc = g0 - R^T (g0 - a_O)``:
    the effective gravity in hopper axes, tilt included. A pendulum swinging
    quasi-statically at ``tan theta = a / g`` then gives a purely axial effective gravity.

    Parameters
    ----------
    t
        Times [s].
    a_x, a_z
        Ground-frame acceleration of ``P`` [m/s^2].
    theta, theta_dot, theta_ddot
        Sway angle and its rates [rad, rad/s, rad/s^2].
    width, centroid_height
        Section width and the height of ``P`` above the floor [m].
    gravity
        g [m/s^2].

    Returns
    -------
    acceleration, rotation
        Rows ``(t, acc_x, acc_z)`` and ``(t, omega_y, domega_y)`` for :class:`SloshCase`.
    """
    g = gravity
    phi, w, dw = -np.asarray(theta), -np.asarray(theta_dot), -np.asarray(theta_ddot)
    c, s = np.cos(phi), np.sin(phi)
    # R maps hopper axes to ground axes: x' = x c + z s, z' = -x s + z c
    bx, bz = -0.5 * width, -centroid_height
    rx, rz = bx * c + bz * s, -bx * s + bz * c
    aox = np.asarray(a_x) + dw * rz - w**2 * rx
    aoz = np.asarray(a_z) - dw * rx - w**2 * rz
    ex, ez = -aox, -g - aoz  # g0 - a_O, ground axes
    bxh, bzh = ex * c - ez * s, ex * s + ez * c  # R^T (g0 - a_O)
    acc = np.column_stack([t, -bxh, -g - bzh])
    rot = np.column_stack([t, w, dw])
    return acc, rot


def acceleration_from_simulation(scenario: Any, t_end: float, centroid_height: float, width: float,
                                 model: str = "rigid5") -> tuple[np.ndarray, np.ndarray]:
    """Tables of :func:`swaying_hopper_frame` from a spreadsim simulation of the scenario's move.

    Runs the analytic ``model`` (servo drive, hanger sway) and takes its hopper
    acceleration, sway angle and rates up to ``t_end``: the CFD then sees the trolley's
    real start and stop instead of the ideal trapezoid.
    """
    from ..analytic import simulate

    ds = simulate(model, scenario).dataset
    t = ds["t"].values
    sel = t <= t_end + 1e-9
    if not sel.any() or t[sel][-1] < t_end - 1e-6:
        from ..scenario import ScenarioError

        raise ScenarioError("simulation.t_end", f"must be >= slosh.t_end = {t_end:g} s for slosh.loading = 'simulation'")
    th, thd = ds["theta_x"].values, ds["theta_x_dot"].values
    thdd = np.gradient(thd, t)
    return swaying_hopper_frame(t[sel], ds["hopper_ax"].values[sel], ds["hopper_az"].values[sel], th[sel], thd[sel],
                                thdd[sel], width, centroid_height, scenario.environment.gravity)


#: simulated time of a ``--fast`` run [s]: long enough for the first slosh mode of the paper's
#: hopper (0.46 Hz) to ring more than two periods after the start, so that the equivalent
#: model can be calibrated on it
FAST_T_END = 6.0


def case_from_scenario(scenario: Any, fast: bool = False) -> SloshCase:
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
    from ..scenario import ScenarioError

    geo = scenario.machine.hopper.geometry
    sl = scenario.slosh
    three_d = getattr(sl, "dimension", "2d") == "3d"
    if three_d and geo.shape != "rectangular":
        raise ScenarioError("slosh.dimension", "the 3D box is rectangular only; run the funnel as a 2D section "
                            "(slosh.dimension = '2d')")
    section = HopperSection(
        width=geo.width, height=geo.height, fill_height=geo.fill_height, shape=geo.shape,
        outlet_width=geo.outlet_width if geo.shape == "funnel" else 0.0,
        funnel_height=geo.funnel_height if geo.shape == "funnel" else 0.0,
    )
    if scenario.concrete.density < 10.0 * sl.air_density:
        raise ScenarioError("concrete.density", f"{scenario.concrete.density:g} kg/m^3 is not ten times the air's "
                            f"{sl.air_density:g} kg/m^3 (slosh.air_density): the CFD needs a liquid that is heavier than its air")
    nx, nz, t_end = sl.cells_x, sl.cells_z, sl.t_end
    ny = getattr(sl, "cells_y", 0)
    if fast:
        nx, nz, t_end = max(8, nx // 3), max(6, nz // 3), min(t_end, FAST_T_END)
        ny = max(4, ny // 3) if ny else 0
    if three_d and not ny:
        ny = max(2, round(geo.depth / (geo.width / nx)))
    try:
        mesh = ColumnMesh(section, nx, nz, depth=geo.depth, cells_y=ny) if three_d else ColumnMesh(section, nx, nz)
    except ValueError as exc:
        if "funnel" not in str(exc):
            raise
        raise ScenarioError("machine.hopper.geometry.funnel_height", str(exc)) from exc
    accel: tuple[tuple[float, float, float], ...] = ()
    accel_y: tuple[tuple[float, float], ...] = ()
    rotation: tuple[tuple[float, float, float], ...] = ()
    u0 = 0.0
    if sl.loading == "initial_velocity":
        u0 = sl.initial_velocity
    elif sl.loading == "simulation":
        acc_rows, rot_rows = acceleration_from_simulation(scenario, t_end, centroid_height=0.5 * geo.fill_height,
                                                          width=geo.width)
        accel = tuple(tuple(float(v) for v in r) for r in acc_rows)  # type: ignore[misc]
        rotation = tuple(tuple(float(v) for v in r) for r in rot_rows)  # type: ignore[misc]
        if three_d:
            log.warning("slosh: 3D box with loading = 'simulation': the swaying-hopper frame is planar (XZ); "
                        "no Y body force is applied")
    else:
        if sl.acceleration_table:
            table = np.array(sl.acceleration_table, dtype=float)
        else:
            from ..motion.design import drive_shapers

            d = scenario.drive.x
            shapers = drive_shapers(scenario)
            table = trapezoid_acceleration(d.distance, d.v_max, d.a_max, d.start_time, t_end, shapers["x"], d.j_max)
        accel = tuple((float(r[0]), float(r[1]), float(r[2])) for r in table)
        if three_d:
            table_y = getattr(sl, "acceleration_table_y", [])
            dy = scenario.drive.y
            if table_y:
                accel_y = tuple((float(r[0]), float(r[1])) for r in table_y)
            elif dy.mode == "velocity" and dy.distance != 0.0:
                ty = trapezoid_acceleration(dy.distance, dy.v_max, dy.a_max, dy.start_time, t_end, shapers["y"], dy.j_max)
                accel_y = tuple((float(r[0]), float(r[1])) for r in ty)
    n_procs = sl.n_procs or auto_procs(mesh.n_cells)
    case = SloshCase(
        mesh=mesh, rheology=rheology_from_concrete(scenario.concrete), gravity=scenario.environment.gravity,
        initial_velocity=u0, acceleration=accel, acceleration_y=accel_y, rotation=rotation, t_end=t_end,
        write_interval=min(sl.write_interval, t_end),
        sample_interval=sl.sample_interval, max_courant=sl.max_courant, max_time_step=sl.max_time_step, wall=sl.wall,
        observation_offset=sl.observation_offset, air_density=sl.air_density, air_viscosity=sl.air_viscosity,
        surface_tension=sl.surface_tension, n_procs=n_procs,
    )
    return case


def three_d_warning(case: SloshCase) -> str:
    """One-line warning for a 3D box: cell count and a rough wall-time estimate.

    The estimate is ``cells * steps * COST_3D_PER_CELL_STEP / ranks`` with the time step at
    ``max_time_step`` (the Courant limit rarely binds on these meshes).
    """
    m = case.mesh
    steps = case.t_end / min(case.max_time_step, case.sample_interval)
    est = m.n_cells * steps * COST_3D_PER_CELL_STEP / max(1, case.n_procs)
    ref_2d = m.cells_x * m.cells_z
    return (f"slosh: 3D box {m.cells_x} x {m.cells_y} x {m.cells_z} = {m.n_cells} cells ({m.cells_y} times the "
            f"{ref_2d}-cell 2D section), {case.t_end:g} s simulated: this is slow, roughly {_duration(est)} wall on "
            f"{max(1, case.n_procs)} rank(s); lower slosh.cells_x / cells_y / cells_z or t_end for a quicker look")


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def auto_procs(n_cells: int) -> int:
    """1 rank for small meshes, 2 when the mesh is large enough to gain and 2 cores are free.

    "Free": the 1-minute load average leaves at least 1.5 cores idle. On a machine whose
    cores are already busy, two MPI ranks cost more CPU than they save (measured: the
    paper case took longer on 2 oversubscribed ranks than on 1).
    """
    import os

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    try:
        load = os.getloadavg()[0]
    except OSError:
        load = 0.0
    return 2 if cores >= 2 and n_cells >= 6000 and cores - load >= 1.5 else 1


# --------------------------------------------------------------------------- writer
def _header(cls: str, obj: str, location: str) -> dict[str, Any]:
    return {"version": 2.0, "format": "ascii", "class": cls, "location": f'"{location}"', "object": obj}


_SWITCHES = {"yes": True, "no": False, "on": True, "off": False}


def _foam_value(value: Any) -> Any:
    """Turn the compact notation used here into foamlib data.

    ``"a b"`` becomes the token sequence ``a b``, ``"[0 1 -1 0 0 0 0]"`` a dimension set,
    ``"uniform X"`` the value X (for the field keywords that foamlib writes as uniform
    fields) and ``"yes"/"no"`` switches.
    """
    from foamlib import DimensionSet

    if isinstance(value, Mapping):
        return {k: _foam_value(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_foam_value(v) for v in value]
    if isinstance(value, str):
        if value in _SWITCHES:
            return _SWITCHES[value]
        if value.startswith("[") and value.endswith("]"):
            m, kg_len, t, temp, mol, cur, lum = (float(v) for v in value[1:-1].split())
            return DimensionSet(mass=m, length=kg_len, time=t, temperature=temp, moles=mol, current=cur,
                                luminous_intensity=lum)
        if value.startswith("uniform "):
            raw = value[len("uniform "):].strip()
            val: Any = [float(v) for v in raw.strip("()").split()] if raw.startswith("(") else float(raw)
            return np.array(val) if isinstance(val, list) else val  # foamlib writes "uniform" itself
        if " " in value:
            return tuple(_number_or_word(v) for v in value.split())
    return value


def _number_or_word(token: str) -> float | str:
    try:
        return float(token)
    except ValueError:
        return token


def _write(path: Path, content: Mapping[str, Any], cls: str = "dictionary") -> None:
    from foamlib import FoamFile

    path.parent.mkdir(parents=True, exist_ok=True)
    data = {"FoamFile": _header(cls, path.name, path.parent.name), **_foam_value(dict(content))}
    path.write_bytes(FoamFile.dumps(data, ensure_header=False) + b"\n")


def _boundary(case: SloshCase, kinds: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for patch in case.mesh.wall_patches:
        out[patch] = dict(kinds["wall"])
    out["atmosphere"] = dict(kinds["atmosphere"])
    if not case.mesh.is_3d:
        out["frontAndBack"] = {"type": "empty"}
    return out


def _initial_alpha(case: SloshCase) -> np.ndarray | None:
    """Cell phase fractions of a non-flat initial surface (None: let setFields fill)."""
    if case.surface_amplitude == 0.0:
        return None
    m = case.mesh
    if case.section.is_funnel:
        raise ValueError("an initial surface wave is only supported in the rectangular section")
    w = case.section.width
    # exact column average of fill + a cos(n pi x / W) over each column (analytic integral)
    xf = np.linspace(0.0, w, m.cells_x + 1)
    k = case.surface_mode * math.pi / w
    eta = case.section.fill_height + case.surface_amplitude * (np.sin(k * xf[1:]) - np.sin(k * xf[:-1])) / (k * np.diff(xf))
    lo, hi = m.z_faces[:-1], m.z_faces[1:]
    frac = np.clip((eta[None, :] - lo[:, None]) / (hi - lo)[:, None], 0.0, 1.0)
    return frac.ravel()


def function_objects(case: SloshCase) -> dict[str, Any]:
    """Function objects of the run (written to ``system/functions``)."""
    m = case.mesh
    cols = case.sample_columns()
    rows = case.sample_rows()
    yc = m.y_centres
    zc = m.z_centres
    points = []
    for name, i in cols.items():
        xc = m.column_x(zc)[:, i]
        y = float(yc[rows[name]])
        points += [[float(x), y, float(z)] for x, z in zip(xc, zc)]
    sample = {"writeControl": "adjustableRunTime", "writeInterval": case.sample_interval}
    H = case.section.height
    zs = (np.arange(WALL_PRESSURE_POINTS) + 0.5) / WALL_PRESSURE_POINTS * H
    y_mid = float(yc[m.mid_row])
    w_left = [[float(case.section.x_bounds(z)[0]), y_mid, float(z)] for z in zs]
    w_right = [[float(case.section.x_bounds(z)[1]), y_mid, float(z)] for z in zs]
    xr, zr = case.reference_point
    y_ref = 0.5 * m.thickness if m.is_3d else 0.0  # 3D: moments about the floor centre (x_r, D/2, z_r)
    fo: dict[str, Any] = {
        "surfaceProbes": {"type": "probes", "libs": ['"libsampling.so"'], "fields": [ALPHA],
                          "probeLocations": points, **sample},
        "wallPressure": {"type": "patchProbes", "libs": ['"libsampling.so"'], "patches": ["leftWall", "rightWall"],
                         "fields": ["p"], "probeLocations": w_left + w_right, **sample},
        "volume": {"type": "volFieldValue", "libs": ['"libfieldFunctionObjects.so"'], "fields": [ALPHA],
                   "operation": "volIntegrate", "regionType": "all", "writeFields": False, "log": False,
                   "writeControl": "timeStep", "writeInterval": 1},
    }
    groups = {"forces": list(m.wall_patches), "forcesLeft": ["leftWall"], "forcesRight": ["rightWall"]}
    for name, patches in groups.items():
        fo[name] = {"type": "forces", "libs": ['"libforces.so"'], "patches": patches, "rho": "rho",
                    "CofR": [xr, y_ref, zr], "writeControl": "timeStep", "writeInterval": 1, "log": False}
    return fo


def _write_mesh_dicts(system: Path, constant: Path, m: Any) -> None:
    """``blockMeshDict`` and, for a funnel, the cell order ``renumberMesh`` applies."""
    _write(system / "blockMeshDict", m.block_mesh_dict())
    if m.cell_order is not None:  # funnel: skewed cells at even indices (see mesh.py)
        _write(system / "renumberMeshDict", {"sortCoupledFaceCells": False, "writeMaps": False, "method": "manual",
                                             "manualCoeffs": {"dataFile": '"cellMap"'}})
        (constant / "cellMap").parent.mkdir(parents=True, exist_ok=True)
        (constant / "cellMap").write_text(
            "FoamFile { version 2.0; format ascii; class labelList; location \"constant\"; object cellMap; }\n"
            f"{m.n_cells}\n(\n" + "\n".join(str(int(v)) for v in m.cell_order) + "\n)\n")


def _control_dict(case: SloshCase) -> dict[str, Any]:
    """``controlDict``: interFoam to ``t_end`` with an adaptive step, ascii snapshots, the function objects."""
    return {
        "application": "interFoam", "startFrom": "latestTime", "startTime": 0, "stopAt": "endTime",
        "endTime": case.t_end, "deltaT": 1e-4, "writeControl": "adjustableRunTime",
        "writeInterval": case.write_interval, "purgeWrite": 0, "writeFormat": "ascii", "writePrecision": 8,
        "writeCompression": "off", "timeFormat": "general", "timePrecision": 8, "runTimeModifiable": "no",
        "adjustTimeStep": "yes", "maxCo": case.max_courant, "maxAlphaCo": case.max_courant,
        "maxDeltaT": min(case.sample_interval, case.max_time_step),
        "functions": {"#include": '"functions"'},
    }


def _write_numerics(system: Path, case: SloshCase) -> None:
    """``fvSchemes``, ``fvSolution`` and ``decomposeParDict``."""
    # the funnel's trapezoid layer has skewed, non-orthogonal cells: limit the correction
    sn_grad = "limited corrected 0.5" if case.section.is_funnel else "corrected"
    n_non_orth = 1 if case.section.is_funnel else 0
    _write(system / "fvSchemes", {
        "ddtSchemes": {"default": "Euler" if case.time_scheme == "euler" else "CrankNicolson 0.9"}, "gradSchemes": {"default": "Gauss linear"},
        "divSchemes": {"div(rhoPhi,U)": "Gauss linearUpwind grad(U)", "div(phi,alpha)": "Gauss vanLeer",
                       "div(phirb,alpha)": "Gauss linear", "div(((rho*nuEff)*dev2(T(grad(U)))))": "Gauss linear"},
        "laplacianSchemes": {"default": f"Gauss linear {sn_grad}"}, "interpolationSchemes": {"default": "linear"},
        "snGradSchemes": {"default": sn_grad},
    })
    _write(system / "fvSolution", {
        "solvers": {
            '"alpha.concrete.*"': {"nAlphaCorr": 2, "nAlphaSubCycles": 1, "cAlpha": 1, "MULESCorr": "yes",
                                   "nLimiterIter": 5, "solver": "smoothSolver", "smoother": "symGaussSeidel",
                                   "tolerance": 1e-8, "relTol": 0},
            '"pcorr.*"': {"solver": "PCG", "preconditioner": "DIC", "tolerance": 1e-5, "relTol": 0},
            "p_rgh": {"solver": "PCG", "preconditioner": "DIC", "tolerance": 1e-7, "relTol": 0.05},
            "p_rghFinal": {"solver": "PCG", "preconditioner": "DIC", "tolerance": 1e-7, "relTol": 0},
            '"U.*"': {"solver": "smoothSolver", "smoother": "symGaussSeidel", "tolerance": 1e-7, "relTol": 0},
        },
        "PIMPLE": {"momentumPredictor": "yes", "nOuterCorrectors": 1, "nCorrectors": 3, "nNonOrthogonalCorrectors": n_non_orth},
        "relaxationFactors": {"equations": {'".*"': 1}},
    })
    _write(system / "decomposeParDict", {"numberOfSubdomains": max(1, case.n_procs), "method": "simple",
                                         "coeffs": {"n": [max(1, case.n_procs), 1, 1]},
                                         "simpleCoeffs": {"n": [max(1, case.n_procs), 1, 1], "delta": 0.001}})


def _set_fields_dict(case: SloshCase) -> dict[str, Any]:
    """``setFieldsDict``: concrete (moving at ``initial_velocity``) below the fill height, up to ``fill_width``."""
    fill_x = case.fill_width if case.fill_width is not None else case.section.width + 1.0
    return {
        "defaultFieldValues": ["volScalarFieldValue", ALPHA, 0, "volVectorFieldValue", "U", [0, 0, 0]],
        "regions": ["boxToCell", {"box": ([-1.0, -1.0, -1.0], [fill_x, 1.0e3, case.section.fill_height]),
                                  "fieldValues": ["volScalarFieldValue", ALPHA, 1,
                                                  "volVectorFieldValue", "U", [case.initial_velocity, 0, 0]]}],
    }


def _write_constant(constant: Path, case: SloshCase) -> None:
    """Gravity, the laminar two-phase transport properties and the hopper's acceleration source."""
    _write(constant / "g", {"dimensions": "[0 1 -2 0 0 0 0]", "value": [0.0, 0.0, -case.gravity]},
           cls="uniformDimensionedVectorField")
    _write(constant / "turbulenceProperties", {"simulationType": "laminar"})
    _write(constant / "transportProperties", {
        "phases": [PHASE, "air"],
        PHASE: viscosity_model_dict(case.rheology),
        "air": {"transportModel": "Newtonian", "nu": case.air_viscosity, "rho": case.air_density},
        "sigma": case.surface_tension,
    })
    if case.rotation and len(case.rotation) != len(case.acceleration):
        raise ValueError("rotation needs one row per acceleration row")
    if case.has_acceleration:
        acc = case.acceleration or ((0.0, 0.0, 0.0), (max(case.t_end, 1e-6), 0.0, 0.0))
        write_acceleration_table(constant / "acceleration.dat", acc, case.rotation, case.t_end,
                                 acceleration_y=case.acceleration_y)
        _write(constant / "fvOptions", {"hopperAcceleration": {
            "type": "tabulatedAccelerationSource", "active": "yes",
            "tabulatedAccelerationSourceCoeffs": {"timeDataFileName": '"<constant>/acceleration.dat"'}}})


def _write_initial_fields(zero: Path, case: SloshCase) -> None:
    """``0/U``, ``0/p_rgh`` and the phase fraction (non-uniform where the section needs it)."""
    wall_u = {"type": "noSlip"} if case.wall == "no_slip" else {"type": "slip"}
    _write(zero / "U", {"dimensions": "[0 1 -1 0 0 0 0]", "internalField": "uniform (0 0 0)",
                        "boundaryField": _boundary(case, {"wall": wall_u, "atmosphere": {
                            "type": "pressureInletOutletVelocity", "value": "uniform (0 0 0)"}})}, cls="volVectorField")
    _write(zero / "p_rgh", {"dimensions": "[1 -1 -2 0 0 0 0]", "internalField": "uniform 0",
                            "boundaryField": _boundary(case, {"wall": {"type": "fixedFluxPressure", "value": "uniform 0"},
                                                              "atmosphere": {"type": "totalPressure", "p0": ("uniform", 0.0)}})},
           cls="volScalarField")
    alpha = _initial_alpha(case)
    alpha_bf = _boundary(case, {"wall": {"type": "zeroGradient"},
                                "atmosphere": {"type": "inletOutlet", "inletValue": "uniform 0", "value": "uniform 0"}})
    _write(zero / ALPHA, {"dimensions": "[0 0 0 0 0 0 0]", "internalField": "uniform 0", "boundaryField": alpha_bf},
           cls="volScalarField")
    if alpha is not None:
        _write_nonuniform(zero / ALPHA, alpha)


def write_case(case: SloshCase, directory: str | Path) -> Path:
    """Write the OpenFOAM case of ``case`` into ``directory`` (created; must be empty).

    Returns
    -------
    pathlib.Path
        The case directory.
    """
    root = Path(directory)
    root.mkdir(parents=True, exist_ok=True)
    if any(root.iterdir()):
        raise FileExistsError(f"case directory {root} is not empty")
    system, constant, zero = root / "system", root / "constant", root / "0"
    _write_mesh_dicts(system, constant, case.mesh)
    _write(system / "controlDict", _control_dict(case))
    _write(system / "functions", function_objects(case))
    _write_numerics(system, case)
    _write(system / "setFieldsDict", _set_fields_dict(case))
    _write_constant(constant, case)
    _write_initial_fields(zero, case)
    (root / "case.foam").write_text("")
    return root


#: Spacing of the acceleration table handed to interFoam [s].
TABLE_SPACING = 1.0e-3


def write_acceleration_table(path: Path, acceleration: Any, rotation: Any = (), t_end: float = 0.0,
                             spacing: float = TABLE_SPACING, acceleration_y: Any = ()) -> Path:
    """Write the ``tabulatedAccelerationSource`` table, resampled uniformly.

    OpenFOAM's ``tabulated6DoFAcceleration`` interpolates its table with a cubic spline
    (``interpolateSplineXY``, parametrized by the row index), not linearly: a table with
    sharp steps (the trapezoidal move, macro-step inputs) then overshoots across whole
    segments -- measured: a 0.4 m/s^2 step at 0.5 s moved the surface 1.6 mm before the
    step. On a uniform grid the spline reproduces straight segments exactly and rounds a
    corner only over one ``spacing``, so the rows ``(t, a_x, a_z)`` (and
    ``(t, omega_y, domega_y)``) are interpolated linearly onto it from 0 to ``t_end``
    (the last row's time if ``t_end`` is 0) plus two spacings, values held past the ends.
    ``acceleration_y`` rows ``(t, a_y)`` fill the Y component (3D box); empty: a_y = 0,
    which is what the 2D section always gets.
    """
    acc = np.asarray(acceleration, dtype=float).reshape(-1, 3)
    rot = np.asarray(rotation, dtype=float).reshape(-1, 3) if len(rotation) else np.column_stack(
        [acc[:, 0], np.zeros(len(acc)), np.zeros(len(acc))])
    acc_y = np.asarray(acceleration_y, dtype=float).reshape(-1, 2) if len(acceleration_y) else np.zeros((1, 2))
    t_last = float(t_end) if t_end > 0 else float(acc[-1, 0])  # the solver never passes t_end
    n = int(math.ceil(t_last / spacing)) + 3
    tt = np.arange(n) * spacing
    cols = [np.interp(tt, acc[:, 0], acc[:, 1]), np.interp(tt, acc_y[:, 0], acc_y[:, 1]),
            np.interp(tt, acc[:, 0], acc[:, 2])]
    cols += [np.interp(tt, rot[:, 0], rot[:, j]) for j in (1, 2)]
    rows = "\n".join(f"({t:.9g} (({ax:.9g} {ay:.9g} {az:.9g}) (0 {w:.9g} 0) (0 {dw:.9g} 0)))"
                     for t, ax, ay, az, w, dw in zip(tt, *cols))
    path = Path(path)
    path.write_text(f"(\n{rows}\n)\n")
    return path


def _write_nonuniform(path: Path, values: np.ndarray) -> None:
    """Set ``internalField`` of a scalar field file to a nonuniform list (via foamlib)."""
    from foamlib import FoamFieldFile

    FoamFieldFile(path).internal_field = np.asarray(values, dtype=float)
