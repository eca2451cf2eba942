"""The move profile of a drive: a trapezoid (or triangle) of speed, convolved with the
impulses of an input shaper — the one implementation used by the compiled rigid5/flex7
kernels (its source is compiled into them), the multibody servo set points and the slosh
stage's hopper acceleration.

A move of ``distance`` under the limits ``v_max``, ``a_max`` accelerates for ``t_a``,
cruises for ``t_c`` and decelerates for ``t_a`` (``t_c = 0`` and a lower peak speed when
the distance is too short to reach ``v_max``). A shaper of impulses ``A_i`` at times
``t_i`` (``sum A_i = 1``) turns the command ``r(t)`` into ``sum_i A_i r(t - t_i)``: the
same distance, the move longer by the shaper's duration (Singer & Seering 1990).
Impulses are stored as two arrays of :data:`MAX_IMPULSES` entries, unused amplitudes 0;
the unshaped move is one impulse of amplitude 1 at 0.

Everything here is numba ``njit`` code that plain Python calls too; this module imports
nothing but ``math`` and numba, so that its source can be appended to a generated kernel.
"""

import math

from numba import njit

#: Most impulses a shaped move may have (a shaper for two modes of three impulses: 9).
MAX_IMPULSES = 16


@njit(cache=True)
def move_phases(distance, v_max, a_max):
    """``(t_a, t_c, v_peak)`` of the trapezoidal move: acceleration and cruise times [s]
    and the peak speed [m/s] (a triangle when ``distance`` is too short for ``v_max``)."""
    d = abs(distance)
    if d == 0.0:
        return 0.0, 0.0, 0.0
    if v_max * v_max / a_max > d:
        t_a = math.sqrt(d / a_max)
        return t_a, 0.0, a_max * t_a
    return v_max / a_max, (d - v_max * v_max / a_max) / v_max, v_max


@njit(cache=True)
def trapezoid(tau, distance, v_max, a_max):
    """Position, speed and acceleration ``tau`` seconds after the start of the move
    (zero before it, ``distance`` after it)."""
    if tau <= 0.0 or distance == 0.0:
        return 0.0, 0.0, 0.0
    sgn = 1.0 if distance > 0.0 else -1.0
    t_a, t_c, v_pk = move_phases(distance, v_max, a_max)
    if tau < t_a:
        return sgn * 0.5 * a_max * tau * tau, sgn * a_max * tau, sgn * a_max
    s_a = 0.5 * a_max * t_a * t_a
    if tau < t_a + t_c:
        return sgn * (s_a + v_pk * (tau - t_a)), sgn * v_pk, 0.0
    t3 = tau - t_a - t_c
    if t3 < t_a:
        return sgn * (s_a + v_pk * t_c + v_pk * t3 - 0.5 * a_max * t3 * t3), sgn * (v_pk - a_max * t3), -sgn * a_max
    return distance, 0.0, 0.0


@njit(cache=True)
def trapezoid_integral(tau, distance, v_max, a_max):
    """``int_0^tau s dt`` of :func:`trapezoid`'s position [m s] (for the jerk-limited move)."""
    if tau <= 0.0 or distance == 0.0:
        return 0.0
    sgn = 1.0 if distance > 0.0 else -1.0
    t_a, t_c, v_pk = move_phases(distance, v_max, a_max)
    t1 = min(tau, t_a)
    out = a_max * t1**3 / 6.0
    if tau <= t_a:
        return sgn * out
    s_a = 0.5 * a_max * t_a * t_a
    t2 = min(tau, t_a + t_c) - t_a
    out += s_a * t2 + 0.5 * v_pk * t2 * t2
    if tau <= t_a + t_c:
        return sgn * out
    s_c = s_a + v_pk * t_c
    t3 = min(tau, 2.0 * t_a + t_c) - t_a - t_c
    out += s_c * t3 + 0.5 * v_pk * t3 * t3 - a_max * t3**3 / 6.0
    if tau <= 2.0 * t_a + t_c:
        return sgn * out
    return sgn * out + distance * (tau - 2.0 * t_a - t_c)


