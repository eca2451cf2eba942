"""The multibody model's run with rigid concrete checked against the Lagrange models of the
same move (:func:`cross_model_checks`): rigid5's sway peak and period, flex7's rail
deflection with the FE beam's shear softening and the beam's own weight."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from spreadsim.scenario import Scenario
from spreadsim.verdicts import Check

__all__ = [
    "LagrangeResults",
    "cross_model_checks",
    "sway_period",
    "SWAY_TOLERANCE",
    "DEFLECTION_TOLERANCE",
    "FE_SHEAR_SOFTENING",
]

#: tolerance of the rigid-concrete multibody run's sway (peak, period) against rigid5's on
#: the same move: the multibody trolley also drives its wheels' spin (2 x 59 kg of 2000 kg
#: in X) through a servo on the motor encoder and a gear mesh; measured +0.3 % (peak)
SWAY_TOLERANCE = 0.01
#: tolerance of its largest rail deflection against flex7's trolley deflection plus the
#: beam's own weight: the FE beam's shear and local rail compliance (+10.7 % on the paper's
#: beam, docs/multibody.md) are added to flex7's Euler-Bernoulli k(x); the rest is the
#: wheel positions about the trolley centroid and the dynamics
DEFLECTION_TOLERANCE = 0.05
#: the FE beam's compliance beyond Euler-Bernoulli k(x) (shear and local rail compliance,
#: the paper's 8 m beam: docs/multibody.md, "Validation")
FE_SHEAR_SOFTENING = 0.107


def sway_period(t: np.ndarray, theta: np.ndarray, after: float) -> float | None:
    """Mean period [s] of ``theta`` between its upward zero crossings after ``after``."""
    keep = t > after
    tt, y = t[keep], theta[keep]
    k = np.where((y[:-1] < 0.0) & (y[1:] >= 0.0))[0]
    if len(k) < 2:
        return None
    crossings = tt[k] - y[k] * (tt[k + 1] - tt[k]) / (y[k + 1] - y[k])
    return float(np.diff(crossings).mean())


@dataclass(frozen=True)
class LagrangeResults:
    """What the cross-model checks compare with: the Lagrange models' results on the same
    move, each None when the chain did not run it.

    Attributes
    ----------
    rigid5
        rigid5's summary (``peak_theta_x_rad``, ``move_end_s``).
    rigid5_sway
        rigid5's time series ``(t, theta_x)`` [s, rad] (only used with ``rigid5``).
    flex7
        flex7's summary (``min_z_m``).
    """

    rigid5: dict[str, Any] | None = None
    rigid5_sway: tuple[np.ndarray, np.ndarray] | None = None
    flex7: dict[str, Any] | None = None


def cross_model_checks(scenario: Scenario, rigid: Any, lagrange: LagrangeResults) -> list[Check]:
    """Check records of the rigid-concrete multibody run ``rigid`` against the Lagrange
    models of the same move (``lagrange``): sway peak and period against rigid5
    (:data:`SWAY_TOLERANCE`); the largest rail deflection against flex7's trolley
    deflection with the FE beam's shear softening and the beam's own weight
    ``5 w r^4 / (384 EI)`` (:data:`DEFLECTION_TOLERANCE`)."""
    from spreadsim.section import section_properties
    from spreadsim.verdicts import check

    records: list[Check] = []
    ds = rigid.dataset
    ref = lagrange.rigid5
    if ref is not None:
        records.append(
            check(
                "cross-check",
                "multibody with rigid concrete vs rigid5: peak sway angle θ_x",
                rigid.summary.peak_theta_x_rad,
                ref.get("peak_theta_x_rad"),
                "rigid5 on the same move (simulate_rigid5)",
                "rad",
                SWAY_TOLERANCE,
                note="the multibody trolley also drives its wheels' spin through its servo and gear mesh",
            )
        )
        move_end = float(ref.get("move_end_s") or 0.0)
        if lagrange.rigid5_sway is not None:
            period_ref = sway_period(*lagrange.rigid5_sway, move_end)
            records.append(
                check(
                    "cross-check",
                    "multibody with rigid concrete vs rigid5: sway period after the move",
                    sway_period(ds["t"].values, ds["theta_x"].values, move_end),
                    period_ref,
                    "rigid5 on the same move (simulate_rigid5), upward zero crossings",
                    "s",
                    SWAY_TOLERANCE,
                    note="the multibody trolley also drives its wheels' spin through its servo and gear mesh",
                )
            )
    ref = lagrange.flex7
    if ref is not None and rigid.summary.max_beam_deflection_m:
        beams = scenario.machine.beams
        props = section_properties(beams.section)
        w = beams.material.rho * props.area * scenario.environment.gravity
        own_weight = 5.0 * w * beams.span**4 / (384.0 * beams.material.E * props.I_yy)
        z = abs(float(ref.get("min_z_m") or 0.0))
        records.append(
            check(
                "cross-check",
                "multibody flexible beams vs flex7: largest rail deflection",
                rigid.summary.max_beam_deflection_m,
                z * (1.0 + FE_SHEAR_SOFTENING) + own_weight,
                "flex7's largest trolley deflection (simulate_flex7) x 1.107 (the FE beam's shear and local rail "
                "compliance) + the beam's own weight 5 w r^4 / (384 EI)",
                "m",
                DEFLECTION_TOLERANCE,
                note="the rest is where the wheels stand about the trolley centroid and the beams' dynamics",
            )
        )
    return records
