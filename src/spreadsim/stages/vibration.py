"""Vibration stage: read the artifacts a model's analysis takes, run it
(:func:`spreadsim.machine.vibration.model_vibration`), write the results.

Used by ``spreadsim vibration`` (one model) and by ``spreadsim run`` (the analytic
models, plus the multibody model when its package is installed). The multibody model's
flexible beams need the modal file (``multibody.modal_file`` or the artifact
``beam.modal_file``); ``spreadsim vibration --model multibody`` without ``--modal-file``
obtains it by running the chain's ``beam`` stage (:func:`spreadsim.standalone.vibration_results`).
"""

from __future__ import annotations

import dataclasses
import functools
import logging
import time
from pathlib import Path
from typing import Any

from spreadsim.artifacts import StageInputs, StageOptions
from spreadsim.lagrange.linearize import DISPLACEMENT_INPUTS
from spreadsim.machine.beams import modal_file_path
from spreadsim.machine.vibration import (
    VibrationInputs,
    model_vibration,
    random_response_scenario,
)
from spreadsim.machine.vibration import multibody_available as _multibody_available
from spreadsim.model_names import VIBRATION_MODELS
from spreadsim.results import provenance, write_summary
from spreadsim.scenario import Scenario, ScenarioError, with_values
from spreadsim.symbolic.models import MODELS
from spreadsim.verdicts import fast_changes
from spreadsim.vibration.analysis import VibrationResults
from spreadsim.vibration.checks import vibration_checks
from spreadsim.vibration.naming import write_mode_table

__all__ = [
    "VIBRATION_MODELS",
    "vibration_results",
    "write_vibration",
    "run_stage",
    "random_response_scenario",
    "FAST_LIMITS",
]

_log = logging.getLogger(__name__)


#: The most a fast run (``--fast``) uses of each ``vibration`` setting.
FAST_LIMITS: dict[str, float] = {
    "random_duration": 40.0,
    "welch_segment": 5.0,
    "campbell_positions": 5,
    "n_frequencies": 300,
}


def _fast_settings(vib: Any) -> dict[str, Any]:
    """The ``vibration`` settings of a fast run (each at most :data:`FAST_LIMITS`)."""
    return {k: min(getattr(vib, k), type(getattr(vib, k))(limit)) for k, limit in FAST_LIMITS.items()}


def _fast_scenario(scenario: Scenario) -> Scenario:
    """``scenario`` with the ``vibration`` settings of a fast run (:func:`_fast_settings`),
    validated like a scenario file's."""
    return with_values(scenario, {f"vibration.{k}": v for k, v in _fast_settings(scenario.vibration).items()})


def vibration_inputs(model: str, scenario: Scenario, inputs: StageInputs | None) -> VibrationInputs:
    """What the analysis of ``model`` takes from the artifacts: the modal file of the
    multibody model's flexible beams (``multibody.modal_file`` or ``beam.modal_file``) and,
    with ``vibration.slosh_modes``, the slosh stage's calibration (``slosh.slosh_model``;
    the user's when given on the command line). Only what the analysis uses is read."""
    modal = modal_file_path(scenario, inputs) if model == "multibody" and _multibody_available() else None
    calibration = inputs.get("slosh.slosh_model") if inputs is not None and scenario.vibration.slosh_modes else None
    explicit = bool(inputs is not None and inputs.origin("slosh.slosh_model") == "command line")
    return VibrationInputs(modal, calibration, explicit)


def vibration_results(
    model: str, scenario: Scenario, *, fast: bool = False, inputs: StageInputs | None = None
) -> VibrationResults:
    """Linearize ``model`` of ``scenario`` and run the whole vibration analysis
    (:func:`~spreadsim.machine.vibration.model_vibration`), the multibody model's
    mode-shape files to write (``results.mode_files``).

    ``fast`` shortens the random-response check (40 s, 5 s Welch segments), uses 5
    map positions and 300 base frequencies. ``inputs``: artifacts of other stages
    (``beam.modal_file`` for the multibody model's flexible beams, ``slosh.slosh_model``).
    Each step is logged (INFO) as it starts (``rigid5: linearize``, ``rigid5: modes``, ...).
    """
    if fast:
        scenario = _fast_scenario(scenario)
    results, operating_point = model_vibration(model, scenario, vibration_inputs(model, scenario, inputs))
    if operating_point is not None:  # the multibody model: its mode shapes on the machine's parts
        from spreadsim.plot.multibody import write_mode_shapes

        results.mode_files = functools.partial(write_mode_shapes, operating_point, results.damped.shapes, results.modes)
    return results


