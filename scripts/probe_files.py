"""Probe what users hand the commands beyond scenario values, and print the table of
docs/validation.md: files handed between stages, tampered caches, ``--force`` and output
folders, the work guards, ``--set`` values and scenario files.

Every case is one command line through ``spreadsim.cli.main`` in a folder of its own
(the bad files are made from good ones: a ``spreadsim beam paper --fast`` modal file, a
loads table and a slosh model written by spreadsim's own writers, a chain run), and is
sorted into one of

* **clean**: exit 2, one line on standard error naming the option, key or file, nothing
  written;
* **failed run**: exit 1 with one line giving the reason; a result folder it wrote is
  marked failed;
* **right result**: exit 0 (or, where the work is replaced by a stop, the work reached)
  and the case's stated property holds;
* **traceback**: an exception escaped, or the output shows a traceback;
* **silent**: exit 0 on a bad input, or a result whose stated property does not hold;
* **data loss**: a file the user owned (the files handed in, a file in the output folder
  that no spreadsim command wrote) changed or vanished;
* **other**: none of these (e.g. exit 2 with more than one line, or a line that does not
  name the option).

Run: PYTHONPATH=src .venv/bin/python scripts/probe_files.py [-v]   (about 2 to 3 minutes on 2 cores)
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from probe_common import Call, FolderChange, call, compare, in_folder, snapshot  # noqa: E402

#: The classes of cases, in the order of the table.
CLASSES: dict[str, str] = {
    "files": "files handed between stages",
    "caches": "tampered caches",
    "folders": "`--force` and output folders",
    "guards": "work guards",
    "values": "`--set` values and scenario files",
}

#: The outcomes, in the order of the table's columns; the first three are good ones.
OUTCOMES = ("clean", "failed run", "right result", "traceback", "silent", "data loss", "other")
GOOD = OUTCOMES[:3]

#: The stages of the tampered chain run.
CHAIN_STAGES = ("equations", "simulate_rigid5", "simulate_flex7")
CHAIN_ARGS = ["run", "paper", "-o", "out", "--fast", *(a for s in CHAIN_STAGES for a in ("--only", s))]

Check = Callable[[Path, Call], "str | None"]


class Reached(Exception):
    """A command reached the work a probe replaced by a stop."""


@dataclass
class Case:
    """One command line of the probe.

    Attributes
    ----------
    group
        Its class (a key of :data:`CLASSES`).
    name
        What is handed in, in words.
    args
        The command line, run in the case's own folder (``out`` is its output).
    names
        What the one line of a clean refusal must hold (the option, key or file).
    bad
        The input is bad: exit 0 is silent. False: exit 0 is a right result when ``check``
        holds.
    check
        The property of a right result: ``check(folder, call)`` is None when it holds, else why not.
    setup
        Makes the case's files in its folder before the command runs.
    owned
        Paths in the case's folder that hold the command's own results, which it may
        rewrite; every other file there and every input file is the user's.
    keep
        The user's files inside ``owned`` paths.
    stop_work
        The command's work is replaced by a stop (:class:`Reached`): reaching it is its exit 0.
    """

    group: str
    name: str
    args: list[str]
    names: tuple[str, ...] = ()
    bad: bool = True
    check: Check | None = None
    setup: Callable[[Path], None] | None = None
    owned: tuple[str, ...] = ()
    keep: tuple[str, ...] = ()
    stop_work: bool = False


@dataclass
class Result:
    """A case and what became of it: its outcome and a line saying why (the refusal, the reason)."""

    case: Case
    outcome: str
    detail: str
    seconds: float


@dataclass
class Inputs:
    """The good files the bad ones are made from, and the bad ones, in one folder."""

    root: Path
    modal: Path = field(init=False)
    loads: Path = field(init=False)
    slosh_model: Path = field(init=False)
    chain: Path = field(init=False)
    simulate: Path = field(init=False)

    def __post_init__(self) -> None:
        self.modal = self.root / "beam" / "beam_modal.npz"
        self.loads = self.root / "loads.csv"
        self.slosh_model = self.root / "slosh_model.json"
        self.chain = self.root / "chain"
        self.simulate = self.root / "simulate"

    def file(self, name: str) -> Path:
        return self.root / "bad" / name


# --------------------------------------------------------------------------- the good and bad files
def _must(result: Call) -> None:
    if result.code != 0:
        raise RuntimeError(f"the probe's own input did not run: spreadsim {' '.join(result.args)}\n{result.stderr}")


def make_inputs(root: Path) -> Inputs:
    """Run the commands that make the good files (beam, chain, simulate), write the good
    loads table and slosh model, make the bad files from them and check that the good ones
    are read."""
    inputs = Inputs(root)
    (root / "bad").mkdir(parents=True, exist_ok=True)
    with in_folder(root):
        _must(call(["beam", "paper", "--fast", "-o", "beam", "--no-plots", "-q"]))
        _must(call(["beam", "paper", "--fast", "-o", "beam10", "--no-plots", "-q", "--set", "machine.beams.span=10"]))
        _must(call(["simulate", "paper", "--model", "rigid5", "-o", "simulate", "--no-plots", "-q"]))
        _must(call([*CHAIN_ARGS[:3], "chain", *CHAIN_ARGS[4:]]))
    _write_good_loads(inputs.loads)
    _write_good_slosh_model(inputs.slosh_model)
    _bad_modal_files(inputs)
    _bad_loads(inputs)
    _bad_slosh_models(inputs)
    _bad_study_files(inputs)
    _bad_scenarios(inputs)
    from spreadsim.cli import check_input_file

    for option, path, artifact in (
        ("--modal-file", inputs.modal, "beam.modal_file"),
        ("--loads", inputs.loads, "slosh.loads"),
        ("--slosh-model", inputs.slosh_model, "slosh.slosh_model"),
    ):
        check_input_file(option, path, artifact)  # the good files are read: the bad ones are bad by their edit
    return inputs


def _write_good_loads(path: Path) -> None:
    from spreadsim.slosh.loads import LoadTable, write_loads

    t = np.linspace(0.01, 2.0, 200)
    table = LoadTable(
        t=t,
        force=np.column_stack([200.0 * np.sin(2 * np.pi * 0.62 * t), -30000.0 + 50.0 * np.cos(2 * np.pi * 0.62 * t)]),
        moment=100.0 * np.sin(2 * np.pi * 0.62 * t),
        static=(0.0, -30000.0, 0.0),
        reference_point=(0.8, 0.0),
        depth=2.4,
    )
    write_loads(path, table)


def _good_slosh_model() -> object:
    from spreadsim.scenario import load_scenario
    from spreadsim.slosh.calibrate import CalibratedMode, CalibratedSloshModel

    scenario = load_scenario(None)
    geo, c = scenario.machine.hopper.geometry, scenario.concrete
    return CalibratedSloshModel(
        modes=(
            CalibratedMode(1, 0.62, 0.001, 0.05, 0.002, 3146.0, 0.677, 0.635),
            CalibratedMode(3, 1.19, 0.01, 0.11, 0.01, 141.0, 0.45, 1.209),
        ),
        width_m=geo.width,
        depth_m=geo.depth,
        fill_height_m=geo.fill_height,
        density_kg_m3=c.density,
        gravity_m_s2=scenario.environment.gravity,
        loading="initial_velocity",
        acceptable=True,
        regime="oscillating",
        source={
            "rheology": c.rheology,
            "kinematic_viscosity_m2_s": c.viscosity / c.density,
            "yield_stress_pa": c.yield_stress if c.rheology != "newtonian" else 0.0,
            "flow_index": 1.0,
            "wall": scenario.slosh.wall,
        },
    )


def _write_good_slosh_model(path: Path) -> None:
    import dataclasses

    model = _good_slosh_model()
    model.to_json(path)  # type: ignore[attr-defined]
    wide = dataclasses.replace(model, width_m=2.4)  # type: ignore[type-var]
    wide.to_json(path.parent / "bad" / "another_hopper.json")


def _bad_modal_files(inputs: Inputs) -> None:
    good = inputs.modal.read_bytes()
    inputs.file("truncated.npz").write_bytes(good[: len(good) // 2])
    inputs.file("empty.npz").write_bytes(b"")
    inputs.file("random.npz").write_bytes(np.random.default_rng(1).bytes(4096))
    inputs.file("folder.npz").mkdir(exist_ok=True)
    with np.load(inputs.modal, allow_pickle=False) as z:
        raw = {key: z[key] for key in z.files}
    mass = raw["reduced_mass"].copy()
    mass[0, 0] = -mass[0, 0]  # symmetric still, but x^T M x < 0 for the first coordinate
    np.savez_compressed(inputs.file("mass_not_positive_definite.npz"), **{**raw, "reduced_mass": mass})
    mass = raw["reduced_mass"].copy()
    mass[0, 0] = np.nan
    np.savez_compressed(inputs.file("nan_mass.npz"), **{**raw, "reduced_mass": mass})
    np.save(inputs.file("single_array.npy"), raw["reduced_mass"])


def _loads_lines(inputs: Inputs) -> tuple[list[str], int]:
    lines = inputs.loads.read_text(encoding="utf-8").splitlines()
    header = next(i for i, line in enumerate(lines) if not line.startswith("#"))
    return lines, header


def _cell(row: str, column: int, value: str) -> str:
    """``row`` of a CSV file with the cell of ``column`` replaced by ``value``."""
    cells = row.split(",")
    cells[column] = value
    return ",".join(cells)


def _bad_loads(inputs: Inputs) -> None:
    lines, h = _loads_lines(inputs)
    rows = lines[h + 1 :]
    edits = {
        "missing_column.csv": lines[:h] + [",".join(r.split(",")[:6]) for r in lines[h:]],
        "no_header.csv": lines[:h] + rows,
        "no_format_line.csv": lines[1:],
        "only_header.csv": lines[: h + 1],
        "text_cell.csv": lines[: h + 2] + [_cell(rows[1], 1, "abc")] + rows[2:],
        "nan_cell.csv": lines[: h + 1] + [_cell(rows[0], 2, "nan")] + rows[1:],
        "decreasing_time.csv": lines[: h + 1] + [rows[1], rows[0], *rows[2:]],
        "empty.csv": [],
    }
    for name, text in edits.items():
        inputs.file(name).write_text("\n".join(text) + ("\n" if text else ""), encoding="utf-8")
    inputs.file("binary.csv").write_bytes(np.random.default_rng(2).bytes(2048))


def _bad_slosh_models(inputs: Inputs) -> None:
    good = json.loads(inputs.slosh_model.read_text(encoding="utf-8"))
    text = json.dumps(good)

    def edited(edit: Callable[[dict], None]) -> str:
        d = json.loads(text)
        edit(d)
        return json.dumps(d)

    cases = {
        "malformed.json": text[:-20],
        "missing_key.json": edited(lambda d: d["modes"][0].pop("damping_ratio")),
        "list.json": json.dumps([good]),
        "negative_frequency.json": edited(lambda d: d["modes"][0].update(frequency_hz=-0.62)),
        "nan_frequency.json": edited(lambda d: d["modes"][0].update(frequency_hz=float("nan"))),
        "no_modes.json": edited(lambda d: d.update(modes=[])),
        "negative_mass.json": edited(lambda d: d["modes"][0].update(mass_kg=-1.0)),
        "empty.json": "",
    }
    for name, content in cases.items():
        inputs.file(name).write_text(content, encoding="utf-8")


STUDY = """stage = "python:tests.study_functions:ishigami"
responses = ["f"]
[variables.x1]
range = [-3.14, 3.14]
[design]
samples = 4
"""


def _bad_study_files(inputs: Inputs) -> None:
    inputs.file("study.toml").write_text(STUDY, encoding="utf-8")
    inputs.file("study_syntax.toml").write_text("stage = \n" + STUDY, encoding="utf-8")
    inputs.file("study_dated.toml").write_text("description = 1979-05-27\n" + STUDY, encoding="utf-8")
    inputs.file("study_unknown_key.toml").write_text(STUDY + "[nonsense]\nx = 1\n", encoding="utf-8")


def _bad_scenarios(inputs: Inputs) -> None:
    from spreadsim.scenario import default_scenario_text

    text = default_scenario_text().replace("mass = 7000.0", "mass = 7500.0", 1)
    inputs.file("scenario.toml").write_text(text, encoding="utf-8")
    inputs.file("scenario_bom.toml").write_bytes(b"\xef\xbb\xbf" + text.encode("utf-8"))
    inputs.file("scenario_dated.toml").write_text(text.replace("mass = 7500.0", "mass = 1979-05-27", 1))
    inputs.file("scenario_latin1.toml").write_bytes(text.replace("# ", "# é ", 1).encode("latin-1", "replace"))
    inputs.file("scenario_empty.toml").write_text("", encoding="utf-8")
    inputs.file("scenario_duplicate.toml").write_text(text + "\n[simulation]\nt_end = 5.0\n", encoding="utf-8")
    inputs.file("scenario_folder.toml").mkdir(exist_ok=True)


# --------------------------------------------------------------------------- the properties of right results
def _stage_records(folder: Path) -> dict[str, str]:
    doc = json.loads((folder / "out" / "summary.json").read_text(encoding="utf-8"))
    return {r["name"]: r["status"] for r in doc.get("run", [])}


def reran(stage: str, mention: str) -> Check:
    """The chain ran ``stage`` again and said why, naming ``mention`` (standard error or the
    stage's log); the other stages were reused."""

    def check(folder: Path, result: Call) -> str | None:
        try:
            records = _stage_records(folder)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            return f"no readable out/summary.json: {exc}"
        if records.get(stage) != "ran":
            return f"{stage} was {records.get(stage)!r}, not run again: served from the cache"
        log = folder / "out" / "logs" / f"{stage}.log"
        said = result.stderr + (log.read_text(encoding="utf-8", errors="replace") if log.is_file() else "")
        if mention not in said:
            return f"{stage} ran again without saying why ({mention} not in standard error or its log)"
        others = {s: records.get(s) for s in CHAIN_STAGES if s != stage and records.get(s) != "cached"}
        return f"other stages not reused: {others}" if others else None

    return check


def all_reused(folder: Path, result: Call) -> str | None:
    """Every stage of the chain run was reused, and the chain's summary is readable again."""
    try:
        records = _stage_records(folder)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        return f"no readable out/summary.json: {exc}"
    others = {s: records.get(s) for s in CHAIN_STAGES if records.get(s) != "cached"}
    return f"stages not reused: {others}" if others else None


def result_written(command: str, *files: str) -> Check:
    """``out`` holds a complete result of ``command`` with ``files``."""

    def check(folder: Path, result: Call) -> str | None:
        from spreadsim.results import marker_command

        out = folder / "out"
        if marker_command(out) != command:
            return f"out is no {command} result"
        missing = [f for f in files if not (out / f).is_file()]
        if missing:
            return f"out lacks {', '.join(missing)}"
        summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
        return None if summary.get("status") == "complete" else f"summary status {summary.get('status')!r}"

    return check


def stage_ran(stage: str) -> Check:
    def check(folder: Path, result: Call) -> str | None:
        status = _stage_records(folder).get(stage)
        return None if status == "ran" else f"{stage} was {status!r}, not run again (--force)"

    return check


def same_scenario_as(inputs: Inputs, plain: str) -> Check:
    """The result's scenario is the one of the input file ``plain`` (same hash), not the paper's."""

    def check(folder: Path, result: Call) -> str | None:
        from spreadsim.scenario import load_scenario, scenario_hash

        summary = json.loads((folder / "out" / "summary.json").read_text(encoding="utf-8"))
        got = summary.get("provenance", {}).get("scenario_hash")
        want = scenario_hash(load_scenario(inputs.file(plain)))
        if got != want:
            return f"scenario hash {got}, the file's is {want} (paper: {scenario_hash(load_scenario(None))})"
        return None

    return check


def warned(*fragments: str) -> Check:
    """One warning line holding ``fragments``, and nothing else on standard error."""

    def check(folder: Path, result: Call) -> str | None:
        lines = result.lines
        if len(lines) != 1 or not lines[0].startswith("spreadsim: warning: "):
            return f"{len(lines)} lines on standard error, not one warning: {lines[:3]}"
        missing = [f for f in fragments if f not in lines[0]]
        return f"the warning does not name {missing}" if missing else None

    return check


def starts_with(path: str, text: str) -> Check:
    def check(folder: Path, result: Call) -> str | None:
        head = (folder / path).read_text(encoding="utf-8")[: len(text)]
        return None if head == text else f"{path} starts with {head!r}"

    return check


# --------------------------------------------------------------------------- setups
def _copy(source: Path, name: str = "out") -> Callable[[Path], None]:
    def setup(folder: Path) -> None:
        shutil.copytree(source, folder / name, symlinks=True)

    return setup


def _then(*steps: Callable[[Path], None]) -> Callable[[Path], None]:
    def setup(folder: Path) -> None:
        for step in steps:
            step(folder)

    return setup


def _user_file(rel: str, text: str = "the user's own notes\n") -> Callable[[Path], None]:
    def setup(folder: Path) -> None:
        path = folder / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")

    return setup


def _edit_json(rel: str, edit: Callable[[dict], None]) -> Callable[[Path], None]:
    def setup(folder: Path) -> None:
        path = folder / rel
        d = json.loads(path.read_text(encoding="utf-8"))
        edit(d)
        path.write_text(json.dumps(d, indent=1), encoding="utf-8")

    return setup


def _same_size_edit(rel: str) -> Callable[[Path], None]:
    """One digit of the file changed: same size, other SHA-256."""

    def setup(folder: Path) -> None:
        path = folder / rel
        data = bytearray(path.read_bytes())
        i = next(k for k in range(len(data) // 2, len(data)) if chr(data[k]).isdigit())
        data[i] = ord("1") if data[i] != ord("1") else ord("2")
        path.write_bytes(bytes(data))

    return setup


def _truncate(rel: str) -> Callable[[Path], None]:
    def setup(folder: Path) -> None:
        path = folder / rel
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])

    return setup


def _write(rel: str, text: str) -> Callable[[Path], None]:
    def setup(folder: Path) -> None:
        (folder / rel).write_text(text, encoding="utf-8")

    return setup


def _delete(rel: str) -> Callable[[Path], None]:
    def setup(folder: Path) -> None:
        (folder / rel).unlink()

    return setup


# --------------------------------------------------------------------------- the cases
def cases(inputs: Inputs) -> list[Case]:
    """Every case of the probe, by class."""
    f = inputs.file
    found: list[Case] = []

    def add(group: str, name: str, args: Sequence[str], *names: str | Path, **kwargs: Any) -> None:
        found.append(Case(group, name, list(args), names=tuple(str(n) for n in names), **kwargs))

    mb = ["multibody", "paper", "--fast", "--no-plots", "-o", "out"]
    vib = ["vibration", "paper", "--model", "rigid5", "--fast", "--no-plots", "-o", "out"]
    sim = ["simulate", "paper", "--model", "rigid5", "--no-plots", "-o", "out"]
    flex7 = ["simulate", "paper", "--model", "flex7", "--no-plots", "-o", "out"]
    slosh = ["slosh", "paper", "--fast", "--no-plots", "-o", "out"]

    # 1. files handed between stages
    for name in ("truncated", "empty", "random", "folder", "mass_not_positive_definite", "nan_mass"):
        p = str(f(f"{name}.npz"))
        add("files", f"multibody --modal-file: {name.replace('_', ' ')}", [*mb, "--modal-file", p], "--modal-file", p)
    p = str(f("single_array.npy"))
    add("files", "multibody --modal-file: a single .npy array", [*mb, "--modal-file", p], "--modal-file", p)
    for name in ("truncated", "mass_not_positive_definite"):
        p = str(f(f"{name}.npz"))
        add("files", f"vibration --model multibody --modal-file: {name.replace('_', ' ')}",
            ["vibration", "paper", "--model", "multibody", "--fast", "-o", "out", "--modal-file", p], "--modal-file", p)  # fmt: skip
    p = str(inputs.root / "beam10" / "beam_modal.npz")
    add("files", "multibody --modal-file: the good file of a 10 m beam (the scenario's span is 8 m)",
        [*mb, "--coupling", "none", "--modal-file", p], "--modal-file", p)  # fmt: skip
    p = str(f("truncated.npz"))
    add("files", "multibody.modal_file = a truncated modal file", [*mb, "--set", f"multibody.modal_file='{p}'"],
        "multibody.modal_file", p)  # fmt: skip
    loads = ("missing_column", "no_header", "no_format_line", "only_header", "text_cell", "nan_cell", "decreasing_time",
             "empty", "binary")  # fmt: skip
    for name in loads:
        p = str(f(f"{name}.csv"))
        add("files", f"multibody --loads: {name.replace('_', ' ')}", [*mb, "--coupling", "oneway", "--loads", p],
            "--loads", p)  # fmt: skip
    models = ("malformed", "missing_key", "list", "negative_frequency", "nan_frequency", "no_modes", "negative_mass",
              "empty")  # fmt: skip
    for name in models:
        p = str(f(f"{name}.json"))
        add("files", f"multibody --slosh-model: {name.replace('_', ' ')}",
            [*mb, "--coupling", "twoway", "--slosh-model", p], "--slosh-model", p)  # fmt: skip
    p = str(f("another_hopper.json"))
    add("files", "multibody --slosh-model: the good model of a 2.4 m wide hopper (the scenario's is 1.6 m)",
        [*mb, "--coupling", "twoway", "--modal-file", str(inputs.modal), "--slosh-model", p], "--slosh-model", p)  # fmt: skip
    for name in ("malformed", "negative_frequency", "nan_frequency", "negative_mass", "another_hopper"):
        p = str(f(f"{name}.json"))
        add("files", f"vibration --slosh-model: {name.replace('_', ' ')}",
            [*vib, "--set", "vibration.slosh_modes=2", "--slosh-model", p], "--slosh-model", p)  # fmt: skip
    for name, what, fragment in (
        ("study_syntax.toml", "TOML syntax error", "TOML syntax error"),
        ("study_dated.toml", "a date as the description", "study description"),
        ("study_unknown_key.toml", "an unknown section", "nonsense"),
    ):
        add("files", f"study: {what}", ["study", str(f(name)), "-o", "out"], f(name), fragment)
    add("files", "study: a folder as the study file", ["study", str(inputs.root), "-o", "out"], inputs.root, "folder")
    for address, fragment in (("not a url", "no dask scheduler address"), ("http://localhost:8787", "web address")):
        add("files", f"study --scheduler {address!r}", ["study", str(f("study.toml")), "-o", "out", "--scheduler", address],
            f"--scheduler {address!r}", fragment)  # fmt: skip
    add("files", "equations -o an existing folder", ["equations", "-o", "folder"], "-o folder", "is a folder",
        setup=lambda d: (d / "folder").mkdir())  # fmt: skip

    # 2. tampered caches: the chain run of CHAIN_ARGS, then one file of a result changed, and the run again
    user = {"owned": ("out",), "keep": ("out/notes.txt",)}
    base = _then(_copy(inputs.chain), _user_file("out/notes.txt"))
    rigid5, flex = "out/simulate_rigid5", "out/simulate_flex7"
    for name, tamper, stage, mention in (
        ("simulate_rigid5/summary.json edited (a value changed)",
         _edit_json(f"{rigid5}/summary.json", lambda d: d.update(peak_theta_x_rad=0.01)), "simulate_rigid5",
         "summary.json"),
        ("simulate_rigid5/summary.json: one digit changed, same size", _same_size_edit(f"{rigid5}/summary.json"),
         "simulate_rigid5", "summary.json"),
        ("simulate_flex7/timeseries.nc truncated", _truncate(f"{flex}/timeseries.nc"), "simulate_flex7",
         "timeseries.nc"),
        ("simulate_rigid5/timeseries.csv deleted", _delete(f"{rigid5}/timeseries.csv"), "simulate_rigid5",
         "timeseries.csv"),
        ("simulate_flex7/summary.json not JSON", _write(f"{flex}/summary.json", '{"status": '), "simulate_flex7",
         "summary.json"),
        ("simulate_flex7/.stage.json deleted", _delete(f"{flex}/.stage.json"), "simulate_flex7", ".stage.json"),
        ("equations/rigid5.tex edited", _same_size_edit("out/equations/rigid5.tex"), "equations", "rigid5.tex"),
    ):  # fmt: skip
        add("caches", name, CHAIN_ARGS, bad=False, check=reran(stage, mention), setup=_then(base, tamper), **user)
    add("caches", "the chain's own summary.json not JSON", CHAIN_ARGS, bad=False, check=all_reused,
        setup=_then(base, _write("out/summary.json", "{")), **user)  # fmt: skip

    # 3. --force and output folders
    written = result_written("simulate", "timeseries.nc")
    add("folders", "simulate --force into a folder with the user's summary.json and notes.txt", [*sim, "--force"],
        "summary.json", bad=False, check=written,
        setup=_then(_user_file("out/summary.json", '{"mine": true}\n'), _user_file("out/notes.txt")))  # fmt: skip
    add("folders", "simulate --force into a folder with the user's notes.txt", [*sim, "--force"], bad=False,
        check=written, setup=_user_file("out/notes.txt"))  # fmt: skip
    add("folders", "simulate into a folder with the user's notes.txt (no --force)", sim, "-o out", "--force",
        setup=_user_file("out/notes.txt"))  # fmt: skip
    add("folders", "simulate again into its own result, the user's notes.txt beside it", sim, bad=False,
        check=written, setup=_then(_copy(inputs.simulate), _user_file("out/notes.txt")), **user)  # fmt: skip
    add("folders", "beam --force on a simulate result", ["beam", "paper", "--fast", "--no-plots", "-o", "out", "--force"],
        "-o out", "simulate", setup=_copy(inputs.simulate))  # fmt: skip
    add("folders", "run --only equations on a simulate result", ["run", "paper", "--only", "equations", "-o", "out"],
        "out", "simulate", setup=_copy(inputs.simulate))  # fmt: skip
    add("folders", "study on a simulate result", ["study", str(f("study.toml")), "-o", "out"], "-o out", "simulate",
        setup=_copy(inputs.simulate))  # fmt: skip
    add("folders", "run --force of one stage, the user's notes.txt in the run's folder",
        ["run", "paper", "-o", "out", "--fast", "--only", "simulate_rigid5", "--force", "--no-report"], bad=False,
        check=stage_ran("simulate_rigid5"), setup=base, **user)  # fmt: skip
    add("folders", "equations -o the user's existing file", ["equations", "-o", "mine.tex"], "-o mine.tex",
        setup=_user_file("mine.tex", "\\section{my notes}\n"))  # fmt: skip
    for fmt, name, start in (("latex", "eq.tex", "% spreadsim model rigid5"), ("json", "eq.json", '{\n  "model"')):
        add("folders", f"equations --format {fmt} -o its own earlier output",
            ["equations", "--format", fmt, "-o", name], bad=False, check=starts_with(name, start),
            setup=_earlier(["equations", "--format", fmt, "-o", name]), owned=(name,))  # fmt: skip
    add("folders", "report --html the user's existing file", ["report", "out", "--html", "mine.html"],
        "--html mine.html", setup=_then(_copy(inputs.chain), _user_file("mine.html", "<p>my page</p>\n")),
        owned=("out",))  # fmt: skip
    add("folders", "report --pdf beside the user's page.pdf", ["report", "out", "--html", "page.html", "--pdf"],
        "--pdf", "page.pdf", setup=_then(_copy(inputs.chain), _user_file("page.pdf", "%PDF-1.4 the user's\n")),
        owned=("out",))  # fmt: skip

    # 4. work guards
    large = "--allow-large"
    add("guards", "slosh.write_interval=1e-7", [*slosh, "--set", "slosh.write_interval=1e-7"], "slosh.sample_interval")
    add("guards", "slosh.write_interval=1e-7, sample_interval=1e-7",
        [*slosh, "--set", "slosh.write_interval=1e-7", "--set", "slosh.sample_interval=1e-7"],
        "slosh.write_interval", large)  # fmt: skip
    add("guards", "multibody.time_step=1e-9", [*mb, "--set", "multibody.time_step=1e-9"], "multibody.time_step", large)
    add("guards", "simulation.rtol=1e-300", [*flex7, "--set", "simulation.rtol=1e-300"], "simulation.rtol")
    add("guards", "simulation.max_steps=1e12", [*sim, "--set", "simulation.max_steps=1000000000000"],
        "simulation.max_steps")  # fmt: skip
    add("guards", "vibration.random_duration=1e7",
        ["vibration", "paper", "--model", "rigid5", "--no-plots", "-o", "out", "--set", "vibration.random_duration=1e7"],
        "vibration.random_duration", large)  # fmt: skip
    add("guards", "run: multibody.time_step=1e-9",
        [*CHAIN_ARGS, "--only", "beam", "--only", "multibody", "--set", "multibody.time_step=1e-9"],
        "multibody.time_step", large)  # fmt: skip
    add("guards", "simulation.atol=1e-30", [*flex7, "--set", "simulation.atol=1e-30"], "simulation.atol")
    add("guards", "simulation.atol=1e-200", [*flex7, "--set", "simulation.atol=1e-200"], "simulation.atol")
    add("guards", "slosh.n_procs=64 (the CFD replaced by a stop)", [*slosh, "--set", "slosh.n_procs=64"], bad=False,
        check=warned("slosh.n_procs = 64"), stop_work=True)  # fmt: skip

    # 5. --set values and scenario files
    for command in (sim, CHAIN_ARGS):
        add("values", f"{command[0]} --set with a line break",
            [*command, "--set", "machine.hopper.mass=1\nmachine.trolley.mass=2"], "machine.hopper.mass", "one line")  # fmt: skip
    add("values", "a scenario file with a byte-order mark",
        ["simulate", str(f("scenario_bom.toml")), "--model", "rigid5", "--no-plots", "-o", "out"], bad=False,
        check=same_scenario_as(inputs, "scenario.toml"))  # fmt: skip
    for name, what, *fragments in (
        ("scenario_folder.toml", "a folder as the scenario", f("scenario_folder.toml"), "is a folder"),
        ("scenario_dated.toml", "a TOML date as a value", "machine.hopper.mass", "valid number"),
        ("scenario_latin1.toml", "a scenario file in Latin-1", f("scenario_latin1.toml"), "utf-8"),
        ("scenario_empty.toml", "an empty scenario file", f("scenario_empty.toml"), "no scenario values"),
        ("scenario_duplicate.toml", "a scenario file with a table defined twice", f("scenario_duplicate.toml"),
         "simulation"),
        ("no_such_scenario.toml", "a scenario file that does not exist", f("no_such_scenario.toml"), "not found"),
    ):  # fmt: skip
        add("values", what, ["simulate", str(f(name)), "--model", "rigid5", "-o", "out"], *fragments)
    add("values", "--set without '='", [*sim, "--set", "machine.hopper.mass"], "machine.hopper.mass", "key=value")
    return found


def _earlier(args: list[str]) -> Callable[[Path], None]:
    """The command's own earlier output, made in the case's folder."""

    def setup(folder: Path) -> None:
        _must(call(args))

    return setup


# --------------------------------------------------------------------------- running and sorting
def _owned(rel: str, case: Case) -> bool:
    if rel in case.keep:
        return False
    return any(rel == p or rel.startswith(p + "/") for p in case.owned)


def _failed_marked(folder: Path) -> bool:
    summary = folder / "out" / "summary.json"
    if not summary.is_file():
        return True  # nothing written: nothing to mark
    try:
        return json.loads(summary.read_text(encoding="utf-8")).get("status") == "failed"
    except (OSError, ValueError, AttributeError):
        return False


def classify(
    case: Case, folder: Path, result: Call, inputs_change: FolderChange, change: FolderChange
) -> tuple[str, str]:
    """The outcome of ``case`` and a line saying why."""
    lost = [f"inputs/{p}" for p in inputs_change.changed + inputs_change.vanished]
    lost += [p for p in change.changed + change.vanished if not _owned(p, case)]
    if lost:
        return "data loss", f"the user's {', '.join(lost[:4])} changed or vanished"
    if result.traceback:
        text = result.error or result.stderr
        last = [line for line in text.splitlines() if line.strip()]
        return "traceback", last[-1] if last else "Traceback"
    lines = result.lines
    code = 0 if (case.stop_work and result.stopped) else result.code
    if code == 0:
        if case.bad:
            return "silent", "exit 0 on a bad input" + (f": {lines[-1]}" if lines else "")
        why = case.check(folder, result) if case.check is not None else None
        return ("right result", _right_detail(result)) if why is None else ("silent", why)
    if code == 2:
        problems = []
        if len(lines) != 1:
            problems.append(f"{len(lines)} lines on standard error")
        missing = [n for n in case.names if not any(n in line for line in lines)]
        if missing:
            problems.append(f"the line does not name {missing}")
        written = inputs_change.new + change.new
        if written:
            problems.append(f"it wrote {', '.join(written[:4])}")
        first = lines[0] if lines else ""
        return ("clean", first) if not problems else ("other", "; ".join(problems) + f": {first}")
    if code == 1:
        errors = [line for line in lines if line.startswith("spreadsim: error:")]
        if len(errors) == 1 and _failed_marked(folder):
            return "failed run", errors[0]
        return "other", f"exit 1 with {len(errors)} error lines" + (f": {lines[0]}" if lines else "")
    return "other", f"exit {code}" + (f": {lines[0]}" if lines else "")


def _right_detail(result: Call) -> str:
    for line in result.lines:
        if line.startswith(("[rerun]", "spreadsim: warning:")):
            return line
    return result.stdout.strip().splitlines()[-1] if result.stdout.strip() else ""


def run_case(case: Case, folder: Path, inputs: Inputs) -> Result:
    """Set up ``case`` in ``folder``, run it and sort it."""
    import spreadsim.results as results

    with in_folder(folder):
        if case.setup is not None:
            case.setup(folder)
        before_inputs, before = snapshot(inputs.root), snapshot(folder)
        saved = results.atomic_output_dir
        if case.stop_work:

            def stop(*args: object, **kwargs: object) -> None:
                raise Reached("the command reached its work")

            results.atomic_output_dir = stop  # type: ignore[assignment]
        try:
            result = call(case.args, stops=(Reached,) if case.stop_work else ())
        finally:
            results.atomic_output_dir = saved
        inputs_change, change = compare(before_inputs, snapshot(inputs.root)), compare(before, snapshot(folder))
    outcome, detail = classify(case, folder, result, inputs_change, change)
    return Result(case, outcome, detail, result.seconds)


def probe(root: Path, say: Callable[[str], None] | None = None, groups: Sequence[str] = ()) -> list[Result]:
    """Make the inputs in ``root``, run every case (of ``groups``, default all) and return
    what became of each."""
    inputs = make_inputs(root / "inputs")
    found = []
    for k, case in enumerate(cases(inputs), 1):
        if groups and case.group not in groups:
            continue
        result = run_case(case, root / "cases" / f"{k:03d}", inputs)
        found.append(result)
        if say is not None:
            say(f"{case.group:8s} {result.outcome:13s} {result.seconds:5.1f} s  {case.name}: {result.detail[:160]}")
    return found


def counts(found: Sequence[Result]) -> dict[str, dict[str, int]]:
    """The outcomes of each class: ``{class: {outcome: number}}``."""
    table = {group: dict.fromkeys(OUTCOMES, 0) for group in CLASSES}
    for r in found:
        table[r.case.group][r.outcome] += 1
    return table


def table(found: Sequence[Result]) -> str:
    """The markdown table of the outcomes, and the list of the cases outside its first three columns."""
    rows = [
        "| class | cases | " + " | ".join(OUTCOMES) + " |",
        "|---|" + "---|" * (len(OUTCOMES) + 1),
    ]
    for group, by in counts(found).items():
        rows.append(f"| {CLASSES[group]} | {sum(by.values())} | " + " | ".join(str(by[o]) for o in OUTCOMES) + " |")
    bad = [r for r in found if r.outcome not in GOOD]
    rows.append("")
    if bad:
        rows.append("Cases outside the first three columns:")
        rows += [f"* {r.case.group}, {r.case.name} ({r.outcome}): {r.detail}" for r in bad]
    else:
        rows.append("Every case is in the first three columns.")
    return "\n".join(rows)


def _main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("-v", "--verbose", action="store_true", help="a line per case while the probe runs")
    parser.add_argument(
        "--only", action="append", default=[], choices=list(CLASSES), help="only this class, repeatable"
    )
    args = parser.parse_args(argv)
    start = time.perf_counter()
    say = (lambda line: print(line, file=sys.stderr, flush=True)) if args.verbose else None
    with tempfile.TemporaryDirectory(prefix="probe-files-") as tmp:
        found = probe(Path(tmp), say, args.only)
    print(table(found))
    print(f"\n{len(found)} cases in {time.perf_counter() - start:.0f} s")
    return 0 if all(r.outcome in GOOD for r in found) else 1


if __name__ == "__main__":
    sys.exit(_main())
