"""Sensing limits and data association (spec §10) in the Python package:
the scenario builder's keys, their TOML round trip and errors, the facts,
the objective against the independent reference (sensing_ref.py), and the
Stone Soup adapter planning with a sensor's field of view and detection
probability."""

from __future__ import annotations

import datetime
import math
import pickle
from typing import Any, Dict

import numpy as np
import pytest

import uavtrack
from uavtrack import InputError, Scenario

import sensing_ref as ref

UAV = dict(x=0.0, y=0.0, speed=10.0, heading_deg=0.0, altitude=50.0, speed_min=5.0,
           speed_max=15.0, accel_max=5.0, bank_max_deg=20.0)
TARGET = dict(x=120.0, y=40.0, vx=1.0, vy=0.0, process_noise=0.5, pos_std=10.0, vel_std=2.0)
FOOTPRINT = dict(max_range=200.0, fov_deg=90.0, fov_center_deg=30.0, detection_probability=0.8,
                 clutter_rate=1.5)


def camera_like() -> Scenario:
    return Scenario.build(
        name="fp", dt=1.0, horizon=4,
        uavs=[{**UAV, **FOOTPRINT}, {**UAV, "y": 80.0, "fov_deg": 60.0}],
        targets=[TARGET, {**TARGET, "y": -30.0}],
        tracker={"association": "gnn", "gate_probability": 0.95},
        discrete={"accels": [0.0], "banks_deg": [-20.0, 0.0, 20.0]},
    )


TOML = """
name = "fp"
dt = 1.0
horizon = 4
[discrete]
accels = [0.0]
banks_deg = [-20.0, 0.0, 20.0]
[tracker]
association = "gnn"
gate_probability = 0.95
[[uav]]
x = 0.0
y = 0.0
speed = 10.0
heading_deg = 0.0
altitude = 50.0
speed_min = 5.0
speed_max = 15.0
accel_max = 5.0
bank_max_deg = 20.0
[uav.sensor]
max_range = 200.0
fov_deg = 90.0
fov_center_deg = 30.0
detection_probability = 0.8
clutter_rate = 1.5
[[uav]]
x = 0.0
y = 80.0
speed = 10.0
heading_deg = 0.0
altitude = 50.0
speed_min = 5.0
speed_max = 15.0
accel_max = 5.0
bank_max_deg = 20.0
[uav.sensor]
fov_deg = 60.0
[[target]]
x = 120.0
y = 40.0
vx = 1.0
vy = 0.0
process_noise = 0.5
pos_std = 10.0
vel_std = 2.0
[[target]]
x = 120.0
y = -30.0
vx = 1.0
vy = 0.0
process_noise = 0.5
pos_std = 10.0
vel_std = 2.0
"""


# ------------------------------------------------------------------ builder


def test_the_sensing_keys_build_the_same_scenario_as_toml_and_round_trip() -> None:
    s = camera_like()
    assert s == Scenario.from_toml(TOML)
    assert Scenario.from_toml(s.to_toml()) == s
    assert pickle.loads(pickle.dumps(s)) == s
    t = s.table()
    assert t["tracker"] == {"association": "gnn", "gate_probability": 0.95}
    assert t["uav"][0]["sensor"] == FOOTPRINT
    assert t["uav"][1]["sensor"] == {"fov_deg": 60.0}
    # The same keys under "sensor" instead of flat.
    nested = Scenario.build(
        name="fp", dt=1.0, horizon=4,
        uavs=[{**UAV, "sensor": FOOTPRINT}, {**UAV, "y": 80.0, "sensor": {"fov_deg": 60.0}}],
        targets=[TARGET, {**TARGET, "y": -30.0}],
        tracker={"association": "gnn", "gate_probability": 0.95},
        discrete={"accels": [0.0], "banks_deg": [-20.0, 0.0, 20.0]})
    assert nested == s


