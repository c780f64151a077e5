"""The Stone Soup adapter: movement controller, sensor, NBO sensor manager,
and the comparison with Stone Soup's brute-force manager on a short run."""

from __future__ import annotations

import datetime
import json
import math
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("stonesoup")

import uavtrack  # noqa: E402
from stonesoup.sensormanager import BruteForceSensorManager  # noqa: E402
from stonesoup.sensormanager.action import RealNumberActionGenerator  # noqa: E402
from stonesoup.sensormanager.reward import UncertaintyRewardFunction  # noqa: E402
from stonesoup.types.prediction import GaussianStatePrediction  # noqa: E402
from stonesoup.types.state import GaussianState  # noqa: E402
from stonesoup.types.track import Track  # noqa: E402
from stonesoup.predictor.kalman import KalmanPredictor  # noqa: E402
from stonesoup.updater.kalman import KalmanUpdater  # noqa: E402
from stonesoup.models.transition.linear import (  # noqa: E402
    CombinedLinearGaussianTransitionModel, ConstantVelocity)

from uavtrack.stonesoup import (  # noqa: E402
    AccelActionGenerator, BankActionGenerator, NboSensorManager, make_platform)
from uavtrack.stonesoup import compare  # noqa: E402

T0 = datetime.datetime(2026, 1, 1)
DT = datetime.timedelta(seconds=1)


def _cv(q):
    return CombinedLinearGaussianTransitionModel([ConstantVelocity(q), ConstantVelocity(q)])


def _track(scenario, i=0, q=None, t=T0):
    """Target i's prior as a Stone Soup track carrying its transition model."""
    f = scenario.facts()
    inv = [0, 2, 1, 3]
    m = np.asarray(f["target_means"][i])[inv]
    c = np.asarray(f["target_covs"][i])[np.ix_(inv, inv)]
    q = float(f["process_noise"][i]) if q is None else q
    return Track([GaussianStatePrediction(m.reshape(-1, 1), c, timestamp=t,
                                          transition_model=_cv(q))])


def test_generators_have_the_scenario_bounds(paper):
    p = make_platform(paper, 0, T0)
    gens = {g.attribute: g for g in p.actions(T0 + DT)}
    assert isinstance(gens["accel"], AccelActionGenerator)
    assert isinstance(gens["bank_deg"], BankActionGenerator)
    assert all(isinstance(g, RealNumberActionGenerator) for g in gens.values())
    assert (gens["accel"].min, gens["accel"].max) == (-5.0, 5.0)
    assert (gens["bank_deg"].min, gens["bank_deg"].max) == (-5.0, 5.0)
    banks = sorted(round(a.target_value, 9) for a in gens["bank_deg"])
    assert banks == [-5.0, -3.0, -1.0, 1.0, 3.0, 5.0]  # the scenario's [discrete] levels
    assert gens["bank_deg"].action_from_value(7.0) is None
    assert gens["bank_deg"].action_from_value(2.5).target_value == 2.5


def test_movable_follows_uavtrack_kinematics(paper):
    """Flying a uavtrack plan with the Stone Soup controller reproduces the
    UAV path that uavtrack's objective predicts."""
    r = uavtrack.plan(paper, "multistart", starts=3)
    p = make_platform(paper, 0, T0)
    for k in range(paper.horizon):
        gens = {g.attribute: g for g in p.actions(T0 + (k + 1) * DT)}
        p.add_actions([gens["accel"].action_from_value(r.controls[0, k, 0]),
                       gens["bank_deg"].action_from_value(r.controls[0, k, 1])])
        p.act(T0 + (k + 1) * DT)
    sim = uavtrack.simulate(paper, "multistart", starts=3, steps=1)
    # After one step the closed loop applied the plan's first control.
    p1 = make_platform(paper, 0, T0)
    gens = {g.attribute: g for g in p1.actions(T0 + DT)}
    p1.add_actions([gens["accel"].action_from_value(sim.controls[0, 0, 0]),
                    gens["bank_deg"].action_from_value(sim.controls[0, 0, 1])])
    p1.act(T0 + DT)
    mc = p1.movement_controller
    assert mc.state_vector[0, 0] == pytest.approx(sim.uav_states[1, 0, 0], abs=1e-9)
    assert mc.state_vector[1, 0] == pytest.approx(sim.uav_states[1, 0, 1], abs=1e-9)
    assert mc.speed == pytest.approx(sim.uav_states[1, 0, 2], abs=1e-9)
    assert math.degrees(mc.heading) % 360 == pytest.approx(sim.uav_states[1, 0, 3], abs=1e-9)
    assert len(p.movement_controller.states) == paper.horizon + 1


