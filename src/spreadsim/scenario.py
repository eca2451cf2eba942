"""Scenario files: schema, TOML loading, ``--set`` overrides and validation.

A scenario describes one machine and one job in SI units (angles in radians).
It is validated into a frozen, typed tree of pydantic models; unknown keys, wrong
types, non-finite numbers and physically impossible values are rejected with a
:class:`ScenarioError` that names the dotted key and what is accepted.

The defaults are the paper's spreader (Zhang et al. 2021) completed with assumed
values; ``docs/scenario.md`` lists every assumed value and the reason for it.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError

from . import dependencies

__all__ = [
    "Scenario",
    "ScenarioError",
    "load_scenario",
    "parse_scenario",
    "default_scenario_text",
    "apply_overrides",
    "scenario_hash",
    "dotted_value",
    "set_dotted",
    "with_values",
    "TimeTable",
    "TIME_TABLES",
    "check_time_table",
]


class ScenarioError(ValueError):
    """Invalid scenario input; ``key`` is the dotted key at fault (or ``""``)."""

    def __init__(self, key: str, message: str) -> None:
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}" if key else message)


class _Section(BaseModel):
    """A frozen table of the scenario that reports every value read from it.

    While :func:`spreadsim.dependencies.recording` is active, reading a field records its
    dotted key (``machine.beams.span``); :meth:`model_dump` records the whole table. A
    table learns its dotted key from the parent it is read through (the root
    :class:`Scenario` is ``""``); a table that sits at two keys (a shared default) is
    recorded as a whole at the second key, which is safe.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    def __getattribute__(self, name: str) -> Any:
        value = object.__getattribute__(self, name)
        if dependencies._ACTIVE is None or name.startswith("_") or name not in type(self).__pydantic_fields__:
            return value
        path = _path_of(self)
        if path is None or (path == "" and name in _LABELS):  # a table built on its own; a label, no input
            return value
        key = f"{path}.{name}" if path else name
        if isinstance(value, _Section):
            private = object.__getattribute__(value, "__pydantic_private__")
            known = private.get("_key")
            if known is None:
                private["_key"] = key
            elif known != key:
                dependencies.record_key(key)
        else:
            dependencies.record_key(key)
        return value

    _key: str | None = PrivateAttr(default=None)  # dotted key of this table in its scenario

    def model_dump(self, *args: Any, **kwargs: Any) -> dict[str, Any]:
        path = _path_of(self)
        if path:
            dependencies.record_key(path)
        elif path == "":
            dependencies.record_keys(set(type(self).__pydantic_fields__) - _LABELS)
        return super().model_dump(*args, **kwargs)


#: Scenario fields that label results but change none: not recorded as reads (a renamed
#: scenario reuses its results; the chain's own summary and report carry the new name).
_LABELS = frozenset({"name", "description"})


def _path_of(section: _Section) -> str | None:
    if isinstance(section, Scenario):
        return ""
    private = object.__getattribute__(section, "__pydantic_private__")
    return private.get("_key") if private else None


PositiveFloat = Field(gt=0.0)


# --------------------------------------------------------------------------- machine
class Material(_Section):
    """Linear-elastic isotropic material (default Q235 steel, paper §8)."""

    E: float = Field(212e9, gt=0.0, description="Young's modulus [Pa]")
    nu: float = Field(0.28, gt=-1.0, lt=0.5, description="Poisson's ratio [-]")
    rho: float = Field(7850.0, gt=0.0, description="density [kg/m^3]")
    yield_strength: float = Field(235e6, gt=0.0, description="yield strength [Pa]")


class Section(_Section):
    """Cart-beam cross-section: welded doubly symmetric I-beam with a guide-rail bar
    and a (smeared) gear-rack bar on the top flange. All dimensions in metres."""

    height: float = Field(0.50, gt=0.0, description="overall I-beam height (flange outer faces) [m]")
    flange_width: float = Field(0.25, gt=0.0, description="flange width [m]")
    flange_thickness: float = Field(0.020, gt=0.0, description="flange thickness [m]")
    web_thickness: float = Field(0.010, gt=0.0, description="web thickness [m]")
    rail_width: float = Field(0.050, gt=0.0, description="guide-rail bar width [m]")
    rail_height: float = Field(0.040, gt=0.0, description="guide-rail bar height [m]")
    rail_offset: float = Field(0.0, description="rail centre line offset from web plane [m]")
    rack_width: float = Field(0.030, gt=0.0, description="rack bar width [m]")
    rack_height: float = Field(0.050, gt=0.0, description="equivalent (smeared-teeth) rack bar height [m]")
    rack_offset: float = Field(0.090, description="rack centre line offset from web plane [m]")