def test_facts_hold_the_footprints_and_the_tracker() -> None:
    f = camera_like().facts()
    fp = np.asarray(f["uav_footprints"])
    assert fp.shape == (2, 5)
    np.testing.assert_allclose(fp[0], [200.0, 90.0, 30.0, 0.8, 1.5], rtol=1e-14)
    np.testing.assert_allclose(fp[1], [math.inf, 60.0, 0.0, 1.0, 0.0], rtol=1e-14)
    assert f["association"] == "gnn" and f["gate_probability"] == 0.95
    plain = Scenario.preset("paper").facts()
    np.testing.assert_allclose(plain["uav_footprints"], [[math.inf, 360.0, 0.0, 1.0, 0.0]], rtol=1e-14)
    assert plain["association"] == "known" and plain["gate_probability"] == 0.99


def test_variants_set_and_remove_the_sensing_keys() -> None:
    s = camera_like()
    narrow = s.with_sensor(1, fov_deg=30.0, detection_probability=0.5)
    assert narrow.table()["uav"][1]["sensor"] == {"fov_deg": 30.0, "detection_probability": 0.5}
    assert narrow.table()["uav"][0]["sensor"] == FOOTPRINT
    everywhere = s.with_sensor(None, max_range=None, clutter_rate=None, fov_deg=None)
    assert everywhere.table()["uav"][0]["sensor"] == dict(fov_center_deg=30.0,
                                                          detection_probability=0.8)
    assert everywhere.table()["uav"][1]["sensor"] == {}
    via_uav = s.with_uav(1, fov_deg=45.0)
    assert via_uav.table()["uav"][1]["sensor"] == {"fov_deg": 45.0}
    known = everywhere.with_tracker("known")
    assert known.table()["tracker"] == {"association": "known", "gate_probability": 0.95}
    assert known.with_tracker(gate_probability=0.5).table()["tracker"]["gate_probability"] == 0.5
    assert "tracker" not in known.replace(tracker=None).table()
    # Clutter needs "gnn": removing the association of a cluttered scenario is refused.
    with pytest.raises(InputError, match=r"uav\[0\]\.sensor\.clutter_rate"):
        s.replace(tracker=None)
    with pytest.raises(InputError, match=r"uav\[0\]\.sensor\.clutter_rate"):
        s.with_tracker("known")


def test_none_leaves_a_sensing_key_out_and_with_uav_removes_it() -> None:
    s = camera_like()
    built = Scenario.build(
        name="fp", dt=1.0, horizon=4,
        uavs=[{**UAV, **FOOTPRINT, "fov_center_deg": None},
              {**UAV, "y": 80.0, "sensor": {"fov_deg": 60.0, "max_range": None}}],
        targets=[TARGET, {**TARGET, "y": -30.0}],
        tracker={"association": "gnn", "gate_probability": 0.95, "x": None},
        discrete={"accels": [0.0], "banks_deg": [-20.0, 0.0, 20.0]})
    assert built == s.with_sensor(0, fov_center_deg=None)
    assert built.table()["uav"][1]["sensor"] == {"fov_deg": 60.0}
    assert built.table()["tracker"] == {"association": "gnn", "gate_probability": 0.95}
    # with_uav: None removes the key, the last one removes the sensor table.
    assert "sensor" not in s.with_uav(1, fov_deg=None).table()["uav"][1]
    assert s.with_uav(0, max_range=None, clutter_rate=None) == \
        s.with_sensor(0, max_range=None, clutter_rate=None)
    assert s.with_uav(0, sensor={"fov_deg": None}).table()["uav"][0]["sensor"] == \
        {k: v for k, v in FOOTPRINT.items() if k != "fov_deg"}


