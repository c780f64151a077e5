"""The package gives the command-line tool's numbers, bit for bit, for the
same scenario, solver and seed."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import uavtrack
from conftest import read_csv


def cli_controls(out: dict) -> np.ndarray:
    return np.array([[[c["accel"], c["bank_deg"]] for c in row] for row in out["controls"]])


PLAN_CASES = [
    ("multistart", ["--starts", "5", "--seed", "3"], dict(starts=5, seed=3), None),
    ("local", ["--algorithm", "panoc"], dict(algorithm="panoc"), None),
    ("tree", ["--horizon", "4"], dict(), 4),
    ("tree", ["--horizon", "4", "--tree-method", "best-first"], dict(tree_method="best-first"), 4),
    ("prune-a", ["--k", "20", "--horizon", "6"], dict(k=20), 6),
    ("prune-b", ["--k", "20", "--weight", "0.3", "--horizon", "6"], dict(k=20, weight=0.3), 6),
    ("beam", ["--k", "8", "--horizon", "6"], dict(k=8), 6),
    ("hybrid", ["--horizon", "5", "--seeds", "3"], dict(leaves=3), 5),
]


@pytest.mark.parametrize("solver,flags,kw,horizon", PLAN_CASES)
@pytest.mark.parametrize("preset", ["paper", "team"])
def test_plan_matches_cli(cli_json, solver, flags, kw, horizon, preset):
    if preset == "team" and solver in ("tree", "hybrid"):
        flags = [f if f != "5" else "3" for f in flags]
        flags = [f if f != "4" else "2" for f in flags]
        horizon = 2 if solver == "tree" else 3
    out = cli_json("plan", "--preset", preset, "--solver", solver, *flags)
    sc = uavtrack.Scenario.preset(preset)
    if horizon is not None:
        sc = sc.with_horizon(horizon)
    r = uavtrack.plan(sc, solver, **kw)
    assert r.objective == out["objective"]
    assert r.status == out["status"]
    assert r.solver == out["solver"]
    assert np.array_equal(r.controls, cli_controls(out))
    assert np.array_equal(r.step_costs, np.array(out["step_costs"]))
    assert r.controls.shape == (sc.n_uavs, sc.horizon, 2)
    assert r.step_costs.shape == (sc.horizon,)
    assert r.info["iterations"] == out["iterations"]
    # Every statistic of the JSON is in `info` (timings aside).
    for key, val in out.items():
        if key in ("controls", "step_costs", "objective", "status", "solver", "scenario",
                   "horizon", "objective_kind") or key.endswith("time_s"):
            continue
        assert key in r.info, key
        if key != "starts":
            assert r.info[key] == val, key


def test_evaluate_matches_cli(cli_json, paper, tmp_path):
    r = uavtrack.plan(paper, "multistart", starts=3)
    plan_file = tmp_path / "plan.json"
    plan_file.write_text(json.dumps(r.to_json()))
    out = cli_json("evaluate", "--plan", str(plan_file))
    j, costs = uavtrack.evaluate(paper, r.controls)
    assert j == out["objective"] == r.objective
    assert np.array_equal(costs, np.array(out["step_costs"]))
    # The all-zero plan.
    zero = np.zeros((1, paper.horizon, 2))
    assert uavtrack.evaluate(paper, zero)[0] == cli_json("evaluate")["objective"]


def test_initial_plan_matches_cli(cli_json, paper, tmp_path):
    init = np.zeros((1, paper.horizon, 2))
    init[0, :, 1] = 4.0
    init[0, :, 0] = -1.0
    f = tmp_path / "init.json"
    f.write_text(json.dumps({"controls": [[{"accel": a, "bank_deg": b} for a, b in init[0]]]}))
    out = cli_json("plan", "--solver", "local", "--plan", str(f))
    r = uavtrack.plan(paper, "local", initial=init)
    assert r.objective == out["objective"]
    assert np.array_equal(r.controls, cli_controls(out))


def test_simulate_matches_cli(cli, cli_json, paper, tmp_path):
    out = cli_json("simulate", "--solver", "local", "--steps", "12", "--run", "3", "--seed", "7",
                   "--out", str(tmp_path))
    r = uavtrack.simulate(paper, "local", steps=12, run=3, seed=7)
    assert r.run_seed == out["run_seed"] == uavtrack.run_seed(7, 3)
    assert r.mean_error_m == out["mean_error_m"]
    assert r.final_error_m == out["final_error_m"]
    assert r.mean_cov_trace == out["mean_cov_trace"]
    rows = read_csv(tmp_path / "steps.csv")
    assert len(rows) == 13 == r.truth.shape[0]
    for k, row in enumerate(rows):
        assert float(row["target0_truth_x_m"]) == r.truth[k, 0, 0]
        assert float(row["target0_est_vy_mps"]) == r.estimate[k, 0, 3]
        assert float(row["target0_error_m"]) == r.error_m[k, 0]
        assert float(row["uav0_heading_deg"]) == r.uav_states[k, 0, 3]
        if k > 0:
            assert float(row["uav0_bank_deg"]) == r.controls[k - 1, 0, 1]
            assert row["status"] == r.status[k - 1]
            assert float(row["planned_objective"]) == r.planned_objective[k - 1]


def test_montecarlo_matches_cli(cli_json, paper, tmp_path):
    out = cli_json("montecarlo", "--solvers", "local,multistart", "--starts", "3",
                   "--runs", "6", "--steps", "8", "--seed", "11", "--out", str(tmp_path),
                   "--quiet")
    t = uavtrack.montecarlo(paper, ["local", "multistart"], starts=3, runs=6, steps=8, seed=11,
                            as_frame=False)
    rows = read_csv(tmp_path / "runs.csv")
    assert len(rows) == 12 == len(t["run"])
    for i, row in enumerate(rows):
        assert row["planner"] == t["planner"][i]
        assert int(row["run"]) == t["run"][i]
        assert int(row["seed"]) == t["seed"][i]
        for col in ("mean_error_m", "final_error_m", "mean_cov_trace"):
            assert float(row[col]) == t[col][i], col
    means = {p["solver"]: p["mean_error_m"] for p in out["planners"]}
    for name in ("local", "multistart"):
        sel = t["planner"] == name
        assert math.isclose(float(np.mean(t["mean_error_m"][sel])), means[name], rel_tol=1e-12)


def test_montecarlo_margins_match_cli(cli_json, tmp_path):
    # The constraint columns: the CLI's values on `urban`, aware and blind;
    # NaN where the CLI leaves the cell empty (no such constraint).
    for blind in (False, True):
        out_dir = tmp_path / f"mc-{blind}"
        flags = ["--blind"] if blind else []
        cli_json("montecarlo", "--preset", "urban", "--solver", "beam", "--runs", "3",
                 "--steps", "6", "--out", str(out_dir), "--quiet", *flags)
        t = uavtrack.montecarlo("urban", "beam", runs=3, steps=6, blind=blind, as_frame=False)
        rows = read_csv(out_dir / "runs.csv")
        for i, row in enumerate(rows):
            for col in ("min_clearance_m", "min_separation_margin_m"):
                assert float(row[col]) == t[col][i], col
    t = uavtrack.montecarlo("paper", "local", runs=2, steps=3, as_frame=False)
    assert np.isnan(t["min_clearance_m"]).all() and np.isnan(t["min_separation_margin_m"]).all()


def test_threads_do_not_change_results(paper):
    a = uavtrack.montecarlo(paper, "multistart", starts=4, runs=4, steps=5, threads=1,
                            as_frame=False)
    b = uavtrack.montecarlo(paper, "multistart", starts=4, runs=4, steps=5, threads=2,
                            as_frame=False)
    assert np.array_equal(a["mean_error_m"], b["mean_error_m"])


def test_bad_scenario_message_matches_cli(cli, tmp_path):
    text = uavtrack.Scenario.preset("paper").to_toml().replace("speed_min = 5.0", "speed_min = 0")
    f = tmp_path / "bad.toml"
    f.write_text(text)
    p = cli("plan", "--scenario", str(f), check=False)
    assert p.returncode == 2
    with pytest.raises(uavtrack.InputError) as e:
        uavtrack.Scenario.load(f)
    assert p.stderr.strip() == f"error: {e.value}"
    assert "uav[0].speed_min" in str(e.value)


def test_bad_solver_message_matches_cli(cli, paper):
    p = cli("plan", "--solver", "nope", check=False)
    assert p.returncode == 2
    with pytest.raises(uavtrack.InputError) as e:
        uavtrack.plan(paper, "nope")
    assert p.stderr.strip() == f"error: {e.value}"


def test_bad_plan_message_matches_cli(cli, paper, tmp_path):
    bad = np.zeros((1, paper.horizon, 2))
    bad[0, 3, 1] = 7.0
    f = tmp_path / "bad.json"
    f.write_text(json.dumps({"controls": [[{"accel": a, "bank_deg": b} for a, b in bad[0]]]}))
    p = cli("evaluate", "--plan", str(f), check=False)
    assert p.returncode == 2
    with pytest.raises(uavtrack.InputError) as e:
        uavtrack.evaluate(paper, bad)
    assert p.stderr.strip() == f"error: plan {f}: {e.value}"
