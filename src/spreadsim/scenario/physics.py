"""The checks of a scenario that its schema of independent values cannot express.

Owns :func:`check_consistency`, run on every validated scenario: every number within the
magnitudes of its unit (:mod:`spreadsim.scenario.limits`), then the cross-field rules in a
fixed order (the first rule broken is reported): a beam section that can be built, a start
in the travel range, drive moves that end in it, the time tables, the vibration settings, the
hopper and the CFD, the names of the linear models' inputs and outputs
(:data:`LINEAR_INPUTS`, :data:`LINEAR_OUTPUTS`), the files named, the regularized concrete.
"""

from __future__ import annotations

from pathlib import Path

from pydantic import BaseModel

from .errors import ScenarioError
from .limits import RANGES, UNIT_FLOORS, UNIT_LIMITS, _unit
from .overrides import dotted_value
from .schema import Scenario
from .timetable import TIME_TABLES, check_time_table

__all__ = ["check_consistency", "LINEAR_INPUTS", "LINEAR_OUTPUTS", "YIELD_RATE_LIMIT"]


def check_consistency(s: Scenario) -> None:
    """Cross-field checks that a schema of independent fields cannot express (after the
    limits of each value alone), in a fixed order: the first rule broken is reported."""
    _check_magnitudes(s)
    x_min, x_max = s.travel_range
    _check_beam_section(s)
    _check_start(s, x_min, x_max)
    _check_drives(s, x_min, x_max)
    for key, spec in TIME_TABLES.items():
        check_time_table(key, dotted_value(s.to_dict(record=False), key), spec)
    _check_vibration_settings(s, x_min, x_max)
    _check_hopper_and_slosh(s)
    _check_physics(s)
    if s.simulation.output_dt > s.simulation.t_end:
        raise ScenarioError("simulation.output_dt", f"must be <= t_end = {s.simulation.t_end:g} s")
    if s.simulation.t_end / s.simulation.output_dt > 5_000_000:
        raise ScenarioError("simulation.output_dt", "more than 5e6 output samples; increase output_dt")


def _check_beam_section(s: Scenario) -> None:
    """Two beams side by side (their gauge wider than a flange), the end clearance within
    the span, and a cross-section that can be built: web inside the flange, flanges inside
    the height, rail and rack bars apart and on the top flange."""
    b = s.machine.beams
    sec = b.section
    if b.gauge <= sec.flange_width:
        raise ScenarioError(
            "machine.beams.gauge",
            f"{b.gauge:g} m would put the two cart beams into each other: the distance between their rail lines "
            f"must exceed the flange width machine.beams.section.flange_width = {sec.flange_width:g} m",
        )
    if 2.0 * b.end_clearance >= b.span:
        raise ScenarioError(
            "machine.beams.end_clearance", f"must be < span/2 = {b.span / 2:g} m (got {b.end_clearance:g})"
        )
    if sec.web_thickness >= sec.flange_width:
        raise ScenarioError(
            "machine.beams.section.web_thickness",
            f"must be < flange_width = {sec.flange_width:g} m (got {sec.web_thickness:g})",
        )
    if 2.0 * sec.flange_thickness >= sec.height:
        raise ScenarioError(
            "machine.beams.section.flange_thickness",
            f"must be < height/2 = {sec.height / 2:g} m (got {sec.flange_thickness:g})",
        )
    if abs(sec.rail_offset - sec.rack_offset) < (sec.rail_width + sec.rack_width) / 2:
        raise ScenarioError(
            "machine.beams.section.rack_offset",
            "rack bar overlaps the rail bar: |rack_offset - rail_offset| must be >= "
            f"(rail_width + rack_width)/2 = {(sec.rail_width + sec.rack_width) / 2:g} m",
        )
    for bar in ("rail", "rack"):
        offset = getattr(sec, f"{bar}_offset")
        width = getattr(sec, f"{bar}_width")
        if abs(offset) + width / 2 > sec.flange_width / 2 + 1e-12:
            raise ScenarioError(
                f"machine.beams.section.{bar}_offset",
                f"{bar} bar must sit on the top flange: |offset| + width/2 <= flange_width/2 = {sec.flange_width / 2:g} m",
            )