class BeamMesh(_Section):
    """Hexahedral mesh density of one beam (FE stage)."""

    elements_along: int = Field(80, ge=2, le=5000, description="hexahedra along the span [-]")
    flange_elements_width: int = Field(6, ge=1, le=200, description="hexahedra across the flange width [-]")
    web_elements_height: int = Field(8, ge=1, le=200, description="hexahedra over the web height [-]")
    thickness_elements: int = Field(1, ge=1, le=20, description="hexahedra through plate thickness [-]")


class Beams(_Section):
    """The cart's two flexible beams along X, on which the trolley runs."""

    span: float = Field(8.0, gt=0.0, description="support-to-support span r [m]")
    gauge: float = Field(2.0, gt=0.0, description="distance between the two beams' rail lines [m]")
    end_clearance: float = Field(0.5, gt=0.0, description="closest allowed wheel distance to a support [m]")
    damping_ratio: float = Field(0.02, ge=0.0, lt=1.0, description="damping ratio of the beam-bounce contact [-]")
    support: Literal["simply_supported", "clamped", "free_free"] = Field(
        "simply_supported", description="beam-end support of the FE modal analysis"
    )
    tie: Literal["rbe3", "rbe2"] = Field(
        "rbe3", description="end-face tie of the interface nodes: rbe3 distributing (warping free) or rbe2 rigid"
    )
    n_modes: int = Field(20, ge=1, le=200, description="modes computed by the FE stage [-]")
    cb_modes: int = Field(30, ge=0, le=500, description="fixed-interface modes kept by the Craig-Bampton reduction [-]")
    interface_stations: int = Field(
        17,
        ge=2,
        le=1000,
        description="rail-line interface nodes of the reduction (equally spaced between the supports, ends excluded) [-]",
    )
    interface_mass: float = Field(0.0, ge=0.0, description="point mass on each end interface node (mass21) [kg]")
    interface_inertia: float = Field(
        0.0, ge=0.0, description="rotary inertia about each axis on each end interface node [kg m^2]"
    )
    material: Material = Material()
    section: Section = Section()
    mesh: BeamMesh = BeamMesh()


class Trolley(_Section):
    mass: float = Field(2000.0, gt=0.0, description="trolley mass M [kg]")
    roll_inertia: float = Field(
        800.0, gt=0.0, description="trolley roll inertia J about X through its centroid [kg m^2]"
    )
    suspension_offset: float = Field(
        0.4, ge=0.0, description="depth h of the hopper suspension point below the trolley centroid [m]"
    )


class HopperGeometry(_Section):
    """Inner geometry of the dispersing device (slosh stage)."""

    shape: Literal["rectangular", "funnel"] = Field("rectangular", description="cross-section in the XZ plane")
    width: float = Field(1.6, gt=0.0, description="inner width along X (travel direction) [m]")
    depth: float = Field(2.4, gt=0.0, description="inner length along Y [m]")
    height: float = Field(1.2, gt=0.0, description="wall height [m]")
    fill_height: float = Field(0.6, gt=0.0, description="concrete fill height at rest [m]")
    outlet_width: float = Field(0.4, gt=0.0, description="funnel outlet width at the bottom [m]")
    funnel_height: float = Field(0.4, gt=0.0, description="height of the sloped funnel walls [m]")


class Hopper(_Section):
    mass: float = Field(7000.0, gt=0.0, description="loaded dispersing-device mass m [kg]")
    length: float = Field(1.2, gt=0.0, description="static length l, suspension point -> hopper centroid [m]")
    suspension_stiffness: float = Field(5.0e6, gt=0.0, description="axial stiffness of the suspension along l [N/m]")
    geometry: HopperGeometry = HopperGeometry()


class Damping(_Section):
    x: float = Field(500.0, ge=0.0, description="B_x, viscous resistance of trolley travel [N s/m]")
    y: float = Field(800.0, ge=0.0, description="B_y, viscous resistance of cart travel [N s/m]")
    l: float = Field(1.9e4, ge=0.0, description="B_l, damping of the suspension along l [N s/m]")


class Cart(_Section):
    mass: float = Field(0.0, ge=0.0, description="cart mass moving in Y, 0 as the paper assumes [kg]")


class Frame(_Section):
    rail_length: float = Field(
        30.0, gt=0.0, description="length of the frame rails along Y (cart travel 0..rail_length) [m]"
    )


class Machine(_Section):
    trolley: Trolley = Trolley()
    hopper: Hopper = Hopper()
    damping: Damping = Damping()
    beams: Beams = Beams()
    cart: Cart = Cart()
    frame: Frame = Frame()


