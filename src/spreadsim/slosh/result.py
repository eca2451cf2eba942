"""Results of one slosh run: time series, profiles, loads, and their summary
(:class:`SloshResult`, a :class:`~spreadsim.records.Result`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from spreadsim.records import Check
from spreadsim.summaries import SloshBox, SloshRun, SloshSummary

from . import analysis
from .case import ALPHA, WALL_PRESSURE_POINTS, SloshCase
from .read import read_field_series, read_forces, read_table
from .run import RunInfo

if TYPE_CHECKING:
    import xarray as xr

    from spreadsim.scenario import Scenario

__all__ = ["SloshResult", "SloshSummary", "read_result"]

#: Forces within this time of the start are the impulsive start (initial-velocity loading).
IMPULSE_WINDOW = 0.01


@dataclass
class SloshResult:
    """Everything measured in one run (SI units).

    Elevations ``eta`` are heights above the rest level at the sampled columns
    (``columns``: name -> x at the rest level; ``column_y``: name -> y of the 3D box's
    sampled row). Forces are the net fluid force on all hopper walls ``(F_x, F_z)`` and
    ``F_y`` (``force_y``), moments ``(M_x, M_y, M_z)`` about the reference point
    (OpenFOAM sign: ``M = r x F``), and ``volume`` the concrete volume: **per unit depth**
    for the 2D section [N/m, N m/m, m^2], **totals of the box** for the 3D box [N, N m, m^3]
    (:attr:`per_unit_depth`, :attr:`total_factor`). ``alpha_fields`` and the profile
    ``eta_profile`` are the section (2D) or the mid-depth y row of the box (3D).
    ``section_depth`` is the hopper depth a 2D section stands for [m] (:attr:`depth`).

    The run's summary is :attr:`summary` (a :class:`~spreadsim.summaries.SloshSummary`,
    with its :attr:`checks`), its series :attr:`dataset` (:meth:`to_xarray`); ``extra``
    is left to the caller (spreadsim keeps nothing in it).
    """

    case: SloshCase
    t: np.ndarray
    eta: dict[str, np.ndarray]
    columns: dict[str, float]
    t_fields: np.ndarray
    x_profile: np.ndarray
    eta_profile: np.ndarray
    alpha_fields: np.ndarray
    t_forces: np.ndarray
    force: np.ndarray
    moment: np.ndarray
    force_left: np.ndarray
    force_right: np.ndarray
    t_volume: np.ndarray
    volume: np.ndarray
    t_pressure: np.ndarray
    z_pressure: np.ndarray
    p_left: np.ndarray
    p_right: np.ndarray
    run: RunInfo | None = None
    python_time: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)
    force_y: np.ndarray = field(default_factory=lambda: np.zeros(0))
    column_y: dict[str, float] = field(default_factory=dict)
    section_depth: float = 1.0
    _calibration: Any = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if "depth" in self.extra and self.section_depth == 1.0:  # where the depth was kept before
            import warnings

            warnings.warn(
                "SloshResult(extra={'depth': ...}) is deprecated: give section_depth=...",
                DeprecationWarning,
                stacklevel=3,
            )
            self.section_depth = float(self.extra["depth"])

    # ------------------------------------------------------------------ units
    @property
    def per_unit_depth(self) -> bool:
        """True when loads and volume are per metre of depth (2D section), False: totals (3D box)."""
        return not self.case.mesh.is_3d

    @property
    def depth(self) -> float:
        """Hopper depth along Y [m]: the box depth (3D) or :attr:`section_depth` (2D; the ``depth``
        given to :func:`read_result`)."""
        m = self.case.mesh
        return float(m.depth) if m.depth is not None else float(self.section_depth)

    @property
    def total_factor(self) -> float:
        """Factor from the stored loads and volume to whole-hopper totals: the depth (2D) or 1 (3D)."""
        return self.depth if self.per_unit_depth else 1.0

    # ------------------------------------------------------------------ metrics
    @property
    def observation(self) -> np.ndarray:
        """Elevation at the observation section where it peaks higher (left or right)."""
        left, right = self.eta["left_obs"], self.eta["right_obs"]
        return left if np.max(left) >= np.max(right) else right

    @property
    def observation_side(self) -> str:
        return "left" if np.max(self.eta["left_obs"]) >= np.max(self.eta["right_obs"]) else "right"

    @property
    def antisymmetric(self) -> np.ndarray:
        """``(eta_left_obs - eta_right_obs) / 2``: the odd (first-mode) part."""
        return 0.5 * (self.eta["left_obs"] - self.eta["right_obs"])

    @property
    def antisymmetric_y(self) -> np.ndarray | None:
        """``(eta_front_obs - eta_back_obs) / 2`` of the 3D box (the (0, 1) mode part); None in 2D."""
        if "front_obs" not in self.eta:
            return None
        return 0.5 * (self.eta["front_obs"] - self.eta["back_obs"])

    def first_mode(self, axis: str = "x") -> analysis.DampedSine | None:
        """Damped-sine fit of the antisymmetric elevation along ``axis`` (``"x"``, or ``"y"`` in 3D).

        Returns None if it cannot be fitted (or there is no such signal).
        """
        signal = self.antisymmetric if axis == "x" else self.antisymmetric_y
        if signal is None:
            return None
        try:
            return analysis.fit_damped_sine(self.t, signal, t_min=min(0.05, self.t[-1] / 4))
        except (ValueError, RuntimeError):
            return None

    def calibration(self) -> Any:
        """The equivalent slosh model calibrated on this run (:func:`spreadsim.slosh.calibrate.calibrate`).

        Computed once and kept. Returns a
        :class:`~spreadsim.slosh.calibrate.CalibratedSloshModel`; when the run cannot be
        calibrated it has no modes and a ``reason``.
        """
        if self._calibration is None:
            from .calibrate import calibrate

            self._calibration = calibrate(self)
        return self._calibration

    @property
    def summary(self) -> SloshSummary:
        """Scalar results for ``summary.json`` and the run's checks
        (:func:`~spreadsim.slosh.checks.slosh_checks`), computed on each access.

        (A method before: ``result.summary()`` still gives the dict, with a
        DeprecationWarning, for one release.)

        ``first_mode_hz`` / ``first_mode_damping_ratio`` (and ``first_mode_decay_per_s``)
        are mode 1 of the multi-mode fit of :meth:`calibration` (natural frequency; NaN
        when the run cannot be calibrated, e.g. shorter than two periods, see
        ``calibration.reason``); the ``calibration`` block holds every fitted mode with
        its uncertainty and the load errors of the calibrated equivalent model.
        ``settle_time_fit_s`` is the envelope of the single damped-sine fit
        (:meth:`first_mode`).
        """
        from .checks import slosh_checks

        cal = self.calibration()
        out: dict[str, Any] = {
            **self._surface_summary(),
            **self._first_mode_summary(cal),
            **self._load_summary(),
            **self._volume_summary(),
            **self._case_summary(),
            "calibration": cal.summary(),
        }
        if not math.isfinite(out["settle_time_s"]):
            out["notes"] = {
                "settle_time_s": f"the surface did not stay below 5 % of its peak within the "
                f"{self.case.t_end:g} s run (settle_time_fit_s extrapolates the fitted decay)"
            }
        if self.case.mesh.is_3d:
            out["box"] = SloshBox(**self._box_summary())
        if self.run is not None:
            out["wall_time_s"] = self.run.wall_time + self.python_time
            out["timing_s"] = {"solver": self.run.wall_time, "python": self.python_time}
            out["run"] = SloshRun(
                n_procs=self.run.n_procs, time_steps=self.run.n_steps, max_courant=self.run.max_courant
            )
        summary = SloshSummary(**out)
        summary.checks = tuple(slosh_checks(summary, self.t, self.observation))
        return summary

    @property
    def checks(self) -> tuple[Check, ...]:
        """The run's checks: the paper's Fig. 7 statements, potential theory, volume conservation."""
        return self.summary.checks or ()

    @property
    def dataset(self) -> xr.Dataset:
        """All series as an :class:`xarray.Dataset` (:meth:`to_xarray`, made on each access)."""
        return self.to_xarray()

    def write(self, folder: str | Path, scenario: Scenario | None = None) -> None:
        """Write ``slosh.nc`` (CF-1.10; ``scenario``: the run's, named in it) and
        ``summary.json`` into ``folder``. The slosh stage writes these and more (tables, the
        calibrated model, figures: :func:`spreadsim.stages.slosh_outputs.write_outputs`)."""
        from spreadsim.results import write_netcdf, write_summary

        folder = Path(folder)
        write_netcdf(
            self.to_xarray(),
            folder / "slosh.nc",
            command="slosh",
            scenario=scenario,
            title="spreadsim slosh CFD (OpenFOAM interFoam)",
        )
        write_summary(folder, self.summary.to_json())

    def _surface_summary(self) -> dict[str, Any]:
        """Peak surface heights at the observation section, the wall and over the profile, and the settling times."""
        c = self.case
        obs = self.observation
        peak_h, peak_t = analysis.peak(self.t, obs)
        wall_name = "left_wall" if self.observation_side == "left" else "right_wall"
        wall_h, wall_t = analysis.peak(self.t, self.eta[wall_name])
        fit = self.first_mode()
        # settled: |eta| below 5 % of the peak from then on, for at least half a period before the end
        settle = analysis.settle_time(self.t, obs, 0.05)
        if fit is not None and math.isfinite(settle) and self.t[-1] - settle < 0.5 / fit.frequency:
            settle = float("nan")
        # the same from the fitted exponential envelope (extrapolates past t_end)
        settle_fit = float("nan")
        if fit is not None and fit.decay > 0 and peak_h > 0:
            settle_fit = max(0.0, math.log(abs(fit.amplitude) / (0.05 * peak_h)) / fit.decay)
        return {
            "peak_height_m": peak_h,
            "peak_time_s": peak_t,
            "peak_side": self.observation_side,
            "observation_offset_m": c.observation_offset,
            "observation_x_m": self.columns["left_obs" if self.observation_side == "left" else "right_obs"],
            "wall_peak_height_m": wall_h,
            "wall_peak_time_s": wall_t,
            "profile_peak_height_m": float(np.max(self.eta_profile)) if self.eta_profile.size else float("nan"),
            "settle_time_s": settle,
            "settle_time_fit_s": settle_fit,
        }

    def _first_mode_summary(self, cal: Any) -> dict[str, float]:
        """Mode 1 of the calibration (NaN without one) and potential theory's frequency; the decay
        rate is the slowest one (``zeta w``, or ``w (zeta - sqrt(zeta^2 - 1))`` when overdamped)."""
        from .modefit import slow_decay_rate

        sec, c = self.case.section, self.case
        m1 = cal.first_mode
        mean_depth = sec.area_below(sec.fill_height) / sec.width
        return {
            "first_mode_hz": m1.frequency_hz if m1 else float("nan"),
            "first_mode_sigma_hz": m1.frequency_sigma_hz if m1 else float("nan"),
            "first_mode_decay_per_s": slow_decay_rate(m1.frequency_hz, m1.damping_ratio) if m1 else float("nan"),
            "first_mode_damping_ratio": m1.damping_ratio if m1 else float("nan"),
            "first_mode_damping_ratio_sigma": m1.damping_ratio_sigma if m1 else float("nan"),
            "first_mode_potential_theory_hz": analysis.potential_frequency(sec.width, mean_depth, c.gravity),
        }

    def _start_impulse_theory(self) -> float:
        """Impulse of the concrete's non-sloshing mass started at ``initial_velocity`` [N s/m]
        (potential theory, rectangular section; NaN otherwise)."""
        c, sec = self.case, self.case.section
        if sec.is_funnel or c.initial_velocity == 0.0:
            return float("nan")
        from .equivalent import slosh_modes

        rho = c.rheology.density
        sloshing = sum(md.mass for md in slosh_modes(sec.width, 1.0, sec.fill_height, rho, n_modes=400))
        return (rho * sec.width * sec.fill_height - sloshing) * c.initial_velocity

    def _load_summary(self) -> dict[str, float]:
        """Largest wall force along X and moment about Y after the start window, and the start impulse."""
        tot, depth = self.total_factor, self.depth
        late = self.t_forces >= IMPULSE_WINDOW
        fx = self.force[:, 0]
        fx_late = fx[late] if late.any() else fx
        j = int(np.argmax(np.abs(fx_late)))
        early = ~late
        # implicit Euler's momentum balance: the force written at t_k acts over (t_{k-1}, t_k];
        # the first step carries the projection of the initial velocity
        impulse = float(fx[0] * self.t_forces[0]) if fx.size else float("nan")
        impulse_window = float(np.sum(fx[early] * np.diff(np.concatenate([[0.0], self.t_forces]))[early]))
        my_max = float(np.max(np.abs(self.moment[late, 1]))) if late.any() else float("nan")
        return {
            "max_force_x_N_per_m": float(fx_late[j]) * tot / depth,
            "max_force_x_time_s": float(self.t_forces[late][j]) if late.any() else float(self.t_forces[j]),
            "max_force_x_N": float(fx_late[j]) * tot,
            "max_abs_moment_y_Nm_per_m": my_max * tot / depth,
            "max_abs_moment_y_Nm": my_max * tot,
            "start_impulse_x_Ns_per_m": impulse * tot / depth,
            "start_impulse_x_Ns": impulse * tot,
            "start_impulse_potential_theory_x_Ns_per_m": self._start_impulse_theory(),
            "start_window_impulse_x_Ns_per_m": impulse_window * tot / depth,
        }

    def _volume_summary(self) -> dict[str, float]:
        """Concrete volume change of the run and its area / volume at the start."""
        v0 = float(self.volume[0]) * self.total_factor / self.depth if self.volume.size else float("nan")  # area [m^2]
        vol_rel = self.volume / self.volume[0] - 1.0 if self.volume.size else np.array([np.nan])
        return {
            "volume_change_rel": float(vol_rel[-1]),
            "volume_change_max_rel": float(np.max(np.abs(vol_rel))),
            "area_m2": v0,
            "volume_m3": v0 * self.depth,
        }

    def _case_summary(self) -> dict[str, Any]:
        """What was run: dimension, mesh, duration, shape, rheology, loading, reference point, depth."""
        c, sec = self.case, self.case.section
        return {
            "dimension": "3d" if c.mesh.is_3d else "2d",
            "loads_are": "per unit depth x depth_m (2D section)" if self.per_unit_depth else "totals of the 3D box",
            "mesh_cells": c.mesh.n_cells,
            "mesh_cells_x": c.mesh.cells_x,
            "mesh_cells_y": c.mesh.cells_y,
            "mesh_cells_z": c.mesh.cells_z,
            "cell_size_m": [sec.width / c.mesh.cells_x, float(np.mean(c.mesh.dz))]
            + ([c.mesh.thickness / c.mesh.cells_y] if c.mesh.is_3d else []),
            "t_end_s": c.t_end,
            "shape": sec.shape,
            "rheology": c.rheology.model,
            "loading": "acceleration" if c.has_acceleration else "initial_velocity",
            "initial_velocity_m_s": c.initial_velocity,
            "moment_reference_xz_m": list(c.reference_point),
            "depth_m": self.depth,
        }

    def _box_summary(self) -> dict[str, float]:
        """The Y direction of the 3D box: loads, surface peak and first mode."""
        sec, c = self.case.section, self.case
        late = self.t_forces >= IMPULSE_WINDOW
        fit_y = self.first_mode("y")
        fy = self.force_y[late] if late.any() else self.force_y
        mean_depth = sec.area_below(sec.fill_height) / sec.width
        return {
            "observation_y_m": self.column_y.get("left_obs", float("nan")),
            "max_abs_force_y_N": float(np.max(np.abs(fy))) if fy.size else float("nan"),
            "max_abs_moment_x_Nm": float(np.max(np.abs(self.moment[late, 0]))) if late.any() else float("nan"),
            "max_abs_moment_z_Nm": float(np.max(np.abs(self.moment[late, 2]))) if late.any() else float("nan"),
            "peak_height_y_m": float(max(np.max(self.eta["front_obs"]), np.max(self.eta["back_obs"]))),
            "first_mode_y_hz": fit_y.frequency if fit_y else float("nan"),
            "first_mode_y_damping_ratio": fit_y.damping_ratio if fit_y else float("nan"),
            "first_mode_y_potential_theory_hz": analysis.potential_frequency(self.depth, mean_depth, c.gravity),
        }

    def to_xarray(self) -> xr.Dataset:
        """All series as an :class:`xarray.Dataset` (one time coordinate per sampling)."""
        names = list(self.eta)
        ds = self._series_dataset(names)
        per = "/m" if self.per_unit_depth else ""
        units = {
            "eta": "m",
            "eta_profile": "m",
            "force_x": f"N{per}",
            "force_z": f"N{per}",
            "moment_y": f"N m{per}",
            "force_x_left_wall": f"N{per}",
            "force_x_right_wall": f"N{per}",
            "area": "m^2",
            "p_left_wall": "Pa",
            "p_right_wall": "Pa",
            "t": "s",
            "t_field": "s",
            "x": "m",
        }
        if not self.per_unit_depth:
            ds = ds.rename({"area": "volume"})
            ds["force_y"] = (("t_force",), self.force_y)
            ds["moment_x"] = (("t_force",), self.moment[:, 0])
            ds["moment_z"] = (("t_force",), self.moment[:, 2])
            ds = ds.assign_coords(y_column=("column", [self.column_y[n] for n in names]))
            del units["area"]
            units.update(volume="m^3", force_y="N", moment_x="N m", moment_z="N m", y_column="m")
        for k, u in units.items():
            ds[k].attrs["units"] = u
        self._describe_variables(ds)
        ds.attrs["loads"] = (
            "per unit depth of the 2D section"
            if self.per_unit_depth
            else f"totals of the 3D box (depth {self.depth:g} m); profiles at mid-depth"
        )
        return ds

    def _series_dataset(self, names: list[str]) -> xr.Dataset:
        """The series that the 2D section and the 3D box share, each on its time coordinate;
        ``names``: the sample columns in the order of ``eta``'s columns."""
        import xarray as xr

        return xr.Dataset(
            {
                "eta": (("t", "column"), np.stack([self.eta[n] for n in names], axis=1)),
                "eta_profile": (("t_field", "x"), self.eta_profile),
                "force_x": (("t_force",), self.force[:, 0]),
                "force_z": (("t_force",), self.force[:, 1]),
                "moment_y": (("t_force",), self.moment[:, 1]),
                "force_x_left_wall": (("t_force",), self.force_left[:, 0]),
                "force_x_right_wall": (("t_force",), self.force_right[:, 0]),
                "area": (("t_volume",), self.volume),
                "p_left_wall": (("t_pressure", "z_wall"), self.p_left),
                "p_right_wall": (("t_pressure", "z_wall"), self.p_right),
            },
            coords={
                "t": self.t,
                "column": names,
                "x_column": ("column", [self.columns[n] for n in names]),
                "t_field": self.t_fields,
                "x": self.x_profile,
                "t_force": self.t_forces,
                "t_volume": self.t_volume,
                "t_pressure": self.t_pressure,
                "z_wall": self.z_pressure,
            },
        )

    def _describe_variables(self, ds: xr.Dataset) -> None:
        """Long names of the variables in ``ds``, and the units of its coordinates (the
        variables' units are set already)."""
        per_text = " per unit depth" if self.per_unit_depth else ""
        names = {
            "eta": "surface elevation above the rest level at the sample columns",
            "eta_profile": "surface elevation above the rest level across the hopper",
            "force_x": f"concrete load on the hopper along X{per_text}",
            "force_z": f"concrete load on the hopper along Z{per_text}",
            "moment_y": f"concrete moment on the hopper about Y{per_text}",
            "force_x_left_wall": f"concrete load on the left wall along X{per_text}",
            "force_x_right_wall": f"concrete load on the right wall along X{per_text}",
            "area": "concrete area of the section (volume per unit depth)", "volume": "concrete volume in the box",
            "p_left_wall": "pressure on the left wall", "p_right_wall": "pressure on the right wall",
            "force_y": "concrete load on the hopper along Y", "moment_x": "concrete moment on the hopper about X",
            "moment_z": "concrete moment on the hopper about Z",
            "t": ("time of the surface samples", "s"), "column": ("surface sample column", "1"),
            "x_column": ("x of the sample column", "m"), "y_column": ("y of the sample column", "m"),
            "t_field": ("time of the field snapshots", "s"),
            "x": ("position across the hopper", "m"), "t_force": ("time of the wall loads", "s"),
            "t_volume": ("time of the volume samples", "s"), "t_pressure": ("time of the wall pressure samples", "s"),
            "z_wall": ("height of the wall pressure probe", "m"),
        }  # fmt: skip
        for k, info in names.items():
            if k in ds.variables:
                long_name, unit = info if isinstance(info, tuple) else (info, ds[k].attrs["units"])
                ds[k].attrs.update(long_name=long_name, units=unit)


def read_result(case_dir: Path, case: SloshCase, run: RunInfo | None = None, depth: float = 1.0) -> SloshResult:
    """Read the outputs of a finished run of ``case`` in ``case_dir``."""
    m = case.mesh
    thick = 1.0 if m.is_3d else m.thickness  # 2D: per unit depth; 3D: totals of the box
    cols = case.sample_columns()
    rows = case.sample_rows()
    probes = read_table(case_dir, "surfaceProbes", ALPHA)
    t = probes[:, 0]
    data = probes[:, 1:]
    nz = m.cells_z
    eta: dict[str, np.ndarray] = {}
    columns: dict[str, float] = {}
    zf = case.section.fill_height
    for j, (name, i) in enumerate(cols.items()):
        block = data[:, j * nz : (j + 1) * nz]
        eta[name] = block @ m.dz - zf
        columns[name] = float(m.column_x(zf)[i])
    column_y = {name: float(m.y_centres[j]) for name, j in rows.items()} if m.is_3d else {}
    t_fields, alpha = read_field_series(case_dir, ALPHA)
    alpha = m.to_structured(alpha) if alpha.size else alpha  # OpenFOAM (renumbered) -> row-by-row order
    alpha = m.mid_depth(alpha) if alpha.size else alpha  # 3D: the mid-depth y row as a section
    eta_profile = m.column_heights(alpha) - zf if alpha.size else np.empty((0, m.cells_x))
    fo = read_forces(case_dir, "forces")
    fl = read_forces(case_dir, "forcesLeft")
    fr = read_forces(case_dir, "forcesRight")
    n = min(len(fo["t"]), len(fl["t"]), len(fr["t"]))
    vol = read_table(case_dir, "volume", "volFieldValue.dat")
    wp = read_table(case_dir, "wallPressure", "p")
    npw = WALL_PRESSURE_POINTS
    zs = (np.arange(npw) + 0.5) / npw * case.section.height
    sel = [0, 2]
    res = SloshResult(
        case=case,
        t=t,
        eta=eta,
        columns=columns,
        t_fields=t_fields,
        x_profile=m.column_x(zf),
        eta_profile=eta_profile,
        alpha_fields=alpha,
        t_forces=fo["t"][:n],
        force=fo["force"][:n][:, sel] / thick,
        moment=fo["moment"][:n] / thick,
        force_left=fl["force"][:n][:, sel] / thick,
        force_right=fr["force"][:n][:, sel] / thick,
        t_volume=vol[:, 0],
        volume=vol[:, 1] / thick,
        t_pressure=wp[:, 0],
        z_pressure=zs,
        p_left=wp[:, 1 : 1 + npw],
        p_right=wp[:, 1 + npw : 1 + 2 * npw],
        run=run,
        force_y=fo["force"][:n][:, 1] / thick,
        column_y=column_y,
        section_depth=depth,
    )
    if not all(np.all(np.isfinite(v)) for v in (res.force, res.volume, t)):
        raise ValueError("non-finite values in the solver output")
    if not math.isfinite(float(np.sum(eta_profile))):
        raise ValueError("non-finite phase fraction in the fields")
    return res
