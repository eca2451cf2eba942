"""``spreadsim study STUDY.toml -o OUT [--scheduler ADDR] [--workers N] [--resume] [--set KEY=VALUE]``."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from spreadsim.errors import UsageError
from spreadsim.results import folder_lock, marker_command, name_list

#: The files a study writes in its folder (the point store, the tables, the summary and
#: the figures of :func:`spreadsim.plot.study.plot_study`, each as PNG and SVG): a folder
#: of other files holding one of them is refused, --force or not.
STUDY_FILES = (
    "meta.json",
    "points",
    "results.parquet",
    "results.csv",
    "study.nc",
    "summary.json",
    "scatter_matrix.*",
    "response_surface_*",
    "pareto.*",
    "sensitivity.*",
)


def run(args: argparse.Namespace) -> int:
    from spreadsim.scenario import ScenarioError
    from spreadsim.study import load_study
    from spreadsim.study.estimate import check_responses, check_stage, study_work

    from .options import check_work

    if args.scheduler is not None:
        from spreadsim.study.execute import check_scheduler_address

        try:
            check_scheduler_address(args.scheduler)
        except UsageError as exc:
            raise UsageError(f"--scheduler {exc}") from None
    spec = load_study(args.study, args.overrides)
    if args.workers is not None and args.workers < 1:
        raise ScenarioError("--workers", "must be >= 1")
    check_stage(spec)  # before any work: a stage that cannot run, a response it does not give
    check_responses(spec)
    check_work(study_work(spec), args)
    with folder_lock(args.output):  # one study at a time writes a point store
        return _run_locked(args, spec)


def _run_locked(args: argparse.Namespace, spec: Any) -> int:
    from spreadsim.errors import SpreadsimError
    from spreadsim.study import open_client, run_study, write_outputs

    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise UsageError(f"-o {out}: {out.resolve()} is a file, not a folder")
    _check_study_folder(out, args.force)
    try:
        with open_client(args.scheduler, args.workers) as client:
            result = run_study(
                spec, args.output, client, resume=args.resume, progress=not args.quiet, keep_failed=args.keep_failed
            )
    except OSError as exc:  # cannot reach the scheduler, cannot start workers
        raise SpreadsimError(f"dask cluster: {exc}") from exc
    except KeyboardInterrupt:
        import sys

        n = sum(1 for _ in (Path(args.output) / "points").glob("*.parquet"))
        print(
            f"spreadsim: interrupted; {n} finished batches are stored in {args.output}, continue with --resume",
            file=sys.stderr,
        )
        return 130
    write_outputs(result, args.output)
    if not args.no_plots:
        from spreadsim.plot.study import plot_study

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


def _check_study_folder(out: Path, force: bool) -> None:
    """Refuse a folder that holds another command's result, or files of no study unless
    ``force``; even then a folder whose files have the names of the study's files.

    Raises
    ------
    UsageError
        One line: what is in the folder and what to do.
    """
    if not out.is_dir() or not any(out.iterdir()) or (out / "meta.json").is_file():
        return
    made_by = marker_command(out)
    if made_by is not None:
        what = f"a spreadsim {made_by} result" if made_by else "a spreadsim result"
        raise UsageError(
            f"-o {out}: {out.resolve()} holds {what}, which the study would "
            "overwrite (refused also with --force); choose a new or empty folder, or delete that result first"
        )
    if not force:
        raise UsageError(
            f"-o {out}: {out.resolve()} holds files and is no spreadsim study folder; choose a new or empty folder, "
            "or add --force to write the study into it (other files are kept)"
        )
    theirs = sorted({p.name for pattern in STUDY_FILES for p in out.glob(pattern)})
    if theirs:
        raise UsageError(
            f"-o {out}: {out.resolve()} holds {name_list(theirs)}, which no spreadsim study wrote and the study would "
            f"overwrite, --force or not; move {'it' if len(theirs) == 1 else 'them'} away "
            "or choose a new or empty folder"
        )
