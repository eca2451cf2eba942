"""Cross-section properties of the cart beam (I-beam + guide-rail bar + rack bar), and the
steel masses of the parts made of it (beams, trolley wheels).

The section is a union of axis-aligned rectangles in the (y, z) plane of the beam:
y lateral (positive towards the rack side), z vertical (up), origin at the bottom
of the lower flange on the web plane. The FE mesher and the 1D/analytic beam models
use the same rectangles, so they describe one and the same cross-section.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .scenario import Beams, Scenario, Section

__all__ = [
    "Rectangle",
    "SectionProperties",
    "section_rectangles",
    "section_properties",
    "rectangle_sums",
    "beam_steel_mass",
    "trolley_wheel_mass",
]


@dataclass(frozen=True)
class Rectangle:
    """Axis-aligned rectangle ``[y0, y1] x [z0, z1]`` [m] with a part name."""

    name: str
    y0: float
    y1: float
    z0: float
    z1: float

    @property
    def area(self) -> float:
        return (self.y1 - self.y0) * (self.z1 - self.z0)


@dataclass(frozen=True)
class SectionProperties:
    """Gross section properties about the centroid [SI].

    Attributes
    ----------
    area : m^2
    centroid_y, centroid_z : m, from the section origin
    I_yy : m^4, second moment for vertical bending (about the horizontal axis)
    I_zz : m^4, second moment for lateral bending (about the vertical axis)
    J_t : m^4, Saint-Venant torsion constant (thin-walled sum of b t^3 / 3 terms)
    I_w : m^6, warping constant of the I-beam part
    shear_area_z, shear_area_y : m^2, effective shear areas (web / flanges)
    """

    area: float
    centroid_y: float
    centroid_z: float
    I_yy: float
    I_zz: float
    J_t: float
    I_w: float
    shear_area_z: float
    shear_area_y: float


def section_rectangles(section: Section) -> list[Rectangle]:
    """The section's rectangles: bottom flange, web, top flange, rail bar, rack bar."""
    h, bf, tf, tw = section.height, section.flange_width, section.flange_thickness, section.web_thickness
    rects = [
        Rectangle("bottom_flange", -bf / 2, bf / 2, 0.0, tf),
        Rectangle("web", -tw / 2, tw / 2, tf, h - tf),
        Rectangle("top_flange", -bf / 2, bf / 2, h - tf, h),
        Rectangle(
            "rail",
            section.rail_offset - section.rail_width / 2,
            section.rail_offset + section.rail_width / 2,
            h,
            h + section.rail_height,
        ),
        Rectangle(
            "rack",
            section.rack_offset - section.rack_width / 2,
            section.rack_offset + section.rack_width / 2,
            h,
            h + section.rack_height,
        ),
    ]
    return rects


def rectangle_sums(rects: list[Rectangle]) -> tuple[float, float, float, float, float, float]:
    """``(A, y_c, z_c, I_yy, I_zz, J_t)`` of a fully bonded union of rectangles.

    Second moments about the centroid; the torsion constant sums thin/thick
    rectangles with the Roark correction ``(1 − 0.63 t/b)``.
    """
    areas = np.array([r.area for r in rects])
    cy = np.array([(r.y0 + r.y1) / 2 for r in rects])
    cz = np.array([(r.z0 + r.z1) / 2 for r in rects])
    widths = np.array([r.y1 - r.y0 for r in rects])
    heights = np.array([r.z1 - r.z0 for r in rects])
    area = float(areas.sum())
    yc = float((areas * cy).sum() / area)
    zc = float((areas * cz).sum() / area)
    I_yy = float((widths * heights**3 / 12 + areas * (cz - zc) ** 2).sum())
    I_zz = float((heights * widths**3 / 12 + areas * (cy - yc) ** 2).sum())
    long_side = np.maximum(widths, heights)
    short_side = np.minimum(widths, heights)
    J_t = float((long_side * short_side**3 / 3 * (1 - 0.63 * short_side / long_side)).sum())
    return area, yc, zc, I_yy, I_zz, J_t


def section_properties(section: Section) -> SectionProperties:
    """Section properties of the composite cart-beam section (rail and rack fully bonded)."""
    area, yc, zc, I_yy, I_zz, J_t = rectangle_sums(section_rectangles(section))
    h0 = section.height - section.flange_thickness
    I_f = section.flange_thickness * section.flange_width**3 / 12
    I_w = float(I_f * h0**2 / 2)
    shear_area_z = float(section.web_thickness * section.height)
    shear_area_y = float(2 * section.flange_width * section.flange_thickness * 5 / 6)
    return SectionProperties(area, yc, zc, I_yy, I_zz, J_t, I_w, shear_area_z, shear_area_y)


def beam_steel_mass(beams: Beams) -> float:
    """Steel mass of one cart beam [kg]: density x section area x span, ``rho A r``
    (the rail and rack bars included, as in the section)."""
    return float(beams.material.rho * section_properties(beams.section).area * beams.span)


def trolley_wheel_mass(scenario: Scenario) -> float:
    """Mass of one trolley wheel [kg]: a solid disc of the beams' steel,
    ``rho * pi * radius² * width``. Its spin adds ``2 * mass`` (four wheels, ``½ m r²/r²``
    each) to the inertia the X drive accelerates."""
    mb = scenario.multibody
    return scenario.machine.beams.material.rho * math.pi * mb.trolley_wheel_radius**2 * mb.trolley_wheel_width
