"""Modal energy distribution per part (Adams/Vibration's energy tables).

For a mode with eigenvalue λ and complex displacement shape φ, part p holds the
amplitudes of kinetic energy ``½|λ|² φᴴ M_p φ``, potential (strain and gravity)
energy ``½ φᴴ K_p φ`` and dissipates ``π |λ| φᴴ C_p φ`` per cycle. The tables give
each part's share of its family in percent; shares of a family sum to 100 %.
"""

from __future__ import annotations

import numpy as np

from .modes import DampedModes
from .system import SecondOrderSystem

__all__ = ["modal_energy", "ENERGY_FAMILIES"]

#: family name -> (system attribute of the part matrices, whole-matrix attribute)
ENERGY_FAMILIES = {
    "kinetic": ("mass_parts", "M"),
    "potential": ("stiffness_parts", "K"),
    "dissipation": ("damping_parts", "C"),
}


def modal_energy(system: SecondOrderSystem, modes: DampedModes) -> dict[str, tuple[tuple[str, ...], np.ndarray]]:
    """Energy of each mode in each part.

    Returns
    -------
    dict
        ``family -> (part names, energies (n_modes, n_parts))`` in J for a mode
        shape scaled to a unit largest coordinate; families whose parts the
        system does not provide are omitted.
    """
    out: dict[str, tuple[tuple[str, ...], np.ndarray]] = {}
    mags = np.abs(modes.eigenvalues)
    for family, (attribute, _) in ENERGY_FAMILIES.items():
        parts = getattr(system, attribute)
        if not parts:
            continue
        names = tuple(parts)
        table = np.zeros((len(mags), len(names)))
        for k in range(len(mags)):
            phi = modes.shapes[:, k]
            for j, name in enumerate(names):
                quad = float(np.real(np.conj(phi) @ parts[name] @ phi))
                if family == "kinetic":
                    table[k, j] = 0.5 * mags[k] ** 2 * quad
                elif family == "potential":
                    table[k, j] = 0.5 * quad
                else:
                    table[k, j] = np.pi * mags[k] * quad
        out[family] = (names, table)
    return out
