"""``spreadsim vibration SCENARIO --model rigid5|flex7|multibody -o OUT``.

The analysis logs each step as it starts (INFO records of :data:`STEP_LOGGERS`:
``rigid5: modes``); the command prints them on standard error as ``  rigid5: modes ...``
unless ``--quiet``, as ``spreadsim run`` writes them into ``OUT/logs/vibration.log``.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
from collections.abc import Callable, Iterator
from pathlib import Path

from .options import check_input_file, check_work, inputs_from_args, message_printer, output_folder, scenario_from_args

#: The loggers whose INFO records are the steps of the vibration analysis (the stage's and
#: the analysis'); other modules' INFO records (the beam FE of the multibody model, the
#: ODE solver) are not steps and stay off the terminal, as the CLI's logging keeps them.
STEP_LOGGERS = ("spreadsim.stages.vibration", "spreadsim.machine.vibration", "spreadsim.vibration")


def _is_step(record: logging.LogRecord) -> bool:
    """Whether ``record`` is a step message of the analysis (INFO of :data:`STEP_LOGGERS`)."""
    return record.levelno == logging.INFO and any(
        record.name == name or record.name.startswith(name + ".") for name in STEP_LOGGERS
    )


class _StepPrinter(logging.Handler):
    """Says each step message with ``say`` (the commands' progress messages: ``  step ...``)."""

    def __init__(self, say: Callable[[str], None]) -> None:
        super().__init__(logging.INFO)
        self.say = say
        self.addFilter(_is_step)

    def emit(self, record: logging.LogRecord) -> None:
        try:
            self.say(record.getMessage())
        except Exception:  # a failed print must not end the analysis (logging's own rule)
            self.handleError(record)


@contextlib.contextmanager
def _steps_on_terminal(args: argparse.Namespace) -> Iterator[None]:
    """Print the analysis' step messages on standard error while the command runs (none
    with ``--quiet``).

    The step loggers are opened to INFO for the time of the command, and the handlers
    the CLI put on the ``spreadsim`` logger leave the steps out: with ``--verbose`` they
    would print each step a second time, in the log format.
    """
    if getattr(args, "quiet", False):
        yield
        return
    top = logging.getLogger("spreadsim")
    printer = _StepPrinter(message_printer(args))
    others = list(top.handlers)
    loggers = [logging.getLogger(name) for name in STEP_LOGGERS]
    levels = [lg.level for lg in loggers]

    def not_step(record: logging.LogRecord) -> bool:
        return not _is_step(record)

    for handler in others:
        handler.addFilter(not_step)
    for lg in loggers:
        if lg.getEffectiveLevel() > logging.INFO:
            lg.setLevel(logging.INFO)
    top.addHandler(printer)
    try:
        yield
    finally:
        top.removeHandler(printer)
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)
        for handler in others:
            handler.removeFilter(not_step)


def run(args: argparse.Namespace) -> int:
    from spreadsim.stages.vibration import write_vibration
    from spreadsim.stages.workload import vibration_work
    from spreadsim.standalone import vibration_results

    scenario = scenario_from_args(args)
    if args.model == "multibody" and scenario.multibody.modal_file:  # in the place of --modal-file
        check_input_file("multibody.modal_file", Path(scenario.multibody.modal_file).expanduser(), "beam.modal_file")
    check_work(vibration_work(scenario, args.model, args.fast, modal_file=args.modal_file is not None), args)
    inputs = inputs_from_args(
        {"beam.modal_file": ("--modal-file", args.modal_file), "slosh.slosh_model": ("--slosh-model", args.slosh_model)}
    )
    with output_folder(args, "vibration") as folder, _steps_on_terminal(args):
        results = vibration_results(args.model, scenario, fast=args.fast, inputs=inputs, folder=folder)
        summary = write_vibration(results, folder, scenario, plots=not args.no_plots)
    modes = ", ".join(
        f"mode {r['mode']} {r['name']} ({r['frequency_hz']:.3g} Hz)"
        for r in summary["mode_table"]
        if r["kind"] == "oscillatory"
    )
    peak = summary["frf_peak_magnitude"]
    peak_text = (
        f"{peak:.3g} {summary['frf_peak_unit']}"
        if peak is not None
        else "unbounded (undamped mode; see notes in summary.json)"
    )
    print(
        f"{args.model}: {modes}; FRF {summary['frf_output']}/{summary['frf_input']} peak {peak_text} "
        f"at {summary['frf_peak_frequency_hz']:.3g} Hz -> {args.output}"
    )
    return 0