@njit(cache=True)
def jerk_limited(tau, distance, v_max, a_max, t_jerk):
    """The trapezoid averaged over a window of ``t_jerk`` [s]: acceleration ramps of
    jerk ``a_max / t_jerk`` instead of steps (an S-curve; ``t_jerk = 0``: the trapezoid)."""
    if t_jerk <= 0.0:
        return trapezoid(tau, distance, v_max, a_max)
    s0, v0, _ = trapezoid(tau, distance, v_max, a_max)
    s1, v1, _ = trapezoid(tau - t_jerk, distance, v_max, a_max)
    big = trapezoid_integral(tau, distance, v_max, a_max) - trapezoid_integral(tau - t_jerk, distance, v_max, a_max)
    return big / t_jerk, (s0 - s1) / t_jerk, (v0 - v1) / t_jerk


@njit(cache=True)
def shaped_move(tau, distance, v_max, a_max, times, amplitudes, t_jerk=0.0):
    """Position, speed and acceleration of the (jerk-limited, :func:`jerk_limited`) move
    convolved with the impulses ``amplitudes[i]`` at ``times[i]`` (:data:`MAX_IMPULSES`
    each, unused 0)."""
    s = 0.0
    v = 0.0
    a = 0.0
    for i in range(times.shape[0]):
        amp = amplitudes[i]
        if amp != 0.0:
            si, vi, ai = jerk_limited(tau - times[i], distance, v_max, a_max, t_jerk)
            s += amp * si
            v += amp * vi
            a += amp * ai
    return s, v, a


def loop_gains(mass: float, bandwidth: float) -> tuple[float, float]:
    """``(stiffness, damping)`` [N/m, N s/m] of the servo's position loop of ``bandwidth``
    [Hz] on ``mass`` [kg]: ``m w²`` and ``2 m w`` with ``w = 2 pi bandwidth`` -- a
    critically damped second-order loop. The one formula of the Lagrange models and the
    multibody servo (plain Python: it sets the kernels' parameters, it is not called in them)."""
    omega = 2.0 * math.pi * bandwidth
    return mass * omega**2, 2.0 * mass * omega


@njit(cache=True)
def servo_force(target, v_ref, a_ref, pos, vel, mass, resistance, stiffness, damping, limit):
    """Axis force [N] of the speed controller that follows a move: feedforward of the
    reference acceleration and travel resistance, ``mass * a_ref + resistance * v_ref``, plus
    a PD loop on the reference, ``stiffness * (target - pos) + damping * (v_ref - vel)``,
    saturated at ``±limit``. ``target`` is the reference position, ``v_ref``/``a_ref`` its
    rates; the analytic models use ``stiffness = mass w²``, ``damping = 2 mass w`` with
    ``w = 2 pi bandwidth``."""
    f = mass * a_ref + resistance * v_ref + stiffness * (target - pos) + damping * (v_ref - vel)
    if f > limit:
        return limit
    if f < -limit:
        return -limit
    return f


def jerk_time(a_max: float, j_max: float) -> float:
    """Length of the acceleration ramps [s] for a jerk limit ``j_max`` (0: none)."""
    return a_max / j_max if j_max > 0.0 else 0.0


def move_corners(
    distance: float, v_max: float, a_max: float, times: "list[float] | tuple[float, ...]", t_jerk: float = 0.0
) -> list[float]:
    """Times after the start [s] where the (shaped, jerk-limited) move's acceleration
    changes slope or steps: the integrator steps there, tables sample there."""
    t_a, t_c, _ = move_phases(distance, v_max, a_max)
    base = (0.0, t_a, t_a + t_c, 2.0 * t_a + t_c)
    return sorted({t_i + c + j for t_i in times for c in base for j in ((0.0, t_jerk) if t_jerk > 0.0 else (0.0,))})
