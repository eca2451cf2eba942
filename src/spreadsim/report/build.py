"""``OUT/report.html``: one self-contained page built from the results of ``spreadsim run``.

Everything comes from files in ``OUT``: ``summary.json`` (run record, versions, merged
stage summaries), ``scenario.json``, each stage folder's ``summary.json`` and figures,
and the ``equations`` stage's rendered equations. Images are embedded as data URIs, so
the page can be mailed on its own; it loads nothing from the network.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import json
import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .scenario_table import scenario_rows

__all__ = ["build_report", "Check", "comparison_rows", "FIGURE_CAPTIONS"]

#: Caption of figures by ``stage/file`` (``*/file`` for any stage); a stage can add its
#: own with ``summary["figures"] = {"file.png": "caption"}``.
FIGURE_CAPTIONS: dict[str, str] = {
    "slosh/snapshots.png": "Fig. 7 analogue: concrete (phase fraction) in the hopper section at t = 0, 0.5, 1.5, 2.5, 3.5 and 4 s.",
    "slosh/velocity.png": "Fig. 7 instants: the concrete's velocity in the hopper section (magnitude and vectors) with the free surface.",
    "slosh/pressure.png": "Fig. 7 instants: the concrete's pressure in the hopper section (isobars every 1 kPa) with the free surface.",
    "slosh/peak_map.png": "Fig. 8 analogue: free surface at its highest with the observation section and the peak height above the rest level.",
    "slosh/series.png": "Surface elevation at the walls and observation sections, wall loads and concrete volume over time.",
    "slosh/slosh.gif": "Animation of the concrete surface.",
    "beam/mesh.png": "Fig. 10 analogue: hexahedral mesh of the cart beam (I-beam + guide rail + rack).",
    "beam/modes.png": "Mode shapes of the supported beam along the rail line (lateral u_y and vertical u_z), with their frequencies.",
    "beam/moving_load.png": "Beam deflection: mid-span deflection under the trolley weight crossing the beam, dynamic against static.",
    "*/motion.png": "Motion: trolley and cart position and speed.",
    "*/sway.png": "Hopper sway angles and sway displacement.",
    "*/forces.png": "Drive forces of the motors.",
    "*/deflection.png": "Beam deflection under the trolley (z) and trolley roll.",
    "*/modes.png": "Fig. 12 analogue: modal distribution (natural frequencies and mode shapes).",
    "*/frf.png": "Fig. 13 analogue: frequency response of the hopper centroid.",
    "*/psd.png": "Fig. 14 analogue: power spectral density of the vertical acceleration of the hopper centroid.",
    "*/participation.png": "Fig. 15 analogue: modal participation factors.",
    "*/stress.png": "Beam stress.",
}

#: Report sections per stage: title and what it corresponds to in the paper.
SECTION_TITLES: dict[str, tuple[str, str]] = {
    "simulate_rigid5": ("Motion of the 5-DOF liquid-solid model", "paper §4, eq. 9: motion, sway and drive-force curves"),
    "simulate_flex7": ("Motion of the rigid-flexible model", "paper §5: beam deflection, trolley roll, sway and drive forces"),
    "slosh": ("Liquid-solid coupling: concrete free surface", "paper §7, Figs. 7 and 8"),
    "beam": ("Beam FE chain: mesh, modes, Craig-Bampton reduction", "paper §8, Fig. 10 and the modal neutral file"),
    "multibody": ("Rigid-flexible multibody model", "paper §8, Figs. 9 and 11: motion, forces, beam stress and deformation"),
    "plan": ("Motion planning: input-shaped moves", "beyond the paper: the shaped move against the trapezoid (Singer & Seering 1990; docs/motion.md)"),
    "vibration": ("Vibration analysis", "paper §8, Figs. 12-15: modes, FRF, PSD, modal participation"),
}

STATUS_TEXT = {
    "ran": "ran", "cached": "reused (cache)", "kept": "kept (not selected, current)", "skipped": "skipped",
    "not run": "not run", "failed": "FAILED", "interrupted": "interrupted",
}

MAX_EMBED_BYTES = 8 * 2**20


@dataclass(frozen=True)
class Check:
    """One row of the comparison table.

    ``reference`` is the paper's value or the analytic value; ``tolerance`` the relative
    (or, with ``absolute``, the absolute) deviation counted as agreement (None: shown only).
    """

    group: str
    quantity: str
    ours: float | None
    reference: float | None
    reference_source: str
    unit: str
    tolerance: float | None = None
    absolute: bool = False
    note: str = ""

    @property
    def deviation(self) -> float | None:
        if self.ours is None or self.reference is None:
            return None
        if self.absolute:
            return self.ours - self.reference
        return self.ours / self.reference - 1.0 if self.reference != 0 else None

    @property
    def verdict(self) -> str:
        d = self.deviation
        if self.tolerance is None:
            return "–" if d is not None else "n/a"
        if d is None:
            return "n/a"
        return "agrees" if abs(d) <= self.tolerance else "differs"


def _num(value: Any) -> float | None:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _sway_frequency(folder: Path, after: float) -> float | None:
    """Sway frequency [Hz] of ``theta_x`` after ``after`` s, from zero crossings of the time series."""
    import numpy as np

    path = folder / "timeseries.csv"
    if not path.is_file():
        return None
    with path.open(encoding="utf-8") as fh:
        header = fh.readline().strip().split(",")
    names = next((n for n in (("t_s", "theta_x_rad"), ("t", "theta_x")) if set(n) <= set(header)), None)  # (t, theta_x): before units
    if names is None:
        return None
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=(header.index(names[0]), header.index(names[1])))
    t, th = data[:, 0], data[:, 1]
    keep = t > after
    t, th = t[keep], th[keep] - np.mean(th[keep]) if keep.any() else th[keep]
    if t.size < 10:
        return None
    s = np.sign(th)
    idx = np.nonzero((s[:-1] < 0) & (s[1:] >= 0))[0]
    if idx.size < 3:
        return None
    tc = t[idx] - th[idx] * (t[idx + 1] - t[idx]) / (th[idx + 1] - th[idx])
    return float((idx.size - 1) / (tc[-1] - tc[0]))


def _surface_ratio_after(folder: Path, side: str, t_after: float) -> float | None:
    """Largest ``|eta|`` at the observation section after ``t_after`` relative to its overall peak."""
    import numpy as np

    path = folder / "surface.csv"
    if not path.is_file():
        return None
    with path.open(encoding="utf-8") as fh:
        header = fh.readline().strip().split(",")
    column = f"eta_{side}_obs_m"
    if "t_s" not in header or column not in header:
        return None
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=(header.index("t_s"), header.index(column)), ndmin=2)
    t, eta = data[:, 0], np.abs(data[:, 1])
    late = t >= t_after
    if not late.any() or eta.max() <= 0:
        return None
    return float(eta[late].max() / eta.max())


def comparison_rows(out: Path, stages: dict[str, Any], scenario: dict[str, Any], fast: bool) -> list[Check]:
    """The paper's numbers and the analytic checks, against the results in ``out``."""
    rows: list[Check] = []
    sl = stages.get("slosh")
    if sl:
        t_end = _num(sl.get("t_end_s"))
        rows.append(Check("paper §7 (Fig. 7)", "time of the highest concrete surface", _num(sl.get("peak_time_s")), 0.5,
                          "paper: t = 0.5 s", "s", None, True, "observation section; paper's COMSOL run, viscosity 20 Pa s"))
        settle = _num(sl.get("settle_time_s"))
        note = "time after which the surface stays within 5 % of its peak"
        if settle is None and t_end is not None and t_end < 2.5:
            note = f"not reached: this run simulated {t_end:g} s (--fast); the full run simulates 4 s"
        elif settle is None and t_end is not None:
            note = f"not settled: the surface still exceeds 5 % of its peak at the end of the {t_end:g} s simulated"
        rows.append(Check("paper §7 (Fig. 7)", "surface flat (settled)", settle, 2.5, "paper: by t = 2.5 s", "s", None, True, note))
        ratio = _surface_ratio_after(out / "slosh", str(sl.get("peak_side", "left")), 2.5)
        if ratio is not None:
            rows.append(Check("paper §7 (Fig. 7)", "largest surface elevation after 2.5 s / its peak", ratio, None,
                              "paper: 'tends to flatten obviously' by 2.5 s", "", None, False,
                              "same observation section; a flat surface gives a small ratio"))
        rows.append(Check("paper §7 (Fig. 8)", "peak height above the rest level", _num(sl.get("peak_height_m")), None,
                          "paper: shown, not given", "m"))
        rows.append(Check("analytic", "first slosh mode vs inviscid potential theory", _num(sl.get("first_mode_hz")),
                          _num(sl.get("first_mode_potential_theory_hz")), "f = sqrt(g k tanh(k h))/(2π), k = π/W", "Hz", None, False,
                          f"viscous concrete (damping ratio {_num(sl.get('first_mode_damping_ratio')) or float('nan'):.2f}) lowers and damps the mode"))
        rows.append(Check("conservation", "concrete volume change over the run", _num(sl.get("volume_change_max_rel")), 0.0,
                          "exact: 0", "", 1e-3, True))
    bm = stages.get("beam")
    if bm:
        first = bm.get("first_frequency_by_class_hz") or {}
        an = bm.get("analytic_ss_hz") or {}
        support = bm.get("support", "simply_supported")
        if support == "simply_supported":
            for cls, key, label in (("vertical_bending", "vertical_bending_1_hz", "1st vertical bending"),
                                    ("lateral_bending", "lateral_bending_1_hz", "1st lateral bending"),
                                    ("torsion", "torsion_1_hz", "1st torsion")):
                rows.append(Check("analytic", f"beam {label}, 3D FE vs Timoshenko/Vlasov formula", _num(first.get(cls)), _num(an.get(key)),
                                  "simply supported beam formula", "Hz", 0.03))
        cb = bm.get("craig_bampton") or {}
        rows.append(Check("reduction", "Craig-Bampton vs full FE, first 10 modes (max error)", _num(cb.get("max_relative_error_first_10")), 0.0,
                          "full model", "", 0.01, True))
        rows.append(Check("mesh", "beam mesh volume vs section area × span", _num(bm.get("mesh_volume_relative_error")), 0.0,
                          "exact geometry", "", 1e-6, True))
    g = _num((scenario.get("environment") or {}).get("gravity")) or 9.80665
    machine = scenario.get("machine") or {}
    length = _num((machine.get("hopper") or {}).get("length"))
    f_pendulum = math.sqrt(g / length) / (2 * math.pi) if length else None
    f_time: dict[str, float | None] = {}
    for name in ("simulate_rigid5", "simulate_flex7"):
        sm = stages.get(name)
        if not sm or not length:
            continue
        model = name.split("_")[1]
        f_time[model] = _sway_frequency(out / name, (_num(sm.get("move_end_s")) or 0.0) + 1.0)
        rows.append(Check("analytic", f"{model}: residual sway frequency vs pendulum sqrt(g/l)/2π", f_time[model],
                          f_pendulum, "pendulum on a held trolley", "Hz", 0.03, False, "the servo-held trolley is not rigidly fixed: slightly lower"))
    vib = stages.get("vibration") or {}
    total_mass = (_num((machine.get("trolley") or {}).get("mass")) or 0.0) + (_num((machine.get("hopper") or {}).get("mass")) or 0.0)
    for model, info in sorted((vib.get("models") or {}).items()):
        if not isinstance(info, dict):
            continue
        labels, freqs = info.get("mode_labels") or [], info.get("frequencies_hz") or []
        sway = next((_num(f) for f, lab in zip(freqs, labels) if lab == "sway X"), None)
        if sway is not None:
            rows.append(Check("analytic", f"vibration {model}: sway X mode vs pendulum sqrt(g/l)/2π", sway, f_pendulum,
                              "pendulum on a held trolley", "Hz", 0.03, False, "the servo-held trolley is not rigidly fixed: slightly lower"))
            if f_time.get(model) is not None:
                rows.append(Check("cross-check", f"vibration {model}: sway X mode vs the time-domain simulation", sway, f_time[model],
                                  f"simulate_{model}: residual sway after the move", "Hz", 0.03))
        eff = _num((info.get("effective_mass_total_kg") or {}).get("X"))
        if eff is not None and total_mass > 0:
            rows.append(Check("conservation", f"vibration {model}: total effective mass in X vs M + m", eff, total_mass,
                              "trolley + hopper mass", "kg", 1e-6))
    for name, summary in stages.items():  # checks a stage reports itself
        for c in summary.get("checks") or [] if isinstance(summary, dict) else []:
            if isinstance(c, dict) and "quantity" in c:
                rows.append(Check(str(c.get("group", name)), str(c["quantity"]), _num(c.get("ours")), _num(c.get("reference")),
                                  str(c.get("reference_source", "")), str(c.get("unit", "")), _num(c.get("tolerance")),
                                  bool(c.get("absolute", False)), str(c.get("note", ""))))
    return rows


