"""The numeric inputs of one run of the compiled kernel of the Lagrange models.

Owns :class:`NumericInputs`, the arrays in the kernel's layout that
:func:`spreadsim.lagrange.simulation.numeric_inputs` assembles from a scenario and that
both the integration (:mod:`spreadsim.lagrange.simulation`) and the energy account
(:mod:`spreadsim.lagrange.energy`) read. It sits below both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["NumericInputs"]


@dataclass(frozen=True)
class NumericInputs:
    """Everything the compiled kernel needs for one run (arrays in kernel layout)."""

    model: str
    state0: np.ndarray
    params: np.ndarray
    drive: np.ndarray
    tables: np.ndarray
    loads: np.ndarray
    limits: np.ndarray
    breaks: np.ndarray
    t_out: np.ndarray
    move_end: float
    rtol: float
    atol: float
    max_steps: int
