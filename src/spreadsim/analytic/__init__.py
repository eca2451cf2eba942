"""Deprecated: the Lagrange models as numbers are :mod:`spreadsim.lagrange` (renamed after 0.1.0).

``import spreadsim.analytic.simulation`` and the other submodules still work for this
release and warn; they are the modules of :mod:`spreadsim.lagrange` under their old names.
"""

from __future__ import annotations

import importlib
import sys
import warnings

warnings.warn(
    "spreadsim.analytic is renamed spreadsim.lagrange; the old name goes in the next release",
    DeprecationWarning,
    stacklevel=2,
)

_SUBMODULES = ("checks", "drive", "energy", "inputs", "linearize", "shaping", "simulation")
for _name in _SUBMODULES:
    sys.modules[f"{__name__}.{_name}"] = importlib.import_module(f"spreadsim.lagrange.{_name}")
