"""The beam FE chain of a scenario's cart beam: hexahedral mesh -> assembly -> supports and
ties -> supported modes -> Craig-Bampton reduction of the free beam -> the beam-theory
cross-check and, on request, the moving trolley load. :func:`beam_modes` computes and
writes nothing (``spreadsim.beam_modes``); the beam stage
(:mod:`spreadsim.stages.fem`) writes its files.
"""

from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from spreadsim.deprecation import renamed
from spreadsim.fem import assembly, bc, modal, reduction, timoshenko
from spreadsim.fem.mesh import BeamMeshData, estimate_dofs, mesh_beam
from spreadsim.fem.moving_load import MovingLoadResult, fe_moving_load, fryba_daf
from spreadsim.scenario import BeamMesh, Beams, Scenario, ScenarioError
from spreadsim.section import beam_steel_mass, section_properties, section_rectangles
from spreadsim.summaries import BeamSummary, MovingLoad
from spreadsim.verdicts import Check, check

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "BeamAnalysis",
    "BeamSummary",
    "beam_summary",
    "beam_checks",
    "beam_modes",
    "moving_load_on",
    "estimate_memory",
    "stage_mesh",
    "FAST_N_MODES",
    "FAST_CB_MODES",
]

log = logging.getLogger(__name__)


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
    """Everything the beam stage computed (arrays in SI units; a :class:`~spreadsim.records.Result`).

    ``summary`` (:func:`beam_summary`, made on each access) holds the scalars of
    ``summary.json`` and the checks; ``dataset`` the modes as a table (:meth:`to_xarray`).
    ``beam1d_classes`` are the classes of the 1D Timoshenko beam's modes ``beam1d_hz``;
    ``extra`` is left to the caller.
    """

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
    beam1d_classes: list[str] = field(default_factory=list)

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.modes.frequencies_hz

    @property
    def summary(self) -> BeamSummary:
        """The scalars and short lists of ``summary.json``, with the checks (:func:`beam_summary`)."""
        return beam_summary(self)

    @property
    def checks(self) -> tuple[Check, ...]:
        """The checks: first frequencies against the beam formulas, Craig-Bampton against the full model, mesh volume."""
        return self.summary.checks or ()

    @property
    def dataset(self) -> xr.Dataset:
        """The modes as a table (:meth:`to_xarray`, made on each access)."""
        return self.to_xarray()

    def to_xarray(self) -> xr.Dataset:
        """The supported beam's modes over ``mode`` (1-based): frequency, class, effective
        mass per direction and the Craig-Bampton model's frequency; the 1D Timoshenko
        beam's over ``beam1d_mode``."""
        import xarray as xr

        f = np.asarray(self.frequencies_hz, dtype=float)
        n = len(f)
        cb = np.full(n, np.nan)
        k = min(n, len(self.cb_supported_hz))
        cb[:k] = self.cb_supported_hz[:k]
        ds = xr.Dataset(
            {
                "natural_frequency": (
                    "mode",
                    f,
                    {"units": "Hz", "long_name": "natural frequency of the supported beam"},
                ),
                "mode_class": (
                    "mode",
                    np.array(self.classes, dtype=str),
                    {"units": "1", "long_name": "class of the mode"},
                ),
                "effective_mass": (
                    ("mode", "direction"),
                    np.asarray(self.effective_mass, dtype=float)[:, :3],
                    {"units": "kg", "long_name": "effective mass of the translation along each direction"},
                ),
                "craig_bampton_frequency": (
                    "mode",
                    cb,
                    {"units": "Hz", "long_name": "natural frequency of the Craig-Bampton model on the supports"},
                ),
                "beam1d_frequency": (
                    "beam1d_mode",
                    np.asarray(self.beam1d_hz, dtype=float),
                    {"units": "Hz", "long_name": "natural frequency of the 1D Timoshenko beam"},
                ),
            },
            coords={
                "mode": ("mode", np.arange(1, n + 1), {"units": "1", "long_name": "mode number"}),
                "direction": ("direction", ["x", "y", "z"], {"units": "1", "long_name": "direction"}),
                "beam1d_mode": (
                    "beam1d_mode",
                    np.arange(1, len(self.beam1d_hz) + 1),
                    {"units": "1", "long_name": "mode number of the 1D beam"},
                ),
            },
            attrs={"title": "spreadsim beam FE modes"},
        )
        return ds

    def write(self, folder: str | Path) -> None:
        """Write ``beam_modes.nc`` (:meth:`to_xarray`, CF-1.10) and ``summary.json`` into
        ``folder``. The beam stage writes the modal file, VTU files and figures instead
        (:func:`spreadsim.stages.fem.write_beam_outputs`)."""
        from spreadsim.results import write_netcdf, write_summary

        folder = Path(folder)
        write_netcdf(self.to_xarray(), folder / "beam_modes.nc", command="beam", scenario=self.scenario)
        write_summary(folder, self.summary.to_json())

    def mode_node_displacements(self) -> np.ndarray:
        """(n_basis_nodes, 3, n_modes)."""
        return self.supported.node_displacements(self.modes.shapes)