def _check_start(s: Scenario, x_min: float, x_max: float) -> None:
    """The initial state: trolley in its travel range ``[x_min, x_max]``, cart on the frame
    rails, a positive hanger length, a suspension stiff enough to carry the hopper."""
    if not x_min <= s.initial.x <= x_max:
        raise ScenarioError(
            "initial.x",
            f"trolley outside its travel range: must be in [{x_min:g}, {x_max:g}] m (span minus end clearance), got {s.initial.x:g}",
        )
    if not 0.0 <= s.initial.y <= s.machine.frame.rail_length:
        raise ScenarioError(
            "initial.y",
            f"cart outside the frame rails: must be in [0, {s.machine.frame.rail_length:g}] m, got {s.initial.y:g}",
        )
    if s.machine.hopper.length + s.initial.l_offset <= 0.0:
        raise ScenarioError("initial.l_offset", "initial length l must stay > 0")
    g = s.environment.gravity
    if s.machine.hopper.mass * g / s.machine.hopper.suspension_stiffness >= s.machine.hopper.length:
        raise ScenarioError(
            "machine.hopper.suspension_stiffness",
            f"too soft: static stretch m g / k must be < length (needs > {s.machine.hopper.mass * g / s.machine.hopper.length:.4g} N/m)",
        )


def _check_drives(s: Scenario, x_min: float, x_max: float) -> None:
    """Each drive's move ends in its travel range (the trolley's ``[x_min, x_max]``, the
    cart's frame rails); a force pulse ends after it starts."""
    for axis, start, lo, hi in (("x", s.initial.x, x_min, x_max), ("y", s.initial.y, 0.0, s.machine.frame.rail_length)):
        d = getattr(s.drive, axis)
        if d.mode == "velocity" and not lo <= start + d.distance <= hi:
            raise ScenarioError(
                f"drive.{axis}.distance",
                f"move ends outside the travel range [{lo:g}, {hi:g}] m: start {start:g} + distance {d.distance:g}",
            )
        if d.mode == "force" and d.force_end <= d.force_start:
            raise ScenarioError(f"drive.{axis}.force_end", f"must be > force_start = {d.force_start:g} s")


def _check_vibration_settings(s: Scenario, x_min: float, x_max: float) -> None:
    """The vibration analysis: an increasing frequency band, fill fractions, a trolley
    position in the travel range ``[x_min, x_max]``."""
    vib = s.vibration
    if vib.f_max <= vib.f_min:
        raise ScenarioError("vibration.f_max", f"must be > f_min = {vib.f_min:g} Hz")
    if any(not 0.0 <= f <= 1.0 for f in vib.fill_levels):
        raise ScenarioError("vibration.fill_levels", "fractions of the fill must be in [0, 1]")
    if vib.trolley_position is not None and not x_min <= vib.trolley_position <= x_max:
        raise ScenarioError(
            "vibration.trolley_position",
            f"must be in the travel range [{x_min:g}, {x_max:g}] m, got {vib.trolley_position:g}",
        )


def _check_hopper_and_slosh(s: Scenario) -> None:
    """The hopper's geometry (fill below the walls, a funnel inside the hopper) and the
    CFD's intervals and observation sections within it."""
    geo = s.machine.hopper.geometry
    if geo.fill_height >= geo.height:
        raise ScenarioError("machine.hopper.geometry.fill_height", f"must be < wall height {geo.height:g} m")
    if geo.shape == "funnel":
        if geo.outlet_width >= geo.width:
            raise ScenarioError("machine.hopper.geometry.outlet_width", f"must be < width {geo.width:g} m")
        if geo.funnel_height >= geo.height:
            raise ScenarioError("machine.hopper.geometry.funnel_height", f"must be < height {geo.height:g} m")
    sl = s.slosh
    if sl.write_interval > sl.t_end:
        raise ScenarioError("slosh.write_interval", f"must be <= t_end = {sl.t_end:g} s")
    if sl.sample_interval > sl.write_interval:
        raise ScenarioError("slosh.sample_interval", f"must be <= write_interval = {sl.write_interval:g} s")
    if 2.0 * sl.observation_offset >= geo.width:
        raise ScenarioError("slosh.observation_offset", f"must be < width/2 = {geo.width / 2:g} m")