# --------------------------------------------------------------------------- html pieces
def _e(value: Any) -> str:
    return html.escape(str(value), quote=True)


def _fmt(value: Any) -> str:
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if value == 0:
            return "0"
        if abs(value) >= 1e5 or abs(value) < 1e-3:
            return f"{value:.4g}"
        return f"{value:.4g}"
    if isinstance(value, list):
        text = json.dumps(value)
        return text if len(text) <= 60 else text[:57] + "…"
    return str(value)


def _data_uri(path: Path) -> str:
    kind = {"png": "image/png", "gif": "image/gif", "svg": "image/svg+xml", "jpg": "image/jpeg"}[path.suffix.lstrip(".").lower()]
    return f"data:{kind};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def _img(path: Path, alt: str, cls: str = "fig") -> str:
    if path.stat().st_size > MAX_EMBED_BYTES:
        return f'<p class="note">{_e(path.name)} is too large to embed ({path.stat().st_size / 2**20:.1f} MiB): see <code>{_e(path)}</code>.</p>'
    return f'<img class="{cls}" src="{_data_uri(path)}" alt="{_e(alt)}">'


#: Captions by a word in the file name, for stages that write figures under their own names.
KEYWORD_CAPTIONS: tuple[tuple[str, str], ...] = (
    ("frf", "Fig. 13 analogue: frequency response of the hopper centroid."),
    ("psd", "Fig. 14 analogue: power spectral density of the vertical acceleration of the hopper centroid."),
    ("participation", "Fig. 15 analogue: modal participation factors."),
    ("modal_energy", "Modal energy: share of each part in the kinetic and potential energy of every mode."),
    ("frequency_maps", "Natural frequencies against the trolley position and the concrete fill level."),
    ("modes", "Fig. 12 analogue: modal distribution (natural frequencies and mode shapes)."),
    ("stress", "Beam stress."),
    ("deflection", "Beam deflection."),
)


