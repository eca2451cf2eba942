"""Design studies end to end on a small dask LocalCluster: analytic responses with known
answers (Ishigami, Schaffer), failing and invalid points, seeds, the stage registry and
the batched flex7 path against the per-point simulation."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from spreadsim.scenario import ScenarioError
from spreadsim.study import open_client, parse_study, run_study, write_outputs
from tests.study_functions import ISHIGAMI_B, ishigami, ishigami_exact

PI = math.pi
ISHIGAMI = "python:tests.study_functions:ishigami"
CUBE = {"x1": {"range": [-PI, PI]}, "x2": {"range": [-PI, PI]}, "x3": {"range": [-PI, PI]}}


@pytest.fixture(scope="module")
def client():
    with open_client(n_workers=2) as c:
        yield c


def _spec(**data):
    return parse_study({"stage": ISHIGAMI, "variables": CUBE, "responses": ["f"], **data})


@pytest.mark.heavy
def test_ishigami_sobol_indices_and_optimum(client, tmp_path):
    spec = _spec(
        seed=3,
        objectives=[{"response": "f", "sense": "min"}],
        sensitivity={"method": "sobol", "samples": 1024},
        optimize={"method": "differential_evolution", "population": 30, "max_iterations": 100},
    )
    result = run_study(spec, tmp_path, client, progress=False)
    sobol = result.sensitivity["responses"]["f"]
    exact = ishigami_exact()
    assert result.sensitivity["n_points"] == 1024 * (3 + 2)
    for index in ("S1", "ST"):
        err = np.abs(np.array(sobol[index]) - np.array(exact[index]))
        assert err.max() < 0.02, (index, sobol[index], exact[index])  # estimator error ~0.01 at N = 1024
    # ordering the analytic indices imply: x2 dominates S1, x3 acts only through x1
    assert np.argmax(sobol["S1"]) == 1 and abs(sobol["S1"][2]) < 0.02 and sobol["ST"][2] > 0.2
    opt = result.optimization
    assert opt["success"] and opt["objective"]["f"] == pytest.approx(-1.0 - ISHIGAMI_B * PI**4, abs=1e-3)
    assert opt["best"]["x1"] == pytest.approx(-PI / 2, abs=0.02)
    assert abs(opt["best"]["x3"]) == pytest.approx(PI, abs=0.01)
    assert math.sin(opt["best"]["x2"]) == pytest.approx(0.0, abs=0.02)
    # every stored value is the function's own value at its point
    frame = result.frame
    assert len(frame) == frame["key"].nunique() == result.summary["n_points"]
    direct = [
        ishigami({"x1": a, "x2": b, "x3": c})["f"] for a, b, c in frame[["x1", "x2", "x3"]].itertuples(index=False)
    ]
    np.testing.assert_array_equal(frame["f"].to_numpy(), direct)
    paths = write_outputs(result, tmp_path)
    assert pd.read_parquet(paths[0])["key"].nunique() == len(frame)


def test_one_at_a_time_effects_are_the_analytic_ranges(client, tmp_path):
    # x2 = x3 = 0: f = sin x1 (range 2 over -pi..pi in 5 steps); x1 = x3 = 0: f = 7 sin^2 x2 (range 7);
    # x1 = x2 = 0: f = 0 for any x3
    spec = _spec(sensitivity={"method": "oat", "steps": 5})
    result = run_study(spec, tmp_path, client, progress=False)
    effects = result.sensitivity["responses"]["f"]
    assert result.sensitivity["nominal"] == {"x1": 0.0, "x2": 0.0, "x3": 0.0}
    np.testing.assert_allclose(effects["range"], [2.0, 7.0, 0.0], atol=1e-12)
    assert effects["sweeps"]["x1"]["x"] == pytest.approx([-PI, -PI / 2, 0.0, PI / 2, PI])


def test_nsga2_finds_the_schaffer_pareto_front(client, tmp_path):
    spec = parse_study(
        {
            "stage": "python:tests.study_functions:schaffer",
            "seed": 1,
            "variables": {"x": {"range": [-4.0, 6.0]}},
            "responses": ["f1", "f2"],
            "objectives": [{"response": "f1"}, {"response": "f2"}],
            "optimize": {"method": "nsga2", "population": 24, "max_iterations": 25},
        }
    )
    result = run_study(spec, tmp_path, client, progress=False)
    pareto = result.optimization["pareto"]
    assert len(pareto) >= 10
    xs = np.array([p["x"] for p in pareto])
    assert xs.min() >= -1e-3 and xs.max() <= 2.0 + 1e-3  # the Pareto set is 0 <= x <= 2
    assert np.ptp(xs) > 1.5  # spread along the front
    f1, f2 = np.array([p["f1"] for p in pareto]), np.array([p["f2"] for p in pareto])
    np.testing.assert_allclose(
        f2, (np.sqrt(f1) - 2.0) ** 2, atol=0.02
    )  # on the analytic front (x slightly < 0 allowed)
    # the summary's best designs are the non-dominated feasible stored points
    best = result.summary["best_designs"]
    assert best and all(-1e-3 <= b["x"] <= 2.0 + 1e-3 for b in best)


def test_failing_points_are_recorded_and_do_not_stop_the_study(client, tmp_path):
    spec = parse_study(
        {
            "stage": "python:tests.study_functions:failing_half",
            "variables": {"x": {"range": [0.0, 1.0]}},
            "responses": ["f"],
            "design": {"method": "full_factorial", "levels": 11},
            "execution": {"batch_size": 3},
        }
    )
    result = run_study(spec, tmp_path, client, progress=False)
    frame = result.frame.sort_values("x")
    assert list(frame["status"]) == ["ok"] * 5 + ["failed"] * 6
    np.testing.assert_array_equal(frame["f"].to_numpy()[:5], frame["x"].to_numpy()[:5])
    assert frame["f"].isna().to_numpy()[5:].all()
    assert all(
        e.startswith("ValueError: x = ") and "out of this function's domain" in e for e in frame["error"].to_numpy()[5:]
    )
    assert result.summary["n_failed"] == 6 and len(result.summary["failures"]) == 6


def test_invalid_design_point_is_reported_with_the_validation_error(client, tmp_path):
    spec = parse_study(
        {
            "stage": "simulate_flex7",
            "base": {"set": ["simulation.t_end=2.0", "simulation.rtol=1e-6"]},
            "variables": {"machine.hopper.mass": {"levels": [-50.0, 0.0, 900.0]}},
            "responses": ["peak_theta_x_rad", "beam_steel_mass_kg"],
            "design": {"method": "full_factorial"},
        }
    )
    result = run_study(spec, tmp_path, client, progress=False)
    frame = result.frame.set_index("machine.hopper.mass")
    assert frame.loc[900.0, "status"] == "ok" and frame.loc[900.0, "peak_theta_x_rad"] > 0.0
    for bad in (-50.0, 0.0):
        assert frame.loc[bad, "status"] == "invalid"
        assert frame.loc[bad, "error"].startswith("invalid scenario: machine.hopper.mass: ")
        assert "greater than 0" in frame.loc[bad, "error"]
        assert math.isnan(frame.loc[bad, "peak_theta_x_rad"])
    assert result.summary["n_invalid"] == 2 and result.summary["n_feasible"] == 1


def test_same_seed_gives_identical_designs_and_results(client, tmp_path):
    spec = _spec(seed=11, design={"method": "sobol", "samples": 64})
    a = run_study(spec, tmp_path / "a", client, progress=False).frame
    b = run_study(spec, tmp_path / "b", client, progress=False).frame
    c = run_study(
        _spec(seed=12, design={"method": "sobol", "samples": 64}), tmp_path / "c", client, progress=False
    ).frame
    cols = ["key", "x1", "x2", "x3", "f", "status"]
    pd.testing.assert_frame_equal(
        a.sort_values("key")[cols].reset_index(drop=True), b.sort_values("key")[cols].reset_index(drop=True)
    )
    assert set(a["key"]).isdisjoint(c["key"])


def test_flex7_batches_equal_the_per_point_simulation(client, tmp_path):
    """The vectorized batch (simulate_batch) and the per-point simulate() give the same
    responses, whatever the batch size and the worker a point lands on."""
    from spreadsim.lagrange.simulation import simulate
    from spreadsim.scenario import load_scenario

    base_set = ["simulation.t_end=16.0", "simulation.rtol=1e-7"]
    data = {
        "stage": "simulate_flex7",
        "seed": 2,
        "base": {"set": base_set},
        "variables": {"drive.x.a_max": {"range": [0.2, 0.8]}, "machine.beams.section.height": {"range": [0.4, 0.6]}},
        "responses": ["peak_theta_x_rad", "peak_z_m", "residual_sway_amplitude_rad", "beam_steel_mass_kg"],
        "design": {"method": "lhs", "samples": 6},
    }
    one = run_study(
        parse_study({**data, "execution": {"batch_size": 1}}), tmp_path / "one", client, progress=False
    ).frame
    six = run_study(
        parse_study({**data, "execution": {"batch_size": 6}}), tmp_path / "six", client, progress=False
    ).frame
    one, six = one.set_index("key").sort_index(), six.set_index("key").sort_index()
    assert (one["status"] == "ok").all()
    responses = data["responses"]
    pd.testing.assert_frame_equal(one[responses], six[responses])
    for key, row in one.iterrows():
        s = load_scenario(
            None,
            [
                *base_set,
                f"drive.x.a_max={row['drive.x.a_max']!r}",
                f"machine.beams.section.height={row['machine.beams.section.height']!r}",
            ],
        )
        summary = simulate("flex7", s).summary.to_json()
        for r in ("peak_theta_x_rad", "peak_z_m", "residual_sway_amplitude_rad"):
            assert row[r] == pytest.approx(summary[r], rel=1e-12), (key, r)


def test_output_folder_holding_a_study_needs_resume(client, tmp_path):
    spec = _spec(design={"method": "lhs", "samples": 8})
    run_study(spec, tmp_path, client, progress=False)
    with pytest.raises(ScenarioError, match="pass --resume"):
        run_study(spec, tmp_path, client, progress=False)
    again = run_study(spec, tmp_path, client, resume=True, progress=False)
    assert again.summary["n_computed_this_run"] == 0 and again.summary["n_reused_from_store"] == 8
    other = parse_study(
        {"stage": ISHIGAMI, "variables": CUBE, "responses": ["f", "x1_sq"], "design": {"method": "lhs", "samples": 8}}
    )
    with pytest.raises(ScenarioError, match="different study"):
        run_study(other, tmp_path, client, resume=True, progress=False)


@pytest.mark.heavy
def test_a_stage_added_to_the_registry_is_studied_without_changes(monkeypatch):
    """Any stage of spreadsim.chain.registry.STAGES runs per point, in a child process (its own
    main thread; a crash fails that point only), nested summary keys joined by dots."""
    import os

    from spreadsim.chain import registry as stages
    from spreadsim.study.evaluate import BatchJob, evaluate_batch
    from spreadsim.study.spec import parse_study as parse

    monkeypatch.setattr(
        stages,
        "STAGES",
        (*stages.STAGES, stages.Stage("weight", "test stage", "tests.study_functions:weight_stage")),
    )
    spec = parse(
        {
            "stage": "weight",
            "variables": {"machine.hopper.mass": {"levels": [100.0]}},
            "responses": ["weight.hopper_N", "main_thread", "pid", "beam_steel_mass_kg"],
            "design": {"method": "full_factorial"},
        }
    )
    job = BatchJob(
        spec.stage,
        tuple(spec.names),
        tuple(spec.responses),
        spec.base_scenario_dict(),
        ("a", "b", "c", "d"),
        ((100.0,), (200.0,), (-1.0,), (6000.0,)),
    )
    out = {r.key: r for r in evaluate_batch(job)}
    g = 9.81
    assert out["a"].status == "ok" and out["a"].responses["weight.hopper_N"] == pytest.approx(100.0 * g, rel=1e-3)
    assert out["b"].responses["weight.hopper_N"] == pytest.approx(
        2.0 * out["a"].responses["weight.hopper_N"], rel=1e-12
    )
    assert out["a"].responses["main_thread"] == 1.0 and out["a"].responses["pid"] not in (
        os.getpid(),
        out["b"].responses["pid"],
    )
    assert out["c"].status == "invalid" and "machine.hopper.mass" in out["c"].error
    assert out["d"].status == "failed" and out["d"].error.startswith("stage 'weight' process died (exit code 7)")
    bad = BatchJob(spec.stage, tuple(spec.names), ("weight.nope",), spec.base_scenario_dict(), ("a",), ((100.0,),))
    (res,) = evaluate_batch(bad)
    assert res.status == "failed" and "weight.nope" in res.error and "weight.hopper_N" in res.error


@pytest.mark.parametrize(
    ("method", "constraints", "x_opt"),
    [("nelder-mead", [], 0.0), ("powell", [], 0.0), ("differential_evolution", [{"response": "f2", "max": 1.0}], 1.0)],
)
@pytest.mark.heavy
def test_single_objective_optimizers_and_constraint_penalty(client, tmp_path, method, constraints, x_opt):
    # min x^2 over [-4, 6]: x = 0; with (x - 2)^2 <= 1 (x in [1, 3]): x = 1 on the constraint
    spec = parse_study(
        {
            "stage": "python:tests.study_functions:schaffer",
            "seed": 4,
            "variables": {"x": {"range": [-4.0, 6.0], "nominal": 3.0}},
            "responses": ["f1", "f2"],
            "objectives": [{"response": "f1"}],
            "constraints": constraints,
            "optimize": {
                "method": method,
                "max_iterations": 200,
                "population": 20,
                "tolerance": 1e-8,
                "penalty": 100.0,
            },
        }
    )
    result = run_study(spec, tmp_path, client, progress=False)
    opt = result.optimization
    assert opt["best"]["x"] == pytest.approx(x_opt, abs=2e-3)
    assert opt["feasible"]
    assert opt["n_evaluations"] >= result.summary["n_points"]  # repeated points come from the store
    assert result.summary["best_designs"][0]["x"] == pytest.approx(x_opt, abs=2e-3)
    # resumed, the optimizer replays its iterations from the store: nothing computed, same optimum
    again = run_study(spec, tmp_path, client, resume=True, progress=False)
    assert again.summary["n_computed_this_run"] == 0 and again.optimization["best"] == opt["best"]


@pytest.mark.heavy
def test_point_that_kills_its_worker_is_recorded_as_failed(tmp_path):
    """A point whose evaluation kills the worker process (as a segfault would) is isolated
    from its batch and stored as failed; the rest of the study completes."""
    import dask

    spec = parse_study(
        {
            "stage": "python:tests.study_functions:crashing_top",
            "variables": {"x": {"range": [0.0, 1.0]}},
            "responses": ["f"],
            "design": {"method": "full_factorial", "levels": 12},
            "execution": {"batch_size": 4},
        }
    )
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), open_client(n_workers=2) as own:
        result = run_study(spec, tmp_path, own, progress=False)
    frame = result.frame.sort_values("x")
    assert len(frame) == 12 and not result.lost
    assert list(frame["status"]) == ["ok"] * 11 + ["failed"]
    np.testing.assert_array_equal(frame["f"].to_numpy()[:11], frame["x"].to_numpy()[:11])
    assert frame["error"].iloc[-1].startswith("KilledWorker: ")