def _check_magnitudes(section: BaseModel, prefix: str = "") -> None:
    """Every number within :data:`UNIT_LIMITS` / :data:`UNIT_FLOORS` of its unit and
    :data:`RANGES`."""
    for name, field in type(section).model_fields.items():
        key = f"{prefix}{name}"
        value = object.__getattribute__(section, name)
        if isinstance(value, BaseModel):
            _check_magnitudes(value, key + ".")
            continue
        if key in RANGES:
            lo, hi = RANGES[key]
            if not lo <= value <= hi:
                raise ScenarioError(key, f"{value:g} is outside the range that makes sense, [{lo:g}, {hi:g}]")
        unit = _unit(field.description)
        if unit is None or isinstance(value, bool) or not isinstance(value, (int, float)):
            continue
        limit = UNIT_LIMITS[unit]
        if abs(value) > limit:
            u = "" if unit == "-" else f" {unit}"
            raise ScenarioError(key, f"{value:g}{u} is beyond any machine of this kind (|value| <= {limit:g}{u})")
        floor = UNIT_FLOORS.get(unit)
        positive = any(getattr(m, "gt", None) == 0.0 for m in field.metadata)
        if floor is not None and positive and value < floor:
            raise ScenarioError(key, f"{value:g} {unit} is too small to be physical (>= {floor:g} {unit})")


#: multibody model each offer a subset; the analysis says which one lacks a name).
LINEAR_INPUTS = ("f_x", "f_y", "F_hx", "F_hy", "F_hz", "r_left", "r_right", "ground_z")
LINEAR_OUTPUTS = (
    "hopper_x",
    "hopper_vx",
    "hopper_ax",
    "hopper_y",
    "hopper_vy",
    "hopper_ay",
    "hopper_z",
    "hopper_vz",
    "hopper_az",
    "theta_x",
    "theta_y",
    "deflection_left",
    "deflection_right",
    "deflection_at_trolley",
    "trolley_x",
    "trolley_z",
    "trolley_vz",
    "trolley_az",
)


def _check_physics(s: Scenario) -> None:
    """Cross-field rules of the concrete, and names and files that must exist. (The
    sloshing mass against the hopper mass is checked where a slosh model is coupled:
    the analytic models take any hopper mass.)"""

    vib = s.vibration
    for key, value, names in (
        ("vibration.frf_input", vib.frf_input, LINEAR_INPUTS),
        ("vibration.frf_output", vib.frf_output, LINEAR_OUTPUTS),
        ("vibration.psd_output", vib.psd_output, LINEAR_OUTPUTS),
    ):
        if value not in names:
            raise ScenarioError(key, f"{value!r} is no input/output of the linear models; accepted: {', '.join(names)}")
    if s.multibody.modal_file and not Path(s.multibody.modal_file).expanduser().is_file():
        raise ScenarioError("multibody.modal_file", f"{s.multibody.modal_file} does not exist")

    c = s.concrete
    if c.rheology != "newtonian":
        cap = c.density * c.viscosity_cap  # the regularization's largest dynamic viscosity [Pa s]
        if cap <= c.viscosity:
            raise ScenarioError(
                "concrete.viscosity_cap",
                f"the cap rho nu0 = {cap:g} Pa s must exceed the plastic viscosity {c.viscosity:g} Pa s",
            )
        # below the shear rate tau0 / (rho nu0 - mu) the regularized concrete creeps as a fluid of the cap's
        # viscosity instead of standing: it must be far below the rates of sloshing (~1/s)
        critical = c.yield_stress / (cap - c.viscosity)
        if critical > YIELD_RATE_LIMIT:
            raise ScenarioError(
                "concrete.yield_stress",
                f"{c.yield_stress:g} Pa is beyond the reach of the viscosity cap: concrete "
                f"sheared slower than {critical:.3g} 1/s would flow as a {cap:g} Pa s fluid; raise "
                f"concrete.viscosity_cap above {c.yield_stress / YIELD_RATE_LIMIT / c.density + c.viscosity / c.density:.3g} m^2/s "
                "or lower the yield stress",
            )


#: Largest shear rate [1/s] below which the regularized Bingham concrete may creep
#: instead of standing (the sloshing's own rates are of order 1/s).
YIELD_RATE_LIMIT = 10.0
