"""The whole machine at the samples of a multibody run: drawing lines and ParaView cells.

:class:`MachineMotion` places every part of the machine -- the two flexible cart beams,
the cart (its supporting beams and wheels), the trolley with its wheels, the hanger, the
hopper and the concrete in it -- at an output sample of a multibody run
(``timeseries.nc``): the trolley at ``trolley_x/y/z`` turned by its roll, pitch and yaw,
the cart at ``cart_y``/``cart_z``, the beams deformed by their reduced coordinates
(``beam<k>_q`` through the modal file's basis), the hopper at its centroid
``hopper_x/y/z``, turned with the hanger (the line from the suspension point to the
centroid), and the concrete's free surface from the slosh stage's CFD
(:class:`ConcreteSurface`, ``slosh.nc``) in the hopper's frame.

Two uses, no plotting here:

* :meth:`MachineMotion.sketch`: the machine drawing of :mod:`spreadsim.vibration.sketch`
  at a sample, with the small displacements (beam deflection, the trolley's and the
  cart's bounce and tilt on it) multiplied by :attr:`MachineMotion.scale` so that they
  can be seen; travel and sway are drawn true to scale
  (:func:`spreadsim.plot.machine_motion.machine_animation`);
* :meth:`MachineMotion.mesh`: every part as cells of one unstructured mesh, true to scale
  (the beams' hexahedra, trolley and hopper boxes, concrete columns, hanger and
  supporting beams as lines, wheels as vertices), for a ``.vtu`` series.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from spreadsim.scenario import Scenario
from spreadsim.vibration.sketch import Lines, MachineSketch, machine_lines, rigid_displacement

from .flexbody import FlexibleBeam, von_mises
from .shapes import flange_weights

__all__ = ["ConcreteSurface", "MachineMotion", "PART_IDS", "frame_indices", "nice_scale", "concrete_surface"]

#: Part number of each cell of :meth:`MachineMotion.mesh` (cell data ``part``; the paper's
#: numbers where it has one, docs/multibody.md)
PART_IDS = {
    "hopper": 1,
    "trolley": 2,
    "trolley wheels": 3,
    "beam left": 7,
    "beam right": 8,
    "cart (supporting beams)": 9,
    "cart wheels": 10,
    "frame rails": 21,
    "hanger": 30,
    "concrete": 31,
}

#: Largest drawn small displacement as a fraction of the machine's size (cf. plot.machine.DRAWN_FRACTION)
DRAWN_FRACTION = 0.06

_TROLLEY_HEIGHT = 0.3  # height of the trolley box of the drawing (vibration.sketch.machine_lines) [m]


def frame_indices(n: int, max_frames: int = 60) -> np.ndarray:
    """At most ``max_frames`` evenly spread sample indices of ``n`` samples, first and last included."""
    if n <= 0:
        return np.zeros(0, dtype=int)
    return np.unique(np.linspace(0, n - 1, min(n, max_frames)).round().astype(int))


def nice_scale(value: float) -> float:
    """The largest number 1, 2 or 5 × 10^k not above ``value`` (1 for ``value <= 1``)."""
    if not np.isfinite(value) or value <= 1.0:
        return 1.0
    exp = np.floor(np.log10(value))
    for m in (5.0, 2.0, 1.0):
        if m * 10**exp <= value:
            return float(m * 10**exp)
    return float(10**exp)


@dataclass(frozen=True)
class ConcreteSurface:
    """The concrete's free surface in the hopper section from the slosh stage's CFD.

    Attributes
    ----------
    t : (n_t,)
        Times of the field snapshots [s].
    x : (n_x,)
        Column centres across the hopper, from its left wall [m].
    height : (n_t, n_x)
        Surface height above the hopper floor [m].
    loading
        The CFD's loading (``slosh.loading`` of its run): ``"acceleration"`` or
        ``"simulation"`` follow the machine's move; ``"initial_velocity"`` (the paper's
        §7 case) does not.
    """

    t: np.ndarray
    x: np.ndarray
    height: np.ndarray
    loading: str = ""

    @property
    def follows_move(self) -> bool:
        """Whether the CFD run's hopper followed the machine's move (same clock)."""
        return self.loading in ("acceleration", "simulation")

    def describe(self) -> str:
        """One line on what the surface is, for a summary."""
        text = f"CFD free surface of the slosh stage (slosh.nc): {len(self.t)} snapshots, 0 to {self.t[-1]:g} s"
        if self.loading:
            text += f", loading {self.loading}" + ("" if self.follows_move else " (its own excitation, not this move)")
        return text

    def at(self, t: float) -> tuple[np.ndarray, float]:
        """The surface heights (n_x,) [m] of the snapshot nearest to ``t`` (the last one after
        the CFD record) and that snapshot's time [s]."""
        j = int(np.argmin(np.abs(self.t - t)))
        return self.height[j], float(self.t[j])