@pytest.mark.parametrize("make,key", [
    (lambda: Scenario.build(name="x", dt=1.0, horizon=2,
                            uavs=[{**UAV, "fov_deg": 90.0, "sensor": {"fov_deg": 80.0}}],
                            targets=[TARGET]), r"uavs\[0\]\.fov_deg: given both"),
    (lambda: Scenario.build(name="x", dt=1.0, horizon=2, uavs=[{**UAV, "sensor": 3.0}],
                            targets=[TARGET]), r"uavs\[0\]\.sensor"),
    (lambda: Scenario.build(name="x", dt=1.0, horizon=2, uavs=[{**UAV, "x": None}],
                            targets=[TARGET]), r"uav\[0\]\.x"),
    (lambda: Scenario.build(name="x", dt=1.0, horizon=2, uavs=[{**UAV, "fov_deg": "wide"}],
                            targets=[TARGET]), r"uav\[0\]\.sensor\.fov_deg"),
    (lambda: camera_like().with_tracker(gate_probability=True), r"tracker\.gate_probability"),
    (lambda: camera_like().replace(tracker={"association": 3}), r"tracker\.association"),
    (lambda: camera_like().with_sensor(0, max_range=math.inf), r"uav\[0\]\.sensor\.max_range"),
    (lambda: camera_like().with_sensor(0, fov_center_deg=-720.0),
     r"uav\[0\]\.sensor\.fov_center_deg"),
    (lambda: camera_like().with_sensor(0, max_range=None), r"uav\[0\]\.sensor\.clutter_rate"),
])
def test_malformed_sensing_records_are_named(make, key) -> None:
    with pytest.raises(InputError, match=key):
        make()


@pytest.mark.parametrize("make,key", [
    (lambda: camera_like().with_sensor(0, max_range=0.0), r"uav\[0\]\.sensor\.max_range"),
    (lambda: camera_like().with_sensor(1, fov_deg=361.0), r"uav\[1\]\.sensor\.fov_deg"),
    (lambda: camera_like().with_sensor(1, fov_deg=0.0), r"uav\[1\]\.sensor\.fov_deg"),
    (lambda: camera_like().with_sensor(0, detection_probability=0.0),
     r"uav\[0\]\.sensor\.detection_probability"),
    (lambda: camera_like().with_sensor(0, detection_probability=1.5),
     r"uav\[0\]\.sensor\.detection_probability"),
    (lambda: camera_like().with_sensor(0, clutter_rate=-1.0), r"uav\[0\]\.sensor\.clutter_rate"),
    (lambda: camera_like().with_sensor(0, clutter_rate=math.inf),
     r"uav\[0\]\.sensor\.clutter_rate"),
    (lambda: camera_like().with_sensor(1, clutter_rate=1.0), r"uav\[1\]\.sensor\.clutter_rate"),
    (lambda: camera_like().with_tracker(gate_probability=1.0), r"tracker\.gate_probability"),
    (lambda: camera_like().with_tracker(gate_probability=0.0), r"tracker\.gate_probability"),
    (lambda: camera_like().with_tracker("jpda"), r"tracker\.association"),
    (lambda: camera_like().replace(tracker={"association": "gnn", "gating": 2}),
     r"tracker\.gating"),
    (lambda: camera_like().replace(tracker="gnn"), r"tracker"),
])
def test_bad_sensing_values_are_named(make, key) -> None:
    with pytest.raises(InputError, match=key):
        make()


def test_evaluate_equals_the_reference_with_footprints() -> None:
    s = camera_like()
    rng = np.random.default_rng(10)
    m = ref.model_from_dict(s.table())
    covered = []
    for _ in range(6):
        c = np.stack([rng.uniform(-5, 5, (2, 4)), rng.uniform(-20, 20, (2, 4))], axis=-1)
        want = ref.evaluate(m, [[{"accel": a, "bank_deg": b} for a, b in row] for row in c])
        got = uavtrack.evaluate(s, c)
        assert got.objective == pytest.approx(want.objective, rel=1e-9)
        np.testing.assert_allclose(got.step_costs, want.step_costs, rtol=1e-9)
        covered.append(want.coverage)
    cov = np.array(covered)
    assert cov.any() and not cov.all()


def test_sweep_over_a_sensing_key() -> None:
    # Range limits and Pd over the exact tree.
    s = camera_like().with_sensor(None, clutter_rate=None, fov_deg=None).replace(tracker=None)
    t = uavtrack.sweep(s, {"uav.detection_probability": [0.5, 1.0]}, runs=1, steps=2,
                       solver="tree", as_frame=False)
    assert list(t["uav.detection_probability"]) == [0.5, 1.0]
    assert len(t["mean_error_m"]) == 2


# --------------------------------------------------------------- Stone Soup

T0 = datetime.datetime(2026, 1, 1)
DT = datetime.timedelta(seconds=1)


def _stonesoup() -> Any:
    return pytest.importorskip("stonesoup")


