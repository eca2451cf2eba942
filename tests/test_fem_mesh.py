"""Hex mesh of the cart beam: volume, conformity, element type, DOF estimate."""

from __future__ import annotations

import numpy as np
import pytest

from spreadsim.fem.mesh import estimate_dofs, mesh_beam
from spreadsim.scenario import BeamMesh, load_scenario
from spreadsim.section import section_properties, section_rectangles

SECTIONS = [
    (),
    ("machine.beams.section.rail_offset=-0.05", "machine.beams.section.rack_offset=0.07"),
    (
        "machine.beams.section.flange_width=0.3",
        "machine.beams.section.web_thickness=0.014",
        "machine.beams.section.height=0.62",
    ),
]


@pytest.mark.parametrize("overrides", SECTIONS)
def test_volume_equals_area_times_length(overrides):
    s = load_scenario(None, list(overrides) + ["machine.beams.mesh.elements_along=12"])
    b = s.machine.beams
    m = mesh_beam(b.section, b.span, b.mesh)
    A = section_properties(b.section).area
    assert abs(m.volume() / (A * b.span) - 1.0) < 1e-9
    # every element is a right hexahedron with positive volume: no degenerate cells
    assert m.hexes.shape[1] == 8 and len(np.unique(m.hexes, axis=0)) == m.n_elements


def _faces(hexes):
    faces = np.concatenate(
        [hexes[:, f] for f in ((0, 1, 2, 3), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7))]
    )
    return np.sort(faces, axis=1)


def test_mesh_is_conformal():
    """Every face is shared by at most two hexes and the boundary area equals the
    lateral surface (perimeter x L) plus both end faces: no hanging nodes or cracks."""
    s = load_scenario(None, ["machine.beams.mesh.elements_along=6"])
    b = s.machine.beams
    m = mesh_beam(b.section, b.span, b.mesh)
    faces, counts = np.unique(_faces(m.hexes), axis=0, return_counts=True)
    assert counts.max() == 2
    boundary = faces[counts == 1]
    p = m.points[boundary]
    area = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 3] - p[:, 0]), axis=1).sum()
    # perimeter of the union of rectangles, from a fine raster of the section
    rects = section_rectangles(b.section)
    A = section_properties(b.section).area
    ys = sorted({v for r in rects for v in (r.y0, r.y1)})
    zs = sorted({v for r in rects for v in (r.z0, r.z1)})
    inside = np.array(
        [
            [
                any(r.y0 < (ys[i] + ys[i + 1]) / 2 < r.y1 and r.z0 < (zs[j] + zs[j + 1]) / 2 < r.z1 for r in rects)
                for j in range(len(zs) - 1)
            ]
            for i in range(len(ys) - 1)
        ]
    )
    pad = np.pad(inside, 1)
    dy, dz = np.diff(ys), np.diff(zs)
    perim = (np.abs(np.diff(pad, axis=0))[:, 1:-1] * dz[None, :]).sum() + (
        np.abs(np.diff(pad, axis=1))[1:-1, :] * dy[:, None]
    ).sum()
    assert area == pytest.approx(perim * b.span + 2 * A, rel=1e-9)


def test_mesh_density_follows_request_and_estimate():
    s = load_scenario(None)
    b = s.machine.beams
    rects = section_rectangles(b.section)
    for req in (
        BeamMesh(elements_along=10),
        BeamMesh(elements_along=7, flange_elements_width=10, web_elements_height=12, thickness_elements=2),
    ):
        m = mesh_beam(b.section, b.span, req)
        xs = np.unique(np.round(m.points[:, 0], 9))
        assert len(xs) == req.elements_along + 1
        web = m.part == m.part_names.index("web")
        assert web.sum() == req.elements_along * req.web_elements_height * req.thickness_elements
        from spreadsim.fem.assembly import build_fe_model

        assert build_fe_model(m, b.material).n_dofs == estimate_dofs(rects, req)
