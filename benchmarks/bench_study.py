"""Benchmark: a design study of flex7 variants on dask.distributed vs a single-process loop.

    python benchmarks/bench_study.py [--variants 10000] [--loop-variants N] [--workers 1,2]
                                     [--rtol 1e-8] [--scheduler ADDR]

The study: ``stage = "simulate_flex7"`` on the paper scenario (20 s, the paper's move,
rtol 1e-8), a Latin hypercube over beam height, flange thickness, trolley acceleration
and hopper mass, responses peak beam deflection, residual sway and steel mass. It is
run

1. as the plain single-process loop a user would write (validate each variant's
   scenario, ``simulate("flex7", scenario)``, keep the summary values), on the first
   ``--loop-variants`` points (default: all);
2. with :func:`spreadsim.study.run_study` on a fresh ``LocalCluster`` of 1 and of 2
   single-threaded workers (vectorized ``simulate_batch`` batches, one task each, the
   Parquet point store written as batches finish), timed from cluster start to the last
   point stored, and without the cluster start-up.

Prints variants/s of each, the speed-up over the loop, the 1 -> 2 worker scaling, the
largest relative difference between the loop's and the study's responses, and the
10,000-variant time against the 60 s goal. The machine's load average and the CPU time
per variant are printed too: on a machine whose cores other processes use, wall times
and scaling measure the share of the cores obtained, the CPU time per variant does not;
"on N idle cores" is worker CPU time / N + cluster start-up.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import psutil

from spreadsim.lagrange.simulation import simulate
from spreadsim.study import StudySpec, open_client, parse_study, run_study
from spreadsim.study.designs import build_design, point_key
from spreadsim.study.evaluate import point_scenario, scenario_responses

RESPONSES = ["peak_z_m", "residual_sway_amplitude_rad", "peak_theta_x_rad", "beam_steel_mass_kg"]


def study_table(n: int, batch_size: int, rtol: float | None = None) -> dict[str, Any]:
    return {
        "name": "bench_flex7",
        "stage": "simulate_flex7",
        "seed": 1,
        "base": {"set": [f"simulation.rtol={rtol!r}"] if rtol else []},
        "variables": {
            "machine.beams.section.height": {"range": [0.40, 0.60]},
            "machine.beams.section.flange_thickness": {"range": [0.015, 0.025]},
            "drive.x.a_max": {"range": [0.3, 0.5]},
            "machine.hopper.mass": {"range": [700.0, 1100.0]},
        },
        "responses": RESPONSES,
        "design": {"method": "lhs", "samples": n},
        "execution": {"batch_size": batch_size},
    }


def loop(spec: StudySpec, points: list[tuple[Any, ...]]) -> tuple[float, np.ndarray]:
    """The single-process loop: one validated scenario and one simulate() per variant."""
    import numba

    numba.set_num_threads(1)
    base = spec.base_scenario_dict()
    simulate("flex7", point_scenario(base, spec.names, points[0]))  # load the compiled kernel
    values = np.empty((len(points), len(RESPONSES)))
    start, cpu = time.perf_counter(), time.process_time()
    for i, p in enumerate(points):
        scenario = point_scenario(base, spec.names, p)
        summary = {**scenario_responses(scenario), **simulate("flex7", scenario).summary}
        values[i] = [summary[r] for r in RESPONSES]
    return time.perf_counter() - start, time.process_time() - cpu, values


def _cpu_seconds() -> float:
    times = psutil.Process().cpu_times()
    return times.user + times.system


def study(
    spec: StudySpec, workers: int | None, scheduler: str | None
) -> tuple[float, float, float, dict[str, Any], pd.DataFrame]:
    """(wall from cluster start, wall of run_study, CPU seconds of the workers during
    run_study, summary, frame)."""
    start = time.perf_counter()
    with open_client(scheduler, workers) as client:
        client.wait_for_workers(workers or 1)
        cpu0 = sum(client.run(_cpu_seconds).values())
        ready = time.perf_counter()
        with tempfile.TemporaryDirectory(prefix="bench-study-") as out:
            result = run_study(spec, Path(out), client, progress=False)
        done = time.perf_counter()
        cpu = sum(client.run(_cpu_seconds).values()) - cpu0
    return done - start, done - ready, cpu, result.summary, result.frame


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variants", type=int, default=10_000)
    parser.add_argument(
        "--loop-variants", type=int, default=None, help="points of the single-process loop (default: all)"
    )
    parser.add_argument("--workers", default="1,2", help="LocalCluster sizes to run, comma separated")
    parser.add_argument("--batch-size", type=int, default=0, help="variants per task (0: the study's choice)")
    parser.add_argument("--scheduler", default=None, help="run once on an existing dask scheduler instead")
    parser.add_argument(
        "--rtol", type=float, default=None, help="simulation.rtol of every variant (default: the paper scenario's 1e-8)"
    )
    args = parser.parse_args()

    spec = parse_study(study_table(args.variants, args.batch_size, args.rtol))
    points = build_design(spec.variables, spec.design, spec.seed).points
    rtol = args.rtol or 1e-8
    print(
        f"{args.variants} flex7 variants, 20 s each (paper move, rtol {rtol:g}); "
        f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores"
    )

    n_loop = min(args.loop_variants or len(points), len(points))
    t_loop, cpu_loop, loop_values = loop(spec, points[:n_loop])
    rate_loop = n_loop / t_loop
    print(
        f"single-process loop (simulate per variant): {n_loop} variants in {t_loop:.1f} s = "
        f"{rate_loop:.1f} variants/s; {1e3 * cpu_loop / n_loop:.2f} ms CPU per variant"
    )

    runs = [(None, args.scheduler)] if args.scheduler else [(int(w), None) for w in args.workers.split(",")]
    rates: dict[int | None, float] = {}
    for workers, scheduler in runs:
        total, compute, cpu, summary, frame = study(spec, workers, scheduler)
        assert summary["n_ok"] == args.variants, summary["failures"][:3]
        rates[workers] = args.variants / compute
        study_values = (
            frame.set_index("key").loc[[point_key(p) for p in points[:n_loop]], RESPONSES].to_numpy(dtype=float)
        )
        diff = np.nanmax(np.abs(study_values - loop_values) / np.maximum(np.abs(loop_values), 1e-300))
        label = f"{workers} worker{'s' if workers != 1 else ''}" if workers else f"scheduler {scheduler}"
        print(
            f"study, {label}: {args.variants} variants in {compute:.1f} s = {rates[workers]:.1f} variants/s "
            f"({rates[workers] / rate_loop:.2f}x the loop); {total:.1f} s with cluster start-up; "
            f"10,000 variants: {total - compute + 10_000 / args.variants * compute:.0f} s (goal 60 s); "
            f"largest rel. difference to the loop {diff:.1e}"
        )
        if workers:
            idle = cpu / workers + (total - compute)
            print(
                f"    worker CPU {1e3 * cpu / args.variants:.2f} ms per variant ({cpu / compute:.2f} of {workers} cores busy on average); "
                f"on {workers} otherwise idle core(s) these {args.variants} variants would take ~{idle:.0f} s with start-up"
            )
    if 1 in rates and 2 in rates:
        print(f"scaling 1 -> 2 workers: {rates[2] / rates[1]:.2f}x")
    print(f"load average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
