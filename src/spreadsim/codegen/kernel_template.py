"""Integrator kernel appended to every generated model module (not imported on its own).

The generated module defines, before this text:

* ``N_Q`` — number of coordinates; the state is ``s = [q (N_Q), q̇ (N_Q)]``;
* ``N_INPUTS`` — number of inputs (5);
* ``mass_forcing(t, s, p, u, Mo, fo)`` — fills the mass matrix ``Mo`` and forcing ``fo``;
* ``X_INDEX, Y_INDEX`` — positions of the drive coordinates x, y in q.

Everything here is numba ``njit`` code without allocation inside the step loop: a
Dormand–Prince 5(4) integrator with PI step-size control, Hairer's 4th-order dense
output at the requested output times, step clamping at known input discontinuities
(breakpoints), travel-range checks and a status code instead of silent NaNs.

Drive parameter rows ``dp[axis, :]`` (axis 0 = x, 1 = y):
0 mode (0 free, 1 force, 2 velocity), 1 force [N], 2 force on [s], 3 force off [s],
4 number of force-table rows, 5 move start position [m], 6 distance [m],
7 v_max [m/s], 8 a_max [m/s²], 9 move start time [s], 10 position gain [N/m],
11 speed gain [N s/m], 12 feed-forward mass [kg], 13 force limit [N],
14 viscous resistance fed forward [N s/m], 15 jerk ramp time a_max / j_max [s] (0: none), then the move's input-shaper
impulse times [s] and amplitudes, ``MAX_IMPULSES`` each (:mod:`spreadsim.motion.profile`,
whose source precedes this text in the generated module).
``tables[axis, 0, :n]`` are table times, ``tables[axis, 1, :n]`` forces.
``loads[k] = [t, F_hx, F_hy, F_hz]`` is the external hopper force history (linear
interpolation, zero outside its time range; zero rows: no load). Inputs
``u = [f_x, f_y, F_hx, F_hy, F_hz]``.

Status codes: 0 ok, 2 left the travel range, 3 non-finite state, 4 step limit,
5 step size underflow.
"""
# ruff: noqa: F821  (N_Q, N_INPUTS, mass_forcing, *_INDEX come from the generated header; shaped_move, servo_force, MAX_IMPULSES from motion/profile.py before this text)

import math

import numpy as np
from numba import njit, prange

STATUS_OK = 0
STATUS_TRAVEL = 2
STATUS_NONFINITE = 3
STATUS_MAX_STEPS = 4
STATUS_STEP_UNDERFLOW = 5


@njit(cache=True, inline="always")
def table_force(t, tables, axis, n):
    tt = tables[axis, 0]
    ff = tables[axis, 1]
    if t <= tt[0]:
        return ff[0]
    if t >= tt[n - 1]:
        return ff[n - 1]
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if tt[mid] <= t:
            lo = mid
        else:
            hi = mid
    w = (t - tt[lo]) / (tt[hi] - tt[lo])
    return ff[lo] + w * (ff[hi] - ff[lo])


@njit(cache=True, inline="always")
def axis_force(t, pos, vel, dp, tables, axis):
    mode = dp[axis, 0]
    if mode == 0.0:
        return 0.0
    if mode == 1.0:
        n = int(dp[axis, 4])
        if n > 0:
            return table_force(t, tables, axis, n)
        if dp[axis, 2] <= t < dp[axis, 3]:
            return dp[axis, 1]
        return 0.0
    s_ref, v_ref, a_ref = shaped_move(t - dp[axis, 9], dp[axis, 6], dp[axis, 7], dp[axis, 8],
                                      dp[axis, 16 : 16 + MAX_IMPULSES], dp[axis, 16 + MAX_IMPULSES : 16 + 2 * MAX_IMPULSES], dp[axis, 15])
    return servo_force(dp[axis, 5] + s_ref, v_ref, a_ref, pos, vel, dp[axis, 12], dp[axis, 14], dp[axis, 10], dp[axis, 11], dp[axis, 13])


@njit(cache=True, inline="always")
def hopper_loads(t, loads, u):
    n = loads.shape[0]
    u[2] = 0.0
    u[3] = 0.0
    u[4] = 0.0
    if n == 0 or t < loads[0, 0] or t > loads[n - 1, 0]:
        return
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if loads[mid, 0] <= t:
            lo = mid
        else:
            hi = mid
    span = loads[hi, 0] - loads[lo, 0]
    w = (t - loads[lo, 0]) / span if span > 0.0 else 0.0
    for k in range(3):
        u[2 + k] = loads[lo, 1 + k] + w * (loads[hi, 1 + k] - loads[lo, 1 + k])


