"""The stages of the spreadsim chain, in dependency order, for ``spreadsim run``.

A stage is a function ``run(scenario, folder, options) -> summary`` that writes its
files into ``folder`` (a temporary folder made complete atomically by the caller) and
returns the scalars for ``summary.json``. Stages are referenced by import path so that
listing them imports nothing heavy.

Adding a stage is one entry appended to :data:`STAGES`::

    Stage("vibration", "natural frequencies, FRF, PSD, modal participation (paper Figs. 12-15)",
          "spreadsim.vibration.stage:run_stage",
          reads=("machine", "environment", "drive"),   # scenario sub-trees it reads
          after=("multibody",))                        # stages whose results it reads

``reads`` (dotted scenario keys) and ``after`` (upstream stage names) key the result
cache of ``spreadsim run``: the stage re-runs when one of those scenario values, an
upstream result, the stage's code or ``--fast`` changes. Leaving ``reads`` out
(``None``) keys the stage on the whole scenario, which is always safe; ``reads=()``
declares that it reads no scenario value at all. The folders of the upstream results
are in ``options.inputs[name]``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .scenario import Scenario

__all__ = ["Stage", "StageOptions", "STAGES", "stage_by_name", "ProgressCallback"]

#: ``callback(done, total, unit)``: a stage reports that ``done`` of ``total`` (in ``unit``,
#: e.g. ``"s simulated"`` or ``"iterations"``) is finished.
ProgressCallback = Callable[[float, float, str], None]


@dataclass(frozen=True)
class StageOptions:
    """Options every stage understands.

    Attributes
    ----------
    fast
        Coarse meshes and short times, for a first look.
    progress
        The stage may print its own progress (standalone commands); ``spreadsim run``
        sets it False and passes ``on_progress`` instead.
    inputs
        Upstream stage name -> folder of its completed result (the stage's ``after``).
    on_progress
        Progress sink of the chain's single progress display, or None.
    """

    fast: bool = False
    progress: bool = True
    inputs: Mapping[str, Path] = field(default_factory=dict)
    on_progress: ProgressCallback | None = None

    def progress_callback(self, total: float, unit: str = "s simulated") -> Callable[[float], None] | None:
        """A ``callback(done)`` reporting ``done`` of ``total`` to :attr:`on_progress` (None if unset)."""
        sink = self.on_progress
        if sink is None:
            return None

        def report(done: float) -> None:
            sink(float(done), float(total), unit)

        return report


#: Scenario keys a stage reads: dotted sub-tree names, or a function of the scenario for
#: reads that depend on a mode (e.g. the slosh stage reads ``drive.x`` only when loaded by
#: the drive's acceleration).
Reads = tuple[str, ...] | Callable[[Scenario], Iterable[str]] | None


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
    reads
        Dotted scenario keys (sub-trees) the stage reads; ``None`` (default): the whole
        scenario; ``()``: none. A callable ``reads(scenario)`` may return them.
    after
        Names of the stages whose results this stage reads (they run first).
    code
        Modules or packages whose source keys the cache, besides the target module
        itself (e.g. ``("spreadsim.fem", "spreadsim.plot.beam")``); empty (default): the
        target's whole package.
    estimate_s
        Typical wall time ``(fast, full)`` [s] on a 2-core machine, for the first ETA.
    """

    name: str
    description: str
    target: str  # "module:function"
    reads: Reads = None
    after: tuple[str, ...] = ()
    code: tuple[str, ...] = ()
    estimate_s: tuple[float, float] | None = None

    def load(self) -> Callable[[Scenario, Path, StageOptions], dict[str, Any]]:
        """Import and return the stage function."""
        module, function = self.target.split(":")
        return getattr(importlib.import_module(module), function)

    def scenario_keys(self, scenario: Scenario) -> tuple[str, ...] | None:
        """The dotted scenario keys this stage reads (``None``: the whole scenario)."""
        if self.reads is None:
            return None
        keys = self.reads(scenario) if callable(self.reads) else self.reads
        return tuple(sorted(set(keys)))


_SIMULATE_READS = ("machine", "environment", "initial", "drive", "excitation", "simulation")


def _slosh_reads(scenario: Scenario) -> tuple[str, ...]:
    keys = ("machine.hopper.geometry", "slosh", "concrete", "environment.gravity")
    if scenario.slosh.loading == "acceleration" and not scenario.slosh.acceleration_table:
        keys += ("drive.x",)  # the hopper follows the trapezoidal move of drive.x
    elif scenario.slosh.loading == "simulation":
        keys += _SIMULATE_READS  # the swaying hopper of a rigid5 simulation
    if (scenario.slosh.loading == "acceleration" and scenario.slosh.dimension == "3d"
            and not scenario.slosh.acceleration_table_y):
        keys += ("drive.y",)  # the 3D box follows the move of drive.y too
    return keys


STAGES: tuple[Stage, ...] = (
    Stage("equations", "Euler-Lagrange equations of rigid5 and flex7, LaTeX and rendered (paper eqs. 9-18)",
          "spreadsim.report.equations:run_stage", reads=(), code=("spreadsim.symbolic",), estimate_s=(40, 40)),
    Stage("simulate_rigid5", "5-DOF liquid-solid Lagrange model (paper eq. 9)", "spreadsim.simulate:stage_rigid5",
          reads=_SIMULATE_READS, code=("spreadsim.symbolic", "spreadsim.codegen", "spreadsim.plot.timeseries"), estimate_s=(10, 10)),
    Stage("simulate_flex7", "7-DOF rigid-flexible Lagrange model (paper §5)", "spreadsim.simulate:stage_flex7",
          reads=_SIMULATE_READS, code=("spreadsim.symbolic", "spreadsim.codegen", "spreadsim.plot.timeseries"), estimate_s=(5, 5)),
    Stage("slosh", "free-surface CFD of the concrete in the hopper (OpenFOAM interFoam, paper §7)", "spreadsim.slosh.stage:run_stage",
          reads=_slosh_reads, code=("spreadsim.slosh", "spreadsim.plot.slosh"), estimate_s=(15, 300)),
    Stage("beam", "beam FE chain: hex mesh, modes, Craig-Bampton, open modal file (paper §8)", "spreadsim.fem.stage:run_stage",
          reads=("machine.beams",), code=("spreadsim.fem", "spreadsim.section", "spreadsim.plot.beam"), estimate_s=(60, 240)),
    Stage("multibody", "flexible multibody model (exudyn): FFRF beams, wheel-rail contacts, servo drives, concrete loads (paper §8)",
          "spreadsim.multibody.stage:run_stage",
          reads=("machine", "environment", "initial", "drive", "excitation", "simulation", "multibody"),
          after=("beam",), code=("spreadsim.multibody", "spreadsim.cosim"), estimate_s=(60, 600)),
    Stage("vibration", "natural frequencies, FRF, PSD, modal participation and energy of each model (paper Figs. 12-15)",
          "spreadsim.vibration.stage:run_stage",
          reads=("machine", "environment", "drive", "initial.y", "concrete.density", "vibration", "multibody"), after=("beam",),
          code=("spreadsim.vibration", "spreadsim.symbolic", "spreadsim.codegen", "spreadsim.simulate", "spreadsim.hopper",
                "spreadsim.plot.vibration", "spreadsim.multibody"),
          estimate_s=(60, 300)),
)


def stage_by_name(name: str) -> Stage:
    """The stage called ``name`` in :data:`STAGES` (``KeyError`` if none)."""
    for stage in STAGES:
        if stage.name == name:
            return stage
    raise KeyError(name)
