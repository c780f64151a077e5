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


def _track(scenario):
    f = scenario.facts()
    inv = [0, 2, 1, 3]
    m = np.asarray(f["target_means"][0])[inv]
    c = np.asarray(f["target_covs"][0])[np.ix_(inv, inv)]
    return Track([GaussianState(m.reshape(-1, 1), c, timestamp=T0)])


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
    with pytest.raises(uavtrack.InputError, match="tracks"):
        sm.choose_actions({track, _track(paper)}, T0 + DT)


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
    assert res["runs"] == 2
    for m in ("nbo", "stonesoup_bruteforce"):
        assert res[m]["mean_error_m"] > 0 and res[m]["plan_time_s"] > 0
    # The command: one JSON object and a CDF plot.
    p = subprocess.run([sys.executable, "-m", "uavtrack.stonesoup.compare", "--json", "--runs",
                        "2", "--steps", "5", "--starts", "2", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert set(out) >= {"nbo", "stonesoup_bruteforce", "runs"} and out["runs"] == 2
    assert set(out["nbo"]) == {"mean_error_m", "plan_time_s"}
    assert (tmp_path / "cdf.png").stat().st_size > 1000
    bad = subprocess.run([sys.executable, "-m", "uavtrack.stonesoup.compare", "--runs", "0"],
                         capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "runs: must be >= 1" in bad.stderr
