"""Run one stage on one scenario in a process of its own:
``python -m spreadsim.study.child JOB RESULT``.

Dask runs tasks in worker threads, but some stages need the main thread of a process
(gmsh installs a signal handler when it starts) and native solvers may crash the
process they run in. So :mod:`spreadsim.study.evaluate` runs each point of a stage
other than the batched models here: ``JOB`` is a pickle of ``(target, scenario dict,
fast)`` with ``target`` the stage's ``"module:function"``; ``RESULT`` receives a pickle
of ``("ok", summary)``, ``("invalid", message)`` or ``("error", message)``. The stage
writes its files into a temporary folder that is removed afterwards.
"""

from __future__ import annotations

import importlib
import pickle
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["main", "run_stage"]


def run_stage(target: str, scenario_data: dict[str, Any], fast: bool) -> tuple[str, Any]:
    """Validate the scenario and run the stage ``target`` on it in a temporary folder;
    never raises for the stage's own errors."""
    from spreadsim.artifacts import StageOptions
    from spreadsim.scenario import ScenarioError, parse_scenario

    try:
        scenario = parse_scenario(scenario_data)
    except ScenarioError as exc:
        return "invalid", str(exc)
    module, function = target.split(":")
    func = getattr(importlib.import_module(module), function)
    with tempfile.TemporaryDirectory(prefix="spreadsim-study-") as folder:
        try:
            return "ok", func(scenario, Path(folder), StageOptions(fast=fast))
        except ScenarioError as exc:
            return "invalid", str(exc)
        except Exception as exc:  # reported to the study as this point's error
            return "error", f"{type(exc).__name__}: {exc}"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: read the job pickle, run it, write the result pickle. Ctrl-C ends it
    (its worker, which started it, ignores Ctrl-C: :func:`spreadsim.study.execute.open_client`)."""
    import signal

    signal.signal(signal.SIGINT, signal.default_int_handler)
    job_path, result_path = argv if argv is not None else sys.argv[1:]
    with open(job_path, "rb") as f:
        target, scenario_data, fast = pickle.load(f)
    result = run_stage(target, scenario_data, fast)
    with open(result_path, "wb") as f:
        pickle.dump(result, f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