@njit(cache=True, inline="always")
def drive_forces(t, s, dp, tables, loads, u):
    u[0] = axis_force(t, s[X_INDEX], s[N_Q + X_INDEX], dp, tables, 0)
    u[1] = axis_force(t, s[Y_INDEX], s[N_Q + Y_INDEX], dp, tables, 1)
    hopper_loads(t, loads, u)


@njit(cache=True, inline="always")
def solve_spd(a, b):
    """Solve a b' = b in place by Cholesky (a is overwritten; a must be SPD)."""
    n = b.shape[0]
    for j in range(n):
        d = a[j, j]
        for k in range(j):
            d -= a[j, k] * a[j, k]
        d = math.sqrt(d)
        a[j, j] = d
        for i in range(j + 1, n):
            v = a[i, j]
            for k in range(j):
                v -= a[i, k] * a[j, k]
            a[i, j] = v / d
    for i in range(n):
        v = b[i]
        for k in range(i):
            v -= a[i, k] * b[k]
        b[i] = v / a[i, i]
    for i in range(n - 1, -1, -1):
        v = b[i]
        for k in range(i + 1, n):
            v -= a[k, i] * b[k]
        b[i] = v / a[i, i]


@njit(cache=True)
def rhs(t, s, p, dp, tables, loads, out, mw, fw, u):
    drive_forces(t, s, dp, tables, loads, u)
    mass_forcing(t, s, p, u, mw, fw)
    solve_spd(mw, fw)
    for i in range(N_Q):
        out[i] = s[N_Q + i]
        out[N_Q + i] = fw[i]


@njit(cache=True)
def rhs_alloc(t, s, p, dp, tables, loads):
    """Right-hand side ``ds/dt`` (allocating; for tests and baselines)."""
    out = np.empty(2 * N_Q)
    rhs(t, s, p, dp, tables, loads, out, np.empty((N_Q, N_Q)), np.empty(N_Q), np.empty(N_INPUTS))
    return out


@njit(cache=True)
def rate_series(t_out, s_out, p, dp, tables, loads):
    """``ds/dt`` at every output sample (accelerations in the second half)."""
    n_out = t_out.shape[0]
    rates = np.empty(s_out.shape)
    mw = np.empty((N_Q, N_Q))
    fw = np.empty(N_Q)
    u = np.empty(N_INPUTS)
    for j in range(n_out):
        rhs(t_out[j], s_out[j], p, dp, tables, loads, rates[j], mw, fw, u)
    return rates


@njit(cache=True)
def _error_norm(y, y_new, err_vec, rtol, atol):
    acc = 0.0
    n = y.shape[0]
    for i in range(n):
        sc = atol + rtol * max(abs(y[i]), abs(y_new[i]))
        e = err_vec[i] / sc
        acc += e * e
    return math.sqrt(acc / n)


