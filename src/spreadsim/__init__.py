"""spreadsim: dynamics of heavy-duty concrete spreaders and gantry machines."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("spreadsim")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

from .scenario import Scenario, ScenarioError, load_scenario, parse_scenario, scenario_hash

__all__ = ["__version__", "Scenario", "ScenarioError", "load_scenario", "parse_scenario", "scenario_hash"]
