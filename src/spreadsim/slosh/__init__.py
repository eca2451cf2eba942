"""Free-surface CFD of the concrete in the hopper (OpenFOAM interFoam), driven from Python.

The nouns: :class:`~spreadsim.slosh.case.SloshCase` (what to compute),
:func:`~spreadsim.slosh.solve.solve_slosh` (the verb: write, mesh, run, read) and
:class:`~spreadsim.slosh.result.SloshResult` (time series, profiles, loads, summary).
:func:`spreadsim.slosh_case` (a stage adapter above this package) builds the case of a scenario;
:class:`~spreadsim.slosh.subsystem.SloshSubsystem` advances the CFD in macro-steps for a
co-simulation master, and :class:`~spreadsim.slosh.equivalent.EquivalentSloshModel` is the
cheap spring-mass model with the same ``init / step / outputs`` (docs/slosh.md).
OpenFOAM is only needed when a case is solved.
"""

from __future__ import annotations

from .case import SloshCase
from .equivalent import EquivalentSloshModel
from .foam import write_case
from .mesh import ColumnMesh, HopperSection
from .result import SloshResult
from .rheology import Rheology, yield_stress_from_slump_flow
from .solve import solve_slosh
from .subsystem import SloshSubsystem

__all__ = [
    "SloshCase",
    "write_case",
    "ColumnMesh",
    "HopperSection",
    "SloshResult",
    "Rheology",
    "yield_stress_from_slump_flow",
    "solve_slosh",
    "SloshSubsystem",
    "EquivalentSloshModel",
]
