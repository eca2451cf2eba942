"""spreadsim: dynamics of heavy-duty concrete spreaders and gantry machines.

The public API in one import (``docs/api.md``)::

    import spreadsim

    scenario = spreadsim.load_scenario(None)              # the paper's spreader
    run = spreadsim.simulate("rigid5", scenario)          # Lagrange model, compiled
    system = spreadsim.linearize("flex7", scenario)       # linear model at rest
    modes = spreadsim.beam_modes(scenario, fast=True)     # beam FE chain

Every name is imported on first use, so that ``import spreadsim`` (and the command
line's ``--help``) starts without numpy, sympy, numba or exudyn.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .version import __version__ as __version__

if TYPE_CHECKING:  # the same names, for type checkers and editors
    from .fem.beam import beam_modes as beam_modes
    from .lagrange.linearize import linearize as linearize
    from .lagrange.simulation import SimulationResults as SimulationResults
    from .linear.system import SecondOrderSystem as SecondOrderSystem
    from .machine.models import simulate as simulate
    from .machine.models import simulate_batch as simulate_batch
    from .machine.models import simulate_multibody as simulate_multibody
    from .machine.slosh_case import slosh_case as slosh_case
    from .multibody.linearize import linearize_multibody as linearize_multibody
    from .report.run import run_chain as run_chain
    from .scenario import Scenario as Scenario
    from .scenario import ScenarioError as ScenarioError
    from .scenario import load_scenario as load_scenario
    from .scenario import parse_scenario as parse_scenario
    from .scenario import scenario_hash as scenario_hash
    from .scenario import with_values as with_values
    from .slosh.solve import solve_slosh as solve_slosh
    from .symbolic.models import equations as equations
    from .vibration.analysis import vibration_analysis as vibration_analysis

#: public name -> (module, name in it)
_PUBLIC: dict[str, tuple[str, str]] = {
    "Scenario": ("scenario", "Scenario"),
    "ScenarioError": ("scenario", "ScenarioError"),
    "load_scenario": ("scenario", "load_scenario"),
    "parse_scenario": ("scenario", "parse_scenario"),
    "scenario_hash": ("scenario", "scenario_hash"),
    "with_values": ("scenario", "with_values"),
    "equations": ("symbolic.models", "equations"),
    "simulate": ("machine.models", "simulate"),
    "simulate_batch": ("machine.models", "simulate_batch"),
    "SimulationResults": ("lagrange.simulation", "SimulationResults"),
    "beam_modes": ("fem.beam", "beam_modes"),
    "slosh_case": ("machine.slosh_case", "slosh_case"),
    "solve_slosh": ("slosh.solve", "solve_slosh"),
    "simulate_multibody": ("machine.models", "simulate_multibody"),
    "linearize_multibody": ("multibody.linearize", "linearize_multibody"),
    "linearize": ("lagrange.linearize", "linearize"),
    "vibration_analysis": ("vibration.analysis", "vibration_analysis"),
    "SecondOrderSystem": ("linear.system", "SecondOrderSystem"),
    "run_chain": ("report.run", "run_chain"),
}

__all__ = ["__version__", *_PUBLIC]


def __getattr__(name: str) -> Any:
    """Import a public name on first use."""
    if name in _PUBLIC:
        import importlib

        module, attribute = _PUBLIC[name]
        value = getattr(importlib.import_module(f".{module}", __name__), attribute)
        globals()[name] = value  # a submodule imported later does not shadow it
        return value
    raise AttributeError(f"module 'spreadsim' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