# --------------------------------------------------------------------------- materials
class Concrete(_Section):
    density: float = Field(2400.0, gt=0.0, description="fresh concrete density [kg/m^3]")
    viscosity: float = Field(20.0, gt=0.0, description="(plastic) dynamic viscosity [Pa s]")
    rheology: Literal["newtonian", "bingham", "herschel_bulkley"] = Field("newtonian")
    yield_stress: float = Field(0.0, ge=0.0, description="yield stress tau0 [Pa]")
    flow_index: float = Field(1.0, gt=0.0, description="Herschel-Bulkley flow index n [-]")
    viscosity_cap: float = Field(0.05, gt=0.0, description="regularization cap of kinematic viscosity nu0 [m^2/s]")


# --------------------------------------------------------------------------- slosh CFD
class Slosh(_Section):
    """Free-surface CFD of the concrete in the hopper (OpenFOAM interFoam, 2D XZ section or 3D box)."""

    dimension: Literal["2d", "3d"] = Field(
        "2d", description="2D XZ cross-section (one cell thick) or the 3D box of the rectangular hopper (slow)"
    )
    loading: Literal["initial_velocity", "acceleration", "simulation"] = Field(
        "initial_velocity",
        description="paper's relative method, a prescribed hopper acceleration, or the swaying hopper of a rigid5 simulation",
    )
    initial_velocity: float = Field(
        -0.4, description="concrete velocity in X at t = 0 in the hopper frame [m/s] [paper]"
    )
    acceleration_table: list[list[float]] = Field(
        default_factory=list,
        description="[[t, a_x, a_z], ...] hopper acceleration; empty: the trapezoidal move of drive.x [s, m/s^2]",
    )
    acceleration_table_y: list[list[float]] = Field(
        default_factory=list,
        description=(
            "[[t, a_y], ...] hopper acceleration along Y (3D box only); "
            "empty: the move of drive.y in velocity mode, else none [s, m/s^2]"
        ),
    )
    cells_x: int = Field(120, ge=4, le=2000, description="cells across the width [-]")
    cells_z: int = Field(80, ge=4, le=2000, description="cells over the wall height [-]")
    cells_y: int = Field(0, ge=0, le=2000, description="cells over the hopper depth (3D box); 0: the X cell size [-]")
    t_end: float = Field(4.0, gt=0.0, le=1e4, description="simulated time [s] [paper: 4 s]")
    write_interval: float = Field(0.05, gt=0.0, description="interval of field snapshots [s]")
    sample_interval: float = Field(0.005, gt=0.0, description="interval of surface and wall-pressure samples [s]")
    max_courant: float = Field(0.5, gt=0.0, le=5.0, description="maximum Courant number of the adaptive time step [-]")
    max_time_step: float = Field(0.002, gt=0.0, le=0.05, description="upper limit of the adaptive time step [s]")
    observation_offset: float = Field(
        0.05, gt=0.0, description="distance of the observation sections from the walls [m]"
    )
    wall: Literal["no_slip", "slip"] = Field("no_slip", description="velocity condition on the hopper walls")
    n_procs: int = Field(0, ge=0, le=64, description="MPI ranks; 0 chooses 1 or 2 from the mesh size and cores [-]")
    air_density: float = Field(1.2, gt=0.0, description="air density [kg/m^3]")
    air_viscosity: float = Field(1.5e-5, gt=0.0, description="air kinematic viscosity [m^2/s]")
    surface_tension: float = Field(0.0, ge=0.0, description="concrete-air surface tension [N/m]")
    max_volume_change: float = Field(
        0.01,
        gt=0.0,
        le=1.0,
        description="largest relative change of the concrete volume a CFD run may show and count as a result [-]",
    )
    rom_modes: int = Field(
        3, ge=1, le=50, description="slosh modes per horizontal axis of the equivalent spring-mass model [-]"
    )
    rom_damping_ratio: float = Field(
        0.056,
        ge=0.0,
        lt=1.0,
        description="damping ratio of the equivalent model's modes, fitted to the paper-case CFD [-]",
    )


# --------------------------------------------------------------------------- job
class Initial(_Section):
    x: float = Field(1.0, description="trolley position along the beams, from the left support [m]")
    y: float = Field(5.0, description="cart position along the frame rails [m]")
    theta_x: float = Field(0.0, ge=-1.5, le=1.5, description="sway angle in the XZ plane [rad]")
    theta_y: float = Field(0.0, ge=-1.5, le=1.5, description="sway angle out of the XZ plane [rad]")
    x_dot: float = Field(0.0, description="trolley speed [m/s]")
    y_dot: float = Field(0.0, description="cart speed [m/s]")
    theta_x_dot: float = Field(0.0, description="[rad/s]")
    theta_y_dot: float = Field(0.0, description="[rad/s]")
    l_offset: float = Field(0.0, description="initial l minus its static value [m]")
    settle: bool = Field(True, description="start beams and suspension in static equilibrium")


