"""The names of spreadsim's models and of the displacement inputs of their linear models,
importable without importing the models (the command line lists them in its help)."""

from __future__ import annotations

__all__ = ["ANALYTIC_MODELS", "VIBRATION_MODELS", "RAIL_INPUTS", "DISPLACEMENT_INPUTS"]

#: The Lagrange models of the paper: the 5-DOF liquid-solid model (§3-4) and the 7-DOF
#: rigid-flexible model (§5).
ANALYTIC_MODELS: tuple[str, ...] = ("rigid5", "flex7")

#: Models the vibration analysis linearizes.
VIBRATION_MODELS: tuple[str, ...] = (*ANALYTIC_MODELS, "multibody")

#: rail-profile / support displacement inputs [m] of a linear model (flex7 only: rigid5 has
#: rigid rails and no vertical trolley coordinate, so it has no such inputs)
RAIL_INPUTS: tuple[str, ...] = ("r_left", "r_right")
#: displacement inputs of any linear model: the rail profiles, and the ground motion under
#: the cart wheels (the multibody model only)
DISPLACEMENT_INPUTS: tuple[str, ...] = (*RAIL_INPUTS, "ground_z")