def concrete_surface(netcdf: str | Path, fill_height: float, summary: str | Path | None = None) -> ConcreteSurface:
    """The free surface of the slosh stage's ``slosh.nc`` (``eta_profile``, elevation above the
    rest level ``fill_height`` [m]); the loading from its ``summary.json`` if given."""
    with xr.open_dataset(netcdf, engine="h5netcdf") as ds:
        t = np.asarray(ds["t_field"].values, dtype=float)
        x = np.asarray(ds["x"].values, dtype=float)
        eta = np.asarray(ds["eta_profile"].values, dtype=float)
    loading = ""
    if summary is not None:
        loading = str(json.loads(Path(summary).read_text(encoding="utf-8")).get("loading", ""))
    return ConcreteSurface(t=t, x=x, height=fill_height + eta, loading=loading)


def _rotation_to(d: np.ndarray) -> np.ndarray:
    """Rotation matrix turning ``-Z`` onto the direction of ``d`` (the hanger's)."""
    a = np.array([0.0, 0.0, -1.0])
    b = np.asarray(d, dtype=float) / np.linalg.norm(d)
    v = np.cross(a, b)
    c = float(a @ b)
    s = float(np.linalg.norm(v))
    if s < 1e-14:
        return np.eye(3)
    k = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + k + k @ k * ((1.0 - c) / s**2)


def _small_rotation(angles: np.ndarray) -> np.ndarray:
    """Rotation matrix of the roll, pitch, yaw angles ``(rx, ry, rz)`` (X then Y then Z, fixed axes)."""
    rx, ry, rz = (float(a) for a in angles)
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    rot_x = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    rot_y = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rot_z = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rot_z @ rot_y @ rot_x


def _box_corners(centre: np.ndarray, size: tuple[float, float, float]) -> np.ndarray:
    """The 8 corners (VTK hexahedron order) of a box about ``centre``."""
    hx, hy, hz = (0.5 * s for s in size)
    unit = np.array(
        [[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1], [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]],
        dtype=float,
    )
    return np.asarray(centre, dtype=float) + unit * [hx, hy, hz]


class _MeshCells:
    """Points and cell blocks of one unstructured mesh, gathered part by part
    (:meth:`MachineMotion.mesh`): each part's point indices are offset past the points
    added before it."""

    def __init__(self) -> None:
        self.points: list[np.ndarray] = []
        self.elastic: list[np.ndarray] = []
        self.blocks: dict[str, list[tuple[np.ndarray, int, np.ndarray | None]]] = {
            "hexahedron": [],
            "line": [],
            "vertex": [],
        }
        self.n_pts = 0

    def add(
        self,
        pts: np.ndarray,
        kind: str,
        conn: np.ndarray,
        part: str,
        vm: np.ndarray | None = None,
        u: np.ndarray | None = None,
    ) -> None:
        """Cells of ``kind`` with connectivity ``conn`` (indices into ``pts``) on ``part``;
        ``vm``: their von Mises stress [Pa] (None: NaN), ``u``: the points' elastic
        displacement [m] (None: 0)."""
        self.points.append(np.asarray(pts, dtype=float))
        self.elastic.append(np.zeros_like(pts) if u is None else u)
        self.blocks[kind].append((np.asarray(conn, dtype=np.int64) + self.n_pts, PART_IDS[part], vm))
        self.n_pts += len(pts)

    def arrays(
        self,
    ) -> tuple[np.ndarray, list[tuple[str, np.ndarray]], dict[str, list[np.ndarray]], dict[str, np.ndarray]]:
        """Points, cell blocks (the kinds in use), cell data and point data for :class:`meshio.Mesh`."""
        cells, cell_data = [], {"part": [], "von_mises": []}
        for kind, items in self.blocks.items():
            if not items:
                continue
            cells.append((kind, np.vstack([c for c, _, _ in items])))
            cell_data["part"].append(np.concatenate([np.full(len(c), pid, dtype=np.int32) for c, pid, _ in items]))
            cell_data["von_mises"].append(
                np.concatenate([vm if vm is not None else np.full(len(c), np.nan) for c, _, vm in items])
            )
        return np.vstack(self.points), cells, cell_data, {"elastic_displacement": np.vstack(self.elastic)}


