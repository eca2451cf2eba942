"""The machine drawn in 3D: its parts labelled (paper Figs. 9, 11) or deformed in a mode (Fig. 12).

One function, :func:`draw_machine`, draws a :class:`~spreadsim.vibration.sketch.MachineSketch`
on a matplotlib 3D axis: undeformed with the parts numbered as in the paper, or a mode
shape as the displaced machine over the undeformed one in grey, with the scale factor
of the displacement printed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from spreadsim.vibration.sketch import PART_NUMBERS, MachineSketch, scale_for

from .save import save_figure

__all__ = ["draw_machine", "machine_figure", "PART_COLOURS"]

#: colour of each part
PART_COLOURS = {
    "beam left": "C0",
    "beam right": "C9",
    "trolley": "C3",
    "trolley wheels": "k",
    "hanger": "0.35",
    "hopper": "C1",
    "cart (supporting beams)": "C2",
    "cart wheels": "k",
    "frame rails": "0.6",
}

#: largest displacement drawn, as a fraction of the machine's largest dimension
DRAWN_FRACTION = 0.08


def _extent(sketch: MachineSketch) -> tuple[np.ndarray, np.ndarray]:
    pts = np.vstack([p for polys in sketch.lines.values() for p in polys])
    return pts.min(axis=0), pts.max(axis=0)


def _polyline(ax: Any, p: np.ndarray, s: float = 14, **kw: Any) -> Any:
    """A polyline, or a dot of size ``s`` [pt²] for a single vertex (a wheel); returns its artist."""
    if len(p) == 1:
        return ax.scatter(p[:, 0], p[:, 1], p[:, 2], s=s, color=kw.get("color"), depthshade=False)
    return ax.plot(p[:, 0], p[:, 1], p[:, 2], **kw)[0]


def draw_machine(
    ax: Any,
    sketch: MachineSketch,
    shape: np.ndarray | None = None,
    labels: bool = False,
    fraction: float = DRAWN_FRACTION,
    fontsize: float = 7,
    zoom: float = 1.25,
    artists: dict[tuple[str, int], Any] | None = None,
) -> float:
    """Draw ``sketch`` on the 3D axis ``ax``; returns the displacement scale factor (0 if none).

    Parameters
    ----------
    ax
        A matplotlib axis with ``projection="3d"``.
    sketch
        The machine drawing.
    shape
        A mode shape in the model's coordinates: the machine is drawn displaced by it,
        scaled so that its largest vertex displacement is ``fraction`` of the machine's
        size, over the undeformed machine in grey; the scale factor is printed.
    labels
        Number the parts as in the paper (undeformed drawing).
    fontsize
        Size of labels and axis text [pt].
    zoom
        Size of the drawing in its axis (matplotlib's box zoom).
    artists
        If given, filled with the artist of each drawn polyline by ``(part, index)``
        (the displaced one of a mode shape): a line (``Line3D``) or, for a single vertex,
        a ``Path3DCollection``, so that an animation can move them.
    """
    artists = {} if artists is None else artists
    lo, hi = _extent(sketch)
    scale = 0.0
    if shape is not None:
        disp = sketch.displacement(shape)
        scale, largest = scale_for(sketch, disp, fraction)
        for polys in sketch.lines.values():
            for p in polys:
                _polyline(ax, p, color="0.55", lw=0.6, s=5, alpha=0.6)
        for part, polys in sketch.lines.items():
            for j, (p, d) in enumerate(zip(polys, disp[part])):
                artists[(part, j)] = _polyline(
                    ax, p + scale * d, color=PART_COLOURS.get(part, "k"), lw=1.3 if part != "frame rails" else 0.6
                )
        ax.text2D(
            0.02,
            0.02,
            f"displacement × {scale:.3g} (largest drawn {fraction * (hi - lo).max():.2g} m)",
            transform=ax.transAxes,
            fontsize=fontsize,
        )
    else:
        for part, polys in sketch.lines.items():
            for j, p in enumerate(polys):
                artists[(part, j)] = _polyline(
                    ax, p, color=PART_COLOURS.get(part, "k"), lw=1.4 if part != "frame rails" else 0.9, s=22
                )
    if labels:
        for part, where in sketch.anchors.items():
            text = PART_NUMBERS.get(part, part).split(" ", 1)[0]
            ax.text(*where, f" {text}", color=PART_COLOURS.get(part, "k"), fontsize=fontsize + 2, fontweight="bold")
    pad = 0.3
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_zlim(lo[2] - pad, hi[2] + pad)
    ax.set_box_aspect(tuple(hi - lo + 2 * pad), zoom=zoom)
    ax.view_init(elev=22, azim=-58)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_tick_params(labelsize=fontsize - 1, pad=0)
    ax.set_xlabel("X [m]", fontsize=fontsize, labelpad=-4)
    ax.set_ylabel("Y [m]", fontsize=fontsize, labelpad=-4)
    ax.set_zlabel("Z [m]", fontsize=fontsize, labelpad=-6)
    return scale


def machine_figure(sketch: MachineSketch, path: Path, plt: Any, title: str = "") -> Path:
    """The undeformed machine with its parts numbered and listed (paper Figs. 9, 11)."""
    fig = plt.figure(figsize=(11, 6.2))
    ax = fig.add_axes((0.0, 0.0, 0.66, 0.94), projection="3d")
    draw_machine(ax, sketch, labels=True, fontsize=8)
    legend = [PART_NUMBERS.get(part, part) for part in sketch.anchors]
    fig.text(0.74, 0.86, "parts (paper numbering)", fontsize=10, fontweight="bold")
    for i, (part, text) in enumerate(zip(sketch.anchors, legend)):
        fig.text(0.74, 0.81 - 0.05 * i, text, fontsize=9, color=PART_COLOURS.get(part, "k"))
    fig.suptitle(title or f"{sketch.title}: the machine model (cf. paper Figs. 9, 11)", fontsize=11)
    save_figure(fig, path)
    plt.close(fig)
    return path
