"""The multibody stage: modal file -> exudyn model -> run (none / one-way / two-way) -> files.

``run_stage`` is the ``spreadsim run`` entry; ``run_multibody`` is what ``spreadsim
multibody`` calls with an explicit coupling.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import SpreadsimError
from ..scenario import Scenario, ScenarioError
from .flexbody import FlexibleBeam, load_flexible_beam, truncate_beam
from .model import modal_file_for

__all__ = ["run_stage", "run_multibody", "beams_for", "COUPLINGS"]

COUPLINGS = ("none", "oneway", "twoway")

#: captions of the stage's figures for the report
FIGURE_CAPTIONS = {
    "motion.png": "Multibody model: trolley and cart position and speed, hopper acceleration (paper §8 motion curves).",
    "sway.png": "Multibody model: hopper sway angles.",
    "drives.png": "Multibody model: motor torques and rack forces of the servo drive lines (paper §8 motor driving forces).",
    "contacts.png": "Multibody model: normal forces of the four trolley wheels on the beams' rails and of the four cart wheels on the frame rails.",
    "deflection.png": "Multibody model: rail deflection along the span at the worst instant, and the largest deflection over time (paper §8 deformation of the flexible beams).",
}


def beams_for(scenario: Scenario, folder: Path, fast: bool = False) -> list[FlexibleBeam] | None:
    """The two flexible cart beams of the scenario (``None`` for rigid beams).

    The modal file is ``multibody.modal_file`` or, if empty, made by the beam FE stage in
    ``folder/beam``. Both beams share it (the cart's beams are identical). Each beam keeps
    ``multibody.beam_modes`` normal modes plus the static correction of
    ``multibody.beam_static_correction`` to ``multibody.beam_static_tolerance``
    (:func:`~spreadsim.multibody.flexbody.truncate_beam`).
    """
    if scenario.multibody.beams == "rigid":
        return None
    path = modal_file_for(scenario, folder / "beam", fast)
    support = scenario.machine.beams.support
    if support == "free_free":
        raise SpreadsimError("multibody: machine.beams.support = free_free has no supports; use simply_supported or clamped")
    mb = scenario.multibody
    fb = truncate_beam(load_flexible_beam(path, support), mb.beam_modes, mb.beam_static_correction, mb.beam_static_tolerance)
    return [fb, fb]


def run_multibody(scenario: Scenario, folder: Path, coupling: str = "none", fast: bool = False, plots: bool = True) -> dict[str, Any]:
    """Run the multibody model with ``coupling`` and write results, figures and VTU files."""
    if coupling not in COUPLINGS:
        raise ValueError(f"coupling must be one of {', '.join(COUPLINGS)} (got {coupling!r})")
    if coupling == "oneway" and not scenario.excitation.hopper_force_table:
        raise ScenarioError("excitation.hopper_force_table", "empty: --coupling oneway applies this table of concrete loads [[t, F_x, F_y, F_z], ...] (e.g. the slosh stage's loads)")
    folder = Path(folder)
    if fast:
        sim = scenario.simulation
        scenario = scenario.model_copy(update={"simulation": sim.model_copy(update={"t_end": min(sim.t_end, 5.0), "output_dt": max(sim.output_dt, 0.02)})})
    flex = beams_for(scenario, folder, fast)
    if coupling == "twoway":
        from ..cosim.master import cosimulate_paper

        results = cosimulate_paper(scenario, flex)
    else:
        from .simulate import simulate_multibody

        results = simulate_multibody(scenario, flex, coupling=coupling)
    results.write(folder)
    if plots:
        from .figures import plot_multibody, write_vtu_series

        paths = plot_multibody(results.dataset, folder)
        if flex is not None:
            write_vtu_series(results.dataset, flex, folder / "vtu", scenario.machine.beams.gauge)
        results.summary["figures"] = {p.name: FIGURE_CAPTIONS[p.name] for p in paths if p.name in FIGURE_CAPTIONS}
        results.write(folder)
    return results.summary


def run_stage(scenario: Scenario, folder: Path, options: Any) -> dict[str, Any]:
    """Stage entry point for ``spreadsim run``: one-way loads if a force table is given.

    The beam stage's modal file (``options.inputs["beam"]``) is used when
    ``multibody.modal_file`` is empty.
    """
    coupling = "oneway" if scenario.excitation.hopper_force_table else "none"
    beam_folder = dict(getattr(options, "inputs", {}) or {}).get("beam")
    if not scenario.multibody.modal_file and beam_folder is not None and (Path(beam_folder) / "beam_modal.npz").is_file():
        mb = scenario.multibody.model_copy(update={"modal_file": str(Path(beam_folder) / "beam_modal.npz")})
        scenario = scenario.model_copy(update={"multibody": mb})
    return run_multibody(scenario, Path(folder), coupling, fast=bool(getattr(options, "fast", False)))
