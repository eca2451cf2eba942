"""``spreadsim run`` with its report: the chain (:func:`spreadsim.chain.run.run_chain`),
then ``OUT/report.html``.

The chain sits below the report and knows nothing of it; this module, above both, hands
the chain the report builder to call at the end of the run.
"""

from __future__ import annotations

import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO

from spreadsim.chain import run as chain_run
from spreadsim.chain.registry import Stage
from spreadsim.chain.run import ChainResult
from spreadsim.scenario import Scenario

__all__ = ["run_chain"]


def run_chain(
    scenario: Scenario,
    out: str | Path,
    *,
    fast: bool = False,
    only: Sequence[str] = (),
    skip: Sequence[str] = (),
    force: bool = False,
    stages: Sequence[Stage] | None = None,
    stream: TextIO | None = None,
    tty: bool | None = None,
    report: bool = True,
    quiet: bool = False,
    keep_failed: bool = False,
    allow_large: bool = False,
) -> ChainResult:
    """Run the chain on ``scenario`` into ``out``, reusing current results.

    Parameters
    ----------
    scenario
        Validated scenario.
    out
        Output folder; stage ``s`` writes ``out/s/``, its log ``out/logs/s.log``. Files
        in ``out`` that the chain does not write are kept; a folder ``out/s`` that is no
        result of stage ``s`` is refused before anything runs.
    fast
        Coarse meshes and short times (part of the cache key).
    only, skip
        Stage names to run exclusively / to leave out. A stage whose needed upstream
        result (``Stage.after``) is neither produced in this run nor present and current
        in ``out`` is skipped (or, if named in ``only``, an error).
    force
        Re-run the selected stages even if a current result exists.
    stages
        The chain; default :data:`spreadsim.chain.registry.STAGES`.
    stream
        Progress output; default standard error.
    report
        Write ``out/report.html`` at the end (also after a failure).
    quiet
        No progress display (a report that cannot be written is still said on ``stream``).
    keep_failed
        Accept a result that fails one of its own checks (its summary is marked failed
        either way); its failed checks are in the result's ``failed_checks``. Without it
        such a result stops the run.
    allow_large
        Accept stages whose work is estimated beyond the limits of
        :mod:`spreadsim.stages.workload`; without it the run is refused before any stage runs.

    Returns
    -------
    ChainResult
        ``status`` ``"complete"``; a failed stage raises instead.

    Raises
    ------
    StageError
        When a stage fails: its name, the reason and the tail of its log. Earlier
        stages' results stay complete and reusable.
    ScenarioError
        When a stage rejects the scenario (bad input, exit code 2 on the command line).
    UsageError
        When ``out`` cannot be written or another run holds it.
    ChecksFailed
        When a result fails one of its own checks (without ``keep_failed``): the checks
        in words; the result stays in its folder, marked failed.
    WorkTooLarge
        When a stage to run is estimated beyond a limit (without ``allow_large``), before any stage runs.

    Examples
    --------
    >>> import tempfile, spreadsim
    >>> with tempfile.TemporaryDirectory() as out:
    ...     chain = spreadsim.run_chain(spreadsim.load_scenario(None), out, only=["simulate_rigid5"], report=False, quiet=True)
    >>> [r.name for r in chain.records if r.status == "ran"]
    ['simulate_rigid5']
    """
    # the chain module's attribute, looked up at call time, so that a stand-in put there reaches this function too
    options = chain_run.ChainOptions(
        fast=fast,
        only=only,
        skip=skip,
        force=force,
        stages=stages,
        stream=stream,
        tty=tty,
        quiet=quiet,
        keep_failed=keep_failed,
        allow_large=allow_large,
    )
    return chain_run.run_chain(scenario, out, options, write_report=_build_report_safely if report else None)


def _build_report_safely(out: Path, stream: TextIO) -> Path | None:
    """``out/report.html``, or ``None`` with the reason on ``stream`` and the traceback in
    ``out/logs/report.log``: the report must not hide the chain's own outcome. The files
    the report cannot read are said on ``stream``, one line each."""
    from . import build_report

    try:
        return build_report(out, stream=stream)
    except Exception as exc:  # noqa: BLE001 - the report must not hide the chain's own outcome
        stream.write(f"report: could not write {out / 'report.html'}: {type(exc).__name__}: {exc}\n")
        (out / "logs" / "report.log").write_text(traceback.format_exc(), encoding="utf-8")
        return None
