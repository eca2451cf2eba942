"""The specification of one OpenFOAM ``interFoam`` run of the concrete in the hopper.

:class:`SloshCase` is plain data: section, mesh, rheology, loading, times. The loading's
tables are made in :mod:`spreadsim.slosh.loading`, the case directory is written by
:func:`spreadsim.slosh.foam.write_case`, and a scenario's case is built by
:func:`spreadsim.machine.slosh_case.slosh_case`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

from .mesh import ColumnMesh, HopperSection
from .rheology import Rheology

__all__ = ["SloshCase", "three_d_warning", "auto_procs", "PHASE", "ALPHA", "WALL_PRESSURE_POINTS", "Y_COLUMNS"]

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
            rows.update(
                {
                    "front_wall": 0,
                    "front_obs": m.row_of(self.observation_offset),
                    "back_obs": m.row_of(m.thickness - self.observation_offset),
                    "back_wall": m.cells_y - 1,
                }
            )
        return rows

    @property
    def uses_set_fields(self) -> bool:
        """True when ``setFields`` makes the initial fields (flat rest level)."""
        return self.surface_amplitude == 0.0

    def with_(self, **changes: Any) -> SloshCase:
        """Copy with fields replaced."""
        return replace(self, **changes)


def three_d_warning(case: SloshCase) -> str:
    """One-line warning for a 3D box: cell count and a rough wall-time estimate.

    The estimate is ``cells * steps * COST_3D_PER_CELL_STEP / ranks`` with the time step at
    ``max_time_step`` (the Courant limit rarely binds on these meshes).
    """
    m = case.mesh
    steps = case.t_end / min(case.max_time_step, case.sample_interval)
    est = m.n_cells * steps * COST_3D_PER_CELL_STEP / max(1, case.n_procs)
    ref_2d = m.cells_x * m.cells_z
    return (
        f"slosh: 3D box {m.cells_x} x {m.cells_y} x {m.cells_z} = {m.n_cells} cells ({m.cells_y} times the "
        f"{ref_2d}-cell 2D section), {case.t_end:g} s simulated: this is slow, roughly {_duration(est)} wall on "
        f"{max(1, case.n_procs)} rank(s); lower slosh.cells_x / cells_y / cells_z or t_end for a quicker look"
    )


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
