"""Geometry and structured mesh of the hopper's 2D cross-section (XZ plane).

The section is meshed as a stack of blockMesh blocks, one per horizontal layer
between the levels ``0 < [funnel_height] < fill_height < height``: every layer has
the same ``cells_x`` cells across, so cells form columns from the floor to the open
top, and the rest level lies on cell faces (``setFields`` then fills the concrete
exactly). In the funnel shape the lowest layer is a trapezoid whose sloped sides run
from the outlet gates to the vertical walls; its columns are skewed strips with
horizontal top and bottom faces, so a column sum of the phase fraction times the
layer thickness is still the height of the concrete in that strip.

**Cell order of the funnel mesh.** The fvc::reconstruct of the Debian OpenFOAM v1912
package (``U = HbyA + rAU reconstruct(...)`` in interFoam, ``U = reconstruct(phi)`` in
potentialFoam) returns wrong cell vectors in every cell with an *odd* cell index whose
reconstruction tensor ``sum(n Sf)`` has an off-diagonal (x, z) part, i.e. in every
skewed cell at an odd index; cells at even indices and axis-aligned cells are exact
(measured on a plain parallelogram block: the odd cells wrong by up to 7.5x the velocity,
the even ones to 1e-15; see docs/slosh.md). In the funnel that made the sloped layer
unstable from rest. :attr:`ColumnMesh.cell_order` therefore renumbers the funnel mesh
(``renumberMesh``, method ``manual``) so that every skewed cell of the trapezoid layer
sits at an even index, interleaved with the axis-aligned cells of the rectangular
layers at the odd ones; fields read back are mapped to the structured (blockMesh)
order with :meth:`ColumnMesh.to_structured`.

OpenFOAM coordinates are the hopper frame: x across the width (travel direction X),
z up, y the one-cell thickness direction (``empty`` patches, 2D).

**3D box.** With ``depth`` set, the same layers are extruded over the hopper depth in
``cells_y`` cells (walls ``frontWall`` at y = 0 and ``backWall`` at y = depth instead of
the ``empty`` patches); rectangular section only. Structured cells then run x fastest,
then y, then z (blockMesh order); :meth:`ColumnMesh.mid_depth` cuts the y row at mid-depth
out of a field, which is a 2D section field for everything written for the 2D mesh.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

__all__ = ["HopperSection", "ColumnMesh"]


@dataclass(frozen=True)
class HopperSection:
    """Inner cross-section of the hopper in the XZ plane [m].

    Parameters
    ----------
    width
        Inner width along X.
    height
        Wall height (the open top is at ``z = height``).
    fill_height
        Concrete level at rest.
    shape
        ``"rectangular"`` or ``"funnel"`` (sloped lower walls down to the outlet).
    outlet_width, funnel_height
        Funnel outlet width at ``z = 0`` and height of the sloped walls (funnel only).
    """

    width: float
    height: float
    fill_height: float
    shape: str = "rectangular"
    outlet_width: float = 0.0
    funnel_height: float = 0.0

    @classmethod
    def from_geometry(cls, geo: Any) -> HopperSection:
        """The section of a scenario's hopper (``machine.hopper.geometry``; the funnel's
        outlet and funnel height only for a funnel)."""
        funnel = geo.shape == "funnel"
        return cls(
            width=geo.width,
            height=geo.height,
            fill_height=geo.fill_height,
            shape=geo.shape,
            outlet_width=geo.outlet_width if funnel else 0.0,
            funnel_height=geo.funnel_height if funnel else 0.0,
        )

    def __post_init__(self) -> None:
        if self.shape not in ("rectangular", "funnel"):
            raise ValueError(f"shape must be 'rectangular' or 'funnel', got {self.shape!r}")
        if not 0.0 < self.fill_height < self.height:
            raise ValueError("fill_height must lie between 0 and height")
        if self.shape == "funnel":
            if not 0.0 < self.outlet_width < self.width:
                raise ValueError("outlet_width must lie between 0 and width")
            if not 0.0 < self.funnel_height < self.height:
                raise ValueError("funnel_height must lie between 0 and height")
            if abs(self.funnel_height - self.fill_height) < 1e-9:
                raise ValueError("fill_height must differ from funnel_height")

    @property
    def is_funnel(self) -> bool:
        return self.shape == "funnel"

    def x_bounds(self, z: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Left and right wall positions ``x_l(z), x_r(z)`` at height ``z``."""
        z = np.asarray(z, dtype=float)
        if not self.is_funnel:
            return np.zeros_like(z), np.full_like(z, self.width)
        s = np.clip(z / self.funnel_height, 0.0, 1.0)
        half = 0.5 * self.outlet_width + s * 0.5 * (self.width - self.outlet_width)
        return 0.5 * self.width - half, 0.5 * self.width + half

    def area_below(self, z: float) -> float:
        """Cross-section area below level ``z`` [m^2]."""
        zz = np.linspace(0.0, z, 2001)
        xl, xr = self.x_bounds(zz)
        return float(np.trapezoid(xr - xl, zz))

    @property
    def levels(self) -> tuple[float, ...]:
        """Block levels from the floor to the top."""
        pts = {0.0, self.fill_height, self.height}
        if self.is_funnel:
            pts.add(self.funnel_height)
        return tuple(sorted(pts))