class Drive(_Section):
    """Drive of one axis: ``free`` (no force), ``force`` (constant/step/table) or
    ``velocity`` (trapezoidal speed profile tracked by a servo speed controller)."""

    mode: Literal["free", "force", "velocity"] = "velocity"
    # force mode
    force: float = Field(0.0, description="force level in force mode [N]")
    force_start: float = Field(0.0, ge=0.0, description="force switched on at [s]")
    force_end: float = Field(1e9, gt=0.0, description="force switched off at [s]")
    force_table: list[list[float]] = Field(
        default_factory=list, description="[[t, f], ...] linear interpolation, overrides force [s, N]"
    )
    # velocity mode
    distance: float = Field(4.0, description="signed travel distance of the move [m]")
    v_max: float = Field(0.4, gt=0.0, description="maximum speed of the move [m/s]")
    a_max: float = Field(0.4, gt=0.0, description="maximum acceleration of the move [m/s^2]")
    start_time: float = Field(0.5, ge=0.0, description="move starts at [s]")
    bandwidth: float = Field(2.0, gt=0.0, description="closed-loop bandwidth of the speed/position controller [Hz]")
    force_limit: float = Field(5.0e4, gt=0.0, description="drive force saturation [N]")
    j_max: float = Field(
        0.0,
        ge=0.0,
        description="jerk limit of the move (an S-curve: acceleration ramps of a_max / j_max); 0 = none [m/s^3]",
    )
    # input shaping of the move (spreadsim.motion)
    shaper: Literal["none", "zv", "zvd", "ei", "optimal"] = Field(
        "none",
        description=(
            "input shaper convolved with the move: zv / zvd (Singer & Seering 1990), ei (Singhose et al. 1994), "
            "optimal (the shortest shaper within shaper_tolerance over the band of the vibration.fill_levels); "
            "none = the plain trapezoid"
        ),
    )
    shaper_tolerance: float = Field(
        0.05,
        gt=0.0,
        lt=1.0,
        description="residual vibration allowed by the ei and optimal shapers, a fraction of the unshaped move's [-]",
    )
    shaper_frequency: float = Field(
        0.0,
        ge=0.0,
        description="design frequency of the shaper's first mode; 0 = from the linear model (the hopper's sway, the first slosh mode) [Hz]",
    )
    shaper_damping: float | None = Field(
        None, ge=0.0, lt=1.0, description="design damping ratio of the first mode; unset = from the same model [-]"
    )
    shaper_modes: list[Literal["sway", "slosh"]] = Field(
        default_factory=lambda: ["sway"],
        description=(
            "modes the shaper cancels (shapers convolved): "
            "the hopper's sway along this axis and/or the concrete's first slosh mode"
        ),
    )


class Drives(_Section):
    x: Drive = Drive()
    y: Drive = Drive(mode="free", distance=0.0)


class Multibody(_Section):
    """Flexible multibody model (exudyn, paper §8): contacts, drive lines and solver."""

    beams: Literal["flexible", "rigid"] = Field(
        "flexible", description="cart beams from the modal file or one rigid cart body"
    )
    beam_formulation: Literal["modal", "ffrf"] = Field(
        "modal",
        description=(
            "flexible beams as linear modal superelements in the cart frame (constant inertia) "
            "or as floating-frame (FFRF) bodies, the reference"
        ),
    )
    hanger: Literal["spring", "rigid"] = Field(
        "spring", description="hopper hanger: axial spring-damper or distance constraint"
    )
    modal_file: str = Field("", description="modal file of one cart beam; empty: run the beam FE stage")
    beam_modes: int = Field(
        10,
        ge=0,
        le=1000,
        description="normal modes of each supported beam kept in the multibody model, 0 = the modal file's whole Craig-Bampton basis [-]",
    )
    beam_static_correction: Literal["", "z", "yz", "xyz"] = Field(
        "yz",
        description=(
            "rail-station load directions whose residual static deflections augment the kept beam modes "
            "('' = plain modal truncation)"
        ),
    )
    beam_static_tolerance: float = Field(
        0.01,
        ge=0.0,
        lt=1.0,
        description="static compliance at every rail station within this fraction of the full basis; 0 = all residual shapes (exact) [-]",
    )
    wheelbase: float = Field(1.2, gt=0.0, description="trolley wheel spacing along X [m]")
    trolley_wheel_radius: float = Field(0.2, gt=0.0, description="trolley wheel radius (solid steel disc) [m]")
    trolley_wheel_width: float = Field(
        0.06, ge=0.0, description="trolley wheel width; 0 = massless wheels without spin inertia [m]"
    )
    contact_stiffness: float = Field(2.0e9, gt=0.0, description="wheel-rail normal contact stiffness per wheel [N/m]")
    contact_damping: float = Field(2.0e5, ge=0.0, description="wheel-rail normal contact damping per wheel [N s/m]")
    lateral_stiffness: float = Field(
        2.0e8, gt=0.0, description="wheel flange lateral guidance stiffness per wheel [N/m]"
    )
    lateral_damping: float = Field(2.0e4, ge=0.0, description="wheel flange lateral guidance damping per wheel [N s/m]")
    unilateral_contact: bool = Field(
        True,
        description="wheel-rail normal contact acts in compression only (lift-off simulated); false: a bilateral spring",
    )
    motor_inertia: float = Field(0.01, gt=0.0, description="servo motor rotor inertia [kg m^2]")
    gear_ratio: float = Field(10.0, gt=0.0, description="gearbox ratio motor speed / pinion speed [-]")
    pinion_radius: float = Field(0.08, gt=0.0, description="pitch radius of the pinion on the rack [m]")
    pinion_inertia: float = Field(0.05, ge=0.0, description="inertia of gear shaft and pinion [kg m^2]")
    mesh_stiffness: float = Field(5.0e8, gt=0.0, description="gear-rack mesh stiffness along the rack [N/m]")
    mesh_damping: float = Field(2.0e4, ge=0.0, description="gear-rack mesh damping along the rack [N s/m]")
    backlash: float = Field(0.0, ge=0.0, description="gear-rack backlash on the pitch line (total play) [m]")
    time_step: float = Field(0.01, gt=0.0, le=0.05, description="fixed step of the generalized-alpha integrator [s]")
    spectral_radius: float = Field(0.8, ge=0.0, le=1.0, description="generalized-alpha spectral radius at infinity [-]")
    coupling_dt: float = Field(0.01, gt=0.0, description="macro step of the two-way co-simulation [s]")
    coupling_tolerance: float = Field(
        1e-3, gt=0.0, description="relative coupling error above which a macro step is iterated [-]"
    )
    coupling_max_iterations: int = Field(
        10, ge=1, le=100, description="Gauss-Seidel iterations per macro step at most [-]"
    )


