"""The smallest model of the hopper with its concrete in its own frame: the pendulum on a
held suspension point with the concrete's slosh modes along the tilted floor.

Pendulum of mass ``m`` (the loaded hopper) and length ``L``, the concrete's own rotational
inertia ``I`` (:meth:`~spreadsim.slosh.equivalent.EquivalentSloshModel.pitch_inertia`),
and the slosh modes along one axis (masses ``m_n``, frequencies ``w_n``, mass points
``c_n`` above the centroid, :meth:`~spreadsim.slosh.equivalent.SloshMode.mass_height`):

    T = ½ (m L² + I) θ'² + Σ m_n (L − c_n) θ' η_n' + ½ Σ m_n η_n'²
    V = ½ m g L θ² + Σ m_n g θ η_n + ½ Σ m_n w_n² η_n²

(docs/multibody.md). Its pendulum-like mode is where the hopper sways with its concrete;
to first order in ``μ_n = m_n / m`` it lies below the rigid pendulum's ``sqrt(g/L)`` by
``I/(2 m L²) + Σ (μ_n/2) (c_n/L)² w_p²/(w_n² − w_p²)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla

__all__ = ["HopperPendulum", "hopper_pendulum"]


@dataclass(frozen=True)
class HopperPendulum:
    """Frequencies of the held hopper pendulum with its concrete along one axis [Hz]."""

    rigid_hz: float  #: sqrt(g/L)/2π: the concrete rigid at the centroid (a particle)
    coupled_hz: float  #: the pendulum-like mode with the slosh modes and the concrete's rotational inertia
    frequencies_hz: tuple[float, ...]  #: every mode of the hand model
    first_order_shift_rel: float  #: the first-order estimate of (coupled - rigid) / rigid

    @property
    def shift_rel(self) -> float:
        """``(coupled - rigid) / rigid``."""
        return (self.coupled_hz - self.rigid_hz) / self.rigid_hz


def hopper_pendulum(hopper_mass: float, length: float, gravity: float, slosh: Any, axis: str = "x") -> HopperPendulum:
    """The hand model of the module along ``axis`` for an
    :class:`~spreadsim.slosh.equivalent.EquivalentSloshModel` ``slosh`` (its modes along the
    axis, its rotational inertia about the other horizontal axis).

    Parameters
    ----------
    hopper_mass
        m, the loaded hopper [kg].
    length
        L, suspension point to hopper centroid [m].
    gravity
        g [m/s^2].
    slosh
        The equivalent slosh model.
    axis
        ``"x"`` (sway θ_x, the modes along X, inertia about Y) or ``"y"``.
    """
    g, m, L = gravity, hopper_mass, length
    modes = [md for md in slosh.modes if md.axis == axis]
    inertia = slosh.pitch_inertia()[1 if axis == "x" else 0] if modes else 0.0
    n = 1 + len(modes)
    M, K = np.zeros((n, n)), np.zeros((n, n))
    M[0, 0], K[0, 0] = m * L**2 + inertia, m * g * L
    wp2 = g / L
    first_order = -0.5 * inertia / (m * L**2)
    for j, md in enumerate(modes, start=1):
        c = md.mass_height(slosh.fill_height) - 0.5 * slosh.fill_height
        w2 = md.omega(g, slosh.fill_height) ** 2
        M[0, j] = M[j, 0] = md.mass * (L - c)
        M[j, j] = md.mass
        K[0, j] = K[j, 0] = md.mass * g
        K[j, j] = md.mass * w2
        first_order += -0.5 * (md.mass / m) * (c / L) ** 2 * wp2 / (w2 - wp2)
    f_rigid = math.sqrt(wp2) / (2 * math.pi)
    freqs = np.sqrt(np.abs(sla.eigh(K, M, eigvals_only=True))) / (2 * math.pi)
    f_c = float(freqs[np.argmin(np.abs(freqs - f_rigid))])
    return HopperPendulum(f_rigid, f_c, tuple(float(f) for f in freqs), first_order)
