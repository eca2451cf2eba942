"""``OUT/report.html``: one self-contained page built from the results of ``spreadsim run``.

Everything comes from files in ``OUT``: ``summary.json`` (run record, versions),
``scenario.json``, the ``summary.json`` and figures of each stage folder whose result
the run kept, and the ``equations`` stage's rendered equations. A file it cannot read
(missing, not JSON) or a stage summary changed since its stage wrote it (its SHA-256,
recorded in the stage folder's ``.complete`` marker, differs) is said in one line each
and on the page; the rest of the page is built. Images are embedded as data URIs, so
the page can be mailed on its own; it loads nothing from the network.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import json
import sys
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from spreadsim.records import Check, Summary
from spreadsim.results import result_changes
from spreadsim.summaries import (
    BeamSummary,
    CouplingRoutes,
    EquationsSummary,
    MultibodySummary,
    OnewayValidity,
    PlanSummary,
    RouteRow,
    SimulationSummary,
    SloshSummary,
    VibrationStageSummary,
    VibrationSummary,
)
from spreadsim.verdicts import finite_number

from .scenario_table import DOCS_SCENARIO, scenario_rows

__all__ = [
    "build_report",
    "stage_summaries",
    "verdict_rows",
    "overall_verdict",
    "fast_mode_changes",
    "stage_record",
    "STAGE_RECORDS",
    "VerdictRow",
    "FIGURE_CAPTIONS",
]

#: Caption of figures by ``stage/file`` (``*/file`` for any stage); a stage can add its
#: own with ``summary["figures"] = {"file.png": "caption"}``.
FIGURE_CAPTIONS: dict[str, str] = {
    "slosh/snapshots.png": "Fig. 7 analogue: concrete (phase fraction) in the hopper section at t = 0, 0.5, 1.5, 2.5, 3.5 and 4 s.",
    "slosh/velocity.png": "Fig. 7 instants: the concrete's velocity in the hopper section (magnitude and vectors) with the free surface.",
    "slosh/pressure.png": "Fig. 7 instants: the concrete's pressure in the hopper section (isobars every 1 kPa) with the free surface.",
    "slosh/peak_map.png": (
        "Fig. 8 analogue: free surface at its highest with the observation section "
        "and the peak height above the rest level."
    ),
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
    "simulate_rigid5": (
        "Motion of the 5-DOF liquid-solid model",
        "paper §4, eq. 9: motion, sway and drive-force curves",
    ),
    "simulate_flex7": (
        "Motion of the rigid-flexible model",
        "paper §5: beam deflection, trolley roll, sway and drive forces",
    ),
    "slosh": ("Liquid-solid coupling: concrete free surface", "paper §7, Figs. 7 and 8"),
    "beam": ("Beam FE chain: mesh, modes, Craig-Bampton reduction", "paper §8, Fig. 10 and the modal neutral file"),
    "multibody": (
        "Rigid-flexible multibody model",
        "paper §8, Figs. 9 and 11: motion, forces, beam stress and deformation",
    ),
    "plan": (
        "Motion planning: input-shaped moves",
        "beyond the paper: the shaped move against the trapezoid (Singer & Seering 1990; docs/motion.md)",
    ),
    "vibration": ("Vibration analysis", "paper §8, Figs. 12-15: modes, FRF, PSD, modal participation"),
}

STATUS_TEXT = {
    "ran": "ran",
    "cached": "reused (cache)",
    "kept": "kept (not selected, current)",
    "skipped": "skipped",
    "not run": "not run",
    "failed": "FAILED",
    "failed checks": "FAILED its checks (result kept)",
    "interrupted": "interrupted",
}

MAX_EMBED_BYTES = 8 * 2**20

#: The statuses of a stage whose result is in its folder after the run (``ran``,
#: ``cached``, ``kept``: :data:`spreadsim.chain.plan.USABLE`; ``failed checks``: kept,
#: marked failed, its failed checks shown in the verdict table).
PRESENT_STATUSES = ("ran", "cached", "kept", "failed checks")


#: The record type of each stage's ``summary.json``: the report parses every stage summary
#: into its record (:func:`stage_record`; a stage not listed: the generic
#: :class:`~spreadsim.records.Summary` of the stage protocol's keys) and reads its
#: attributes, so a key renamed in a stage is a field its record misses
#: (tests/test_report_build.py parses the fast chain's summaries strictly).
STAGE_RECORDS: dict[str, type[Summary]] = {
    "equations": EquationsSummary,
    "simulate_rigid5": SimulationSummary,
    "simulate_flex7": SimulationSummary,
    "slosh": SloshSummary,
    "beam": BeamSummary,
    "multibody": MultibodySummary,
    "vibration": VibrationStageSummary,
    "plan": PlanSummary,
}


def stage_record(stage: str, data: Mapping[str, Any], *, strict: bool = False) -> Summary:
    """The summary of ``stage`` (a ``summary.json``'s object) as its record (:data:`STAGE_RECORDS`).

    ``strict``: refuse a summary without a field its record always has
    (:class:`~spreadsim.records.MissingFields`); else a missing field reads as None.
    """
    return STAGE_RECORDS.get(stage, Summary).from_json(data, strict=strict)


@dataclass(frozen=True)
class VerdictRow:
    """One row of the verdict table: a check of a stage's summary."""

    stage: str
    check: Check


#: Order of the groups of checks in the verdict table, and their meaning.
CHECK_GROUPS: dict[str, str] = {
    "paper": "the paper's statements (Zhang et al. 2021)",
    "analytic": "closed-form solutions",
    "conservation": "conservation laws",
    "reduction": "model reduction against the full model",
    "mesh": "mesh geometry",
    "cross-check": "two computations of the same quantity",
    "sanity": "bounds no valid result crosses (bounded response, drive limits, deflection)",
}


def verdict_rows(stages: Mapping[str, Summary], order: Iterable[str] = ()) -> list[VerdictRow]:
    """The checks of every stage's summary (``checks``), each with its ``stage``, sorted by
    group (:data:`CHECK_GROUPS`) and then stage order (``order``)."""
    names = list(order) + [n for n in stages if n not in order]
    rows = [VerdictRow(name, c) for name in names if name in stages for c in stages[name].checks or ()]
    groups = list(CHECK_GROUPS)
    return sorted(
        rows,
        key=lambda r: (
            groups.index(r.check.group) if r.check.group in groups else len(groups),
            names.index(r.stage),
        ),
    )


def overall_verdict(rows: list[VerdictRow]) -> tuple[str, str]:
    """The overall line of the verdict table and its CSS class (``ok``, ``bad``, ``note``)."""
    from spreadsim.verdicts import verdict_counts

    n = verdict_counts(r.check for r in rows)
    judged = n["pass"] + n["fail"]
    info = (
        f"; {n['info']} shown for information (no tolerance: the reference gives no number, or a number is missing)"
        if n["info"]
        else ""
    )
    if not rows:
        return "No stage with a check ran in this output folder.", "note"
    if n["fail"]:
        failed = ", ".join(f"{r.check.quantity} ({r.stage})" for r in rows if r.check.verdict == "fail")
        return f"Overall: {n['fail']} of {judged} checks FAIL: {failed}; {n['pass']} pass{info}.", "bad"
    if not judged:
        return f"Overall: no check with a tolerance{info}.", "note"
    return f"Overall: all {judged} checks with a tolerance pass{info}.", "ok"


def fast_mode_changes(stages: Mapping[str, Summary], order: Iterable[str] = ()) -> list[tuple[str, str, Any, Any]]:
    """``(stage, scenario key, scenario value, value used)`` of every value a stage's fast
    mode changed (its summary's ``fast_changes``)."""
    names = list(order) + [n for n in stages if n not in order]
    rows = []
    for name in names:
        changes = (stages[name].fast_changes if name in stages else None) or {}
        for key, pair in changes.items() if isinstance(changes, dict) else []:
            if isinstance(pair, (list, tuple)) and len(pair) == 2:
                rows.append((name, str(key), pair[0], pair[1]))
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
    kind = {"png": "image/png", "gif": "image/gif", "svg": "image/svg+xml", "jpg": "image/jpeg"}[
        path.suffix.lstrip(".").lower()
    ]
    return f"data:{kind};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def _img(path: Path, alt: str, cls: str = "fig") -> str:
    """An embedded image: the SVG beside a PNG of the same name when there is one
    (sharp at any zoom, :func:`spreadsim.plot.save.save_figure`), else the file itself."""
    vector = path.with_suffix(".svg")
    if path.suffix.lower() == ".png" and vector.is_file():
        path = vector
    if path.stat().st_size > MAX_EMBED_BYTES:
        return (
            f'<p class="note">{_e(path.name)} is too large to embed ({path.stat().st_size / 2**20:.1f} MiB): '
            f"see <code>{_e(path)}</code>.</p>"
        )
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
        text = next(
            (c for word, c in KEYWORD_CAPTIONS if word in name.lower()), f"{name} written by the {stage} stage."
        )
    return sub + text


def _figure_files(folder: Path) -> list[Path]:
    """Images in ``folder`` and its direct subfolders (per-model results)."""
    found = [p for p in folder.iterdir() if p.is_file()]
    for sub in sorted(p for p in folder.iterdir() if p.is_dir()):
        found += [p for p in sub.iterdir() if p.is_file()]
    images = [p for p in found if p.suffix.lower() in (".png", ".gif", ".svg")]
    # a figure saved as PNG and SVG is one figure: listed by its PNG, shown as its SVG (_img)
    return [p for p in images if not (p.suffix.lower() == ".svg" and p.with_suffix(".png").is_file())]


def _figures(
    out: Path,
    stage: str,
    summary: Summary,
    extra: Iterable[tuple[Path, str]] = (),
    counter: list[int] | None = None,
) -> str:
    folder = out / stage
    own = summary.figures if isinstance(summary.figures, dict) else {}
    known = [k.split("/", 1)[1] for k in FIGURE_CAPTIONS if k.startswith(f"{stage}/")]

    def order(p: Path) -> tuple:
        rel = p.relative_to(folder).as_posix()
        return (rel.count("/"), p.parent.name, known.index(rel) if rel in known else len(known), rel)

    files = sorted(_figure_files(folder), key=order)
    items = [(p, _caption(stage, p.relative_to(folder).as_posix(), own)) for p in files] + list(extra)
    t_end = finite_number(summary.t_end_s) if stage == "slosh" and isinstance(summary, SloshSummary) else None
    if t_end is not None and t_end < 4.0:
        note = f" This run simulated {t_end:g} s: only the times within it are shown."
        items = [(p, c + note if p.name == "snapshots.png" else c) for p, c in items]
    parts = []
    for path, caption in items:
        if counter is not None:
            counter[0] += 1
        num = f"Figure {counter[0]}. " if counter is not None else ""
        parts.append(
            f"<figure>{_img(path, caption)}<figcaption>{_e(num)}{_e(caption)} "
            f'<span class="file">({_e(path.relative_to(out) if path.is_relative_to(out) else path.name)})</span></figcaption></figure>'
        )
    if not parts:
        return '<p class="note">This stage wrote no figures.</p>'
    return "\n".join(parts)


def _scalars(summary: Summary, limit: int = 40) -> str:
    """The summary's numbers and short lists, as its ``summary.json`` has them (folded)."""
    data = summary.to_json()
    rows = []
    for key in sorted(data):
        value = data[key]
        if key in ("provenance", "figures", "files") or isinstance(value, dict):
            continue
        if isinstance(value, list) and (len(value) > 12 or any(isinstance(v, (dict, list)) for v in value)):
            continue
        rows.append(f"<tr><td><code>{_e(key)}</code></td><td>{_e(_fmt(value))}</td></tr>")
        if len(rows) >= limit:
            break
    if not rows:
        return ""
    return (
        '<details><summary>Key numbers (summary.json)</summary><table class="kv">'
        + "".join(rows)
        + "</table></details>"
    )


CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;margin:0 auto;max-width:1180px;\
padding:0 24px 60px;color:#1d2330;line-height:1.45}
h1{margin-top:28px}h2{border-bottom:2px solid #d6dbe4;padding-bottom:4px;margin-top:38px}
table{border-collapse:collapse;margin:10px 0;font-size:14px}\
th,td{border:1px solid #d6dbe4;padding:4px 8px;text-align:left;vertical-align:top}
th{background:#eef1f6}td.num{text-align:right;font-variant-numeric:tabular-nums}
.badge{display:inline-block;border-radius:3px;padding:0 6px;font-size:12px;font-weight:600}
.paper{background:#dcefdc;color:#145214}.assumed{background:#fde9c8;color:#7a4a00}\
.standard{background:#dde7f7;color:#123a75}.setting{background:#eceff3;color:#555}
tr.changed td{background:#fff7d6}.ok{color:#145214;font-weight:600}.bad{color:#9b1c1c;font-weight:600}
.status-failed{color:#9b1c1c;font-weight:700}.status-ran{color:#145214}.status-cached{color:#123a75}
figure{margin:18px 0}img.fig{max-width:100%;height:auto;border:1px solid #e3e6ec}figcaption{font-size:14px;color:#333}
.file{color:#777;font-size:12px}.eq{overflow-x:auto;margin:6px 0 14px}.eq img{display:block;max-width:100%;height:auto}
.wide{overflow-x:auto;max-width:100%}\
.overall{font-size:17px;font-weight:700;padding:6px 10px;border-left:5px solid #999;background:#f6f7f9}
.overall.ok{border-color:#2e7d32}.overall.bad{border-color:#9b1c1c;color:#9b1c1c}.overall a{color:inherit}
.fast-banner{border:2px solid #b26a00;background:#fff4e0;padding:10px 14px;margin:12px 0}\
.badge.fast{background:#b26a00;color:#fff}
tr.fast td{background:#fff4e0}tr.group th{background:#dfe4ec}\
td.v-pass{color:#145214;font-weight:700}td.v-fail{color:#9b1c1c;font-weight:700}
td.v-info{color:#555}tr.verdict-fail td{background:#fdecec}ul.why li{margin-bottom:6px}
details>summary{cursor:pointer;font-weight:600;margin:8px 0}
@page{size:A4 landscape;margin:10mm}
@media print{nav{display:none}html{zoom:0.88}body{max-width:none;padding:0}\
figure,tr,.eq{break-inside:avoid}h2,h3{break-after:avoid}
.wide{overflow:visible}details>summary{list-style:none}}
.eqlabel{font-size:13px;color:#555;margin-top:10px}.note{color:#555;font-style:italic}
.error{border:2px solid #9b1c1c;background:#fdecec;padding:10px 14px}\
pre{white-space:pre-wrap;font-size:12px;background:#f6f7f9;padding:8px}
nav ol{columns:2;font-size:14px}table.kv td:first-child{white-space:nowrap}
"""


def _section(anchor: str, title: str, body: str, toc: list[tuple[str, str]]) -> str:
    toc.append((anchor, title))
    return f'<section id="{anchor}"><h2>{_e(title)}</h2>\n{body}\n</section>'


def _scenario_section(values: dict[str, Any], fast_used: dict[str, tuple[Any, str]] | None = None) -> str:
    """The scenario table, folded: every value with unit, source and reason; the values
    changed from the paper scenario highlighted, and those the fast mode replaced shown
    with the value used (``fast_used``: key -> (value used, stage))."""
    rows = scenario_rows(values)
    fast_used = fast_used or {}
    n_assumed = sum(r.source == "assumed" for r in rows)
    n_paper = sum(r.source == "paper" for r in rows)
    n_changed = sum(r.changed for r in rows)
    n_fast = sum(r.key in fast_used for r in rows)
    fast_text = (
        (
            f" {n_fast} value(s) were replaced by the fast mode in this run (marked <b>fast</b>, the value used beside it; "
            "<a href='#fast-mode'>list</a>)."
        )
        if n_fast
        else ""
    )
    body = [
        f"<p>{len(rows)} values in SI units: <span class='badge paper'>paper</span> {n_paper} printed in Zhang et al. (2021), "
        f"<span class='badge assumed'>assumed</span> {n_assumed} our assumption for a typical heavy-duty spreader (reason given), "
        f"<span class='badge standard'>standard</span> from a standard, "
        "<span class='badge setting'>setting</span> numerical and model settings. "
        f"{n_changed} value(s) differ from the built-in paper scenario (highlighted).{fast_text}</p>",
        f"<details id='scenario-table'><summary>The scenario table: {len(rows)} values with unit, source and reason</summary>",
        "<div class='wide'><table><tr><th>key</th><th>value</th><th>unit</th><th>source</th><th>meaning / reason</th></tr>",
    ]
    for r in rows:
        source = r.source or "setting"
        cls = source if source in ("paper", "assumed", "standard") else "setting"
        value = _fmt(r.value) + (
            f" <span class='note'>(paper scenario: {_e(_fmt(r.default))})</span>" if r.changed else ""
        )
        if r.key in fast_used:
            used, stage = fast_used[r.key]
            value += f"<br><span class='badge fast'>fast</span> <b>{_e(_fmt(used))}</b> <span class='note'>used by {_e(stage)}</span>"
        meaning = _e(r.description) + (f"<br><span class='note'>{_e(r.reason)}</span>" if r.reason else "")
        row_cls = " ".join(c for c, on in (("changed", r.changed), ("fast", r.key in fast_used)) if on)
        body.append(
            f"<tr class='{row_cls}'><td><code>{_e(r.key)}</code></td><td class='num'>{value}</td>"
            f"<td>{_e(r.unit)}</td><td><span class='badge {cls}'>{_e(source)}</span></td><td>{meaning}</td></tr>"
        )
    body.append("</table></div></details>")
    return "\n".join(body)


def _equations_section(out: Path, present: bool) -> str:
    folder = out / "equations"
    index = folder / "equations.json"
    if not present or not index.is_file():
        return (
            '<p class="note">The equations stage did not run in this output folder; '
            "<code>spreadsim equations --format latex</code> prints them.</p>"
        )
    try:
        doc = json.loads(index.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        return f'<p class="note">equations/equations.json cannot be read ({_e(type(exc).__name__)}: {_e(exc)}).</p>'
    if not isinstance(doc, dict):
        return '<p class="note">equations/equations.json holds no JSON object.</p>'
    parts = [
        "<p>Euler–Lagrange equations derived with sympy (<code>spreadsim equations --format latex</code>), "
        "typeset with matplotlib mathtext; each model is</p>"
    ]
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


def _deviation_text(c: Check) -> str:
    d = finite_number(c.deviation)
    if d is None:
        return "–"
    return f"{d:+.3g} {c.unit}".rstrip() if c.absolute else f"{100 * d:+.2f} %"


def _check_number(value: Any) -> str:
    """A number of the verdict table: four significant digits, whole kilograms and the like in full."""
    v = finite_number(value)
    return f"{v:.6g}" if v is not None and 1e4 <= abs(v) < 1e7 else _fmt(v)


def _tolerance_text(c: Check) -> str:
    tol = finite_number(c.tolerance)
    if tol is None:
        return "–"
    return f"±{tol:g} {c.unit}".rstrip() if c.absolute else f"±{100 * tol:.3g} %"


def _verdict_section(rows: list[VerdictRow], docs: Path | None = None) -> str:
    """The verdict table: each stage's checks with reference, tolerance and verdict, an
    overall line first, and the reasons why our numbers differ from the paper's."""
    line, cls = overall_verdict(rows)
    parts = [f"<p class='overall {cls}' id='overall-verdict'>{_e(line)}</p>"]
    if not rows:
        return "".join(parts)
    parts.append(
        "<p>Each stage checks its own results (the <code>checks</code> of its <code>summary.json</code>): "
        "<b>pass</b> / <b>fail</b> against the tolerance given with the reason for it, <b>info</b> where the "
        "reference gives no number. Deviations are relative unless a unit is shown.</p>"
    )
    table = [
        "<div class='wide'><table class='verdicts'><tr><th>check (stage)</th><th>ours</th><th>reference</th>"
        "<th>source of the reference</th><th>deviation</th><th>tolerance</th><th>verdict</th></tr>"
    ]
    why: list[str] = []
    group = None
    for row in rows:
        c, stage = row.check, row.stage
        if c.group != group:
            group = c.group
            table.append(
                f"<tr class='group'><th colspan='7'>{_e(group)}: {_e(CHECK_GROUPS.get(str(group), ''))}</th></tr>"
            )
        verdict = str(c.verdict)
        unit = _e(c.unit)
        link = ""
        if c.explanation:
            anchor = f"why-{len(why) + 1}"
            why.append(f"<li id='{anchor}'><b>{_e(c.quantity)}</b> ({_e(stage)}): {_e(c.explanation)}</li>")
            link = f" <a href='#{anchor}'>why it differs from the paper</a>"
        note = f"<br><span class='note'>{_e(c.note)}</span>" if c.note else ""
        ref = "–" if c.reference is None else f"{_e(_check_number(c.reference))} {unit}"
        table.append(
            f"<tr class='verdict-{_e(verdict)}'><td>{_e(c.quantity)} "
            f"<span class='file'>({_e(stage)})</span>{note}{link}</td>"
            f"<td class='num'>{_e(_check_number(c.value))} {unit if c.value is not None else ''}</td>"
            f"<td class='num'>{ref}</td>"
            f"<td>{_e(c.reference_source)}</td><td class='num'>{_e(_deviation_text(c))}</td>"
            f"<td class='num'>{_e(_tolerance_text(c))}</td><td class='v-{_e(verdict)}'>{_e(verdict)}</td></tr>"
        )
    table.append("</table></div>")
    parts.extend(table)
    if why:
        where = (
            f" The measurements behind them: <a href='{_e(docs.as_uri())}'>docs/validation.md</a>, 'Our numbers against the paper's'."
            if docs is not None and docs.is_file()
            else " The measurements behind them: docs/validation.md of the spreadsim sources."
        )
        parts.append(
            "<h3 id='paper-differences'>Why our numbers differ from the paper's</h3><p>The paper (Zhang et al. 2021) gives few "
            f"numbers and not all of the machine's dimensions, which the scenario assumes (docs/scenario.md).{where}</p>"
            f"<ul class='why'>{''.join(why)}</ul>"
        )
    return "\n".join(parts)


def _fast_banner(changes: list[tuple[str, str, Any, Any]], stages: Mapping[str, Summary], order: Iterable[str]) -> str:
    """The fast-mode banner: every value the stages' fast mode used instead of the scenario's."""
    quiet = [n for n in order if n in stages and not stages[n].fast_changes]
    rows = "".join(
        f"<tr><td>{_e(stage)}</td><td><code>{_e(key)}</code></td><td class='num'>{_e(_fmt(full))}</td>"
        f"<td class='num'><b>{_e(_fmt(used))}</b></td></tr>"
        for stage, key, full, used in changes
    )
    table = (
        (
            "<table><tr><th>stage</th><th>scenario key</th><th>scenario value</th><th>used in this run</th></tr>"
            + rows
            + "</table>"
        )
        if rows
        else ""
    )
    rest = f" Stages that ran with the scenario's values: {', '.join(quiet)}." if quiet else ""
    return (
        "<div class='fast-banner' id='fast-mode'><b>Fast mode (<code>spreadsim run --fast</code>): coarse meshes and short runs "
        f"for a first look.</b> {len(changes)} value(s) differ from the scenario table: the stages ran with these instead.{rest} "
        "Run without <code>--fast</code> for the results at the scenario's resolution." + table + "</div>"
    )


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
        return (
            f"running (the run started {started} is still writing this folder)"
            if alive
            else f"incomplete: the run started {started} was stopped before it finished (killed); results below may mix "
            "that run's scenario with earlier ones — run spreadsim run again"
        )
    return status


#: The rows of the coupling-route table: label and the quantity of a route's row (its unit is the routes' ``units[key]``).
ROUTE_QUANTITIES: tuple[tuple[str, str, Callable[[RouteRow], float | None]], ...] = (
    ("peak_theta_x_rad", "peak sway angle θ_x", lambda r: r.peak_theta_x_rad),
    ("peak_hopper_sway_m", "peak hopper sway", lambda r: r.peak_hopper_sway_m),
    ("max_beam_deflection_m", "largest rail deflection", lambda r: r.max_beam_deflection_m),
    ("max_stress_Pa", "largest beam stress", lambda r: r.max_stress_Pa),
    ("max_cart_wheel_force_N", "largest cart wheel force", lambda r: r.max_cart_wheel_force_N),
    ("min_wheel_force_N", "smallest trolley wheel force", lambda r: r.min_wheel_force_N),
)


def _coupling_comparison(summary: Summary) -> str:
    """The multibody stage's coupling routes on the same move, one table: rigid concrete,
    the paper's one-way route and the headline two-way run."""
    routes = summary.routes if isinstance(summary, MultibodySummary) else None
    if not isinstance(routes, CouplingRoutes) or not routes.rows:
        return ""
    rows_by_route = routes.rows
    units = routes.units or {}
    head = "".join(f"<th>{_e(r.label)}</th>" for r in rows_by_route.values())
    rows = [f"<table><tr><th>quantity</th>{head}</tr>"]
    for key, label, quantity in ROUTE_QUANTITIES:
        if all(quantity(r) is None for r in rows_by_route.values()):
            continue
        cells = "".join(f"<td class='num'>{_e(_fmt(quantity(r)))}</td>" for r in rows_by_route.values())
        rows.append(f"<tr><td>{_e(label)} [{_e(units.get(key, ''))}]</td>{cells}</tr>")
    cells = "".join(
        "<td class='num'>"
        + ("–" if r.max_sway_difference_rel is None else _e(f"{100 * r.max_sway_difference_rel:.2f} %"))
        + "</td>"
        for r in rows_by_route.values()
    )
    rows.append(f"<tr><td>largest sway-angle difference from two-way / two-way peak</td>{cells}</tr></table>")
    what = "".join(f"<li>{_e(r.label)}: {_e('' if r.what is None else r.what)}</li>" for r in rows_by_route.values())
    return (
        "<h3>Coupling routes: rigid concrete, the paper's one-way route, two-way</h3>"
        f"<ul>{what}</ul>"
        "<p>Every route puts the concrete in the frame of the hopper on its hanger: the hopper hangs from one "
        "suspension point and tilts with it (paper Fig. 3), so the concrete feels gravity tilted with the hanger "
        "and the hopper's angular acceleration at the height of each slosh mode's mass (docs/multibody.md). "
        "The paper's one-way route takes its loads from the motion with rigid concrete; replayed on the two-way "
        "run's own motion the same loads must give the two-way sway back.</p>"
        + _validity_text(routes.oneway_validity)
        + "".join(rows)
    )


def _validity_text(crit: OnewayValidity | None) -> str:
    """One paragraph: the hand model's criterion of the one-way assumption."""
    if crit is None or finite_number(crit.frequency_shift_rel) is None:
        return ""
    return (
        "<p>Hand model of the one-way assumption (held suspension point, the X slosh modes in the hopper frame): "
        f"the concrete moves the pendulum from {crit.pendulum_frequency_rigid_Hz:.4f} Hz to "
        f"{crit.pendulum_frequency_coupled_Hz:.4f} Hz ({100 * crit.frequency_shift_rel:+.2f} %), a phase drift of "
        f"{crit.phase_drift_rad:.2f} rad over {crit.duration_s:.0f} s that a one-way run cannot follow.</p>"
    )


def _mass(value: Any) -> str:
    """An effective mass [kg] for the table: round-off below 1 g shown as 0."""
    v = finite_number(value)
    return "–" if v is None else ("0" if abs(v) < 1e-3 else f"{v:.4g}")


def _models(summary: Summary | None) -> dict[str, Summary]:
    """The vibration stage's summary of each model (empty for any other stage)."""
    return (summary.models or {}) if isinstance(summary, VibrationStageSummary) else {}


def _mode_tables(summary: Summary) -> str:
    """Table of modes of each vibration model (``mode_table`` of its summary): number,
    name, frequency, damping ratio, kind, effective masses, where the potential energy is;
    the modes above the analysis band listed apart, and the crossings and veerings of the
    frequency maps."""
    parts = []
    for model, info in _models(summary).items():
        if not isinstance(info, VibrationSummary) or not info.mode_table:
            continue
        band = finite_number(info.analysis_band_hz)
        rows = [
            "<table><tr><th>mode</th><th>name</th><th>frequency [Hz]</th><th>damping ratio [-]</th><th>kind</th>"
            "<th>effective mass X [kg]</th><th>Y [kg]</th><th>Z [kg]</th><th>potential energy mostly in</th></tr>"
        ]
        for r in info.mode_table:
            masses = (r.effective_mass_X_kg, r.effective_mass_Y_kg, r.effective_mass_Z_kg)
            energy = (
                ("" if r.potential_energy_in is None else r.potential_energy_in) if r.kind == "oscillatory" else "–"
            )
            rows.append(
                f"<tr><td class='num'>{_e(r.mode)}</td><td>{_e(r.name)}</td>"
                f"<td class='num'>{_e(_fmt(finite_number(r.frequency_hz)))}</td>"
                f"<td class='num'>{_e(_fmt(finite_number(r.damping_ratio)))}</td><td>{_e(r.kind)}</td>"
                + "".join(f"<td class='num'>{_e(_mass(m))}</td>" for m in masses)
                + f"<td>{_e(energy)}</td></tr>"
            )
        rows.append("</table>")
        above = info.modes_above_band
        extra = ""
        if above is not None and above.count:
            lo, hi = (above.frequency_range_hz or [None, None])[:2]
            items = "".join(
                f"<li>{_e(m.mode)}: {_e(m.name)}, {_e(_fmt(finite_number(m.frequency_hz)))} Hz"
                f"{' (' + _e(m.potential_energy_in) + ')' if m.potential_energy_in else ''}</li>"
                for m in above.modes or ()
            )
            extra = (
                f"<details><summary>{_e(above.count)} modes above the band, "
                f"{_e(_fmt(finite_number(lo)))}–{_e(_fmt(finite_number(hi)))} Hz "
                "(stiff contact and constraint modes, higher beam modes): not drawn in the figures</summary>"
                f"<ul>{items}</ul></details>"
            )
        events = []
        for name, map_events in (("position", info.position_map_events), ("fill", info.fill_map_events)):
            for ev in map_events or ():
                where = ev.position if name == "position" else ev.fill
                at = f"{_fmt(where[0])}–{_fmt(where[1])}" if isinstance(where, list) else _fmt(where)
                events.append(f"{ev.kind} of {ev.modes[0]} and {ev.modes[1]} at {name} {at}")
        ev_text = f"<p>Frequency maps (modes followed by MAC): {_e('; '.join(events))}.</p>" if events else ""
        parts.append(
            f"<h3>Modes of {_e(model)} up to {_e(_fmt(band))} Hz</h3>"
            "<p>Damped modes in the analysis band (<code>vibration.f_max</code>), named from where their kinetic "
            "energy is; effective masses of the undamped mode of the same shape; all modes in "
            f"<code>vibration/{_e(model)}/mode_table.csv</code>.</p>" + "".join(rows) + extra + ev_text
        )
    return "".join(parts)


def _data_flow(stages: Mapping[str, Summary]) -> str:
    """What each stage took from the others, and which concrete loads and slosh model the
    multibody and vibration stages used (the summaries' ``inputs``, ``concrete_loads`` and
    ``slosh_model``)."""
    rows = []
    for name, summary in stages.items():
        for artifact, info in (summary.inputs or {}).items():
            origin = "" if info.origin is None else info.origin
            sha = "" if info.sha256 is None else info.sha256
            rows.append(
                f"<tr><td>{_e(name)}</td><td><code>{_e(artifact)}</code></td><td>{_e(origin)}</td>"
                f"<td><code>{_e(str(sha)[:12])}</code></td></tr>"
            )
    notes = []
    mb = stages.get("multibody")
    mb = mb if isinstance(mb, MultibodySummary) else None
    if mb is not None and mb.concrete_loads:
        notes.append(f"<li>Multibody concrete loads: {_e(mb.concrete_loads)}.</li>")
    models = _models(stages.get("vibration"))
    for name, src in (
        ("multibody", mb.slosh_model if mb is not None else None),
        *(
            (f"vibration ({m})", info.slosh_model if isinstance(info, VibrationSummary) else None)
            for m, info in models.items()
        ),
    ):
        if src is not None and src.source not in (None, "none"):
            why = f" — {src.reason}" if src.reason else ""
            notes.append(f"<li>{_e(name)} slosh model: {_e(src.source)}{_e(why)}.</li>")
    if not rows and not notes:
        return ""
    table = (
        ("<table><tr><th>stage</th><th>took</th><th>from</th><th>SHA-256</th></tr>" + "".join(rows) + "</table>")
        if rows
        else ""
    )
    return "<h3>Results handed between stages</h3>" + table + (f"<ul>{''.join(notes)}</ul>" if notes else "")


def build_report(out: str | Path, html_path: str | Path | None = None, stream: TextIO | None = None) -> Path:
    """Write the report of the results in ``out`` (default ``out/report.html``).

    Parameters
    ----------
    out
        Output folder of ``spreadsim run`` (with ``summary.json`` and ``scenario.json``).
    html_path
        Where to write the page.
    stream
        Where the lines about files it cannot read go, one per file (a stage summary
        that is missing or no JSON, or changed since its stage wrote it; an unreadable
        ``scenario.json``); default standard error.

    Returns
    -------
    Path
        The written HTML file.
    """
    out = Path(out).resolve()
    doc, scenario, problems = _read_results(out)
    run = {r["name"]: r for r in doc.get("run", []) if isinstance(r, dict) and "name" in r}
    stages, unreadable, changed = stage_summaries(out, doc)
    problems += [*unreadable.values(), *changed.values()]
    for line in problems:
        (sys.stderr if stream is None else stream).write(f"report: {line}\n")
    names, descriptions = _stage_order(run)
    verdicts = verdict_rows(stages, names)
    changes = fast_mode_changes(stages, names)
    toc: list[tuple[str, str]] = []
    counter = [0]  # figure numbers, on across the stage sections
    overview = _overview(out, doc, stages, run, names, descriptions, verdicts, changes)
    if problems:
        overview = (
            "<div class='error'><b>Files of this folder the report could not use as written:</b><ul>"
            + "".join(f"<li>{_e(line)}</li>" for line in problems)
            + "</ul></div>"
            + overview
        )
    sections = [_section("run", "Overview", overview, toc)]
    docs = DOCS_SCENARIO.parent / "validation.md"
    sections.append(
        _section(
            "verdicts",
            "Verdict: checks against the paper and analytic references",
            _verdict_section(verdicts, docs if docs.is_file() else None),
            toc,
        )
    )
    sections.append(_section("equations", "Equations of motion", _equations_section(out, "equations" in stages), toc))
    for n in names:
        if n == "equations":  # its own section above
            continue
        title, paper = SECTION_TITLES.get(n, (n, descriptions.get(n, "")))
        body = _stage_body(out, n, paper, stages, run, counter, unreadable.get(n, ""))
        sections.append(_section(f"stage-{n}", title, body, toc))
    used = {key: (value, stage) for stage, key, _, value in changes}
    sections.append(
        _section(
            "scenario",
            "Scenario",
            _scenario_section(scenario, used) if scenario else "<p class='note'>scenario.json missing.</p>",
            toc,
        )
    )
    sections.append(_section("versions", "Versions and timings", _versions_and_timings(doc, run, names), toc))
    target = Path(html_path) if html_path is not None else out / "report.html"
    target.write_text(_page(out, doc, scenario, toc, sections), encoding="utf-8")
    return target


def _read_results(out: Path) -> tuple[dict[str, Any], dict[str, Any], list[str]]:
    """The run record ``out/summary.json``, the scenario of ``out/scenario.json`` with
    its defaults filled in (as written when it no longer parses; empty when missing or
    unreadable) and a line for a ``scenario.json`` it cannot read."""
    from spreadsim.scenario import ScenarioError, parse_scenario

    doc = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    raw: Any = {}
    problems = []
    if (out / "scenario.json").is_file():
        try:
            raw = json.loads((out / "scenario.json").read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            problems.append(f"scenario.json cannot be read ({type(exc).__name__}: {exc}); the scenario is not shown")
    if not isinstance(raw, dict):
        problems.append("scenario.json holds no JSON object; the scenario is not shown")
        raw = {}
    try:
        scenario = parse_scenario(raw).to_dict()
    except ScenarioError:  # a scenario of an older spreadsim: show it as it was written
        scenario = raw
    return doc, scenario, problems


def stage_summaries(out: str | Path, doc: dict[str, Any]) -> tuple[dict[str, Summary], dict[str, str], dict[str, str]]:
    """The summary of each stage whose result the last run left in ``out``, read from
    its folder into its record (:func:`stage_record`), and what is wrong with the others.

    Parameters
    ----------
    out
        Output folder of ``spreadsim run``.
    doc
        Its ``summary.json`` (the run record ``run`` says which stages' results are
        there; a record without one: the stages of its ``stages``).

    Returns
    -------
    stages
        Stage name -> its summary record.
    unreadable
        Stage name -> a line saying why its ``summary.json`` cannot be used (missing,
        not JSON, no JSON object, a check record without its keys) and that its section
        stays empty.
    changed
        Stage name -> a line saying that its ``summary.json``, shown as it is, changed
        since the stage wrote it.
    """
    out = Path(out)
    records = [r for r in doc.get("run", []) if isinstance(r, dict) and "name" in r]
    if records:
        names = [str(r["name"]) for r in records if r.get("status") in PRESENT_STATUSES]
    else:
        names = [str(n) for n in doc.get("stages", {}) or {}]
    again = f"the next spreadsim run on {out} runs the stage again"
    stages: dict[str, Summary] = {}
    unreadable: dict[str, str] = {}
    changed: dict[str, str] = {}
    for n in names:
        path = out / n / "summary.json"
        try:
            summary = json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            unreadable[n] = f"{n}/summary.json is missing; the {n} section is left empty; {again}"
            continue
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            unreadable[n] = (
                f"{n}/summary.json cannot be read ({type(exc).__name__}: {exc}); the {n} section is left empty; {again}"
            )
            continue
        if not isinstance(summary, dict):
            unreadable[n] = f"{n}/summary.json holds no JSON object; the {n} section is left empty; {again}"
            continue
        try:
            stages[n] = stage_record(n, summary)
        except (TypeError, ValueError, AttributeError) as exc:
            unreadable[n] = (
                f"{n}/summary.json is no {n} summary ({type(exc).__name__}: {exc}); the {n} section is left empty; {again}"
            )
            continue
        if result_changes(out / n, ["summary.json"]):
            changed[n] = (
                f"{n}/summary.json changed since the stage wrote it (its SHA-256 differs); shown as it is; {again}"
            )
    return stages, unreadable, changed


def _stage_order(run: dict[str, Any]) -> tuple[list[str], dict[str, str]]:
    """The stages in the chain's order, then any others of the run record, and what each does."""
    from spreadsim.chain import registry as stages_module

    names = [s.name for s in stages_module.STAGES]
    names += [n for n in run if n not in names]
    descriptions = {s.name: s.description for s in stages_module.STAGES}
    return names, descriptions


def _run_table(out: Path, run: dict[str, Any], names: list[str], descriptions: dict[str, str]) -> list[str]:
    """Rows of the overview's table: each stage's status, wall time, cache key and log."""
    rows = [
        "<table><tr><th>stage</th><th>what</th><th>status</th><th>wall time</th><th>cache key</th><th>log</th></tr>"
    ]
    for n in names:
        r = run.get(n, {"status": "not run", "key": "", "message": ""})
        status = r.get("status", "not run")
        wall = r.get("wall_time_s")
        log = r.get("log")
        log_cell = f'<a href="{_e(log)}">{_e(log)}</a>' if log and (out / log).is_file() else "–"
        why = "why it ran: " if status == "ran" else ""
        note = f"<br><span class='note'>{why}{_e(r.get('message', ''))}</span>" if r.get("message") else ""
        rows.append(
            f"<tr><td><a href='#stage-{_e(n)}'>{_e(n)}</a></td>"
            f"<td>{_e(descriptions.get(n, r.get('description', '')))}</td>"
            f"<td class='status-{_e(status.split()[0])}'>{_e(STATUS_TEXT.get(status, status))}{note}</td>"
            f"<td class='num'>{_e(_fmt(wall)) + ' s' if wall is not None else '–'}</td>"
            f"<td><code>{_e(r.get('key', ''))}</code></td><td>{log_cell}</td></tr>"
        )
    rows.append("</table>")
    return rows


def _overview(
    out: Path,
    doc: dict[str, Any],
    stages: dict[str, Summary],
    run: dict[str, Any],
    names: list[str],
    descriptions: dict[str, str],
    verdicts: list[VerdictRow],
    changes: list[tuple[str, str, Any, Any]],
) -> str:
    """Body of the overview: chain status, overall verdict, fast-mode banner, the failed
    stage's error, the stage table and the results handed between stages."""
    fast = bool(doc.get("fast"))
    rows = _run_table(out, run, names, descriptions)
    line, cls = overall_verdict(verdicts)
    overview = [
        f"<p>Chain status: <b>{_e(_chain_status(doc))}</b>{' — fast mode (coarse meshes, short times)' if fast else ''}; "
        f"wall time of this run {_e(_fmt(doc.get('wall_time_s')))} s. Cached stages show the wall time of the run that computed them.</p>",
        f"<p class='overall {cls}'><a href='#verdicts'>{_e(line)}</a></p>",
    ]
    if fast:
        overview.append(_fast_banner(changes, stages, names))
    err = doc.get("error")
    if err:
        overview.append(
            f"<div class='error'><b>Stage {_e(err.get('stage'))} failed:</b> {_e(err.get('reason'))}"
            f"<pre>{_e(err.get('log_tail', ''))}</pre>Earlier stages' results are complete and are reused by the next run.</div>"
        )
    flow = _data_flow(stages)
    return "\n".join(overview + rows) + (
        f"<details><summary>Results handed between stages</summary>{flow}</details>" if flow else ""
    )


def _stage_body(
    out: Path,
    n: str,
    paper: str,
    stages: dict[str, Summary],
    run: dict[str, Any],
    counter: list[int],
    unreadable: str = "",
) -> str:
    """Section body of stage ``n``: its figures, coupling comparison, mode tables and
    scalars, or why it is empty when the stage did not run in ``out`` or its summary
    cannot be read (``unreadable``: why)."""
    if unreadable:
        return f"<p class='note'>This stage's result cannot be shown: {_e(unreadable)}.</p>"
    if n not in stages:
        r = run.get(n, {})
        why = r.get("message") or "not selected"
        return (
            f"<p class='note'>Stage <code>{_e(n)}</code> did not run in this output folder "
            f"({_e(STATUS_TEXT.get(r.get('status', 'not run'), 'not run'))}: {_e(why)}); this section is empty.</p>"
        )
    extra = _beam_mesh_figure(out) if n == "beam" else []
    return (
        f"<p>{_e(paper)}. Results in <code>{_e(n)}/</code>.</p>"
        + _figures(out, n, stages[n], extra, counter)
        + _coupling_comparison(stages[n])
        + (_mode_tables(stages[n]) if n == "vibration" else "")
        + _scalars(stages[n])
    )


def _beam_mesh_figure(out: Path) -> list[tuple[Path, str]]:
    """The beam mesh figure drawn from the modal file into ``out/report_files`` when the
    beam stage wrote none (redrawn only when the modal file is newer), with its caption."""
    if not (out / "beam" / "beam_modal.npz").is_file() or (out / "beam" / "mesh.png").is_file():
        return []
    from spreadsim.plot.mesh import beam_mesh_figure

    files = out / "report_files"
    files.mkdir(exist_ok=True)
    mesh_png = files / "beam_mesh.png"
    if not mesh_png.is_file() or mesh_png.stat().st_mtime < (out / "beam" / "beam_modal.npz").stat().st_mtime:
        beam_mesh_figure(out / "beam" / "beam_modal.npz", mesh_png)
    return [(mesh_png, FIGURE_CAPTIONS["beam/mesh.png"])]


def _versions_and_timings(doc: dict[str, Any], run: dict[str, Any], names: list[str]) -> str:
    """Body of the last section: component versions, each stage's wall time, scenario hash and host."""
    vers = doc.get("versions", {})
    vt = (
        "<table><tr><th>component</th><th>version</th></tr>"
        + "".join(f"<tr><td>{_e(k)}</td><td>{_e(v)}</td></tr>" for k, v in vers.items())
        + "</table>"
    )
    tt = ["<table><tr><th>stage</th><th>wall time [s]</th><th>computed in this run</th></tr>"]
    for n in names:
        r = run.get(n, {})
        if r.get("wall_time_s") is not None:
            tt.append(
                f"<tr><td>{_e(n)}</td><td class='num'>{_fmt(r['wall_time_s'])}</td>"
                f"<td>{'yes' if r.get('status') == 'ran' else 'no (' + _e(r.get('status')) + ')'}</td></tr>"
            )
    tt.append(f"<tr><th>this run</th><th class='num'>{_e(_fmt(doc.get('wall_time_s')))}</th><th></th></tr></table>")
    prov = doc.get("provenance", {})
    return (
        vt
        + "\n".join(tt)
        + f"<p class='file'>scenario hash {_e(prov.get('scenario_hash', ''))}, host {_e(prov.get('host', ''))}, "
        f"run started {_e(doc.get('started_utc', ''))}.</p>"
    )


def _page(
    out: Path, doc: dict[str, Any], scenario: dict[str, Any], toc: list[tuple[str, str]], sections: list[str]
) -> str:
    """The whole HTML page: head with the style sheet, title, the table of contents and the sections."""
    vers = doc.get("versions", {})
    prov = doc.get("provenance", {})
    nav = "<nav><ol>" + "".join(f"<li><a href='#{a}'>{_e(t)}</a></li>" for a, t in toc) + "</ol></nav>"
    now = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    return (
        "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width, initial-scale=1'>"
        f"<title>spreadsim report — {_e(prov.get('scenario_name', scenario.get('name', '')))}</title><style>{CSS}</style></head><body>"
        f"<h1>spreadsim report: {_e(scenario.get('name', prov.get('scenario_name', '')))}</h1>"
        f"<p>{_e(scenario.get('description', ''))}. Dynamics of the concrete spreader after Zhang et al. (2021), "
        f"computed by spreadsim {_e(vers.get('spreadsim', ''))}; page built {now} from the results in <code>{_e(out)}</code>.</p>"
        f"{nav}{''.join(sections)}</body></html>\n"
    )
