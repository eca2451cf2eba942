"""The beam FE stage: the beam FE chain of :mod:`spreadsim.fem.beam`, then its files: the
open modal file, VTU files, figures and CSV (:func:`write_beam_outputs`), the summary and
its checks; :func:`run_stage` is the ``spreadsim run`` / ``spreadsim beam`` entry point.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Any

import numpy as np

from spreadsim.artifacts import StageOptions
from spreadsim.errors import SpreadsimError
from spreadsim.fem import assembly
from spreadsim.fem.beam import (  # beam_summary, beam_checks: here before, for their callers
    FAST_CB_MODES,
    FAST_N_MODES,
    BeamAnalysis,
    beam_checks,
    beam_modes,
    beam_summary,
    stage_mesh,
)
from spreadsim.fem.moving_load import MovingLoadResult
from spreadsim.scenario import Scenario
from spreadsim.verdicts import fast_changes

__all__ = ["write_beam_outputs", "run_stage", "beam_summary", "beam_checks", "fast_beam_changes"]

log = logging.getLogger(__name__)


def write_beam_outputs(result: BeamAnalysis, folder: Path, plots: bool = True) -> dict[str, Any]:
    """Write modal file, VTU files, figures (and ``moving_load.csv``); return the summary."""
    from spreadsim.fem.modalfile import write_modal_file
    from spreadsim.results import provenance

    t0 = time.perf_counter()
    s = result.scenario
    fe = result.fe
    nv = result.mesh.n_nodes
    if not np.allclose(fe.nodes[:nv], result.mesh.points):
        raise SpreadsimError("basis vertex nodes do not match the mesh points")
    disp = result.mode_node_displacements()
    line = result.rail_line
    write_modal_file(folder / "beam_modal.npz", _modal_file_data(result, disp))
    _write_vtu(folder, result, disp[:nv])
    if plots:
        from spreadsim.plot.beam import plot_modes

        plot_modes(folder / "modes.png", fe.nodes[line, 0], disp[line], result.frequencies_hz, result.classes)
    summary = result.summary
    if result.moving_load is not None:
        _write_moving_load(folder, result.moving_load, plots)
    result.timing["write"] = time.perf_counter() - t0
    summary.timing_s = dict(result.timing)
    summary.wall_time_s = sum(result.timing.values())  # the phases of timing_s, one after the other
    summary.provenance = provenance(s)
    return summary.to_json()


def _modal_file_data(result: BeamAnalysis, disp: np.ndarray) -> dict[str, Any]:
    """The content of the modal file (:func:`~spreadsim.fem.modalfile.write_modal_file`):
    mesh, interfaces and their shapes, the Craig-Bampton reduction, the modes
    (``disp``: their node displacements) and their stress, the model's description."""
    from spreadsim.fem.modalfile import UNITS
    from spreadsim.results import provenance

    s = result.scenario
    b = s.machine.beams
    fe = result.fe
    nv = result.mesh.n_nodes
    cb_u = result.cb_model.node_displacements(result.cb.basis)
    ext = result.cb_model.T @ result.cb.basis
    n = fe.n_dofs
    names, coords, node_idx, ishapes = [], [], [], []
    for t, tie in enumerate(result.cb_model.ties):
        names.append(tie.name)
        coords.append(tie.master)
        station = int(result.stations[t - 2]) if t >= 2 else -1
        node_idx.append(station if 0 <= station < nv else -1)
        ishapes.append(ext[n + 6 * t : n + 6 * t + 6])
    line = result.rail_line
    return {
        "nodes": result.mesh.points,
        "elements": result.mesh.hexes.astype(np.int64),
        "element_part": result.mesh.part.astype(np.int64),
        "part_names": np.array(result.mesh.part_names),
        "interface_names": np.array(names),
        "interface_coords": np.array(coords),
        "interface_node": np.array(node_idx, dtype=np.int64),
        "boundary_labels": np.array(result.cb.boundary_labels),
        "reduced_stiffness": result.cb.K,
        "reduced_mass": result.cb.M,
        "cb_shapes": cb_u[:nv],
        "interface_shapes": np.array(ishapes),
        "fixed_interface_hz": result.cb.fixed_interface_hz,
        "frequencies_hz": result.frequencies_hz,
        "mode_shapes": disp[:nv],
        "mode_classes": np.array(result.classes),
        "effective_mass": result.effective_mass,
        "modal_stress": result.modal_stress,
        # stress recovery in the multibody run: sigma(t) = cb_modal_stress @ q_reduced(t)
        "cb_modal_stress": assembly.element_stress(fe, ext[:n]),
        "rail_line_x": fe.nodes[line, 0],
        "rail_line_shapes": disp[line],
        "material": b.material.model_dump(),
        "units": UNITS,
        "provenance": provenance(s),
        "model": {
            "element": "ElementHexS2 (20-node serendipity hexahedron), consistent mass",
            "support": b.support,
            "tie": b.tie,
            "span_m": b.span,
            "n_dofs": fe.n_dofs,
            "rail_line": {"y_m": b.section.rail_offset, "z_m": b.section.height + b.section.rail_height},
            "shapes_at": "mesh vertices",
            "modal_stress_at": "element centroids, Voigt xx yy zz yz xz xy",
        },
    }


