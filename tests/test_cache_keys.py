"""Cache keys made from what a stage used: every scenario leaf and every module of a
stage's import closure, on fast fake stages (the real stages' reruns are measured in
docs/run.md)."""

from __future__ import annotations

import io
import json
import shutil
import typing
from pathlib import Path

import pytest
from pydantic import BaseModel

from spreadsim.artifacts import StageInputs, StageOptions
from spreadsim.chain import cache as cache_module
from spreadsim.chain import registry as stages_module
from spreadsim.chain.cache import cache_state, code_fingerprint, import_closure
from spreadsim.chain.registry import STAGES, Stage, stage_by_name
from spreadsim.report.run import run_chain as _run_chain_with_report
from spreadsim.scenario import Scenario, ScenarioError, dotted_value, load_scenario, with_values


def run_chain(scenario, out, **options):
    """The chain without its report (``spreadsim.run_chain(..., report=False)``)."""
    return _run_chain_with_report(scenario, out, report=False, **options)


PACKAGE = Path(__file__).resolve().parents[1] / "src" / "spreadsim"


def reads_speed_and_beams(scenario, folder: Path, options: StageOptions) -> dict:
    value = [scenario.drive.x.v_max, scenario.machine.beams.model_dump()]
    (folder / "a.json").write_text(json.dumps(value))
    return {}


def reads_viscosity(scenario, folder: Path, options: StageOptions) -> dict:
    (folder / "b.json").write_text(json.dumps(scenario.concrete.viscosity))
    return {}


def consumes_both(scenario, folder: Path, options: StageOptions) -> dict:
    a = options.inputs.get("a.result").read_text()
    b = options.inputs.get("b.result").read_text() if options.inputs.has("b.result") else ""
    return {"t": scenario.slosh.t_end, "ab": a + b}


def reads_a_derived_scenario(scenario, folder: Path, options: StageOptions) -> dict:
    """Reads the hopper mass of a copy with another fill: the copy's reads count, the
    copying does not."""
    copy = with_values(scenario, {"machine.hopper.geometry.fill_height": 0.1})
    return {"m": copy.machine.hopper.mass}


WALK = (
    Stage("a", "", f"{__name__}:reads_speed_and_beams", produces={"result": "a.json"}),
    Stage("b", "", f"{__name__}:reads_viscosity", produces={"result": "b.json"}),
    Stage("c", "", f"{__name__}:consumes_both", after=("a",), uses=("b",)),
    Stage("d", "", f"{__name__}:reads_a_derived_scenario"),
)


def _literal_choices(annotation: typing.Any) -> tuple:
    if typing.get_origin(annotation) is typing.Literal:
        return typing.get_args(annotation)
    return ()


def _leaves(model: type[BaseModel], prefix: str = "") -> list[tuple[str, typing.Any]]:
    out = []
    for name, field in model.model_fields.items():
        key = f"{prefix}{name}"
        ann = field.annotation
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            out += _leaves(ann, key + ".")
        else:
            out.append((key, ann))
    return out


def _changed(scenario: Scenario, key: str, annotation: typing.Any) -> Scenario | None:
    """The scenario with leaf ``key`` changed to another valid value (None if none found)."""
    value = dotted_value(scenario.to_dict(record=False), key)
    candidates: list[typing.Any] = []
    if choices := _literal_choices(annotation):
        candidates = [c for c in choices if c != value]
    elif isinstance(value, bool):
        candidates = [not value]
    elif isinstance(value, int):
        candidates = [value + 1, value - 1, 2 * value + 1]
    elif isinstance(value, float):
        candidates = [value * 1.01, value * 0.99, value + 0.01, value - 0.01, 0.5, 1.0]
    elif isinstance(value, str):
        candidates = [value + "x"]
    elif isinstance(value, list):
        candidates = (
            [value[:-1]]
            if value
            else [[0.25], [[0.0, 1.0, 0.0, 0.0], [1.0, 1.0, 0.0, 0.0]], [[0.0, 0.0, 0.0], [1.0, 0.1, 0.0]]]
        )
    elif value is None:
        candidates = [0.5, 1.0, 3.0, "x"]
    for candidate in candidates:
        if candidate == value:
            continue
        try:
            return with_values(scenario, {key: candidate})
        except ScenarioError:
            continue
    return None


