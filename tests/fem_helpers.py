"""Shared builders for the beam FE tests."""

from __future__ import annotations

import numpy as np

from spreadsim.fem import assembly, bc, modal
from spreadsim.fem.mesh import mesh_beam
from spreadsim.scenario import BeamMesh, load_scenario
from spreadsim.section import Rectangle, section_rectangles

SS = bc.SUPPORT_FIXED["simply_supported"]


def beams(*overrides: str):
    return load_scenario(None, list(overrides)).machine.beams


def build(b, mesh: BeamMesh | None = None, rects=None, span: float | None = None):
    """Mesh + assemble; returns (fe, centroid_yz)."""
    L = b.span if span is None else span
    m = mesh_beam(b.section, L, mesh or b.mesh, rectangles=rects)
    fe = assembly.build_fe_model(m, b.material)
    rr = rects or section_rectangles(b.section)
    a = np.array([r.area for r in rr])
    cy = float((a * [(r.y0 + r.y1) / 2 for r in rr]).sum() / a.sum())
    cz = float((a * [(r.z0 + r.z1) / 2 for r in rr]).sum() / a.sum())
    return fe, (cy, cz)


def modes(fe, centroid, fixed, kind="rbe3", n=8, sigma=0.0):
    ties = bc.end_ties(fe, kind, centroid)
    cm = bc.constrain(fe, ties, fixed)
    r = modal.solve_modes(cm.K, cm.M, n, sigma=sigma)
    web = np.zeros(len(fe.nodes), dtype=bool)
    cls = modal.classify_modes(cm.node_displacements(r.shapes), fe.nodes, centroid, r.omega2, web)
    return cm, r, cls


def first(freqs, classes, name):
    return next(f for f, c in zip(freqs, classes) if c == name)


def i_section(b):
    return section_rectangles(b.section)[:3]


def bar(width: float, height: float):
    return [Rectangle("bar", -width / 2, width / 2, 0.0, height)]
