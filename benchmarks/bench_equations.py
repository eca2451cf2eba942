"""Benchmark: deriving rigid5/flex7 from scratch, the trigsimp path of old vs today's.

    python benchmarks/bench_equations.py [--no-old] [--repeats 3]

Prints, per model, the wall and CPU time (``time.process_time``: other jobs on the
cores do not count) of building the model and :func:`spreadsim.symbolic.lagrange.derive`,
each run in a fresh interpreter (sympy's global cache would otherwise serve repeats),
best of ``--repeats``. The old path is reproduced here, not kept in the library:
the same unsimplified derivation followed by ``factor_terms(expand(trigsimp(expand(e))))``
per entry, which was ``derive``'s tidy step before the sin²+cos² reduction replaced
``trigsimp``. Its result is checked to equal today's exactly (the exact-rational
comparison of ``tests/test_equations.py``), and the old/new ratio is printed.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import sympy as sp

from spreadsim.symbolic.lagrange import EquationsOfMotion, derive
from spreadsim.symbolic.models import MODELS, build_model


def _old_tidy(expr: sp.Expr) -> sp.Expr:
    return sp.factor_terms(sp.expand(sp.trigsimp(sp.expand(expr))))


def derive_old(name: str) -> EquationsOfMotion:
    """``derive`` as it was: unsimplified M and f, then ``trigsimp`` per entry."""
    raw = derive(build_model.__wrapped__(name), simplify=False)
    return EquationsOfMotion(
        model=raw.model, mass_matrix=raw.mass_matrix.applyfunc(_old_tidy), forcing=raw.forcing.applyfunc(_old_tidy)
    )


def derive_new(name: str) -> EquationsOfMotion:
    """Today's ``derive`` on a freshly built model (no ``lru_cache``)."""
    return derive(build_model.__wrapped__(name))


def run_once(name: str, path: str) -> dict[str, float | bool]:
    """Time one derivation in this (fresh) process; the old path also checks its result."""
    w0, c0 = time.perf_counter(), time.process_time()
    eom = (derive_old if path == "old" else derive_new)(name)
    out: dict[str, float | bool] = {"wall": time.perf_counter() - w0, "cpu": time.process_time() - c0}
    if path == "old":
        sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
        from tests.test_equations import _exactly_equal, _rational_points

        new = derive_new(name)
        a, b = list(new.mass_matrix) + list(new.forcing), list(eom.mass_matrix) + list(eom.forcing)
        points = _rational_points(a + b)
        out["equal"] = all(_exactly_equal(x, y, points) for x, y in zip(a, b))
    return out


def fresh(name: str, path: str, repeats: int) -> dict[str, float | bool]:
    """Best of ``repeats`` runs of :func:`run_once`, each in a new interpreter."""
    runs = []
    for _ in range(repeats):
        done = subprocess.run(
            [sys.executable, __file__, "--single", name, path], capture_output=True, text=True, check=True
        )
        runs.append(json.loads(done.stdout.splitlines()[-1]))
    best = min(runs, key=lambda r: r["cpu"])
    return {**best, "wall": min(r["wall"] for r in runs)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--no-old", action="store_true", help="time only today's path (the old one takes ~15 s CPU for flex7)"
    )
    parser.add_argument(
        "--repeats", type=int, default=3, help="fresh-interpreter runs of today's path (the old path runs once)"
    )
    parser.add_argument("--single", nargs=2, metavar=("MODEL", "PATH"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.single:
        print(json.dumps(run_once(*args.single)))
        return
    for name in MODELS:
        new = fresh(name, "new", args.repeats)
        line = f"{name}: new {new['wall']:.2f} s wall, {new['cpu']:.2f} s CPU"
        if not args.no_old:
            old = fresh(name, "old", 1)
            line += (
                f"; old {old['wall']:.2f} s wall, {old['cpu']:.2f} s CPU; ratio {old['cpu'] / new['cpu']:.0f}x (CPU); "
                f"results {'exactly equal' if old['equal'] else 'DIFFER'}"
            )
        print(line, flush=True)


if __name__ == "__main__":
    main()
