"""Motion planning of one axis: the scenario's move under each profile (the plain
trapezoid and the input shapers, designed by :mod:`spreadsim.machine.shaping`), evaluated
on the models, for ``spreadsim plan``."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from spreadsim.motion.shapers import SHAPERS, residual_ratio
from spreadsim.scenario import Scenario, ScenarioError, with_values

__all__ = ["PROFILES", "CHECKS", "ProfileResult", "plan_moves", "sensitivity", "fill_sensitivity"]

#: Profiles ``spreadsim plan`` compares: the plain move and each shaper.
PROFILES = ("trapezoid", *SHAPERS)

#: Models a profile is checked on.
CHECKS = ("flex7", "multibody", "slosh")


@dataclass
class ProfileResult:
    """One profile on the models: summary row, and the flex7 time series for figures."""

    name: str
    row: dict[str, Any]
    series: dict[str, np.ndarray] = field(default_factory=dict)


def _profile_scenario(scenario: Scenario, axis: str, profile: str) -> Scenario:
    return with_values(scenario, {f"drive.{axis}.shaper": "none" if profile == "trapezoid" else profile})


def _residual_after(t: np.ndarray, y: np.ndarray, t_end_move: float) -> float:
    after = t >= t_end_move
    return float(np.abs(y[after]).max()) if after.any() else float("nan")


def plan_moves(
    scenario: Scenario,
    axis: str = "x",
    profiles: Sequence[str] = PROFILES,
    checks: Sequence[str] = ("flex7",),
    folder: Path | None = None,
    say: Callable[[str], None] = lambda _m: None,
    modal_file: Path | None = None,
) -> list[ProfileResult]:
    """Evaluate each profile of the scenario's move along ``axis`` on the ``checks`` models.

    Every row holds ``profile`` (= ``name``), ``shaper_impulses``, ``move_time_s`` (start to
    the last change of the command), ``peak_jerk_m_s3`` (None without ``j_max``: the
    acceleration steps), ``residual_sway_rad`` / ``residual_sway_m`` (flex7's), and per model
    ``<model>_residual_sway_rad`` (largest sway after the move), ``<model>_residual_sway_m``
    (hopper centroid) and ``<model>_peak_drive_force_N``; the CFD gives ``slosh_residual_height_m`` (largest
    surface elevation at the walls after the move). ``folder`` holds the runs that write
    files (the CFD cases); ``modal_file``: the beam modal file of the multibody model's
    flexible beams (``multibody.modal_file`` or the beam stage's, :func:`~spreadsim.machine.beams.modal_file_path`).
    """
    from spreadsim.lagrange.simulation import check_move_ends
    from spreadsim.motion.moves import move_duration
    from spreadsim.motion.shapers import UNSHAPED

    from .shaping import drive_shaper

    d = getattr(scenario.drive, axis)
    _check_plan_request(d, axis, profiles, checks)
    check_move_ends(scenario, {"x": UNSHAPED, "y": UNSHAPED}, axes=(axis,))  # the plain move; shapers lengthen it
    sway = "theta_x" if axis == "x" else "theta_y"
    length = scenario.machine.hopper.length
    flex = None
    out: list[ProfileResult] = []
    for p in profiles:
        sc = _profile_scenario(scenario, axis, p)
        shaper = drive_shaper(sc, axis)
        end = d.start_time + move_duration(getattr(sc.drive, axis), shaper)  # this axis' move, not the other's
        row: dict[str, Any] = {
            "profile": p,
            "name": p,
            "shaper_impulses": len(shaper.times),
            "move_time_s": end - d.start_time,
            "peak_jerk_m_s3": _peak_jerk(getattr(sc.drive, axis), shaper),
        }
        res = ProfileResult(p, row)
        if "flex7" in checks:
            say(f"{p}: flex7")
            res.series = _check_on_flex7(sc, axis, sway, length, end, row)
        if "multibody" in checks:
            say(f"{p}: multibody")
            flex = _check_on_multibody(sc, sway, length, end, row, flex, modal_file)
        if "slosh" in checks:
            say(f"{p}: slosh CFD")
            _check_on_slosh(sc, p, end, row, folder)
        out.append(res)
    _compare_with_trapezoid(out)
    return out


def _check_plan_request(d: Any, axis: str, profiles: Sequence[str], checks: Sequence[str]) -> None:
    """Refuse a plan of an axis without a move, and unknown profiles or models."""
    if d.mode != "velocity" or d.distance == 0.0:
        raise ScenarioError(
            f"drive.{axis}.mode", "spreadsim plan shapes a move: the axis needs mode = 'velocity' and a distance"
        )
    for p in profiles:
        if p not in PROFILES:
            raise ScenarioError("--profiles", f"unknown profile {p!r}; accepted: {', '.join(PROFILES)}")
    for c in checks:
        if c not in CHECKS:
            raise ScenarioError("--check", f"unknown model {c!r}; accepted: {', '.join(CHECKS)}")


def _check_on_flex7(
    sc: Scenario, axis: str, sway: str, length: float, end: float, row: dict[str, Any]
) -> dict[str, np.ndarray]:
    """Run the profile's scenario ``sc`` on flex7 until 10 s after the move's ``end``; add its
    residual sway (angle ``sway``; hopper centroid at ``length``) and peak drive force to
    ``row`` and return the series the figures draw."""
    from .models import simulate

    r = simulate("flex7", with_values(sc, {"simulation.t_end": max(sc.simulation.t_end, end + 10.0)}))
    ds = r.dataset
    t = ds["t"].values
    th = _residual_after(t, ds[sway].values, end)
    row.update(
        {
            "flex7_residual_sway_rad": th,
            "flex7_residual_sway_m": length * math.sin(th),
            "flex7_peak_drive_force_N": float(np.abs(ds[f"f_{axis}"].values).max()),
            "residual_sway_rad": th,
            "residual_sway_m": length * math.sin(th),
        }
    )
    return {"t": t, "speed": ds[f"{axis}_dot"].values, "sway": ds[sway].values}


def _check_on_multibody(
    sc: Scenario,
    sway: str,
    length: float,
    end: float,
    row: dict[str, Any],
    flex: Any,
    modal_file: Path | None,
) -> Any:
    """Run ``sc`` on the multibody model until 10 s after the move's ``end`` and add its
    residual sway (angle ``sway``; hopper centroid at ``length``) to ``row``.

    ``flex``: the flexible beams of an earlier profile, or None when not built yet (then
    they are built once, from ``modal_file``, for the profiles that follow); returns them.
    """
    from .beams import beams_for
    from .models import simulate_multibody

    if flex is None and sc.multibody.beams == "flexible":
        flex = beams_for(sc, modal_file)
    r = simulate_multibody(with_values(sc, {"simulation.t_end": max(sc.simulation.t_end, end + 10.0)}), flex)
    ds = r.dataset
    th = _residual_after(ds["t"].values, ds[sway].values, end)
    row.update({"multibody_residual_sway_rad": th, "multibody_residual_sway_m": length * math.sin(th)})
    return flex


def _check_on_slosh(sc: Scenario, p: str, end: float, row: dict[str, Any], folder: Path | None) -> None:
    """Run the CFD case of profile ``p`` (its acceleration until 4 s after the move's
    ``end``) in ``folder``/slosh_<p> and add the residual and peak surface height to ``row``."""
    import xarray as xr

    from spreadsim.slosh.folder import run_case

    from .slosh_case import slosh_case

    cfd = with_values(sc, {"slosh.loading": "acceleration", "slosh.acceleration_table": [], "slosh.t_end": end + 4.0})
    case_dir = Path(folder or ".") / f"slosh_{p}"
    summary = run_case(
        slosh_case(cfd, fast=False),
        case_dir,
        depth=cfd.machine.hopper.geometry.depth,
        vtk=False,
        max_volume_change=cfd.slosh.max_volume_change,
    )
    with xr.open_dataset(case_dir / "slosh.nc", engine="h5netcdf") as ds:
        eta = ds["eta"].values  # (t, column): surface elevation above rest at the walls and observation sections
        row["slosh_residual_height_m"] = _residual_after(ds["t"].values, np.abs(eta).max(axis=1), end)
    row["slosh_peak_height_m"] = summary["peak_height_m"]


def _compare_with_trapezoid(out: list[ProfileResult]) -> None:
    """Add to every row its residuals and move time relative to the plain trapezoid's
    (``<name>_vs_trapezoid``), when the trapezoid is the first profile."""
    base = out[0].row if out and out[0].name == "trapezoid" else None
    for res in out:
        if base is not None:
            for key in [k for k in res.row if k.endswith("residual_sway_rad") or k == "slosh_residual_height_m"]:
                res.row[key.replace("_rad", "").replace("_m", "") + "_vs_trapezoid"] = (
                    res.row[key] / base[key] if base[key] else float("nan")
                )
            res.row["move_time_vs_trapezoid"] = res.row["move_time_s"] / base["move_time_s"]


def _peak_jerk(d: Any, shaper: Any) -> float | None:
    """Largest jerk of the shaped command [m/s^3]; None for acceleration steps (``j_max`` 0:
    the jerk is unbounded)."""
    from spreadsim.motion.profile import jerk_time, shaped_move

    t_jerk = jerk_time(d.a_max, d.j_max)
    if t_jerk <= 0.0:
        return None
    times, amps = shaper.arrays()
    t = np.linspace(0.0, shaper.duration + 2.0 * d.v_max / d.a_max + abs(d.distance) / d.v_max + t_jerk, 20001)
    a = np.array([shaped_move(x, d.distance, d.v_max, d.a_max, times, amps, t_jerk)[2] for x in t])
    return float(np.abs(np.diff(a) / np.diff(t)).max())


def sensitivity(scenario: Scenario, axis: str, profiles: Sequence[str], ratios: np.ndarray) -> dict[str, np.ndarray]:
    """Residual vibration of each profile's shaper against ``f / f_design`` (the classic
    sensitivity curve, Singer & Seering 1990), at the design mode's damping."""
    from .shaping import design_modes, drive_shaper

    out = {}
    for p in profiles:
        sc = _profile_scenario(scenario, axis, p)
        _mode, f_d, zeta = design_modes(sc, axis)[0]
        out[p] = residual_ratio(drive_shaper(sc, axis), ratios * f_d, zeta)
    return out


def fill_sensitivity(
    scenario: Scenario, axis: str, profiles: Sequence[str], fills: Sequence[float]
) -> dict[str, np.ndarray]:
    """Residual of each profile (designed at the scenario's fill) on the sway mode at other
    fill levels (the hopper mass of each fill; the linear rigid5 model)."""
    from spreadsim.hopper import hopper_mass_at_fill

    from .shaping import design_modes, drive_shaper

    out = {}
    for p in profiles:
        sc = _profile_scenario(scenario, axis, p)
        shaper = drive_shaper(sc, axis)
        values = []
        for fill in fills:
            other = with_values(
                sc, {"machine.hopper.mass": hopper_mass_at_fill(sc, fill), f"drive.{axis}.shaper_frequency": 0.0}
            )
            _mode, f, zeta = design_modes(other, axis)[0]
            values.append(float(residual_ratio(shaper, f, zeta)))
        out[p] = np.array(values)
    return out
