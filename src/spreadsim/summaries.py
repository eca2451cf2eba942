"""The typed summary record of every result type and stage (the fields of its ``summary.json``).

Each record is a :class:`~spreadsim.records.Summary`: its fields are the keys of the file
under the same names, ``to_json()`` is what is written and ``from_json()`` reads it back
(keys it does not type are kept in ``extra``). The records live here, below the domains
that fill them, so that the report (and any reader of a run folder) parses a stage's
``summary.json`` without importing the model that made it.

| record | result (``.summary``) | stage folders |
|---|---|---|
| :class:`SimulationSummary` | :class:`~spreadsim.lagrange.simulation.SimulationResults` | ``simulate_rigid5``, ``simulate_flex7`` |
| :class:`SloshSummary` | :class:`~spreadsim.slosh.result.SloshResult` | ``slosh`` |
| :class:`BeamSummary` | :class:`~spreadsim.fem.beam.BeamAnalysis` | ``beam`` |
| :class:`MultibodySummary` | :class:`~spreadsim.multibody.results.MultibodyResults` | ``multibody`` |
| :class:`VibrationSummary` | :class:`~spreadsim.vibration.analysis.VibrationResults` | ``vibration/<model>`` |
| :class:`VibrationStageSummary` | | ``vibration`` (its ``models``) |
| :class:`EquationsSummary`, :class:`PlanSummary` | | ``equations``, ``plan`` |

A field's docstring line gives its unit where its name does not end in it. Plain fields
are always written (``null`` when None), *optional* ones only when they hold a value.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

from .linear.operating import OperatingPoint
from .records import Record, Summary, field_spec, flattened, nested, optional

__all__ = [
    "SimulationSummary",
    "SloshSummary",
    "SloshBox",
    "SloshRun",
    "BeamSummary",
    "MovingLoad",
    "MultibodySummary",
    "SloshModelSource",
    "CouplingRoutes",
    "RouteRow",
    "OnewayValidity",
    "VibrationSummary",
    "ModeRow",
    "ModesAboveBand",
    "AboveBandMode",
    "MapEvent",
    "SkippedModel",
    "VibrationStageSummary",
    "EquationsSummary",
    "PlanSummary",
]


# --------------------------------------------------------------------------- analytic models
@dataclass(kw_only=True)
class SimulationSummary(Summary):
    """One run of ``rigid5`` / ``flex7`` (:func:`spreadsim.lagrange.simulation.simulate`).

    Attributes
    ----------
    model : ``rigid5`` or ``flex7``
    t_end_s, move_end_s : end of the run and of the last move
    peak_theta_x_rad, peak_theta_y_rad, peak_sway_x_m : largest sway over the run
    residual_theta_x_rad, residual_theta_y_rad, residual_sway_amplitude_rad, residual_sway_amplitude_m :
        largest sway after the move (None: the run ends with the move)
    peak_z_m, min_z_m, peak_theta_M_rad : flex7's beam deflection and trolley roll (absent for rigid5)
    peak_f_x_N, peak_f_y_N : largest drive forces
    final_x_m, final_y_m : where the trolley and the cart end
    energy_change_J : E(t_end) - E(0)
    energy_drift_rel, energy_drift_note : relative drift of a conservative run (None otherwise)
    solver : method, status, message, tolerances and step counts of the integrator
    energy_balance : the run's energy account (:meth:`spreadsim.verdicts.EnergyBalance.summary`)
    """

    model: str
    t_end_s: float
    move_end_s: float
    peak_theta_x_rad: float
    peak_theta_y_rad: float
    peak_sway_x_m: float
    residual_theta_x_rad: float | None
    residual_theta_y_rad: float | None
    residual_sway_amplitude_rad: float | None
    residual_sway_amplitude_m: float | None
    peak_z_m: float | None = optional()
    peak_f_x_N: float
    peak_f_y_N: float
    final_x_m: float
    final_y_m: float
    energy_change_J: float
    energy_drift_rel: float | None
    energy_drift_note: str
    solver: dict[str, Any]
    min_z_m: float | None = optional()
    peak_theta_M_rad: float | None = optional()
    energy_balance: dict[str, Any] | None = field_spec(default=None)


# --------------------------------------------------------------------------- slosh CFD
@dataclass(kw_only=True)
class SloshBox(Record):
    """The Y direction of a 3D box run (its keys are written together, only in 3D)."""

    observation_y_m: float | None
    max_abs_force_y_N: float | None
    max_abs_moment_x_Nm: float | None
    max_abs_moment_z_Nm: float | None
    peak_height_y_m: float | None
    first_mode_y_hz: float | None
    first_mode_y_damping_ratio: float | None
    first_mode_y_potential_theory_hz: float | None


@dataclass(kw_only=True)
class SloshRun(Record):
    """What the solver did (written when the run's record is known): MPI ranks, time steps, largest Courant number."""

    n_procs: int | None
    time_steps: int | None
    max_courant: float | None


@dataclass(kw_only=True)
class SloshSummary(Summary):
    """One CFD run of the concrete in the hopper (:class:`spreadsim.slosh.result.SloshResult`).

    Surface heights are above the rest level at the observation section (``peak_*``), the
    wall (``wall_peak_*``) and over the profile; loads ``*_per_m`` per metre of depth, the
    others of the whole hopper; ``first_mode_*`` is mode 1 of the calibration
    (``calibration``: every fitted mode and the equivalent model's load errors), NaN when
    the run cannot be calibrated. ``box``: the 3D box's Y direction; ``run``: the solver's
    record; ``files``: the result files (name -> path, the stage's); ``notes``: why a value
    is missing.
    """

    peak_height_m: float | None
    peak_time_s: float | None
    peak_side: str
    observation_offset_m: float
    observation_x_m: float
    wall_peak_height_m: float | None
    wall_peak_time_s: float | None
    profile_peak_height_m: float | None
    settle_time_s: float | None
    settle_time_fit_s: float | None
    first_mode_hz: float | None
    first_mode_sigma_hz: float | None
    first_mode_decay_per_s: float | None
    first_mode_damping_ratio: float | None
    first_mode_damping_ratio_sigma: float | None
    first_mode_potential_theory_hz: float | None
    max_force_x_N_per_m: float | None
    max_force_x_time_s: float | None
    max_force_x_N: float | None
    max_abs_moment_y_Nm_per_m: float | None
    max_abs_moment_y_Nm: float | None
    start_impulse_x_Ns_per_m: float | None
    start_impulse_x_Ns: float | None
    start_impulse_potential_theory_x_Ns_per_m: float | None
    start_window_impulse_x_Ns_per_m: float | None
    volume_change_rel: float | None
    volume_change_max_rel: float | None
    area_m2: float | None
    volume_m3: float | None
    dimension: str
    loads_are: str
    mesh_cells: int
    mesh_cells_x: int
    mesh_cells_y: int
    mesh_cells_z: int
    cell_size_m: list[float]
    t_end_s: float
    shape: str
    rheology: str
    loading: str
    initial_velocity_m_s: float
    moment_reference_xz_m: list[float]
    depth_m: float
    calibration: dict[str, Any]
    notes: dict[str, str] | None = optional()
    box: SloshBox | None = flattened(SloshBox)
    run: SloshRun | None = flattened(SloshRun)
    files: dict[str, str] | None = optional()

    def __call__(self) -> dict[str, Any]:
        """Deprecated: ``SloshResult.summary()`` was a method returning the dict; the
        summary is a property now: ``result.summary`` (this record), ``.to_json()`` the dict."""
        warnings.warn(
            "SloshResult.summary() is deprecated: the summary is a property now (result.summary, a SloshSummary; "
            "result.summary.to_json() for the dict)",
            DeprecationWarning,
            stacklevel=2,
        )
        return self.to_json()


# --------------------------------------------------------------------------- beam FE
@dataclass(kw_only=True)
class MovingLoad(Record):
    """The trolley weight crossing the supported beam (written only when it was run)."""

    moving_load_daf: float
    moving_load_speed_m_s: float
    moving_load_force_n: float
    moving_load_daf_fryba_undamped: float | None
    moving_load_damping_ratio: float


@dataclass(kw_only=True)
class BeamSummary(Summary):
    """The beam FE chain of one cart beam (:class:`spreadsim.fem.beam.BeamAnalysis`).

    Attributes
    ----------
    frequencies_hz, mode_classes : the supported beam's modes and their classes
    n_dofs, n_elements, n_nodes, element, support, tie : the FE model
    mesh_volume_relative_error : mesh volume / (section area x span) - 1
    first_frequency_by_class_hz : first vertical / lateral bending and torsion (None: not among the modes)
    analytic_ss_hz : the simply supported beam formulas (Timoshenko, Vlasov, Euler)
    timoshenko_1d_hz, timoshenko_1d_classes : the 1D Timoshenko beam's modes
    effective_mass_kg : effective mass of each mode along x, y, z
    beam_mass_kg : steel mass of the beam
    craig_bampton : size of the reduction and its supported frequencies against the full model
    modal_file : the modal file's name
    moving_load : the moving-load run (None: not run)
    """

    frequencies_hz: list[float]
    mode_classes: list[str]
    n_dofs: int
    n_elements: int
    n_nodes: int
    element: str
    support: str
    tie: str
    mesh_volume_relative_error: float
    first_frequency_by_class_hz: dict[str, float | None]
    analytic_ss_hz: dict[str, float]
    timoshenko_1d_hz: list[float]
    timoshenko_1d_classes: list[str]
    effective_mass_kg: dict[str, list[float]]
    beam_mass_kg: float
    craig_bampton: dict[str, Any]
    modal_file: str
    moving_load: MovingLoad | None = flattened(MovingLoad)


# --------------------------------------------------------------------------- multibody model
@dataclass(kw_only=True)
class SloshModelSource(Record):
    """Which equivalent slosh model a run used (:func:`spreadsim.slosh.selection.select_slosh_model`):
    its ``source``, why a calibration was not used (``reason``) and the calibration's ``file``."""

    source: str
    reason: str | None
    file: str | None = optional()


@dataclass(kw_only=True)
class RouteRow(Record):
    """One coupling route of the multibody stage on the same move (the :data:`COMPARED
    <spreadsim.machine.routes.COMPARED>` quantities of its run and its largest sway-angle
    difference from the two-way run, relative to the two-way peak)."""

    label: str
    what: str | None
    peak_theta_x_rad: float | None
    peak_hopper_sway_m: float | None
    max_beam_deflection_m: float | None
    max_stress_Pa: float | None
    max_cart_wheel_force_N: float | None
    min_wheel_force_N: float | None
    max_sway_difference_rel: float | None


@dataclass(kw_only=True)
class OnewayValidity(Record):
    """The hand model's criterion of the paper's one-way assumption
    (:func:`spreadsim.stages.cosim.oneway_validity`): the pendulum with rigid and with
    sloshing concrete, the phase drift over the run and the sway difference it predicts."""

    pendulum_frequency_rigid_Hz: float | None
    pendulum_frequency_coupled_Hz: float | None
    frequency_shift_rel: float | None
    frequency_shift_first_order_rel: float | None
    phase_drift_rad: float | None
    predicted_sway_difference_rel: float | None
    duration_s: float | None
    tolerance: float | None
    valid: bool | None


@dataclass(kw_only=True)
class CouplingRoutes(Record):
    """The multibody stage's coupling routes on one move: one row per route (``none``,
    ``oneway``, ``replay``, ``twoway``), the unit of each compared quantity, the reference
    route and the one-way criterion."""

    rows: dict[str, RouteRow] = nested(RouteRow, many="dict")
    units: dict[str, str]
    reference: str
    oneway_validity: OnewayValidity | None = nested(OnewayValidity, is_optional=True)


@dataclass(kw_only=True)
class MultibodySummary(Summary):
    """One run of the exudyn model (:class:`spreadsim.multibody.results.MultibodyResults`).

    Attributes
    ----------
    model, exudyn_version, beams, hanger, coupling : what ran (``coupling``: none, oneway, twoway, ...)
    t_end_s, time_step_s, n_steps, n_ode2 : the integration
    real_time_factor, real_time_factor_note : simulated time / wall time of the integration
    peak_theta_x_rad, peak_theta_y_rad, peak_hopper_sway_m, final_trolley_x_m : the motion
    min_wheel_force_N, wheel_lift_off, wheel_lift_off_time_s, wheel_lift_off_note : trolley wheels
    min_cart_wheel_force_N, max_cart_wheel_force_N, cart_wheel_lift_off : cart wheels
    max_motor_torque_Nm, max_rack_force_N : largest torque [N m] and rack force [N] per drive
    max_beam_deflection_m, max_beam_deflection_position_m, max_beam_deflection_beam,
        max_beam_deflection_time_s : the largest rail deflection and where and when (flexible beams)
    max_stress_Pa, stress : the largest von Mises stress and where and when
    energy_balance : the run's energy account (or why it is not evaluated)
    concrete_loads_source, concrete_loads, slosh_model, peak_concrete_load_x_N : the concrete's
        loads of a stage run and the slosh model behind them
    modal_file : the flexible beams' modal file
    machine_animation : the machine animation's files and scales
    routes : the stage's coupling routes on the same move (rigid concrete, one-way, two-way)
    """

    model: str
    exudyn_version: str
    beams: str
    hanger: str
    coupling: str
    t_end_s: float
    time_step_s: float
    n_steps: int
    real_time_factor: float | None
    real_time_factor_note: str
    n_ode2: int
    peak_theta_x_rad: float
    peak_theta_y_rad: float
    peak_hopper_sway_m: float
    final_trolley_x_m: float
    min_wheel_force_N: float
    wheel_lift_off: bool
    wheel_lift_off_time_s: float
    wheel_lift_off_note: str
    min_cart_wheel_force_N: float
    max_cart_wheel_force_N: float
    cart_wheel_lift_off: bool
    max_motor_torque_Nm: dict[str, float]
    max_rack_force_N: dict[str, float] | None = optional()
    max_beam_deflection_m: float
    max_beam_deflection_position_m: float | None
    max_beam_deflection_beam: str | None = optional()
    max_beam_deflection_time_s: float | None = optional()
    stress: dict[str, Any] | None = optional()
    max_stress_Pa: float | None
    energy_balance: dict[str, Any]
    concrete_loads_source: str | None = optional()
    concrete_loads: str | None = optional()
    slosh_model: SloshModelSource | None = nested(SloshModelSource, is_optional=True)
    peak_concrete_load_x_N: float | None = optional()
    modal_file: str | None = optional()
    machine_animation: dict[str, Any] | None = optional()
    routes: CouplingRoutes | None = nested(CouplingRoutes, is_optional=True)


# --------------------------------------------------------------------------- vibration analysis
@dataclass(kw_only=True)
class ModeRow(Record):
    """One damped mode of the table of modes (:func:`spreadsim.vibration.naming.mode_table`):
    number, name, kind, frequency, damping ratio, whether it is in the analysis band, where
    its kinetic and potential energy are, the undamped mode of the same shape and its
    effective masses along X, Y, Z [kg] (None: no such undamped mode)."""

    mode: int
    name: str
    label: str
    kind: str
    frequency_hz: float | None
    damping_ratio: float | None
    in_band: bool
    kinetic_energy_in: str
    kinetic_share: float | None
    potential_energy_in: str
    potential_share: float | None
    normal_mode: int | None
    normal_mode_mac: float | None
    effective_mass_X_kg: float | None
    effective_mass_Y_kg: float | None
    effective_mass_Z_kg: float | None


@dataclass(kw_only=True)
class AboveBandMode(Record):
    """A mode above the analysis band: number, name, frequency and where its potential energy is."""

    mode: int
    name: str
    frequency_hz: float | None
    potential_energy_in: str


@dataclass(kw_only=True)
class ModesAboveBand(Record):
    """The modes above the analysis band: how many, their frequency range [Hz] and each of them."""

    count: int
    frequency_range_hz: list[float]
    modes: tuple[AboveBandMode, ...] = nested(AboveBandMode, many="tuple")


@dataclass(kw_only=True)
class MapEvent(Record):
    """A crossing or veering of two tracks of a frequency map (:func:`spreadsim.vibration.naming.map_tracks`):
    its ``kind``, the two ``modes`` and where on the map (``position`` [m] or ``fill``: one
    point, or the two points between which the tracks cross)."""

    kind: str
    modes: list[str]
    position: float | list[float] | None = optional()
    fill: float | list[float] | None = optional()


def _operating_point(value: Any, strict: bool) -> OperatingPoint:
    return OperatingPoint.from_json(value)


def _operating_json(value: OperatingPoint) -> dict[str, Any]:
    return OperatingPoint.from_json(value).to_json()


@dataclass(kw_only=True)
class VibrationSummary(Summary):
    """The vibration analysis of one linear model (:class:`spreadsim.vibration.analysis.VibrationResults`).

    Attributes
    ----------
    model : the model (the stage's; None for a system analysed on its own)
    operating_point : where the model was linearized
    frequencies_hz, damping_ratios, mode_labels, mode_names : the oscillatory damped modes
    non_oscillatory_modes, undamped_modes : the others, and the undamped ones (absent: none)
    normal_frequencies_hz, normal_mode_labels : the undamped normal modes
    effective_mass_total_kg : effective masses summed over all modes, per direction
    frf_input, frf_output, frf_peak_frequency_hz, frf_peak_magnitude, frf_peak_unit : the FRF's peak
    psd_output, input_psd_level, input_psd_unit, psd_output_rms, psd_output_rms_in_frf_band,
        psd_output_unit, variance_share_by_mode, variance_share_direct : the output PSD
    modal_condition_number : condition number of the modal matrix
    random_response_check : the simulated random response against the linear PSD (or why not)
    frequency_range_hz, n_frequencies, analysis_band_hz : the frequency grid and the band of the tables
    mode_table, modes_above_band : the modes in the band (rows of the table of modes) and those above it
    position_map_range_hz, position_map_tracks, position_map_events,
        fill_map_range_hz, fill_map_tracks, fill_map_events, fill_map_left_out, fill_map :
        the frequency maps over trolley position and fill (absent: not computed; ``fill_map``
        says why not, ``fill_map_left_out`` the fills left out)
    slosh_model : the slosh model coupled in (source and reason)
    mode_shape_files : the ParaView collection of the mode shapes (the multibody model's)
    notes : why a value is missing or unbounded
    """

    model: str | None = optional()
    operating_point: OperatingPoint | None = field_spec(default=None, parse=_operating_point, dump=_operating_json)
    frequencies_hz: list[float]
    damping_ratios: list[float]
    mode_labels: list[str]
    non_oscillatory_modes: list[dict[str, Any]]
    normal_frequencies_hz: list[float]
    normal_mode_labels: list[str]
    effective_mass_total_kg: dict[str, float]
    frf_input: str
    frf_output: str
    frf_peak_frequency_hz: float | None
    frf_peak_magnitude: float | None
    frf_peak_unit: str
    psd_output: str
    input_psd_level: float
    input_psd_unit: str
    psd_output_rms: float | None
    psd_output_rms_in_frf_band: float | None
    psd_output_unit: str
    variance_share_by_mode: list[dict[str, Any]]
    variance_share_direct: float | None
    modal_condition_number: float | None
    random_response_check: dict[str, Any]
    frequency_range_hz: list[float]
    n_frequencies: int
    undamped_modes: list[dict[str, Any]] | None = optional()
    notes: dict[str, str] | None = optional()
    mode_names: list[str]
    analysis_band_hz: float
    mode_table: tuple[ModeRow, ...] = nested(ModeRow, many="tuple")
    modes_above_band: ModesAboveBand = nested(ModesAboveBand)
    slosh_model: SloshModelSource | None = nested(SloshModelSource, is_optional=True)
    fill_map: str | None = optional()
    position_map_range_hz: dict[str, list[float]] | None = optional()
    position_map_tracks: list[dict[str, Any]] | None = optional()
    position_map_events: tuple[MapEvent, ...] | None = nested(MapEvent, many="tuple", is_optional=True)
    fill_map_range_hz: dict[str, list[float]] | None = optional()
    fill_map_tracks: list[dict[str, Any]] | None = optional()
    fill_map_events: tuple[MapEvent, ...] | None = nested(MapEvent, many="tuple", is_optional=True)
    fill_map_left_out: list[dict[str, Any]] | None = optional()
    mode_shape_files: str | None = optional()


@dataclass(kw_only=True)
class SkippedModel(Summary):
    """A model the vibration stage skipped, and why (it has no input the FRF asks for)."""

    skipped: str


def _vibration_models(value: Any, strict: bool) -> dict[str, VibrationSummary | SkippedModel]:
    return {
        name: info
        if isinstance(info, Summary)
        else (SkippedModel if "skipped" in info else VibrationSummary).from_json(info, strict=strict)
        for name, info in value.items()
    }


def _models_json(value: dict[str, Summary]) -> dict[str, Any]:
    return {name: info.to_json() for name, info in value.items()}


@dataclass(kw_only=True)
class VibrationStageSummary(Summary):
    """The vibration stage: each model's analysis (``models``) and the headline model's key numbers.

    Attributes
    ----------
    models : model name -> its :class:`VibrationSummary` (or :class:`SkippedModel`)
    headline_model : the model whose numbers the stage repeats (flex7 unless skipped)
    frequencies_hz, damping_ratios, mode_labels, frf_peak_frequency_hz, frf_peak_magnitude, frf_peak_unit :
        the headline model's
    """

    models: dict[str, VibrationSummary | SkippedModel] = field_spec(
        default=None, parse=_vibration_models, dump=_models_json
    )
    headline_model: str
    frequencies_hz: list[float]
    damping_ratios: list[float]
    mode_labels: list[str]
    frf_peak_frequency_hz: float | None
    frf_peak_magnitude: float | None
    frf_peak_unit: str


# --------------------------------------------------------------------------- the other stages
@dataclass(kw_only=True)
class EquationsSummary(Summary):
    """The equations stage: the models whose equations it derived and typeset."""

    models: list[str]
    n_equations: int
    n_equations_of_motion: int
    n_render_failures: int
    renderer: str


@dataclass(kw_only=True)
class PlanSummary(Summary):
    """The motion-planning stage: the shaped axes, and with one the plan of its moves
    (``axis``, ``profiles`` rows, ``checked_on`` models, ``scenario_shaper``) or why not (``note``)."""

    shaped_axes: list[str]
    note: str | None = optional()
    axis: str | None = optional()
    profiles: list[dict[str, Any]] | None = optional()
    checked_on: list[str] | None = optional()
    scenario_shaper: str | None = optional()
