"""Benchmark: HexS2 assembly and shift-invert modes of the cart beam vs DOF count.

    python benchmarks/bench_beam.py [--sizes 15 72 160] [--stock-max-dofs 60000] [--modes 20]

Each size is the paper beam (section mesh 6/8/1, 8 m span) with ``elements_along`` layers,
run in a fresh subprocess so that its peak resident memory is its own. Per size it prints
the DOF count, the wall time of the mesh, the batched assembly (``spreadsim.fem.assembly``),
scikit-fem's stock vector-form assembly of the same matrices (the baseline, up to
``--stock-max-dofs``), the RBE3 supports, the SuperLU factorization of ``K`` and ARPACK's
shift-invert Lanczos for the first ``--modes`` modes (one factorization), and the peak RSS.
The issue's goal is 20 modes of a 100k-DOF model in <= 30 s (assembly + supports +
factorization + eigensolution) on the 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time


def run_case(elements_along: int, stock_max_dofs: int, n_modes: int) -> dict:
    from spreadsim.fem import assembly, bc, modal
    from spreadsim.fem.mesh import mesh_beam
    from spreadsim.scenario import BeamMesh, load_scenario
    from spreadsim.section import section_properties

    b = load_scenario(None).machine.beams
    out: dict = {"elements_along": elements_along}
    t = time.perf_counter()
    mesh = mesh_beam(b.section, b.span, BeamMesh(elements_along=elements_along))
    out["mesh_s"] = time.perf_counter() - t
    t = time.perf_counter()
    fe = assembly.build_fe_model(mesh, b.material)
    out["assembly_s"] = time.perf_counter() - t
    out["n_dofs"] = fe.n_dofs
    out["rss_after_assembly_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    if fe.n_dofs <= stock_max_dofs:
        lam, mu = assembly.lame(b.material)
        t = time.perf_counter()
        K0, M0 = assembly.assemble_stock(fe.basis, lam, mu, b.material.rho)
        out["stock_assembly_s"] = time.perf_counter() - t
        out["stock_max_rel_diff"] = float(
            max(abs(fe.K - K0).max() / abs(K0).max(), abs(fe.M - M0).max() / abs(M0).max())
        )
        del K0, M0
    p = section_properties(b.section)
    t = time.perf_counter()
    cm = bc.constrain(fe, bc.end_ties(fe, "rbe3", (p.centroid_y, p.centroid_z)), bc.SUPPORT_FIXED["simply_supported"])
    out["supports_s"] = time.perf_counter() - t
    t = time.perf_counter()
    factor = modal.ShiftInvert(cm.K, cm.M, 0.0)
    out["factorization_s"] = time.perf_counter() - t
    t = time.perf_counter()
    r = modal.solve_modes(cm.K, cm.M, n_modes, factor=factor)
    out["eigsh_s"] = time.perf_counter() - t
    out["modes_total_s"] = out["assembly_s"] + out["supports_s"] + out["factorization_s"] + out["eigsh_s"]
    out["first_hz"] = [round(float(f), 4) for f in r.frequencies_hz[:4]]
    out["peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--sizes", type=int, nargs="+", default=[15, 72, 160], help="elements along the span (about 690 DOFs each)"
    )
    ap.add_argument(
        "--stock-max-dofs", type=int, default=60000, help="run the stock scikit-fem assembly up to this size"
    )
    ap.add_argument("--modes", type=int, default=20)
    ap.add_argument("--case", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.case is not None:
        print(json.dumps(run_case(args.case, args.stock_max_dofs, args.modes)))
        return
    print(
        f"{'DOFs':>8} {'mesh':>6} {'asm':>7} {'stock':>7} {'x':>5} {'supp':>6} {'factor':>7} {'eigsh':>7} "
        f"{'total':>7} {'RSS MiB':>8}  first modes [Hz]"
    )
    for n in args.sizes:
        proc = subprocess.run(
            [
                sys.executable,
                __file__,
                "--case",
                str(n),
                "--stock-max-dofs",
                str(args.stock_max_dofs),
                "--modes",
                str(args.modes),
            ],
            capture_output=True,
            text=True,
            check=False,
        )
        if proc.returncode != 0:
            print(f"elements_along={n}: failed\n{proc.stderr}", file=sys.stderr)
            continue
        r = json.loads(proc.stdout.strip().splitlines()[-1])
        stock = r.get("stock_assembly_s")
        ratio = f"{stock / r['assembly_s']:5.1f}" if stock else "    -"
        stock_s = f"{stock:7.2f}" if stock else "      -"
        print(
            f"{r['n_dofs']:8d} {r['mesh_s']:6.2f} {r['assembly_s']:7.2f} {stock_s} {ratio} {r['supports_s']:6.2f} "
            f"{r['factorization_s']:7.2f} {r['eigsh_s']:7.2f} {r['modes_total_s']:7.2f} {r['peak_rss_mib']:8.0f}  {r['first_hz']}"
        )
        if stock:
            print(f"{'':8} stock vs batched: max relative difference {r['stock_max_rel_diff']:.1e}")


if __name__ == "__main__":
    main()
