"""Figures of the vibration analysis, after the paper's Figs. 12–15, plus the maps."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .save import save_figure
from .timeseries import _pyplot, _save

if TYPE_CHECKING:
    from spreadsim.vibration.analysis import VibrationResults

__all__ = ["plot_vibration"]


#: most mode shapes drawn in Fig. 12 (a flexible multibody model has hundreds)
MAX_SHAPES = 12
#: most coordinates drawn per mode shape (those that move most)
MAX_COORDINATES = 10


def _unit(results: VibrationResults, name: str) -> str:
    return results.system.units.get(name, "")


def _in_band(results: VibrationResults) -> list[int]:
    """Oscillatory modes inside the analysed frequency band."""
    f_max = results.summary.frequency_range_hz[1]
    d = results.damped
    return [int(k) for k in d.oscillatory if d.frequencies_hz[k] <= f_max]


def _mode(results: VibrationResults, k: int) -> str:
    """``"mode <number>: <name>"`` of damped mode ``k`` (its column), as every output numbers
    and names it (:func:`~spreadsim.vibration.naming.numbered_modes`)."""
    mode = results.modes[k]
    return f"mode {mode.number}: {mode.name}"


def _modes_figure(results: VibrationResults, path: Path, plt) -> Path:
    if getattr(results, "sketch", None) is not None:
        return _modes_on_machine(results, path, plt)
    return _modes_bars(results, path, plt)


def _modes_on_machine(results: VibrationResults, path: Path, plt) -> Path:
    """Fig. 12: each oscillatory mode in the band drawn as the displaced machine."""
    from .machine import draw_machine

    d = results.damped
    osc = _in_band(results)[:MAX_SHAPES]
    n = max(len(osc), 1)
    cols = min(n, 3)
    rows = int(np.ceil(n / cols))
    fig = plt.figure(figsize=(5.2 * cols, 4.0 * rows + 0.8))
    for i, k in enumerate(osc):
        ax = fig.add_subplot(rows, cols, i + 1, projection="3d")
        draw_machine(ax, results.sketch, d.shapes[:, k], fontsize=7)
        ax.set_title(
            f"{_mode(results, k)}\n{d.frequencies_hz[k]:.3g} Hz, ζ = {d.damping_ratios[k]:.3g}",
            fontsize=9,
        )
    above = len([k for k in d.oscillatory if d.frequencies_hz[k] > results.summary.frequency_range_hz[1]])
    fig.suptitle(
        f"{results.summary.model or ''}: mode shapes up to {results.summary.frequency_range_hz[1]:g} Hz on the machine "
        f"(cf. paper Fig. 12); {above} mode(s) above the band not drawn",
        fontsize=11,
    )
    fig.subplots_adjust(left=0.01, right=0.97, bottom=0.02, top=1 - 0.9 / (4.0 * rows + 0.8), wspace=0.08, hspace=0.18)
    save_figure(fig, path)
    plt.close(fig)
    return path


def _modes_bars(results: VibrationResults, path: Path, plt) -> Path:
    """Fig. 12 of a model without a machine drawing: the coordinates of each shape."""
    d = results.damped
    osc = _in_band(results)[:MAX_SHAPES]
    n = max(len(osc), 1)
    cols = min(n, 3)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.4 * cols, 3.4 * rows), squeeze=False)
    # large models: the coordinates that move most in the shown modes
    weight = np.max(np.abs(d.shapes[:, osc]), axis=1) if osc else np.ones(len(results.system.coordinates))
    keep = np.sort(np.argsort(-weight)[:MAX_COORDINATES])
    coords = [results.system.coordinates[i] for i in keep]
    units = [_unit(results, c) for c in coords]
    for ax, k in zip(axes.flat, osc):
        shape = d.shapes[keep, k]
        ax.bar(range(len(coords)), shape.real, color=["C3" if v < 0 else "C0" for v in shape.real])
        ax.set_xticks(
            range(len(coords)),
            [f"{c} [{u}]" if u else c for c, u in zip(coords, units)],
            fontsize=6,
            rotation=60,
            ha="right",
        )
        ax.set_ylim(-1.1, 1.1)
        ax.axhline(0, color="k", lw=0.5)
        ax.set_title(
            f"{_mode(results, k)}: {d.frequencies_hz[k]:.3g} Hz, ζ = {d.damping_ratios[k]:.3g}",
            fontsize=9,
        )
        ax.set_ylabel("shape (max = 1) [-]", fontsize=8)
    for ax in list(axes.flat)[len(osc) :]:
        ax.axis("off")
    fig.suptitle(
        f"{results.summary.model or ''}: mode shapes up to {results.summary.frequency_range_hz[1]:g} Hz (cf. paper Fig. 12)"
    )
    return _save(fig, path, plt)


def _frf_figure(results: VibrationResults, path: Path, plt) -> Path:
    ds = results.dataset
    s = results.summary
    h = ds["frf_magnitude"].sel(output=s.frf_output, input=s.frf_input)
    ph = ds["frf_phase"].sel(output=s.frf_output, input=s.frf_input)
    f = ds["frequency"].values
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    ax1.loglog(f, h, color="C0")
    ax1.plot(
        [s.frf_peak_frequency_hz],
        [s.frf_peak_magnitude],
        "o",
        color="C3",
        label=f"peak {s.frf_peak_frequency_hz:.3g} Hz",
    )
    marked = [k for k in results.damped.oscillatory if f[0] <= results.damped.frequencies_hz[k] <= f[-1]]
    for i, k in enumerate(marked):
        ax1.axvline(
            results.damped.frequencies_hz[k],
            color="0.7",
            lw=0.6,
            ls=":",
            label="natural frequencies" if i == 0 else None,
        )
    ax1.set_xlim(f[0], f[-1])
    ax1.set_ylabel(f"|H| [{s.frf_peak_unit}]")
    ax1.legend(fontsize=8)
    ax2.semilogx(f, ph, color="C1")
    ax2.set_ylabel("phase [deg]")
    ax2.set_xlabel("frequency [Hz]")
    fig.suptitle(f"{s.model or ''}: FRF {s.frf_output} / {s.frf_input} of the hopper centroid (cf. paper Fig. 13)")
    return _save(fig, path, plt)


def _psd_figure(results: VibrationResults, path: Path, plt) -> Path:
    ds = results.dataset
    s = results.summary
    unit = s.psd_output_unit
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.loglog(ds["frequency"], ds["output_psd"], color="C0", label="linear model |H|² S_u")
    if "welch_psd" in ds:
        fw = ds["welch_frequency"].values
        keep = fw > 0
        lo, hi = ds.attrs["welch_confidence_lo"], ds.attrs["welch_confidence_hi"]
        w = ds["welch_psd"].values[keep]
        ax.loglog(
            fw[keep],
            w,
            color="C1",
            lw=0.8,
            label=f"Welch, simulated ({s.random_response_check['segments']} segments)",
        )
        ax.fill_between(fw[keep], w * lo, w * hi, color="C1", alpha=0.2, label="99 % confidence band")
        ax.set_xlim(ds["frequency"].values[0], ds["frequency"].values[-1])
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"PSD of {s.psd_output} [({unit})²/Hz]")
    ax.legend()
    ax.set_title(f"{s.model or ''}: PSD of {s.psd_output} under white {s.frf_input} (cf. paper Fig. 14)")
    return _save(fig, path, plt)


#: modes shown by name in Fig. 15 (the largest shares of the variance)
TOP_CONTRIBUTIONS = 8
#: smallest share of the variance [%] of a mode shown by name in Fig. 15
MIN_SHARE_PERCENT = 0.5


def _participation_figure(results: VibrationResults, path: Path, plt) -> Path:
    ds = results.dataset
    s = results.summary
    all_shares = 100 * ds["variance_share"].values
    top = [
        int(k) for k in np.argsort(-np.abs(all_shares))[:TOP_CONTRIBUTIONS] if abs(all_shares[k]) >= MIN_SHARE_PERCENT
    ]
    top.sort(key=lambda k: -all_shares[k])
    rest = float(sum(all_shares[k] for k in range(len(all_shares)) if k not in top))
    direct = 100 * s.variance_share_direct
    names = [f"{_mode(results, k)} ({results.damped.frequencies_hz[k]:.3g} Hz)" for k in top]
    names += [f"{len(all_shares) - len(top)} other modes", "direct (feed-through)"]
    values = [all_shares[k] for k in top] + [rest, direct]
    colours = [f"C{i % 10}" for i in range(len(top))] + ["0.7", "0.5"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(13, 5.2), gridspec_kw={"width_ratios": [1.0, 1.15]})
    y = np.arange(len(values))[::-1]
    ax1.barh(y, values, color=colours)
    ax1.set_yticks(y, names, fontsize=8)
    ax1.axvline(0, color="k", lw=0.5)
    for yi, v in zip(y, values):
        ax1.text(max(v, 0.0), yi, f" {v:.3g} %", va="center", ha="left", fontsize=7)
    ax1.set_xlabel(f"share of the variance of {s.psd_output} [%]")
    ax1.set_xlim(min(0.0, min(values)) * 1.25 - 1, max(values) * 1.25 + 1)
    ax1.set_title(
        f"under white {s.frf_input}: modes with a share ≥ {MIN_SHARE_PERCENT:g} % (at most {TOP_CONTRIBUTIONS}); all sum to 100 %",
        fontsize=9,
    )
    f = ds["frequency"].values
    total = ds["frf_magnitude"].sel(output=s.frf_output, input=s.frf_input).values
    floor = 1e-4 * float(total.max())
    for i, k in enumerate(top[:6]):
        curve = ds["modal_frf_magnitude"].values[k]
        if curve.max() > floor:
            ax2.loglog(f, curve, lw=0.9, color=colours[i], label=f"{_mode(results, k)}")
    ax2.loglog(f, total, color="k", lw=1.4, label="total")
    ax2.set_xlim(f[0], f[-1])
    ax2.set_ylim(bottom=floor)
    ax2.set_title(f"contributions of the largest to H({s.frf_output}/{s.frf_input})", fontsize=9)
    ax2.set_xlabel("frequency [Hz]")
    ax2.set_ylabel(f"|H_k| [{s.frf_peak_unit}]")
    ax2.legend(fontsize=7, loc="lower left")
    fig.suptitle(f"{s.model or ''}: modal participation (cf. paper Fig. 15)")
    fig.tight_layout()
    return _save(fig, path, plt)


def _maps_figure(results: VibrationResults, path: Path, plt) -> Path:
    """Frequencies vs trolley position and fill level: one line per tracked mode (MAC),
    one colour and name per mode in both panels; crossings and veerings marked; the
    modes above the analysis band are counted, not drawn."""
    import json

    from spreadsim.vibration.naming import track_names

    maps = results.maps
    f_max = results.summary.frequency_range_hz[1]
    shown: dict[str, list[int]] = {}
    for name, m in maps.items():
        f = m["natural_frequency"].values
        shown[name] = [j for j in range(f.shape[1]) if np.any(f[:, j] > 0) and np.min(f[:, j]) <= f_max]
    order: list[str] = []
    for name, m in maps.items():
        f = m["natural_frequency"].values
        for j in sorted(shown[name], key=lambda j: float(np.min(f[:, j]))):
            n = track_names(m, name)[j]
            if n not in order:
                order.append(n)
    cmap = plt.get_cmap("tab20")
    style = {n: (cmap(i % 20), "-" if i < 20 else "--") for i, n in enumerate(order)}
    fig, axes = plt.subplots(1, len(maps), figsize=(5.6 * len(maps) + 3.2, 5.0), squeeze=False)
    marks: dict[str, Any] = {}
    for ax, (name, m) in zip(axes.flat, maps.items()):
        v = m[name].values
        f = m["natural_frequency"].values
        names = track_names(m, name)
        for j in shown[name]:
            colour, ls = style[names[j]]
            ax.plot(v, f[:, j], marker="o", ls=ls, ms=3, lw=1.2, color=colour)
        for e in json.loads(m.attrs.get("events", "[]")):
            a, b = (t - 1 for t in e["tracks"])
            if a not in shown[name] or b not in shown[name]:
                continue
            p = e["point"]
            if e["kind"] == "crossing":
                x = 0.5 * (v[p - 1] + v[p])
                y = np.sqrt(np.mean(f[p - 1 : p + 1, a]) * np.mean(f[p - 1 : p + 1, b]))
                marks["crossing"] = ax.plot([x], [y], "x", color="k", ms=8, mew=1.5, ls="none")[0]
            else:
                marks["veering"] = ax.plot(
                    [v[p]], [np.sqrt(f[p, a] * f[p, b])], "o", mfc="none", mec="k", ms=14, mew=1.2, ls="none"
                )[0]
        above = f.shape[1] - len(shown[name]) - int(np.sum(np.all(f == 0, axis=0)))
        ax.axhline(f_max, color="0.5", lw=0.8, ls=":")
        ax.set_title(
            f"band up to {f_max:g} Hz (dotted); {above} stiffer modes above it not drawn (mode table)", fontsize=8
        )
        ax.set_yscale("log")
        drawn = f[:, shown[name]]
        if drawn.size:
            ax.set_ylim(0.7 * float(drawn[drawn > 0].min()), 1.6 * f_max)
        ax.set_xlabel("trolley position x [m]" if name == "position" else "fill level (1 = full) [-]")
        ax.set_ylabel("natural frequency [Hz]")
        ax.grid(alpha=0.3, which="both")
    handles = [plt.Line2D([], [], color=style[n][0], ls=style[n][1], marker="o", ms=3) for n in order]
    labels = list(order)
    for kind, h in marks.items():
        handles.append(h)
        labels.append(kind)
    fig.legend(handles, labels, loc="center right", fontsize=7, frameon=False)
    fig.suptitle(f"{results.summary.model or ''}: natural frequencies while the machine works (modes followed by MAC)")
    fig.tight_layout(rect=(0, 0, 1 - 3.2 / (5.6 * len(maps) + 3.2), 1))
    return _save_keep(fig, path, plt)


def _save_keep(fig, path: Path, plt) -> Path:
    """Save without a new tight layout (the figure's own margins)."""
    save_figure(fig, path)
    plt.close(fig)
    return path


def _energy_figure(results: VibrationResults, path: Path, plt) -> Path:
    ds = results.dataset
    families = [f for f in ("kinetic", "potential", "dissipation") if f"energy_share_{f}" in ds]
    osc = _in_band(results)
    fig, axes = plt.subplots(1, len(families), figsize=(5 * len(families), 4.2), squeeze=False)
    for ax, fam in zip(axes.flat, families):
        share = ds[f"energy_share_{fam}"].values[osc]
        parts = ds[f"part_{fam}"].values
        bottom = np.zeros(len(osc))
        for j, part in enumerate(parts):
            ax.bar(range(len(osc)), share[:, j], bottom=bottom, label=str(part))
            bottom += share[:, j]
        ax.set_xticks(
            range(len(osc)), [f"{results.damped.frequencies_hz[k]:.3g} Hz" for k in osc], rotation=45, fontsize=7
        )
        ax.set_ylabel(f"{fam} energy share [%]")
        ax.legend(fontsize=7)
    fig.suptitle(f"{results.summary.model or ''}: modal energy distribution per part")
    fig.tight_layout()
    return _save(fig, path, plt)


def plot_vibration(results: VibrationResults, folder: str | Path) -> list[Path]:
    """Write the vibration figures into ``folder``; returns their paths.

    ``fig12_modes.png``, ``fig13_frf.png``, ``fig14_psd.png``,
    ``fig15_participation.png``, and when available ``modal_energy.png`` (models
    that give per-part matrices), ``frequency_maps.png`` and, for a model with a
    geometry (multibody), ``machine_model.png`` (the machine with its parts numbered,
    cf. Figs. 9, 11). Fig. 12 draws the modes on the machine when the results have a
    machine sketch, else the coordinates of each shape as bars.
    """
    plt = _pyplot()
    folder = Path(folder)
    paths = [
        _modes_figure(results, folder / "fig12_modes.png", plt),
        _frf_figure(results, folder / "fig13_frf.png", plt),
        _psd_figure(results, folder / "fig14_psd.png", plt),
        _participation_figure(results, folder / "fig15_participation.png", plt),
    ]
    if any(f"energy_share_{f}" in results.dataset for f in ("kinetic", "potential", "dissipation")):
        paths.append(_energy_figure(results, folder / "modal_energy.png", plt))
    if results.maps:
        paths.append(_maps_figure(results, folder / "frequency_maps.png", plt))
    if getattr(results, "sketch", None) is not None and results.mode_files is not None:
        from .machine import machine_figure

        paths.append(machine_figure(results.sketch, folder / "machine_model.png", plt))
    return paths