@njit(cache=True)
def integrate(s0, t0, t_out, p, dp, tables, loads, limits, breaks, rtol, atol, max_steps, s_out, stats):
    """Integrate from ``(t0, s0)``, writing the state at each ``t_out[j]`` into ``s_out[j]``.

    ``limits = [x_min, x_max, y_min, y_max]`` is the allowed travel; ``breaks`` are
    sorted times where the inputs jump (steps end exactly there). ``stats`` receives
    ``[status, t_reached, n_accepted, n_rejected, n_rhs]``. Returns the status code.
    """
    n = s0.shape[0]
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    k5 = np.empty(n)
    k6 = np.empty(n)
    k7 = np.empty(n)
    y = s0.copy()
    y_new = np.empty(n)
    tmp = np.empty(n)
    err = np.empty(n)
    r1 = np.empty(n)
    r2 = np.empty(n)
    r3 = np.empty(n)
    r4 = np.empty(n)
    r5 = np.empty(n)
    mw = np.empty((N_Q, N_Q))
    fw = np.empty(N_Q)
    u = np.empty(N_INPUTS)

    n_out = t_out.shape[0]
    t_end = t_out[n_out - 1]
    j = 0
    while j < n_out and t_out[j] <= t0:
        for i in range(n):
            s_out[j, i] = y[i]
        j += 1
    n_acc = 0
    n_rej = 0
    n_f = 0
    t = t0
    status = STATUS_OK
    ib = 0
    while ib < breaks.shape[0] and breaks[ib] <= t:
        ib += 1

    rhs(t, y, p, dp, tables, loads, k1, mw, fw, u)
    n_f += 1
    # Initial step (Hairer & Wanner, II.4).
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol + rtol * abs(y[i])
        d0 += (y[i] / sc) ** 2
        d1 += (k1[i] / sc) ** 2
    d0 = math.sqrt(d0 / n)
    d1 = math.sqrt(d1 / n)
    h = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h = min(h, t_end - t)
    for i in range(n):
        tmp[i] = y[i] + h * k1[i]
    rhs(t + h, tmp, p, dp, tables, loads, k2, mw, fw, u)
    n_f += 1
    d2 = 0.0
    for i in range(n):
        sc = atol + rtol * abs(y[i])
        d2 += ((k2[i] - k1[i]) / sc) ** 2
    d2 = math.sqrt(d2 / n) / h
    dm = max(d1, d2)
    h1 = max(1e-6, h * 1e-3) if dm <= 1e-15 else (0.01 / dm) ** 0.2
    h = min(100.0 * h, h1, t_end - t)

    fac_old = 1e-4
    safe = 0.9
    beta = 0.04
    expo = 0.2 - 0.75 * beta
    last_rejected = False
    while t < t_end:
        if n_acc + n_rej >= max_steps:
            status = STATUS_MAX_STEPS
            break
        if h < 1e-14 * max(1.0, abs(t)):
            status = STATUS_STEP_UNDERFLOW
            break
        t_next_break = breaks[ib] if ib < breaks.shape[0] else t_end
        hit_break = False
        if t + h >= t_next_break - 1e-12 * max(1.0, abs(t_next_break)):
            h = t_next_break - t
            hit_break = True
        for i in range(n):
            tmp[i] = y[i] + h * 0.2 * k1[i]
        rhs(t + 0.2 * h, tmp, p, dp, tables, loads, k2, mw, fw, u)
        for i in range(n):
            tmp[i] = y[i] + h * (3.0 / 40.0 * k1[i] + 9.0 / 40.0 * k2[i])
        rhs(t + 0.3 * h, tmp, p, dp, tables, loads, k3, mw, fw, u)
        for i in range(n):
            tmp[i] = y[i] + h * (44.0 / 45.0 * k1[i] - 56.0 / 15.0 * k2[i] + 32.0 / 9.0 * k3[i])
        rhs(t + 0.8 * h, tmp, p, dp, tables, loads, k4, mw, fw, u)
        for i in range(n):
            tmp[i] = y[i] + h * (19372.0 / 6561.0 * k1[i] - 25360.0 / 2187.0 * k2[i] + 64448.0 / 6561.0 * k3[i] - 212.0 / 729.0 * k4[i])
        rhs(t + 8.0 / 9.0 * h, tmp, p, dp, tables, loads, k5, mw, fw, u)
        for i in range(n):
            tmp[i] = y[i] + h * (
                9017.0 / 3168.0 * k1[i] - 355.0 / 33.0 * k2[i] + 46732.0 / 5247.0 * k3[i] + 49.0 / 176.0 * k4[i] - 5103.0 / 18656.0 * k5[i]
            )
        t_new = t_next_break if hit_break else t + h
        rhs(t_new, tmp, p, dp, tables, loads, k6, mw, fw, u)
        for i in range(n):
            y_new[i] = y[i] + h * (
                35.0 / 384.0 * k1[i] + 500.0 / 1113.0 * k3[i] + 125.0 / 192.0 * k4[i] - 2187.0 / 6784.0 * k5[i] + 11.0 / 84.0 * k6[i]
            )
        # k7 is evaluated at the left limit of a breakpoint (FSAL); the right limit follows.
        rhs(t_new, y_new, p, dp, tables, loads, k7, mw, fw, u)
        n_f += 6
        for i in range(n):
            err[i] = h * (
                71.0 / 57600.0 * k1[i] - 71.0 / 16695.0 * k3[i] + 71.0 / 1920.0 * k4[i] - 17253.0 / 339200.0 * k5[i] + 22.0 / 525.0 * k6[i] - 1.0 / 40.0 * k7[i]
            )
        e = _error_norm(y, y_new, err, rtol, atol)
        if not math.isfinite(e):
            e = 1e10
        fac11 = e**expo
        if e <= 1.0:
            fac = fac11 / fac_old**beta
            fac = max(0.1, min(5.0, fac / safe))
            h_new = h / fac
            fac_old = max(e, 1e-4)
            # dense output coefficients
            for i in range(n):
                r1[i] = y[i]
                dy = y_new[i] - y[i]
                r2[i] = dy
                bspl = h * k1[i] - dy
                r3[i] = bspl
                r4[i] = dy - h * k7[i] - bspl
                r5[i] = h * (
                    -12715105075.0 / 11282082432.0 * k1[i]
                    + 87487479700.0 / 32700410799.0 * k3[i]
                    - 10690763975.0 / 1880347072.0 * k4[i]
                    + 701980252875.0 / 199316789632.0 * k5[i]
                    - 1453857185.0 / 822651844.0 * k6[i]
                    + 69997945.0 / 29380423.0 * k7[i]
                )
            while j < n_out and t_out[j] <= t_new:
                th = (t_out[j] - t) / h
                th1 = 1.0 - th
                for i in range(n):
                    s_out[j, i] = r1[i] + th * (r2[i] + th1 * (r3[i] + th * (r4[i] + th1 * r5[i])))
                j += 1
            t = t_new
            for i in range(n):
                y[i] = y_new[i]
            n_acc += 1
            finite = True
            for i in range(n):
                if not math.isfinite(y[i]):
                    finite = False
            if not finite:
                status = STATUS_NONFINITE
                break
            xq = y[X_INDEX]
            yq = y[Y_INDEX]
            if xq < limits[0] or xq > limits[1] or yq < limits[2] or yq > limits[3]:
                status = STATUS_TRAVEL
                break
            if hit_break:
                ib += 1
                while ib < breaks.shape[0] and breaks[ib] <= t:
                    ib += 1
                rhs(t, y, p, dp, tables, loads, k1, mw, fw, u)
                n_f += 1
            else:
                for i in range(n):
                    k1[i] = k7[i]
            if last_rejected:
                h_new = min(h_new, h)
            last_rejected = False
            h = min(h_new, t_end - t) if t < t_end else h_new
        else:
            h = h / min(5.0, fac11 / safe)
            n_rej += 1
            last_rejected = True
    stats[0] = status
    stats[1] = t
    stats[2] = n_acc
    stats[3] = n_rej
    stats[4] = n_f
    return status