class Excitation(_Section):
    """External loads on the analytic models (e.g. concrete slosh forces, test signals)."""

    hopper_force_table: list[list[float]] = Field(
        default_factory=list,
        description="[[t, F_x, F_y, F_z], ...] force on the hopper centroid, linear interpolation, zero outside [s, N]",
    )


class Vibration(_Section):
    """Linear vibration analysis about a parked operating point (Adams/Vibration stage)."""

    trolley_position: float | None = Field(
        None, description="trolley position x of the operating point; None = mid-span [m]"
    )
    drive_condition: Literal["scenario", "servo", "free", "locked"] = Field(
        "scenario",
        description=(
            "drives in the linearization: servo (position loop as spring-damper), free (no force), "
            "locked (axis removed); scenario = servo for velocity drives, free otherwise"
        ),
    )
    f_min: float = Field(0.05, gt=0.0, description="lowest frequency of the FRF grid [Hz]")
    f_max: float = Field(30.0, gt=0.0, description="highest frequency of the FRF grid [Hz]")
    n_frequencies: int = Field(
        600, ge=10, le=100_000, description="log-spaced FRF points before refinement near resonances [-]"
    )
    frf_input: str = Field("F_hz", description="input of the headline FRF (Fig. 13) and PSD (Fig. 14)")
    frf_output: str = Field("hopper_z", description="output of the headline FRF (Fig. 13)")
    psd_output: str = Field("hopper_az", description="output of the PSD (Fig. 14)")
    input_psd: float = Field(
        1.0e4, gt=0.0, description="one-sided PSD of the white force input (before hold filtering) [N^2/Hz]"
    )
    rail_psd: float = Field(
        1.0e-10,
        gt=0.0,
        description="one-sided PSD of the white rail/ground displacement input r_left or r_right (before hold filtering) [m^2/Hz]",
    )
    random_dt: float = Field(
        0.005, gt=0.0, description="sample interval of the random input history of the time-domain check [s]"
    )
    random_duration: float = Field(
        300.0, ge=0.0, description="length of the time-domain random-response check, 0 = skip [s]"
    )
    welch_segment: float = Field(20.0, gt=0.0, description="Welch segment length [s]")
    random_seed: int = Field(1, ge=0, description="seed of the random input history [-]")
    slosh_modes: int = Field(
        0,
        ge=0,
        le=10,
        description=(
            "equivalent slosh modes per horizontal axis coupled to the hopper in the linear models; "
            "0 = the concrete moves rigidly with the hopper (paper) [-]"
        ),
    )
    campbell_positions: int = Field(
        21, ge=0, le=1000, description="trolley positions of the frequency-vs-position map, 0 = skip [-]"
    )
    fill_levels: list[float] = Field(
        default_factory=lambda: [0.0, 0.25, 0.5, 0.75, 1.0],
        description=(
            "fractions of the scenario's concrete fill for the frequency-vs-fill map; [] = no fill map "
            "(and the optimal shaper's band is the scenario's fill alone) [-]"
        ),
    )


