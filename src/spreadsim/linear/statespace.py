"""State-space form of a linearized system and its export.

``ṡ = A s + B w``, ``y = C s + D w``; written as ``statespace.npz`` (arrays ``A, B,
C, D``) beside ``statespace.json`` (state, input and output names and units, the
operating point) — the format is documented in ``docs/vibration.md`` — and available
as a ``python-control`` :class:`control.StateSpace`.

Without input-rate terms (``Bv = 0``: forces) the state is ``s = [q, q̇]`` and the
inputs ``w = u`` are the system's. An input ``r`` with a nonzero ``Bv`` column (a
prescribed displacement through a damper: a rail profile) enters a second-order
model as ``B r + Bv ṙ``, so an acceleration output responds to ``ṙ`` instantly and
its transfer function from ``r`` is improper (it grows as ``s E``). The export is
made proper by the **rate convention**: for every such input the state-space input is
its rate ``ṙ`` (named ``<r>_dot``, unit [unit of r]/s) and ``r`` itself becomes an
integrator state (named ``r``) after ``q`` and ``q̇``:

    s = [q, q̇, r],  w = [u_f, ṙ],
    A = [[0, I, 0], [−M⁻¹K, −M⁻¹C, M⁻¹B_r], [0, 0, 0]],
    B = [[0, 0], [M⁻¹B_f, M⁻¹Bv_r], [0, I]],
    C = [Cd − Ca M⁻¹K, Cv − Ca M⁻¹C, Ca M⁻¹B_r + Du_r],
    D = [Ca M⁻¹B_f + Du_f, Ca M⁻¹Bv_r],

so the exported transfer function from ``ṙ`` is ``H(s)/s`` (``H`` from ``r``, as
:func:`~spreadsim.linear.frf.frequency_response` gives it) and every ``q̇`` state is
the physical velocity. ``rate_inputs`` in the metadata maps each rate input to its
displacement.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .modes import state_matrix
from .system import SecondOrderSystem

__all__ = ["StateSpaceModel", "state_space", "write_state_space", "read_state_space", "RATE_SUFFIX"]

#: suffix of the name of a rate input (and of velocity states)
RATE_SUFFIX = "_dot"


@dataclass(frozen=True)
class StateSpaceModel:
    """``(A, B, C, D)`` with named states, inputs and outputs (SI units).

    Attributes
    ----------
    rate_inputs : dict of str to str
        Input name ``<r>_dot`` of each rate input → the displacement input ``r`` of
        the second-order system, which is also the name of its integrator state.
        Empty when every input enters through ``B`` only.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    units: dict[str, str]
    operating_point: dict[str, Any]
    rate_inputs: dict[str, str] = field(default_factory=dict)

    def to_control(self) -> Any:
        """The model as a ``control.StateSpace`` with signal names."""
        import control

        return control.ss(
            self.A,
            self.B,
            self.C,
            self.D,
            states=list(self.states),
            inputs=list(self.inputs),
            outputs=list(self.outputs),
        )


def state_space(system: SecondOrderSystem) -> StateSpaceModel:
    """Proper first-order form of ``system`` (rate convention for ``Bv`` inputs)."""
    n = system.n
    rate = list(system.rate_inputs)
    force = [j for j in range(len(system.inputs)) if j not in rate]
    n_r = len(rate)
    minv_k, minv_c, minv_b, minv_bv = (np.linalg.solve(system.M, a) for a in (system.K, system.C, system.B, system.Bv))
    A = np.zeros((2 * n + n_r, 2 * n + n_r))
    A[: 2 * n, : 2 * n] = state_matrix(system)
    A[n : 2 * n, 2 * n :] = minv_b[:, rate]
    B = np.zeros((2 * n + n_r, len(force) + n_r))
    B[n : 2 * n, : len(force)] = minv_b[:, force]
    B[n : 2 * n, len(force) :] = minv_bv[:, rate]
    B[2 * n :, len(force) :] = np.eye(n_r)
    acc = system.Ca @ minv_b + system.Du  # direct term of the displacement inputs
    C = np.hstack([system.Cd - system.Ca @ minv_k, system.Cv - system.Ca @ minv_c, acc[:, rate]])
    D = np.hstack([acc[:, force], system.Ca @ minv_bv[:, rate]])
    rate_names = [system.inputs[j] for j in rate]
    states = tuple(system.coordinates) + tuple(f"{c}{RATE_SUFFIX}" for c in system.coordinates) + tuple(rate_names)
    inputs = tuple(system.inputs[j] for j in force) + tuple(f"{r}{RATE_SUFFIX}" for r in rate_names)
    units = dict(system.units)
    for c in (*system.coordinates, *rate_names):
        if c in units:
            units[f"{c}{RATE_SUFFIX}"] = f"{units[c]}/s"
    return StateSpaceModel(
        A=A, B=B, C=C, D=D, states=states, inputs=inputs, outputs=tuple(system.outputs), units=units,
        operating_point=dict(system.operating_point), rate_inputs={f"{r}{RATE_SUFFIX}": r for r in rate_names},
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
                "rate_inputs": dict(model.rate_inputs),
                "rate_convention": (
                    "an input named in rate_inputs is the rate d(r)/dt of the system's displacement input r (a rail profile "
                    "acting through a damper); r is the integrator state of that name, and the transfer function from "
                    "d(r)/dt is H_r(s)/s"
                ),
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
        units=meta["units"], operating_point=meta["operating_point"], rate_inputs=dict(meta.get("rate_inputs", {})),
    )  # fmt: skip
