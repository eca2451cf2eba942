"""The checks every run of the Lagrange models passes before it is a result.

:func:`run_checks` gives the records (:func:`spreadsim.verdicts.check`) of one run of
``rigid5`` or ``flex7``: its energy balance (:mod:`spreadsim.lagrange.energy`, group
``conservation``) and its bounded response (:func:`spreadsim.verdicts.bounded_response_checks`,
group ``sanity``). :func:`~spreadsim.lagrange.simulation.simulate` puts them into the run's
``summary["checks"]``.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from spreadsim.scenario import Scenario
from spreadsim.verdicts import (
    Check,
    EnergyBalance,
    bounded_response_checks,
    energy_balance_check,
    growth_floors,
    saturation_share,
)

from .energy import ENERGY_BALANCE_TOLERANCE, ENERGY_MAX_DT

__all__ = ["run_checks", "energy_note"]


def energy_note(dt: float) -> str:
    """Why the energy balance's tolerance (:data:`~spreadsim.lagrange.energy.ENERGY_BALANCE_TOLERANCE`),
    for works integrated every ``dt`` [s]."""
    return (
        f"{ENERGY_BALANCE_TOLERANCE:g}: valid runs leave at most 1.6e-5 (paper move, 12 m span, 10 t funnel "
        f"hopper, 6 m move, shaped move) and 9e-5 with a 20 Hz drive bandwidth; the residual is the trapezoid "
        f"rule's error on the works, integrated on the run's dense output every {dt:.3g} s (the output interval "
        f"divided down to at most {ENERGY_MAX_DT:g} s, with both sides of every jump of a drive command), which "
        "falls as the square of that interval over the drive loops' settling time; the integration error (rtol) "
        "is below it. A damper "
        "of the wrong sign or a force left out of the energies leaves a residual of the order of its work"
    )


def run_checks(
    model: str,
    scenario: Scenario,
    ds: xr.Dataset,
    balance: EnergyBalance,
    move_end: float,
    moves: dict[str, tuple[float, float]],
    work_dt: float,
) -> list[Check]:
    """The energy balance and bounded-response checks of one run.

    Parameters
    ----------
    model
        ``rigid5`` or ``flex7``.
    scenario
        The run's scenario.
    ds
        The run's series (``theta_x``, ``theta_y``, ``f_x``, ``f_y``; flex7
        ``deflection_left``, ``deflection_right``).
    balance
        The run's energy account (:func:`~spreadsim.lagrange.energy.lagrange_energy_balance`).
    move_end
        End of the last move [s].
    moves
        Start and end [s] of the move of each axis (``"x"``, ``"y"``) in ``velocity`` mode.
    work_dt
        Largest interval [s] of the grid on which the works were integrated.

    Returns
    -------
    list of Check
        The check records.
    """
    records = [
        energy_balance_check(
            model,
            balance,
            ENERGY_BALANCE_TOLERANCE,
            "Lagrange's equations: d(T + V)/dt = Q·q̇ - 2D (docs/equations.md)",
            energy_note(work_dt),
        )
    ]
    t = ds["t"].values
    tx, ty = ds["theta_x"].values, ds["theta_y"].values
    deflection, deflections = None, {}
    if "z" in ds:
        deflections = {name: ds[name].values for name in ("deflection_left", "deflection_right")}
        deflection = float(max(np.max(np.abs(w)) for w in deflections.values()))
    oscillations = growth_floors({"theta_x": tx, "theta_y": ty}, deflections)
    saturation = {}
    for axis, force in (("x", "f_x"), ("y", "f_y")):
        d = getattr(scenario.drive, axis)
        if d.mode == "velocity" and axis in moves:
            start, end = moves[axis]
            saturation[f"{axis.upper()} drive"] = saturation_share(t, ds[force].values, d.force_limit, start, end)
    length, g = scenario.machine.hopper.length, scenario.environment.gravity
    records += bounded_response_checks(
        model,
        t,
        move_end,
        2.0 * math.pi * math.sqrt(length / g),
        oscillations,
        np.arccos(np.clip(np.cos(tx) * np.cos(ty), -1.0, 1.0)),
        deflection,
        scenario.machine.beams.span,
        saturation,
    )
    return records
