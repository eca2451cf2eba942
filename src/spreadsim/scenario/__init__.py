"""Scenario files: schema, TOML loading, ``--set`` overrides and validation.

A scenario describes one machine and one job in SI units (angles in radians).
It is validated into a frozen, typed tree of pydantic models; unknown keys, wrong
types, non-finite numbers and physically impossible values are rejected with a
:class:`ScenarioError` that names the dotted key and what is accepted.

The defaults are the paper's spreader (Zhang et al. 2021) completed with assumed
values; ``docs/scenario.md`` lists every assumed value and the reason for it.

The package's modules, each re-exported here:

* :mod:`~spreadsim.scenario.schema`: the tables of a scenario and their defaults;
* :mod:`~spreadsim.scenario.reading`: the recording of the values a stage reads;
* :mod:`~spreadsim.scenario.loading`: a scenario from a file, a dict or another scenario;
* :mod:`~spreadsim.scenario.overrides`: ``--set`` and dotted keys;
* :mod:`~spreadsim.scenario.physics`: the cross-field checks;
* :mod:`~spreadsim.scenario.limits`: the magnitudes that make sense by unit;
* :mod:`~spreadsim.scenario.timetable`: the time tables;
* :mod:`~spreadsim.scenario.errors`: :class:`ScenarioError`.
"""

from __future__ import annotations

from .errors import ScenarioError
from .limits import RANGES, UNIT_FLOORS, UNIT_LIMITS
from .limits import _unit as _unit  # private, read by tests/test_bad_inputs.py
from .loading import default_scenario_text, load_scenario, parse_scenario, scenario_hash, with_values
from .overrides import apply_overrides, dotted_value, set_dotted
from .physics import LINEAR_INPUTS, LINEAR_OUTPUTS, YIELD_RATE_LIMIT
from .schema import (
    BeamMesh,
    Beams,
    Cart,
    Concrete,
    Damping,
    Drive,
    Drives,
    Environment,
    Excitation,
    Frame,
    Hopper,
    HopperGeometry,
    Initial,
    Machine,
    Material,
    Multibody,
    PositiveFloat,
    Scenario,
    Section,
    Simulation,
    Slosh,
    Trolley,
    Vibration,
)
from .timetable import TIME_TABLES, TimeTable, check_time_table

__all__ = [
    "Scenario",
    "ScenarioError",
    "load_scenario",
    "parse_scenario",
    "default_scenario_text",
    "apply_overrides",
    "scenario_hash",
    "dotted_value",
    "set_dotted",
    "with_values",
    "TimeTable",
    "TIME_TABLES",
    "check_time_table",
    # the schema's tables and the limits, importable from here as before the split
    "BeamMesh",
    "Beams",
    "Cart",
    "Concrete",
    "Damping",
    "Drive",
    "Drives",
    "Environment",
    "Excitation",
    "Frame",
    "Hopper",
    "HopperGeometry",
    "Initial",
    "Machine",
    "Material",
    "Multibody",
    "PositiveFloat",
    "Section",
    "Simulation",
    "Slosh",
    "Trolley",
    "Vibration",
    "LINEAR_INPUTS",
    "LINEAR_OUTPUTS",
    "RANGES",
    "UNIT_FLOORS",
    "UNIT_LIMITS",
    "YIELD_RATE_LIMIT",
]