@dataclass(frozen=True)
class ColumnMesh:
    """Structured column mesh of a :class:`HopperSection` (``cells_x`` × ``cells_z``).

    Parameters
    ----------
    section
        The cross-section.
    cells_x, cells_z
        Cells across the width and over the wall height.
    depth
        ``None``: 2D section (one cell thick, ``empty`` front and back). A length [m]:
        3D box of this depth along Y with ``cells_y`` cells and walls front and back.
    cells_y
        Cells over the depth (3D only).
    """

    section: HopperSection
    cells_x: int
    cells_z: int
    depth: float | None = None
    cells_y: int = 1

    def __post_init__(self) -> None:
        if self.cells_x < 2 or self.cells_z < len(self.section.levels) - 1:
            raise ValueError("too few cells for the section")
        if self.depth is not None:
            if self.section.is_funnel:
                raise ValueError("the 3D box is rectangular only: the funnel runs as a 2D section")
            if not self.depth > 0.0 or self.cells_y < 2:
                raise ValueError("a 3D box needs depth > 0 and at least 2 cells over the depth")
        elif self.cells_y != 1:
            raise ValueError("cells_y > 1 needs a depth (3D box)")
        if self.section.is_funnel and 2 * self.n_sloped_cells > self.n_cells:
            raise ValueError(
                f"the funnel layer holds {self.n_sloped_cells} of {self.n_cells} cells: at most half of the cells can be "
                "skewed (the funnel mesh interleaves them with axis-aligned cells, see docs/slosh.md); "
                "lower the funnel height relative to the wall height"
            )

    @property
    def n_sloped_cells(self) -> int:
        """Cells of the sloped (trapezoid) layer: the lowest rows of a funnel, 0 otherwise."""
        if not self.section.is_funnel:
            return 0
        upper = self.section.levels[1:]
        rows = sum(n for n, z in zip(self.layer_cells, upper) if z <= self.section.funnel_height + 1e-12)
        return self.cells_x * rows

    @cached_property
    def cell_order(self) -> np.ndarray | None:
        """OpenFOAM cell order as structured indices (``renumberMesh`` manual map), ``None``: blockMesh order.

        Entry ``n`` is the structured (blockMesh) index of OpenFOAM cell ``n``: the skewed
        cells of the funnel layer at the even indices 0, 2, 4, ..., each followed by an
        axis-aligned cell of the rectangular layers, the remaining axis-aligned cells after.
        """
        n_s = self.n_sloped_cells
        if n_s == 0:
            return None
        order = np.empty(self.n_cells, dtype=int)
        order[0 : 2 * n_s : 2] = np.arange(n_s)
        order[1 : 2 * n_s : 2] = np.arange(n_s, 2 * n_s)
        order[2 * n_s :] = np.arange(2 * n_s, self.n_cells)
        return order

    def to_structured(self, values: np.ndarray) -> np.ndarray:
        """Cell values (last axis) from OpenFOAM order to the structured order (row by row)."""
        v = np.asarray(values)
        if self.cell_order is None:
            return v
        out = np.empty_like(v)
        out[..., self.cell_order] = v
        return out

    @property
    def is_3d(self) -> bool:
        """True for the 3D box (walls front and back), False for the one-cell 2D section."""
        return self.depth is not None

    @property
    def thickness(self) -> float:
        """Extent of the mesh along y [m]: one cell width (2D) or the depth (3D box)."""
        return self.depth if self.depth is not None else self.section.width / self.cells_x

    @property
    def y_faces(self) -> np.ndarray:
        """y of the cell faces normal to y (``cells_y + 1``) [m]."""
        return np.linspace(0.0, self.thickness, self.cells_y + 1)

    @property
    def y_centres(self) -> np.ndarray:
        """y of the cell-centre rows (``cells_y``) [m]."""
        yf = self.y_faces
        return 0.5 * (yf[1:] + yf[:-1])

    @property
    def mid_row(self) -> int:
        """Index of the y row at mid-depth (the lower of the two middle rows for even ``cells_y``)."""
        return (self.cells_y - 1) // 2

    def row_of(self, y: float) -> int:
        """Index of the y row whose centre is nearest to ``y``."""
        return int(np.argmin(np.abs(self.y_centres - y)))

    def mid_depth(self, values: np.ndarray) -> np.ndarray:
        """The mid-depth y row of cell values (last axis, structured order) as a 2D-section field.

        The 2D mesh is returned as it is; for the 3D box the result has ``cells_x * cells_z``
        entries on the last axis, row by row like a 2D section.
        """
        v = np.asarray(values)
        if not self.is_3d:
            return v
        v = v.reshape(*v.shape[:-1], self.cells_z, self.cells_y, self.cells_x)[..., self.mid_row, :]
        return v.reshape(*v.shape[:-2], self.cells_z * self.cells_x)

    @cached_property
    def layer_cells(self) -> tuple[int, ...]:
        """Cells over the height of each block layer (about uniform spacing)."""
        lv = np.array(self.section.levels)
        h = np.diff(lv)
        raw = h / lv[-1] * self.cells_z
        n = np.maximum(1, np.round(raw).astype(int))
        while n.sum() > self.cells_z:
            j = int(np.argmax(n - raw))
            n[j] -= 1
        while n.sum() < self.cells_z:
            j = int(np.argmax(raw - n))
            n[j] += 1
        return tuple(int(v) for v in n)

    @cached_property
    def z_faces(self) -> np.ndarray:
        """Heights of the horizontal cell faces, floor to top (``cells_z + 1``)."""
        lv = self.section.levels
        parts = [np.linspace(lv[j], lv[j + 1], n + 1)[:-1] for j, n in enumerate(self.layer_cells)]
        return np.concatenate([*parts, [lv[-1]]])

    @property
    def dz(self) -> np.ndarray:
        """Cell heights per row (``cells_z``,)."""
        return np.diff(self.z_faces)

    @property
    def z_centres(self) -> np.ndarray:
        return 0.5 * (self.z_faces[1:] + self.z_faces[:-1])

    @property
    def n_cells(self) -> int:
        return self.cells_x * self.cells_y * self.cells_z

    def cell_index(self, i: int | np.ndarray, k: int | np.ndarray, j: int | np.ndarray = 0) -> np.ndarray:
        """Structured (blockMesh-order) cell index of column ``i``, row ``k`` (height), y row ``j``."""
        return np.asarray(i) + self.cells_x * (np.asarray(j) + self.cells_y * np.asarray(k))

    def column_x(self, z: float | np.ndarray) -> np.ndarray:
        """x of the column centre lines at height(s) ``z``: shape ``(..., cells_x)``."""
        xl, xr = self.section.x_bounds(np.asarray(z, dtype=float))
        frac = (np.arange(self.cells_x) + 0.5) / self.cells_x
        return xl[..., None] + frac * (xr - xl)[..., None]

    @cached_property
    def cell_centres(self) -> np.ndarray:
        """Approximate cell centres (n_cells, 3) in structured order (x, y, z)."""
        zc = self.z_centres
        nx, ny, nz = self.cells_x, self.cells_y, self.cells_z
        xc = self.column_x(zc)  # (nz, nx)
        out = np.empty((nz, ny, nx, 3))
        out[..., 0] = xc[:, None, :]
        out[..., 1] = self.y_centres[None, :, None]
        out[..., 2] = zc[:, None, None]
        return out.reshape(self.n_cells, 3)

    def column_heights(self, alpha: np.ndarray) -> np.ndarray:
        """Concrete height in every column from cell phase fractions.

        Parameters
        ----------
        alpha
            Phase fraction, shape ``(..., cells_x * cells_z)`` of a 2D section in structured
            order (:meth:`to_structured`; for the 3D box a y row, e.g. :meth:`mid_depth`).

        Returns
        -------
        numpy.ndarray
            ``sum_k alpha[i, k] * dz[k]``, shape ``(..., cells_x)`` [m].
        """
        a = np.asarray(alpha, dtype=float)
        a = a.reshape(*a.shape[:-1], self.cells_z, self.cells_x)
        return np.einsum("...ki,k->...i", a, self.dz)

    def column_of(self, x: float, z: float | None = None) -> int:
        """Index of the column whose centre line is nearest to ``x`` (at height ``z``)."""
        zz = self.section.fill_height if z is None else z
        return int(np.argmin(np.abs(self.column_x(zz) - x)))

    def block_mesh_dict(self) -> dict:
        """The ``blockMeshDict`` entries (vertices, blocks, boundary) as Python data."""
        sec = self.section
        t = self.thickness
        lv = sec.levels
        vertices: list[list[float]] = []
        for z in lv:
            xl, xr = (float(v) for v in sec.x_bounds(z))
            vertices += [[xl, 0.0, z], [xr, 0.0, z], [xr, t, z], [xl, t, z]]
        blocks: list = []
        faces: dict[str, list[list[int]]] = {
            "leftWall": [],
            "rightWall": [],
            "leftSlope": [],
            "rightSlope": [],
            "bottom": [],
            "frontWall": [],
            "backWall": [],
            "atmosphere": [],
            "frontAndBack": [],
        }
        for j, nz in enumerate(self.layer_cells):
            a, b, c, d = (4 * j + m for m in range(4))
            A, B, C, D = (4 * (j + 1) + m for m in range(4))
            blocks += ["hex", [a, b, c, d, A, B, C, D], [self.cells_x, self.cells_y, nz], "simpleGrading", [1, 1, 1]]
            sloped = sec.is_funnel and lv[j + 1] <= sec.funnel_height + 1e-12
            faces["leftSlope" if sloped else "leftWall"].append([a, A, D, d])
            faces["rightSlope" if sloped else "rightWall"].append([b, c, C, B])
            if self.is_3d:
                faces["frontWall"].append([a, b, B, A])
                faces["backWall"].append([d, D, C, c])
            else:
                faces["frontAndBack"] += [[a, b, B, A], [d, D, C, c]]
            if j == 0:
                faces["bottom"].append([a, d, c, b])
            if j == len(self.layer_cells) - 1:
                faces["atmosphere"].append([A, B, C, D])
        types = {"atmosphere": "patch", "frontAndBack": "empty"}
        boundary = []
        for name, fl in faces.items():
            if fl:
                boundary += [name, {"type": types.get(name, "wall"), "faces": fl}]
        return {
            "convertToMeters": 1,
            "vertices": vertices,
            "blocks": blocks,
            "edges": [],
            "boundary": boundary,
            "mergePatchPairs": [],
        }

    @property
    def wall_patches(self) -> tuple[str, ...]:
        """Names of the wall patches of this mesh."""
        names = ["leftWall", "rightWall", "bottom"]
        if self.section.is_funnel:
            names[2:2] = ["leftSlope", "rightSlope"]
        if self.is_3d:
            names += ["frontWall", "backWall"]
        return tuple(names)
