"""Study files and designs of experiments (no dask, no physics)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spreadsim.scenario import ScenarioError
from spreadsim.study.designs import (
    build_design,
    from_unit,
    full_factorial,
    oat_design,
    point_key,
    saltelli_design,
    sample_design,
)
from spreadsim.study.spec import parse_study

PI = math.pi


def _spec(**extra):
    data = {
        "stage": "python:tests.study_functions:ishigami",
        "variables": {"x1": {"range": [-PI, PI]}, "x2": {"range": [-PI, PI]}, "x3": {"range": [-PI, PI]}},
        "responses": ["f"],
        "design": {"method": "lhs", "samples": 20},
    }
    data.update(extra)
    return parse_study(data)


def test_full_factorial_is_every_combination_last_fastest():
    spec = _spec(
        variables={
            "a": {"range": [0.0, 1.0]},
            "b": {"levels": ["x", "y"]},
            "c": {"range": [1.0, 100.0], "distribution": "loguniform"},
        }
    )
    d = full_factorial(spec.variables, 3)
    assert len(d.points) == 3 * 2 * 3
    assert d.points[0] == (0.0, "x", 1.0) and d.points[1] == (0.0, "x", 10.0) and d.points[2] == (0.0, "x", 100.0)
    assert {p[0] for p in d.points} == {0.0, 0.5, 1.0}
    assert len(set(d.keys)) == len(d.points)


def test_latin_hypercube_puts_one_point_in_every_stratum():
    spec = _spec()
    n = 20
    d = sample_design(spec.variables, "lhs", n, seed=3)
    x = np.array(d.points)
    for j in range(3):
        strata = np.floor((x[:, j] + PI) / (2 * PI) * n).astype(int)
        assert sorted(strata) == list(range(n))


def test_sobol_design_is_low_discrepancy_and_seeded():
    from scipy.stats import qmc

    spec = _spec()
    a = sample_design(spec.variables, "sobol", 256, seed=5)
    b = sample_design(spec.variables, "sobol", 256, seed=5)
    c = sample_design(spec.variables, "sobol", 256, seed=6)
    assert a.points == b.points and a.points != c.points
    unit_sobol = (np.array(a.points) + PI) / (2 * PI)
    unit_random = np.random.default_rng(0).random((256, 3))
    assert qmc.discrepancy(unit_sobol) < 0.3 * qmc.discrepancy(unit_random)


def test_distributions_map_the_unit_interval():
    spec = _spec(
        variables={
            "log": {"range": [1e-3, 1e1], "distribution": "loguniform"},
            "norm": {"range": [-1.0, 1.0], "distribution": "normal", "mean": 0.0, "std": 0.5},
            "n": {"range": [1, 10], "integer": True},
        }
    )
    pts = from_unit(spec.variables, np.array([[0.5, 0.5, 0.5], [0.0, 0.0, 0.0], [0.999999, 0.8413447, 0.999]]))
    assert pts[0][0] == pytest.approx(math.sqrt(1e-3 * 1e1))  # geometric middle
    assert pts[0][1] == pytest.approx(0.0, abs=1e-12)
    assert pts[1][0] == pytest.approx(1e-3) and pts[1][1] == pytest.approx(-1.0)
    assert isinstance(pts[0][2], int) and 1 <= pts[2][2] <= 10
    # truncated normal: P(X < 0.5) of N(0, 0.5) truncated to [-1, 1] at 1 sigma
    from scipy import stats

    inside = stats.norm.cdf(2) - stats.norm.cdf(-2)
    u = (stats.norm.cdf(1) - stats.norm.cdf(-2)) / inside
    assert from_unit(spec.variables, np.array([[0.5, u, 0.5]]))[0][1] == pytest.approx(0.5, rel=1e-9)


def test_saltelli_and_oat_sizes():
    spec = _spec(sensitivity={"method": "sobol", "samples": 64})
    assert len(saltelli_design(spec.variables, spec.sensitivity, 0).points) == 64 * (3 + 2)
    oat = oat_design(spec.variables, 4, [0.0, 0.0, 0.0])
    assert len(oat.points) == 1 + 3 * 4
    assert oat.labels[0] == "nominal" and oat.labels[1:5] == ["x1"] * 4
    assert all(p[1:] == (0.0, 0.0) for p in oat.points[1:5])


def test_point_key_is_exact_and_stable():
    assert point_key((0.1, 2, "a")) == point_key((0.1, 2, "a"))
    assert point_key((0.1,)) != point_key((0.1 + 1e-16 * 2,))
    assert point_key((np.float64(0.25),)) == point_key((0.25,))


def test_same_seed_same_design():
    spec = _spec()
    assert build_design(spec.variables, spec.design, 1).points == build_design(spec.variables, spec.design, 1).points
    assert build_design(spec.variables, spec.design, 1).points != build_design(spec.variables, spec.design, 2).points


@pytest.mark.parametrize(
    ("change", "key", "text"),
    [
        ({"variables": {"x1": {"range": [1.0, 0.0]}}}, "study variables.'x1'", "high > low"),
        ({"variables": {"x1": {"mean": 1.0}}}, "study variables.'x1'", "either range"),
        ({"colour": 1}, "study colour", "unknown key"),
        ({"stage": "nope"}, "study", "unknown stage"),
        ({"constraints": [{"response": "g", "max": 1.0}]}, "study", "not among responses"),
        ({"variables": {"x1": {"levels": [1, 2]}}, "sensitivity": {"samples": 64}}, "study", "ranged variables"),
        ({"sensitivity": {"samples": 100}}, "study sensitivity", "power of 2"),
        ({"optimize": {}}, "study", "objectives"),
        ({"constraints": [{"response": "f", "max": "g"}]}, "study", "bound 'g' is not among responses"),
        (
            {"constraints": [{"response": "f", "max": 1.0}, {"response": "f", "min": 0.0}]},
            "study",
            "one constraint per response",
        ),
    ],
)
def test_bad_study_names_the_key(change, key, text):
    with pytest.raises(ScenarioError) as err:
        _spec(**change)
    assert str(err.value).startswith(key) and text in str(err.value)


def test_constraint_bounds_may_be_other_responses():
    import pandas as pd

    from spreadsim.study.optimize import constraint_matrix

    spec = _spec(responses=["f", "limit"], constraints=[{"response": "f", "max": "limit", "min": -1.0}])
    frame = pd.DataFrame({"f": [0.5, 2.0, -3.0, 1.0, np.nan], "limit": [1.0, 1.5, 1.0, np.nan, 1.0]})
    np.testing.assert_array_equal(constraint_matrix(spec, frame)[:, 0], [0.0, 0.5, 2.0, np.inf, np.inf])


def test_a_variable_that_is_not_a_scenario_key_is_refused_before_running():
    from spreadsim.study.spec import check_variable_keys

    data = {
        "stage": "simulate_flex7",
        "variables": {"machine.hoper.mass": {"range": [500.0, 900.0]}},
        "responses": ["peak_z_m"],
        "design": {"samples": 4},
    }
    with pytest.raises(ScenarioError) as err:
        check_variable_keys(parse_study(data))
    assert str(err.value).startswith(
        "study variables.'machine.hoper.mass': 'hoper' is not a key of machine; accepted: "
    ) and "hopper" in str(err.value)
    data["variables"] = {"machine.hopper": {"range": [0.0, 1.0]}}
    with pytest.raises(ScenarioError, match="names a table"):
        check_variable_keys(parse_study(data))
    data["variables"] = {
        "vibration.trolley_position": {"range": [1.0, 7.0]},
        "machine.hopper.mass": {"levels": [800.0]},
    }
    check_variable_keys(parse_study(data))  # a key whose default is None is a key
