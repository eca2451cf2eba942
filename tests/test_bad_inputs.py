"""Every command against bad values of every scenario leaf (hypothesis): exit 2, one
line naming the key, no traceback, no output folder, and nothing computed before the
refusal. Bad values come from the schema itself: each field's bounds, type, choices,
unit limits and table shape."""

from __future__ import annotations

import typing

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel

from spreadsim import results
from spreadsim.cli import main
from spreadsim.scenario import LINEAR_INPUTS, LINEAR_OUTPUTS, RANGES, TIME_TABLES, UNIT_LIMITS, Scenario, _unit

#: every command that reads a scenario, with the arguments of a real run
COMMANDS = {
    "simulate": ["simulate", "paper", "--model", "flex7"],
    "beam": ["beam", "paper", "--fast"],
    "slosh": ["slosh", "paper", "--fast"],
    "multibody": ["multibody", "paper", "--fast"],
    "vibration": ["vibration", "paper", "--fast", "--model", "rigid5"],
    "run": ["run", "paper", "--fast"],
    "plan": ["plan", "paper"],
}


def _fields(model: type[BaseModel], prefix: str = "") -> list[tuple[str, typing.Any]]:
    out = []
    for name, field in model.model_fields.items():
        ann = field.annotation
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            out += _fields(ann, f"{prefix}{name}.")
        else:
            out.append((f"{prefix}{name}", field))
    return out


def _bad_values(key: str, field: typing.Any) -> list[str]:
    """TOML literals that the schema must refuse for ``key``."""
    ann = field.annotation
    origin = typing.get_origin(ann)
    if origin is typing.Literal:
        return ["'nonsense'", "1", "[]"]
    if key in TIME_TABLES:
        width = len(TIME_TABLES[key].columns)
        row = ", ".join(["1.0"] * width)
        return [
            "[[0]]",
            f"[[{row}], [0.5{', 1.0' * (width - 1)}]]",
            f"[[{row}, 2.0]]",
            f"[[-1.0{', 0.0' * (width - 1)}]]",
            f"[[0.0{', 1e300' * (width - 1)}]]",
            "[['a']]",
            "5",
        ]
    if key.endswith(".shaper_modes"):
        return ["['wobble']", "'sway'", "[1]"]
    if key == "vibration.fill_levels":
        return ["[2.0]", "[-0.5]", "['a']", "0.5"]
    if ann is bool:
        return ["2", "'yes'", "1.0"]
    if key in ("vibration.frf_input",):
        return ["'F_nope'", "3"]
    if key in ("vibration.frf_output", "vibration.psd_output"):
        return ["'hopper_w'", "3"]
    if key == "multibody.modal_file":
        return ["'/nonexistent/beam_modal.npz'", "3"]
    if ann is str:
        return ["3", "[1]"]
    numeric = ann in (int, float) or ann == (float | None)
    if not numeric:
        return []
    bad = ["'text'", "[1.0]", "nan", "inf", "-inf"]
    if ann is int:
        bad += ["1.5", "1e30"]
    for m in field.metadata:
        for attr, shift in (("gt", 0.0), ("ge", -1.0), ("lt", 0.0), ("le", 1.0)):
            bound = getattr(m, attr, None)
            if bound is None:
                continue
            value = bound + shift if attr in ("gt", "le") and shift else bound
            if attr == "ge":
                value = bound - max(1.0, abs(bound))
            if attr == "le":
                value = bound + max(1.0, abs(bound))
            bad.append(repr(int(value)) if ann is int else repr(float(value)))
    unit = _unit(field.description)
    if unit is not None and ann is not int:
        bad += [repr(10.0 * UNIT_LIMITS[unit]), repr(-10.0 * UNIT_LIMITS[unit])]
    if key in RANGES:
        lo, hi = RANGES[key]
        bad += [repr(lo / 2), repr(2 * hi)]
    return bad


CASES = [(key, value) for key, field in _fields(Scenario) for value in _bad_values(key, field)]


def test_the_cases_cover_the_scenario():
    keys = {k for k, _ in CASES}
    leaves = {k for k, _ in _fields(Scenario)}
    assert len(CASES) > 600
    assert leaves - keys <= {"name", "description"}  # free text


def test_the_names_the_schema_accepts_are_the_models_names():
    from spreadsim.lagrange.linearize import DISPLACEMENT_INPUTS, linearize
    from spreadsim.multibody.linearize import FORCE_INPUTS
    from spreadsim.scenario import load_scenario

    s = load_scenario(None)
    systems = [linearize(m, s) for m in ("rigid5", "flex7")]
    assert set(LINEAR_INPUTS) == {u for sy in systems for u in sy.inputs} | set(FORCE_INPUTS) | set(DISPLACEMENT_INPUTS)
    assert {y for sy in systems for y in sy.outputs} <= set(LINEAR_OUTPUTS)


class Reached(Exception):
    """A bad value got past validation to the work."""


