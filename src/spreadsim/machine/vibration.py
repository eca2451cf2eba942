"""The vibration analysis of one model of the machine: linearize it (the analytic models,
or the multibody model on the beam FE's flexible beams), couple the concrete's slosh modes
(:mod:`spreadsim.vibration.slosh`, the slosh model by
:func:`spreadsim.slosh.selection.select_slosh_model`), analyse it, name its modes and map
its frequencies over trolley position and fill level (:func:`model_vibration`), with the
scenario of the time-domain random-response check (:func:`random_response_scenario`).
The vibration stage (:mod:`spreadsim.stages.vibration`) reads the artifacts, calls it and
writes the files.
"""

from __future__ import annotations

import importlib.util
import json
import logging
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from spreadsim.hopper import hopper_mass_at_fill
from spreadsim.lagrange.linearize import DISPLACEMENT_INPUTS, linearize
from spreadsim.linear.frequency_map import frequency_map
from spreadsim.linear.modes import UnstableOperatingPoint
from spreadsim.linear.system import SecondOrderSystem
from spreadsim.model_names import VIBRATION_MODELS
from spreadsim.scenario import Scenario, ScenarioError, parse_scenario, with_values
from spreadsim.symbolic.models import MODELS
from spreadsim.vibration.analysis import RandomResponse, VibrationResults, vibration_analysis
from spreadsim.vibration.naming import map_tracks, name_results
from spreadsim.vibration.sketch import analytic_sketch
from spreadsim.vibration.slosh import slosh_model_source, with_slosh

__all__ = [
    "VibrationInputs",
    "model_vibration",
    "random_response_scenario",
    "multibody_available",
    "EMPTY_HOPPER_REASON",
    "FREE_SURFACE_REASON",
]

_log = logging.getLogger(__name__)


def multibody_available() -> bool:
    try:
        return importlib.util.find_spec("spreadsim.multibody.linearize") is not None
    except ModuleNotFoundError:  # no spreadsim.multibody package at all
        return False


def random_response_scenario(
    scenario: Scenario, table: np.ndarray, trolley_position: float, condition: str
) -> Scenario:
    """The scenario of the time-domain random-response check.

    The machine is parked at the operating point, starts at rest in static
    equilibrium, and the drives act as in the linearization (a velocity drive with a
    zero-length move holds its position through the same servo loop).
    """
    data = scenario.to_dict(record=False)  # a derived scenario: its reads are recorded when made
    vib = scenario.vibration
    data["initial"].update(
        x=trolley_position,
        theta_x=0.0,
        theta_y=0.0,
        x_dot=0.0,
        y_dot=0.0,
        theta_x_dot=0.0,
        theta_y_dot=0.0,
        l_offset=0.0,
        settle=True,
    )
    for axis in ("x", "y"):
        drive = data["drive"][axis]
        mode = drive["mode"]
        if condition == "servo" or (condition == "scenario" and mode == "velocity"):
            drive.update(mode="velocity", distance=0.0)
        else:
            drive.update(mode="free", force_table=[])
    data["excitation"]["hopper_force_table"] = table.tolist()
    # Samples at a fixed phase of the table's interpolation intervals would see a
    # biased variance (σ² at the knots, σ²/2 half-way); an output interval of dt/π
    # spreads the sampling phases uniformly.
    data["simulation"].update(t_end=float(table[-1, 0]), output_dt=vib.random_dt / math.pi, rtol=1e-7, atol=1e-10)
    return parse_scenario(data)


def _analytic_random_response(model: str, scenario: Scenario, trolley_position: float, output: str) -> RandomResponse:
    from spreadsim.lagrange.simulation import simulate

    def respond(table: np.ndarray) -> tuple[float, np.ndarray]:
        sc = random_response_scenario(scenario, table, trolley_position, scenario.vibration.drive_condition)
        if sc.vibration.drive_condition == "locked":
            raise ScenarioError(
                "vibration.drive_condition",
                "the random-response check cannot simulate locked drives; set vibration.random_duration = 0",
            )
        result = simulate(model, sc)
        return 1.0 / sc.simulation.output_dt, result.dataset[output].values

    return respond


