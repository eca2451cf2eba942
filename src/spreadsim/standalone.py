"""What a standalone command needs from the chain: the upstream artifacts it was not given.

A stage computes no other stage's work: the multibody, vibration and plan stages take the
beam FE's modal file of their flexible beams as an input (``multibody.modal_file``, or the
artifact ``beam.modal_file`` of the chain's ``beam`` stage). In ``spreadsim run`` the chain
hands it over. ``spreadsim multibody``, ``spreadsim vibration --model multibody`` and
``spreadsim plan --check multibody`` without ``--modal-file`` (and without
``multibody.modal_file``) run the chain's ``beam`` stage first -- the chain's own run,
with its cache (:func:`spreadsim.chain.run.run_chain` with ``only=("beam",)``, as
``spreadsim run SCENARIO -o OUT/beam --only beam``) -- into ``beam/`` of their output
folder, say so, and hand its modal file (``OUT/beam/beam/beam_modal.npz``) to their stage
as the artifact ``beam.modal_file`` (:func:`with_modal_file`). The functions here are the
stages' entries of those commands with that step before them.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from spreadsim.artifacts import Artifact, StageInputs
from spreadsim.scenario import Scenario

__all__ = ["with_modal_file", "run_multibody", "vibration_results", "write_plan", "BEAM_FOLDER"]

#: the folder of the output where a command runs the chain's beam stage
BEAM_FOLDER = "beam"
#: the origin of a modal file made so (in messages)
ORIGIN = "the chain's beam stage run by the command"


def with_modal_file(
    scenario: Scenario,
    inputs: StageInputs | None,
    folder: Path,
    fast: bool = False,
    say: Callable[[str], None] = print,
) -> StageInputs | None:
    """``inputs`` with the artifact ``beam.modal_file`` for the scenario's flexible beams.

    Nothing to do (``inputs`` returned as given) for rigid beams, a ``multibody.modal_file``
    or a ``beam.modal_file`` already given. Else the chain's ``beam`` stage runs
    (``fast``: its ``--fast`` mesh) into ``folder`` (a run folder of ``spreadsim run``,
    reused when it holds the stage's current result), ``say`` saying so, and its
    modal file is added to ``inputs``.

    Raises
    ------
    StageError
        When the beam stage fails (its log is in ``folder/logs/beam.log``).
    """
    if scenario.multibody.beams != "flexible" or scenario.multibody.modal_file:
        return inputs
    if inputs is not None and inputs.has("beam.modal_file"):
        return inputs
    from spreadsim.chain.registry import stage_by_name
    from spreadsim.chain.run import ChainOptions, run_chain

    folder = Path(folder)
    stage = stage_by_name("beam")
    say(
        "no modal file given (--modal-file or multibody.modal_file): running the chain's beam stage "
        f"(as spreadsim run --only beam) into {BEAM_FOLDER}/ of the output folder"
    )
    options = ChainOptions(fast=fast, only=(stage.name,), quiet=True, allow_large=True, stream=sys.stderr)
    result = run_chain(scenario, folder, options)
    record = result.record(stage.name)
    took = f" in {record.wall_time_s:.1f} s" if record.status == "ran" and record.wall_time_s is not None else ""
    modal = folder / stage.name / stage.produces["modal_file"]
    say(f"beam stage {record.status}{took}: modal file {BEAM_FOLDER}/{stage.name}/{modal.name} of the output folder")
    available = dict(inputs.available) if inputs is not None else {}
    available["beam.modal_file"] = Artifact("beam.modal_file", modal.resolve(), ORIGIN)
    return StageInputs(available)


def run_multibody(
    scenario: Scenario,
    folder: Path,
    coupling: str = "none",
    fast: bool = False,
    plots: bool = True,
    inputs: StageInputs | None = None,
    say: Callable[[str], None] = print,
) -> dict[str, Any]:
    """``spreadsim multibody``: :func:`spreadsim.stages.multibody.run_multibody` with the modal
    file of :func:`with_modal_file` (the chain's beam stage into ``folder/beam`` when none is given)."""
    from spreadsim.stages.multibody import run_multibody as run

    inputs = with_modal_file(scenario, inputs, Path(folder) / BEAM_FOLDER, fast, say)
    return run(scenario, folder, coupling, fast=fast, plots=plots, inputs=inputs, say=say)


def vibration_results(
    model: str,
    scenario: Scenario,
    *,
    fast: bool = False,
    inputs: StageInputs | None = None,
    folder: Path | None = None,
    say: Callable[[str], None] = print,
) -> Any:
    """``spreadsim vibration``: :func:`spreadsim.stages.vibration.vibration_results`, for the
    multibody model with the modal file of :func:`with_modal_file` (the chain's beam stage
    into ``folder/beam`` when none is given; without ``folder`` the stage's refusal)."""
    from spreadsim.stages.vibration import vibration_results as analyse

    if model == "multibody" and folder is not None:
        inputs = with_modal_file(scenario, inputs, Path(folder) / BEAM_FOLDER, fast, say)
    return analyse(model, scenario, fast=fast, inputs=inputs)


def write_plan(
    scenario: Scenario,
    axis: str,
    profiles: list[str],
    checks: list[str],
    folder: Path,
    say: Any = None,
    plots: bool = True,
    inputs: StageInputs | None = None,
) -> dict[str, Any]:
    """``spreadsim plan``: :func:`spreadsim.stages.plan.write_plan`, with ``checks`` naming the
    multibody model the modal file of :func:`with_modal_file` (the chain's beam stage, full
    mesh, into ``folder/beam`` when none is given)."""
    from spreadsim.stages.plan import write_plan as write

    if "multibody" in checks:
        inputs = with_modal_file(scenario, inputs, Path(folder) / BEAM_FOLDER, False, say or print)
    return write(scenario, axis, profiles, checks, folder, say=say, plots=plots, inputs=inputs)
