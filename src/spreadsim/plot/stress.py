"""Von Mises stress of a cart beam at the worst instant of a multibody run, as a contour picture.

:func:`stress_figure` draws :class:`~spreadsim.multibody.stress.BeamStress`: the beam
holding the largest stress seen from the side (-Y, the faces nearest the viewer drawn
last) and its cross-section at the most stressed element, coloured by the element
von Mises stress in MPa, the worst element marked, the yield strength and utilization
in the title. matplotlib is imported lazily with the Agg backend.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .save import save_figure

__all__ = ["stress_figure"]


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _faces_facing(
    nodes: np.ndarray, elements: np.ndarray, axis: int, nearest_last: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Boundary faces of constant coordinate ``axis`` and their elements, ordered so that
    those at the smallest coordinate (nearest a viewer on the negative side) come last."""
    from .mesh import boundary_faces

    faces, owner = boundary_faces(elements)
    coord = nodes[faces, axis]
    flat = np.ptp(coord, axis=1) < 1e-9 * max(1.0, float(np.ptp(nodes[:, axis])))
    faces, owner = faces[flat], owner[flat]
    order = np.argsort(-nodes[faces[:, 0], axis]) if nearest_last else np.argsort(nodes[faces[:, 0], axis])
    return faces[order], owner[order]


def stress_figure(stress: Any, flex: list[Any], path: str | Path, names: tuple[str, ...] = ("left", "right")) -> Path:
    """The von Mises stress of the most stressed beam at the worst instant.

    Parameters
    ----------
    stress
        :class:`~spreadsim.multibody.stress.BeamStress` of the run.
    flex
        The run's :class:`~spreadsim.multibody.flexbody.FlexibleBeam` objects.
    path
        PNG to write.
    names
        Name of each beam.
    """
    plt = _plt()
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import Normalize

    k, e = stress.beam, stress.element
    fb = flex[k]
    vm = stress.von_mises[k] / 1e6
    nodes = fb.nodes - [0.0, 0.0, fb.rail_z]  # rail top at z = 0 (the model's world frame)
    norm = Normalize(0.0, float(vm.max()) if vm.max() > 0 else 1.0)
    cmap = plt.get_cmap("inferno")
    fig = plt.figure(figsize=(11.5, 4.2), layout="constrained")
    grid = fig.add_gridspec(1, 2, width_ratios=(4.2, 1.0))
    ax = fig.add_subplot(grid[0, 0])
    faces, owner = _faces_facing(nodes, fb.elements, axis=1)
    ax.add_collection(
        PolyCollection(nodes[faces][:, :, [0, 2]], facecolors=cmap(norm(vm[owner])), edgecolors="face", linewidths=0.2)
    )
    centroid = np.asarray(fb.element_centroids[e], dtype=float) - [0.0, 0.0, fb.rail_z]
    ax.plot(
        centroid[0],
        centroid[2],
        marker="x",
        color="c",
        ms=11,
        mew=2.2,
        label=f"largest: {vm[e]:.1f} MPa, element {e} at x, y, z = {centroid[0]:.2f}, {centroid[1]:.3f}, {centroid[2]:.3f} m",
    )
    if np.isfinite(stress.trolley_x):
        ax.axvline(stress.trolley_x, color="c", lw=0.8, ls=":", label=f"trolley centre x = {stress.trolley_x:.2f} m")
    ax.autoscale()
    ax.margins(x=0.01, y=0.08)
    ax.set_xlabel("x along the beam [m]")
    ax.set_ylabel("z [m] (rail top at 0)")
    ax.set_title(f"{names[k]} beam seen from -Y (undeformed), element-centroid von Mises stress", fontsize=9)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, frameon=False)
    # cross-section at the most stressed element's slice
    ax2 = fig.add_subplot(grid[0, 1])
    cx = np.asarray(fb.element_centroids, dtype=float)[:, 0]
    sl = np.abs(cx - cx[e]) < 1e-9 + 1e-6 * float(np.ptp(cx))
    idx = np.flatnonzero(sl)
    sec_faces, sec_owner = _faces_facing(nodes, fb.elements[idx], axis=0)
    x_min = nodes[fb.elements[idx]][..., 0].min()
    front = np.abs(nodes[sec_faces[:, 0], 0] - x_min) < 1e-9 * max(1.0, float(np.ptp(nodes[:, 0])))
    ax2.add_collection(
        PolyCollection(
            nodes[sec_faces[front]][:, :, [1, 2]],
            facecolors=cmap(norm(vm[idx[sec_owner[front]]])),
            edgecolors="0.3",
            linewidths=0.3,
        )
    )
    ax2.plot(centroid[1], centroid[2], marker="x", color="c", ms=10, mew=2.0)
    ax2.autoscale()
    ax2.set_aspect("equal")
    ax2.margins(0.08)
    ax2.set_xlabel("y [m]")
    ax2.set_ylabel("z [m]")
    ax2.set_title(f"section at x = {cx[e]:.2f} m", fontsize=9)
    bar = fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=[ax, ax2], shrink=0.9)
    bar.set_label("von Mises stress [MPa]")
    fy = stress.yield_strength / 1e6
    fig.suptitle(
        f"Beam stress at the worst instant t = {stress.time:.2f} s: max {vm[e]:.1f} MPa in the {names[k]} beam; "
        f"yield strength {fy:.0f} MPa, utilization {100 * stress.utilization:.1f} %",
        fontsize=10,
    )
    out = Path(path)
    save_figure(fig, out)
    plt.close(fig)
    return out