def _linearizer(
    model: str,
    scenario: Scenario,
    record: dict[str, Any],
    modal_file: Path | None = None,
) -> Callable[..., SecondOrderSystem]:
    """Linear model of ``model`` at a trolley position (default: the operating point);
    the multibody model also leaves its full linearization in ``record``. Its flexible
    beams come from ``modal_file`` (``multibody.modal_file`` or the beam stage's)."""
    if model in MODELS:
        return lambda **kw: linearize(model, scenario, **kw)
    if model == "multibody":
        if not multibody_available():
            raise ScenarioError(
                "--model", "the multibody model is not available in this installation (spreadsim.multibody missing)"
            )
        from spreadsim.multibody.linearize import linearize_multibody

        from .beams import beams_for

        modal = modal_file
        if modal is None and scenario.multibody.beams == "flexible":
            raise ScenarioError(
                "multibody.modal_file",
                "the multibody model's flexible beams need a modal file "
                "(multibody.modal_file, or the beam stage's result)",
            )
        flex = beams_for(scenario, modal)  # the flexible beams serve every point

        def at(
            trolley_position: float | None = None, parameters: Mapping[str, float] | None = None
        ) -> SecondOrderSystem:
            unknown = set(parameters or {}) - {"m"}
            if unknown:
                raise ScenarioError(
                    "vibration.fill_levels",
                    f"the multibody linearization takes the hopper mass m only, not {', '.join(sorted(unknown))}",
                )
            sc = with_values(scenario, {"machine.hopper.mass": float(parameters["m"])}) if parameters else scenario
            main = (
                trolley_position is None and not parameters
            )  # the operating point itself: with the per-part split and mode-shape map
            lin = linearize_multibody(sc, x=trolley_position, flex=flex, parts=main)
            if main:
                record["operating_point"] = lin
            return lin.system

        return at
    raise ScenarioError("--model", f"unknown model {model!r}; accepted: {', '.join(VIBRATION_MODELS)}")


_UNSTABLE_HINT = (
    "hold the trolley (vibration.drive_condition = 'servo' or 'locked', or drive.x.mode = 'velocity') or move the "
    "operating point (vibration.trolley_position)"
)


def _with_fill(scenario: Scenario, fraction: float) -> Scenario:
    """The scenario with its hopper filled to ``fraction`` of the fill height (the slosh
    modes' depth; the volume fraction for the rectangular hopper)."""
    if fraction == 1.0:
        return scenario
    return with_values(
        scenario, {"machine.hopper.geometry.fill_height": fraction * scenario.machine.hopper.geometry.fill_height}
    )


def _linear_models(
    model: str, scenario: Scenario, record: dict[str, Any], sources: VibrationInputs
) -> Callable[..., SecondOrderSystem]:
    """``lin(trolley_position=None, parameters=None, fill=1.0)``: the linear model of ``model``
    (:func:`_linearizer`) with the ``vibration.slosh_modes`` slosh modes of the hopper
    filled to ``fill`` > 0 (calibrated on the slosh stage's run when ``sources`` has it)."""
    vib = scenario.vibration
    rigid_concrete = _linearizer(model, scenario, record, sources.modal_file)
    calibration = sources.calibration if vib.slosh_modes else None
    # the user's file is refused, not replaced, when it does not fit the scenario's own fill
    explicit = sources.explicit

    def lin(
        trolley_position: float | None = None, parameters: Mapping[str, float] | None = None, fill: float = 1.0
    ) -> SecondOrderSystem:
        system = rigid_concrete(trolley_position=trolley_position, parameters=parameters)
        if vib.slosh_modes == 0:
            return system
        return with_slosh(
            system,
            _with_fill(scenario, fill),
            vib.slosh_modes,
            calibration=calibration,
            explicit=explicit and fill == 1.0,
        )

    return lin


def _check_frf_input(model: str, vib: Any, system: SecondOrderSystem) -> None:
    """Refuse a rail/ground displacement FRF input the model does not have.

    Raises
    ------
    ScenarioError
        On ``vibration.frf_input``, naming the inputs the model has.
    """
    if vib.frf_input in DISPLACEMENT_INPUTS and vib.frf_input not in system.inputs:
        raise ScenarioError(
            "vibration.frf_input",
            f"{vib.frf_input} is a rail/ground displacement input that {model} does not have (rigid5 has rigid rails and no "
            f"vertical trolley coordinate; flex7 has r_left, r_right; the multibody model r_left, r_right, ground_z): "
            f"use another --model, or one of {', '.join(system.inputs)}",
        )


def _random_response(model: str, scenario: Scenario, x0: float) -> RandomResponse | None:
    """The simulated response of the PSD's Welch check at trolley position ``x0``: only the
    analytic models simulate it (drives not locked, concrete rigid, an output they have)."""
    vib = scenario.vibration
    if model in MODELS and vib.drive_condition != "locked" and vib.slosh_modes == 0:
        if vib.psd_output in (
            "hopper_x",
            "hopper_y",
            "hopper_z",
            "hopper_ax",
            "hopper_ay",
            "hopper_az",
            "theta_x",
            "theta_y",
        ):
            return _analytic_random_response(model, scenario, x0, vib.psd_output)
    return None


