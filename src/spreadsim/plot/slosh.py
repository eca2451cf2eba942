"""Figures of the slosh CFD: Fig. 7-like snapshots, Fig. 8-like peak map, time series, GIF.

matplotlib is imported lazily with the Agg backend; functions take a
:class:`spreadsim.slosh.result.SloshResult` and write files.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from spreadsim.slosh.fields import PAPER_FIG7_TIMES

from .save import save_figure

__all__ = [
    "snapshot_figure",
    "peak_map_figure",
    "series_figure",
    "animation_gif",
    "fields_figure",
    "result_figures",
    "PAPER_TIMES",
]

#: Times of the paper's Fig. 7 [s].
PAPER_TIMES = PAPER_FIG7_TIMES


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _vertex_grid(result: Any) -> tuple[np.ndarray, np.ndarray]:
    m = result.case.mesh
    zf = m.z_faces
    xl, xr = result.case.section.x_bounds(zf)
    frac = np.arange(m.cells_x + 1) / m.cells_x
    X = xl[:, None] + frac[None, :] * (xr - xl)[:, None]
    Z = np.repeat(zf[:, None], m.cells_x + 1, axis=1)
    return X, Z


def _draw(ax: Any, result: Any, j: int) -> Any:
    m = result.case.mesh
    X, Z = _vertex_grid(result)
    a = result.alpha_fields[j].reshape(m.cells_z, m.cells_x)
    pc = ax.pcolormesh(
        X, Z, a, cmap="RdBu_r", vmin=0.0, vmax=1.0, shading="flat", rasterized=True
    )  # cells as pixels in the SVG
    zf = result.case.section.fill_height
    ax.plot(result.x_profile, result.eta_profile[j] + zf, color="k", lw=1.2)
    ax.axhline(zf, color="0.4", lw=0.6, ls="--")
    ax.set_aspect("equal")
    where = f", mid-depth y = {result.column_y['centre']:.3f} m" if result.column_y else ""
    ax.set_title(f"t = {result.t_fields[j]:.2f} s{where}", fontsize=9)
    return pc


def _nearest(times: np.ndarray, wanted: Sequence[float]) -> list[int]:
    return [int(np.argmin(np.abs(times - t))) for t in wanted if t <= times[-1] + 1e-9]


def snapshot_figure(result: Any, path: str | Path, times: Sequence[float] = PAPER_TIMES) -> Path:
    """Phase fraction with the surface line at ``times`` (like the paper's Fig. 7)."""
    plt = _plt()
    idx = _nearest(result.t_fields, times) or [0]
    ncol = 3
    nrow = int(np.ceil(len(idx) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(10, 3.0 * nrow), squeeze=False, sharex=True, sharey=True)
    pc = None
    for k, (ax, j) in enumerate(zip(axes.flat, idx)):
        pc = _draw(ax, result, j)
        if k + ncol >= len(idx):  # no panel below
            ax.set_xlabel("x [m]", fontsize=8)
            ax.xaxis.set_tick_params(labelbottom=True)
        if k % ncol == 0:  # the others' labels ran into the neighbour's tick labels
            ax.set_ylabel("z [m]", fontsize=8)
    for ax in list(axes.flat)[len(idx) :]:
        ax.axis("off")
    if pc is not None:
        fig.colorbar(pc, ax=axes, shrink=0.8, label="concrete phase fraction")
    fig.suptitle("Concrete in the hopper (interFoam), surface line = column sums of the phase fraction", fontsize=10)
    out = Path(path)
    save_figure(fig, out)
    plt.close(fig)
    return out


def peak_map_figure(result: Any, path: str | Path) -> Path:
    """Surface at the peak time with the observation section and the peak height (Fig. 8-like)."""
    plt = _plt()
    s = result.summary
    j = int(np.argmin(np.abs(result.t_fields - s.peak_time_s)))
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 3.8))
    _draw(ax, result, j)
    zf = result.case.section.fill_height
    xo = s.observation_x_m
    ax.axvline(xo, color="m", lw=1.0, label=f"observation section x = {xo:.3f} m")
    ax.annotate("", xy=(xo, zf + s.peak_height_m), xytext=(xo, zf), arrowprops={"arrowstyle": "<->", "color": "m"})
    ax.text(xo + 0.02, zf + 0.5 * s.peak_height_m, f"{1000 * s.peak_height_m:.0f} mm", color="m", fontsize=8)
    ax.legend(fontsize=7, loc="upper right")
    ax2.plot(result.t, 1000 * result.observation, label=f"observation section ({s.peak_side})")
    wall = result.eta["left_wall" if s.peak_side == "left" else "right_wall"]
    ax2.plot(result.t, 1000 * wall, lw=0.8, label="wall column")
    ax2.plot([s.peak_time_s], [1000 * s.peak_height_m], "mo")
    ax2.axhline(0, color="0.5", lw=0.5)
    ax2.set_xlabel("t [s]")
    ax2.set_ylabel("elevation above rest level [mm]")
    ax2.legend(fontsize=7)
    ax2.set_title(f"peak {1000 * s.peak_height_m:.1f} mm at t = {s.peak_time_s:.2f} s", fontsize=9)
    fig.tight_layout()
    out = Path(path)
    save_figure(fig, out)
    plt.close(fig)
    return out


