"""The checks every multibody run passes before it is a result.

:func:`run_checks` gives the records (:func:`spreadsim.verdicts.check`) of one run: its
energy balance (:mod:`spreadsim.multibody.energy`, group ``conservation``) and its bounded
response (:func:`spreadsim.verdicts.bounded_response_checks`, group ``sanity``);
:func:`~spreadsim.multibody.results.summarize` puts them into the run's ``summary["checks"]``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from spreadsim.motion.moves import move_duration, move_end_time
from spreadsim.verdicts import (
    Check,
    EnergyBalance,
    bounded_response_checks,
    check,
    energy_balance_check,
    growth_floors,
    saturation_share,
)

if TYPE_CHECKING:  # only for the annotation: the subsystem does not need its checks' module
    from .subsystem import MultibodySubsystem

__all__ = ["ENERGY_BALANCE_TOLERANCE", "run_checks"]

#: Largest relative residual of the energy balance of a valid multibody run [-]; see docs/validation.md.
ENERGY_BALANCE_TOLERANCE = 1e-2

_SOURCE = "work-energy theorem of the exudyn model's bodies, springs, dampers, drives and loads (docs/validation.md)"


def _energy_record(balance: EnergyBalance | list[str], output_dt: float, time_step: float) -> Check:
    """The energy balance's record, or an ``info`` record naming the items it cannot account for."""
    if isinstance(balance, list):
        return check(
            "conservation",
            "multibody: energy balance",
            None,
            0.0,
            _SOURCE,
            "",
            ENERGY_BALANCE_TOLERANCE,
            absolute=True,
            note="not evaluated: the account has no energy terms for " + ", ".join(balance),
        )
    note = (
        f"{ENERGY_BALANCE_TOLERANCE:g}: valid runs leave at most 6.5e-4 when the series are sampled every time step "
        "(paper move, 10 t funnel hopper, 12 m span, 8 m move, slosh modes as bodies, one-way slosh loads; rigid "
        "and flexible beams) and 2.2e-3 when they are sampled every second step or more (--fast: 20 ms; the "
        "co-simulation's 2 ms steps): the works are integrated by the trapezoid rule on the output samples, whose "
        "error grows with the interval over the drive loop's settling time (about 9 ms) at the corners of the "
        f"move; generalized-alpha's own dissipation is smaller. Here: output every {output_dt:g} s, time step "
        f"{time_step:g} s. A damper that feeds energy in, an element applying another force than it declares or "
        "a force left out of the account leaves a residual of the order of its work"
    )
    return energy_balance_check("multibody", balance, ENERGY_BALANCE_TOLERANCE, _SOURCE, note)


def run_checks(sub: MultibodySubsystem, ds: xr.Dataset, balance: EnergyBalance | list[str]) -> list[Check]:
    """The energy balance and bounded-response checks of one multibody run.

    Parameters
    ----------
    sub
        The subsystem after its run (scenario, model, drive lines and their shapers).
    ds
        The run's series (:meth:`~spreadsim.multibody.subsystem.MultibodySubsystem.collect`).
    balance
        Its energy account (:func:`~spreadsim.multibody.energy.multibody_energy_balance`), or
        the items it could not account for.

    Returns
    -------
    list of dict
        The check records.
    """
    scenario, model = sub.scenario, sub.model
    records = [_energy_record(balance, scenario.simulation.output_dt, scenario.multibody.time_step)]
    t = ds["t"].values
    tx, ty = ds["theta_x"].values, ds["theta_y"].values
    deflections = {"trolley_z": ds["trolley_z"].values}
    largest = [float(np.max(np.abs(ds["trolley_z"].values)))] if ds.sizes["t"] else []
    if "rail_deflection" in ds:
        uz = ds["rail_deflection"].values  # (t, beam, station)
        for b, name in enumerate(("left", "right")):
            deflections[f"rail_deflection_{name}"] = uz[:, b, :].min(axis=1)
        largest.append(float(np.max(np.abs(uz))))
    shapers = sub.shapers
    mb = scenario.multibody
    saturation = {}
    for k, mot in enumerate(model.motors):
        d = scenario.drive.x if mot.axis == "x" else scenario.drive.y
        if d.mode != "velocity" or d.distance == 0.0:
            continue
        start = d.start_time
        limit = mot.share * d.force_limit * mb.pinion_radius / mb.gear_ratio
        torque = ds["motor_torque"].values[:, k]
        saturation[f"{mot.name} motor"] = saturation_share(
            t, torque, limit, start, start + move_duration(d, shapers[mot.axis])
        )
    length, g = scenario.machine.hopper.length, scenario.environment.gravity
    records += bounded_response_checks(
        "multibody",
        t,
        move_end_time(scenario, shapers),
        2.0 * math.pi * math.sqrt(length / g),
        growth_floors({"theta_x": tx, "theta_y": ty}, deflections),
        np.arccos(np.clip(np.cos(tx) * np.cos(ty), -1.0, 1.0)),
        max(largest) if largest else None,
        scenario.machine.beams.span,
        saturation,
    )
    return records
