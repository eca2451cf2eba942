"""The stages of the spreadsim chain, in dependency order, for ``spreadsim run``.

A stage is a function ``run(scenario, folder, options) -> summary`` that writes its
files into ``folder`` (a temporary folder made complete atomically by the caller) and
returns the scalars for ``summary.json``. Stages are referenced by import path so that
listing them imports nothing heavy.

Adding a stage is one entry appended to :data:`STAGES`::

    Stage("vibration", "natural frequencies, FRF, PSD, modal participation (paper Figs. 12-15)",
          "spreadsim.stages.vibration:run_stage",
          after=("beam",),                       # stages whose results it needs
          uses=("slosh",),                       # stages whose results it takes if present
          produces={"linear_model": "flex7/statespace.json"})

What a stage consumes from other stages is an *artifact* (:mod:`spreadsim.artifacts`):
a file another stage declared in ``produces``, handed over in ``options.inputs``
(:class:`~spreadsim.artifacts.StageInputs`) and asked for by name
(``options.inputs.get("beam.modal_file")``). Nothing is passed by editing the scenario.

The cache of ``spreadsim run`` needs no declaration: it records which scenario values
and artifacts the stage read while it ran, and the import closure of its module is its
code (:mod:`spreadsim.chain.cache`).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from spreadsim.artifacts import StageOptions
from spreadsim.scenario import Scenario

__all__ = ["Stage", "STAGES", "stage_by_name"]


@dataclass(frozen=True)
class Stage:
    """One stage of the chain.

    Attributes
    ----------
    name
        Folder name under ``OUT/`` and the name of ``--only``/``--skip``.
    description
        One line for the progress display and the report.
    target
        ``"module:function"`` of ``run(scenario, folder, options) -> summary``.
    after
        Stages whose results this stage needs (they run first; without them it is skipped).
    uses
        Stages whose results this stage takes when they are there (they run first; without
        them it runs on its fallbacks and says so in its summary).
    produces
        Artifact name -> file inside the stage's folder that other stages may consume
        (as ``"<stage>.<artifact>"``).
    estimate_s
        Typical wall time ``(fast, full)`` [s] on a 2-core machine, for the first ETA (measured: docs/benchmarks.md).
    summary_keys
        The top-level keys of the summary the stage function returns, whatever the scenario:
        the responses a study of the stage may name (checked before the study starts);
        empty: not declared, a study's responses are then checked on its first points.
    """

    name: str
    description: str
    target: str  # "module:function"
    after: tuple[str, ...] = ()
    uses: tuple[str, ...] = ()
    produces: Mapping[str, str] = field(default_factory=dict)
    estimate_s: tuple[float, float] | None = None
    summary_keys: tuple[str, ...] = ()

    @property
    def module(self) -> str:
        """The module of :attr:`target`."""
        return self.target.split(":")[0]

    @property
    def upstream(self) -> tuple[str, ...]:
        """Every stage that runs before this one for it (:attr:`after` and :attr:`uses`)."""
        return (*self.after, *self.uses)

    def load(self) -> Callable[[Scenario, Path, StageOptions], dict[str, Any]]:
        """Import and return the stage function."""
        module, function = self.target.split(":")
        return getattr(importlib.import_module(module), function)


#: Summary keys of both analytic simulations; flex7 adds its beam's.
_SIMULATE_KEYS = (
    "checks",
    "energy_change_J",
    "energy_drift_note",
    "energy_drift_rel",
    "fast_changes",
    "final_x_m",
    "final_y_m",
    "model",
    "move_end_s",
    "peak_f_x_N",
    "peak_f_y_N",
    "peak_sway_x_m",
    "peak_theta_x_rad",
    "peak_theta_y_rad",
    "residual_sway_amplitude_m",
    "residual_sway_amplitude_rad",
    "residual_theta_x_rad",
    "residual_theta_y_rad",
    "solver",
    "t_end_s",
    "timing_s",
    "wall_time_s",
)

STAGES: tuple[Stage, ...] = (
    Stage(
        "equations",
        "Euler-Lagrange equations of rigid5 and flex7, LaTeX and rendered (paper eqs. 9-18)",
        "spreadsim.stages.equations:run_stage",
        estimate_s=(8, 8),
    ),
    Stage(
        "simulate_rigid5",
        "5-DOF liquid-solid Lagrange model (paper eq. 9)",
        "spreadsim.stages.simulate:stage_rigid5",
        produces={"summary": "summary.json", "timeseries": "timeseries.nc"},
        estimate_s=(10, 10),
        summary_keys=_SIMULATE_KEYS,
    ),
    Stage(
        "simulate_flex7",
        "7-DOF rigid-flexible Lagrange model (paper §5)",
        "spreadsim.stages.simulate:stage_flex7",
        produces={"summary": "summary.json"},
        estimate_s=(5, 5),
        summary_keys=(*_SIMULATE_KEYS, "min_z_m", "peak_theta_M_rad", "peak_z_m"),
    ),
    Stage(
        "slosh",
        "free-surface CFD of the concrete in the hopper (OpenFOAM interFoam, paper §7)",
        "spreadsim.stages.slosh:run_stage",
        produces={
            "slosh_model": "slosh_model.json",
            "loads": "loads.csv",
            "summary": "summary.json",
            "netcdf": "slosh.nc",
        },
        estimate_s=(20, 90),
    ),
    Stage(
        "beam",
        "beam FE chain: hex mesh, modes, Craig-Bampton, open modal file (paper §8)",
        "spreadsim.stages.fem:run_stage",
        produces={"modal_file": "beam_modal.npz"},
        estimate_s=(10, 40),
        summary_keys=(
            "analytic_ss_hz",
            "beam_mass_kg",
            "checks",
            "craig_bampton",
            "effective_mass_kg",
            "element",
            "fast_changes",
            "first_frequency_by_class_hz",
            "frequencies_hz",
            "mesh_volume_relative_error",
            "modal_file",
            "mode_classes",
            "n_dofs",
            "n_elements",
            "n_nodes",
            "support",
            "tie",
            "timing_s",
            "timoshenko_1d_classes",
            "timoshenko_1d_hz",
            "wall_time_s",
        ),
    ),
    Stage(
        "multibody",
        "flexible multibody model (exudyn): flexible beams, wheel-rail contacts, servo drives, concrete loads from the CFD (paper §8)",
        "spreadsim.stages.multibody:run_stage",
        after=("beam",),
        uses=("slosh", "simulate_rigid5", "simulate_flex7"),
        estimate_s=(15, 30),
    ),
    Stage(
        "vibration",
        "natural frequencies, FRF, PSD, modal participation and energy of each model (paper Figs. 12-15)",
        "spreadsim.stages.vibration:run_stage",
        after=("beam",),
        uses=("slosh",),
        estimate_s=(20, 30),
    ),
    Stage(
        "plan",
        "input-shaped moves against the trapezoid on flex7, when the scenario names a shaper (docs/motion.md)",
        "spreadsim.stages.plan:run_stage",
        estimate_s=(5, 5),
    ),
)


def stage_by_name(name: str) -> Stage:
    """The stage called ``name`` in :data:`STAGES` (``KeyError`` if none)."""
    for stage in STAGES:
        if stage.name == name:
            return stage
    raise KeyError(name)
