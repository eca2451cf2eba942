"""The stages of the spreadsim chain, in dependency order, for ``spreadsim run``.

A stage is a function ``run(scenario, folder, options) -> summary`` that writes its
files into ``folder`` (a temporary folder made complete atomically by the caller) and
returns the scalars for ``summary.json``. Stages are referenced by import path so that
listing them imports nothing heavy.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .scenario import Scenario

__all__ = ["Stage", "StageOptions", "STAGES", "stage_by_name"]


@dataclass(frozen=True)
class StageOptions:
    """Options every stage understands; ``fast`` asks for coarse meshes and short times."""

    fast: bool = False
    progress: bool = True


@dataclass(frozen=True)
class Stage:
    name: str
    description: str
    target: str  # "module:function"

    def load(self) -> Callable[[Scenario, Path, StageOptions], dict[str, Any]]:
        module, function = self.target.split(":")
        return getattr(importlib.import_module(module), function)


STAGES: tuple[Stage, ...] = (
    Stage("simulate_rigid5", "5-DOF liquid-solid Lagrange model (paper eq. 9)", "spreadsim.simulate:stage_rigid5"),
    Stage("simulate_flex7", "7-DOF rigid-flexible Lagrange model (paper §5)", "spreadsim.simulate:stage_flex7"),
    Stage("slosh", "free-surface CFD of the concrete in the hopper (OpenFOAM interFoam, paper §7)", "spreadsim.slosh.stage:run_stage"),
    Stage("beam", "beam FE chain: hex mesh, modes, Craig-Bampton, open modal file (paper §8)", "spreadsim.fem.stage:run_stage"),
)


def stage_by_name(name: str) -> Stage:
    for stage in STAGES:
        if stage.name == name:
            return stage
    raise KeyError(name)
