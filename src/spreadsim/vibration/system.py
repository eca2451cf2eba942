"""Linear second-order systems: the common currency of the vibration analysis.

Every model (the analytic rigid5 / flex7, the multibody model, a hand-built test
system) is linearized into a :class:`SecondOrderSystem`

    M q̈ + C q̇ + K q = B u,        y = Cd q + Cv q̇ + Ca q̈,

so that modes, frequency responses, spectra and energy tables are computed by one
piece of code, whatever the model.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["SecondOrderSystem"]


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class SecondOrderSystem:
    """``M q̈ + C q̇ + K q = B u`` with outputs ``y = Cd q + Cv q̇ + Ca q̈``.

    Parameters
    ----------
    M, C, K : (n, n) arrays
        Mass [kg, kg m, kg m²], damping and stiffness matrices in the model's
        coordinates (SI units of each coordinate).
    B : (n, n_u) array
        Input matrix: generalized force of a unit of each input.
    coordinates : tuple of str
        Name of each coordinate, e.g. ``("x", "y", "l", "theta_x", "theta_y")``.
    inputs : tuple of str
        Name of each input, e.g. ``("f_x", "f_y", "F_hx", "F_hy", "F_hz")``.
    outputs : tuple of str
        Name of each output row of ``Cd, Cv, Ca``.
    Cd, Cv, Ca : (n_y, n) arrays
        Output matrices on displacement, velocity and acceleration.
    units : mapping
        Unit of each coordinate, input and output name.
    operating_point : mapping
        Description of where the model was linearized (model, positions [m], ...).
    mass_parts, damping_parts, stiffness_parts : mapping of str to (n, n) arrays
        Contribution of each part (trolley, hopper, beams, suspension, ...) to
        ``M``, ``C`` and ``K``; each family sums to its matrix. Empty if unknown.
    rigid_directions : mapping of str to (n,) arrays
        Influence vector of a unit rigid translation of the machine along ``"X"``,
        ``"Y"``, ``"Z"`` in the coordinates, for modal effective masses.
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    B: np.ndarray
    coordinates: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    Cd: np.ndarray
    Cv: np.ndarray
    Ca: np.ndarray
    units: Mapping[str, str] = field(default_factory=dict)
    operating_point: Mapping[str, Any] = field(default_factory=dict)
    mass_parts: Mapping[str, np.ndarray] = field(default_factory=dict)
    damping_parts: Mapping[str, np.ndarray] = field(default_factory=dict)
    stiffness_parts: Mapping[str, np.ndarray] = field(default_factory=dict)
    rigid_directions: Mapping[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.coordinates)
        for name in ("M", "C", "K"):
            a = _frozen(getattr(self, name))
            if a.shape != (n, n):
                raise ValueError(f"SecondOrderSystem.{name}: shape {a.shape}, expected ({n}, {n})")
            object.__setattr__(self, name, a)
        b = _frozen(np.reshape(self.B, (n, -1)) if np.size(self.B) else np.zeros((n, 0)))
        if b.shape[1] != len(self.inputs):
            raise ValueError(f"SecondOrderSystem.B: {b.shape[1]} columns for {len(self.inputs)} inputs")
        object.__setattr__(self, "B", b)
        n_y = len(self.outputs)
        for name in ("Cd", "Cv", "Ca"):
            a = _frozen(np.reshape(getattr(self, name), (n_y, n)) if n_y else np.zeros((0, n)))
            object.__setattr__(self, name, a)
        for family in ("mass_parts", "damping_parts", "stiffness_parts", "rigid_directions"):
            parts = {k: _frozen(v) for k, v in getattr(self, family).items()}
            object.__setattr__(self, family, parts)
        if not np.all(np.isfinite(self.M)) or not np.all(np.isfinite(self.K)) or not np.all(np.isfinite(self.C)):
            raise ValueError("SecondOrderSystem: non-finite entries in M, C or K")

    @property
    def n(self) -> int:
        """Number of coordinates."""
        return len(self.coordinates)

    def input_index(self, name: str) -> int:
        """Column of ``B`` of input ``name`` (``KeyError`` naming the choices)."""
        try:
            return self.inputs.index(name)
        except ValueError:
            raise KeyError(f"unknown input {name!r}; choose from {', '.join(self.inputs)}") from None

    def output_index(self, name: str) -> int:
        """Row of ``Cd, Cv, Ca`` of output ``name`` (``KeyError`` naming the choices)."""
        try:
            return self.outputs.index(name)
        except ValueError:
            raise KeyError(f"unknown output {name!r}; choose from {', '.join(self.outputs)}") from None
