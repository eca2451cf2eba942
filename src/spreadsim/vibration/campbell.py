"""Natural frequencies as the machine works: vs trolley position and vs fill level.

The trolley crosses the span (the beam stiffness k(x) under it changes) and the
hopper empties while it spreads (its mass falls); each map re-linearizes the model at
every point and records the undamped natural frequencies with their labels.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import scipy.optimize
import xarray as xr

from .modes import normal_modes
from .system import SecondOrderSystem

__all__ = ["frequency_map"]


def frequency_map(linearize_at: Callable[[float], SecondOrderSystem], values: Sequence[float], name: str, units: str) -> xr.Dataset:
    """Undamped frequencies of ``linearize_at(v)`` for every ``v`` in ``values``.

    Returns a dataset with ``natural_frequency(name, normal_mode)`` [Hz] and
    ``mode_label(name, normal_mode)``; column j follows one mode from point to point
    (sorted by frequency at the first point, then tracked by shape).
    """
    freqs, labels = [], []
    previous: tuple[np.ndarray, np.ndarray] | None = None
    for v in values:
        system = linearize_at(float(v))
        modes = normal_modes(system)
        order = np.arange(len(modes.labels))
        if previous is not None:
            order = _track(previous, modes.shapes, system.M)
        freqs.append(modes.frequencies_hz[order])
        labels.append([modes.labels[i] for i in order])
        previous = (modes.shapes[:, order], system.M)
    ds = xr.Dataset(
        {
            "natural_frequency": ((name, "normal_mode"), np.array(freqs), {"units": "Hz"}),
            "mode_label": ((name, "normal_mode"), np.array(labels, dtype=str)),
        },
        coords={name: (name, np.asarray(values, dtype=float), {"units": units}), "normal_mode": np.arange(len(freqs[0]))},
    )
    return ds


def _track(previous: tuple[np.ndarray, np.ndarray], shapes: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """Column order of ``shapes`` that best continues the previous point's modes.

    Modes are matched by the mass-weighted modal assurance criterion
    ``MAC = (φ_aᵀ M φ_b)² / ((φ_aᵀ M φ_a)(φ_bᵀ M φ_b))`` with an optimal assignment,
    so a line of the map follows one physical mode through frequency crossings.
    """
    old, old_mass = previous
    weight = 0.5 * (old_mass + mass)
    cross = old.T @ weight @ shapes
    norm = np.outer(np.einsum("ij,jk,ki->i", old.T, weight, old), np.einsum("ij,jk,ki->i", shapes.T, weight, shapes))
    mac = cross**2 / np.where(norm > 0, norm, 1.0)
    _, columns = scipy.optimize.linear_sum_assignment(-mac)
    return columns
