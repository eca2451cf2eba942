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


def register(sub: argparse._SubParsersAction) -> None:
    from spreadsim.cli import (
        add_allow_large,
        add_command,
        add_deprecated_flag,
        add_keep_failed,
        add_plots_argument,
        add_verbosity_arguments,
    )

    p = add_command(
        sub,
        "study",
        help="design study: DOE, sensitivity and optimization over design variables (dask)",
        description="Evaluate a stage (simulate, beam, multibody, vibration, ...) at many points of a design space "
        "described by a study file: a design of experiments, a Sobol or Morris sensitivity analysis, or an "
        "optimization (pymoo), in parallel on a dask cluster. Every finished point is stored in OUT, so an "
        "interrupted study continues with --resume. Writes OUT/results.parquet, results.csv, study.nc, "
        "OUT/summary.json and figures (docs/study.md).",
        examples=[
            ("spreadsim study examples/study_beam_section.toml -o study", "the example study on one worker per core"),
            ("spreadsim study examples/study_beam_section.toml -o study --resume", "continue an interrupted study"),
            (
                "spreadsim study my_study.toml -o study --scheduler tcp://10.0.0.5:8786 --set design.samples=64",
                "on an existing dask cluster, more samples",
            ),
        ],
    )
    p.add_argument("study", metavar="STUDY", help="study TOML file (see docs/study.md)")
    p.add_argument(
        "-o", "--output", required=True, metavar="OUT", help="output folder (holds the resumable point store)"
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDR",
        default=None,
        help="address of an existing dask scheduler (default: a LocalCluster, one worker per core)",
    )
    p.add_argument(
        "--workers", type=int, default=None, metavar="N", help="workers of the LocalCluster (default: one per core)"
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a study-file value (dotted key, TOML value), repeatable; e.g. design.samples=8",
    )
    p.add_argument(
        "--resume", action="store_true", help="continue the study in OUT, computing only the points not stored yet"
    )
    add_plots_argument(p, "figures")
    add_verbosity_arguments(p)
    add_deprecated_flag(p, "--no-progress", "--quiet", dest="quiet")
    p.add_argument(
        "--force", action="store_true", help="write into OUT even if it holds files of no study (they are kept)"
    )
    add_allow_large(p)
    add_keep_failed(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spreadsim.cli import check_work
    from spreadsim.scenario import ScenarioError
    from spreadsim.study import load_study
    from spreadsim.study.estimate import check_responses, check_stage, study_work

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
