"""All-hexahedral, conformal mesh of the cart beam with gmsh (transfinite + recombine + extrude).

The cross-section is the union of the rectangles of :func:`spreadsim.section.section_rectangles`
(bottom flange, web, top flange, guide-rail bar, rack bar). To make the mesh conformal the
rectangles are split on the tensor grid of all their edge coordinates; every grid cell that
lies inside a rectangle becomes one transfinite, recombined quadrilateral patch, and each
grid interval gets one division count, so neighbouring patches share their nodes. The
section is extruded along the beam axis ``x`` with ``elements_along`` layers.

Coordinates: ``x`` along the span (0 at the left support), ``y`` lateral, ``z`` up, origin at
the bottom of the lower flange on the web plane (the convention of :mod:`spreadsim.section`).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from spreadsim.scenario import BeamMesh, Section
from spreadsim.section import Rectangle, section_rectangles

__all__ = ["BeamMeshData", "section_grid", "mesh_beam", "estimate_dofs"]


@dataclass(frozen=True)
class BeamMeshData:
    """A hexahedral beam mesh.

    Attributes
    ----------
    points : (n_nodes, 3) float
        Vertex coordinates [m].
    hexes : (n_elements, 8) int
        Connectivity in VTK/gmsh order (bottom face counter-clockwise, then top face).
    part : (n_elements,) int
        Index into ``part_names`` of the rectangle each hexahedron belongs to.
    part_names : tuple of str
    span : float
        Beam length [m].
    """

    points: np.ndarray
    hexes: np.ndarray
    part: np.ndarray
    part_names: tuple[str, ...]
    span: float
    rectangles: tuple[Rectangle, ...] = field(default=())

    @property
    def n_nodes(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_elements(self) -> int:
        return int(self.hexes.shape[0])

    def volume(self) -> float:
        """Sum of the hexahedron volumes [m^3] (six tetrahedra per hexahedron; exact for planar faces)."""
        p = self.points[self.hexes]  # (e, 8, 3)
        # split each hex into 6 tetrahedra around the diagonal 0-6 (exact for planar faces)
        tets = ((0, 1, 2, 6), (0, 2, 3, 6), (0, 3, 7, 6), (0, 7, 4, 6), (0, 4, 5, 6), (0, 5, 1, 6))
        vol = np.zeros(len(p))
        for a, b, c, d in tets:
            vol += np.einsum("ij,ij->i", np.cross(p[:, b] - p[:, a], p[:, c] - p[:, a]), p[:, d] - p[:, a]) / 6.0
        return float(np.abs(vol).sum())


def _divisions(breaks: np.ndarray, target: float, fixed: dict[int, int]) -> list[int]:
    counts = []
    for i in range(len(breaks) - 1):
        if i in fixed:
            counts.append(fixed[i])
        else:
            counts.append(max(1, int(math.ceil((breaks[i + 1] - breaks[i]) / target - 1e-9))))
    return counts


def section_grid(
    rectangles: Sequence[Rectangle], mesh: BeamMesh
) -> tuple[np.ndarray, np.ndarray, list[int], list[int], dict[tuple[int, int], int]]:
    """Conformal grid of the section: y/z break coordinates, divisions per interval and
    the rectangle index of every occupied grid cell ``(i, j)``.

    The division counts follow the mesh request: the widest rectangle (the flange) is cut
    into about ``flange_elements_width`` elements across, the tallest (the web) into
    ``web_elements_height`` elements, intervals as thin as a plate thickness into
    ``thickness_elements``; other intervals get the flange element size.
    """
    ys = np.unique(np.round([v for r in rectangles for v in (r.y0, r.y1)], 12))
    zs = np.unique(np.round([v for r in rectangles for v in (r.z0, r.z1)], 12))
    width = max(r.y1 - r.y0 for r in rectangles)
    tallest = max(rectangles, key=lambda r: r.z1 - r.z0)
    h_y = width / mesh.flange_elements_width
    h_z = (tallest.z1 - tallest.z0) / mesh.web_elements_height
    thin = min(min(r.y1 - r.y0, r.z1 - r.z0) for r in rectangles)
    fixed_y = {}
    fixed_z = {}
    for i in range(len(ys) - 1):
        d = ys[i + 1] - ys[i]
        if d <= thin * (1 + 1e-9) and d < h_y:
            fixed_y[i] = mesh.thickness_elements
    for j in range(len(zs) - 1):
        d = zs[j + 1] - zs[j]
        if d <= thin * (1 + 1e-9) and d < h_z:
            fixed_z[j] = mesh.thickness_elements
    ny = _divisions(ys, h_y, fixed_y)
    nz = _divisions(zs, h_z, fixed_z)
    cells: dict[tuple[int, int], int] = {}
    for i in range(len(ys) - 1):
        yc = 0.5 * (ys[i] + ys[i + 1])
        for j in range(len(zs) - 1):
            zc = 0.5 * (zs[j] + zs[j + 1])
            for k, r in enumerate(rectangles):
                if r.y0 < yc < r.y1 and r.z0 < zc < r.z1:
                    cells[(i, j)] = k
                    break
    return ys, zs, ny, nz, cells


def estimate_dofs(rectangles: Sequence[Rectangle], mesh: BeamMesh, quadratic: bool = True) -> int:
    """Number of displacement DOFs of the mesh requested, computed without meshing."""
    ys, zs, ny, nz, cells = section_grid(rectangles, mesh)
    yb = np.concatenate([[0], np.cumsum(ny)])
    zb = np.concatenate([[0], np.cumsum(nz)])
    occupied = np.zeros((yb[-1], zb[-1]), dtype=bool)
    for i, j in cells:
        occupied[yb[i] : yb[i + 1], zb[j] : zb[j + 1]] = True
    n_quads = int(occupied.sum())
    verts = np.zeros((yb[-1] + 1, zb[-1] + 1), dtype=bool)
    for a, b in ((0, 0), (1, 0), (0, 1), (1, 1)):
        verts[a : a + occupied.shape[0], b : b + occupied.shape[1]] |= occupied
    n_v = int(verts.sum())
    # section edges: horizontal + vertical edges adjacent to an occupied quad
    eh = np.zeros((yb[-1], zb[-1] + 1), dtype=bool)
    eh[:, :-1] |= occupied
    eh[:, 1:] |= occupied
    ev = np.zeros((yb[-1] + 1, zb[-1]), dtype=bool)
    ev[:-1, :] |= occupied
    ev[1:, :] |= occupied
    n_e = int(eh.sum() + ev.sum())
    nx = mesh.elements_along
    if not quadratic:
        return 3 * n_v * (nx + 1)
    # serendipity hex: vertices, edges in the section planes, edges along x
    nodes = n_v * (nx + 1) + n_e * (nx + 1) + n_v * nx
    del n_quads
    return 3 * nodes


@contextlib.contextmanager
def _gmsh_model(name: str) -> Iterator[Any]:
    """gmsh with an empty model ``name``; initialized here if needed (keeping the caller's
    signal handlers), the model removed and gmsh finalized again on the way out."""
    import gmsh

    initialized_here = not gmsh.isInitialized()
    if initialized_here:
        import signal

        # gmsh resets Ctrl-C (and its library SIGTERM) to "kill the process"; keep the
        # caller's handlers so an interrupt cleans up like anywhere else
        handlers = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
        gmsh.initialize(["-noenv"], readConfigFiles=False, interruptible=False)
        for sig, handler in handlers.items():
            if handler is not None:
                signal.signal(sig, handler)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.Verbosity", 0)
        gmsh.model.add(name)
        yield gmsh
    finally:
        gmsh.model.remove() if gmsh.isInitialized() and gmsh.model.list() else None
        if initialized_here:
            gmsh.finalize()


def _section_surfaces(
    geo: Any, ys: np.ndarray, zs: np.ndarray, ny: list[int], nz: list[int], cells: dict[tuple[int, int], int]
) -> list[tuple[int, int]]:
    """Transfinite, recombined plane surfaces of the occupied grid cells at x = 0, sharing
    their points and lines; ``(surface tag, rectangle index)`` per cell."""
    point: dict[tuple[int, int], int] = {}
    line: dict[tuple[tuple[int, int], tuple[int, int]], int] = {}

    def pt(i: int, j: int) -> int:
        if (i, j) not in point:
            point[(i, j)] = geo.addPoint(0.0, float(ys[i]), float(zs[j]))
        return point[(i, j)]

    def ln(a: tuple[int, int], b: tuple[int, int], n: int) -> int:
        key = (a, b) if a < b else (b, a)
        if key not in line:
            tag = geo.addLine(pt(*key[0]), pt(*key[1]))
            line[key] = tag
            geo.mesh.setTransfiniteCurve(tag, n + 1)
        tag = line[key]
        return tag if key == (a, b) else -tag

    surfaces = []
    for (i, j), k in sorted(cells.items()):
        c = [
            ln((i, j), (i + 1, j), ny[i]),
            ln((i + 1, j), (i + 1, j + 1), nz[j]),
            ln((i + 1, j + 1), (i, j + 1), ny[i]),
            ln((i, j + 1), (i, j), nz[j]),
        ]
        loop = geo.addCurveLoop(c)
        s = geo.addPlaneSurface([loop])
        geo.mesh.setTransfiniteSurface(s)
        geo.mesh.setRecombine(2, s)
        surfaces.append((s, k))
    return surfaces


def _hexahedra(
    gmsh: Any, volumes: list[int], surfaces: list[tuple[int, int]]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Node coordinates, hexahedra (0-based node indices) and the rectangle index of each
    hexahedron of the meshed ``volumes`` (one per section surface)."""
    node_tags, coords, _ = gmsh.model.mesh.getNodes()
    coords = coords.reshape(-1, 3)
    index = np.full(int(node_tags.max()) + 1, -1, dtype=np.int64)
    index[node_tags.astype(np.int64)] = np.arange(len(node_tags))
    hex_list = []
    part_list = []
    for vol, (_, k) in zip(volumes, surfaces):
        types, _, enodes = gmsh.model.mesh.getElements(3, vol)
        for etype, en in zip(types, enodes):
            if etype != 5:
                raise RuntimeError(f"gmsh produced non-hexahedral elements (type {etype})")
            conn = index[en.astype(np.int64)].reshape(-1, 8)
            hex_list.append(conn)
            part_list.append(np.full(len(conn), k, dtype=np.int32))
    return coords, np.concatenate(hex_list), np.concatenate(part_list)