def series_figure(result: Any, path: str | Path) -> Path:
    """Elevations, net wall force and moment, and volume change vs time."""
    plt = _plt()
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for name, eta in result.eta.items():
        where = f"x = {result.columns[name]:.3f} m"
        if result.column_y:  # 3D box: the y of the sampled row too
            where += f", y = {result.column_y[name]:.3f} m"
        axes[0].plot(result.t, 1000 * eta, lw=0.9, label=f"{name} ({where})")
    axes[0].set_ylabel("elevation [mm]")
    axes[0].legend(fontsize=7, ncol=2)
    late = result.t_forces >= 0.01
    axes[1].plot(result.t_forces[late], result.force[late, 0] / 1000, label="F_x")
    axes[1].plot(result.t_forces[late], result.moment[late, 1] / 1000, label="M_y about ref.")
    if result.per_unit_depth:
        axes[1].set_ylabel("per unit depth [kN/m, kN m/m]")
    else:
        axes[1].plot(result.t_forces[late], result.force_y[late] / 1000, label="F_y")
        axes[1].set_ylabel("3D box totals [kN, kN m]")
    axes[1].legend(fontsize=7)
    v0 = result.volume[0]
    axes[2].plot(result.t_volume, 100 * (result.volume - v0) / v0)
    axes[2].set_ylabel("volume change [%]")
    axes[2].set_xlabel("t [s]")
    fig.tight_layout()
    out = Path(path)
    save_figure(fig, out)
    plt.close(fig)
    return out


def animation_gif(result: Any, path: str | Path, max_frames: int = 41, fps: int = 10) -> Path | None:
    """Animated GIF of the phase fraction (Pillow writer); None if Pillow is missing."""
    plt = _plt()
    from matplotlib import animation

    if not animation.PillowWriter.isAvailable():
        return None
    n = len(result.t_fields)
    frames = np.unique(np.linspace(0, n - 1, min(n, max_frames)).round().astype(int))
    fig, ax = plt.subplots(figsize=(6, 4))

    def draw(j: int) -> list:
        ax.clear()
        _draw(ax, result, int(j))
        return []

    anim = animation.FuncAnimation(fig, draw, frames=frames, blit=False)
    out = Path(path)
    anim.save(out, writer=animation.PillowWriter(fps=fps))
    plt.close(fig)
    return out


#: what :func:`fields_figure` draws per quantity: title, colour bar label, colour map
FIELD_QUANTITIES = {
    "velocity": ("Concrete velocity", "velocity magnitude |u| [m/s]", "viridis"),
    "pressure": ("Concrete pressure", "pressure p [kPa]", "cividis"),
}


