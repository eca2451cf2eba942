"""Energy account of a run of the Lagrange models (rigid5, flex7).

Lagrange's equations with Rayleigh dissipation ``D`` and generalized forces ``Q``,
``d/dt ∂L/∂q̇ − ∂L/∂q + ∂D/∂q̇ = Q``, give the power balance

    d/dt (T + V) = Q · q̇ − 2 D,

(``T`` and ``D`` are quadratic forms of q̇, so ``q̇ · ∂T/∂q̇ = 2T`` and ``q̇ · ∂D/∂q̇ = 2D``),
integrated over a run:

    ΔT + ΔV = W_drives + W_loads − W_dissipated.

:func:`lagrange_energy_balance` evaluates every term on a run's states:

* ``T = ½ q̇ᵀ M(q) q̇`` with the mass matrix of the compiled model (``mass_forcing``);
* ``V`` by part (gravity, suspension spring, beam springs of flex7) and the dampers'
  power ``2 D`` by part (B_x, B_y, B_l, the beam contacts' c(x) of flex7), from the
  symbolic model's ``energy_parts``;
* the drives' power ``f_x ẋ + f_y ẏ`` and the hopper load's power ``F_h · ṙ_h``
  (ṙ_h = ∂r_h/∂q q̇) with the inputs of the compiled kernel, on both sides of every jump
  of the drive command (:func:`~spreadsim.verdicts.cumulative_work`).

The energy terms use the scenario's parameters, not the arrays handed to the kernel, so
a kernel that integrates other equations than the model's energies fails the balance.
The works are integrated by the trapezoid rule on a grid finer than the output
(:func:`energy_grid`): the drives' velocity loops settle within milliseconds (the
trolley's time constant ``M / (2 m_feed ω)`` is 9 ms at the paper's 2 Hz bandwidth),
faster than a 10 ms output interval resolves.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import sympy as sp

from spreadsim.codegen.numba_backend import compiled_model
from spreadsim.scenario import Scenario
from spreadsim.symbolic.models import build_model, parameter_values
from spreadsim.verdicts import EnergyBalance, cumulative_work

from .inputs import NumericInputs

__all__ = [
    "ENERGY_MAX_DT",
    "ENERGY_MAX_SAMPLES",
    "ENERGY_BALANCE_TOLERANCE",
    "energy_grid",
    "lagrange_energy_balance",
]

#: Largest interval [s] of the grid on which the works are integrated.
ENERGY_MAX_DT = 1e-3

#: Most samples of that grid (a longer run gets a coarser grid, never coarser than its output).
ENERGY_MAX_SAMPLES = 200_000

#: Largest relative residual of the energy balance of a valid run [-]; see docs/validation.md.
ENERGY_BALANCE_TOLERANCE = 1e-3


def energy_grid(
    t_out: np.ndarray, events: np.ndarray, max_dt: float = ENERGY_MAX_DT, max_samples: int = ENERGY_MAX_SAMPLES
) -> tuple[np.ndarray, np.ndarray]:
    """The output times, each interval divided into equal parts of at most ``max_dt``, and the ``events``.

    Parameters
    ----------
    t_out
        Output times [s], increasing, from 0.
    events
        Times where an input jumps or kinks (drive corners, table rows) [s]; those inside
        the run are added (within 1e-12 s of a grid time: that time).
    max_dt
        Largest interval [s].
    max_samples
        Most grid times (the division is coarser beyond; the output times always stay).

    Returns
    -------
    tuple of numpy.ndarray
        The grid and the index of every output time in it.
    """
    t_out = np.asarray(t_out, dtype=float)
    if t_out.size < 2:
        return t_out.copy(), np.arange(t_out.size)
    widest = float(np.max(np.diff(t_out)))
    n_sub = max(1, math.ceil(widest / max_dt - 1e-9))
    n_sub = max(1, min(n_sub, (max_samples - 1) // (t_out.size - 1)))
    frac = np.arange(n_sub) / n_sub
    grid = (t_out[:-1, None] + np.diff(t_out)[:, None] * frac[None, :]).ravel()
    grid = np.append(grid, t_out[-1])
    ev = np.asarray(events, dtype=float).ravel()
    ev = ev[(ev > t_out[0]) & (ev < t_out[-1])]
    if ev.size:
        k = np.clip(np.searchsorted(grid, ev), 1, grid.size - 1)
        near = np.minimum(np.abs(grid[k] - ev), np.abs(grid[k - 1] - ev)) <= 1e-12 * np.maximum(1.0, ev)
        grid = np.union1d(grid, ev[~near])
    index = np.searchsorted(grid, t_out)
    return grid, index


@functools.cache
def _energy_functions(model: str) -> dict[str, Any]:
    """Numeric functions ``f(q, q̇, p)`` of the model's potential parts, damper powers ``2 D`` by part
    and hopper-centroid velocity (lambdified once per process)."""
    lm = build_model(model)
    args = [list(lm.coordinates), list(lm.speeds), list(lm.parameters)]
    hopper = sp.Matrix([lm.extra_outputs[f"hopper_{c}"] for c in "xyz"])
    velocity = hopper.jacobian(sp.Matrix(lm.coordinates)) * sp.Matrix(lm.speeds)
    parts = lm.energy_parts
    return {
        "potential": {name: sp.lambdify(args, e, "numpy") for name, e in parts["potential"].items()},
        "damper_power": {name: sp.lambdify(args, 2 * e, "numpy") for name, e in parts["dissipation"].items()},
        "hopper_velocity": sp.lambdify(args, list(velocity), "numpy"),
    }


def _evaluate(f: Callable[..., Any], q: list[np.ndarray], u: list[np.ndarray], p: list[float], n: int) -> np.ndarray:
    """``f(q, u, p)`` as a float array of ``n`` samples (a constant expression broadcast)."""
    return np.broadcast_to(np.asarray(f(q, u, p), dtype=float), (n,)).copy()


def _kinetic_energy(kernel: Any, t: np.ndarray, s: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``½ q̇ᵀ M(q) q̇`` at every sample, with the compiled model's mass matrix."""
    n_q = s.shape[1] // 2
    mass = np.empty((s.shape[0], n_q, n_q))
    forcing, inputs = np.empty(n_q), np.zeros(kernel.N_INPUTS)
    for k in range(s.shape[0]):
        kernel.mass_forcing(float(t[k]), s[k], p, inputs, mass[k], forcing)
    v = s[:, n_q:]
    return 0.5 * np.einsum("ki,kij,kj->k", v, mass, v)


