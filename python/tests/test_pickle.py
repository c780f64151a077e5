"""Every object that crosses to a Dask worker pickles, and comes back equal."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import uavtrack


@pytest.mark.parametrize("name", uavtrack.Scenario.presets())
def test_scenario_toml_round_trip(name):
    s = uavtrack.Scenario.preset(name)
    assert uavtrack.Scenario.from_toml(s.to_toml()) == s
    s5 = s.with_horizon(5)
    assert s5 != s and s5.horizon == 5
    assert uavtrack.Scenario.from_toml(s5.to_toml()) == s5
    for obj in (s, s5):
        back = pickle.loads(pickle.dumps(obj))
        assert back == obj and back.horizon == obj.horizon


def test_properties(paper):
    assert (paper.name, paper.horizon, paper.dt, paper.n_uavs, paper.n_targets) == (
        "paper", 10, 1.0, 1, 1)
    with pytest.raises(AttributeError):
        paper.horizon = 3  # type: ignore[misc]
    team = uavtrack.Scenario.preset("team")
    assert (team.n_uavs, team.n_targets) == (2, 3)
    f = team.facts()
    assert f["uav_limits"].shape == (2, 5) and f["target_covs"].shape == (3, 4, 4)


def test_load(tmp_path, paper):
    p = tmp_path / "s.toml"
    p.write_text(paper.to_toml())
    assert uavtrack.Scenario.load(p) == paper
    assert uavtrack.Scenario.load(str(p)) == paper


def test_with_state_pickles_exactly(paper):
    covs = np.array([[[30.0, 1.0, 0.5, 0.0], [1.0, 20.0, 0.0, 0.1],
                      [0.5, 0.0, 3.0, 0.2], [0.0, 0.1, 0.2, 2.0]]])
    s = paper.with_state(uav_states=[[5.0, -3.0, 11.0, 33.3]], target_means=[[50, 20, 1, -1]],
                         target_covs=covs)
    assert s != paper
    back = pickle.loads(pickle.dumps(s))
    assert back == s
    assert uavtrack.plan(back, "local").objective == uavtrack.plan(s, "local").objective
    f = s.facts()
    assert np.array_equal(f["target_covs"], covs)
    assert abs(f["uav_states"][0, 3] - 33.3) < 1e-12


def test_results_pickle(paper):
    r = uavtrack.plan(paper, "multistart", starts=3)
    r2 = pickle.loads(pickle.dumps(r))
    assert r2.objective == r.objective and np.array_equal(r2.controls, r.controls)
    assert r2.info == r.info
    sim = uavtrack.simulate(paper, "local", steps=4)
    sim2 = pickle.loads(pickle.dumps(sim))
    assert np.array_equal(sim2.truth, sim.truth) and sim2.status == sim.status
    assert np.array_equal(sim2.clearance_m, sim.clearance_m, equal_nan=True)
    assert np.array_equal(r2.uav_path, r.uav_path)
    e = uavtrack.evaluate(paper, r)
    e2 = pickle.loads(pickle.dumps(e))
    assert (e2.objective, e2.feasible, e2.violation) == (e.objective, e.feasible, e.violation)
    assert np.array_equal(e2.posterior_covs, e.posterior_covs)


def test_sim_result_margins_on_urban():
    """SimResult carries the clearance and separation margins per step and
    their minima, as the Monte Carlo table's columns."""
    sim = uavtrack.simulate("urban", "beam", steps=4, run=1)
    assert sim.clearance_m.shape == (5,) and sim.separation_margin_m.shape == (5,)
    assert sim.min_clearance_m == np.min(sim.clearance_m)
    assert sim.min_separation_margin_m == np.min(sim.separation_margin_m)
    t = uavtrack.montecarlo("urban", "beam", runs=2, steps=4, as_frame=False)
    assert t["min_clearance_m"][1] == sim.min_clearance_m
    assert t["min_separation_margin_m"][1] == sim.min_separation_margin_m
    paper = uavtrack.simulate("paper", "local", steps=2)
    assert np.isnan(paper.min_clearance_m) and np.isnan(paper.separation_margin_m).all()