@pytest.fixture
def guarded(monkeypatch):
    def refuse(*args, **kwargs):
        raise Reached("the command started its work with a bad value")

    monkeypatch.setattr(results, "atomic_output_dir", refuse)
    import spreadsim.report.run as run_with_report

    monkeypatch.setattr(run_with_report, "run_chain", refuse)


@pytest.mark.parametrize("command", list(COMMANDS))
@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=st.sampled_from(CASES))
@pytest.mark.heavy
def test_a_bad_value_is_one_clean_line_naming_the_key(command, case, guarded, tmp_path, capsys):
    key, value = case
    out = tmp_path / "out"
    try:
        code = main([*COMMANDS[command], "-o", str(out), "--set", f"{key}={value}"])
    except Reached as exc:
        pytest.fail(f"{command} --set {key}={value}: {exc}")
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, (key, value, err)
    assert len(err) == 1 and "Traceback" not in err[0], (key, value, err)
    assert key in err[0], (key, value, err)
    assert not out.exists()


# --------------------------------------------------------------------------- inputs beyond a scenario value
def _one_clean_line(capsys, args: list[str], *fragments: str) -> str:
    """``spreadsim ARGS`` exits 2 with one line on standard error holding every fragment."""
    code = main(args)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, err
    assert len(err) == 1 and "Traceback" not in err[0], err
    for fragment in fragments:
        assert fragment in err[0], (fragment, err[0])
    return err[0]


@pytest.mark.parametrize("command", list(COMMANDS))
def test_a_set_value_with_a_line_break_is_refused_by_every_command(command, guarded, tmp_path, capsys):
    out = tmp_path / "out"
    value = "machine.hopper.mass=1\nmachine.trolley.mass=2"
    _one_clean_line(
        capsys, [*COMMANDS[command], "-o", str(out), "--set", value], "machine.hopper.mass", "--set values are one line"
    )
    assert not out.exists()


def test_a_folder_or_a_dated_file_as_the_scenario_is_one_clean_line(guarded, tmp_path, capsys):
    from spreadsim.scenario import default_scenario_text

    out = tmp_path / "out"
    _one_clean_line(capsys, ["simulate", str(tmp_path), "-o", str(out)], f"{tmp_path} is a folder, not a scenario file")
    dated = tmp_path / "dated.toml"
    dated.write_text(default_scenario_text().replace("mass = 7000.0", "mass = 1979-05-27", 1))
    _one_clean_line(
        capsys,
        ["simulate", str(dated), "-o", str(out), "--set", "drive.x.a_max=0.5"],
        "machine.hopper.mass",
        "valid number",
    )
    assert not out.exists()


def test_a_gauge_of_a_micrometre_is_refused_by_its_value(guarded, tmp_path, capsys):
    args = ["multibody", "paper", "-o", str(tmp_path / "out"), "--set", "machine.beams.gauge=1e-6"]
    _one_clean_line(capsys, args, "machine.beams.gauge: 1e-06 m", "flange_width")


STUDY = """stage = "python:tests.study_functions:ishigami"
responses = ["f"]
[variables.x1]
range = [-3.14, 3.14]
[variables.x2]
range = [-3.14, 3.14]
[variables.x3]
range = [-3.14, 3.14]
[design]
samples = 4
"""


@pytest.mark.parametrize(
    ("address", "fragment"),
    [("not a url", "no dask scheduler address"), ("http://localhost:8787", "is a web address")],
)
def test_a_bad_scheduler_address_is_refused_before_any_work(address, fragment, tmp_path, capsys, monkeypatch):
    import spreadsim.study as study

    def refuse(*args, **kwargs):
        raise Reached("the study connected with a bad scheduler address")

    monkeypatch.setattr(study, "open_client", refuse)
    (tmp_path / "s.toml").write_text(STUDY)
    args = ["study", str(tmp_path / "s.toml"), "-o", str(tmp_path / "out"), "--scheduler", address]
    _one_clean_line(capsys, args, f"--scheduler {address!r}", fragment)
    assert not (tmp_path / "out").exists()


def test_a_bad_study_file_names_the_file(tmp_path, capsys):
    dated = tmp_path / "dated.toml"
    dated.write_text("description = 1979-05-27\n" + STUDY)
    _one_clean_line(
        capsys,
        ["study", str(dated), "-o", str(tmp_path / "out"), "--set", "design.samples=2"],
        f"{dated}: study description",
    )
    _one_clean_line(capsys, ["study", str(tmp_path), "-o", str(tmp_path / "out")], f"{tmp_path}: is a folder")
    (tmp_path / "broken.toml").write_text("stage = \n")
    _one_clean_line(
        capsys, ["study", str(tmp_path / "broken.toml"), "-o", str(tmp_path / "out")], "broken.toml: TOML syntax error"
    )
    assert not (tmp_path / "out").exists()


def test_equations_into_a_folder_is_refused(tmp_path, capsys):
    _one_clean_line(capsys, ["equations", "-o", str(tmp_path)], f"-o {tmp_path}: is a folder")
    assert list(tmp_path.iterdir()) == []