def lagrange_energy_balance(
    model: str,
    scenario: Scenario,
    inputs: NumericInputs,
    t: np.ndarray,
    s: np.ndarray,
    at: np.ndarray | None = None,
) -> EnergyBalance:
    """The energy account of a run of ``model`` from the states ``s`` [q, q̇] at times ``t``.

    Parameters
    ----------
    model
        ``rigid5`` or ``flex7``.
    scenario
        The run's scenario: the parameters of the energy terms.
    inputs
        The run's kernel inputs (drive rows, force and load tables).
    t, s
        Times [s] and states (rows) on which the works are integrated, e.g. on
        :func:`energy_grid` of the run.
    at
        Indices of the samples at which the account is kept (e.g. the output samples);
        None: all.

    Returns
    -------
    EnergyBalance
        Stored: ``kinetic`` and each potential part; supplied: ``drive x``/``drive y`` of
        the driven axes and ``hopper loads`` if there are any; dissipated: each damper that
        dissipated anything.
    """
    kernel = compiled_model(model)
    funcs = _energy_functions(model)
    p_list = list(parameter_values(model, scenario).values())
    p = np.asarray(p_list, dtype=float)
    t, s = np.asarray(t, dtype=float), np.ascontiguousarray(s, dtype=float)
    at = np.arange(t.size) if at is None else np.asarray(at)
    n, n_q = s.shape[0], s.shape[1] // 2
    q, u = list(s[:, :n_q].T), list(s[:, n_q:].T)
    kept = np.ascontiguousarray(s[at])
    stored = {"kinetic": _kinetic_energy(kernel, t[at], kept, p)}
    for name, f in funcs["potential"].items():
        stored[f"potential: {name}"] = _evaluate(f, list(kept[:, :n_q].T), list(kept[:, n_q:].T), p_list, at.size)
    delta = 1e-9 * np.maximum(1.0, np.abs(t))
    after = kernel.input_series(t + delta, s, inputs.drive, inputs.tables, inputs.loads)
    before = kernel.input_series(t - delta, s, inputs.drive, inputs.tables, inputs.loads)
    names = list(kernel.STATE_NAMES)
    supplied: dict[str, np.ndarray] = {}
    for axis, column in (("x", 0), ("y", 1)):
        if getattr(scenario.drive, axis).mode != "free":
            speed = s[:, names.index(f"{axis}_dot")]
            supplied[f"drive {axis}"] = cumulative_work(t, after[:, column] * speed, before[:, column] * speed)
    if inputs.loads.shape[0]:
        v = np.stack(
            [np.broadcast_to(np.asarray(c, dtype=float), (n,)) for c in funcs["hopper_velocity"](q, u, p_list)]
        )
        supplied["hopper loads"] = cumulative_work(
            t, np.einsum("ij,ji->i", after[:, 2:5], v), np.einsum("ij,ji->i", before[:, 2:5], v)
        )
    dissipated = {}
    for name, f in funcs["damper_power"].items():
        power = _evaluate(f, q, u, p_list, n)
        if np.any(power != 0.0):
            dissipated[name] = cumulative_work(t, power)
    values = dict(zip((sym.name for sym in build_model(model).parameters), p_list))
    floor = 1e-9 * (values["M"] + values["m"]) * values["g"] * scenario.machine.hopper.length
    supplied = {k: w[at] for k, w in supplied.items()}
    dissipated = {k: w[at] for k, w in dissipated.items()}
    return EnergyBalance(t=t[at], stored=stored, supplied=supplied, dissipated=dissipated, floor=floor)
