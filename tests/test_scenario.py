"""Scenario schema: defaults, overrides, and every class of bad input."""

from __future__ import annotations

import copy
import math
import tomllib

import pydantic
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from spreadsim.scenario import (
    Scenario,
    ScenarioError,
    apply_overrides,
    default_scenario_text,
    load_scenario,
    parse_scenario,
    scenario_hash,
)

REQUIRED_KEYS = [
    "machine.trolley.mass", "machine.hopper.mass", "machine.hopper.length", "machine.hopper.suspension_stiffness",
    "machine.damping.x", "machine.damping.y", "machine.damping.l", "machine.beams.span", "machine.beams.gauge",
    "machine.beams.material.E", "initial.x", "initial.theta_x", "initial.theta_y", "drive.x.mode", "drive.y.mode",
    "simulation.t_end", "simulation.rtol", "simulation.atol",
]  # fmt: skip


def _get(obj, dotted):
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


def test_paper_scenario_has_the_issue_keys_and_paper_values():
    sc = load_scenario()
    for key in REQUIRED_KEYS:
        _get(sc, key)
    assert sc.machine.beams.material.E == 212e9 and sc.machine.beams.material.nu == 0.28
    assert sc.machine.beams.material.rho == 7850.0
    assert sc.concrete.density == 2400.0 and sc.concrete.viscosity == 20.0


def test_commented_template_equals_schema_defaults():
    """The file `spreadsim init` writes must describe the same machine as the defaults."""
    from_file = parse_scenario(tomllib.loads(default_scenario_text()))
    assert scenario_hash(from_file) == scenario_hash(Scenario())


def test_scenario_is_frozen():
    sc = load_scenario()
    with pytest.raises(pydantic.ValidationError, match="frozen"):
        sc.machine.trolley.mass = 1.0  # type: ignore[misc]


def test_overrides_apply_with_toml_values_and_bare_words():
    sc = load_scenario(None, ["machine.trolley.mass=2500", "drive.x.mode=force", "drive.x.force=1e3"])
    assert sc.machine.trolley.mass == 2500.0 and sc.drive.x.mode == "force" and sc.drive.x.force == 1000.0


@pytest.mark.parametrize(
    ("override", "key", "fragment"),
    [
        ("machine.hopper.masss=1", "machine.hopper.masss", "unknown key; accepted here: geometry, length, mass"),
        ("machine.hopper.mass='heavy'", "machine.hopper.mass", "valid number"),
        ("machine.hopper.mass=nan", "machine.hopper.mass", "finite"),
        ("machine.hopper.mass=inf", "machine.hopper.mass", "finite"),
        ("machine.hopper.mass=0", "machine.hopper.mass", "greater than 0"),
        ("machine.trolley.mass=-5", "machine.trolley.mass", "greater than 0"),
        ("machine.hopper.length=0", "machine.hopper.length", "greater than 0"),
        ("machine.beams.span=-8", "machine.beams.span", "greater than 0"),
        ("initial.x=7.9", "initial.x", "travel range"),
        ("initial.x=0.1", "initial.x", "travel range"),
        ("drive.x.distance=9", "drive.x.distance", "outside the travel range"),
        ("drive.x.mode=run", "drive.x.mode", "'free', 'force' or 'velocity'"),
        ("simulation.rtol=true", "simulation.rtol", "valid number"),
        ("machine.beams.section.web_thickness=0.3", "machine.beams.section.web_thickness", "flange_width"),
        ("machine.beams.section.flange_thickness=-0.01", "machine.beams.section.flange_thickness", "greater than 0"),
        ("machine.trolley=3", "machine.trolley", "valid dictionary"),
        ("drive.x.force_table=[[1.0, 2.0], [0.5, 1.0]]", "drive.x.force_table", "increase"),
    ],
)
def test_bad_values_name_their_key(override, key, fragment):
    with pytest.raises(ScenarioError) as info:
        load_scenario(None, [override])
    assert info.value.key == key
    assert fragment in info.value.message
    assert "\n" not in str(info.value)