def write_vibration(results: VibrationResults, folder: Path, scenario: Scenario, plots: bool = True) -> dict[str, Any]:
    """Write data, (``plots``) figures and mode-shape files, and ``summary.json`` of one
    model's analysis into ``folder`` (``wall_time_s``: the analysis and the writing), with
    the analysis' ``checks`` (:func:`~spreadsim.vibration.checks.vibration_checks`)."""
    from spreadsim.plot.vibration import plot_vibration

    t0 = time.perf_counter()
    results.write(folder, scenario=scenario)
    if results.mode_rows:
        write_mode_table(results.mode_rows, Path(folder) / "mode_table.csv")
    figures = plot_vibration(results, folder) if plots else []
    summary = dataclasses.replace(results.summary)
    summary.figures = [p.name for p in figures]
    if results.mode_files is not None and plots:
        pvd = results.mode_files(Path(folder) / "mode_shapes")
        summary.mode_shape_files = str(pvd.relative_to(folder))
    summary.checks = tuple(vibration_checks(str(summary.model), scenario, summary))
    summary.provenance = provenance(scenario, stage="vibration", model=summary.model)
    summary.wall_time_s = float(summary.wall_time_s or 0.0) + time.perf_counter() - t0
    write_summary(folder, summary.to_json())
    return summary.to_json()


def run_stage(scenario: Scenario, folder: Path, options: StageOptions) -> dict[str, Any]:
    """``spreadsim run`` stage: vibration analysis of rigid5, flex7 (and multibody if installed).

    Each model writes into ``folder/<model>/``; the stage summary holds each model's
    summary and repeats flex7's headline keys at the top level. With a rail input
    (``vibration.frf_input`` in :data:`~spreadsim.model_names.DISPLACEMENT_INPUTS`) the models without it are
    skipped, their entry giving the reason; the headline keys then come from the first
    model that has it (``headline_model``).
    """
    models = list(MODELS) + (["multibody"] if _multibody_available() else [])
    summary: dict[str, Any] = {"models": {}, "checks": []}
    for model in models:  # each step is logged (INFO), into the chain's stage log
        sub = folder / model
        try:
            res = vibration_results(model, scenario, fast=options.fast, inputs=options.inputs)
        except ScenarioError as exc:
            if exc.key == "vibration.frf_input" and scenario.vibration.frf_input in DISPLACEMENT_INPUTS:
                summary["models"][model] = {"skipped": exc.message}
                continue
            raise
        sub.mkdir(parents=True, exist_ok=True)
        summary["models"][model] = write_vibration(res, sub, scenario)
        summary["checks"] += summary["models"][model]["checks"]
        m = summary["models"][model]
        _log.info(
            "vibration %s: %d coordinates, %d oscillatory modes in the band (%s), %.1f s",
            model,
            len(m.get("normal_frequencies_hz") or []),
            len(m.get("frequencies_hz") or []),
            ", ".join(
                f"{name} {f:.3g} Hz"
                for name, f in list(zip(m.get("mode_names") or [], m.get("frequencies_hz") or []))[:4]
            ),
            float(m.get("wall_time_s") or 0.0),
        )
    if options.fast:
        vib = scenario.vibration
        summary["fast_changes"] = fast_changes(
            {f"vibration.{k}": (getattr(vib, k), v) for k, v in _fast_settings(vib).items()}
        )
    done = [m for m in ("flex7", *models) if "skipped" not in summary["models"][m]]
    head = summary["models"][done[0]]
    summary["headline_model"] = done[0]
    for key in (
        "frequencies_hz",
        "damping_ratios",
        "mode_labels",
        "frf_peak_frequency_hz",
        "frf_peak_magnitude",
        "frf_peak_unit",
    ):
        summary[key] = head[key]
    return summary