def _track(scenario: Scenario, i: int) -> Any:
    from stonesoup.models.transition.linear import (
        CombinedLinearGaussianTransitionModel, ConstantVelocity)
    from stonesoup.types.prediction import GaussianStatePrediction
    from stonesoup.types.track import Track

    f = scenario.facts()
    inv = [0, 2, 1, 3]
    m = np.asarray(f["target_means"][i])[inv]
    c = np.asarray(f["target_covs"][i])[np.ix_(inv, inv)]
    q = float(f["process_noise"][i])
    cv = CombinedLinearGaussianTransitionModel([ConstantVelocity(q), ConstantVelocity(q)])
    return Track([GaussianStatePrediction(m.reshape(-1, 1), c, timestamp=T0,
                                          transition_model=cv)])


def _truth(x: float, y: float) -> Any:
    from stonesoup.types.groundtruth import GroundTruthState

    return GroundTruthState([[x], [0.0], [y], [0.0]], timestamp=T0)


def _blind_scenario() -> Scenario:
    """Two targets, one UAV with a narrow forward footprint."""
    return Scenario.build(
        name="ss-fp", dt=1.0, horizon=3,
        uavs=[{**UAV, "bank_max_deg": 30.0}],
        targets=[dict(TARGET, x=60.0, y=60.0), dict(TARGET, x=80.0, y=-10.0)],
        discrete={"accels": [0.0], "banks_deg": [-30.0, 0.0, 30.0]})


def test_the_stone_soup_sensor_detects_in_its_footprint_only() -> None:
    _stonesoup()
    from uavtrack.stonesoup import make_platform

    s = Scenario.preset("paper")
    p = make_platform(s, 0, T0, rng=np.random.default_rng(1))
    sensor = p.sensors[0]
    sensor.max_range = 100.0
    sensor.fov_angle = math.radians(90.0)
    ahead, left, far, behind = _truth(50, 10), _truth(10, 60), _truth(150, 0), _truth(-40, 0)
    assert sensor.covers([50, 10]) and not sensor.covers([10, 60])
    got = sensor.measure([ahead, left, far, behind])
    assert {d.groundtruth_path for d in got} == {ahead}
    # Turned to the left by its mounting yaw.
    sensor.rotation_offset = np.array([[0.0], [0.0], [math.pi / 2]])
    assert {d.groundtruth_path for d in sensor.measure([ahead, left, far, behind])} == {left}
    # Detection probability: the share of detections.
    sensor.rotation_offset = np.zeros((3, 1))
    sensor.detection_probability = 0.3
    n = sum(len(sensor.measure([ahead])) for _ in range(2000))
    assert abs(n / 2000 - 0.3) <= 5 * math.sqrt(0.3 * 0.7 / 2000)


def test_with_detection_probability_one_the_noise_stream_is_unchanged() -> None:
    _stonesoup()
    from uavtrack.stonesoup import make_platform

    s = Scenario.preset("paper")
    a = make_platform(s, 0, T0, rng=np.random.default_rng(4)).sensors[0]
    b = make_platform(s, 0, T0, rng=np.random.default_rng(4)).sensors[0]
    b.max_range, b.fov_angle, b.detection_probability = 1e6, 2 * math.pi, 1.0
    truth = [_truth(30, 40)]
    for _ in range(5):
        (da,), (db,) = a.measure(truth), b.measure(truth)
        np.testing.assert_array_equal(da.state_vector, db.state_vector)


