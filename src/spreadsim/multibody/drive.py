"""The drive law of the multibody model: every motor's servo command, step by step.

Each axis runs the speed controller shared with the analytic models
(:func:`drive_command`): the feedforward of the (shaped) move on the axis's fed-forward
mass (:func:`feed_mass`) plus a loop of bandwidth ``drive.*.bandwidth``, saturated at
``force_limit``. In the exudyn model the loop is a spring-damper connector of each motor
(:func:`install_loop_gains` sets its gains once); before every step
:func:`update_drives` moves its set point along the move and applies the rest of the law
as a load. :func:`motor_torque` is the torque a motor reports for the output series.

The input shaper of each axis is an input of the model (:func:`given_shapers`): it is
designed on the linear models by the caller (:func:`spreadsim.machine.shaping.drive_shapers`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from spreadsim.errors import SpreadsimError
from spreadsim.motion.profile import jerk_time, loop_gains, servo_force, shaped_move
from spreadsim.motion.shapers import UNSHAPED, Shaper
from spreadsim.scenario import Drive, Scenario

from .model import Motor, SpreaderModel

__all__ = [
    "given_shapers",
    "feed_mass",
    "drive_command",
    "DriveLine",
    "drive_lines",
    "motor_torque",
    "install_loop_gains",
    "update_drives",
]


def feed_mass(model: SpreaderModel, axis: str) -> float:
    """Mass the speed controller of ``axis`` feeds forward [kg] (moving parts + reflected motor inertia).

    Parameters
    ----------
    model
        The built multibody model (rigid beams: their steel moves with the cart).
    axis
        ``"x"`` (trolley) or ``"y"`` (cart, which carries the trolley and the beams).

    Returns
    -------
    float
        Trolley + hopper (+ cart and beams on ``y``) + the motors' inertia reflected through the pinion.
    """
    mach = model.scenario.machine
    mass = mach.trolley.mass + mach.hopper.mass
    if axis == "y":
        mass += mach.cart.mass + sum(fb.mass for fb in model.flex)
        if model.beams == "rigid":
            from spreadsim.section import beam_steel_mass

            mass += 2.0 * beam_steel_mass(mach.beams)
    r_p = model.scenario.multibody.pinion_radius
    mass += sum(m.inertia / r_p**2 for m in model.motors if m.axis == axis)
    return mass


def drive_command(
    t: float, pos: float, vel: float, d: Drive, start: float, mass: float, resistance: float, shaper: Shaper = UNSHAPED
) -> float:
    """Axis force [N] of the drive law shared with the analytic models.

    ``velocity`` mode: ``m a_ref + B v_ref + m w² (s_ref - s) + 2 m w (v_ref - v)`` with
    ``w = 2 pi bandwidth`` and the reference of the (shaped) move
    (:func:`~spreadsim.motion.profile.shaped_move`), saturated at ``force_limit``;
    ``force`` mode: the force level or table; ``free``: 0.

    Parameters
    ----------
    t
        Time [s].
    pos, vel
        Axis position [m] and speed [m/s].
    d
        The axis's ``drive.x`` or ``drive.y``.
    start
        Axis position at which the move starts [m].
    mass
        Fed-forward mass [kg] (:func:`feed_mass`).
    resistance
        Travel resistance [N s/m] the feedforward makes up for.
    shaper
        Input shaper of the move.

    Returns
    -------
    float
        The axis force [N].
    """
    if d.mode == "free":
        return 0.0
    if d.mode == "force":
        if d.force_table:
            tab = np.asarray(d.force_table)
            return float(np.interp(t, tab[:, 0], tab[:, 1]))
        return d.force if d.force_start <= t < d.force_end else 0.0
    s_ref, v_ref, a_ref = shaped_move(
        t - d.start_time, d.distance, d.v_max, d.a_max, *shaper.arrays(), jerk_time(d.a_max, d.j_max)
    )
    stiffness, damping = loop_gains(mass, d.bandwidth)
    return float(
        servo_force(start + s_ref, v_ref, a_ref, pos, vel, mass, resistance, stiffness, damping, d.force_limit)
    )


@dataclass(frozen=True)
class DriveLine:
    """What one motor's servo needs every step, read from the scenario once."""

    motor: Motor
    drive: Drive
    mass: float  # fed-forward mass of the axis [kg]
    resistance: float  # travel resistance [N s/m]
    times: np.ndarray  # shaper impulse times [s]
    amplitudes: np.ndarray
    t_jerk: float
    shaper: Shaper  # the axis's shaper (times and amplitudes above are its padded arrays)


def given_shapers(scenario: Scenario, shapers: Mapping[str, Shaper] | None) -> dict[str, Shaper]:
    """The input shaper of each axis the model drives its moves with: ``shapers``, designed by
    the caller (:func:`spreadsim.machine.shaping.drive_shapers`), or for None the plain
    moves of a scenario that shapes none.

    Raises
    ------
    SpreadsimError
        ``shapers`` None while a drive shapes its move (``drive.<axis>.shaper``): the
        multibody model does not design shapers.
    """
    if shapers is not None:
        return {axis: shapers[axis] for axis in ("x", "y")}
    for axis in ("x", "y"):
        d = getattr(scenario.drive, axis)
        if d.shaper != "none" and d.mode == "velocity" and d.distance != 0.0:
            raise SpreadsimError(
                f"multibody: drive.{axis}.shaper = {d.shaper!r}, but the model was given no shapers: the input "
                "shapers are designed on the linear model (spreadsim.machine.shaping.drive_shapers(scenario)) "
                "and handed in as shapers="
            )
    return {"x": UNSHAPED, "y": UNSHAPED}


