"""Figures of the vibration analysis, after the paper's Figs. 12–15, plus the maps."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .timeseries import _pyplot, _save

if TYPE_CHECKING:
    from ..vibration.analysis import VibrationResults

__all__ = ["plot_vibration"]


#: most mode shapes drawn in Fig. 12 (a flexible multibody model has hundreds)
MAX_SHAPES = 12
#: most coordinates drawn per mode shape (those that move most)
MAX_COORDINATES = 10


def _unit(results: VibrationResults, name: str) -> str:
    return results.system.units.get(name, "")


def _in_band(results: VibrationResults) -> list[int]:
    """Oscillatory modes inside the analysed frequency band."""
    f_max = results.summary["frequency_range_hz"][1]
    d = results.damped
    return [int(k) for k in d.oscillatory if d.frequencies_hz[k] <= f_max]


def _modes_figure(results: VibrationResults, path: Path, plt) -> Path:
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
        ax.set_xticks(range(len(coords)), [f"{c} [{u}]" if u else c for c, u in zip(coords, units)], fontsize=6, rotation=60, ha="right")
        ax.set_ylim(-1.1, 1.1)
        ax.axhline(0, color="k", lw=0.5)
        ax.set_title(f"{d.labels[k]}: {d.frequencies_hz[k]:.3g} Hz, ζ = {d.damping_ratios[k]:.3g}", fontsize=9)
        ax.set_ylabel("shape (max = 1) [-]", fontsize=8)
    for ax in list(axes.flat)[len(osc) :]:
        ax.axis("off")
    fig.suptitle(f"{results.summary.get('model', '')}: mode shapes up to {results.summary['frequency_range_hz'][1]:g} Hz (cf. paper Fig. 12)")
    return _save(fig, path, plt)


def _frf_figure(results: VibrationResults, path: Path, plt) -> Path:
    ds = results.dataset
    s = results.summary
    h = ds["frf_magnitude"].sel(output=s["frf_output"], input=s["frf_input"])
    ph = ds["frf_phase"].sel(output=s["frf_output"], input=s["frf_input"])
    f = ds["frequency"].values
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    ax1.loglog(f, h, color="C0")
    ax1.plot([s["frf_peak_frequency_hz"]], [s["frf_peak_magnitude"]], "o", color="C3", label=f"peak {s['frf_peak_frequency_hz']:.3g} Hz")
    for k in results.damped.oscillatory:
        ax1.axvline(results.damped.frequencies_hz[k], color="0.7", lw=0.6, ls=":")
    ax1.set_ylabel(f"|H| [{s['frf_peak_unit']}]")
    ax1.legend()
    ax2.semilogx(f, ph, color="C1")
    ax2.set_ylabel("phase [deg]")
    ax2.set_xlabel("frequency [Hz]")
    fig.suptitle(f"{s.get('model', '')}: FRF {s['frf_output']} / {s['frf_input']} of the hopper centroid (cf. paper Fig. 13)")
    return _save(fig, path, plt)


def _psd_figure(results: VibrationResults, path: Path, plt) -> Path:
    ds = results.dataset
    s = results.summary
    unit = s["psd_output_unit"]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.loglog(ds["frequency"], ds["output_psd"], color="C0", label="linear model |H|² S_u")
    if "welch_psd" in ds:
        fw = ds["welch_frequency"].values
        keep = fw > 0
        lo, hi = ds.attrs["welch_confidence_lo"], ds.attrs["welch_confidence_hi"]
        w = ds["welch_psd"].values[keep]
        ax.loglog(fw[keep], w, color="C1", lw=0.8, label=f"Welch, simulated ({s['random_response_check']['segments']} segments)")
        ax.fill_between(fw[keep], w * lo, w * hi, color="C1", alpha=0.2, label="99 % confidence band")
        ax.set_xlim(ds["frequency"].values[0], ds["frequency"].values[-1])
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"PSD of {s['psd_output']} [({unit})²/Hz]")
    ax.legend()
    ax.set_title(f"{s.get('model', '')}: PSD of {s['psd_output']} under white {s['frf_input']} (cf. paper Fig. 14)")
    return _save(fig, path, plt)


def _participation_figure(results: VibrationResults, path: Path, plt) -> Path:
    ds = results.dataset
    s = results.summary
    d = results.damped
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5))
    all_shares = ds["variance_share"].values
    shown = [k for k in range(len(d.labels)) if d.kinds[k] != "oscillatory" or k in _in_band(results)]
    rest = float(sum(all_shares[k] for k in range(len(d.labels)) if k not in shown))
    shares = [100 * all_shares[k] for k in shown] + [100 * rest, 100 * s["variance_share_direct"]]
    names = [f"{k + 1}: {d.labels[k]}" for k in shown] + ["modes above the band", "direct (feed-through)"]
    ax1.bar(range(len(shares)), shares, color=["C2"] * (len(shares) - 2) + ["0.7", "0.5"])
    ax1.set_xticks(range(len(shares)), names, rotation=60, ha="right", fontsize=7)
    ax1.set_ylabel(f"share of variance of {s['psd_output']} [%]")
    ax1.set_title(f"under white {s['frf_input']}; shares sum to 100 %", fontsize=9)
    f = ds["frequency"].values
    total = ds["frf_magnitude"].sel(output=s["frf_output"], input=s["frf_input"]).values
    floor = 1e-6 * float(total.max())
    for k in _in_band(results)[:MAX_SHAPES]:
        curve = ds["modal_frf_magnitude"].values[k]
        if curve.max() > floor:
            ax2.loglog(f, curve, lw=0.9, label=f"{k + 1}: {d.labels[k]}")
    ax2.loglog(f, total, color="k", lw=1.4, label="total")
    ax2.set_ylim(bottom=floor)
    ax2.set_title(f"mode contributions to H({s['frf_output']}/{s['frf_input']}); modes below 1e-6 of the peak omitted", fontsize=9)
    ax2.set_xlabel("frequency [Hz]")
    ax2.set_ylabel(f"|H_k| [{s['frf_peak_unit']}]")
    ax2.legend(fontsize=7)
    fig.suptitle(f"{s.get('model', '')}: modal participation (cf. paper Fig. 15)")
    fig.tight_layout()
    return _save(fig, path, plt)


def _maps_figure(results: VibrationResults, path: Path, plt) -> Path:
    maps = results.maps
    fig, axes = plt.subplots(1, len(maps), figsize=(6 * len(maps), 4.5), squeeze=False)
    for ax, (name, m) in zip(axes.flat, maps.items()):
        v = m[name].values
        f = m["natural_frequency"].values
        labels = m["mode_label"].values
        f_max = results.summary["frequency_range_hz"][1]
        for j in range(f.shape[1]):
            if np.all(f[:, j] == 0) or np.min(f[:, j]) > f_max:
                continue
            ax.plot(v, f[:, j], "o-", ms=3, label=str(labels[0, j]))
        ax.set_yscale("log")
        ax.set_xlabel("trolley position x [m]" if name == "position" else "fill level [fraction of full]")
        ax.set_ylabel("natural frequency [Hz]")
        ax.legend(fontsize=7)
    fig.suptitle(f"{results.summary.get('model', '')}: natural frequencies while the machine works")
    return _save(fig, path, plt)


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
        ax.set_xticks(range(len(osc)), [f"{results.damped.frequencies_hz[k]:.3g} Hz" for k in osc], rotation=45, fontsize=7)
        ax.set_ylabel(f"{fam} energy share [%]")
        ax.legend(fontsize=7)
    fig.suptitle(f"{results.summary.get('model', '')}: modal energy distribution per part")
    fig.tight_layout()
    return _save(fig, path, plt)


def plot_vibration(results: VibrationResults, folder: str | Path) -> list[Path]:
    """Write the vibration figures into ``folder``; returns their paths.

    ``fig12_modes.png``, ``fig13_frf.png``, ``fig14_psd.png``,
    ``fig15_participation.png``, and when available ``modal_energy.png`` (models
    that give per-part matrices) and ``frequency_maps.png``.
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
    return paths