class Simulation(_Section):
    t_end: float = Field(20.0, gt=0.0, le=1e5, description="simulated time [s]")
    rtol: float = Field(
        1e-8, ge=1e-14, lt=1.0, description="relative tolerance [-] (at least 1e-14: double precision holds ~16 digits)"
    )
    atol: float = Field(
        1e-10, ge=1e-14, description="absolute tolerance [state units] (at least 1e-14: the error norm divides by it)"
    )
    output_dt: float = Field(0.01, gt=0.0, description="output sample interval [s]")
    max_steps: int = Field(10_000_000, ge=10, description="integrator step limit [-]")


class Environment(_Section):
    gravity: float = Field(9.80665, gt=0.0, description="gravitational acceleration g [m/s^2]")


class Scenario(_Section):
    """A complete, validated spreadsim scenario (SI units, angles in radians)."""

    name: str = "paper-spreader"
    description: str = "Heavy-duty concrete spreader of a precast-concrete line (Zhang et al. 2021)"
    machine: Machine = Machine()
    concrete: Concrete = Concrete()
    environment: Environment = Environment()
    initial: Initial = Initial()
    drive: Drives = Drives()
    multibody: Multibody = Multibody()
    excitation: Excitation = Excitation()
    simulation: Simulation = Simulation()
    slosh: Slosh = Slosh()
    vibration: Vibration = Vibration()

    # ------------------------------------------------------------------ derived
    @property
    def travel_range(self) -> tuple[float, float]:
        """Allowed trolley positions ``(x_min, x_max)`` along the beams [m]."""
        b = self.machine.beams
        return b.end_clearance, b.span - b.end_clearance

    def to_dict(self, record: bool = True) -> dict[str, Any]:
        """Plain nested dict of all values (defaults included).

        ``record=False`` does not count as reading every value (for a copy that is read
        afterwards, e.g. a derived scenario; see :mod:`spreadsim.dependencies`).
        """
        if record:
            return self.model_dump(mode="json")
        with dependencies.paused():
            return self.model_dump(mode="json")


# --------------------------------------------------------------------------- loading
def default_scenario_text() -> str:
    """Text of the commented paper-spreader scenario written by ``spreadsim init``."""
    return resources.files("spreadsim").joinpath("data/paper_spreader.toml").read_text(encoding="utf-8")


def _parse_override_value(raw: str) -> Any:
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return raw  # bare word such as velocity: the schema decides whether a string is accepted


def apply_overrides(data: dict[str, Any], overrides: list[str] | tuple[str, ...]) -> dict[str, Any]:
    """Return a copy of ``data`` with ``key=value`` overrides applied (values in TOML syntax).

    Each override is one line: a line break in it (which TOML would read as a second
    statement, silently dropped) is refused.

    Raises
    ------
    ScenarioError
        An override that is not ``key=value`` on one line, or whose key runs through a value.
    """
    result = copy.deepcopy(data)  # TOML dates and times are kept for the schema to refuse by name
    for item in overrides:
        if "\n" in item or "\r" in item:
            raise ScenarioError(
                item.split("=", 1)[0].strip() if "=" in item.splitlines()[0] else "",
                f"--set values are one line each; got a line break in {item!r} (give each key its own --set)",
            )
        if "=" not in item:
            raise ScenarioError("", f"--set expects key=value, got {item!r}")
        key, raw = (s.strip() for s in item.split("=", 1))
        if not key or any(not part for part in key.split(".")):
            raise ScenarioError(key, "empty key in --set")
        node = result
        parts = key.split(".")
        for part in parts[:-1]:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise ScenarioError(key, f"{part!r} is a value, not a table")
            node = child
        node[parts[-1]] = _parse_override_value(raw)
    return result


def _accepted_keys(model: type[BaseModel], loc: tuple[Any, ...]) -> list[str]:
    cls: Any = model
    for part in loc[:-1]:
        field = cls.model_fields.get(part) if isinstance(part, str) else None
        if field is None or not (isinstance(field.annotation, type) and issubclass(field.annotation, BaseModel)):
            return []
        cls = field.annotation
    return sorted(cls.model_fields)


def _describe(error: dict[str, Any]) -> tuple[str, str]:
    loc = tuple(error["loc"])
    key = ".".join(p if isinstance(p, str) and p.isidentifier() else repr(p) for p in loc)
    kind = error["type"]
    if kind == "extra_forbidden":
        accepted = _accepted_keys(Scenario, loc)
        return key, "unknown key; accepted here: " + ", ".join(accepted)
    got = error.get("input")
    got_text = repr(got)
    if len(got_text) > 60:
        got_text = got_text[:57] + "..."
    ctx = error.get("ctx") or {}
    if kind == "literal_error":
        return key, f"must be one of {ctx.get('expected')} (got {got_text})"
    if kind == "missing":
        return key, "missing value"
    return key, f"{error['msg'].rstrip('.').lower()} (got {got_text})"