def test_the_manager_plans_with_the_sensors_footprint_and_pd() -> None:
    _stonesoup()
    from uavtrack.stonesoup import build_problem, make_platform

    s = _blind_scenario()
    p = make_platform(s, 0, T0)
    sensor = p.sensors[0]
    sensor.max_range = 150.0
    sensor.fov_angle = math.radians(60.0)
    sensor.rotation_offset = np.array([[0.0], [0.0], [math.radians(20.0)]])
    sensor.detection_probability = 0.7
    tracks = {_track(s, 0), _track(s, 1)}
    problem = build_problem(s, [p], tracks, T0 + DT)
    assert problem is not None
    fp = np.asarray(problem.facts()["uav_footprints"])[0]
    np.testing.assert_allclose(fp, [150.0, 60.0, 20.0, 0.7, 0.0], rtol=1e-12)
    # The problem's J is the reference's with that footprint and Pd.
    d = s.table()
    d["uav"][0]["sensor"] = dict(max_range=150.0, fov_deg=60.0, fov_center_deg=20.0,
                                 detection_probability=0.7)
    m = ref.model_from_dict(d)
    rng = np.random.default_rng(2)
    for _ in range(4):
        c = np.stack([np.zeros((1, 3)), rng.uniform(-30, 30, (1, 3))], axis=-1)
        want = ref.evaluate(m, [[{"accel": a, "bank_deg": b} for a, b in c[0]]]).objective
        assert uavtrack.evaluate(problem, c).objective == pytest.approx(want, rel=1e-9)


def _aware_and_blind(solver: str, options: Dict[str, Any], **sensor: Any) -> tuple:
    """The J, under the problem built from a platform whose sensor has
    ``sensor``'s attributes, of the plan of a manager of that platform and
    of the plan of a manager of a platform without them; and that
    problem's planned objective."""
    from uavtrack.stonesoup import NboSensorManager, make_platform

    s = _blind_scenario()
    tracks = {_track(s, 0), _track(s, 1)}
    aware_p, blind_p = make_platform(s, 0, T0), make_platform(s, 0, T0)
    for k, v in sensor.items():
        setattr(aware_p.sensors[0], k, v)
    aware = NboSensorManager(scenario=s, platforms=[aware_p], solver=solver,
                             planner_options=dict(options))
    blind = NboSensorManager(scenario=s, platforms=[blind_p], solver=solver,
                             planner_options=dict(options))
    (cfg,) = aware.choose_actions(tracks, T0 + DT)
    blind.choose_actions(tracks, T0 + DT)
    assert aware.last_result is not None and blind.last_result is not None
    problem = aware.last_problem
    # The actions are the first step of the plan made with the footprint.
    (actions,) = cfg.values()
    first = {a.generator.attribute: a.target_value for a in actions}
    np.testing.assert_allclose([first["accel"], first["bank_deg"]],
                               aware.last_result.controls[0, 0], atol=1e-9)
    j_aware = uavtrack.evaluate(problem, aware.last_result.controls).objective
    j_blind = uavtrack.evaluate(problem, blind.last_result.controls).objective
    return j_aware, j_blind, aware.last_result.objective


def test_planning_for_the_range_and_pd_beats_planning_blind_to_them() -> None:
    """The exact (tree) optimum of the problem with the sensor's range
    limit and Pd, evaluated with them, is no worse than the optimum of the
    problem built from a sensor without limits, and here strictly better
    (the blind plan flies the target at 65 m out of range)."""
    _stonesoup()
    j_aware, j_blind, planned = _aware_and_blind("tree", {}, max_range=65.0,
                                                 detection_probability=0.6)
    assert j_aware == pytest.approx(planned, rel=1e-12)
    assert j_aware < 0.9 * j_blind


@pytest.mark.parametrize("solver,opts", [
    ("multistart", {"seed": 0}), ("multistart", {"seed": 1}),
    ("multistart", {"seed": 2}), ("multistart", {"seed": 3}), ("tree", {}),
])
def test_planning_for_the_field_of_view_keeps_targets_in_it(solver: str, opts: dict) -> None:
    """A Stone Soup sensor with a 50 deg field of view: the multi-start
    plan of a manager blind to it sees no target (J is the prior's
    propagation), the plan made with it sees some; the exact tree's plan
    made with it is at least as good as the tree's plan made without it (a
    plan over the same actions). J is the exact one of the problem with the
    field of view."""
    _stonesoup()
    j_aware, j_blind, planned = _aware_and_blind(
        solver, opts, fov_angle=math.radians(50.0))
    assert j_aware == pytest.approx(planned, rel=1e-12)
    d = _blind_scenario().table()
    d["uav"][0]["sensor"] = {"max_range": 1e-6}  # covers nothing
    unseen = ref.evaluate(ref.model_from_dict(d), [[{"accel": 0.0, "bank_deg": 0.0}] * 3])
    if solver == "tree":
        assert j_aware <= j_blind * (1.0 + 1e-12)
    else:
        assert j_blind == pytest.approx(unseen.objective, rel=1e-9)
    assert j_aware < 0.7 * unseen.objective


