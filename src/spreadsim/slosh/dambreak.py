"""Dam-break validation: collapse of a water column against Martin & Moyce (1952).

A water column of width ``a`` and height ``2a`` (``n^2 = 2``) stands at the left wall of
a tank and is released at t = 0. The surge front on the floor is compared with the
experiment of Martin & Moyce (1952), "An experimental study of the collapse of liquid
columns on a rigid horizontal plane", Phil. Trans. R. Soc. Lond. A 244, 312-324, in
their variables ``T = t sqrt(2 g / a)`` and ``Z = x_front / a`` (a = 2.25 in).

The case (:func:`dambreak_case`), the surge front of its phase fraction
(:func:`front_positions`), scaled (:func:`scaled_front`), and its comparison with the
experiment (:func:`martin_moyce_comparison`); ``spreadsim slosh --case dambreak`` runs it.
"""

from __future__ import annotations

import math

import numpy as np

from .case import SloshCase
from .mesh import ColumnMesh, HopperSection
from .rheology import Rheology

__all__ = [
    "MARTIN_MOYCE_T",
    "MARTIN_MOYCE_Z",
    "COLUMN_WIDTH",
    "dambreak_case",
    "front_positions",
    "scaled_front",
    "martin_moyce_comparison",
]

#: Martin & Moyce (1952), n^2 = 2, a = 2.25 in: surge front Z = x/a at T = t sqrt(2g/a)
#: (the tabulated points used in many later validation studies).
MARTIN_MOYCE_T = np.array([0.41, 0.84, 1.19, 1.43, 1.63, 1.83, 1.98, 2.20, 2.32, 2.51, 2.65, 2.83, 2.98, 3.11, 3.33])
MARTIN_MOYCE_Z = np.array([1.11, 1.22, 1.44, 1.67, 1.89, 2.11, 2.33, 2.56, 2.78, 3.00, 3.22, 3.44, 3.67, 3.89, 4.11])
#: Column width of the experiment [m] (2.25 in).
COLUMN_WIDTH = 0.05715


def dambreak_case(
    a: float = COLUMN_WIDTH,
    cells_per_a: int = 16,
    tank_length: float = 5.0,
    T_end: float = 3.4,
    gravity: float = 9.80665,
) -> SloshCase:
    """Water column ``a`` x ``2a`` in a tank ``tank_length * a`` long and ``2.5 a`` high."""
    nx = int(round(tank_length * cells_per_a))
    nz = int(round(2.5 * cells_per_a))
    section = HopperSection(width=tank_length * a, height=2.5 * a, fill_height=2.0 * a)
    t_end = T_end / math.sqrt(2.0 * gravity / a)
    dt_out = 0.1 / math.sqrt(2.0 * gravity / a)
    return SloshCase(
        mesh=ColumnMesh(section, nx, nz),
        rheology=Rheology("newtonian", 1000.0, 1.0e-3),
        gravity=gravity,
        t_end=t_end,
        write_interval=dt_out,
        sample_interval=dt_out / 2,
        max_courant=0.5,
        wall="no_slip",
        observation_offset=0.5 * a,
        fill_width=a,
        surface_tension=0.07,
        n_procs=1,
    )


def front_positions(case: SloshCase, times: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """Surge front x on the floor from the bottom cell row of the phase fraction [m]."""
    m = case.mesh
    dx = case.section.width / m.cells_x
    rows = np.asarray(alpha).reshape(len(times), m.cells_z, m.cells_x)[:, 0, :]
    out = np.empty(len(times))
    for n, row in enumerate(rows):
        wet = np.nonzero(row >= 0.5)[0]
        j = int(wet[-1]) if wet.size else -1
        nxt = float(row[j + 1]) if j + 1 < m.cells_x else 0.0
        out[n] = dx * (j + 1 + nxt)  # wet cells plus the partly wet cell ahead
    return out


def scaled_front(t: np.ndarray, x: np.ndarray, a: float, gravity: float) -> tuple[np.ndarray, np.ndarray]:
    """Martin & Moyce's scaled time ``T = t sqrt(2 g / a)`` and front ``Z = x / a`` of the
    front positions ``x`` [m] at times ``t`` [s] of a column of width ``a``."""
    return t * math.sqrt(2 * gravity / a), x / a


def martin_moyce_comparison(T: np.ndarray, Z: np.ndarray) -> dict[str, float]:
    """The scaled front ``Z(T)`` against Martin & Moyce's points within its time range:
    RMS, largest and mean deviation of ``Z``, and where the run ended."""
    sel = (MARTIN_MOYCE_T >= T[0]) & (MARTIN_MOYCE_T <= T[-1])
    Zi = np.interp(MARTIN_MOYCE_T[sel], T, Z)
    dZ = Zi - MARTIN_MOYCE_Z[sel]
    return {
        "T_end": float(T[-1]),
        "Z_end": float(Z[-1]),
        "rms_dZ_vs_martin_moyce": float(np.sqrt(np.mean(dZ**2))),
        "max_abs_dZ_vs_martin_moyce": float(np.max(np.abs(dZ))),
        "mean_dZ_vs_martin_moyce": float(np.mean(dZ)),
    }
