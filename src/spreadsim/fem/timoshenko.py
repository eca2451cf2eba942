"""1D Timoshenko beam of the cart-beam section: analytic formulas and a small FE model.

The 1D model is the fast cross-check of the 3D solid model and the source of rail-line
mode shapes for the analytic models. Per node it carries seven DOFs
``u, v, w, phi, psi, chi, phi'``: axial, lateral, vertical displacement, twist, bending
rotations in the vertical (``psi``, ``u_x = -z psi``) and lateral (``chi``, ``u_x = -y chi``)
planes, and the twist rate ``phi'`` (warping). Bending is Timoshenko (shear deformation
and rotary inertia, linear elements with one-point shear integration -- no locking,
error O(h^2)); torsion is Vlasov's (Saint-Venant ``G J`` plus warping ``E I_w``, Hermite
cubic twist).

Shear coefficients: vertical shear by Cowper's formula for an I-section (1966), lateral
shear by the flanges as rectangles (``5/6`` of their area); the rail and rack bars only
add bending stiffness and mass.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.linalg as sla

from spreadsim.scenario import Beams, Material, Section
from spreadsim.section import Rectangle, SectionProperties, rectangle_sums, section_properties, section_rectangles

__all__ = [
    "BeamProperties",
    "beam_properties",
    "rectangles_properties",
    "cowper_shear_coefficient",
    "timoshenko_ss_frequency",
    "euler_ss_frequency",
    "torsion_ss_frequency",
    "ss_midspan_deflection",
    "Timoshenko1D",
    "timoshenko_1d",
    "rail_line_modes",
]


def cowper_shear_coefficient(section: Section, nu: float) -> float:
    """Cowper's shear coefficient of a doubly symmetric I-section for vertical shear,
    referred to the gross I-section area ``2 b t_f + h_w t_w``."""
    b, tf, tw = section.flange_width, section.flange_thickness, section.web_thickness
    h = section.height - tf  # flange centre-line distance
    m = 2 * b * tf / (h * tw)
    n = b / h
    num = 10 * (1 + nu) * (1 + 3 * m) ** 2
    den = (
        (12 + 72 * m + 150 * m**2 + 90 * m**3)
        + nu * (11 + 66 * m + 135 * m**2 + 90 * m**3)
        + 30 * n**2 * (m + m**2)
        + 5 * nu * n**2 * (8 * m + 9 * m**2)
    )
    return num / den


@dataclass(frozen=True)
class BeamProperties:
    """Stiffness and inertia of the section for the 1D model [SI]."""

    E: float
    G: float
    rho: float
    A: float
    I_yy: float  # vertical bending
    I_zz: float  # lateral bending
    J_t: float
    I_w: float
    I_p: float  # polar moment about the centroid
    kGA_z: float  # vertical shear stiffness
    kGA_y: float  # lateral shear stiffness
    props: SectionProperties


def beam_properties(section: Section, material: Material, include_bars: bool = True) -> BeamProperties:
    """1D properties of the composite section (I-beam + rail + rack), or of the bare
    I-beam with ``include_bars=False`` (for verification against the solid model)."""
    G = material.E / (2 * (1 + material.nu))
    b, tf, tw, h = section.flange_width, section.flange_thickness, section.web_thickness, section.height
    A_i = 2 * b * tf + (h - 2 * tf) * tw
    kGA_z = cowper_shear_coefficient(section, material.nu) * A_i * G
    kGA_y = 5.0 / 6.0 * 2 * b * tf * G
    rects = section_rectangles(section)
    if not include_bars:
        rects = rects[:3]
    p = rectangles_properties(rects, section)
    return BeamProperties(
        material.E, G, material.rho, p.area, p.I_yy, p.I_zz, p.J_t, p.I_w, p.I_yy + p.I_zz, kGA_z, kGA_y, p
    )


def rectangles_properties(rects: list[Rectangle], section: Section) -> SectionProperties:
    """Section properties of a union of rectangles (:func:`spreadsim.section.rectangle_sums`);
    warping constant and shear areas of the full composite ``section``."""
    A, yc, zc, I_yy, I_zz, J_t = rectangle_sums(rects)
    full = section_properties(section)
    return SectionProperties(A, yc, zc, I_yy, I_zz, J_t, full.I_w, full.shear_area_z, full.shear_area_y)


def timoshenko_ss_frequency(n: int, L: float, E: float, rho: float, A: float, I: float, kGA: float) -> float:
    """Bending frequency [Hz] of mode ``n`` of a simply supported Timoshenko beam.

    Lower root of ``rho^2 I A/kGA w^4 - (rho A + rho I k^2 + rho E I A k^2/kGA) w^2 + E I k^4 = 0``
    with ``k = n pi / L`` (shear deformation and rotary inertia included).
    """
    k = n * np.pi / L
    a = rho**2 * I * A / kGA
    b = rho * A + rho * I * k**2 + rho * E * I * A * k**2 / kGA
    c = E * I * k**4
    w2 = (b - np.sqrt(b * b - 4 * a * c)) / (2 * a)
    return float(np.sqrt(w2) / (2 * np.pi))


def euler_ss_frequency(n: int, L: float, E: float, rho: float, A: float, I: float) -> float:
    """Euler-Bernoulli bending frequency [Hz] of a simply supported beam."""
    return float((n * np.pi / L) ** 2 * np.sqrt(E * I / (rho * A)) / (2 * np.pi))


def torsion_ss_frequency(n: int, L: float, G: float, E: float, rho: float, J_t: float, I_w: float, I_p: float) -> float:
    """Torsion frequency [Hz] with fork supports (Vlasov: Saint-Venant + warping, warping inertia)."""
    k = n * np.pi / L
    return float(np.sqrt((G * J_t * k**2 + E * I_w * k**4) / (rho * (I_p + I_w * k**2))) / (2 * np.pi))


def ss_midspan_deflection(P: float, L: float, E: float, I: float, kGA: float) -> float:
    """Mid-span deflection [m] of a simply supported beam under a mid-span load: bending + shear."""
    return P * L**3 / (48 * E * I) + P * L / (4 * kGA)


# --------------------------------------------------------------------------- 1D FE
@dataclass(frozen=True)
class Timoshenko1D:
    """Assembled 1D model: nodes ``x``, matrices on the free DOFs, DOF map ``free``."""

    x: np.ndarray
    K: np.ndarray
    M: np.ndarray
    free: np.ndarray
    n_nodes: int

    def modes(self, n_modes: int) -> tuple[np.ndarray, np.ndarray]:
        """Frequencies [Hz] and full-length (7 per node) mass-normalized shapes."""
        from .modal import single_threaded_blas

        with single_threaded_blas():  # a 1.4k-DOF dense problem: threads only add synchronization
            w2, vec = sla.eigh(self.K, self.M, subset_by_index=[0, n_modes - 1])
        full = np.zeros((7 * self.n_nodes, n_modes))
        full[self.free] = vec
        return np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi), full

    def classify(self, shapes: np.ndarray) -> list[str]:
        """Name each mode after the DOF family with the largest kinetic energy
        (``axial``, ``lateral_bending``, ``vertical_bending``, ``torsion``), the names of
        :func:`spreadsim.fem.modal.classify_modes`."""
        Mfull = np.zeros((7 * self.n_nodes,) * 2)
        Mfull[np.ix_(self.free, self.free)] = self.M
        families = {"axial": [0], "lateral_bending": [1, 5], "vertical_bending": [2, 4], "torsion": [3, 6]}
        names = []
        for k in range(shapes.shape[1]):
            phi = shapes[:, k]
            energy = {}
            for name, comps in families.items():
                mask = np.zeros(7 * self.n_nodes, dtype=bool)
                for c in comps:
                    mask[c::7] = True
                part = np.where(mask, phi, 0.0)
                energy[name] = float(part @ Mfull @ part)
            names.append(max(energy, key=energy.get))
        return names

    def point_displacements(self, shapes: np.ndarray, y: float, z: float) -> np.ndarray:
        """Displacements ``(n_nodes, 3, n_modes)`` of the section point ``(y, z)``, given
        relative to the centroid, for shapes of :meth:`modes` -- e.g. the rail line, the
        mode shapes the analytic models take (``u_y = v - z phi``, ``u_z = w + y phi``,
        ``u_x = u - z psi - y chi``; warping displacement left out)."""
        s = shapes.reshape(self.n_nodes, 7, -1)
        ux = s[:, 0] - z * s[:, 4] - y * s[:, 5]
        uy = s[:, 1] - z * s[:, 3]
        uz = s[:, 2] + y * s[:, 3]
        return np.stack([ux, uy, uz], axis=1)


def _bar(k: float, m: float, le: float) -> tuple[np.ndarray, np.ndarray]:
    return k / le * np.array([[1, -1], [-1, 1.0]]), m * le / 6 * np.array([[2, 1], [1, 2.0]])


def _timo(EI: float, kGA: float, rhoA: float, rhoI: float, le: float) -> tuple[np.ndarray, np.ndarray]:
    """Linear Timoshenko element, DOFs (w1, psi1, w2, psi2), shear one-point integrated."""
    Kb = EI / le * np.array([[0, 0, 0, 0], [0, 1, 0, -1], [0, 0, 0, 0], [0, -1, 0, 1.0]])
    # gamma = w' - psi at the midpoint: [-1/le, -1/2, 1/le, -1/2]
    g = np.array([-1 / le, -0.5, 1 / le, -0.5])
    Ks = kGA * le * np.outer(g, g)
    Mw = rhoA * le / 6 * np.array([[2, 1], [1, 2.0]])
    Mp = rhoI * le / 6 * np.array([[2, 1], [1, 2.0]])
    M = np.zeros((4, 4))
    M[np.ix_([0, 2], [0, 2])] = Mw
    M[np.ix_([1, 3], [1, 3])] = Mp
    return Kb + Ks, M


def _vlasov(GJ: float, EIw: float, rhoIp: float, rhoIw: float, le: float) -> tuple[np.ndarray, np.ndarray]:
    """Hermite-cubic torsion element, DOFs (phi1, phi1', phi2, phi2')."""
    L = le
    K2 = (
        1
        / (30 * L)
        * np.array(
            [
                [36, 3 * L, -36, 3 * L],
                [3 * L, 4 * L**2, -3 * L, -(L**2)],
                [-36, -3 * L, 36, -3 * L],
                [3 * L, -(L**2), -3 * L, 4 * L**2],
            ]
        )
    )
    K4 = (
        1
        / L**3
        * np.array(
            [
                [12, 6 * L, -12, 6 * L],
                [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                [-12, -6 * L, 12, -6 * L],
                [6 * L, 2 * L**2, -6 * L, 4 * L**2],
            ]
        )
    )
    M0 = (
        L
        / 420
        * np.array(
            [
                [156, 22 * L, 54, -13 * L],
                [22 * L, 4 * L**2, 13 * L, -3 * L**2],
                [54, 13 * L, 156, -22 * L],
                [-13 * L, -3 * L**2, -22 * L, 4 * L**2],
            ]
        )
    )
    return GJ * K2 + EIw * K4, rhoIp * M0 + rhoIw * K2


def timoshenko_1d(
    bp: BeamProperties,
    L: float,
    n_elements: int = 200,
    support: Literal["simply_supported", "clamped", "free_free"] = "simply_supported",
) -> Timoshenko1D:
    """Assemble the 1D beam (see module docstring) and apply the support.

    ``simply_supported`` is a fork support (``v = w = phi = 0`` at both ends, ``u = 0`` at
    the left; warping free); ``clamped`` fixes all seven DOFs at both ends.
    """
    nn = n_elements + 1
    x = np.linspace(0.0, L, nn)
    N = 7 * nn
    K = np.zeros((N, N))
    M = np.zeros((N, N))
    le = L / n_elements
    ka, ma = _bar(bp.E * bp.A, bp.rho * bp.A, le)
    kv, mv = _timo(bp.E * bp.I_zz, bp.kGA_y, bp.rho * bp.A, bp.rho * bp.I_zz, le)
    kw, mw = _timo(bp.E * bp.I_yy, bp.kGA_z, bp.rho * bp.A, bp.rho * bp.I_yy, le)
    kt, mt = _vlasov(bp.G * bp.J_t, bp.E * bp.I_w, bp.rho * bp.I_p, bp.rho * bp.I_w, le)
    for e in range(n_elements):
        a, b = 7 * e, 7 * (e + 1)
        for idx, (ke, me) in (
            ([a + 0, b + 0], (ka, ma)),
            ([a + 1, a + 5, b + 1, b + 5], (kv, mv)),
            ([a + 2, a + 4, b + 2, b + 4], (kw, mw)),
            ([a + 3, a + 6, b + 3, b + 6], (kt, mt)),
        ):
            K[np.ix_(idx, idx)] += ke
            M[np.ix_(idx, idx)] += me
    last = 7 * (nn - 1)
    if support == "simply_supported":
        fixed = [0, 1, 2, 3, last + 1, last + 2, last + 3]
    elif support == "clamped":
        fixed = list(range(7)) + list(range(last, last + 7))
    elif support == "free_free":
        fixed = []
    else:
        raise ValueError(f"unknown support {support!r}")
    free = np.setdiff1d(np.arange(N), fixed)
    return Timoshenko1D(x, K[np.ix_(free, free)], M[np.ix_(free, free)], free, nn)


def rail_line_modes(
    beams: Beams, n_modes: int, n_elements: int = 200
) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """Modes of the 1D beam on the scenario's support, seen on the rail top centre line.

    The shapes the analytic models take for the wheel contact, without the 3D model.

    Parameters
    ----------
    beams
        ``scenario.machine.beams`` (section, material, span, support).
    n_modes
        Number of modes (rigid modes included for ``free_free``).
    n_elements
        1D elements along the span.

    Returns
    -------
    x : (n_nodes,) node positions along the span [m]
    frequencies_hz : (n_modes,)
    shapes : (n_nodes, 3, n_modes) rail-line displacements ``u_x, u_y, u_z`` of the
        mass-normalized modes [m per sqrt(kg)]
    classes : list of str
    """
    bp = beam_properties(beams.section, beams.material)
    model = timoshenko_1d(bp, beams.span, n_elements, beams.support)
    f, shapes = model.modes(n_modes)
    sec = beams.section
    y = sec.rail_offset - bp.props.centroid_y
    z = sec.height + sec.rail_height - bp.props.centroid_z
    return model.x, f, model.point_displacements(shapes, y, z), model.classify(shapes)