def test_nbo_manager_returns_first_step_actions(paper):
    p = make_platform(paper, 0, T0)
    sm = NboSensorManager(scenario=paper, platforms={p}, solver="multistart",
                          planner_options={"starts": 3})
    track = _track(paper)
    configs = sm.choose_actions({track}, T0 + DT)
    assert isinstance(configs, list) and len(configs) == 1
    (actionable, actions), = configs[0].items()
    assert actionable is p and len(actions) == 2
    # From the scenario's own belief, the first step equals uavtrack.plan's.
    r = uavtrack.plan(paper, "multistart", starts=3)
    got = {a.generator.attribute: a.target_value for a in actions}
    assert got["accel"] == pytest.approx(r.controls[0, 0, 0], abs=1e-12)
    assert got["bank_deg"] == pytest.approx(r.controls[0, 0, 1], abs=1e-12)
    assert sm.last_result is not None and sm.last_result.objective == pytest.approx(r.objective)


def test_bruteforce_works_with_the_platform(paper):
    p = make_platform(paper, 0, T0)
    cv = CombinedLinearGaussianTransitionModel([ConstantVelocity(0.5), ConstantVelocity(0.5)])
    reward = UncertaintyRewardFunction(KalmanPredictor(cv), KalmanUpdater(measurement_model=None))
    sm = BruteForceSensorManager(platforms={p}, reward_function=reward)
    config = sm.choose_actions({_track(paper)}, T0 + DT)[0]
    assert p in config
    banks = [a.target_value for a in config[p] if a.generator.attribute == "bank_deg"]
    assert len(banks) == 1 and abs(banks[0]) <= 5.0