def _check_consistency(s: Scenario) -> None:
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


# --------------------------------------------------------------------------- tables and bounds
@dataclass(frozen=True)
class TimeTable:
    """The shape of a table of rows ``[t, value, ...]``: its column names with units."""

    columns: tuple[str, ...]  #: e.g. ("t [s]", "a_x [m/s^2]", "a_z [m/s^2]")

    @property
    def units(self) -> tuple[str, ...]:
        return tuple(c.rsplit("[", 1)[1].rstrip("]") for c in self.columns)


#: Every time table of the scenario and its columns (one validation for all).
TIME_TABLES: dict[str, TimeTable] = {
    "slosh.acceleration_table": TimeTable(("t [s]", "a_x [m/s^2]", "a_z [m/s^2]")),
    "slosh.acceleration_table_y": TimeTable(("t [s]", "a_y [m/s^2]")),
    "drive.x.force_table": TimeTable(("t [s]", "f [N]")),
    "drive.y.force_table": TimeTable(("t [s]", "f [N]")),
    "excitation.hopper_force_table": TimeTable(("t [s]", "F_x [N]", "F_y [N]", "F_z [N]")),
}

#: Largest magnitude that makes sense on a gantry machine, by unit (a value beyond it is
#: a typo or an overflow probe, and would overflow or stall a solver); checked for every
#: number of the scenario whose description names the unit.
UNIT_LIMITS: dict[str, float] = {
    "m": 1e4,
    "s": 1e10,
    "kg": 1e10,
    "kg m^2": 1e8,
    "N": 1e9,
    "N s/m": 1e12,
    "N/m": 1e18,
    "Pa": 1e15,
    "Pa s": 1e7,
    "kg/m^3": 3e4,
    "m/s": 1e3,
    "m/s^2": 1e3,
    "m/s^3": 1e4,
    "rad/s": 1e3,
    "m^2/s": 1e3,
    "Hz": 1e6,
    "N^2/Hz": 1e20,
    "m^2/Hz": 1.0,
    "-": 1e9,
    "state units": 1e3,
}

#: Smallest positive value that makes sense, by unit, for quantities that must be > 0
#: (1e-300 kg of trolley or m/s^2 of gravity is no machine).
UNIT_FLOORS: dict[str, float] = {
    "kg": 1e-3,
    "kg m^2": 1e-6,
    "kg/m^3": 1e-6,
    "Pa": 1.0,
    "N/m": 1e-3,
    "m": 1e-6,
    "Pa s": 1e-6,
    "m^2/s": 1e-12,
}

#: Ranges of single quantities where the unit alone says too little [min, max].
RANGES: dict[str, tuple[float, float]] = {
    "environment.gravity": (
        0.5,
        30.0,
    ),  # from the Moon (1.6) to well beyond Jupiter's 24.8; a spreader is on Earth (9.81)
}


def _unit(description: str | None) -> str | None:
    if not description or not description.endswith("]"):
        return None
    unit = description.rsplit("[", 1)[1].rstrip("]")
    return unit.split(":")[0].strip() if unit.split(":")[0].strip() in UNIT_LIMITS else None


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


def check_time_table(key: str, rows: Any, spec: TimeTable) -> None:
    """A table ``[[t, ...], ...]``: rows of ``len(spec.columns)`` finite numbers within
    their units' limits, times >= 0 and strictly increasing.

    Raises
    ------
    ScenarioError
        Naming ``key`` and what is wrong.
    """
    if not rows:
        return
    width = len(spec.columns)
    shape = "[" + ", ".join(spec.columns) + "]"
    for i, row in enumerate(rows):
        if not isinstance(row, (list, tuple)) or len(row) != width:
            raise ScenarioError(
                key, f"row {i} has {len(row) if isinstance(row, (list, tuple)) else 1} values; each row must be {shape}"
            )
        for value, unit, column in zip(row, spec.units, spec.columns):
            if not math.isfinite(value):
                raise ScenarioError(key, f"row {i}: {column} is not finite")
            if abs(value) > UNIT_LIMITS.get(unit, 1e12):
                raise ScenarioError(
                    key,
                    f"row {i}: {column} = {value:g} is beyond any machine of this kind (<= {UNIT_LIMITS.get(unit, 1e12):g})",
                )
    times = [row[0] for row in rows]
    if times[0] < 0.0:
        raise ScenarioError(key, "times must be >= 0 s")
    for i, (t0, t1) in enumerate(zip(times, times[1:])):
        if t1 <= t0:
            raise ScenarioError(key, f"times must increase strictly (row {i + 1}: {t1:g} s after {t0:g} s)")


#: Every input and output name a linear model of spreadsim offers (rigid5, flex7 and the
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


