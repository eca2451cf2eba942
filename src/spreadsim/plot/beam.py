"""Figures of the beam FE stage: mode shapes along the rail line, moving-load response."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .save import save_figure

__all__ = ["plot_modes", "plot_moving_load"]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_modes(
    path: str | Path,
    x: np.ndarray,
    shapes: np.ndarray,
    frequencies_hz: Sequence[float],
    classes: Sequence[str],
    n_plot: int = 6,
) -> Path:
    """Plot the first modes as rail-line displacements ``u_y`` (lateral) and ``u_z`` (vertical).

    Parameters
    ----------
    path
        PNG file.
    x
        (n,) rail-line node positions along the span [m].
    shapes
        (n, 3, n_modes) displacements of those nodes.
    frequencies_hz, classes
        Frequency and class of each mode.
    n_plot
        Number of modes shown.
    """
    plt = _pyplot()
    k = min(n_plot, shapes.shape[2])
    cols = 3
    rows = int(np.ceil(k / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.8 * rows), squeeze=False, sharex=True)
    for i in range(rows * cols):
        ax = axes[i // cols][i % cols]
        if i >= k:
            ax.set_visible(False)
            continue
        u = shapes[:, :, i]
        scale = np.abs(u).max() or 1.0
        ax.plot(x, u[:, 2] / scale, label="$u_z$ (vertical)")
        ax.plot(x, u[:, 1] / scale, label="$u_y$ (lateral)")
        ax.plot(x, u[:, 0] / scale, lw=0.8, ls=":", label="$u_x$ (axial)")
        ax.axhline(0.0, color="0.7", lw=0.6)
        ax.set_title(f"mode {i + 1}: {frequencies_hz[i]:.2f} Hz, {classes[i].replace('_', ' ')}", fontsize=9)
        ax.set_ylim(-1.1, 1.1)
        if i % cols == 0:
            ax.set_ylabel("rail line, normalized")
        if i // cols == rows - 1:
            ax.set_xlabel("x [m]")
    axes[0][0].legend(fontsize=7, loc="lower left")
    fig.suptitle("Cart beam: first modes, displacement of the rail top centre line")
    fig.tight_layout()
    path = Path(path)
    save_figure(fig, path)
    plt.close(fig)
    return path


def plot_moving_load(path: str | Path, t: np.ndarray, w_mid: np.ndarray, w_static_mid: np.ndarray) -> Path:
    """Mid-span deflection (positive down) under the moving force, dynamic and static."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.6))
    ax.plot(t, w_mid * 1e3, label="dynamic (modal model)")
    ax.plot(t, w_static_mid * 1e3, ls="--", label="static (influence line)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("mid-span deflection [mm]")
    daf = float(np.max(w_mid) / np.max(w_static_mid))
    ax.set_title(f"Moving constant force, DAF = {daf:.4f}")
    ax.legend()
    fig.tight_layout()
    path = Path(path)
    save_figure(fig, path)
    plt.close(fig)
    return path