def mesh_beam(
    section: Section,
    span: float,
    mesh: BeamMesh,
    rectangles: Sequence[Rectangle] | None = None,
) -> BeamMeshData:
    """Mesh the beam with gmsh: conformal transfinite quads on the section, extruded in x.

    Parameters
    ----------
    section
        Cross-section dimensions (used when ``rectangles`` is None).
    span
        Beam length [m].
    mesh
        Element counts (``elements_along`` layers along x; see :func:`section_grid`).
    rectangles
        Optional explicit section rectangles (e.g. a bare I-section for verification).

    Returns
    -------
    BeamMeshData
    """
    rects = list(rectangles) if rectangles is not None else section_rectangles(section)
    ys, zs, ny, nz, cells = section_grid(rects, mesh)
    with _gmsh_model("spreadsim_beam") as gmsh:
        geo = gmsh.model.geo
        surfaces = _section_surfaces(geo, ys, zs, ny, nz, cells)
        out = geo.extrude(
            [(2, s) for s, _ in surfaces], span, 0.0, 0.0, numElements=[mesh.elements_along], recombine=True
        )
        geo.synchronize()
        volumes = [tag for dim, tag in out if dim == 3]
        if len(volumes) != len(surfaces):
            raise RuntimeError("gmsh extrusion returned an unexpected number of volumes")
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.removeDuplicateNodes()
        coords, hexes, part = _hexahedra(gmsh, volumes, surfaces)
    # keep only the nodes the hexahedra use, renumbered in their order
    used = np.unique(hexes)
    remap = np.full(len(coords), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return BeamMeshData(
        points=np.ascontiguousarray(coords[used]),
        hexes=remap[hexes],
        part=part,
        part_names=tuple(r.name for r in rects),
        span=float(span),
        rectangles=tuple(rects),
    )
