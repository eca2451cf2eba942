"""Mode shapes of the linearized multibody model on the machine, and their names.

:class:`MultibodyShapes` turns a mode shape in the independent coordinates of a
:class:`~spreadsim.multibody.linearize.MultibodyLinearization` into the displacement of
the machine drawing (:class:`~spreadsim.vibration.sketch.MachineSketch`: the flexible
beams at their mesh vertices, the trolley, cart and beam frames as rigid bodies, the
hopper as a point) and names the modes whose kinetic energy is in the beams: the beams'
deformation is projected (mass-weighted) on the FE stage's supported normal modes,
whose classes (vertical or lateral bending, torsion) and order give the name; a rigid
motion of the beams is the cart's (both beams are fixed to it). No plotting here.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from spreadsim.scenario import Scenario
from spreadsim.vibration.naming import part_motion_name
from spreadsim.vibration.sketch import Lines, MachineSketch, machine_lines, real_shape, rigid_displacement

__all__ = ["MultibodyShapes", "flange_weights", "BEAM_CLASS_WORDS", "LOCAL_SHARE", "FLANGE_BAND"]

#: name of a beam deformation by the FE stage's mode class
BEAM_CLASS_WORDS = {
    "vertical_bending": "bending Z",
    "lateral_bending": "bending Y",
    "torsion": "torsion",
    "axial": "axial X",
}

#: a beam deformation whose best FE mode holds less than this share of its energy is "local"
LOCAL_SHARE = 0.3

#: both beams take part in a mode ("beams ...") when the smaller holds at least this
#: fraction of the larger one's deformation energy
BOTH_BEAMS = 0.25

_DIRECTIONS = ("X", "Y", "Z", "rot X", "rot Y", "rot Z")

#: height band [m] about a drawing vertex whose mesh vertices it averages (a flange)
FLANGE_BAND = 0.1


def flange_weights(world: np.ndarray, mass: np.ndarray, vertices: np.ndarray, band: float = FLANGE_BAND) -> np.ndarray:
    """Weights (n_v, n) averaging a beam mesh's vertices near each drawing vertex.

    A drawing vertex takes the mesh vertices of the same cross-section slice along X
    within ``band`` of its height (the top or the bottom flange), mass-weighted (the
    nearest vertex if none): the drawing shows the section's motion, not the local
    deformation at a rail-station node.

    Parameters
    ----------
    world : (n, 3)
        Mesh vertices in the frame of ``vertices`` [m].
    mass : (n,)
        Their lumped masses [kg].
    vertices : (n_v, 3)
        Drawing vertices [m].
    band
        Height band [m].
    """
    xs = np.unique(np.round(world[:, 0], 9))
    dx = float(np.min(np.diff(xs))) if len(xs) > 1 else 1.0
    w = np.zeros((len(vertices), len(world)))
    for i, v in enumerate(vertices):
        x_near = xs[np.argmin(np.abs(xs - v[0]))]
        sel = (np.abs(world[:, 0] - x_near) <= 0.5 * dx) & (np.abs(world[:, 2] - v[2]) <= band)
        if not sel.any():
            sel = np.zeros(len(world), dtype=bool)
            sel[np.argmin(np.linalg.norm(world - v, axis=1))] = True
        w[i, sel] = mass[sel] / mass[sel].sum()
    return w


class MultibodyShapes:
    """Machine drawing, mode displacements and beam-mode names of a multibody linearization.

    Parameters
    ----------
    linearization
        :class:`~spreadsim.multibody.linearize.MultibodyLinearization` (its ``T``,
        coordinate names, beams and reference points).
    scenario
        The scenario (machine dimensions for the drawing).
    """

    def __init__(self, linearization: Any, scenario: Scenario) -> None:
        lin = self.lin = linearization
        names = list(lin.names)
        self._index = {n: i for i, n in enumerate(names)}
        self.beams = list(lin.beams or [])
        self._trolley_ref = np.asarray(lin.points["trolley"][0], dtype=float)
        self._cart_ref = np.asarray(lin.points["cart"][0], dtype=float)
        x0, y0 = float(self._trolley_ref[0]), float(self._trolley_ref[1])
        depth = None
        self._world: list[np.ndarray] = []
        for k, fb in enumerate(self.beams):
            world = fb.nodes + np.asarray(lin.beam_offset[k], dtype=float)
            self._world.append(world)
            depth = max(depth or 0.0, -float(world[:, 2].min()))
        lines, anchors = machine_lines(scenario, x0, y0, depth)
        self._nearest: dict[str, list[np.ndarray]] = {}  # averaging weights of each beam polyline
        for k, side in enumerate(("beam left", "beam right")[: len(self.beams)]):
            self._nearest[side] = [self._slice_weights(p, k) for p in lines[side]]
        model = "multibody, " + ("flexible" if self.beams else "rigid") + " beams"
        self.sketch = MachineSketch(lines=lines, anchors=anchors, displacement=self.displacement, title=model)

    # ------------------------------------------------------------------ geometry
    def _slice_weights(self, vertices: np.ndarray, k: int) -> np.ndarray:
        """:func:`flange_weights` of beam ``k`` for the drawing vertices ``vertices``."""
        return flange_weights(self._world[k], self.beams[k].node_mass, vertices)

    def full(self, shape: np.ndarray) -> np.ndarray:
        """Full ODE2 coordinates ``T φ`` of a mode shape (coordinates beyond the
        linearization's, e.g. slosh modes, are dropped)."""
        return self.lin.T @ np.asarray(shape)[: self.lin.T.shape[1]]

    def _body(self, q: np.ndarray, prefix: str) -> tuple[np.ndarray, np.ndarray]:
        def get(c: str) -> Any:
            i = self._index.get(f"{prefix}.{c}")
            return q[i] if i is not None else 0.0

        return np.array([get(c) for c in "xyz"]), np.array([get(c) for c in ("rx", "ry", "rz")])

    def _beam_fields(self, q: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Rigid (frame) and deformation displacement of beam ``k``'s vertices, (n, 3) each."""
        fb = self.beams[k]
        frame = q[self.lin.beam_frame_index[k]]
        rigid = frame[None, :3] + np.cross(frame[None, 3:6], fb.nodes)
        local = (fb.mode_basis @ q[self.lin.beam_modal_index[k]]).reshape(-1, 3)
        return rigid, local

    def displacement(self, shape: np.ndarray) -> Lines:
        """Displacement of every vertex of :attr:`sketch` in mode ``shape`` (independent
        coordinates; a complex shape is taken at its largest excursion)."""
        q = self.full(real_shape(np.asarray(shape)[: self.lin.T.shape[1]]))
        u_t, th_t = self._body(q, "trolley")
        u_c, th_c = self._body(q, "cart")
        u_h = q[self.lin.points["hopper"][1]]
        out: Lines = {}
        for part, polys in self.sketch.lines.items():
            if part in ("trolley", "trolley wheels"):
                out[part] = tuple(rigid_displacement(p, u_t, th_t, self._trolley_ref) for p in polys)
            elif part == "hopper":
                out[part] = tuple(np.broadcast_to(u_h, p.shape).copy() for p in polys)
            elif part == "hanger":
                p = polys[0]
                out[part] = (np.vstack([rigid_displacement(p[:1], u_t, th_t, self._trolley_ref), u_h[None, :]]),)
            elif part in self._nearest:
                k = ("beam left", "beam right").index(part)
                rigid, local = self._beam_fields(q, k)
                u = rigid + local
                out[part] = tuple(w @ u for w in self._nearest[part])
            elif part in ("beam left", "beam right", "cart (supporting beams)", "cart wheels"):
                out[part] = tuple(rigid_displacement(p, u_c, th_c, self._cart_ref) for p in polys)
            else:
                out[part] = tuple(np.zeros_like(p) for p in polys)
        return out

    # ------------------------------------------------------------------ names
    def describe(self, shape: np.ndarray, kinetic: Mapping[str, float], potential: Mapping[str, float]) -> str | None:
        """Name of a mode whose kinetic energy is mostly in the beams (None otherwise):
        "cart travel Y" etc. for a rigid motion of the beams (on the cart) that does not
        strain them (less than half of the potential energy elastic in the beams), else
        the FE class and order of the beams' deformation ("beams bending Z 1, in phase",
        "beam left torsion 2", "beam right local deformation")."""
        beam_share = sum(v for p, v in kinetic.items() if p.startswith("beam "))
        other = max((v for p, v in kinetic.items() if not p.startswith("beam ")), default=0.0)
        if not self.beams or beam_share <= other:
            return None
        q = self.full(np.asarray(shape))
        rigid_e, def_e, coeffs, energies = 0.0, [], [], []
        for k, fb in enumerate(self.beams):
            rigid, local = self._beam_fields(q, k)
            m = fb.node_mass[:, None]
            rigid_e += float(np.sum(m * np.abs(rigid) ** 2))
            def_e.append(float(np.sum(m * np.abs(local) ** 2)))
            psi = fb.mode_shapes  # (n, 3, n_f)
            norm = np.einsum("n,ncf,ncf->f", fb.node_mass, psi, psi)
            c = np.einsum("n,nc,ncf->f", fb.node_mass, local, psi) / np.where(norm > 0, norm, 1.0)
            coeffs.append(c)
            energies.append(np.abs(c) ** 2 * norm)
        elastic = sum(v for p, v in potential.items() if p.startswith("beams"))
        if rigid_e >= sum(def_e) and elastic < 0.5:
            return self._rigid_cart_name(q)
        total = np.sum(energies, axis=0)
        f = int(np.argmax(total))
        fb = self.beams[0]
        cls = fb.mode_classes[f]
        order = 1 + sum(1 for c in fb.mode_classes[:f] if c == cls)
        word = f"{BEAM_CLASS_WORDS.get(cls, cls.replace('_', ' '))} {order}"
        if total[f] < LOCAL_SHARE * sum(def_e):
            word = "local deformation"
        big, small = max(def_e), min(def_e)
        if len(def_e) == 2 and small >= BOTH_BEAMS * big:
            if word == "local deformation":
                return "beams local deformation"
            phase = float(np.real(coeffs[0][f] * np.conj(coeffs[1][f])))
            return f"beams {word}, {'in phase' if phase >= 0 else 'anti-phase'}"
        side = "beam left" if def_e[0] >= def_e[-1] else "beam right"
        return f"{side} {word}"

    def _rigid_cart_name(self, q: np.ndarray) -> str:
        """The cart's motion carrying most of the beams' rigid kinetic energy."""
        u_c, th_c = self._body(q, "cart")
        energy = dict.fromkeys(_DIRECTIONS, 0.0)
        for fb, world in zip(self.beams, self._world):
            m = fb.node_mass
            r = world - self._cart_ref[None, :]
            for a in range(3):
                energy[_DIRECTIONS[a]] += float(m.sum() * abs(u_c[a]) ** 2)
                axis = np.zeros(3)
                axis[a] = 1.0
                energy[_DIRECTIONS[3 + a]] += float(
                    np.sum(m * np.linalg.norm(np.cross(axis * np.abs(th_c[a]), r), axis=1) ** 2)
                )
        return part_motion_name("cart", max(energy, key=energy.__getitem__))
