"""The beam FE stage: mesh -> assembly -> supports/ties -> modes -> Craig-Bampton -> files.

:func:`analyse_beam` computes (no file I/O); :func:`write_beam_outputs` writes the modal
file, VTU files, figures and CSV; :func:`run_stage` is the ``spreadsim run`` / ``spreadsim
beam`` entry point.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from spreadsim.checks import check, fast_changes
from spreadsim.errors import SpreadsimError
from spreadsim.fem import assembly, bc, modal, reduction, timoshenko
from spreadsim.fem.mesh import BeamMeshData, estimate_dofs, mesh_beam
from spreadsim.fem.moving_load import MovingLoadResult, fe_moving_load, fryba_daf
from spreadsim.scenario import BeamMesh, Beams, Scenario, ScenarioError
from spreadsim.section import beam_steel_mass, section_properties, section_rectangles

__all__ = [
    "BeamAnalysis",
    "analyse_beam",
    "write_beam_outputs",
    "run_stage",
    "estimate_memory",
    "stage_mesh",
    "beam_checks",
    "fast_beam_changes",
    "FAST_N_MODES",
    "FAST_CB_MODES",
]

log = logging.getLogger(__name__)

#: boundary-DOF labels each support fixes: the one table, :data:`spreadsim.fem.bc.SUPPORT_LABELS`
#: (this name is what tests/test_fem_reduction.py imports)
SS_DROP = bc.SUPPORT_LABELS


#: modes computed and fixed-interface modes kept in a fast run (at most)
FAST_N_MODES, FAST_CB_MODES = 10, 20


def stage_mesh(scenario: Scenario, fast: bool) -> BeamMesh:
    """The mesh request of the stage (``fast``: a coarse mesh for a quick look)."""
    m = scenario.machine.beams.mesh
    if not fast:
        return m
    return BeamMesh(
        elements_along=max(10, m.elements_along // 4),
        flange_elements_width=max(2, m.flange_elements_width // 2),
        web_elements_height=max(2, m.web_elements_height // 2),
        thickness_elements=1,
    )


def _available_memory() -> int:
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


def estimate_memory(n_dofs: int, elements_along: int, n_vectors: int) -> int:
    """Peak memory estimate [bytes] of the stage for ``n_dofs`` DOFs.

    Sparse K, M and their constrained copies (about 132 non-zeros per row for HexS2), the
    sparse factor (a slender beam orders like a band of about 2.3 section-layer widths),
    and the dense reduction basis of ``n_vectors`` columns.
    """
    layer = n_dofs / (2 * elements_along + 1)
    nnz = 132.0 * n_dofs
    factor = 2.3 * layer * n_dofs * 2
    return int(12 * (6 * nnz + 1.5 * factor) + 8 * n_dofs * 3 * n_vectors)


@dataclass
class BeamAnalysis:
    """Everything the beam stage computed (arrays in SI units)."""

    scenario: Scenario
    mesh: BeamMeshData
    fe: assembly.FEModel
    supported: bc.ConstrainedModel
    modes: modal.ModalResult
    classes: list[str]
    effective_mass: np.ndarray
    modal_stress: np.ndarray
    cb: reduction.CraigBampton
    cb_model: bc.ConstrainedModel
    rail_line: np.ndarray
    stations: np.ndarray
    beam1d_hz: np.ndarray
    analytic: dict[str, float]
    cb_supported_hz: np.ndarray
    timing: dict[str, float]
    moving_load: MovingLoadResult | None = None
    moving_load_fryba_daf: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.modes.frequencies_hz

    def mode_node_displacements(self) -> np.ndarray:
        """(n_basis_nodes, 3, n_modes)."""
        return self.supported.node_displacements(self.modes.shapes)


def analyse_beam(
    scenario: Scenario,
    fast: bool = False,
    moving_load_speed: float | None = None,
    mesh_request: BeamMesh | None = None,
) -> BeamAnalysis:
    """Run the beam FE chain of one cart beam.

    Parameters
    ----------
    scenario
        Validated scenario (``machine.beams``).
    fast
        Coarse mesh for a quick look.
    moving_load_speed
        If given, run the trolley weight across the simply supported beam at this speed [m/s].
    mesh_request
        Overrides the scenario's mesh densities.

    Raises
    ------
    ScenarioError
        When the estimated memory exceeds what the machine has free.

    Examples
    --------
    >>> import spreadsim
    >>> beam = spreadsim.beam_modes(spreadsim.load_scenario(None), fast=True)  # spreadsim.beam_modes is this function
    >>> [round(float(f), 1) for f in beam.frequencies_hz[:3]]  # supported beam [Hz]
    [7.5, 12.5, 26.9]
    """
    b = scenario.machine.beams
    req = mesh_request or stage_mesh(scenario, fast)
    _refuse_before_meshing(b, req, moving_load_speed)
    timing: dict[str, float] = {}
    mesh, fe = _mesh_and_assemble(b, req, timing)
    props = section_properties(b.section)
    centroid = (props.centroid_y, props.centroid_z)
    ties, supported = _supported_model(fe, b, centroid, timing)
    factor, modes = _supported_modes(supported, b, fast, timing)
    classes, eff, stress = _mode_properties(fe, supported, modes, b, centroid)
    rail_line, stations, free, cb, cb_hz = _craig_bampton_of_free_beam(fe, supported, ties, b, fast, timing)
    beam1d_hz, beam1d_classes, analytic = _beam_theory_cross_check(b, len(modes.omega2))
    result = BeamAnalysis(
        scenario,
        mesh,
        fe,
        supported,
        modes,
        classes,
        eff,
        stress,
        cb,
        free,
        rail_line,
        stations,
        beam1d_hz,
        analytic,
        cb_hz,
        timing,
    )
    result.extra["timoshenko_1d_classes"] = beam1d_classes
    if moving_load_speed is not None:
        _run_moving_load(result, factor, moving_load_speed)
    return result


def _refuse_before_meshing(b: Beams, req: BeamMesh, moving_load_speed: float | None) -> None:
    """Refuse a request that cannot work (moving load on other supports, more rail-line
    stations than the mesh has nodes, a mesh too large for the free memory) before any
    meshing, so that the error comes in a second rather than after the assembly."""
    if moving_load_speed is not None and b.support != "simply_supported":
        raise ScenarioError("machine.beams.support", "the moving-load run needs a simply supported beam")
    if b.interface_stations > 2 * req.elements_along - 1:  # interior rail-line nodes of a HexS2 mesh
        raise ScenarioError(
            "machine.beams.interface_stations",
            f"{b.interface_stations} rail-line stations exceed the {2 * req.elements_along - 1} rail-line nodes between "
            "the supports: raise machine.beams.mesh.elements_along or lower the count",
        )
    rects = section_rectangles(b.section)
    n_est = estimate_dofs(rects, req)
    need = estimate_memory(n_est, req.elements_along, 6 * 2 + 3 * b.interface_stations + b.cb_modes + b.n_modes)
    avail = _available_memory()
    if need > 0.8 * avail:
        raise ScenarioError(
            "machine.beams.mesh",
            f"mesh too large: about {n_est} DOFs need an estimated {need / 2**30:.1f} GiB, "
            f"more than the {0.8 * avail / 2**30:.1f} GiB usable here; reduce the element counts",
        )


def _mesh_and_assemble(b: Beams, req: BeamMesh, timing: dict[str, float]) -> tuple[BeamMeshData, assembly.FEModel]:
    """HexS2 mesh of the beam's section over its span and the assembled FE model (``timing``: ``mesh``, ``assembly``)."""
    t0 = time.perf_counter()
    mesh = mesh_beam(b.section, b.span, req)
    timing["mesh"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    fe = assembly.build_fe_model(mesh, b.material)
    timing["assembly"] = time.perf_counter() - t0
    return mesh, fe


def _supported_model(
    fe: assembly.FEModel, b: Beams, centroid: tuple[float, float], timing: dict[str, float]
) -> tuple[tuple[bc.Tie, bc.Tie], bc.ConstrainedModel]:
    """The end ties and the beam on its supports (``machine.beams.support``; ``timing``: ``constraints``)."""
    t0 = time.perf_counter()
    ties = bc.end_ties(fe, b.tie, centroid)
    supported = bc.constrain(fe, ties, bc.SUPPORT_FIXED[b.support], b.interface_mass, b.interface_inertia)
    timing["constraints"] = time.perf_counter() - t0
    return ties, supported


def _supported_modes(
    supported: bc.ConstrainedModel, b: Beams, fast: bool, timing: dict[str, float]
) -> tuple[modal.ShiftInvert, modal.ModalResult]:
    """Modes of the supported beam and the factor they came from (kept for the moving load; ``timing``: ``modal``).

    A free-free beam shifts below zero (its six rigid-body modes would make the shift
    singular) and gets six modes more, so that it has as many elastic ones.
    """
    t0 = time.perf_counter()
    sigma = 0.0 if b.support != "free_free" else -((2 * np.pi * 0.5) ** 2)
    n_modes = min(b.n_modes, FAST_N_MODES) if fast else b.n_modes
    if b.support == "free_free":
        n_modes += 6
    factor = modal.ShiftInvert(supported.K, supported.M, sigma)
    modes = modal.solve_modes(supported.K, supported.M, n_modes, factor=factor)
    timing["modal"] = time.perf_counter() - t0
    return factor, modes


def _mode_properties(
    fe: assembly.FEModel,
    supported: bc.ConstrainedModel,
    modes: modal.ModalResult,
    b: Beams,
    centroid: tuple[float, float],
) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Class (vertical/lateral bending, torsion, ...), effective mass about the span's
    middle and element stress of every mode of the supported beam."""
    sec = b.section
    disp = supported.node_displacements(modes.shapes)
    nodes = fe.nodes
    web = (
        (np.abs(nodes[:, 1]) < sec.web_thickness / 2 * (1 + 1e-9))
        & (nodes[:, 2] > sec.flange_thickness * (1 + 1e-9))
        & (nodes[:, 2] < (sec.height - sec.flange_thickness) * (1 - 1e-9))
    )
    classes = modal.classify_modes(disp, nodes, centroid, modes.omega2, web)
    origin = np.array([b.span / 2, centroid[0], centroid[1]])
    u_ext = supported.T @ modes.shapes
    L = u_ext.T @ (supported.M_ext @ supported.rigid_vectors(origin))
    eff = L**2
    stress = assembly.element_stress(fe, u_ext[: fe.n_dofs])
    return classes, eff, stress


def _craig_bampton_of_free_beam(
    fe: assembly.FEModel,
    supported: bc.ConstrainedModel,
    ties: tuple[bc.Tie, bc.Tie],
    b: Beams,
    fast: bool,
    timing: dict[str, float],
) -> tuple[np.ndarray, np.ndarray, bc.ConstrainedModel, reduction.CraigBampton, np.ndarray]:
    """Craig-Bampton reduction of the free beam with the rail-line stations as interfaces,
    and its frequencies with the supports applied to the reduced model (``timing``: ``reduction``).

    Returns the rail-line nodes, the station nodes, the free constrained model, the
    reduction and the reduced model's supported frequencies [Hz].
    """
    sec = b.section
    t0 = time.perf_counter()
    rail_line = reduction.rail_line_nodes(supported, sec.rail_offset, sec.height + sec.rail_height)
    stations = reduction.rail_stations(supported, rail_line, b.interface_stations)
    if len(stations) < b.interface_stations:
        raise ScenarioError(
            "machine.beams.interface_stations",
            f"{b.interface_stations} rail-line stations need at least as many distinct rail-line nodes between the "
            f"supports; this mesh has {len(stations)} usable ones: raise machine.beams.mesh.elements_along or lower the count",
        )
    st_ties = reduction.station_ties(fe, sec, stations)
    free = bc.constrain(fe, (*ties, *st_ties), ((),) * (2 + len(st_ties)), b.interface_mass, b.interface_inertia)
    cb = reduction.craig_bampton(free, min(b.cb_modes, FAST_CB_MODES) if fast else b.cb_modes)
    cb_hz = cb.frequencies_hz(bc.SUPPORT_LABELS[b.support])
    timing["reduction"] = time.perf_counter() - t0
    return rail_line, stations, free, cb, cb_hz


def _beam_theory_cross_check(b: Beams, n_modes: int) -> tuple[np.ndarray, list[str], dict[str, float]]:
    """1D Timoshenko beam's frequencies [Hz] (at most 20 of ``n_modes``) and classes, and
    the first simply supported frequencies of the beam formulas, to check the 3D model against."""
    bp = timoshenko.beam_properties(b.section, b.material)
    beam1d = timoshenko.timoshenko_1d(bp, b.span, 200, b.support)
    beam1d_hz, beam1d_shapes = beam1d.modes(min(n_modes, 20))
    beam1d_classes = beam1d.classify(beam1d_shapes)
    analytic = {
        "vertical_bending_1_hz": timoshenko.timoshenko_ss_frequency(1, b.span, bp.E, bp.rho, bp.A, bp.I_yy, bp.kGA_z),
        "lateral_bending_1_hz": timoshenko.timoshenko_ss_frequency(1, b.span, bp.E, bp.rho, bp.A, bp.I_zz, bp.kGA_y),
        "torsion_1_hz": timoshenko.torsion_ss_frequency(1, b.span, bp.G, bp.E, bp.rho, bp.J_t, bp.I_w, bp.I_p),
        "vertical_bending_1_euler_hz": timoshenko.euler_ss_frequency(1, b.span, bp.E, bp.rho, bp.A, bp.I_yy),
    }
    return beam1d_hz, beam1d_classes, analytic


def _run_moving_load(result: BeamAnalysis, factor: modal.ShiftInvert, speed: float) -> None:
    """The trolley weight across the supported beam at ``speed`` [m/s] into ``result``, with
    Fryba's undamped amplification for the first vertical bending mode (``timing``: ``moving_load``)."""
    t0 = time.perf_counter()
    result.moving_load = moving_load_on(result, factor, speed)
    first_vertical = next(
        (f for f, c in zip(result.modes.frequencies_hz, result.classes) if c == "vertical_bending"), None
    )
    if first_vertical is not None:
        b = result.scenario.machine.beams
        result.moving_load_fryba_daf = fryba_daf(speed, b.span, 2 * np.pi * first_vertical)
    result.timing["moving_load"] = time.perf_counter() - t0


def moving_load_on(
    result: BeamAnalysis, factor: modal.ShiftInvert, speed: float, zeta: float | None = None
) -> MovingLoadResult:
    """The trolley weight crossing the beam along the rail line on the supported modal model."""
    s = result.scenario
    b = s.machine.beams
    P = s.machine.trolley.mass * s.environment.gravity
    return fe_moving_load(
        result.supported, result.modes, result.rail_line, factor, P, speed, b.damping_ratio if zeta is None else zeta
    )


def write_beam_outputs(result: BeamAnalysis, folder: Path, plots: bool = True) -> dict[str, Any]:
    """Write modal file, VTU files, figures (and ``moving_load.csv``); return the summary."""
    from spreadsim.fem.modalfile import UNITS, write_modal_file
    from spreadsim.results import provenance, write_csv

    t0 = time.perf_counter()
    s = result.scenario
    b = s.machine.beams
    fe = result.fe
    nv = result.mesh.n_nodes
    if not np.allclose(fe.nodes[:nv], result.mesh.points):
        raise SpreadsimError("basis vertex nodes do not match the mesh points")
    disp = result.mode_node_displacements()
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
    data = {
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
    write_modal_file(folder / "beam_modal.npz", data)
    _write_vtu(folder, result, disp[:nv])
    if plots:
        from spreadsim.plot.beam import plot_modes

        plot_modes(folder / "modes.png", fe.nodes[line, 0], disp[line], result.frequencies_hz, result.classes)
    summary = beam_summary(result)
    if result.moving_load is not None:
        ml = result.moving_load
        write_csv(
            folder / "moving_load.csv",
            {"t_s": ml.t, "w_mid_m": ml.w_mid, "w_static_mid_m": ml.w_static_mid},
            fmt="%.18e",
        )
        if plots:
            from spreadsim.plot.beam import plot_moving_load

            plot_moving_load(folder / "moving_load.png", ml.t, ml.w_mid, ml.w_static_mid)
    result.timing["write"] = time.perf_counter() - t0
    summary["timing_s"] = dict(result.timing)
    summary["wall_time_s"] = sum(result.timing.values())  # the phases of timing_s, one after the other
    summary["provenance"] = provenance(s)
    return summary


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


def beam_summary(result: BeamAnalysis) -> dict[str, Any]:
    """Scalars and short lists for ``summary.json``."""
    b = result.scenario.machine.beams
    f = result.frequencies_hz
    n_cmp = min(10, len(f), len(result.cb_supported_hz))
    offset = 6 if b.support == "free_free" else 0
    cb_err = np.abs(result.cb_supported_hz[offset:n_cmp] / f[offset:n_cmp] - 1) if n_cmp > offset else np.zeros(0)
    first = {}
    for name in ("vertical_bending", "lateral_bending", "torsion"):
        hit = [fk for fk, c in zip(f, result.classes) if c == name]
        first[name] = hit[0] if hit else None
    out: dict[str, Any] = {
        "frequencies_hz": [float(x) for x in f],
        "mode_classes": list(result.classes),
        "n_dofs": result.fe.n_dofs,
        "n_elements": result.mesh.n_elements,
        "n_nodes": int(result.fe.nodes.shape[0]),
        "element": "HexS2",
        "support": b.support,
        "tie": b.tie,
        "mesh_volume_relative_error": result.mesh.volume() / (section_properties(b.section).area * b.span) - 1.0,
        "first_frequency_by_class_hz": first,
        "analytic_ss_hz": result.analytic,
        "timoshenko_1d_hz": [float(x) for x in result.beam1d_hz],
        "timoshenko_1d_classes": list(result.extra.get("timoshenko_1d_classes", [])),
        "effective_mass_kg": {
            d: [float(v) for v in result.effective_mass[:, k]] for k, d in enumerate(("x", "y", "z"))
        },
        "beam_mass_kg": beam_steel_mass(b),
        "craig_bampton": {
            "n_boundary_dofs": result.cb.n_boundary,
            "n_fixed_interface_modes": int(len(result.cb.fixed_interface_hz)),
            "reduced_size": int(result.cb.K.shape[0]),
            "frequencies_hz": [float(x) for x in result.cb_supported_hz[: len(f)]],
            "max_relative_error_first_10": float(cb_err.max()) if cb_err.size else None,
        },
        "modal_file": "beam_modal.npz",
        "timing_s": dict(result.timing),
    }
    out["checks"] = beam_checks(out)
    if result.moving_load is not None:
        out["moving_load_daf"] = result.moving_load.daf
        out["moving_load_speed_m_s"] = result.moving_load.speed
        out["moving_load_force_n"] = result.moving_load.force
        out["moving_load_daf_fryba_undamped"] = result.moving_load_fryba_daf
        out["moving_load_damping_ratio"] = b.damping_ratio
    return out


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


def beam_checks(summary: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The beam stage's checks: first frequencies of the 3D FE against the simply supported
    beam formulas, the Craig-Bampton reduction against the full model, the mesh volume."""
    rows = []
    first = summary.get("first_frequency_by_class_hz") or {}
    analytic = summary.get("analytic_ss_hz") or {}
    if summary.get("support") == "simply_supported":
        bending = (
            "3 %: the rail and rack beside the web couple bending and torsion, which the uncoupled formula leaves out "
            "(3D against 1D on this section: lateral -1.3 %, docs/validation.md)"
        )
        for cls, key, label, tol, note in (
            ("vertical_bending", "vertical_bending_1_hz", "first vertical bending", 0.03, bending),
            ("lateral_bending", "lateral_bending_1_hz", "first lateral bending", 0.03, bending),
            (
                "torsion",
                "torsion_1_hz",
                "first torsion",
                0.05,
                "5 %: the RBE3 end ties restrain the flanges' warping partly, which Vlasov's free-warping formula does not "
                "(bare I-beam: -4 %, docs/validation.md)",
            ),
        ):
            rows.append(
                check(
                    "analytic",
                    f"beam {label}: 3D FE against the formula",
                    first.get(cls),
                    analytic.get(key),
                    "simply supported Timoshenko beam / Vlasov torsion (docs/fem.md)",
                    "Hz",
                    tol,
                    note=note,
                )
            )
    cb = summary.get("craig_bampton") or {}
    rows.append(
        check(
            "reduction",
            "Craig-Bampton against the full FE model, first 10 frequencies (largest relative error)",
            cb.get("max_relative_error_first_10"),
            0.0,
            "the full FE model",
            "",
            0.01,
            absolute=True,
            note="1 %: the reduced model stands for the beam in the multibody model; the scenario's "
            "machine.beams.cb_modes aims at 0.5 % (docs/scenario.md)",
        )
    )
    rows.append(
        check(
            "mesh",
            "beam mesh volume against section area × span (relative error)",
            summary.get("mesh_volume_relative_error"),
            0.0,
            "the exact prismatic geometry",
            "",
            1e-6,
            absolute=True,
            note="hexahedra fill a prismatic section exactly: round-off only",
        )
    )
    return rows


def run_stage(scenario: Scenario, folder: Path, options: Any) -> dict[str, Any]:
    """Stage entry point for ``spreadsim run`` (``options.fast``: coarse mesh, fewer modes,
    the values changed in ``fast_changes``)."""
    fast = bool(getattr(options, "fast", False))
    result = analyse_beam(scenario, fast=fast)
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
