"""Linear second-order systems: the common currency of the vibration analysis.

Every model (the analytic rigid5 / flex7, the multibody model, a hand-built test
system) is linearized into a :class:`SecondOrderSystem`

    M q̈ + C q̇ + K q = B u + Bv u̇,        y = Cd q + Cv q̇ + Ca q̈ + Du u,

so that modes, frequency responses, spectra and energy tables are computed by one
piece of code, whatever the model. ``Bv`` and ``Du`` are zero for force inputs; a
prescribed displacement through a damper (a rail profile under the beam's damper)
has an input-rate term ``Bv u̇``, and an output measured relative to it (the beam
deflection ``w − r``) a direct term ``Du u``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .operating import OperatingPoint

__all__ = ["SecondOrderSystem"]


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class SecondOrderSystem:
    """``M q̈ + C q̇ + K q = B u + Bv u̇`` with outputs ``y = Cd q + Cv q̇ + Ca q̈ + Du u``.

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
    operating_point : OperatingPoint
        Where the model was linearized: hopper mass, positions, slosh modes typed, the
        rest as the model describes it (:class:`~spreadsim.linear.operating.OperatingPoint`;
        a plain mapping of its entries is read into one).
    mass_parts, damping_parts, stiffness_parts : mapping of str to (n, n) arrays
        Contribution of each part (trolley, hopper, beams, suspension, ...) to
        ``M``, ``C`` and ``K``; each family sums to its matrix. Empty if unknown.
    rigid_directions : mapping of str to (n,) arrays
        Influence vector of a unit rigid translation of the machine along ``"X"``,
        ``"Y"``, ``"Z"`` in the coordinates, for modal effective masses.
    Bv : (n, n_u) array, optional
        Input-rate matrix: generalized force of a unit rate of each input (a damper
        ``c`` between the structure and a prescribed displacement gives ``c ∂w/∂q``).
        Default zeros.
    Du : (n_y, n_u) array, optional
        Direct feed-through of the inputs into the outputs (an output measured
        relative to a prescribed displacement). Default zeros.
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
    operating_point: OperatingPoint = field(default_factory=OperatingPoint)
    mass_parts: Mapping[str, np.ndarray] = field(default_factory=dict)
    damping_parts: Mapping[str, np.ndarray] = field(default_factory=dict)
    stiffness_parts: Mapping[str, np.ndarray] = field(default_factory=dict)
    rigid_directions: Mapping[str, np.ndarray] = field(default_factory=dict)
    Bv: np.ndarray | None = None
    Du: np.ndarray | None = None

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
        n_u = len(self.inputs)
        bv = np.zeros((n, n_u)) if self.Bv is None else np.asarray(self.Bv, dtype=float)
        if bv.shape != (n, n_u):
            raise ValueError(f"SecondOrderSystem.Bv: shape {bv.shape}, expected ({n}, {n_u})")
        object.__setattr__(self, "Bv", _frozen(bv))
        n_y = len(self.outputs)
        for name in ("Cd", "Cv", "Ca"):
            a = _frozen(np.reshape(getattr(self, name), (n_y, n)) if n_y else np.zeros((0, n)))
            object.__setattr__(self, name, a)
        du = np.zeros((n_y, n_u)) if self.Du is None else np.asarray(self.Du, dtype=float)
        if du.shape != (n_y, n_u):
            raise ValueError(f"SecondOrderSystem.Du: shape {du.shape}, expected ({n_y}, {n_u})")
        object.__setattr__(self, "Du", _frozen(du))
        object.__setattr__(self, "operating_point", OperatingPoint.from_json(self.operating_point))
        for family in ("mass_parts", "damping_parts", "stiffness_parts", "rigid_directions"):
            parts = {k: _frozen(v) for k, v in getattr(self, family).items()}
            object.__setattr__(self, family, parts)
        if not np.all(np.isfinite(self.M)) or not np.all(np.isfinite(self.K)) or not np.all(np.isfinite(self.C)):
            raise ValueError("SecondOrderSystem: non-finite entries in M, C or K")
        if not np.all(np.isfinite(self.B)) or not np.all(np.isfinite(self.Bv)) or not np.all(np.isfinite(self.Du)):
            raise ValueError("SecondOrderSystem: non-finite entries in B, Bv or Du")

    @property
    def rate_inputs(self) -> tuple[int, ...]:
        """Indices of the inputs with a nonzero input-rate column in ``Bv``."""
        return tuple(int(j) for j in np.nonzero(np.any(self.Bv != 0.0, axis=0))[0])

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