def parse_scenario(data: dict[str, Any]) -> Scenario:
    """Validate a nested dict into a :class:`Scenario`.

    Raises
    ------
    ScenarioError
        Naming the first offending dotted key and what it accepts.

    Examples
    --------
    >>> import spreadsim
    >>> spreadsim.parse_scenario({"machine": {"hopper": {"mass": 6000}}}).machine.hopper.mass
    6000.0
    """
    if not isinstance(data, dict):
        raise ScenarioError("", "scenario must be a table of keys")
    with dependencies.paused():  # validating a (derived) scenario is not a read of its values
        try:
            scenario = Scenario.model_validate(data)
        except ValidationError as exc:
            key, message = _describe(exc.errors()[0])
            raise ScenarioError(key, message) from None
        _check_consistency(scenario)
    return scenario


def load_scenario(path: str | Path | None = None, overrides: list[str] | tuple[str, ...] = ()) -> Scenario:
    """Load and validate a scenario TOML file (``None``: the paper's spreader).

    Parameters
    ----------
    path
        TOML file, or ``None`` for the built-in paper scenario.
    overrides
        ``key=value`` strings (TOML value syntax) applied after loading.

    The size of the work a scenario asks for is not checked here but by the command that
    does it, before it starts (:mod:`spreadsim.stages.workload`).

    Examples
    --------
    >>> import spreadsim
    >>> scenario = spreadsim.load_scenario(None, ["machine.hopper.mass=6000"])  # the paper's spreader
    >>> scenario.machine.hopper.mass, scenario.drive.x.distance
    (6000.0, 4.0)
    """
    if path is None:
        text, origin = default_scenario_text(), "<paper scenario>"
    else:
        p = Path(path)
        if p.is_dir():
            hint = f"; did you mean {p / 'scenario.toml'}?" if (p / "scenario.toml").is_file() else ""
            raise ScenarioError("", f"{p} is a folder, not a scenario file{hint}")
        if not p.is_file():
            raise ScenarioError("", f"scenario file not found: {p}")
        try:
            text = p.read_text(encoding="utf-8-sig")  # a byte-order mark (some Windows editors) is skipped
        except (OSError, UnicodeDecodeError) as exc:
            raise ScenarioError("", f"cannot read scenario file {p}: {exc}") from None
        origin = str(p)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError("", f"TOML syntax error in {origin}: {exc}") from None
    if not data:
        raise ScenarioError(
            "", f"{origin} holds no scenario values; start from 'spreadsim init DIR' (the paper's spreader)"
        )
    return parse_scenario(apply_overrides(data, list(overrides)))


def dotted_value(data: dict[str, Any], key: str) -> Any:
    """``data[a][b]...`` of a nested dict for ``key = "a.b..."``; ``None`` when absent."""
    node: Any = data
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def set_dotted(data: dict[str, Any], key: str, value: Any) -> None:
    """Set ``data[a][b]... = value`` for ``key = "a.b..."``, copying (not modifying) the
    tables on the way, so ``data`` may share every other table with a base scenario."""
    node = data
    parts = key.split(".")
    for part in parts[:-1]:
        child = node.get(part, {})
        if not isinstance(child, dict):
            raise ScenarioError(key, f"{part!r} is a value, not a table")
        child = dict(child)
        node[part] = child
        node = child
    node[parts[-1]] = value


def with_values(scenario: Scenario, values: dict[str, Any]) -> Scenario:
    """``scenario`` with the dotted keys of ``values`` set, validated again (reading the
    copy records its reads; making it reads nothing).

    Examples
    --------
    >>> import spreadsim
    >>> lighter = spreadsim.with_values(spreadsim.load_scenario(None), {"machine.hopper.mass": 6000.0})
    >>> lighter.machine.hopper.mass
    6000.0
    """
    data = scenario.to_dict(record=False)
    for key, value in values.items():
        set_dotted(data, key, value)
    return parse_scenario(data)


def scenario_hash(scenario: Scenario, keys: tuple[str, ...] | None = None) -> str:
    """SHA-256 (hex, 16 chars) of the scenario's canonical JSON, optionally of a subset of
    top-level dotted sub-trees ``keys`` (e.g. ``("machine.beams",)``). Provenance, not a
    read of the values.

    Examples
    --------
    >>> import spreadsim
    >>> scenario = spreadsim.load_scenario(None)
    >>> len(spreadsim.scenario_hash(scenario)), spreadsim.scenario_hash(scenario) == spreadsim.scenario_hash(spreadsim.load_scenario(None))
    (16, True)
    """
    data = scenario.to_dict(record=False)
    if keys is not None:
        picked = {}
        for key in keys:
            node: Any = data
            for part in key.split("."):
                node = node[part]
            picked[key] = node
        data = picked
    blob = json.dumps(data, sort_keys=True, separators=(",", ":")).encode()
    return hashlib.sha256(blob).hexdigest()[:16]
