"""``spreadsim run SCENARIO -o OUT``: every stage of the chain in dependency order."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ..cli import add_scenario_arguments, scenario_from_args
from ..errors import SpreadsimError, StageError
from ..results import atomic_output_dir, provenance, write_summary
from ..scenario import ScenarioError
from ..stages import STAGES, StageOptions


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run the whole chain (all stages) on a scenario")
    add_scenario_arguments(p)
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="output folder; each stage writes OUT/<stage>/")
    names = [s.name for s in STAGES]
    p.add_argument("--only", action="append", choices=names, default=[], metavar="STAGE", help=f"run only these stages ({', '.join(names)})")
    p.add_argument("--skip", action="append", choices=names, default=[], metavar="STAGE", help="skip these stages")
    p.add_argument("--fast", action="store_true", help="coarse meshes and loose tolerances for a first look")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    out = Path(args.output)
    selected = [s for s in STAGES if (not args.only or s.name in args.only) and s.name not in args.skip]
    options = StageOptions(fast=args.fast)
    merged: dict = {"stages": {}, "provenance": provenance(scenario)}
    t_all = time.perf_counter()
    for k, stage in enumerate(selected, 1):
        print(f"[{k}/{len(selected)}] {stage.name}: {stage.description} ...", flush=True)
        t0 = time.perf_counter()
        try:
            function = stage.load()
            with atomic_output_dir(out / stage.name) as folder:
                summary = function(scenario, folder, options)
                summary.setdefault("provenance", provenance(scenario, stage=stage.name))
                summary["stage_wall_time_s"] = time.perf_counter() - t0
                write_summary(folder, summary)
        except (ScenarioError, StageError):
            raise
        except SpreadsimError as exc:
            raise StageError(stage.name, str(exc)) from exc
        dt = time.perf_counter() - t0
        merged["stages"][stage.name] = {k2: v for k2, v in summary.items() if k2 != "provenance"}
        print(f"[{k}/{len(selected)}] {stage.name}: done in {dt:.1f} s -> {out / stage.name}", flush=True)
    merged["wall_time_s"] = time.perf_counter() - t_all
    out.mkdir(parents=True, exist_ok=True)
    write_summary(out, merged)
    print(f"all {len(selected)} stages done in {merged['wall_time_s']:.1f} s; summary: {out / 'summary.json'}")
    return 0