def test_compare_short_run(tmp_path):
    res = compare.compare(uavtrack.Scenario.preset("paper"), runs=2, steps=8,
                          planner_options={"starts": 3})
    assert res["runs"] == 2 and res["baseline_reward"] == "UncertaintyRewardFunction"
    for m in ("nbo", "stonesoup_bruteforce"):
        assert res[m]["mean_error_m"] > 0 and res[m]["plan_time_s"] > 0
    # The command: one JSON object and a CDF plot.
    p = subprocess.run([sys.executable, "-m", "uavtrack.stonesoup.compare", "--json", "--runs",
                        "2", "--steps", "5", "--starts", "2", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert set(out) >= {"nbo", "stonesoup_bruteforce", "runs", "baseline_reward"}
    assert out["runs"] == 2
    assert set(out["nbo"]) == {"mean_error_m", "plan_time_s"}
    assert (tmp_path / "cdf.png").stat().st_size > 1000
    bad = subprocess.run([sys.executable, "-m", "uavtrack.stonesoup.compare", "--runs", "0"],
                         capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "runs: must be >= 1" in bad.stderr


# ------------------------------------------- mapping, tracks, errors (issue 29)

from stonesoup.movable.max_speed import MaxSpeedActionableMovable  # noqa: E402
from stonesoup.models.transition.linear import ConstantAcceleration  # noqa: E402
from stonesoup.platform import MovingPlatform  # noqa: E402
from stonesoup.types.array import StateVector  # noqa: E402

from uavtrack.stonesoup import NboRewardFunction, make_obstacles  # noqa: E402

TEAM = uavtrack.Scenario.preset("team")


def _actions(config):
    return [(a.generator.attribute, a.target_value) for p in config for a in config[p]]


def _team_manager(order=(0, 1), **kw):
    plats = [make_platform(TEAM, j, T0) for j in range(2)]
    sm = NboSensorManager(scenario=TEAM, uav_platforms=[plats[j] for j in order],
                          planner_options={"starts": 3}, **kw)
    return sm, plats


def test_platforms_map_to_uavs_by_the_order_given_and_track_order_is_irrelevant():
    """team has two different UAVs (bank 5 and 20 degrees) and three targets
    with different noises: the same tracks in any order give bit-identical
    plans, and UAV j is platform j of the list."""
    tracks = [_track(TEAM, i) for i in range(3)]
    plans = []
    for perm in ([0, 1, 2], [2, 0, 1], [1, 2, 0]):
        sm, plats = _team_manager()
        cfg = sm.choose_actions([tracks[i] for i in perm], T0 + DT)[0]
        assert list(cfg) == plats
        plans.append((sm.last_result.objective, sm.last_result.controls.tobytes(), _actions(cfg)))
    assert plans[0] == plans[1] == plans[2]
    # From the scenario's own beliefs the plan is uavtrack.plan's.
    r = uavtrack.plan(TEAM, "multistart", starts=3)
    assert plans[0][0] == pytest.approx(r.objective, rel=1e-12)
    # Each UAV keeps its own limits: UAV 1 may bank 20 degrees.
    facts = sm.last_problem.facts()
    assert list(facts["uav_limits"][:, 1]) == [5.0, 20.0]
    np.testing.assert_array_equal(np.sort(facts["process_noise"]), [0.1, 0.5, 0.5])
    # The platforms as a list work the same; as a set of two they are refused.
    plats = [make_platform(TEAM, j, T0) for j in range(2)]
    sm2 = NboSensorManager(scenario=TEAM, platforms=plats, planner_options={"starts": 3})
    assert _actions(sm2.choose_actions(tracks, T0 + DT)[0]) == plans[0][2]
    with pytest.raises(uavtrack.InputError, match="has no order"):
        NboSensorManager(scenario=TEAM, platforms=set(plats))


def test_tracks_appear_and_disappear_and_carry_their_own_noise(paper):
    p = make_platform(paper, 0, T0)
    sm = NboSensorManager(scenario="paper", platforms=[p], planner_options={"starts": 2})
    assert sm.choose_actions([_track(paper)], T0 + DT)
    assert sm.last_problem.n_targets == 1
    p.act(T0 + DT)
    # Two new tracks, one with another process noise; the first is 1 step old.
    second = Track([GaussianStatePrediction(StateVector([80.0, 1.0, -30.0, 0.0]),
                                            np.diag([25.0, 1.0, 25.0, 1.0]),
                                            timestamp=T0 + DT, transition_model=_cv(2.0))])
    third = Track([GaussianStatePrediction(StateVector([-50.0, 0.0, 60.0, 1.0]),
                                           np.diag([9.0, 1.0, 9.0, 1.0]),
                                           timestamp=T0 + DT, transition_model=_cv(0.25))])
    sm.choose_actions({_track(paper), second, third}, T0 + 2 * DT)
    f = sm.last_problem.facts()
    assert f["n_targets"] == 3
    assert sorted(f["process_noise"]) == [0.25, 0.5, 2.0]
    # The old track was predicted one step to the platforms' time.
    old = f["target_covs"][np.argmax(f["process_noise"] == 0.5)]
    assert np.trace(old) > np.trace(np.asarray(_track(paper).state.covar))
    p.act(T0 + 2 * DT)
    sm.choose_actions({third}, T0 + 3 * DT)
    assert sm.last_problem.n_targets == 1
    # No track: fly straight, reward 0.
    p.act(T0 + 3 * DT)
    cfg, rewards = sm.choose_actions(set(), T0 + 4 * DT, return_reward=True)
    assert [v for _, v in _actions(cfg[0])] == [0.0, 0.0] and list(rewards) == [0.0]


def test_return_reward_and_the_platforms_sensor(paper):
    p = make_platform(paper, 0, T0)
    p.sensors[0].range_noise = 0.3
    sm = NboSensorManager(scenario=paper, platforms=[p], planner_options={"starts": 2})
    configs, rewards = sm.choose_actions([_track(paper)], T0 + DT, return_reward=True)
    assert len(configs) == 1 and rewards.shape == (1,)
    assert rewards[0] == -sm.last_result.objective
    assert sm.last_problem.facts()["uav_sensors"][0][0] == 0.3


def _bad_platform():
    return MovingPlatform(movement_controller=MaxSpeedActionableMovable(
        states=[State(StateVector([0.0, 0.0]), timestamp=T0)], position_mapping=(0, 1)))


@pytest.mark.parametrize("make, match", [
    (lambda: NboSensorManager(scenario="paper", platforms=[_bad_platform()]),
     r"platforms\[0\]: movement controller MaxSpeedActionableMovable"),
    (lambda: NboSensorManager(scenario="paper", platforms=[make_platform("paper", 0, T0)],
                              reward_function=lambda *a: 0.0), "reward_function"),
    (lambda: NboSensorManager(scenario="team", platforms=[make_platform("team", 0, T0)]),
     "the scenario has 2 UAVs"),
])
def test_managers_that_do_not_fit_are_refused(make, match):
    with pytest.raises(uavtrack.InputError, match=match):
        make()


from stonesoup.types.state import State  # noqa: E402


@pytest.mark.parametrize("track, when, match", [
    (lambda: Track([GaussianStatePrediction(StateVector(np.zeros(6)), np.eye(6), timestamp=T0,
                                            transition_model=_cv(0.5))]), 1,
     "6 dimensions"),
    (lambda: Track([GaussianStatePrediction(
        StateVector(np.zeros(4)), np.eye(4), timestamp=T0,
        transition_model=CombinedLinearGaussianTransitionModel(
            [ConstantAcceleration(0.1), ConstantVelocity(0.1)]))]), 1,
     "ConstantAcceleration"),
    (lambda: Track([GaussianStatePrediction(
        StateVector(np.zeros(4)), np.eye(4), timestamp=T0,
        transition_model=CombinedLinearGaussianTransitionModel(
            [ConstantVelocity(0.1), ConstantVelocity(0.2)]))]), 1, "one q per target"),
    (lambda: Track([GaussianState(StateVector(np.zeros(4)), np.eye(4), timestamp=T0)]), 1,
     "no transition model"),
    (lambda: _track(uavtrack.Scenario.preset("paper")), 3, "timestamp: .* is 3 s after"),
    (lambda: _track(uavtrack.Scenario.preset("paper"), t=T0 + 2 * DT), 1, "after the platforms"),
])
def test_tracks_and_timestamps_that_do_not_fit_are_refused(paper, track, when, match):
    sm = NboSensorManager(scenario=paper, platforms=[make_platform(paper, 0, T0)])
    with pytest.raises(uavtrack.InputError, match=match):
        sm.choose_actions([track()], T0 + when * DT)


def test_a_default_transition_model_serves_tracks_without_one(paper):
    sm = NboSensorManager(scenario=paper, platforms=[make_platform(paper, 0, T0)],
                          transition_model=_cv(0.7), planner_options={"starts": 2})
    f = paper.facts()
    t = Track([GaussianState(StateVector(np.asarray(f["target_means"][0])[[0, 2, 1, 3]]),
                             np.eye(4) * 4.0, timestamp=T0)])
    sm.choose_actions([t], T0 + DT)
    assert list(sm.last_problem.facts()["process_noise"]) == [0.7]


def test_nbo_reward_function_drives_stone_soups_brute_force_manager():
    """BruteForceSensorManager with NboRewardFunction chooses the
    configuration of the smallest one-step J among every configuration
    (checked against uavtrack.evaluate of each)."""
    plats = [make_platform(TEAM, j, T0) for j in range(2)]
    reward = NboRewardFunction(scenario=TEAM, uav_platforms=plats, horizon=2)
    sm = BruteForceSensorManager(platforms=set(plats), reward_function=reward)
    tracks = {_track(TEAM, i) for i in range(3)}
    configs, rewards = sm.choose_actions(tracks, T0 + DT, return_reward=True)
    chosen = configs[0]
    problem = uavtrack.stonesoup.build_problem(TEAM.with_horizon(2), plats, tracks, T0 + DT)
    banks = [sorted(a.target_value for a in next(g for g in p.actions(T0 + DT)
                                                 if g.attribute == "bank_deg"))
             for p in plats]
    best = min(uavtrack.evaluate(problem, np.array([[[0.0, b0]] * 2, [[0.0, b1]] * 2])).objective
               for b0 in banks[0] for b1 in banks[1])
    assert rewards[0] == pytest.approx(-best, rel=1e-12)
    assert reward(chosen, tracks, T0 + DT) == rewards[0]


def test_the_stone_soup_world_holds_the_scenarios_obstacles():
    urban = uavtrack.Scenario.preset("urban")
    obs = make_obstacles(urban)
    occluding = [o for o in urban.facts()["obstacles"] if o["occludes"]]
    assert len(obs) == len(occluding) == 4
    p = make_platform(urban, 0, T0)
    assert p.sensors[0].obstacles == set(obs) or len(p.sensors[0].obstacles) == 4
    assert (p.movement_controller.wind_x, p.movement_controller.wind_y) == (1.0, -2.0)
    # obstacle[0] (x 70, y 30, r 20) hides target 0 (150, 60) from UAV 0 (0, 40).
    assert not p.sensors[0].sees(np.array([150.0, 60.0]))
    assert p.sensors[0].sees(np.array([0.0, 100.0]))


@pytest.mark.parametrize("name", ["paper", "team", "urban"])
def test_closed_loops_are_deterministic_for_a_seed(name):
    """Two runs with the same seed (new platforms, new track objects, sets
    iterated in other orders) give identical errors; every preset runs."""
    sc = uavtrack.Scenario.preset(name)
    a = compare.run_once(sc, "nbo", 7, 4, planner_options={"starts": 2})
    b = compare.run_once(sc, "nbo", 7, 4, planner_options={"starts": 2})
    assert a["errors_m"] == b["errors_m"]
    c = compare.run_once(sc, "stonesoup_bruteforce", 7, 3)
    assert len(c["errors_m"]) == 3


def test_compare_runs_on_every_preset():
    for name in uavtrack.Scenario.presets():
        res = compare.compare(uavtrack.Scenario.preset(name), runs=1, steps=2,
                              planner_options={"starts": 2})
        for m in ("nbo", "stonesoup_bruteforce"):
            assert np.isfinite(res[m]["mean_error_m"])


def test_a_shuffled_platform_list_with_its_scenario_gives_the_same_plan():
    """Listing the platforms in another order, with the scenario's UAVs in
    that order, plans the same: UAV j is platform j, nothing else."""
    table = TEAM.table()
    swapped = uavtrack.Scenario._from_table({**table, "uav": table["uav"][::-1]})
    tracks = [_track(TEAM, i) for i in range(3)]
    sm, plats = _team_manager()
    sm.choose_actions(tracks, T0 + DT)
    sm2 = NboSensorManager(scenario=swapped, platforms=plats[::-1],
                           planner_options={"starts": 3})
    sm2.choose_actions(tracks, T0 + DT)
    assert sm2.last_result.objective == pytest.approx(sm.last_result.objective, rel=1e-9)
    np.testing.assert_allclose(sm2.last_result.controls[::-1], sm.last_result.controls,
                               atol=1e-6)


def test_a_bad_state_mapping_is_named(paper):
    sm = NboSensorManager(scenario=paper, platforms=[make_platform(paper, 0, T0)],
                          state_mapping=(0, 0, 1, 2))
    with pytest.raises(uavtrack.InputError, match="state_mapping"):
        sm.choose_actions([_track(paper)], T0 + DT)
