"""Figures of a design study: response-vs-variable scatter matrix, response surface,
Pareto front, sensitivity bars. Inputs are the computed :class:`StudyResult`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .save import save_figure

__all__ = ["plot_study", "plot_scatter_matrix", "plot_response_surface", "plot_pareto", "plot_sensitivity"]


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: Path, plt: Any) -> Path:
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
    return path


def _numeric(frame: pd.DataFrame, column: str) -> np.ndarray | None:
    values = pd.to_numeric(frame[column], errors="coerce").to_numpy(dtype=float)
    return values if np.isfinite(values).any() else None


def plot_scatter_matrix(frame: pd.DataFrame, names: list[str], responses: list[str], path: str | Path) -> Path:
    """Each response (rows) against each design variable (columns); feasible points
    blue, infeasible orange, failed/invalid points as red ticks on the x axis."""
    plt = _pyplot()
    ok = frame[frame["status"] == "ok"]
    bad = frame[frame["status"] != "ok"]
    fig, axes = plt.subplots(
        len(responses), len(names), figsize=(2.6 * len(names) + 1, 2.2 * len(responses) + 0.8), squeeze=False
    )
    feasible = ok["feasible"].to_numpy(dtype=bool)
    for i, resp in enumerate(responses):
        y = ok[resp].to_numpy(dtype=float)
        for j, name in enumerate(names):
            ax = axes[i, j]
            x = _numeric(ok, name)
            if x is None:
                x = pd.Categorical(ok[name].astype(str)).codes.astype(float)
            ax.scatter(x[feasible], y[feasible], s=6, alpha=0.6, color="C0", label="feasible")
            ax.scatter(x[~feasible], y[~feasible], s=6, alpha=0.6, color="C1", label="infeasible")
            xb = _numeric(bad, name) if len(bad) else None
            if xb is not None:
                ax.plot(xb, np.full_like(xb, np.nanmin(y) if y.size else 0.0), "|", color="C3", label="failed/invalid")
            if i == len(responses) - 1:
                ax.set_xlabel(name, fontsize=8)
            if j == 0:
                ax.set_ylabel(resp, fontsize=8)
            ax.tick_params(labelsize=7)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="upper right", fontsize=8)
    fig.suptitle(f"responses vs design variables ({len(ok)} ok, {len(bad)} failed/invalid)")
    return _save(fig, Path(path), plt)


def plot_response_surface(
    frame: pd.DataFrame, x_name: str, y_name: str, response: str, path: str | Path
) -> Path | None:
    """Filled contours of ``response`` over two variables (triangulated from the design
    points, other variables varying too); ``None`` when there are too few points."""
    ok = frame[frame["status"] == "ok"]
    x, y = _numeric(ok, x_name), _numeric(ok, y_name)
    z = ok[response].to_numpy(dtype=float)
    if x is None or y is None:
        return None
    good = np.isfinite(x) & np.isfinite(y) & np.isfinite(z)
    if good.sum() < 6 or np.ptp(x[good]) == 0 or np.ptp(y[good]) == 0:
        return None
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.8))
    try:
        cs = ax.tricontourf(x[good], y[good], z[good], levels=14, cmap="viridis")
    except (ValueError, RuntimeError):  # degenerate triangulation (e.g. collinear points)
        plt.close(fig)
        return None
    fig.colorbar(cs, ax=ax, label=response)
    ax.plot(x[good], y[good], "k.", ms=2, alpha=0.4)
    ax.set_xlabel(x_name)
    ax.set_ylabel(y_name)
    ax.set_title(f"response surface: {response}")
    return _save(fig, Path(path), plt)


def plot_pareto(frame: pd.DataFrame, objectives: list[str], front: list[dict[str, Any]], path: str | Path) -> Path:
    """All feasible points and the non-dominated set in the plane of the first two objectives."""
    plt = _pyplot()
    ok = frame[frame["feasible"]]
    a, b = objectives[:2]
    fig, ax = plt.subplots(figsize=(6, 4.8))
    ax.scatter(ok[a], ok[b], s=6, alpha=0.4, color="0.6", label="feasible points")
    if front:
        fa = np.array([p[a] for p in front], dtype=float)
        fb = np.array([p[b] for p in front], dtype=float)
        order = np.argsort(fa)
        ax.plot(fa[order], fb[order], "o-", color="C3", ms=4, label="non-dominated")
    ax.set_xlabel(a)
    ax.set_ylabel(b)
    ax.legend()
    ax.set_title("Pareto front")
    return _save(fig, Path(path), plt)


def plot_sensitivity(sensitivity: dict[str, Any], path: str | Path) -> Path | None:
    """Bars of Sobol indices (S1 and ST with confidence intervals) or one-at-a-time
    ranges, one panel per response."""
    responses = {k: v for k, v in sensitivity.get("responses", {}).items() if "error" not in v}
    if not responses:
        return None
    plt = _pyplot()
    n_cols = min(2, len(responses))
    n_rows = -(-len(responses) // n_cols)
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(5.2 * n_cols, 3.6 * n_rows + 0.4), squeeze=False)
    for ax in axes.flat[len(responses) :]:
        ax.set_visible(False)
    for ax, (resp, entry) in zip(axes.flat, responses.items()):
        names = entry["variables"]
        pos = np.arange(len(names))
        if sensitivity["method"] == "sobol":
            ax.bar(pos - 0.2, entry["S1"], 0.4, yerr=entry["S1_conf"], capsize=3, label="first order S1")
            ax.bar(pos + 0.2, entry["ST"], 0.4, yerr=entry["ST_conf"], capsize=3, label="total ST")
            ax.set_ylabel("Sobol index [-]")
            ax.legend(fontsize=8)
        else:
            ax.bar(pos, entry["range"], 0.6, color="C2")
            ax.set_ylabel("max - min over the sweep")
        ax.set_xticks(pos, [n.rsplit(".", 1)[-1] for n in names], rotation=20, ha="right", fontsize=8)
        ax.set_title(resp, fontsize=9)
    fig.suptitle("sensitivity: " + ("Sobol indices" if sensitivity["method"] == "sobol" else "one at a time"))
    return _save(fig, Path(path), plt)


def plot_study(result: Any, folder: str | Path) -> list[Path]:
    """Every figure that applies to a study result, into ``folder``; returns the paths."""
    folder = Path(folder)
    spec, frame = result.spec, result.frame
    paths: list[Path] = []
    names, responses = list(spec.names), list(spec.responses)
    if (frame["status"] == "ok").any():
        paths.append(plot_scatter_matrix(frame, names, responses, folder / "scatter_matrix.png"))
        ranged = [v.key for v in spec.variables if v.is_continuous]
        if len(ranged) >= 2:
            for resp in responses:
                p = plot_response_surface(
                    frame, ranged[0], ranged[1], resp, folder / f"response_surface_{resp.replace('.', '_')}.png"
                )
                if p is not None:
                    paths.append(p)
    if len(spec.objectives) >= 2:
        front = result.summary.get("best_designs", [])
        paths.append(plot_pareto(frame, [o.response for o in spec.objectives], front, folder / "pareto.png"))
    if result.sensitivity:
        p = plot_sensitivity(result.sensitivity, folder / "sensitivity.png")
        if p is not None:
            paths.append(p)
    return paths