@njit(cache=True)
def input_series(t_out, s_out, dp, tables, loads):
    """Inputs ``[f_x, f_y, F_hx, F_hy, F_hz]`` at every output sample."""
    n_out = t_out.shape[0]
    inputs = np.empty((n_out, N_INPUTS))
    for j in range(n_out):
        drive_forces(t_out[j], s_out[j], dp, tables, loads, inputs[j])
    return inputs


#: columns of :func:`integrate_batch`'s metrics
BATCH_METRICS = (
    "status",
    "t_reached",
    "n_accepted",
    "peak_theta_x",
    "peak_theta_y",
    "residual_theta_x",
    "residual_theta_y",
    "peak_abs_z",
)


@njit(cache=True, parallel=True)
def integrate_batch(s0, t_out, p, dp, tables, loads, limits, breaks, move_end, rtol, atol, max_steps, final_state, metrics):
    """Integrate ``B`` variants in parallel (row b of ``s0``, ``p``, ``dp``, ``move_end``).

    Writes each variant's final state and the :data:`BATCH_METRICS` into ``metrics[b]``;
    the time series are not kept. ``Z_INDEX`` < 0 means the model has no z.
    """
    n_var = s0.shape[0]
    n = s0.shape[1]
    n_out = t_out.shape[0]
    for b in prange(n_var):
        s_out = np.empty((n_out, n))
        stats = np.zeros(5)
        integrate(s0[b], t_out[0], t_out, p[b], dp[b], tables, loads, limits[b], breaks[b], rtol, atol, max_steps, s_out, stats)
        last = n_out
        if stats[0] != STATUS_OK:
            last = 0
            while last < n_out and t_out[last] <= stats[1]:
                last += 1
        pk_x = 0.0
        pk_y = 0.0
        res_x = 0.0
        res_y = 0.0
        pk_z = 0.0
        for jj in range(last):
            ax = abs(s_out[jj, THETA_X_INDEX])
            ay = abs(s_out[jj, THETA_Y_INDEX])
            pk_x = max(pk_x, ax)
            pk_y = max(pk_y, ay)
            if t_out[jj] >= move_end[b]:
                res_x = max(res_x, ax)
                res_y = max(res_y, ay)
            if Z_INDEX >= 0:
                pk_z = max(pk_z, abs(s_out[jj, Z_INDEX]))
        for i in range(n):
            final_state[b, i] = s_out[last - 1, i] if last > 0 else s0[b, i]
        metrics[b, 0] = stats[0]
        metrics[b, 1] = stats[1]
        metrics[b, 2] = stats[2]
        metrics[b, 3] = pk_x
        metrics[b, 4] = pk_y
        metrics[b, 5] = res_x
        metrics[b, 6] = res_y
        metrics[b, 7] = pk_z
