"""The machine in motion: frames of a multibody run drawn with the 3D machine drawing.

:func:`machine_animation` writes an animated GIF of a
:class:`~spreadsim.multibody.scene.MachineMotion`: each frame the whole machine
(:func:`spreadsim.plot.machine.draw_machine`) -- cart and beams, trolley, hanger,
hopper swaying, the concrete with its CFD free surface -- and beside it a side view of
the hopper that moves with the trolley; the small displacements (beam deflection, the
trolley's and cart's bounce and tilt) are multiplied by the printed scale factor,
travel and sway are true to scale. :func:`machine_frame` writes one frame as a PNG.

The axes are fixed over the animation, so the figure's background (axes, grid, frame
rails, the note on the scale) is rendered once and each frame draws only the moving
parts onto it (matplotlib blitting); Pillow writes the GIF. matplotlib is imported
lazily with the Agg backend.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .machine import PART_COLOURS, draw_machine

__all__ = ["machine_animation", "machine_frame", "CONCRETE_COLOUR"]

#: colour of the concrete
CONCRETE_COLOUR = "#8d8470"

#: parts drawn in the side view of the hopper
SIDE_PARTS = ("beam left", "trolley", "trolley wheels", "hanger", "hopper")

_FIGSIZE = (10.5, 5.0)


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _concrete_text(motion: Any, i: int) -> str:
    """What the concrete of sample ``i`` shows."""
    s = motion.surface
    if s is None:
        return "concrete: not drawn (no free surface from the slosh stage)"
    _, tc = s.at(float(motion.t[i]))
    text = f"concrete: CFD free surface at t = {tc:.2f} s"
    if not s.follows_move:
        text += f" (slosh stage loaded by {s.loading.replace('_', ' ') or 'its own loading'}: not this move)"
    if motion.t[i] > s.t[-1] + 1e-9:
        text += f"; the CFD record ends at {s.t[-1]:g} s"
    return text


class _Frames:
    """The figure of an animation: fixed axes, the moving artists, and a frame renderer."""

    def __init__(self, motion: Any, plt: Any, dpi: float, samples: list[int]) -> None:
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        self.motion = m = motion
        self.plt = plt
        self.sketches = {i: m.sketch(i) for i in samples}
        pts = np.vstack([p for sk in self.sketches.values() for polys in sk.lines.values() for p in polys])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        hopper = np.vstack([p for sk in self.sketches.values() for p in sk.lines["hopper"]])
        self.fig = fig = plt.figure(figsize=_FIGSIZE, dpi=dpi)
        ax = self.ax3 = fig.add_axes((-0.03, 0.1, 0.64, 0.86), projection="3d")
        first = self.sketches[samples[0]]
        self.lines3: dict[tuple[str, int], Any] = {}
        draw_machine(ax, self._without_concrete(first), fontsize=7, zoom=1.3, artists=self.lines3)
        pad = 0.3
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
        ax.set_zlim(lo[2] - pad, hi[2] + pad)
        ax.set_box_aspect(tuple(hi - lo + 2 * pad), zoom=1.3)
        self.concrete3 = None
        if "concrete" in first.lines:
            self.concrete3 = Poly3DCollection(
                [first.lines["concrete"][0]], facecolors=CONCRETE_COLOUR, edgecolors="none", alpha=0.85
            )
            ax.add_collection3d(self.concrete3)
        # side view of the hopper, X relative to the trolley's drawn position
        ax2 = self.ax2 = fig.add_axes((0.7, 0.2, 0.28, 0.66))
        self.lines2: dict[tuple[str, int], Any] = {}
        for part in SIDE_PARTS:
            for j, p in enumerate(first.lines[part][:2] if part == "beam left" else first.lines[part]):
                style = {"marker": "o", "ls": "none", "ms": 4} if len(p) == 1 else {"lw": 1.4}
                self.lines2[(part, j)] = ax2.plot([], [], color=PART_COLOURS.get(part, "k"), **style)[0]
        self.concrete2 = self.surface2 = None
        if "concrete" in first.lines:
            self.concrete2 = ax2.fill([0, 1], [0, 1], color=CONCRETE_COLOUR, alpha=0.9, lw=0)[0]
            self.surface2 = ax2.plot([], [], color="k", lw=1.0)[0]
        half = 0.5 * m.hopper_size[0] + 0.9
        ax2.set_xlim(-half, half)
        ax2.set_ylim(float(hopper[:, 2].min()) - 0.25, 0.6)
        ax2.set_aspect("equal")
        ax2.set_xlabel("X − trolley X [m]", fontsize=8)
        ax2.set_ylabel("Z [m]", fontsize=8)
        ax2.tick_params(labelsize=7)
        ax2.grid(alpha=0.3)
        ax2.set_title("hopper, side view (moves with the trolley)", fontsize=9)
        self.sway = ax2.text(0.03, 0.96, "", transform=ax2.transAxes, fontsize=8, va="top")
        self.time = fig.text(0.02, 0.94, "", fontsize=12, fontweight="bold")
        fig.text(
            0.02,
            0.055,
            f"deflection scale × {m.scale:g}: beam deformation, trolley and cart bounce and tilt; "
            "trolley travel, cart travel and hopper sway true to scale",
            fontsize=8,
        )
        self.concrete_note = fig.text(0.02, 0.02, "", fontsize=8)
        fixed = {("frame rails", j) for j in range(len(first.lines.get("frame rails", ())))}
        self.moving3 = [a for key, a in self.lines3.items() if key not in fixed] + (
            [self.concrete3] if self.concrete3 is not None else []
        )
        self.moving2 = [
            *self.lines2.values(),
            *(a for a in (self.concrete2, self.surface2) if a is not None),
            self.sway,
        ]
        for a in (*self.moving3, *self.moving2, self.time, self.concrete_note):
            a.set_animated(True)
        fig.canvas.draw()
        self.background = fig.canvas.copy_from_bbox(fig.bbox)

    @staticmethod
    def _without_concrete(sketch: Any) -> Any:
        return type(sketch)(
            lines={k: v for k, v in sketch.lines.items() if k != "concrete"},
            anchors=sketch.anchors,
            displacement=sketch.displacement,
            title=sketch.title,
        )

    def _update(self, i: int) -> None:
        m = self.motion
        sk = self.sketches[i] if i in self.sketches else m.sketch(i)
        for (part, j), artist in self.lines3.items():
            p = sk.lines[part][j]
            if hasattr(artist, "set_data_3d"):
                artist.set_data_3d(p[:, 0], p[:, 1], p[:, 2])
            else:
                artist._offsets3d = (p[:, 0], p[:, 1], p[:, 2])
        x0 = float(np.mean(sk.lines["trolley wheels"][0][:, 0] + sk.lines["trolley wheels"][-1][:, 0]) / 2.0)
        for (part, j), artist in self.lines2.items():
            p = sk.lines[part][j]
            artist.set_data(p[:, 0] - x0, p[:, 2])
        if "concrete" in sk.lines:
            c = sk.lines["concrete"][0]
            if self.concrete3 is not None:
                self.concrete3.set_verts([c])
            if self.concrete2 is not None and self.surface2 is not None:
                self.concrete2.set_xy(np.column_stack([c[:, 0] - x0, c[:, 2]]))
                self.surface2.set_data(c[2:-1, 0] - x0, c[2:-1, 2])
        self.sway.set_text(f"sway in XZ {np.degrees(m.sway_angle(i)):+.1f}°")
        self.time.set_text(f"t = {m.t[i]:5.2f} s")
        self.concrete_note.set_text(_concrete_text(m, i))

    def render(self, i: int) -> Any:
        """Sample ``i`` drawn onto the background; returns it as a Pillow RGB image."""
        from PIL import Image

        self._update(int(i))
        canvas = self.fig.canvas
        canvas.restore_region(self.background)
        for a in self.moving3:
            if hasattr(a, "do_3d_projection"):
                a.do_3d_projection()
            self.ax3.draw_artist(a)
        for a in self.moving2:
            self.ax2.draw_artist(a)
        self.fig.draw_artist(self.time)
        self.fig.draw_artist(self.concrete_note)
        return Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba(), "raw", "RGBA", 0, 1).convert(
            "RGB"
        )

    def close(self) -> None:
        self.plt.close(self.fig)


def machine_frame(motion: Any, i: int, path: str | Path, dpi: int = 90) -> Path:
    """One frame (sample ``i`` of the run) of :func:`machine_animation` as a PNG."""
    frames = _Frames(motion, _plt(), dpi, [int(i)])
    try:
        out = Path(path)
        frames.render(int(i)).save(out)
    finally:
        frames.close()
    return out


def machine_animation(motion: Any, path: str | Path, fps: int = 10, dpi: int = 84) -> Path | None:
    """Animated GIF of the machine at the samples ``motion.frames``; None when Pillow is missing.

    Parameters
    ----------
    motion
        :class:`~spreadsim.multibody.scene.MachineMotion` of the run.
    path
        The ``.gif`` to write.
    fps
        Frames per second (10 with the 0.1 s spacing of the frames of a 5 s run: real time).
    dpi
        Resolution of the frames.
    """
    try:
        from PIL import Image
    except ImportError:
        return None
    samples = [int(i) for i in motion.frames]
    frames = _Frames(motion, _plt(), dpi, samples)
    try:
        images = [frames.render(i).quantize(colors=128, method=Image.Quantize.FASTOCTREE) for i in samples]
    finally:
        frames.close()
    out = Path(path)
    images[0].save(out, save_all=True, append_images=images[1:], duration=max(20, round(1000 / fps)), loop=0)
    return out
