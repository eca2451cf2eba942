"""Loading of the concrete in the hopper as interFoam tables: the drive's move
(:func:`trapezoid_acceleration`), the frame of a hopper swaying on its hanger
(:func:`swaying_hopper_frame`), and the ``tabulatedAccelerationSource`` table file
(:func:`write_acceleration_table`)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["trapezoid_acceleration", "swaying_hopper_frame", "write_acceleration_table", "TABLE_SPACING"]


def trapezoid_acceleration(
    distance: float, v_max: float, a_max: float, start_time: float, t_end: float, shaper: Any = None, j_max: float = 0.0
) -> np.ndarray:
    """Acceleration table ``(t, a_x, a_z)`` of the drive's move: the trapezoidal (or
    triangular) speed profile, jerk-limited by ``j_max`` [m/s^3] (0: none) and convolved
    with ``shaper``'s impulses when given (:func:`spreadsim.motion.profile.shaped_move`,
    the profile the drives follow).

    Parameters
    ----------
    distance
        Signed travel distance [m].
    v_max, a_max
        Speed and acceleration limits [m/s, m/s^2].
    start_time
        Start of the move [s].
    t_end
        Last time of the table [s].
    shaper
        A :class:`~spreadsim.motion.shapers.Shaper`; None: the plain move.
    j_max
        Jerk limit [m/s^3]; 0: acceleration steps (the table ramps them over 0.1 ms).
    """
    from spreadsim.motion.profile import jerk_time, move_corners, shaped_move
    from spreadsim.motion.shapers import UNSHAPED

    shaper = UNSHAPED if shaper is None else shaper
    if distance == 0.0:
        return np.array([[0.0, 0.0, 0.0], [max(t_end, 1e-6), 0.0, 0.0]])
    times, amps = shaper.arrays()
    t_jerk = jerk_time(a_max, j_max)
    corners = [start_time + c for c in move_corners(distance, v_max, a_max, shaper.times, t_jerk)]
    eps = 1e-4  # the acceleration steps over eps at each corner (a table interpolates linearly)
    rows = [(0.0, 0.0)]
    for c in corners:
        before = shaped_move(c - start_time - 1e-9, distance, v_max, a_max, times, amps, t_jerk)[2]
        after = shaped_move(c - start_time + 1e-9, distance, v_max, a_max, times, amps, t_jerk)[2]
        rows.append((c, before))
        if abs(after - before) > 1e-12 * max(a_max, 1.0):
            rows.append((c + eps, after))
    if rows[-1][0] < t_end:
        rows.append((t_end, 0.0))
    out, last = [], -1.0
    for t, v in rows:
        if t >= 0.0 and t > last + 1e-12:
            out.append((t, v, 0.0))
            last = t
    return np.array(out)


def swaying_hopper_frame(
    t: np.ndarray,
    a_x: np.ndarray,
    a_z: np.ndarray,
    theta: np.ndarray,
    theta_dot: np.ndarray,
    theta_ddot: np.ndarray,
    width: float,
    centroid_height: float,
    gravity: float = 9.80665,
) -> tuple[np.ndarray, np.ndarray]:
    """interFoam acceleration and rotation tables of a hopper swaying on its hanger.

    The hopper is the mass point ``P`` of a pendulum at sway angle ``theta`` (paper
    models: ``hopper = trolley + l (sin theta, -cos theta)`` in XZ), rigidly fixed to its
    hanger, so its frame turns by ``phi = -theta`` about +Y. ``P`` sits at
    ``(width / 2, centroid_height)`` in the section (the concrete's centroid); the mesh
    origin ``O`` (left floor corner) accelerates at
    ``a_O = a_P + phi'' (r_z, -r_x) - phi'^2 r`` with ``r = R (O - P)``. interFoam applies
    ``g - acc`` without rotating g, so the table holds ``acc = g0 - R^T (g0 - a_O)``:
    the effective gravity in hopper axes, tilt included. A pendulum swinging
    quasi-statically at ``tan theta = a / g`` then gives a purely axial effective gravity.

    Parameters
    ----------
    t
        Times [s].
    a_x, a_z
        Ground-frame acceleration of ``P`` [m/s^2].
    theta, theta_dot, theta_ddot
        Sway angle and its rates [rad, rad/s, rad/s^2].
    width, centroid_height
        Section width and the height of ``P`` above the floor [m].
    gravity
        g [m/s^2].

    Returns
    -------
    acceleration, rotation
        Rows ``(t, acc_x, acc_z)`` and ``(t, omega_y, domega_y)`` for :class:`SloshCase`.
    """
    g = gravity
    phi, w, dw = -np.asarray(theta), -np.asarray(theta_dot), -np.asarray(theta_ddot)
    c, s = np.cos(phi), np.sin(phi)
    # R maps hopper axes to ground axes: x' = x c + z s, z' = -x s + z c
    bx, bz = -0.5 * width, -centroid_height
    rx, rz = bx * c + bz * s, -bx * s + bz * c
    aox = np.asarray(a_x) + dw * rz - w**2 * rx
    aoz = np.asarray(a_z) - dw * rx - w**2 * rz
    ex, ez = -aox, -g - aoz  # g0 - a_O, ground axes
    bxh, bzh = ex * c - ez * s, ex * s + ez * c  # R^T (g0 - a_O)
    acc = np.column_stack([t, -bxh, -g - bzh])
    rot = np.column_stack([t, w, dw])
    return acc, rot


#: Spacing of the acceleration table handed to interFoam [s].
TABLE_SPACING = 1.0e-3


def write_acceleration_table(
    path: Path,
    acceleration: Any,
    rotation: Any = (),
    t_end: float = 0.0,
    spacing: float = TABLE_SPACING,
    acceleration_y: Any = (),
) -> Path:
    """Write the ``tabulatedAccelerationSource`` table, resampled uniformly.

    OpenFOAM's ``tabulated6DoFAcceleration`` interpolates its table with a cubic spline
    (``interpolateSplineXY``, parametrized by the row index), not linearly: a table with
    sharp steps (the trapezoidal move, macro-step inputs) then overshoots across whole
    segments -- measured: a 0.4 m/s^2 step at 0.5 s moved the surface 1.6 mm before the
    step. On a uniform grid the spline reproduces straight segments exactly and rounds a
    corner only over one ``spacing``, so the rows ``(t, a_x, a_z)`` (and
    ``(t, omega_y, domega_y)``) are interpolated linearly onto it from 0 to ``t_end``
    (the last row's time if ``t_end`` is 0) plus two spacings, values held past the ends.
    ``acceleration_y`` rows ``(t, a_y)`` fill the Y component (3D box); empty: a_y = 0,
    which is what the 2D section always gets.
    """
    acc = np.asarray(acceleration, dtype=float).reshape(-1, 3)
    rot = (
        np.asarray(rotation, dtype=float).reshape(-1, 3)
        if len(rotation)
        else np.column_stack([acc[:, 0], np.zeros(len(acc)), np.zeros(len(acc))])
    )
    acc_y = np.asarray(acceleration_y, dtype=float).reshape(-1, 2) if len(acceleration_y) else np.zeros((1, 2))
    t_last = float(t_end) if t_end > 0 else float(acc[-1, 0])  # the solver never passes t_end
    n = int(math.ceil(t_last / spacing)) + 3
    tt = np.arange(n) * spacing
    cols = [
        np.interp(tt, acc[:, 0], acc[:, 1]),
        np.interp(tt, acc_y[:, 0], acc_y[:, 1]),
        np.interp(tt, acc[:, 0], acc[:, 2]),
    ]
    cols += [np.interp(tt, rot[:, 0], rot[:, j]) for j in (1, 2)]
    rows = "\n".join(
        f"({t:.9g} (({ax:.9g} {ay:.9g} {az:.9g}) (0 {w:.9g} 0) (0 {dw:.9g} 0)))"
        for t, ax, ay, az, w, dw in zip(tt, *cols)
    )
    path = Path(path)
    path.write_text(f"(\n{rows}\n)\n")
    return path
