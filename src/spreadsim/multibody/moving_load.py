"""The cart beams' moving-load amplification through the multibody model.

The FE stage runs a constant force across the simply supported beam at constant speed
(:mod:`spreadsim.fem.moving_load`, ``spreadsim beam SCENARIO --moving-load SPEED``) and
reports ``max w_mid / max w_static_mid``. Here the multibody model's trolley crosses the
flexible beams once at that speed, on its four wheels with the hopper on its hanger, and
the same ratio is taken of the rail line's deflection at mid-span (mean of both beams,
relative to their support frames): the peak over the crossing against the static
deflection with the trolley parked at mid-span, both at the same ``multibody.time_step``.

The crossing starts from the end of the travel range and accelerates through a ZV input
shaper designed on the hopper's sway (``drive.x.shaper = "zv"``, Singer & Seering 1990),
so that the hopper crosses the span without swinging: the FE load is a constant force,
and a swinging hopper adds its pendulum tension, ``m g θ₀²`` at twice the sway frequency
for a swing of amplitude ``θ₀``, which is not the beams' dynamics (docs/multibody.md,
"Time step"). The shaper is designed by the caller's ``design_shapers`` (the linear model's
sway: :func:`spreadsim.machine.shaping.drive_shapers`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import xarray as xr

from spreadsim.motion.shapers import Shaper
from spreadsim.scenario import Scenario, with_values

from .flexbody import FlexibleBeam
from .simulate import simulate_multibody

__all__ = ["MovingTrolley", "crossing_scenario", "parked_scenario", "midspan_deflection", "multibody_moving_load"]

#: simulated time after the end of the crossing move [s]
AFTER_MOVE = 0.5

#: the trolley's speed may differ by this fraction from the crossing speed while its wheels
#: are within a wheelbase of mid-span
SPEED_TOLERANCE = 0.01


@dataclass(frozen=True)
class MovingTrolley:
    """Mid-span rail deflection of the multibody model while its trolley crosses the beams.

    Attributes
    ----------
    t : (n,) float
        Time [s].
    trolley_x : (n,) float
        Trolley position along the beams [m].
    w_mid : (n,) float
        Deflection of the rail line at mid-span, positive down, mean of both beams [m].
    w_static : float
        The same with the trolley parked at mid-span in static equilibrium [m].
    speed : float
        Crossing speed [m/s].
    time_step : float
        Step of the generalized-alpha integrator [s].
    """

    t: np.ndarray
    trolley_x: np.ndarray
    w_mid: np.ndarray
    w_static: float
    speed: float
    time_step: float

    @property
    def daf(self) -> float:
        """Dynamic amplification factor ``max w_mid / w_static`` [-]."""
        return float(np.max(self.w_mid) / self.w_static)


def crossing_scenario(scenario: Scenario, speed: float) -> Scenario:
    """``scenario`` with the trolley crossing the travel range once at ``speed`` [m/s].

    The trolley starts at rest at the lower end of ``scenario.travel_range`` and travels to
    the upper end with the scenario's acceleration through a ZV shaper on the sway; the cart
    is parked; results are sampled every ``multibody.time_step``.
    """
    x0, x1 = scenario.travel_range
    d = scenario.drive.x
    sway_period = 2.0 * np.pi * np.sqrt(scenario.machine.hopper.length / scenario.environment.gravity)
    move = (x1 - x0) / speed + speed / d.a_max + sway_period  # the ZV shaper lengthens it by half a period
    return with_values(
        scenario,
        {
            "initial.x": x0,
            "drive.x.mode": "velocity",
            "drive.x.distance": x1 - x0,
            "drive.x.v_max": speed,
            "drive.x.shaper": "zv",
            "drive.y.distance": 0.0,
            "simulation.t_end": d.start_time + move + AFTER_MOVE,
            "simulation.output_dt": scenario.multibody.time_step,
        },
    )


def parked_scenario(scenario: Scenario) -> Scenario:
    """``scenario`` with the trolley parked at mid-span (two steps simulated: the static
    equilibrium is the first sample)."""
    step = scenario.multibody.time_step
    return with_values(
        scenario,
        {
            "initial.x": 0.5 * scenario.machine.beams.span,
            "drive.x.distance": 0.0,
            "drive.y.distance": 0.0,
            "simulation.t_end": 2.0 * step,
            "simulation.output_dt": step,
        },
    )


def midspan_deflection(dataset: xr.Dataset, span: float) -> np.ndarray:
    """Rail-line deflection at mid-span [m], positive down, mean of both beams, at every sample
    of a multibody run's ``rail_deflection(t, beam, station_x)`` (linear between stations)."""
    uz = dataset["rail_deflection"].values
    xs = dataset["station_x"].values
    at_mid = np.array([[np.interp(0.5 * span, xs, uz[i, b]) for b in range(uz.shape[1])] for i in range(uz.shape[0])])
    return -at_mid.mean(axis=1)


def multibody_moving_load(
    scenario: Scenario,
    flex: list[FlexibleBeam],
    speed: float,
    design_shapers: Callable[[Scenario], Mapping[str, Shaper]],
) -> MovingTrolley:
    """The trolley of the multibody model crossing the flexible beams once at ``speed``.

    Parameters
    ----------
    scenario
        The scenario (its ``multibody.time_step``, beams, trolley, hopper and drive).
    flex
        The two flexible beams (:func:`~spreadsim.machine.beams.beams_for`).
    speed
        Crossing speed [m/s] (the FE stage's ``--moving-load`` speed).
    design_shapers
        The input shapers of a scenario's drives (:func:`spreadsim.machine.shaping.drive_shapers`),
        called on the crossing's scenario (:func:`crossing_scenario`).

    Returns
    -------
    MovingTrolley
        Its ``daf`` is the multibody model's counterpart of the FE stage's ``moving_load_daf``.

    Raises
    ------
    ValueError
        When the trolley is not at ``speed`` (within 1 %) while its wheels pass mid-span,
        e.g. an acceleration too low for the span (raise ``drive.x.a_max``).
    """
    span = scenario.machine.beams.span
    static = simulate_multibody(parked_scenario(scenario), flex).dataset
    crossing = crossing_scenario(scenario, speed)
    run = simulate_multibody(crossing, flex, shapers=design_shapers(crossing)).dataset
    x = run["trolley_x"].values
    near = np.abs(x - 0.5 * span) <= scenario.multibody.wheelbase
    v = run["trolley_x_dot"].values[near]
    off = float(np.max(np.abs(v - speed))) if near.any() else float("inf")
    if off > SPEED_TOLERANCE * speed:
        raise ValueError(
            f"the trolley does not cross mid-span at {speed:g} m/s (off by up to {off:.3g} m/s within a wheelbase of "
            f"it): raise drive.x.a_max (now {scenario.drive.x.a_max:g} m/s²) if it is still accelerating there"
        )
    return MovingTrolley(
        t=run["t"].values,
        trolley_x=x,
        w_mid=midspan_deflection(run, span),
        w_static=float(midspan_deflection(static, span)[0]),
        speed=speed,
        time_step=scenario.multibody.time_step,
    )