def _analysed(
    model: str, system: SecondOrderSystem, vib: Any, respond: RandomResponse | None, x0: float
) -> VibrationResults:
    """:func:`~spreadsim.vibration.analysis.vibration_analysis` of ``system`` (its steps logged under
    the model's name), an unstable operating point said as a bad input.

    Raises
    ------
    ScenarioError
        On ``vibration.drive_condition`` when the operating point is unstable.
    """
    try:
        results = vibration_analysis(system, vib, random_response=respond, label=model)
    except UnstableOperatingPoint as exc:
        if vib.slosh_modes and "slosh_" in str(exc):
            raise ScenarioError("vibration.slosh_modes", f"{model}: {exc}; {FREE_SURFACE_REASON}") from None
        raise ScenarioError("vibration.drive_condition", f"{model} at x = {x0:g} m: {exc}; {_UNSTABLE_HINT}") from None
    if vib.slosh_modes:
        results.summary.random_response_check["reason"] = (
            "vibration.slosh_modes > 0: the nonlinear models carry the concrete rigidly, so a simulated random "
            "response cannot check the slosh-coupled linear model"
        )
    return results


def _name_modes(
    results: VibrationResults, model: str, system: SecondOrderSystem, scenario: Scenario, record: Mapping[str, Any]
) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """Name the modes of ``results`` and give them a sketch (the multibody model: on the
    machine's parts); returns the reference the frequency maps
    follow the modes from: ``(normal mode shapes, M, their names)``."""
    describe = None
    if "operating_point" in record:
        from spreadsim.multibody.shapes import MultibodyShapes

        on_machine = MultibodyShapes(record["operating_point"], scenario)
        describe, results.sketch = on_machine.describe, on_machine.sketch
    elif model in MODELS:
        results.sketch = analytic_sketch(system, scenario)
    name_results(results, describe)
    return (results.normal.shapes, system.M, results.normal_names)


def _frequency_maps(
    results: VibrationResults,
    model: str,
    scenario: Scenario,
    lin: Callable[..., SecondOrderSystem],
    reference: tuple[np.ndarray, np.ndarray, tuple[str, ...]],
    x0: float,
    calibration: Path | None = None,
) -> None:
    """The maps of the natural frequencies over trolley position and fill level into
    ``results.maps`` (those ``vibration.campbell_positions`` and ``vibration.fill_levels``
    ask for), with their ranges and tracks in its summary; ``calibration``: the slosh
    stage's calibrated slosh model, if any.

    Raises
    ------
    ScenarioError
        On ``vibration.campbell_positions`` when a position of the map is unstable.
    """
    vib = scenario.vibration
    if vib.campbell_positions > 0:
        _log.info("%s: frequencies vs trolley position", model)
        x_min, x_max = scenario.travel_range
        positions = np.linspace(x_min, x_max, vib.campbell_positions)
        try:
            results.maps["position"] = frequency_map(
                lambda x: lin(trolley_position=x), positions, "position", "m", reference, x0
            )
        except UnstableOperatingPoint as exc:
            raise ScenarioError(
                "vibration.campbell_positions",
                f"{model}: the frequency map over trolley positions meets an unstable "
                f"point ({exc}); a trolley without a holding drive rests on the sagging beams only at mid-span: "
                f"{_UNSTABLE_HINT}, or set vibration.campbell_positions = 0",
            ) from None
    if not vib.fill_levels:
        _log.info("%s: no frequencies vs fill level (vibration.fill_levels = [])", model)
        results.summary.fill_map = "none: vibration.fill_levels is empty"
    else:
        _log.info("%s: frequencies vs fill level", model)
        _fill_map(results, scenario, lin, reference, x0, calibration)
    for name, m in results.maps.items():
        f = m["natural_frequency"].values
        ranges = {
            str(label): [float(f[:, j].min()), float(f[:, j].max())]
            for j, label in enumerate(m["mode_label"].values[0])
        }
        setattr(results.summary, f"{name}_map_range_hz", ranges)  # position_map_range_hz, fill_map_range_hz
        for key, value in map_tracks(m, name, results.summary.analysis_band_hz).items():
            setattr(results.summary, key, value)  # {name}_map_tracks, {name}_map_events


#: why the fill map with slosh modes leaves out the empty hopper
EMPTY_HOPPER_REASON = (
    "empty hopper: no concrete to slosh (the slosh coordinates would have no mass), so it is not on the map of "
    "the model with vibration.slosh_modes > 0"
)

#: why it leaves out a fill at which the hanging hopper is unstable
FREE_SURFACE_REASON = (
    "the hanging hopper is statically unstable at this fill: the free surface's heeling moment (the slosh modes' "
    "m_n g^2/omega_n^2, over all modes rho g B W^3/12, as in a ship's free-surface effect) exceeds the pendulum's "
    "gravity stiffness m g L of the lighter hopper"
)