class MachineMotion:
    """The machine's parts at the samples of a multibody run.

    Parameters
    ----------
    scenario
        The scenario of the run (machine dimensions).
    ds
        The run's ``timeseries.nc`` dataset.
    flex
        The two flexible beams of the run (None: rigid beams, drawn undeformed).
    surface
        The concrete's free surface from the CFD (None: the hopper is drawn empty).
    max_frames
        Largest number of samples in :attr:`frames`.
    """

    def __init__(
        self,
        scenario: Scenario,
        ds: xr.Dataset,
        flex: list[FlexibleBeam] | None = None,
        surface: ConcreteSurface | None = None,
        max_frames: int = 60,
    ) -> None:
        self.scenario = scenario
        self.ds = ds
        self.flex = list(flex or [])
        self.surface = surface
        mach = scenario.machine
        self.t = np.asarray(ds["t"].values, dtype=float)
        self.frames = frame_indices(len(self.t), max_frames)
        self.y0 = float(scenario.initial.y)
        self.h = float(mach.trolley.suspension_offset)
        self.hopper_length = float(mach.hopper.length)
        geo = mach.hopper.geometry
        self.hopper_size = (float(geo.width), float(geo.depth), float(geo.height))
        self.fill_height = float(geo.fill_height)
        gauge = float(mach.beams.gauge)
        #: world position of each beam's mesh (the model's frame: rail top at Z = 0)
        self.beam_offset = [
            np.array([0.0, self.y0 + (-0.5 if k == 0 else 0.5) * gauge - fb.rail_y, -fb.rail_z])
            for k, fb in enumerate(self.flex)
        ]
        self.depth = max((fb.rail_z - float(fb.nodes[:, 2].min()) for fb in self.flex), default=None)
        self._var = {
            name: np.asarray(ds[name].values, dtype=float)
            for name in (
                "trolley_x",
                "trolley_y",
                "trolley_z",
                "trolley_roll",
                "trolley_pitch",
                "trolley_yaw",
                "cart_y",
                "cart_z",
                "hopper_x",
                "hopper_y",
                "hopper_z",
            )
            if name in ds
        }
        lines, _ = machine_lines(scenario, float(self._var["trolley_x"][0]), self.y0, self.depth)
        self._weights = {
            side: [flange_weights(fb.nodes + off, fb.node_mass, p) for p in lines[side]]
            for side, fb, off in zip(("beam left", "beam right"), self.flex, self.beam_offset)
        }
        self.scale = self._scale(lines)

    # ------------------------------------------------------------------ samples
    def _get(self, name: str, i: int) -> float:
        v = self._var.get(name)
        return float(v[i]) if v is not None else 0.0

    def elastic(self, k: int, i: int) -> np.ndarray:
        """Deformation (n, 3) of beam ``k``'s mesh vertices at sample ``i`` [m] (beam frame)."""
        fb = self.flex[k]
        return (fb.mode_basis @ np.asarray(self.ds[f"beam{k}_q"].values[i], dtype=float)).reshape(-1, 3)

    def trolley(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Trolley centroid position [m] and roll, pitch, yaw [rad] at sample ``i``."""
        pos = np.array([self._get("trolley_x", i), self._get("trolley_y", i), self._get("trolley_z", i)])
        return pos, np.array([self._get("trolley_roll", i), self._get("trolley_pitch", i), self._get("trolley_yaw", i)])

    def hopper(self, i: int) -> np.ndarray:
        """Hopper centroid [m] at sample ``i`` (hung straight under the trolley if not recorded)."""
        if "hopper_x" not in self._var:
            pos, _ = self.trolley(i)
            return pos - [0.0, 0.0, self.h + self.hopper_length]
        return np.array([self._get("hopper_x", i), self._get("hopper_y", i), self._get("hopper_z", i)])

    def sway_angle(self, i: int) -> float:
        """Sway angle of the hanger in the XZ plane at sample ``i`` [rad], positive with the
        hopper ahead (+X) of its suspension point (the sign of ``theta_x``)."""
        pos, rot = self.trolley(i)
        d = self.hopper(i) - (pos + _small_rotation(rot) @ [0.0, 0.0, -self.h])
        return float(np.arctan2(d[0], -d[2]))

    def concrete_at(self, i: int) -> tuple[np.ndarray, float] | None:
        """Surface heights and the CFD time drawn at sample ``i`` (None without a surface)."""
        return None if self.surface is None else self.surface.at(float(self.t[i]))

    def largest_small_displacement(self) -> float:
        """Largest displacement that the drawing scales over :attr:`frames` [m]: beam
        deformation at the drawing vertices, the trolley's and the cart's bounce."""
        largest = 0.0
        for i in self.frames:
            for k, side in enumerate(("beam left", "beam right")[: len(self.flex)]):
                u = self.elastic(k, int(i))
                largest = max(largest, max(float(np.linalg.norm(w @ u, axis=1).max()) for w in self._weights[side]))
            largest = max(largest, abs(self._get("trolley_z", int(i))), abs(self._get("cart_z", int(i))))
        return largest

    def _scale(self, lines: Lines) -> float:
        pts = np.vstack([p for polys in lines.values() for p in polys])
        size = float(np.max(pts.max(axis=0) - pts.min(axis=0)))
        largest = self.largest_small_displacement()
        return nice_scale(DRAWN_FRACTION * size / largest) if largest > 0 else 1.0

    # ------------------------------------------------------------------ drawing
    def sketch(self, i: int, scale: float | None = None) -> MachineSketch:
        """The machine drawing at sample ``i``: travel, cart travel and hopper sway true to
        scale, the beams' deformation and the trolley's and cart's bounce and tilt
        multiplied by ``scale`` (default :attr:`scale`); the concrete surface (if any) is
        part ``"concrete"``: one polyline over the hopper's front face (Y = -depth/2)."""
        s = self.scale if scale is None else float(scale)
        pos, rot = self.trolley(i)
        lines, anchors = machine_lines(self.scenario, float(pos[0]), self.y0, self.depth)
        u_cart = np.array([0.0, self._get("cart_y", i) - self.y0, s * self._get("cart_z", i)])
        c = np.array([pos[0], self.y0, 0.0])  # the drawing's trolley reference (machine_lines)
        cart_y = self._get("cart_y", i)
        u_t = np.array([0.0, cart_y - self.y0 + s * (pos[1] - cart_y), s * pos[2]])  # cart travel + scaled offset on it
        th_t = s * rot
        out: Lines = {}
        for part, polys in lines.items():
            if part in ("trolley", "trolley wheels"):
                out[part] = tuple(p + rigid_displacement(p, u_t, th_t, c) for p in polys)
            elif part in ("cart (supporting beams)", "cart wheels"):
                out[part] = tuple(p + u_cart for p in polys)
            elif part in ("beam left", "beam right"):
                k = ("beam left", "beam right").index(part)
                if k < len(self.flex):
                    u = self.elastic(k, i)
                    out[part] = tuple(p + u_cart + s * (w @ u) for p, w in zip(polys, self._weights[part]))
                else:
                    out[part] = tuple(p + u_cart for p in polys)
            elif part in ("hanger", "hopper"):
                continue
            else:
                out[part] = polys
        suspension, centre, rot_h = self._hopper_pose(i, c + u_t, th_t)
        hopper0 = c - [0.0, 0.0, self.h + self.hopper_length]
        out["hopper"] = tuple(centre + (p - hopper0) @ rot_h.T for p in lines["hopper"])
        top = centre + rot_h @ [0.0, 0.0, 0.5 * self.hopper_size[2]]
        out["hanger"] = (np.vstack([suspension, top]),)
        concrete = self.concrete_outline(i, centre, rot_h)
        if concrete is not None:
            out["concrete"] = (concrete,)

        def still(shape: np.ndarray) -> Lines:  # the lines are already where they are at sample i
            return {part: tuple(np.zeros_like(p) for p in polys) for part, polys in out.items()}

        return MachineSketch(lines=out, anchors=anchors, displacement=still, title=f"t = {self.t[i]:.2f} s")

    def _hopper_pose(
        self, i: int, trolley: np.ndarray, angles: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Suspension point, hopper centroid and hopper rotation for a trolley (drawn) at
        ``trolley`` turned by ``angles``: the hanger vector of the run from there."""
        pos, rot = self.trolley(i)
        hanger = self.hopper(i) - (pos + _small_rotation(rot) @ [0.0, 0.0, -self.h])
        suspension = trolley + _small_rotation(angles) @ [0.0, 0.0, -self.h]
        return suspension, suspension + hanger, _rotation_to(hanger)

    def concrete_outline(
        self, i: int, centre: np.ndarray, rot: np.ndarray, y_local: float | None = None
    ) -> np.ndarray | None:
        """Closed outline (n, 3) of the concrete on the hopper face at ``y_local`` (default
        the front face, ``-depth/2``) for the hopper at ``centre`` turned by ``rot``: floor
        corners and the free surface of the CFD snapshot nearest to sample ``i``."""
        got = self.concrete_at(i)
        if got is None:
            return None
        heights, _ = got
        w, d, hgt = self.hopper_size
        y = -0.5 * d if y_local is None else y_local
        xs = np.concatenate([[0.0], self.surface.x, [w]]) - 0.5 * w  # type: ignore[union-attr]
        zs = np.concatenate([[heights[0]], heights, [heights[-1]]]) - 0.5 * hgt
        local = np.vstack(
            [
                [[-0.5 * w, y, -0.5 * hgt], [0.5 * w, y, -0.5 * hgt]],
                np.column_stack([xs, np.full_like(xs, y), zs])[::-1],
                [[-0.5 * w, y, -0.5 * hgt]],
            ]
        )
        return centre + local @ rot.T

    # ------------------------------------------------------------------ ParaView
    def mesh(
        self, i: int
    ) -> tuple[np.ndarray, list[tuple[str, np.ndarray]], dict[str, list[np.ndarray]], dict[str, np.ndarray]]:
        """Every part at sample ``i`` as one unstructured mesh, true to scale.

        Returns
        -------
        points, cells, cell_data, point_data
            For :class:`meshio.Mesh`: cell blocks ``hexahedron`` (beams, trolley,
            hopper, concrete columns), ``line`` (hanger, supporting beams of the cart,
            frame rails) and ``vertex`` (trolley and cart wheels); cell data ``part``
            (:data:`PART_IDS`) and ``von_mises`` [Pa] (the beams' element-centroid
            stress; NaN on the other parts); point data ``elastic_displacement`` [m]
            (the beams' deformation, 0 elsewhere: ParaView's *Warp By Vector* with a
            scale factor exaggerates it).
        """
        cells = _MeshCells()
        u_cart = np.array([0.0, self._get("cart_y", i) - self.y0, self._get("cart_z", i)])
        self._mesh_beams(cells, i, u_cart)
        pos, rot = self.trolley(i)
        self._mesh_trolley(cells, pos, rot)
        self._mesh_hopper(cells, i, pos, rot)
        self._mesh_cart_and_frame(cells, u_cart)
        return cells.arrays()

    def _mesh_beams(self, cells: _MeshCells, i: int, u_cart: np.ndarray) -> None:
        """The flexible beams' hexahedra at sample ``i``, carried by the cart's travel
        ``u_cart``, deformed, with their element stress."""
        for k, fb in enumerate(self.flex):
            u = self.elastic(k, i)
            q = np.asarray(self.ds[f"beam{k}_q"].values[i], dtype=float)
            cells.add(
                fb.nodes + self.beam_offset[k] + u_cart + u,
                "hexahedron",
                fb.elements,
                ("beam left", "beam right")[k],
                von_mises(fb.cb_stress @ q),
                u,
            )

    def _mesh_trolley(self, cells: _MeshCells, pos: np.ndarray, rot: np.ndarray) -> None:
        """The trolley's box and its four wheels at centroid ``pos`` turned by ``rot``."""
        mach = self.scenario.machine
        a, gauge = self.scenario.multibody.wheelbase, mach.beams.gauge
        r_t = _small_rotation(rot)
        box = _box_corners(np.zeros(3) + [0.0, 0.0, 0.5 * _TROLLEY_HEIGHT], (a, gauge, _TROLLEY_HEIGHT))
        cells.add(pos + box @ r_t.T, "hexahedron", np.arange(8)[None, :], "trolley")
        wheels = np.array([[sx * a / 2, sy * gauge / 2, 0.0] for sx in (-1, 1) for sy in (-1, 1)])
        cells.add(pos + wheels @ r_t.T, "vertex", np.arange(4)[:, None], "trolley wheels")

    def _mesh_hopper(self, cells: _MeshCells, i: int, pos: np.ndarray, rot: np.ndarray) -> None:
        """The hopper's box and the hanger line under the trolley at ``pos`` turned by
        ``rot``, and the concrete in the hopper at sample ``i`` (one hexahedron per column
        of the CFD's surface, front face to back face)."""
        suspension, centre, r_h = self._hopper_pose(i, pos, rot)
        w, d, hgt = self.hopper_size
        cells.add(
            centre + _box_corners(np.zeros(3), (w, d, hgt)) @ r_h.T, "hexahedron", np.arange(8)[None, :], "hopper"
        )
        cells.add(np.vstack([suspension, centre + r_h @ [0.0, 0.0, 0.5 * hgt]]), "line", np.array([[0, 1]]), "hanger")
        got = self.concrete_at(i)
        if got is not None:
            heights, _ = got
            x_faces = np.concatenate([[0.0], 0.5 * (self.surface.x[1:] + self.surface.x[:-1]), [w]])  # type: ignore[union-attr]
            z_faces = np.interp(x_faces, self.surface.x, heights)  # type: ignore[union-attr]
            n = len(x_faces)
            local = []
            for y in (-0.5 * d, 0.5 * d):
                local.append(np.column_stack([x_faces - 0.5 * w, np.full(n, y), np.full(n, -0.5 * hgt)]))
                local.append(np.column_stack([x_faces - 0.5 * w, np.full(n, y), z_faces - 0.5 * hgt]))
            pts = np.vstack(local)  # bottom front, top front, bottom back, top back; n each
            j = np.arange(n - 1)
            conn = np.column_stack([j, j + 1, 2 * n + j + 1, 2 * n + j, n + j, n + j + 1, 3 * n + j + 1, 3 * n + j])
            cells.add(centre + pts @ r_h.T, "hexahedron", conn, "concrete")

    def _mesh_cart_and_frame(self, cells: _MeshCells, u_cart: np.ndarray) -> None:
        """The cart's supporting beams and wheels, moved by ``u_cart``, and the frame rails
        below them (lines and vertices under the cart beams' ends)."""
        mach = self.scenario.machine
        gauge = mach.beams.gauge
        span = mach.beams.span
        depth = self.depth if self.depth is not None else mach.beams.section.height + mach.beams.section.rail_height
        reach = 0.5 * gauge + 0.4
        yc = self.y0 + u_cart[1]
        cart = np.array([[x, yc + s * reach, -depth + u_cart[2]] for x in (0.0, span) for s in (-1, 1)])
        cells.add(cart, "line", np.array([[0, 1], [2, 3]]), "cart (supporting beams)")
        cart_wheels = np.array(
            [[x, yc + s * 0.5 * gauge, -depth - 0.1 + u_cart[2]] for x in (0.0, span) for s in (-1, 1)]
        )
        cells.add(cart_wheels, "vertex", np.arange(4)[:, None], "cart wheels")
        rails = 0.5 * gauge + 1.0
        frame = np.array([[x, self.y0 + s * rails, -depth - 0.2] for x in (0.0, span) for s in (-1, 1)])
        cells.add(frame, "line", np.array([[0, 1], [2, 3]]), "frame rails")
