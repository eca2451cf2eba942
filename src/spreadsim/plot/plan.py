"""Figures of ``spreadsim plan``: each profile's command and sway, and the shapers'
residual-vibration sensitivity."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .save import save_figure

__all__ = ["plot_plan"]

_COLORS = {"trapezoid": "0.35", "zv": "tab:blue", "zvd": "tab:green", "ei": "tab:orange"}


def plot_plan(
    results: list[Any],
    sensitivity: dict[str, np.ndarray],
    ratios: np.ndarray,
    fills: dict[str, np.ndarray] | None,
    fill_levels: list[float],
    axis: str,
    folder: Path,
) -> list[Path]:
    """``moves.png`` (command speed and hopper sway of each profile on flex7),
    ``sensitivity.png`` (residual against frequency ratio) and ``fill.png`` (residual
    against fill level); returns the written files."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    with_series = [r for r in results if r.series]
    if with_series:
        fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True, constrained_layout=True)
        for r in with_series:
            label = f"{r.name}: move {r.row['move_time_s']:.2f} s, residual {np.degrees(r.row['flex7_residual_sway_rad']):.2f}°"
            ax1.plot(r.series["t"], r.series["speed"], color=_COLORS.get(r.name), label=label)
            ax2.plot(r.series["t"], np.degrees(r.series["sway"]), color=_COLORS.get(r.name))
        ax1.set_ylabel(f"{'trolley' if axis == 'x' else 'cart'} speed [m/s]")
        ax2.set_ylabel(f"sway θ_{axis} [deg]")
        ax2.set_xlabel("time t [s]")
        ax1.legend(fontsize=8, loc="upper right")
        ax1.set_title("Move profiles on the flex7 model: command speed and hopper sway")
        for ax in (ax1, ax2):
            ax.grid(alpha=0.3)
        paths.append(folder / "moves.png")
        save_figure(fig, paths[-1])
        plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4.2), constrained_layout=True)
    for name, v in sensitivity.items():
        ax.plot(ratios, 100.0 * v, color=_COLORS.get(name), label=name)
    ax.axhline(5.0, color="0.6", lw=0.8, ls="--")
    ax.set_xlim(ratios[0], ratios[-1])
    ax.set_ylim(0.0, 105.0)
    ax.set_xlabel("mode frequency / design frequency [-]")
    ax.set_ylabel("residual vibration [% of the trapezoid's]")
    ax.set_title("Shaper sensitivity (Singer & Seering 1990); dashed: 5 %")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    paths.append(folder / "sensitivity.png")
    save_figure(fig, paths[-1])
    plt.close(fig)
    if fills:
        fig, ax = plt.subplots(figsize=(7, 4.2), constrained_layout=True)
        for name, v in fills.items():
            ax.plot(100.0 * np.asarray(fill_levels), 100.0 * v, "o-", color=_COLORS.get(name), label=name)
        ax.set_xlabel("hopper fill [% of the scenario's concrete]")
        ax.set_ylabel("residual sway [% of the trapezoid's]")
        ax.set_title("Residual sway of each shaper (designed at the scenario's fill) over the fill")
        ax.set_ylim(bottom=0.0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        paths.append(folder / "fill.png")
        save_figure(fig, paths[-1])
        plt.close(fig)
    return paths