def _write_moving_load(folder: Path, ml: MovingLoadResult, plots: bool) -> None:
    """``moving_load.csv`` (and its figure) of the trolley crossing the beam: the
    mid-span deflection against the static one."""
    from spreadsim.results import write_csv

    write_csv(
        folder / "moving_load.csv",
        {"t_s": ml.t, "w_mid_m": ml.w_mid, "w_static_mid_m": ml.w_static_mid},
        fmt="%.18e",
    )
    if plots:
        from spreadsim.plot.beam import plot_moving_load

        plot_moving_load(folder / "moving_load.png", ml.t, ml.w_mid, ml.w_static_mid)


def _write_vtu(folder: Path, result: BeamAnalysis, disp: np.ndarray) -> None:
    import meshio

    cells = [("hexahedron", result.mesh.hexes)]
    part = [result.mesh.part.astype(np.int32)]
    meshio.write(folder / "mesh.vtu", meshio.Mesh(result.mesh.points, cells, cell_data={"part": part}))
    vtu = folder / "modes"
    vtu.mkdir(exist_ok=True)
    stress = result.modal_stress
    for k in range(disp.shape[2]):
        s = stress[:, :, k]
        vm = np.sqrt(
            0.5 * ((s[:, 0] - s[:, 1]) ** 2 + (s[:, 1] - s[:, 2]) ** 2 + (s[:, 2] - s[:, 0]) ** 2)
            + 3 * (s[:, 3] ** 2 + s[:, 4] ** 2 + s[:, 5] ** 2)
        )
        meshio.write(
            vtu / f"mode_{k + 1:02d}.vtu",
            meshio.Mesh(
                result.mesh.points,
                cells,
                point_data={"displacement": disp[:, :, k]},
                cell_data={"part": part, "von_mises_modal_stress": [vm]},
            ),
        )
    # meshio's VTU writer drops field data: a ParaView collection carries the frequencies,
    # so the modes can be stepped through as "time" = frequency [Hz]
    entries = "\n".join(
        f'    <DataSet timestep="{result.frequencies_hz[k]:.9g}" part="0" file="mode_{k + 1:02d}.vtu"/>'
        for k in range(disp.shape[2])
    )
    (vtu / "modes.pvd").write_text(
        f'<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n{entries}\n  </Collection>\n</VTKFile>\n',
        encoding="utf-8",
    )


def fast_beam_changes(scenario: Scenario) -> dict[str, list[Any]]:
    """The scenario values a fast run of the beam FE replaces (``{key: [scenario, used]}``)."""
    b = scenario.machine.beams
    coarse = stage_mesh(scenario, True)
    pairs = {
        f"machine.beams.mesh.{k}": (getattr(b.mesh, k), getattr(coarse, k))
        for k in ("elements_along", "flange_elements_width", "web_elements_height", "thickness_elements")
    }
    pairs["machine.beams.n_modes"] = (b.n_modes, min(b.n_modes, FAST_N_MODES))
    pairs["machine.beams.cb_modes"] = (b.cb_modes, min(b.cb_modes, FAST_CB_MODES))
    return fast_changes(pairs)


def run_stage(scenario: Scenario, folder: Path, options: StageOptions) -> dict[str, Any]:
    """Stage entry point for ``spreadsim run`` (``options.fast``: coarse mesh, fewer modes,
    the values changed in ``fast_changes``)."""
    fast = bool(getattr(options, "fast", False))
    result = beam_modes(scenario, fast=fast)
    summary = write_beam_outputs(result, Path(folder))
    if fast:
        summary["fast_changes"] = fast_beam_changes(scenario)
    log.info(
        "beam: %d HexS2 elements, %d DOFs; %d modes %.4g-%.4g Hz; Craig-Bampton %s DOFs, first-10 error %.3g; timing %s",
        summary["n_elements"],
        summary["n_dofs"],
        len(summary["frequencies_hz"]),
        min(summary["frequencies_hz"]),
        max(summary["frequencies_hz"]),
        summary["craig_bampton"]["reduced_size"],
        float(summary["craig_bampton"]["max_relative_error_first_10"] or float("nan")),
        ", ".join(f"{k} {v:.2f} s" for k, v in summary["timing_s"].items()),
    )
    return summary
