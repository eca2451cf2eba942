"""Benchmark of the slosh CFD stage: the paper case on 1 and 2 cores.

Reports the wall time of each part: case writing (Python), meshing and setFields
(OpenFOAM utilities), the interFoam run, reading/parsing the results (Python) and the
output files; the Python share of the total; and whether the paper case runs in
<= 60 s. Usage::

    python benchmarks/bench_slosh.py [--cells 120x80] [--procs 1,2] [--t-end 4]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import tempfile
import time
from pathlib import Path

from spreadsim.machine.slosh_case import slosh_case
from spreadsim.plot.slosh import result_figures
from spreadsim.scenario import load_scenario
from spreadsim.slosh.foam import write_case
from spreadsim.slosh.outputs import write_outputs
from spreadsim.slosh.result import read_result
from spreadsim.slosh.run import run_solver, run_utility


def bench(n_procs: int, cells: tuple[int, int], t_end: float, workdir: Path) -> dict[str, float]:
    s = load_scenario(
        None,
        [f"slosh.cells_x={cells[0]}", f"slosh.cells_z={cells[1]}", f"slosh.n_procs={n_procs}", f"slosh.t_end={t_end}"],
    )
    case = slosh_case(s)
    root = workdir / f"case_{n_procs}"
    t = {}
    t0 = time.perf_counter()
    write_case(case, root)
    t["write_case_py"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    run_utility(root, "blockMesh")
    run_utility(root, "setFields")
    t["mesh_setfields_of"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    info = run_solver(root, "interFoam", n_procs=n_procs, t_end=case.t_end)
    t["interfoam_of"] = time.perf_counter() - t0  # includes decomposePar/reconstructPar when parallel
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    # CPU seconds of the solver processes (all ranks): independent of other load on the machine
    t["interfoam_cpu_s"] = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
    t0 = time.perf_counter()
    result = read_result(root, case, info, depth=s.machine.hopper.geometry.depth)
    summary = result.summary.to_json()
    t["read_parse_py"] = time.perf_counter() - t0
    out = workdir / f"out_{n_procs}"
    out.mkdir()
    t0 = time.perf_counter()
    write_outputs(result, out, case_dir=None, figures=None, vtk=False)
    t["write_tables_py"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    write_outputs(result, out, case_dir=root, figures=result_figures, vtk=True)
    t["figures_gif_vtk"] = time.perf_counter() - t0 - 0.0
    py = t["write_case_py"] + t["read_parse_py"] + t["write_tables_py"]
    of = t["mesh_setfields_of"] + t["interfoam_of"]
    t["python_share_of_run"] = py / (py + of)
    t["run_wall_s"] = py + of
    t["time_steps"] = info.n_steps
    t["peak_height_m"] = summary["peak_height_m"]
    t["peak_time_s"] = summary["peak_time_s"]
    t["first_mode_hz"] = summary["first_mode_hz"]
    t["first_mode_damping_ratio"] = summary["first_mode_damping_ratio"]
    t["load_average_1min"] = os.getloadavg()[0]
    return t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", default="120x80")
    ap.add_argument("--procs", default="1,2")
    ap.add_argument("--t-end", type=float, default=4.0)
    args = ap.parse_args()
    cells = tuple(int(v) for v in args.cells.split("x"))
    print(f"paper case, {cells[0]}x{cells[1]} cells, {args.t_end:g} s simulated, load average {os.getloadavg()[0]:.2f}")
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for n in (int(v) for v in args.procs.split(",")):
            r = bench(n, cells, args.t_end, Path(tmp))
            results[n] = r
            print(f"\n{n} core(s):")
            for k, v in r.items():
                print(f"  {k:22s} {v:10.4g}")
            print(
                f"  paper case <= 60 s wall: {'yes' if r['run_wall_s'] <= 60 else 'NO'}"
                f"; Python overhead <= 5 %: {'yes' if r['python_share_of_run'] <= 0.05 else 'NO'}"
            )
    print("\n" + json.dumps({str(k): v for k, v in results.items()}, indent=1))


if __name__ == "__main__":
    main()
