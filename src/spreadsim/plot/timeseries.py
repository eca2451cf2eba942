"""Figures of an analytic-model simulation: motion, sway, drive forces, beam deflection."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from .save import save_figure

__all__ = ["plot_simulation"]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_simulation(ds: xr.Dataset, folder: str | Path) -> list[Path]:
    """Write ``motion.png``, ``sway.png``, ``forces.png`` (and ``deflection.png`` for
    flex7) into ``folder``; returns the paths."""
    plt = _pyplot()
    folder = Path(folder)
    t = ds["t"].values
    title = ds.attrs.get("model", "")
    paths = []

    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.5))
    ax1.plot(t, ds["x"], label="trolley x")
    ax1.plot(t, ds["y"], label="cart y")
    ax1.set_ylabel("position [m]")
    ax1.legend()
    ax2.plot(t, ds["x_dot"], label="trolley dx/dt")
    ax2.plot(t, ds["y_dot"], label="cart dy/dt")
    ax2.set_ylabel("speed [m/s]")
    ax2.set_xlabel("time t [s]")
    ax2.legend()
    fig.suptitle(f"{title}: motion")
    paths.append(_save(fig, folder / "motion.png", plt))

    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.5))
    ax1.plot(t, np.degrees(ds["theta_x"]), label="theta_x")
    ax1.plot(t, np.degrees(ds["theta_y"]), label="theta_y")
    ax1.set_ylabel("sway angle [deg]")
    ax1.legend()
    ax2.plot(t, (ds["l"] - ds["l"].values[0]) * 1e3, color="C2")
    ax2.set_ylabel("l - l(0) [mm]")
    ax2.set_xlabel("time t [s]")
    fig.suptitle(f"{title}: hopper sway and suspension length")
    paths.append(_save(fig, folder / "sway.png", plt))

    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(t, ds["f_x"] / 1e3, label="f_x (trolley)")
    ax.plot(t, ds["f_y"] / 1e3, label="f_y (cart)")
    ax.set_ylabel("drive force [kN]")
    ax.set_xlabel("time t [s]")
    ax.legend()
    ax.set_title(f"{title}: drive forces")
    paths.append(_save(fig, folder / "forces.png", plt))

    if "z" in ds:
        fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.5))
        ax1.plot(t, ds["z"] * 1e3, label="trolley z")
        ax1.plot(t, ds["deflection_left"] * 1e3, "--", label="left beam under wheels")
        ax1.plot(t, ds["deflection_right"] * 1e3, ":", label="right beam under wheels")
        ax1.set_ylabel("vertical displacement [mm]")
        ax1.legend()
        ax2.plot(t, np.degrees(ds["theta_M"]) * 60, color="C3")
        ax2.set_ylabel("trolley roll theta_M [arcmin]")
        ax2.set_xlabel("time t [s]")
        fig.suptitle(f"{title}: beam deflection and trolley roll")
        paths.append(_save(fig, folder / "deflection.png", plt))
    return paths


def _save(fig, path: Path, plt) -> Path:
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
    return path