def _caption(stage: str, rel: str, own: dict[str, str]) -> str:
    name = rel.rsplit("/", 1)[-1]
    sub = rel.rsplit("/", 1)[0] + ": " if "/" in rel else ""
    text = own.get(rel) or own.get(name) or FIGURE_CAPTIONS.get(f"{stage}/{rel}") or FIGURE_CAPTIONS.get(f"*/{name}")
    if text is None:
        text = next((c for word, c in KEYWORD_CAPTIONS if word in name.lower()), f"{name} written by the {stage} stage.")
    return sub + text


def _figure_files(folder: Path) -> list[Path]:
    """Images in ``folder`` and its direct subfolders (per-model results)."""
    found = [p for p in folder.iterdir() if p.is_file()]
    for sub in sorted(p for p in folder.iterdir() if p.is_dir()):
        found += [p for p in sub.iterdir() if p.is_file()]
    return [p for p in found if p.suffix.lower() in (".png", ".gif", ".svg")]


def _figures(out: Path, stage: str, summary: dict[str, Any], extra: Iterable[tuple[Path, str]] = (), counter: list[int] | None = None) -> str:
    folder = out / stage
    own = summary.get("figures") if isinstance(summary.get("figures"), dict) else {}
    known = [k.split("/", 1)[1] for k in FIGURE_CAPTIONS if k.startswith(f"{stage}/")]

    def order(p: Path) -> tuple:
        rel = p.relative_to(folder).as_posix()
        return (rel.count("/"), p.parent.name, known.index(rel) if rel in known else len(known), rel)

    files = sorted(_figure_files(folder), key=order)
    items = [(p, _caption(stage, p.relative_to(folder).as_posix(), own)) for p in files] + list(extra)
    t_end = _num(summary.get("t_end_s"))
    if stage == "slosh" and t_end is not None and t_end < 4.0:
        note = f" This run simulated {t_end:g} s: only the times within it are shown."
        items = [(p, c + note if p.name == "snapshots.png" else c) for p, c in items]
    parts = []
    for path, caption in items:
        if counter is not None:
            counter[0] += 1
        num = f"Figure {counter[0]}. " if counter is not None else ""
        parts.append(f'<figure>{_img(path, caption)}<figcaption>{_e(num)}{_e(caption)} '
                     f'<span class="file">({_e(path.relative_to(out) if path.is_relative_to(out) else path.name)})</span></figcaption></figure>')
    if not parts:
        return '<p class="note">This stage wrote no figures.</p>'
    return "\n".join(parts)


