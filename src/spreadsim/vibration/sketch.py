"""The machine as a line drawing, and mode shapes as its displacement (Figs. 9, 11, 12).

A :class:`MachineSketch` holds the undeformed machine as polylines grouped by part (the
two cart beams, the trolley frame, the hanger, the hopper, the supporting beams of the
cart, the frame rails) in the world frame of the multibody model (X along the beams
from the left support, Y along the frame rails, Z up, rail tops at Z = 0), and a
function giving the displacement of every vertex for a mode shape of a linear model.
The plotting code (:mod:`spreadsim.plot.machine`) draws either; this module only
computes geometry. :func:`machine_lines` builds the geometry from the scenario,
:func:`analytic_sketch` the displacements of the analytic models (rigid5, flex7); the
multibody model's come from its linearization
(:class:`spreadsim.multibody.shapes.MultibodyShapes`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from spreadsim.linear.system import SecondOrderSystem
from spreadsim.scenario import Scenario

__all__ = [
    "MachineSketch",
    "machine_lines",
    "rigid_displacement",
    "analytic_sketch",
    "PART_NUMBERS",
    "real_shape",
    "scale_for",
]

#: Labels of the parts as the paper numbers them (Fig. 9, 11)
PART_NUMBERS: dict[str, str] = {
    "hopper": "1 dispersing device (hopper)",
    "trolley": "2 trolley frame",
    "trolley wheels": "3-6 trolley wheels",
    "beam left": "7 cart beam (left)",
    "beam right": "8 cart beam (right)",
    "cart (supporting beams)": "9 supporting beams (cart)",
    "cart wheels": "10-13 cart wheels",
    "hanger": "H hanger (suspension)",
    "frame rails": "21 frame rails",
}

Lines = dict[str, tuple[np.ndarray, ...]]


@dataclass(frozen=True)
class MachineSketch:
    """A machine drawing and the displacement of its vertices in a mode.

    Attributes
    ----------
    lines : dict of str to tuple of (n, 3) arrays
        Polylines of each part, undeformed [m].
    anchors : dict of str to (3,) arrays
        Where each part's label goes [m].
    displacement : callable
        ``displacement(shape) -> lines`` of the same structure: the displacement of each
        vertex [m per unit of the shape's coordinates] for a mode shape (real, in the
        linear model's coordinates).
    title : str
        What the drawing shows (model name).
    """

    lines: Lines
    anchors: dict[str, np.ndarray]
    displacement: Callable[[np.ndarray], Lines]
    title: str = ""
    fixed: frozenset[str] = field(default_factory=lambda: frozenset({"frame rails"}))


def real_shape(shape: np.ndarray) -> np.ndarray:
    """A real mode shape from a complex one: turned so its largest entry is real, then
    the real part (the shape at the instant of its largest excursion)."""
    shape = np.asarray(shape)
    if not np.iscomplexobj(shape):
        return shape.astype(float)
    k = int(np.argmax(np.abs(shape)))
    phase = shape[k] / abs(shape[k]) if abs(shape[k]) > 0 else 1.0
    return np.real(shape / phase)


def rigid_displacement(points: np.ndarray, u: np.ndarray, theta: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Displacement ``u + θ × (p − p_ref)`` of ``points`` (n, 3) of a body that translates
    by ``u`` and turns by the small angles ``θ`` about ``reference``."""
    return np.asarray(u, dtype=float)[None, :] + np.cross(
        np.asarray(theta, dtype=float)[None, :], points - reference[None, :]
    )


def _box(centre: np.ndarray, size: tuple[float, float, float]) -> tuple[np.ndarray, ...]:
    """The 12 edges of a box as 4 polylines."""
    hx, hy, hz = (0.5 * s for s in size)
    c = np.asarray(centre, dtype=float)
    bottom = c + np.array([[-hx, -hy, -hz], [hx, -hy, -hz], [hx, hy, -hz], [-hx, hy, -hz], [-hx, -hy, -hz]])
    top = bottom + [0.0, 0.0, 2 * hz]
    legs = [np.vstack([bottom[i], top[i]]) for i in (1, 2, 3)]
    return (np.vstack([bottom, top]), *legs)


def machine_lines(
    scenario: Scenario, x_trolley: float, y_cart: float, beam_depth: float | None = None, stations: int = 41
) -> tuple[Lines, dict[str, np.ndarray]]:
    """Polylines and label anchors of the machine with the trolley at ``x_trolley`` and the
    cart at ``y_cart`` [m].

    The beams are two lines each (rail top at Z = 0, bottom flange at ``−beam_depth``,
    default the section height plus rail) joined at ``stations`` points; the trolley a
    box on its wheels (wheelbase ``multibody.wheelbase`` × gauge) with its suspension
    post of depth ``machine.trolley.suspension_offset``; the hopper a box of
    ``machine.hopper.geometry`` around its centroid at the hanger's static length below
    the suspension point; the cart's supporting beams across the beam ends; the frame
    rails (fixed) along Y under them.
    """
    mach = scenario.machine
    span, gauge = mach.beams.span, mach.beams.gauge
    depth = beam_depth if beam_depth is not None else mach.beams.section.height + mach.beams.section.rail_height
    a = scenario.multibody.wheelbase
    h, l = mach.trolley.suspension_offset, mach.hopper.length
    geo = mach.hopper.geometry
    xs = np.linspace(0.0, span, stations)
    lines: Lines = {}
    for side, y in (("beam left", y_cart - 0.5 * gauge), ("beam right", y_cart + 0.5 * gauge)):
        top = np.column_stack([xs, np.full_like(xs, y), np.zeros_like(xs)])
        bottom = top - [0.0, 0.0, depth]
        posts = [np.vstack([top[i], bottom[i]]) for i in range(0, stations, max(1, (stations - 1) // 8))]
        lines[side] = (top, bottom, *posts)
    t_height = 0.3
    c = np.array([x_trolley, y_cart, 0.0])
    trolley = _box(c + [0.0, 0.0, 0.5 * t_height], (a, gauge, t_height))
    post = np.vstack([c, c - [0.0, 0.0, h]])
    lines["trolley"] = (*trolley, post)
    lines["trolley wheels"] = tuple(
        np.array([c + [sx * a / 2, sy * gauge / 2, 0.0]]) for sx in (-1, 1) for sy in (-1, 1)
    )
    hopper_c = c - [0.0, 0.0, h + l]
    hopper_top = hopper_c + [0.0, 0.0, 0.5 * geo.height]
    lines["hanger"] = (np.vstack([c - [0.0, 0.0, h], hopper_top]),)
    lines["hopper"] = _box(hopper_c, (geo.width, geo.depth, geo.height))
    reach = 0.5 * gauge + 0.4
    lines["cart (supporting beams)"] = tuple(
        np.array([[x, y_cart - reach, -depth], [x, y_cart + reach, -depth]]) for x in (0.0, span)
    )
    lines["cart wheels"] = tuple(
        np.array([[x, y_cart + s * 0.5 * gauge, -depth - 0.1]]) for x in (0.0, span) for s in (-1, 1)
    )
    rails = 0.5 * gauge + 1.0
    lines["frame rails"] = tuple(
        np.array([[x, y_cart - rails, -depth - 0.2], [x, y_cart + rails, -depth - 0.2]]) for x in (0.0, span)
    )
    anchors = {
        "hopper": hopper_c - [0.0, 0.0, 0.5 * geo.height + 0.1],
        "trolley": c + [-0.5 * a, -0.5 * gauge, t_height + 0.1],
        "trolley wheels": c + [a / 2, gauge / 2, 0.0],
        "hanger": c - [0.0, 0.0, h + 0.5 * (l - 0.5 * geo.height)],
        "beam left": np.array([0.9 * span, y_cart - 0.5 * gauge, 0.05]),
        "beam right": np.array([0.9 * span, y_cart + 0.5 * gauge, 0.05]),
        "cart (supporting beams)": np.array([span, y_cart, -depth]),
        "cart wheels": np.array([0.0, y_cart + 0.5 * gauge, -depth - 0.1]),
        "frame rails": np.array([0.0, y_cart - rails, -depth - 0.2]),
    }
    return lines, anchors


def _output_row(system: SecondOrderSystem, name: str) -> np.ndarray | None:
    return system.Cd[system.outputs.index(name)] if name in system.outputs else None


def analytic_sketch(system: SecondOrderSystem, scenario: Scenario) -> MachineSketch:
    """The machine sketch of an analytic model (rigid5, flex7) and its mode displacements.

    The trolley moves by the coordinates ``x``, ``y`` (``z`` and the roll ``theta_M`` in
    flex7), the hopper by the linearized outputs ``hopper_x/y/z``, the beams and the
    cart with ``y``; flex7's beams deflect under the trolley by ``deflection_left/right``
    along the static deflection line of a simply supported beam under a point load at
    the trolley (their only shape in that model).
    """
    op = system.operating_point
    x0 = float(op.trolley_position_m if op.trolley_position_m is not None else 0.5 * scenario.machine.beams.span)
    y0 = float(op.cart_position_m if op.cart_position_m is not None else scenario.initial.y)
    lines, anchors = machine_lines(scenario, x0, y0)
    coords = system.coordinates
    span = scenario.machine.beams.span
    trolley_ref = np.array([x0, y0, 0.0])
    hopper_rows = [_output_row(system, f"hopper_{c}") for c in "xyz"]
    deflection_rows = [_output_row(system, f"deflection_{s}") for s in ("left", "right")]

    def value(shape: np.ndarray, name: str) -> float:
        return float(shape[coords.index(name)]) if name in coords else 0.0

    def line_shape(xs: np.ndarray) -> np.ndarray:
        """Static deflection of a simply supported beam under a point load at x0, 1 at x0."""
        a, b = x0, span - x0

        def w(x: np.ndarray) -> np.ndarray:
            left = b * x * (span**2 - b**2 - x**2)
            right = a * (span - x) * (span**2 - a**2 - (span - x) ** 2)
            return np.where(x <= a, left, right)

        peak = float(w(np.array([a]))[0])
        return w(xs) / peak if peak != 0 else np.zeros_like(xs)

    def displacement(shape: np.ndarray) -> Lines:
        shape = real_shape(shape[: len(coords)])
        u_t = np.array([value(shape, "x"), value(shape, "y"), value(shape, "z")])
        th_t = np.array([value(shape, "theta_M"), 0.0, 0.0])
        u_h = np.array([float(r @ shape) if r is not None else 0.0 for r in hopper_rows])
        u_cart = np.array([0.0, value(shape, "y"), 0.0])
        out: Lines = {}
        for part, polys in lines.items():
            if part in ("trolley", "trolley wheels"):
                out[part] = tuple(rigid_displacement(p, u_t, th_t, trolley_ref) for p in polys)
            elif part == "hopper":
                out[part] = tuple(np.broadcast_to(u_h, p.shape).copy() for p in polys)
            elif part == "hanger":
                p = polys[0]
                out[part] = (np.vstack([rigid_displacement(p[:1], u_t, th_t, trolley_ref), u_h[None, :]]),)
            elif part in ("beam left", "beam right"):
                row = deflection_rows[0 if part == "beam left" else 1]
                w = float(row @ shape) if row is not None else 0.0
                out[part] = tuple(u_cart[None, :] + np.outer(line_shape(p[:, 0]) * w, [0.0, 0.0, 1.0]) for p in polys)
            elif part in ("cart (supporting beams)", "cart wheels"):
                out[part] = tuple(np.broadcast_to(u_cart, p.shape).copy() for p in polys)
            else:
                out[part] = tuple(np.zeros_like(p) for p in polys)
        return out

    return MachineSketch(lines=lines, anchors=anchors, displacement=displacement, title=str(op.get("model", "")))


def scale_for(
    sketch: MachineSketch, displacement: Mapping[str, tuple[np.ndarray, ...]], fraction: float = 0.08
) -> tuple[float, float]:
    """Scale factor that draws the largest vertex displacement as ``fraction`` of the
    machine's size, and that largest displacement (before scaling)."""
    pts = np.vstack([p for polys in sketch.lines.values() for p in polys])
    size = float(np.max(pts.max(axis=0) - pts.min(axis=0)))
    largest = max(
        (float(np.linalg.norm(d, axis=1).max()) for polys in displacement.values() for d in polys if d.size),
        default=0.0,
    )
    return (fraction * size / largest if largest > 0 else 0.0), largest
