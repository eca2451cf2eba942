"""State-space form of a linearized system and its export.

``ṡ = A s + B u``, ``y = C s + D u`` with ``s = [q, q̇]``; written as ``statespace.npz``
(arrays ``A, B, C, D``) beside ``statespace.json`` (state, input and output names and
units, the operating point) — the format is documented in ``docs/vibration.md`` — and
available as a ``python-control`` :class:`control.StateSpace`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .frf import output_state_matrices
from .modes import state_matrix
from .system import SecondOrderSystem

__all__ = ["StateSpaceModel", "state_space", "write_state_space", "read_state_space"]


@dataclass(frozen=True)
class StateSpaceModel:
    """``(A, B, C, D)`` with named states, inputs and outputs (SI units)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    units: dict[str, str]
    operating_point: dict[str, Any]

    def to_control(self) -> Any:
        """The model as a ``control.StateSpace`` with signal names."""
        import control

        return control.ss(self.A, self.B, self.C, self.D, states=list(self.states), inputs=list(self.inputs), outputs=list(self.outputs))


def state_space(system: SecondOrderSystem) -> StateSpaceModel:
    """First-order form of ``system``."""
    Bs, Cs, D = output_state_matrices(system)
    states = tuple(system.coordinates) + tuple(f"{c}_dot" for c in system.coordinates)
    units = dict(system.units)
    for c in system.coordinates:
        if c in units:
            units[f"{c}_dot"] = f"{units[c]}/s"
    return StateSpaceModel(
        A=state_matrix(system), B=Bs, C=Cs, D=D, states=states, inputs=tuple(system.inputs),
        outputs=tuple(system.outputs), units=units, operating_point=dict(system.operating_point),
    )  # fmt: skip


def write_state_space(model: StateSpaceModel, folder: str | Path) -> tuple[Path, Path]:
    """Write ``statespace.npz`` and ``statespace.json`` into ``folder``."""
    folder = Path(folder)
    npz = folder / "statespace.npz"
    meta = folder / "statespace.json"
    np.savez(npz, A=model.A, B=model.B, C=model.C, D=model.D)
    meta.write_text(
        json.dumps(
            {
                "format": "spreadsim-statespace-1",
                "equations": "ds/dt = A s + B u, y = C s + D u",
                "states": list(model.states),
                "inputs": list(model.inputs),
                "outputs": list(model.outputs),
                "units": model.units,
                "operating_point": model.operating_point,
            },
            indent=2,
        )
    )
    return npz, meta


def read_state_space(folder: str | Path) -> StateSpaceModel:
    """Read a model written by :func:`write_state_space`."""
    folder = Path(folder)
    meta = json.loads((folder / "statespace.json").read_text())
    with np.load(folder / "statespace.npz") as data:
        arrays = {k: data[k] for k in ("A", "B", "C", "D")}
    return StateSpaceModel(
        **arrays, states=tuple(meta["states"]), inputs=tuple(meta["inputs"]), outputs=tuple(meta["outputs"]),
        units=meta["units"], operating_point=meta["operating_point"],
    )  # fmt: skip