@pytest.mark.heavy
def test_changing_any_scenario_leaf_reruns_exactly_the_stages_that_read_it(monkeypatch, tmp_path):
    monkeypatch.setattr(stages_module, "STAGES", WALK)
    base = load_scenario(None)
    out = tmp_path / "out"
    run_chain(base, out, stream=io.StringIO())
    a_reads = ("drive.x.v_max", "machine.beams.")
    leaves = _leaves(Scenario)
    assert len(leaves) > 150
    tried = 0
    for key, annotation in leaves:
        changed = _changed(base, key, annotation)
        if changed is None:
            continue
        tried += 1
        shutil.copytree(out, tmp_path / "walk", dirs_exist_ok=False)
        try:
            res = run_chain(changed, tmp_path / "walk", stream=io.StringIO())
            ran = {r.name for r in res.records if r.status == "ran"}
        finally:
            shutil.rmtree(tmp_path / "walk")
        expected = set()
        if key == a_reads[0] or key.startswith(a_reads[1]):
            expected |= {"a", "c"}
        if key == "concrete.viscosity":
            expected |= {"b", "c"}
        if key == "slosh.t_end":
            expected.add("c")
        if key == "machine.hopper.mass":
            expected.add("d")
        assert ran == expected, key
    assert tried >= 0.9 * len(leaves), f"only {tried} of {len(leaves)} leaves could be changed"


@pytest.mark.heavy
def test_the_import_closure_holds_the_lazily_imported_modules_the_stages_run():
    def rel(stage: str) -> set[str]:
        return {str(p.relative_to(PACKAGE)) for p in import_closure(stage_by_name(stage).module)}

    assert "section.py" in rel("simulate_flex7") and "section.py" in rel("vibration")
    mb = rel("multibody")
    assert {"fem/modalfile.py", "slosh/equivalent.py", "cosim/master.py", "multibody/simulate.py", "__init__.py"} <= mb
    assert "study/run.py" not in rel("beam")  # the design study is no part of the beam stage
    for stage in STAGES:
        assert rel(stage.name), stage.name


@pytest.mark.heavy
def test_editing_any_module_of_a_closure_changes_the_fingerprint_and_no_other(tmp_path):
    root = tmp_path / "spreadsim"
    shutil.copytree(PACKAGE, root, ignore=shutil.ignore_patterns("__pycache__"))
    beam = stage_by_name("beam")
    closure = import_closure(beam.module, root)
    before = code_fingerprint(beam, root)
    for path in closure:
        original = path.read_bytes()
        path.write_bytes(original + b"\n# edited\n")
        try:
            assert code_fingerprint(beam, root) != before, path
        finally:
            path.write_bytes(original)
    outside = root / "study" / "run.py"
    assert outside not in closure
    outside.write_bytes(outside.read_bytes() + b"\n# edited\n")
    assert code_fingerprint(beam, root) == before


def test_a_result_is_current_only_while_its_files_are_the_ones_written(monkeypatch, tmp_path):
    """The key says the inputs are the same; the files' SHA-256 say the result is the one
    computed from them. The state names what differs, and a run hashes a folder once."""
    monkeypatch.setattr(stages_module, "STAGES", WALK)
    base = load_scenario(None)
    out = tmp_path / "out"
    run_chain(base, out, stream=io.StringIO())
    a, folder, none = WALK[0], out / "a", StageInputs()
    assert cache_state(a, folder, base, False, none).current
    assert cache_state(a, folder, base, True, none).reason == "it ran without --fast before"
    assert cache_state(a, folder, base, False, none, code="0" * 16).reason == "its code changed"
    faster = with_values(base, {"drive.x.v_max": 0.5})
    assert cache_state(a, folder, faster, False, none) == cache_module.CacheState(False, "inputs changed")
    assert cache_state(a, tmp_path / "nowhere", base, False, none).reason == "no earlier result in its folder"

    written = (folder / "a.json").read_bytes()
    (folder / "a.json").write_bytes(written.replace(b"0.4", b"0.5"))  # same size, other content
    verified: dict = {}
    state = cache_state(a, folder, base, False, none, verified=verified)
    assert not state.current and state.damaged
    assert state.reason == "its result a.json changed since it was written (its SHA-256 differs)"

    def no_second_hashing(*args, **kwargs):
        pytest.fail("the folder was hashed twice in one run")

    with monkeypatch.context() as m:
        m.setattr(cache_module, "result_changes", no_second_hashing)
        assert cache_state(a, folder, base, False, none, verified=verified) == state
    (folder / "a.json").write_bytes(written)
    assert cache_state(a, folder, base, False, none).current  # the content counts, not the file's time