@pytest.mark.parametrize("attr,value,match", [
    ("fov_angle", 0.0, "fov_angle"),
    ("max_range", -1.0, "max_range"),
    ("detection_probability", 1.2, "detection_probability"),
    ("rotation_offset", np.array([[0.1], [0.0], [0.0]]), "rotation_offset"),
])
def test_a_stone_soup_sensor_that_does_not_fit_is_named(attr, value, match) -> None:
    _stonesoup()
    from uavtrack.stonesoup import build_problem, make_platform

    s = _blind_scenario()
    p = make_platform(s, 0, T0)
    setattr(p.sensors[0], attr, value)
    with pytest.raises(InputError, match=rf"platforms\[0\].*{match}"):
        build_problem(s, [p], {_track(s, 0)}, T0 + DT)


def test_make_platform_carries_the_scenarios_footprint() -> None:
    _stonesoup()
    from uavtrack.stonesoup import build_problem, make_platform

    s = camera_like()
    ps = [make_platform(s, j, T0) for j in range(2)]
    a = ps[0].sensors[0]
    assert a.max_range == 200.0 and a.detection_probability == 0.8
    assert a.fov_angle == pytest.approx(math.radians(90.0), rel=1e-15)
    assert float(np.asarray(a.rotation_offset).ravel()[2]) == pytest.approx(math.radians(30.0))
    assert math.isinf(ps[1].sensors[0].max_range)
    problem = build_problem(s, ps, {_track(s, 0), _track(s, 1)}, T0 + DT)
    # The footprint and Pd come back from the sensors; the planning problem
    # has no false alarms (they do not enter the planning J, spec §10).
    got, want = (np.asarray(x.facts()["uav_footprints"]) for x in (problem, s))
    np.testing.assert_allclose(got[:, :4], want[:, :4], rtol=1e-12)
    np.testing.assert_array_equal(got[:, 4], [0.0, 0.0])


def test_the_reward_function_ranks_by_the_j_with_the_field_of_view() -> None:
    """Stone Soup's BruteForceSensorManager with NboRewardFunction, on a
    platform whose sensor has a 60 deg field of view turned 20 deg left and
    Pd 0.7: each configuration's reward is -J of the reference with that
    footprint (the bank held over the horizon), and the chosen one the
    best; without the field of view the ranking differs."""
    _stonesoup()
    from stonesoup.sensormanager import BruteForceSensorManager

    from uavtrack.stonesoup import NboRewardFunction, make_platform

    s = _blind_scenario()
    tracks = {_track(s, 0), _track(s, 1)}
    d = s.table()
    d["horizon"] = 2
    d["uav"][0]["sensor"] = dict(fov_deg=60.0, fov_center_deg=20.0, detection_probability=0.7)
    m = ref.model_from_dict(d)
    chosen = {}
    for fov in (True, False):
        p = make_platform(s, 0, T0)
        if fov:
            p.sensors[0].fov_angle = math.radians(60.0)
            p.sensors[0].rotation_offset = np.array([[0.0], [0.0], [math.radians(20.0)]])
            p.sensors[0].detection_probability = 0.7
        reward = NboRewardFunction(scenario=s, uav_platforms=[p], horizon=2)
        sm = BruteForceSensorManager(platforms={p}, reward_function=reward)
        configs, rewards = sm.choose_actions(tracks, T0 + DT, return_reward=True)
        actions = configs[0][p]
        bank = next(a.target_value for a in actions if a.generator.attribute == "bank_deg")
        chosen[fov] = bank
        if fov:
            banks = sorted(a.target_value for a in next(
                g for g in p.actions(T0 + DT) if g.attribute == "bank_deg"))
            js = {b: ref.evaluate(m, [[{"accel": 0.0, "bank_deg": b}] * 2]).objective
                  for b in banks}
            assert rewards[0] == pytest.approx(-min(js.values()), rel=1e-9)
            assert js[bank] == min(js.values())
    assert chosen[True] != chosen[False]
