"""Figures the report draws from result files when no stage wrote them.

:func:`beam_mesh_figure` is the paper's Fig. 10 (hexahedral beam mesh), drawn from the
open modal file ``beam/beam_modal.npz`` of the beam stage.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .save import save_figure

__all__ = ["beam_mesh_figure", "boundary_faces"]

#: Local vertex numbers of the six faces of a VTK/gmsh-ordered hexahedron.
_HEX_FACES = np.array([[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]])


def boundary_faces(elements: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Quadrilateral faces that belong to one hexahedron only, and their element index.

    Parameters
    ----------
    elements
        (n, 8) vertex indices of the hexahedra.

    Returns
    -------
    faces, owner
        (m, 4) vertex indices of the boundary faces and (m,) the element of each.
    """
    faces = elements[:, _HEX_FACES].reshape(-1, 4)
    owner = np.repeat(np.arange(len(elements)), 6)
    key = np.sort(faces, axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    once = counts[inverse.ravel()] == 1
    return faces[once], owner[once]


def beam_mesh_figure(modal_file: str | Path, path: str | Path, length_shown: float = 1.5) -> Path:
    """Draw the beam's hexahedral mesh: the cross-section and a 3D view of one end.

    Parameters
    ----------
    modal_file
        ``beam_modal.npz`` of the beam stage (``nodes``, ``elements``, ``element_part``,
        ``part_names``).
    path
        PNG to write.
    length_shown
        Length of the beam end drawn in 3D [m] (the whole span hides the section).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    with np.load(modal_file, allow_pickle=False) as data:
        nodes = np.asarray(data["nodes"], dtype=float)
        elements = np.asarray(data["elements"], dtype=np.int64)
        part = np.asarray(data["element_part"], dtype=np.int64)
        part_names = [str(p) for p in data["part_names"]]
    cmap = plt.get_cmap("tab10")
    faces, owner = boundary_faces(elements)
    fig = plt.figure(figsize=(11.0, 4.4))
    # (a) cross-section: faces on the end plane x = x_min
    ax = fig.add_subplot(1, 2, 1)
    x0 = nodes[:, 0].min()
    tol = 1e-9 * max(1.0, float(np.ptp(nodes[:, 0])))
    on_end = np.all(np.abs(nodes[faces, 0] - x0) < tol, axis=1)
    polys = nodes[faces[on_end]][:, :, 1:]
    ax.add_collection(
        PolyCollection(polys, facecolors=[cmap(part[e] % 10) for e in owner[on_end]], edgecolors="k", linewidths=0.4)
    )
    ax.autoscale()
    ax.set_aspect("equal")
    ax.set_xlabel("y [m]")
    ax.set_ylabel("z [m]")
    ax.set_title(f"cross-section: {int(on_end.sum())} hexahedra per layer")
    for k, name in enumerate(part_names):
        ax.plot([], [], "s", color=cmap(k % 10), label=name)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    # (b) 3D view of the first metres
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    near = np.all(nodes[faces, 0] <= x0 + length_shown + tol, axis=1)
    ax3.add_collection3d(
        Poly3DCollection(
            nodes[faces[near]], facecolors=[cmap(part[e] % 10) for e in owner[near]], edgecolors="k", linewidths=0.2
        )
    )
    sel = nodes[np.unique(faces[near])]
    span = np.ptp(sel, axis=0)
    lo = sel.min(axis=0)
    ax3.set_xlim(lo[0], lo[0] + span[0])
    ax3.set_ylim(lo[1] - 0.5 * (span[0] - span[1]), lo[1] + 0.5 * (span[0] + span[1]))
    ax3.set_zlim(lo[2] - 0.5 * (span[0] - span[2]), lo[2] + 0.5 * (span[0] + span[2]))
    ax3.view_init(elev=22, azim=-130)
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.set_title(f"{len(elements)} hexahedra, {len(nodes)} vertices (first {length_shown:g} m)")
    fig.tight_layout()
    path = Path(path)
    save_figure(fig, path)
    plt.close(fig)
    return path
