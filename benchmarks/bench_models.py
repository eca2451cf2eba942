"""Benchmark: compiled rigid5/flex7 vs sympy.lambdify + scipy solve_ivp (RK45), same run.

    python benchmarks/bench_models.py [--variants 10000]

Prints, per model, the speed ratio ``rigid5: N.Nx`` / ``flex7: N.Nx`` for 20 s of the
paper scenario's drive move at rtol 1e-8 / atol 1e-10, the real-time factor, and the
largest final-state difference between the two solutions; then the wall time of a
batch of flex7 parameter variants on all cores (``simulate_batch``).
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp

from spreadsim.codegen.numba_backend import compiled_model
from spreadsim.lagrange.simulation import numeric_inputs, simulate_batch
from spreadsim.scenario import load_scenario
from spreadsim.symbolic.models import equations


def _python_trapezoid(tau, distance, v_max, a_max):
    d = abs(distance)
    if d == 0.0 or tau <= 0.0:
        return 0.0, 0.0, 0.0
    sgn = math.copysign(1.0, distance)
    if v_max * v_max / a_max > d:
        t_a, v_pk, t_c = math.sqrt(d / a_max), math.sqrt(d * a_max), 0.0
    else:
        t_a, v_pk, t_c = v_max / a_max, v_max, (d - v_max * v_max / a_max) / v_max
    if tau < t_a:
        return sgn * 0.5 * a_max * tau**2, sgn * a_max * tau, sgn * a_max
    s_a = 0.5 * a_max * t_a**2
    if tau < t_a + t_c:
        return sgn * (s_a + v_pk * (tau - t_a)), sgn * v_pk, 0.0
    t3 = tau - t_a - t_c
    if t3 < t_a:
        return sgn * (s_a + v_pk * t_c + v_pk * t3 - 0.5 * a_max * t3**2), sgn * (v_pk - a_max * t3), -sgn * a_max
    return distance, 0.0, 0.0


def lambdify_baseline(model: str, inputs) -> tuple[float, np.ndarray, int]:
    """What a Python user would write: lambdified M and f, numpy solve, solve_ivp RK45."""
    eom = equations(model)
    mdl = eom.model
    args = list(mdl.coordinates) + list(mdl.speeds) + list(mdl.parameters) + list(mdl.inputs)
    mass_fn = sp.lambdify(args, eom.mass_matrix, "numpy", cse=True)
    forcing_fn = sp.lambdify(args, eom.forcing, "numpy", cse=True)
    n = len(mdl.coordinates)
    p = list(inputs.params)
    dp = inputs.drive

    def drive(t, pos, vel, row):
        if row[0] == 0.0:
            return 0.0
        s, v, a = _python_trapezoid(t - row[9], row[6], row[7], row[8])
        f = row[12] * a + row[14] * v + row[10] * (row[5] + s - pos) + row[11] * (v - vel)
        return max(-row[13], min(row[13], f))

    def rhs(t, y):
        u = [drive(t, y[0], y[n], dp[0]), drive(t, y[1], y[n + 1], dp[1]), 0.0, 0.0, 0.0]
        vals = list(y) + p + u
        qdd = np.linalg.solve(
            np.asarray(mass_fn(*vals), dtype=float), np.asarray(forcing_fn(*vals), dtype=float).ravel()
        )
        return np.concatenate([y[n:], qdd])

    start = time.perf_counter()
    sol = solve_ivp(
        rhs,
        (0.0, inputs.t_out[-1]),
        inputs.state0,
        method="RK45",
        rtol=inputs.rtol,
        atol=inputs.atol,
        t_eval=inputs.t_out,
    )
    wall = time.perf_counter() - start
    if not sol.success:
        raise RuntimeError(sol.message)
    return wall, sol.y[:, -1], sol.nfev


def compiled_run(model: str, inputs, repeats: int = 20) -> tuple[float, np.ndarray, int]:
    kernel = compiled_model(model)
    s_out = np.zeros((inputs.t_out.shape[0], inputs.state0.shape[0]))
    stats = np.zeros(5)

    def once():
        kernel.integrate(
            inputs.state0,
            0.0,
            inputs.t_out,
            inputs.params,
            inputs.drive,
            inputs.tables,
            inputs.loads,
            inputs.limits,
            inputs.breaks,
            inputs.rtol,
            inputs.atol,
            inputs.max_steps,
            s_out,
            stats,
        )

    once()  # JIT / cache load
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        once()
        best = min(best, time.perf_counter() - start)
    if stats[0] != 0:
        raise RuntimeError(f"status {stats[0]}")
    return best, s_out[-1].copy(), int(stats[4])


def batch_variants(n_variants: int, rtol: float) -> None:
    rng = np.random.default_rng(7)
    base = load_scenario(
        None, ["simulation.t_end=20.0", f"simulation.rtol={rtol}", "simulation.atol=1e-9", "simulation.output_dt=0.01"]
    )
    t0 = time.perf_counter()
    variants = []
    for _ in range(n_variants):
        mach = base.machine
        hopper = mach.hopper.model_copy(update={"mass": float(rng.uniform(5000, 8000))})
        beams = mach.beams.model_copy(
            update={"material": mach.beams.material.model_copy(update={"E": float(rng.uniform(150e9, 250e9))})}
        )
        machine = mach.model_copy(update={"hopper": hopper, "beams": beams})
        drive = base.drive.model_copy(
            update={
                "x": base.drive.x.model_copy(
                    update={"a_max": float(rng.uniform(0.2, 0.8)), "v_max": float(rng.uniform(0.3, 0.6))}
                )
            }
        )
        variants.append(base.model_copy(update={"machine": machine, "drive": drive}))
    build = time.perf_counter() - t0
    simulate_batch("flex7", variants[:4])  # JIT / cache load of the parallel kernel
    t0 = time.perf_counter()
    ds = simulate_batch("flex7", variants)
    wall = time.perf_counter() - t0
    ok = int((ds["status"].values == 0).sum())
    print(
        f"flex7 batch: {n_variants} variants x 20 s at rtol {rtol:g}: {wall:.1f} s on {os.cpu_count()} cores "
        f"({n_variants / wall:.0f} variants/s, {ok} succeeded; building the variants took {build:.1f} s)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variants", type=int, default=10_000)
    parser.add_argument("--batch-rtol", type=float, default=1e-6)
    args = parser.parse_args()
    scenario = load_scenario(None, ["simulation.t_end=20.0", "simulation.rtol=1e-8", "simulation.atol=1e-10"])
    for model in ("rigid5", "flex7"):
        inputs = numeric_inputs(model, scenario)
        ours, final_ours, nfev_ours = compiled_run(model, inputs)
        base, final_base, nfev_base = lambdify_baseline(model, inputs)
        scale = np.maximum(np.abs(final_base), 1e-3)
        diff = float(np.max(np.abs(final_ours - final_base) / scale))
        print(
            f"{model}: {base / ours:.1f}x  (compiled {ours * 1e3:.2f} ms, {nfev_ours} rhs; "
            f"lambdify+solve_ivp {base:.2f} s, {nfev_base} rhs; "
            f"real-time factor {20.0 / ours:.0f}x; max relative final-state difference {diff:.1e})"
        )
    if args.variants:
        batch_variants(args.variants, args.batch_rtol)


if __name__ == "__main__":
    main()
