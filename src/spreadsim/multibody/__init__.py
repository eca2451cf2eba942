"""Flexible multibody model of the spreader in exudyn (paper §8, the Adams stage).

Public API: :func:`simulate_multibody` (run the model), :class:`MultibodySubsystem`
(init/step/outputs for a co-simulation master), :func:`load_flexible_beam` (a cart beam
from the FE stage's modal file), :func:`build_model` and
:func:`~spreadsim.multibody.linearize.linearized_system`.
"""

from __future__ import annotations

from .flexbody import FlexibleBeam, load_flexible_beam
from .model import SpreaderModel, build_model
from .results import MultibodyResults
from .simulate import simulate_multibody
from .subsystem import MultibodySubsystem

__all__ = [
    "FlexibleBeam",
    "load_flexible_beam",
    "SpreaderModel",
    "build_model",
    "MultibodyResults",
    "MultibodySubsystem",
    "simulate_multibody",
]