def drive_lines(model: SpreaderModel, shapers: Mapping[str, Shaper]) -> list[DriveLine]:
    """One :class:`DriveLine` per motor of ``model``, in the order of ``model.motors``.

    Parameters
    ----------
    model
        The built multibody model (its scenario, motors and moving masses).
    shapers
        The input shaper of each axis (``"x"``, ``"y"``), as
        :func:`~spreadsim.machine.shaping.drive_shapers` gives them (:func:`given_shapers`).

    Returns
    -------
    list of DriveLine
        The drive law's constants of each motor.
    """
    scenario = model.scenario
    feed = {axis: feed_mass(model, axis) for axis in ("x", "y")}
    lines = []
    for mot in model.motors:
        d = scenario.drive.x if mot.axis == "x" else scenario.drive.y
        resistance = scenario.machine.damping.x if mot.axis == "x" else scenario.machine.damping.y
        times, amplitudes = shapers[mot.axis].arrays()
        lines.append(
            DriveLine(
                mot,
                d,
                feed[mot.axis],
                resistance,
                times,
                amplitudes,
                jerk_time(d.a_max, d.j_max),
                shapers[mot.axis],
            )
        )
    return lines


def motor_torque(line: DriveLine, t: float, s: float, s_t: float, pinion_radius: float, gear_ratio: float) -> float:
    """Motor-shaft torque [N m] of one motor's controller.

    Parameters
    ----------
    line
        The motor's drive line.
    t
        Time [s].
    s, s_t
        Pinion travel from the motor's start [m] and its speed [m/s].
    pinion_radius, gear_ratio
        ``multibody.pinion_radius`` [m] and ``multibody.gear_ratio``.

    Returns
    -------
    float
        The motor's share of the axis force, through pinion and gear.
    """
    mot = line.motor
    f = drive_command(t, mot.start + s, s_t, line.drive, mot.start, line.mass, line.resistance, line.shaper)
    return mot.share * f * pinion_radius / gear_ratio


def install_loop_gains(mbs: Any, lines: list[DriveLine]) -> None:
    """Set the gains of the servo loops (spring-damper to the set point) of the
    ``velocity``-mode motors in the exudyn system ``mbs``."""
    for line in lines:
        if line.drive.mode != "velocity":
            continue
        stiffness, damping = loop_gains(line.mass, line.drive.bandwidth)
        # the motors of one axis share its loop: a share of 1/2 scales the gains exactly
        mbs.SetObjectParameter(line.motor.pd, "stiffness", line.motor.share * stiffness)
        mbs.SetObjectParameter(line.motor.pd, "damping", line.motor.share * damping)


def update_drives(mbs: Any, lines: list[DriveLine], t: float) -> None:
    """Set points and feedforward of every servo for the step starting at ``t``.

    In ``velocity`` mode the loop (stiffness m w², damping 2 m w to the profile) is
    an element of the model; the feedforward ``m a_ref + B v_ref + 2 m w v_ref`` is
    held over the step. When the controller force would exceed ``force_limit``, the
    loop is opened and the limit force applied instead (torque saturation).

    Parameters
    ----------
    mbs
        The exudyn system the motors of ``lines`` belong to.
    lines
        The drive lines of its motors.
    t
        Start of the step [s].
    """
    import exudyn as exu

    ov = exu.OutputVariableType
    for line in lines:
        mot, d = line.motor, line.drive
        if d.mode != "velocity":
            mbs.SetLoadParameter(mot.load, "load", mot.share * drive_command(t, 0.0, 0.0, d, 0.0, 0.0, 0.0))
            continue
        s_ref, v_ref, a_ref = shaped_move(
            t - d.start_time, d.distance, d.v_max, d.a_max, line.times, line.amplitudes, line.t_jerk
        )
        mass = line.mass
        stiffness, damping = loop_gains(mass, d.bandwidth)
        s_now = float(np.ravel(mbs.GetNodeOutput(mot.node, ov.Coordinates))[0])
        v_now = float(np.ravel(mbs.GetNodeOutput(mot.node, ov.Coordinates_t))[0])
        total = servo_force(s_ref, v_ref, a_ref, s_now, v_now, mass, line.resistance, stiffness, damping, d.force_limit)
        unsaturated = abs(total) < d.force_limit  # saturated: exactly at the limit
        mbs.SetObjectParameter(mot.pd, "activeConnector", unsaturated)
        mbs.SetObjectParameter(mot.pd, "offset", s_ref)
        # the loop's spring-damper is in the model; the load is the rest of the law: feedforward
        feedforward = mass * a_ref + line.resistance * v_ref + damping * v_ref
        mbs.SetLoadParameter(mot.load, "load", mot.share * (feedforward if unsaturated else total))