def beam_modes(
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
    result.beam1d_classes = list(beam1d_classes)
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


# --------------------------------------------------------------------------- summary and checks
def beam_summary(result: BeamAnalysis) -> BeamSummary:
    """Scalars and short lists for ``summary.json``, with the checks (:func:`beam_checks`)."""
    b = result.scenario.machine.beams
    f = result.frequencies_hz
    n_cmp = min(10, len(f), len(result.cb_supported_hz))
    offset = 6 if b.support == "free_free" else 0
    cb_err = np.abs(result.cb_supported_hz[offset:n_cmp] / f[offset:n_cmp] - 1) if n_cmp > offset else np.zeros(0)
    first = {}
    for name in ("vertical_bending", "lateral_bending", "torsion"):
        hit = [fk for fk, c in zip(f, result.classes) if c == name]
        first[name] = hit[0] if hit else None
    ml = result.moving_load
    summary = BeamSummary(
        frequencies_hz=[float(x) for x in f],
        mode_classes=list(result.classes),
        n_dofs=result.fe.n_dofs,
        n_elements=result.mesh.n_elements,
        n_nodes=int(result.fe.nodes.shape[0]),
        element="HexS2",
        support=b.support,
        tie=b.tie,
        mesh_volume_relative_error=result.mesh.volume() / (section_properties(b.section).area * b.span) - 1.0,
        first_frequency_by_class_hz=first,
        analytic_ss_hz=result.analytic,
        timoshenko_1d_hz=[float(x) for x in result.beam1d_hz],
        timoshenko_1d_classes=list(result.beam1d_classes),
        effective_mass_kg={d: [float(v) for v in result.effective_mass[:, k]] for k, d in enumerate(("x", "y", "z"))},
        beam_mass_kg=beam_steel_mass(b),
        craig_bampton={
            "n_boundary_dofs": result.cb.n_boundary,
            "n_fixed_interface_modes": int(len(result.cb.fixed_interface_hz)),
            "reduced_size": int(result.cb.K.shape[0]),
            "frequencies_hz": [float(x) for x in result.cb_supported_hz[: len(f)]],
            "max_relative_error_first_10": float(cb_err.max()) if cb_err.size else None,
        },
        modal_file="beam_modal.npz",
        timing_s=dict(result.timing),
        moving_load=None
        if ml is None
        else MovingLoad(
            moving_load_daf=ml.daf,
            moving_load_speed_m_s=ml.speed,
            moving_load_force_n=ml.force,
            moving_load_daf_fryba_undamped=result.moving_load_fryba_daf,
            moving_load_damping_ratio=b.damping_ratio,
        ),
    )
    summary.checks = tuple(beam_checks(summary))
    return summary


def beam_checks(summary: BeamSummary) -> list[Check]:
    """The beam stage's checks: first frequencies of the 3D FE against the simply supported
    beam formulas, the Craig-Bampton reduction against the full model, the mesh volume."""
    rows = []
    first = summary.first_frequency_by_class_hz or {}
    analytic = summary.analytic_ss_hz or {}
    if summary.support == "simply_supported":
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
                0.07,
                "7 %: the RBE3 end ties restrain the flanges' warping partly, which Vlasov's free-warping formula does not "
                "(bare I-beam: -4 %, docs/validation.md), the more the longer the span (8 m: +1.5 %, 12 m: +4.4 %), and "
                "the --fast mesh's two elements across a flange stiffen it by up to a further 1 % (12 m: +5.2 %)",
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
    cb = summary.craig_bampton or {}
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
            summary.mesh_volume_relative_error,
            0.0,
            "the exact prismatic geometry",
            "",
            1e-6,
            absolute=True,
            note="hexahedra fill a prismatic section exactly: round-off only",
        )
    )
    return rows


#: the old name, for one release
analyse_beam = renamed("spreadsim.fem.beam.analyse_beam", beam_modes)
