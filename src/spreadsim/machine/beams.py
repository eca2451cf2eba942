"""The multibody model's flexible cart beams of a scenario, from the beam FE's modal file.

The modal file is an input: ``multibody.modal_file`` or the beam stage's artifact
``beam.modal_file`` (:func:`modal_file_path`); no function here computes the beam FE (the
chain's ``beam`` stage does, and a standalone command runs it through the chain:
:mod:`spreadsim.standalone`).
"""

from __future__ import annotations

from pathlib import Path

from spreadsim.artifacts import StageInputs
from spreadsim.dependencies import record_file
from spreadsim.errors import SpreadsimError
from spreadsim.multibody.flexbody import FlexibleBeam, load_flexible_beam, truncate_beam
from spreadsim.scenario import Scenario, ScenarioError

__all__ = ["modal_file_path", "beams_for"]


def modal_file_path(scenario: Scenario, inputs: StageInputs | None) -> Path | None:
    """The modal file to use: ``multibody.modal_file`` if set (its content is recorded
    as an input), else the artifact ``beam.modal_file``; None if neither is there."""
    if scenario.multibody.modal_file:
        path = Path(scenario.multibody.modal_file).expanduser()
        if not path.is_file():
            raise ScenarioError("multibody.modal_file", f"{path} does not exist")
        return record_file(path)
    return inputs.get("beam.modal_file") if inputs is not None else None


def beams_for(scenario: Scenario, modal_file: Path | None) -> list[FlexibleBeam] | None:
    """The two flexible cart beams of the scenario from ``modal_file`` (``None`` for rigid beams).

    Both beams share the file (the cart's beams are identical). Each beam keeps
    ``multibody.beam_modes`` normal modes plus the static correction of
    ``multibody.beam_static_correction`` to ``multibody.beam_static_tolerance``
    (:func:`~spreadsim.multibody.flexbody.truncate_beam`).

    Raises
    ------
    SpreadsimError
        Flexible beams without a modal file, or free-free beams.
    """
    if scenario.multibody.beams == "rigid":
        return None
    if modal_file is None:
        raise SpreadsimError(
            "multibody: flexible beams need a modal file: run the beam stage (spreadsim run), "
            "or give --modal-file / multibody.modal_file, or set multibody.beams = 'rigid'"
        )
    support = scenario.machine.beams.support
    if support == "free_free":
        raise SpreadsimError(
            "multibody: machine.beams.support = free_free has no supports; use simply_supported or clamped"
        )
    mb = scenario.multibody
    beam = load_flexible_beam(modal_file, support)
    span = scenario.machine.beams.span
    if abs(beam.span - span) > 1e-6 * span:
        raise ScenarioError(
            "machine.beams.span",
            f"the modal file {modal_file} (--modal-file, multibody.modal_file or the beam stage's) holds a beam of "
            f"{beam.span:g} m span, the scenario's beams span {span:g} m: make the modal file of this machine "
            "(spreadsim beam) or give the scenario of the file's",
        )
    fb = truncate_beam(beam, mb.beam_modes, mb.beam_static_correction, mb.beam_static_tolerance)
    return [fb, fb]
