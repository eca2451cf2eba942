"""The schema of a scenario: one machine and one job in SI units (angles in radians).

Owns the typed, frozen tables of a scenario (:class:`Scenario` and its sections: the
machine, the concrete, the drives, the CFD, the multibody model, the vibration analysis,
the simulation), their defaults (the paper's spreader, Zhang et al. 2021, completed with
the assumed values ``docs/scenario.md`` lists) and the limits of each value on its own.
Every table records the values read from it (:mod:`spreadsim.scenario.reading`).
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

from pydantic import Field

from spreadsim import dependencies

from .reading import RecordedTable

__all__ = [
    "PositiveFloat",
    "Material",
    "Section",
    "BeamMesh",
    "Beams",
    "Trolley",
    "HopperGeometry",
    "Hopper",
    "Damping",
    "Cart",
    "Frame",
    "Machine",
    "Concrete",
    "Slosh",
    "Initial",
    "Drive",
    "Drives",
    "Multibody",
    "Excitation",
    "Vibration",
    "Simulation",
    "Environment",
    "Scenario",
]

PositiveFloat = Field(gt=0.0)


# --------------------------------------------------------------------------- machine
class Material(RecordedTable):
    """Linear-elastic isotropic material (default Q235 steel, paper §8)."""

    E: float = Field(212e9, gt=0.0, description="Young's modulus [Pa]")
    nu: float = Field(0.28, gt=-1.0, lt=0.5, description="Poisson's ratio [-]")
    rho: float = Field(7850.0, gt=0.0, description="density [kg/m^3]")
    yield_strength: float = Field(235e6, gt=0.0, description="yield strength [Pa]")


class Section(RecordedTable):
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


class BeamMesh(RecordedTable):
    """Hexahedral mesh density of one beam (FE stage)."""

    elements_along: int = Field(80, ge=2, le=5000, description="hexahedra along the span [-]")
    flange_elements_width: int = Field(6, ge=1, le=200, description="hexahedra across the flange width [-]")
    web_elements_height: int = Field(8, ge=1, le=200, description="hexahedra over the web height [-]")
    thickness_elements: int = Field(1, ge=1, le=20, description="hexahedra through plate thickness [-]")


class Beams(RecordedTable):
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


class Trolley(RecordedTable):
    mass: float = Field(2000.0, gt=0.0, description="trolley mass M [kg]")
    roll_inertia: float = Field(
        800.0, gt=0.0, description="trolley roll inertia J about X through its centroid [kg m^2]"
    )
    suspension_offset: float = Field(
        0.4, ge=0.0, description="depth h of the hopper suspension point below the trolley centroid [m]"
    )


class HopperGeometry(RecordedTable):
    """Inner geometry of the dispersing device (slosh stage)."""

    shape: Literal["rectangular", "funnel"] = Field("rectangular", description="cross-section in the XZ plane")
    width: float = Field(1.6, gt=0.0, description="inner width along X (travel direction) [m]")
    depth: float = Field(2.4, gt=0.0, description="inner length along Y [m]")
    height: float = Field(1.2, gt=0.0, description="wall height [m]")
    fill_height: float = Field(0.6, gt=0.0, description="concrete fill height at rest [m]")
    outlet_width: float = Field(0.4, gt=0.0, description="funnel outlet width at the bottom [m]")
    funnel_height: float = Field(0.4, gt=0.0, description="height of the sloped funnel walls [m]")


class Hopper(RecordedTable):
    mass: float = Field(7000.0, gt=0.0, description="loaded dispersing-device mass m [kg]")
    length: float = Field(1.2, gt=0.0, description="static length l, suspension point -> hopper centroid [m]")
    suspension_stiffness: float = Field(5.0e6, gt=0.0, description="axial stiffness of the suspension along l [N/m]")
    geometry: HopperGeometry = HopperGeometry()


class Damping(RecordedTable):
    x: float = Field(500.0, ge=0.0, description="B_x, viscous resistance of trolley travel [N s/m]")
    y: float = Field(800.0, ge=0.0, description="B_y, viscous resistance of cart travel [N s/m]")
    l: float = Field(1.9e4, ge=0.0, description="B_l, damping of the suspension along l [N s/m]")


class Cart(RecordedTable):
    mass: float = Field(0.0, ge=0.0, description="cart mass moving in Y, 0 as the paper assumes [kg]")


class Frame(RecordedTable):
    rail_length: float = Field(
        30.0, gt=0.0, description="length of the frame rails along Y (cart travel 0..rail_length) [m]"
    )


class Machine(RecordedTable):
    trolley: Trolley = Trolley()
    hopper: Hopper = Hopper()
    damping: Damping = Damping()
    beams: Beams = Beams()
    cart: Cart = Cart()
    frame: Frame = Frame()


# --------------------------------------------------------------------------- materials
class Concrete(RecordedTable):
    density: float = Field(2400.0, gt=0.0, description="fresh concrete density [kg/m^3]")
    viscosity: float = Field(20.0, gt=0.0, description="(plastic) dynamic viscosity [Pa s]")
    rheology: Literal["newtonian", "bingham", "herschel_bulkley"] = Field("newtonian")
    yield_stress: float = Field(0.0, ge=0.0, description="yield stress tau0 [Pa]")
    flow_index: float = Field(1.0, gt=0.0, description="Herschel-Bulkley flow index n [-]")
    viscosity_cap: float = Field(0.05, gt=0.0, description="regularization cap of kinematic viscosity nu0 [m^2/s]")


# --------------------------------------------------------------------------- slosh CFD
class Slosh(RecordedTable):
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
class Initial(RecordedTable):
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


class Drive(RecordedTable):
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


class Drives(RecordedTable):
    x: Drive = Drive()
    y: Drive = Drive(mode="free", distance=0.0)


class Multibody(RecordedTable):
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


class Excitation(RecordedTable):
    """External loads on the analytic models (e.g. concrete slosh forces, test signals)."""

    hopper_force_table: list[list[float]] = Field(
        default_factory=list,
        description="[[t, F_x, F_y, F_z], ...] force on the hopper centroid, linear interpolation, zero outside [s, N]",
    )


class Vibration(RecordedTable):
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


class Simulation(RecordedTable):
    t_end: float = Field(20.0, gt=0.0, le=1e5, description="simulated time [s]")
    rtol: float = Field(
        1e-8, ge=1e-14, lt=1.0, description="relative tolerance [-] (at least 1e-14: double precision holds ~16 digits)"
    )
    atol: float = Field(
        1e-10, ge=1e-14, description="absolute tolerance [state units] (at least 1e-14: the error norm divides by it)"
    )
    output_dt: float = Field(0.01, gt=0.0, description="output sample interval [s]")
    max_steps: int = Field(10_000_000, ge=10, description="integrator step limit [-]")


class Environment(RecordedTable):
    gravity: float = Field(9.80665, gt=0.0, description="gravitational acceleration g [m/s^2]")


class Scenario(RecordedTable):
    """A complete, validated spreadsim scenario (SI units, angles in radians)."""

    root_of_reads: ClassVar[bool] = True  # its fields are the top-level dotted keys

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
