"""``spreadsim study STUDY.toml -o OUT [--scheduler ADDR] [--workers N] [--resume] [--set KEY=VALUE]``."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("study", help="design study: DOE, sensitivity and optimization over design variables (dask)")
    p.add_argument("study", metavar="STUDY", help="study TOML file (see docs/study.md)")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="output folder (holds the resumable point store)")
    p.add_argument("--scheduler", metavar="ADDR", default=None, help="address of an existing dask scheduler (default: a LocalCluster, one worker per core)")
    p.add_argument("--workers", type=int, default=None, metavar="N", help="workers of the LocalCluster (default: one per core)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="override a study-file value (dotted key, TOML value), repeatable; e.g. design.samples=8")
    p.add_argument("--resume", action="store_true", help="continue the study in OUT, computing only the points not stored yet")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from ..errors import SpreadsimError
    from ..scenario import ScenarioError
    from ..study import load_study, open_client, run_study, write_outputs

    spec = load_study(args.study, args.overrides)
    if args.workers is not None and args.workers < 1:
        raise ScenarioError("--workers", "must be >= 1")
    try:
        with open_client(args.scheduler, args.workers) as client:
            result = run_study(spec, args.output, client, resume=args.resume, progress=not args.no_progress)
    except OSError as exc:  # cannot reach the scheduler, cannot start workers
        raise SpreadsimError(f"dask cluster: {exc}") from exc
    except KeyboardInterrupt:
        import sys
        from pathlib import Path

        n = sum(1 for _ in (Path(args.output) / "points").glob("*.parquet"))
        print(f"spreadsim: interrupted; {n} finished batches are stored in {args.output}, continue with --resume", file=sys.stderr)
        return 130
    write_outputs(result, args.output)
    if not args.no_plots:
        from ..plot.study import plot_study

        plot_study(result, args.output)
    s = result.summary
    print(
        f"study {spec.name}: {s['n_points']} points ({s['n_ok']} ok, {s['n_invalid']} invalid, {s['n_failed']} failed, "
        f"{s['n_feasible']} feasible); computed {s['n_computed_this_run']}, reused {s['n_reused_from_store']} -> {args.output}"
    )
    if result.optimization.get("best"):
        print(f"optimum: {result.optimization['best']} -> {result.optimization['objective']}")
    if result.lost:
        print(f"{len(result.lost)} points were lost to worker failures; run again with --resume to compute them")
        return 1
    return 0