def test_missing_file_and_toml_syntax_error(tmp_path):
    with pytest.raises(ScenarioError, match="not found"):
        load_scenario(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[machine\nmass = 1\n")
    with pytest.raises(ScenarioError, match="TOML syntax error"):
        load_scenario(bad)


def test_hash_changes_with_values_and_subtree_hash_is_local():
    a, b = load_scenario(), load_scenario(None, ["drive.x.v_max=0.5"])
    assert scenario_hash(a) != scenario_hash(b)
    assert scenario_hash(a, ("machine.beams",)) == scenario_hash(b, ("machine.beams",))


# ----------------------------------------------------------------- property-based
BASE = tomllib.loads(default_scenario_text())


def _paths(tree, prefix=()):
    for key, value in tree.items():
        if isinstance(value, dict):
            yield from _paths(value, prefix + (key,))
        else:
            yield prefix + (key,)


LEAVES = sorted(_paths(BASE))
TABLES = sorted({p[:-1] for p in LEAVES if len(p) > 1})

junk_values = st.one_of(
    st.none().map(lambda _: "__delete__"),
    st.booleans(),
    st.integers(min_value=-(10**12), max_value=10**12),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.lists(st.floats(allow_nan=True), max_size=3),
    st.lists(st.lists(st.floats(), max_size=3), max_size=3),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
)


@st.composite
def mutated_scenarios(draw):
    data = copy.deepcopy(BASE)
    for _ in range(draw(st.integers(min_value=1, max_value=4))):
        kind = draw(st.sampled_from(["value", "value", "scale", "unknown", "delete_table"]))
        if kind in ("value", "scale"):
            path = draw(st.sampled_from(LEAVES))
            node = data
            for part in path[:-1]:
                node = node.setdefault(part, {}) if isinstance(node, dict) else node
            if not isinstance(node, dict):
                continue
            if kind == "scale" and isinstance(node.get(path[-1]), float):
                node[path[-1]] = node[path[-1]] * draw(st.sampled_from([-1.0, 0.0, 1e-9, 1e9, -1e-3]))
                continue
            value = draw(junk_values)
            if value == "__delete__":
                node.pop(path[-1], None)
            else:
                node[path[-1]] = value
        elif kind == "unknown":
            table = draw(st.sampled_from(TABLES))
            node = data
            for part in table:
                node = node.get(part, {}) if isinstance(node, dict) else {}
            if isinstance(node, dict):
                node[draw(st.text(min_size=1, max_size=8))] = draw(junk_values)
        else:
            table = draw(st.sampled_from(TABLES))
            node = data
            for part in table[:-1]:
                node = node.get(part, {}) if isinstance(node, dict) else {}
            if isinstance(node, dict):
                node.pop(table[-1], None)
    return data


@settings(max_examples=1200, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutated_scenarios())
def test_mutated_scenarios_never_raise_anything_but_scenario_error(data):
    try:
        scenario = parse_scenario(data)
    except ScenarioError as exc:
        text = str(exc)
        assert text and "\n" not in text and "Traceback" not in text
        return
    # accepted: then it is a complete, finite scenario
    for path in LEAVES:
        try:
            value = _get(scenario, ".".join(path))
        except AttributeError:
            continue
        if isinstance(value, float):
            assert math.isfinite(value)


def test_override_syntax_errors():
    with pytest.raises(ScenarioError, match="key=value"):
        apply_overrides({}, ["novalue"])
    with pytest.raises(ScenarioError, match="empty key"):
        apply_overrides({}, ["machine..mass=1"])


def test_resource_estimates_refuse_hours_of_work_unless_allowed(tmp_path):
    from spreadsim.scenario import ScenarioError, load_scenario
    from spreadsim.stages.workload import refuse_large, slosh_work, vibration_work

    big = load_scenario(None, ["slosh.cells_x=2000", "slosh.cells_z=2000"])  # loading is no work
    with pytest.raises(ScenarioError, match="allow-large") as info:
        refuse_large(slosh_work(big))
    assert info.value.key == "slosh.max_time_step" and "about 2 hours on one core" in info.value.message
    assert refuse_large(slosh_work(big), allow_large=True) == []
    with pytest.raises(ScenarioError, match="random-response check estimated at 6e\\+07 samples"):
        refuse_large(vibration_work(load_scenario(None, ["vibration.random_dt=5e-6"]), "flex7"))
    empty = tmp_path / "empty.toml"
    empty.write_text("# nothing here\n")
    with pytest.raises(ScenarioError, match="holds no scenario values"):
        load_scenario(empty)


def test_a_yield_stress_the_viscosity_cap_cannot_hold_is_refused():
    from spreadsim.scenario import ScenarioError, load_scenario

    with pytest.raises(ScenarioError, match="beyond the reach of the viscosity cap") as info:
        load_scenario(None, ["concrete.rheology='bingham'", "concrete.yield_stress=1e9"])
    assert info.value.key == "concrete.yield_stress"
    assert (
        load_scenario(None, ["concrete.rheology='bingham'", "concrete.yield_stress=200.0"]).concrete.yield_stress
        == 200.0
    )


def test_a_set_value_with_a_line_break_is_refused():
    """TOML would read the text after the break as a second statement and drop it: the
    hopper would silently weigh 1 kg and the trolley keep its mass."""
    with pytest.raises(ScenarioError) as info:
        load_scenario(None, ["machine.hopper.mass=1\nmachine.trolley.mass=2"])
    assert info.value.key == "machine.hopper.mass"
    assert "one line each" in info.value.message and "\n" not in str(info.value)


def test_a_toml_date_where_a_number_belongs_is_named_with_or_without_overrides(tmp_path):
    path = tmp_path / "dated.toml"
    path.write_text(default_scenario_text().replace("mass = 7000.0", "mass = 1979-05-27", 1))
    assert "1979-05-27" in path.read_text()
    for overrides in ([], ["drive.x.a_max=0.5"]):
        with pytest.raises(ScenarioError, match="valid number") as info:
            load_scenario(path, overrides)
        assert info.value.key == "machine.hopper.mass"


def test_a_byte_order_mark_is_skipped(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + default_scenario_text().encode("utf-8"))
    assert scenario_hash(load_scenario(path)) == scenario_hash(load_scenario(None))


def test_a_folder_given_as_the_scenario_is_named_a_folder(tmp_path):
    with pytest.raises(ScenarioError, match="is a folder, not a scenario file$"):
        load_scenario(tmp_path)
    (tmp_path / "scenario.toml").write_text(default_scenario_text())
    with pytest.raises(ScenarioError, match=r"did you mean .*scenario\.toml\?"):
        load_scenario(tmp_path)


def test_a_gauge_no_wider_than_a_flange_is_refused_by_its_value():
    with pytest.raises(ScenarioError) as info:
        load_scenario(None, ["machine.beams.gauge=1e-6"])
    assert info.value.key == "machine.beams.gauge"
    assert "1e-06 m" in info.value.message and "flange_width = 0.25 m" in info.value.message
    assert load_scenario(None, ["machine.beams.gauge=0.3"]).machine.beams.gauge == 0.3