def _scalars(summary: dict[str, Any], limit: int = 40) -> str:
    rows = []
    for key in sorted(summary):
        value = summary[key]
        if key in ("provenance", "figures", "files") or isinstance(value, dict):
            continue
        if isinstance(value, list) and (len(value) > 12 or any(isinstance(v, (dict, list)) for v in value)):
            continue
        rows.append(f"<tr><td><code>{_e(key)}</code></td><td>{_e(_fmt(value))}</td></tr>")
        if len(rows) >= limit:
            break
    if not rows:
        return ""
    return '<details><summary>Key numbers (summary.json)</summary><table class="kv">' + "".join(rows) + "</table></details>"


CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;margin:0 auto;max-width:1180px;padding:0 24px 60px;color:#1d2330;line-height:1.45}
h1{margin-top:28px}h2{border-bottom:2px solid #d6dbe4;padding-bottom:4px;margin-top:38px}
table{border-collapse:collapse;margin:10px 0;font-size:14px}th,td{border:1px solid #d6dbe4;padding:4px 8px;text-align:left;vertical-align:top}
th{background:#eef1f6}td.num{text-align:right;font-variant-numeric:tabular-nums}
.badge{display:inline-block;border-radius:3px;padding:0 6px;font-size:12px;font-weight:600}
.paper{background:#dcefdc;color:#145214}.assumed{background:#fde9c8;color:#7a4a00}.standard{background:#dde7f7;color:#123a75}.setting{background:#eceff3;color:#555}
tr.changed td{background:#fff7d6}.ok{color:#145214;font-weight:600}.bad{color:#9b1c1c;font-weight:600}
.status-failed{color:#9b1c1c;font-weight:700}.status-ran{color:#145214}.status-cached{color:#123a75}
figure{margin:18px 0}img.fig{max-width:100%;border:1px solid #e3e6ec}figcaption{font-size:14px;color:#333}
.file{color:#777;font-size:12px}.eq{overflow-x:auto;margin:6px 0 14px}.eq img{display:block}
.eqlabel{font-size:13px;color:#555;margin-top:10px}.note{color:#555;font-style:italic}
.error{border:2px solid #9b1c1c;background:#fdecec;padding:10px 14px}pre{white-space:pre-wrap;font-size:12px;background:#f6f7f9;padding:8px}
nav ol{columns:2;font-size:14px}table.kv td:first-child{white-space:nowrap}
"""


def _section(anchor: str, title: str, body: str, toc: list[tuple[str, str]]) -> str:
    toc.append((anchor, title))
    return f'<section id="{anchor}"><h2>{_e(title)}</h2>\n{body}\n</section>'


def _scenario_section(values: dict[str, Any]) -> str:
    rows = scenario_rows(values)
    n_assumed = sum(r.source == "assumed" for r in rows)
    n_paper = sum(r.source == "paper" for r in rows)
    n_changed = sum(r.changed for r in rows)
    body = [f"<p>{len(rows)} values in SI units: <span class='badge paper'>paper</span> {n_paper} printed in Zhang et al. (2021), "
            f"<span class='badge assumed'>assumed</span> {n_assumed} our assumption for a typical heavy-duty spreader (reason given), "
            f"<span class='badge setting'>setting</span> numerical and model settings. "
            f"{n_changed} value(s) differ from the built-in paper scenario (highlighted).</p>",
            "<table><tr><th>key</th><th>value</th><th>unit</th><th>source</th><th>meaning / reason</th></tr>"]
    for r in rows:
        source = r.source or "setting"
        cls = source if source in ("paper", "assumed", "standard") else "setting"
        value = _fmt(r.value) + (f" <span class='note'>(paper scenario: {_e(_fmt(r.default))})</span>" if r.changed else "")
        meaning = _e(r.description) + (f"<br><span class='note'>{_e(r.reason)}</span>" if r.reason else "")
        body.append(f"<tr class='{'changed' if r.changed else ''}'><td><code>{_e(r.key)}</code></td><td class='num'>{value}</td>"
                    f"<td>{_e(r.unit)}</td><td><span class='badge {cls}'>{_e(source)}</span></td><td>{meaning}</td></tr>")
    body.append("</table>")
    return "\n".join(body)


def _equations_section(out: Path, present: bool) -> str:
    folder = out / "equations"
    index = folder / "equations.json"
    if not present or not index.is_file():
        return '<p class="note">The equations stage did not run in this output folder; <code>spreadsim equations --format latex</code> prints them.</p>'
    doc = json.loads(index.read_text(encoding="utf-8"))
    parts = ["<p>Euler–Lagrange equations derived with sympy (<code>spreadsim equations --format latex</code>), "
             "typeset with matplotlib mathtext; each model is</p>"]
    head = doc.get("headline") or {}
    if head.get("image") and (folder / head["image"]).is_file():
        parts.append(f'<div class="eq">{_img(folder / head["image"], head.get("latex", ""), "eqimg")}</div>')
    model = None
    for eq in doc.get("equations", []):
        if eq["model"] != model:
            model = eq["model"]
            parts.append(f"<h3>{_e(model)}</h3><p class='file'>LaTeX source: equations/{_e(model)}.tex</p>")
        label = eq["label"].replace("\\theta", "θ")
        what = f"energy {label}" if eq["kind"] == "energy" else f"equation of motion of {label}"
        parts.append(f"<div class='eqlabel'>{_e(what)}</div>")
        image = eq.get("image")
        if image and (folder / image).is_file():
            parts.append(f'<div class="eq">{_img(folder / image, eq["latex"][:200], "eqimg")}</div>')
        else:
            parts.append(f"<pre class='latex'>{_e(eq['latex'])}</pre>")
    return "\n".join(parts)


def _comparison_section(checks: list[Check]) -> str:
    if not checks:
        return '<p class="note">No stage with a number to compare ran in this output folder.</p>'
    rows = ["<table><tr><th>group</th><th>quantity</th><th>ours</th><th>reference</th><th>source of the reference</th>"
            "<th>deviation</th><th>verdict</th><th>note</th></tr>"]
    for c in checks:
        d = c.deviation
        dev = "–" if d is None else (f"{d:+.3g} {c.unit}" if c.absolute else f"{100 * d:+.2f} %")
        verdict = c.verdict
        cls = "ok" if verdict == "agrees" else ("bad" if verdict == "differs" else "")
        tol = "" if c.tolerance is None else (f" (±{c.tolerance:g} {c.unit})" if c.absolute else f" (±{100 * c.tolerance:g} %)")
        rows.append(f"<tr><td>{_e(c.group)}</td><td>{_e(c.quantity)}</td><td class='num'>{_e(_fmt(c.ours))} {_e(c.unit)}</td>"
                    f"<td class='num'>{_e(_fmt(c.reference))} {_e(c.unit) if c.reference is not None else ''}</td><td>{_e(c.reference_source)}</td>"
                    f"<td class='num'>{_e(dev)}</td><td class='{cls}'>{_e(verdict)}{_e(tol)}</td><td>{_e(c.note)}</td></tr>")
    rows.append("</table>")
    return "\n".join(rows)


def _chain_status(doc: dict[str, Any]) -> str:
    """The chain's state as the results show it: a ``running`` summary whose process is
    gone was killed; a summary older than a stage result is from another run."""
    import os

    status = str(doc.get("status", "unknown"))
    if status == "running":
        pid = doc.get("pid")
        alive = False
        if isinstance(pid, int) and pid > 0:
            try:
                os.kill(pid, 0)
                alive = True
            except ProcessLookupError:
                alive = False
            except PermissionError:
                alive = True
        started = doc.get("started_utc", "?")
        return (f"running (the run started {started} is still writing this folder)" if alive else
                f"incomplete: the run started {started} was stopped before it finished (killed); results below may mix "
                "that run's scenario with earlier ones — run spreadsim run again")
    return status


def _coupling_comparison(summary: dict[str, Any]) -> str:
    """The multibody stage's one-way (paper route) against two-way run, side by side."""
    cmp = summary.get("oneway_vs_twoway")
    if not isinstance(cmp, dict) or not cmp.get("quantities"):
        return ""
    labels = {"peak_theta_x_rad": "peak sway angle θ_x", "peak_hopper_sway_m": "peak hopper sway", "max_beam_deflection_m": "largest rail deflection",
              "max_stress_Pa": "largest beam stress", "max_cart_wheel_force_N": "largest cart wheel force", "min_wheel_force_N": "smallest trolley wheel force"}
    rows = ["<table><tr><th>quantity</th><th>one-way (paper route)</th><th>two-way</th><th>one-way − two-way</th></tr>"]
    for key, q in cmp["quantities"].items():
        diff = q.get("difference_rel")
        rows.append(f"<tr><td>{_e(labels.get(key, key))} [{_e(q['unit'])}]</td><td class='num'>{_e(_fmt(q['oneway']))}</td>"
                    f"<td class='num'>{_e(_fmt(q['twoway']))}</td><td class='num'>{'–' if diff is None else _e(f'{100 * diff:+.1f} %')}</td></tr>")
    rows.append("</table>")
    two = summary.get("twoway") or {}
    worst = cmp.get("max_sway_difference_rel")
    return ("<h3>The paper's one-way assumption: one-way against two-way coupling</h3>"
            f"<p>One-way: {_e(summary.get('concrete_loads', ''))}. Two-way: {_e(two.get('concrete_loads', ''))}. "
            + (f"Largest sway-angle difference over the run: {100 * worst:.0f} % of the two-way peak. " if worst is not None else "")
            + "The one-way loads cannot feel the hopper's sway; where the concrete is a large part of the hopper mass its reaction "
              "detunes the pendulum (docs/multibody.md).</p>" + "".join(rows))


def _mass(value: Any) -> str:
    """An effective mass [kg] for the table: round-off below 1 g shown as 0."""
    v = _num(value)
    return "–" if v is None else ("0" if abs(v) < 1e-3 else f"{v:.4g}")


def _mode_tables(summary: dict[str, Any]) -> str:
    """Table of modes of each vibration model (``mode_table`` of its summary): number,
    name, frequency, damping ratio, kind, effective masses, where the potential energy is;
    the modes above the analysis band listed apart, and the crossings and veerings of the
    frequency maps."""
    parts = []
    for model, info in (summary.get("models") or {}).items():
        if not isinstance(info, dict) or not info.get("mode_table"):
            continue
        band = _num(info.get("analysis_band_hz"))
        rows = ["<table><tr><th>mode</th><th>name</th><th>frequency [Hz]</th><th>damping ratio [-]</th><th>kind</th>"
                "<th>effective mass X [kg]</th><th>Y [kg]</th><th>Z [kg]</th><th>potential energy mostly in</th></tr>"]
        for r in info["mode_table"]:
            rows.append(f"<tr><td class='num'>{_e(r['mode'])}</td><td>{_e(r['name'])}</td><td class='num'>{_e(_fmt(_num(r['frequency_hz'])))}</td>"
                        f"<td class='num'>{_e(_fmt(_num(r['damping_ratio'])))}</td><td>{_e(r['kind'])}</td>"
                        + "".join(f"<td class='num'>{_e(_mass(r.get(f'effective_mass_{d}_kg')))}</td>" for d in "XYZ")
                        + f"<td>{_e(r.get('potential_energy_in', '') if r['kind'] == 'oscillatory' else '–')}</td></tr>")
        rows.append("</table>")
        above = info.get("modes_above_band") or {}
        extra = ""
        if above.get("count"):
            lo, hi = (above.get("frequency_range_hz") or [None, None])[:2]
            items = "".join(f"<li>{_e(m['mode'])}: {_e(m['name'])}, {_e(_fmt(_num(m['frequency_hz'])))} Hz"
                            f"{' (' + _e(m['potential_energy_in']) + ')' if m.get('potential_energy_in') else ''}</li>" for m in above.get("modes", []))
            extra = (f"<details><summary>{_e(above['count'])} modes above the band, {_e(_fmt(_num(lo)))}–{_e(_fmt(_num(hi)))} Hz "
                     f"(stiff contact and constraint modes, higher beam modes): not drawn in the figures</summary><ul>{items}</ul></details>")
        events = []
        for name in ("position", "fill"):
            for ev in info.get(f"{name}_map_events") or []:
                where = ev.get(name)
                at = f"{_fmt(where[0])}–{_fmt(where[1])}" if isinstance(where, list) else _fmt(where)
                events.append(f"{ev['kind']} of {ev['modes'][0]} and {ev['modes'][1]} at {name} {at}")
        ev_text = (f"<p>Frequency maps (modes followed by MAC): {_e('; '.join(events))}.</p>" if events else "")
        parts.append(f"<h3>Modes of {_e(model)} up to {_e(_fmt(band))} Hz</h3>"
                     "<p>Damped modes in the analysis band (<code>vibration.f_max</code>), named from where their kinetic "
                     "energy is; effective masses of the undamped mode of the same shape; all modes in "
                     f"<code>vibration/{_e(model)}/mode_table.csv</code>.</p>" + "".join(rows) + extra + ev_text)
    return "".join(parts)


def _data_flow(stages: dict[str, Any]) -> str:
    """What each stage took from the others, and which concrete loads and slosh model the
    multibody and vibration stages used (the summaries' ``inputs``, ``concrete_loads`` and
    ``slosh_model``)."""
    rows = []
    for name, summary in stages.items():
        for artifact, info in (summary.get("inputs") or {}).items():
            rows.append(f"<tr><td>{_e(name)}</td><td><code>{_e(artifact)}</code></td><td>{_e(info.get('from', ''))}</td>"
                        f"<td><code>{_e(str(info.get('sha256', ''))[:12])}</code></td></tr>")
    notes = []
    mb = stages.get("multibody") or {}
    if mb.get("concrete_loads"):
        notes.append(f"<li>Multibody concrete loads: {_e(mb['concrete_loads'])}.</li>")
    for name, summary in (("multibody", mb), *((f"vibration ({m})", s) for m, s in ((stages.get("vibration") or {}).get("models") or {}).items())):
        src = summary.get("slosh_model") if isinstance(summary, dict) else None
        if isinstance(src, dict) and src.get("source") not in (None, "none"):
            why = f" — {src['reason']}" if src.get("reason") else ""
            notes.append(f"<li>{_e(name)} slosh model: {_e(src['source'])}{_e(why)}.</li>")
    if not rows and not notes:
        return ""
    table = ("<table><tr><th>stage</th><th>took</th><th>from</th><th>SHA-256</th></tr>" + "".join(rows) + "</table>") if rows else ""
    return "<h3>Results handed between stages</h3>" + table + (f"<ul>{''.join(notes)}</ul>" if notes else "")


def build_report(out: str | Path, html_path: str | Path | None = None) -> Path:
    """Write the report of the results in ``out`` (default ``out/report.html``).

    Parameters
    ----------
    out
        Output folder of ``spreadsim run`` (with ``summary.json`` and ``scenario.json``).
    html_path
        Where to write the page.

    Returns
    -------
    Path
        The written HTML file.
    """
    from .. import stages as stages_module
    from ..scenario import ScenarioError, parse_scenario

    out = Path(out).resolve()
    doc = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    raw = json.loads((out / "scenario.json").read_text(encoding="utf-8")) if (out / "scenario.json").is_file() else {}
    try:
        scenario = parse_scenario(raw).to_dict()
    except ScenarioError:
        scenario = raw
    stages: dict[str, Any] = doc.get("stages", {})
    run = {r["name"]: r for r in doc.get("run", [])}
    fast = bool(doc.get("fast"))
    names = [s.name for s in stages_module.STAGES]
    names += [n for n in run if n not in names]
    descriptions = {s.name: s.description for s in stages_module.STAGES}
    toc: list[tuple[str, str]] = []
    sections: list[str] = []
    counter = [0]

    # ---- run overview
    rows = ["<table><tr><th>stage</th><th>what</th><th>status</th><th>wall time</th><th>cache key</th><th>log</th></tr>"]
    for n in names:
        r = run.get(n, {"status": "not run", "key": "", "message": ""})
        status = r.get("status", "not run")
        wall = r.get("wall_time_s")
        log = r.get("log")
        log_cell = f'<a href="{_e(log)}">{_e(log)}</a>' if log and (out / log).is_file() else "–"
        note = f"<br><span class='note'>{_e(r.get('message', ''))}</span>" if r.get("message") else ""
        rows.append(f"<tr><td><a href='#stage-{_e(n)}'>{_e(n)}</a></td><td>{_e(descriptions.get(n, r.get('description', '')))}</td>"
                    f"<td class='status-{_e(status.split()[0])}'>{_e(STATUS_TEXT.get(status, status))}{note}</td>"
                    f"<td class='num'>{_e(_fmt(wall)) + ' s' if wall is not None else '–'}</td><td><code>{_e(r.get('key', ''))}</code></td><td>{log_cell}</td></tr>")
    rows.append("</table>")
    status = _chain_status(doc)
    overview = [f"<p>Chain status: <b>{_e(status)}</b>{' — fast mode (coarse meshes, short times)' if fast else ''}; "
                f"wall time of this run {_e(_fmt(doc.get('wall_time_s')))} s. Cached stages show the wall time of the run that computed them.</p>"]
    err = doc.get("error")
    if err:
        overview.append(f"<div class='error'><b>Stage {_e(err.get('stage'))} failed:</b> {_e(err.get('reason'))}"
                        f"<pre>{_e(err.get('log_tail', ''))}</pre>Earlier stages' results are complete and are reused by the next run.</div>")
    sections.append(_section("run", "Run overview", "\n".join(overview + rows) + _data_flow(stages), toc))
    sections.append(_section("scenario", "Scenario", _scenario_section(scenario) if scenario else "<p class='note'>scenario.json missing.</p>", toc))
    sections.append(_section("equations", "Equations of motion", _equations_section(out, "equations" in stages), toc))
    checks = comparison_rows(out, stages, scenario, fast)
    sections.append(_section("comparison", "Comparison with the paper and analytic checks", _comparison_section(checks), toc))
    for n in names:
        if n == "equations":
            continue
        title, paper = SECTION_TITLES.get(n, (n, descriptions.get(n, "")))
        if n not in stages:
            r = run.get(n, {})
            why = r.get("message") or "not selected"
            body = f"<p class='note'>Stage <code>{_e(n)}</code> did not run in this output folder ({_e(STATUS_TEXT.get(r.get('status', 'not run'), 'not run'))}: {_e(why)}); this section is empty.</p>"
        else:
            extra: list[tuple[Path, str]] = []
            if n == "beam" and (out / "beam" / "beam_modal.npz").is_file() and not (out / "beam" / "mesh.png").is_file():
                from .figures import beam_mesh_figure

                files = out / "report_files"
                files.mkdir(exist_ok=True)
                mesh_png = files / "beam_mesh.png"
                if not mesh_png.is_file() or mesh_png.stat().st_mtime < (out / "beam" / "beam_modal.npz").stat().st_mtime:
                    beam_mesh_figure(out / "beam" / "beam_modal.npz", mesh_png)
                extra.append((mesh_png, FIGURE_CAPTIONS["beam/mesh.png"]))
            body = (f"<p>{_e(paper)}. Results in <code>{_e(n)}/</code>.</p>" + _figures(out, n, stages[n], extra, counter)
                    + _coupling_comparison(stages[n]) + (_mode_tables(stages[n]) if n == "vibration" else "") + _scalars(stages[n]))
        sections.append(_section(f"stage-{n}", title, body, toc))
    # ---- versions and timings
    vers = doc.get("versions", {})
    vt = "<table><tr><th>component</th><th>version</th></tr>" + "".join(f"<tr><td>{_e(k)}</td><td>{_e(v)}</td></tr>" for k, v in vers.items()) + "</table>"
    tt = ["<table><tr><th>stage</th><th>wall time [s]</th><th>computed in this run</th></tr>"]
    for n in names:
        r = run.get(n, {})
        if r.get("wall_time_s") is not None:
            tt.append(f"<tr><td>{_e(n)}</td><td class='num'>{_fmt(r['wall_time_s'])}</td><td>{'yes' if r.get('status') == 'ran' else 'no (' + _e(r.get('status')) + ')'}</td></tr>")
    tt.append(f"<tr><th>this run</th><th class='num'>{_e(_fmt(doc.get('wall_time_s')))}</th><th></th></tr></table>")
    prov = doc.get("provenance", {})
    sections.append(_section("versions", "Versions and timings", vt + "\n".join(tt) +
                             f"<p class='file'>scenario hash {_e(prov.get('scenario_hash', ''))}, host {_e(prov.get('host', ''))}, "
                             f"run started {_e(doc.get('started_utc', ''))}.</p>", toc))
    nav = "<nav><ol>" + "".join(f"<li><a href='#{a}'>{_e(t)}</a></li>" for a, t in toc) + "</ol></nav>"
    now = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    page = (
        "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width, initial-scale=1'>"
        f"<title>spreadsim report — {_e(prov.get('scenario_name', scenario.get('name', '')))}</title><style>{CSS}</style></head><body>"
        f"<h1>spreadsim report: {_e(scenario.get('name', prov.get('scenario_name', '')))}</h1>"
        f"<p>{_e(scenario.get('description', ''))}. Dynamics of the concrete spreader after Zhang et al. (2021), "
        f"computed by spreadsim {_e(vers.get('spreadsim', ''))}; page built {now} from the results in <code>{_e(out)}</code>.</p>"
        f"{nav}{''.join(sections)}</body></html>\n"
    )
    target = Path(html_path) if html_path is not None else out / "report.html"
    target.write_text(page, encoding="utf-8")
    return target