def fields_figure(fields: Any, path: str | Path, quantity: str = "velocity", ncol: int = 3) -> Path:
    """Velocity or pressure of the concrete in the hopper section at the instants of
    ``fields`` (:class:`~spreadsim.slosh.fields.SectionFields`, the paper's Fig. 7 instants),
    one panel each with the free surface.

    ``quantity = "velocity"``: the magnitude in colour and the vectors as arrows;
    ``"pressure"``: the pressure in colour with isobars every 1 kPa. Both are drawn in
    the concrete only (phase fraction >= 0.5; the air, grey, carries spurious currents
    and about 0 Pa). One colour scale for all panels. The instants asked for that lie
    after the end of the run are named in the figure.
    """
    if quantity not in FIELD_QUANTITIES:
        raise ValueError(f"quantity must be one of {', '.join(FIELD_QUANTITIES)} (got {quantity!r})")
    plt = _plt()
    title, label, cmap = FIELD_QUANTITIES[quantity]
    n = len(fields.times)
    nrow = max(1, int(np.ceil(n / ncol)))
    width = float(np.ptp(fields.x_vertices))
    height = float(np.ptp(fields.z_vertices))
    panel = 3.4
    fig, axes = plt.subplots(
        nrow,
        ncol,
        figsize=(ncol * panel + 1.2, nrow * panel * height / width + 1.3),
        squeeze=False,
        sharex=True,
        sharey=True,
        layout="constrained",
    )
    fig.get_layout_engine().set(wspace=0.04)
    concrete, values, vmin, vmax = _concrete_values(fields, quantity)
    nx = fields.x_centres.shape[1]
    step = max(1, nx // 14)
    pc = None
    for j in range(n):
        pc = _draw_field_panel(axes.flat[j], fields, j, quantity, concrete, values, (vmin, vmax), cmap, step)
    _label_field_axes(axes, n, ncol)
    if pc is not None:
        fig.colorbar(pc, ax=axes, shrink=0.85, label=label)
    fig.suptitle(_fields_title(fields, quantity, title), fontsize=10)
    out = Path(path)
    save_figure(fig, out)
    plt.close(fig)
    return out


def _concrete_values(fields: Any, quantity: str) -> tuple[np.ndarray, Any, float, float]:
    """Cells of concrete (phase fraction >= 0.5), the ``quantity`` masked outside them
    (speed [m/s] or pressure [kPa]) and its colour range over all panels."""
    concrete = fields.alpha >= 0.5
    if quantity == "velocity":
        values = np.ma.masked_where(~concrete, fields.speed)
        vmin, vmax = 0.0, float(values.max()) if values.count() else 1.0
    else:
        values = np.ma.masked_where(~concrete, fields.p / 1e3)
        vmin, vmax = (float(values.min()), float(values.max())) if values.count() else (0.0, 1.0)
    return concrete, values, vmin, vmax


def _draw_field_panel(
    ax: Any,
    fields: Any,
    j: int,
    quantity: str,
    concrete: np.ndarray,
    values: Any,
    limits: tuple[float, float],
    cmap: str,
    step: int,
) -> Any:
    """Panel of instant ``j``: the ``values`` in colour over ``limits``, velocity arrows on
    every ``step``-th cell of concrete or isobars, the free surface and the rest level;
    returns the colour mesh (for the colour bar)."""
    vmin, vmax = limits
    ax.set_facecolor("0.9")
    pc = ax.pcolormesh(
        fields.x_vertices,
        fields.z_vertices,
        values[j],
        cmap=cmap,
        vmin=vmin,
        vmax=vmax,
        shading="flat",
        rasterized=True,
    )  # cells as pixels in the SVG, axes and text as vectors
    if quantity == "velocity":
        sel = (slice(None, None, step), slice(None, None, step))
        keep = concrete[j][sel]
        ax.quiver(
            fields.x_centres[sel][keep],
            fields.z_centres[sel][keep],
            fields.u[j][..., 0][sel][keep],
            fields.u[j][..., 1][sel][keep],
            color="w",
            scale=10.0 * max(vmax, 1e-9),
            width=0.006,
            headwidth=3.5,
        )
    elif values[j].count() and vmax - vmin > 1.0:
        levels = np.arange(np.ceil(vmin), np.floor(vmax) + 1.0, 1.0)
        ax.contour(
            fields.x_centres,
            fields.z_centres,
            np.ma.filled(values[j], np.nan),
            levels=levels,
            colors="k",
            linewidths=0.4,
            alpha=0.6,
        )
    ax.plot(fields.surface_x, fields.surface_z[j], color="k", lw=1.3)
    ax.axhline(fields.fill_height, color="0.3", lw=0.6, ls="--")
    ax.set_aspect("equal")
    text = f"t = {fields.times[j]:.2f} s"
    if abs(fields.times[j] - fields.wanted[j]) > 1e-6:
        text += f" (nearest write to {fields.wanted[j]:g} s)"
    if quantity == "pressure" and fields.hydrostatic_start and j == 0 and fields.times[j] == 0.0:
        text += ": hydrostatic, initial fill"
    ax.set_title(text, fontsize=9)
    return pc


def _label_field_axes(axes: Any, n: int, ncol: int) -> None:
    """Ticks and x labels on the lowest panel of each column, y labels on the first column;
    the ``axes`` beyond the ``n`` panels hidden."""
    from matplotlib.ticker import MaxNLocator

    for j in range(n):
        ax = axes.flat[j]
        ax.xaxis.set_major_locator(MaxNLocator(4))
        if j + ncol >= n:  # no panel below
            ax.set_xlabel("x [m]", fontsize=8)
            ax.xaxis.set_tick_params(labelbottom=True)
    for ax in axes[:, 0]:
        ax.set_ylabel("z [m]", fontsize=8)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")


def _fields_title(fields: Any, quantity: str, title: str) -> str:
    """The figure's title: what is drawn, the section and the Fig. 7 instants beyond the run."""
    what = "arrows: velocity vectors" if quantity == "velocity" else "thin lines: isobars every 1 kPa"
    where = f", {fields.section_note}" if fields.section_note else ""
    beyond = ""
    if fields.beyond:
        beyond = (
            f"\npaper Fig. 7 instants after the end of this run (t_end = {fields.t_end:g} s), not shown: "
            + ", ".join(f"{t:g} s" for t in fields.beyond)
        )
    return (
        f"{title} in the hopper (interFoam, paper Fig. 7 instants{where}); {what};\n"
        f"black line: free surface, dashed: rest level, grey: air{beyond}"
    )


def dambreak_figure(
    path: str | Path, T: np.ndarray, Z: np.ndarray, reference_T: Sequence[float], reference_Z: Sequence[float]
) -> Path:
    """The dam-break front against a measurement, in the dimensionless variables of
    Martin & Moyce (1952): ``T = t sqrt(2g/a)``, ``Z = x_front / a`` (``a``: the column's width)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.plot(T, Z, "-", label="spreadsim / interFoam")
    ax.plot(reference_T, reference_Z, "ko", label="Martin & Moyce (1952)")
    ax.set_xlabel("T = t √(2g/a) [-]")
    ax.set_ylabel("Z = x_front / a [-]")
    ax.legend()
    fig.tight_layout()
    out = save_figure(fig, Path(path))
    plt.close(fig)
    return out


def result_figures(result: Any, fields: Any, folder: Path) -> dict[str, str]:
    """The figures of a slosh result folder (:func:`spreadsim.slosh.outputs.write_outputs`'s
    ``figures``): snapshots, peak map, series, the animation and, with the section
    ``fields``, their velocity and pressure; returns name -> file in ``folder``."""
    files = {}
    snapshot_figure(result, folder / "snapshots.png")
    peak_map_figure(result, folder / "peak_map.png")
    series_figure(result, folder / "series.png")
    files.update(snapshots="snapshots.png", peak_map="peak_map.png", series="series.png")
    if animation_gif(result, folder / "slosh.gif") is not None:
        files["animation"] = "slosh.gif"
    if fields is not None:
        fields_figure(fields, folder / "velocity.png", "velocity")
        fields_figure(fields, folder / "pressure.png", "pressure")
        files.update(velocity="velocity.png", pressure="pressure.png")
    return files