def _no_slosh_model(scenario: Scenario, fill: float, calibration: Path | None) -> str | None:
    """Why no slosh model can be made for the hopper filled to ``fill`` (None: one can):
    :func:`spreadsim.slosh.selection.select_slosh_model`'s refusal, e.g. a shallow fill whose
    Stokes layer is too thick for the laminar damping estimate without a calibration."""
    from spreadsim.slosh.selection import SloshModelError, select_slosh_model

    try:
        select_slosh_model(_with_fill(scenario, fill), calibration, axes="xy")
    except SloshModelError as exc:
        return f"no slosh model for this fill: {exc}"
    return None


def _fill_map(
    results: VibrationResults,
    scenario: Scenario,
    lin: Callable[..., SecondOrderSystem],
    reference: tuple[np.ndarray, np.ndarray, tuple[str, ...]],
    x0: float,
    calibration: Path | None = None,
) -> None:
    """The map of the natural frequencies over ``vibration.fill_levels`` into ``results.maps["fill"]``.

    With slosh modes, the fills at which the model has no slosh coordinates (the empty
    hopper) or is statically unstable (:data:`FREE_SURFACE_REASON`) are left out, each
    with its reason in the summary's ``fill_map_left_out``; every point of the map then
    has the same coordinates, so its modes can be followed from fill to fill.
    """
    vib = scenario.vibration
    fills = sorted(vib.fill_levels)
    left_out: list[dict[str, Any]] = []
    if vib.slosh_modes:
        left_out = [{"fill": f, "reason": EMPTY_HOPPER_REASON} for f in fills if f <= 0.0]
        fills = [f for f in fills if f > 0.0]
        no_model = {f: why for f in fills if (why := _no_slosh_model(scenario, f, calibration)) is not None}
        left_out += [{"fill": f, "reason": why} for f, why in no_model.items()]
        fills = [f for f in fills if f not in no_model]
    masses = {f: hopper_mass_at_fill(scenario, f) for f in fills}
    try:
        if fills:
            results.maps["fill"] = frequency_map(
                lambda f: lin(trolley_position=x0, parameters={"m": masses[f]}, fill=f),
                fills, "fill", "1", reference, 1.0, skip_unstable=bool(vib.slosh_modes),
            )  # fmt: skip
            unstable = json.loads(results.maps["fill"].attrs["left_out"])
            left_out += [{"fill": e["fill"], "reason": f"{FREE_SURFACE_REASON} ({e['reason']})"} for e in unstable]
    except UnstableOperatingPoint as exc:  # at every fill (else frequency_map leaves the unstable ones out)
        if not vib.slosh_modes:
            raise
        left_out += [{"fill": f, "reason": f"{FREE_SURFACE_REASON} ({exc})"} for f in fills]
    if vib.slosh_modes:
        results.summary.fill_map_left_out = sorted(left_out, key=lambda e: e["fill"])


@dataclass(frozen=True)
class VibrationInputs:
    """What a vibration analysis takes from other stages.

    Attributes
    ----------
    modal_file
        The beam FE's modal file of the multibody model's flexible beams (``multibody.modal_file``
        or the beam stage's), or None.
    calibration
        The slosh stage's calibrated equivalent slosh model (``slosh_model.json``), or None.
    explicit
        The calibration is the user's file (``--slosh-model``): refused, not replaced, when
        it does not fit.
    """

    modal_file: Path | None = None
    calibration: Path | None = None
    explicit: bool = False


def model_vibration(
    model: str, scenario: Scenario, sources: VibrationInputs | None = None
) -> tuple[VibrationResults, Any]:
    """Linearize ``model`` of ``scenario`` and run the whole vibration analysis: modes,
    FRF, PSD and its random-response check, the modes named and sketched, the frequency
    maps over trolley position and fill level (``wall_time_s``: the analysis).
    Each step is logged (INFO) as it starts (``rigid5: linearize``, ``rigid5: modes``, ...).

    Returns the results and the multibody model's full linearization at the operating
    point (:func:`spreadsim.multibody.linearize.linearize_multibody`, whose mode shapes
    the stage writes), None for the other models."""
    t0 = time.perf_counter()
    vib = scenario.vibration
    sources = sources if sources is not None else VibrationInputs()
    record: dict[str, Any] = {}  # the multibody model's linearization at the operating point
    lin = _linear_models(model, scenario, record, sources)
    _log.info("%s: linearize", model)
    system = lin()
    slosh_source = slosh_model_source(system)
    _check_frf_input(model, vib, system)
    x0 = system.operating_point.trolley_position_m
    x0 = float(x0 if x0 is not None else 0.5 * scenario.machine.beams.span)
    results = _analysed(model, system, vib, _random_response(model, scenario, x0), x0)
    reference = _name_modes(results, model, system, scenario, record)
    _frequency_maps(results, model, scenario, lin, reference, x0, sources.calibration)
    results.summary.model = model
    results.summary.slosh_model = slosh_source
    results.summary.wall_time_s = time.perf_counter() - t0  # with the writing added by write_vibration
    return results, record.get("operating_point")
