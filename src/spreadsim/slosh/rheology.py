"""Concrete rheology for the slosh CFD, and the slump-flow yield-stress calibration.

OpenFOAM v1912's two-phase ``interFoam`` takes a viscosity model per phase. Newtonian
concrete (the paper's 20 Pa s) maps to ``Newtonian`` with ``nu = mu / rho``. A Bingham or
Herschel-Bulkley fluid maps to ``HerschelBulkley`` (v1912 has no Bingham model; Bingham
is the case ``n = 1``) with kinematic parameters ``k = mu_p / rho``, ``tau0 = tau_0 / rho``
and the regularization cap ``nu0``:

    nu = min(nu0, tau0 / gamma_dot + k * gamma_dot**(n - 1))

The cap replaces the infinite viscosity of unyielded concrete by ``nu0``, so an
"unyielded" plug still creeps like a very viscous liquid; a low cap
(0.03-0.1 m^2/s) keeps the pressure-velocity coupling of interFoam stable (larger caps
gave step-to-step pressure oscillations), at the price of a plug that creeps faster.
``docs/slosh.md`` lists what the model can and cannot represent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

__all__ = [
    "Rheology",
    "rheology_from_concrete",
    "viscosity_model_dict",
    "yield_stress_from_slump_flow",
    "SlumpFlowCalibration",
    "ABRAMS_CONE_VOLUME",
]

#: Volume of the Abrams cone (d = 100 mm, D = 200 mm, h = 300 mm) [m^3].
ABRAMS_CONE_VOLUME = math.pi * 0.3 / 12.0 * (0.2**2 + 0.2 * 0.1 + 0.1**2)


@dataclass(frozen=True)
class Rheology:
    """Concrete rheology in SI units.

    Parameters
    ----------
    model
        ``"newtonian"``, ``"bingham"`` or ``"herschel_bulkley"``.
    density
        Density rho [kg/m^3].
    viscosity
        Dynamic (plastic) viscosity mu, or the consistency K of Herschel-Bulkley
        [Pa s^n].
    yield_stress
        Yield stress tau_0 [Pa] (not used by ``newtonian``).
    flow_index
        Herschel-Bulkley exponent n [-] (1 for Bingham).
    viscosity_cap
        Regularization cap of the kinematic viscosity nu0 [m^2/s].
    """

    model: str
    density: float
    viscosity: float
    yield_stress: float = 0.0
    flow_index: float = 1.0
    viscosity_cap: float = 0.05

    def __post_init__(self) -> None:
        if self.model not in ("newtonian", "bingham", "herschel_bulkley"):
            raise ValueError(f"unknown rheology {self.model!r}")
        if self.density <= 0 or self.viscosity <= 0 or self.viscosity_cap <= 0 or self.flow_index <= 0:
            raise ValueError("density, viscosity, viscosity_cap and flow_index must be > 0")
        if self.yield_stress < 0:
            raise ValueError("yield_stress must be >= 0")

    @property
    def kinematic_viscosity(self) -> float:
        """Plastic (or Newtonian) kinematic viscosity mu / rho [m^2/s]."""
        return self.viscosity / self.density

    def apparent_viscosity(self, shear_rate: float) -> float:
        """Regularized kinematic viscosity at ``shear_rate`` [1/s], as OpenFOAM computes it."""
        if self.model == "newtonian":
            return self.kinematic_viscosity
        n = 1.0 if self.model == "bingham" else self.flow_index
        sr = max(shear_rate, 1e-300)
        nu = (self.yield_stress / self.density) / sr + self.kinematic_viscosity * sr ** (n - 1.0)
        return min(self.viscosity_cap, nu)


def rheology_from_concrete(concrete: Any) -> Rheology:
    """Build a :class:`Rheology` from a scenario's ``concrete`` section."""
    return Rheology(
        model=concrete.rheology,
        density=concrete.density,
        viscosity=concrete.viscosity,
        yield_stress=concrete.yield_stress,
        flow_index=concrete.flow_index,
        viscosity_cap=concrete.viscosity_cap,
    )


def viscosity_model_dict(rheology: Rheology) -> dict[str, Any]:
    """Phase entries of ``transportProperties`` for the concrete phase (OpenFOAM v1912)."""
    if rheology.model == "newtonian":
        return {"transportModel": "Newtonian", "nu": rheology.kinematic_viscosity, "rho": rheology.density}
    n = 1.0 if rheology.model == "bingham" else rheology.flow_index
    if rheology.kinematic_viscosity >= rheology.viscosity_cap:
        raise ValueError(
            f"viscosity cap nu0 = {rheology.viscosity_cap:g} m^2/s must exceed the plastic kinematic "
            f"viscosity mu/rho = {rheology.kinematic_viscosity:g} m^2/s"
        )
    return {
        "transportModel": "HerschelBulkley",
        "HerschelBulkleyCoeffs": {
            "k": rheology.kinematic_viscosity,
            "n": n,
            "tau0": rheology.yield_stress / rheology.density,
            "nu0": rheology.viscosity_cap,
        },
        "rho": rheology.density,
    }


@dataclass(frozen=True)
class SlumpFlowCalibration:
    """Result of :func:`yield_stress_from_slump_flow`."""

    yield_stress: float  #: tau_0 [Pa]
    spread_diameter: float  #: final spread D [m]
    volume: float  #: sample volume Omega [m^3]
    density: float  #: [kg/m^3]
    mean_thickness: float  #: Omega / (pi R^2) [m]
    aspect_ratio: float  #: mean thickness / radius [-]
    valid: bool  #: thin-spread assumption holds (aspect ratio < 0.1)
    note: str

    def as_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def yield_stress_from_slump_flow(
    spread_diameter: float, density: float = 2400.0, volume: float = ABRAMS_CONE_VOLUME, gravity: float = 9.80665
) -> SlumpFlowCalibration:
    """Yield stress from the final diameter of a slump-flow test.

    Roussel & Coussot (2005), "'Fifty-cent rheometer' for yield stress measurements:
    from slump to spreading flow", J. Rheol. 49(3), 705-718, eq. for the spreading
    (thin-layer, "pancake") regime where the final layer is much thinner than wide:

        tau_0 = 225 rho g Omega^2 / (128 pi^2 R^5)

    with R = D / 2 the final radius and Omega the sample volume (Abrams cone 5.5 L by
    default). Inertia and surface tension are neglected; the relation holds for
    self-compacting concretes (slump flow roughly D >= 0.5 m) and underestimates
    tau_0 when the spread is thick (then the slump regime applies).

    Parameters
    ----------
    spread_diameter
        Final spread diameter D [m].
    density
        Concrete density [kg/m^3].
    volume
        Tested volume Omega [m^3].
    gravity
        [m/s^2].
    """
    if not spread_diameter > 0 or not density > 0 or not volume > 0:
        raise ValueError("spread_diameter, density and volume must be > 0")
    r = 0.5 * spread_diameter
    tau0 = 225.0 * density * gravity * volume**2 / (128.0 * math.pi**2 * r**5)
    h = volume / (math.pi * r * r)
    ratio = h / r
    valid = ratio < 0.1
    note = (
        "thin-spread regime of Roussel & Coussot (2005): valid"
        if valid
        else "spread too thick for the thin-layer relation (h/R >= 0.1): tau0 is unreliable, use a slump test"
    )
    return SlumpFlowCalibration(tau0, spread_diameter, volume, density, h, ratio, valid, note)
