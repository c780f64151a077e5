"""The scenario builder: keyword arguments and records, variants, TOML
round trips, complete facts, and sweeps over scenario fields."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import uavtrack
from uavtrack import InputError, Scenario

UAV = dict(x=0.0, y=0.0, speed=10.0, heading_deg=0.0, altitude=50.0, speed_min=5.0,
           speed_max=15.0, accel_max=5.0, bank_max_deg=5.0)
TARGET = dict(x=50.0, y=50.0, vx=1.0, vy=0.0, process_noise=0.5, pos_std=10.0, vel_std=2.0)


def built() -> Scenario:
    return Scenario.build(
        name="two",
        dt=1.0,
        horizon=6,
        uavs=[UAV, {**UAV, "x": 100.0, "bank_max_deg": 20.0, "range_noise": 0.2}],
        targets=[TARGET, {**TARGET, "x": -20.0, "process_noise": 0.1}],
        wind=(1.0, -0.5),
        obstacles=[dict(x=30.0, y=-40.0, radius=5.0, occludes=False)],
        min_separation=10.0,
        discrete={"accels": [0.0], "banks_deg": [-5.0, 0.0, 5.0]},
    )


def test_a_built_scenario_round_trips_through_toml_and_pickle() -> None:
    s = built()
    assert Scenario.from_toml(s.to_toml()) == s
    assert pickle.loads(pickle.dumps(s)) == s
    # Every preset too, rebuilt from its table.
    for name in Scenario.presets():
        p = Scenario.preset(name)
        assert Scenario._from_table(p.table()) == p
        assert Scenario.from_toml(p.replace(horizon=3).to_toml()) == p.with_horizon(3)


def test_a_built_scenario_equals_the_same_toml_text() -> None:
    text = """
name = "two"
dt = 1.0
horizon = 6
[[uav]]
x = 0.0
y = 0.0
speed = 10.0
heading_deg = 0.0
altitude = 50.0
speed_min = 5.0
speed_max = 15.0
accel_max = 5.0
bank_max_deg = 5.0
[[target]]
x = 50.0
y = 50.0
vx = 1.0
vy = 0.0
process_noise = 0.5
pos_std = 10.0
vel_std = 2.0
"""
    assert Scenario.build(name="two", dt=1.0, horizon=6, uavs=[UAV], targets=[TARGET]) == \
        Scenario.from_toml(text)


def test_facts_hold_the_environment_sensors_and_constraints() -> None:
    f = built().facts()
    assert f["n_uavs"] == 2 and f["n_targets"] == 2
    np.testing.assert_array_equal(f["wind"], [1.0, -0.5])
    assert f["obstacles"] == [dict(x=30.0, y=-40.0, radius=5.0, no_fly=True, occludes=False)]
    assert f["min_separation"] == 10.0
    assert f["uav_sensors"][1][0] == 0.2 and f["uav_sensors"][0][0] != 0.2
    assert f["uav_limits"][1][1] == 20.0
    np.testing.assert_array_equal(f["process_noise"], [0.5, 0.1])
    np.testing.assert_array_equal(f["discrete_banks_deg"], [-5.0, 0.0, 5.0])
    empty = Scenario.preset("paper").facts()
    assert empty["obstacles"] == [] and empty["min_separation"] == 0.0
    np.testing.assert_array_equal(empty["wind"], [0.0, 0.0])


def test_variants() -> None:
    s = built()
    assert s.replace(horizon=4).horizon == 4
    assert s.with_uav(None, **{**UAV, "y": 60.0}).n_uavs == 3
    assert s.without_uav(0).n_uavs == 1
    assert s.with_target(None, **TARGET).n_targets == 3
    assert s.without_target(1).n_targets == 1
    assert s.with_uav(1, speed=12.0).facts()["uav_states"][1][2] == 12.0
    assert s.with_target(0, process_noise=2.0).facts()["process_noise"][0] == 2.0
    assert list(s.with_sensor(floor=2.0).facts()["uav_sensors"][:, 2]) == [2.0, 2.0]
    assert s.with_sensor(0, range_noise=0.3).facts()["uav_sensors"][0][0] == 0.3
    np.testing.assert_array_equal(s.with_wind(0.0, 2.0).facts()["wind"], [0.0, 2.0])
    assert len(s.with_obstacle(0.0, 100.0, 3.0).facts()["obstacles"]) == 2
    assert s.replace(obstacles=None).facts()["obstacles"] == []
    assert s.with_separation(None).facts()["min_separation"] == 0.0
    assert s.replace(wind=None).facts()["wind"].tolist() == [0.0, 0.0]
    # A variant differs, the original is unchanged (immutable).
    assert s.replace(dt=0.5) != s and s.dt == 1.0
    # Planning works on a built scenario with different UAVs.
    r = uavtrack.plan(s, "multistart", starts=2)
    assert r.controls.shape == (2, 6, 2)


@pytest.mark.parametrize(
    "make, key",
    [
        (lambda s: s.with_uav(0, speed_min=0.0), "uav[0].speed_min"),
        (lambda s: s.with_uav(1, colour="red"), "uav[1].colour"),
        (lambda s: s.with_target(1, pos_std=-1.0), "target[1].pos_std"),
        (lambda s: s.with_sensor(1, floor=-1.0), "uav[1].sensor.floor"),
        (lambda s: s.replace(dt=float("nan")), "dt"),
        (lambda s: s.replace(horizon=0), "horizon"),
        (lambda s: s.replace(objective="entropy"), "objective.kind"),
        (lambda s: s.replace(colour=1), "colour"),
        (lambda s: s.with_uav(7, x=1.0), "uav[7]"),
        (lambda s: s.with_obstacle(0.0, 0.0, -1.0), "obstacle[1].radius"),
        (lambda s: s.replace(wind=3.0), "wind"),
        (lambda s: s.replace(uavs=[{k: v for k, v in UAV.items() if k != "speed"}]),
         "uav[0].speed"),
    ],
)
def test_bad_fields_are_named(make, key) -> None:
    with pytest.raises(InputError) as e:
        make(built())
    assert str(e.value).startswith(key), str(e.value)


def test_variants_of_a_with_state_scenario_are_refused() -> None:
    s = Scenario.preset("paper")
    moved = s.with_state(uav_states=[[1.0, 2.0, 10.0, 0.0]])
    with pytest.raises(InputError, match="with_state"):
        moved.replace(horizon=3)


def test_sweep_over_scenario_fields() -> None:
    t = uavtrack.sweep(
        "paper",
        {"target.process_noise": [0.1, 1.0], "uav[0].range_noise": [0.05, 0.2], "dt": [1.0]},
        runs=1,
        steps=3,
        solver="local",
        as_frame=False,
    )
    assert list(t["target.process_noise"]) == [0.1, 0.1, 1.0, 1.0]
    assert list(t["uav[0].range_noise"]) == [0.05, 0.2, 0.05, 0.2]
    # A case equals the Monte Carlo of the scenario variant.
    variant = Scenario.preset("paper").with_target(0, process_noise=1.0).with_sensor(
        0, range_noise=0.2)
    mc = uavtrack.montecarlo(variant, "local", runs=1, steps=3, as_frame=False)
    assert t["mean_error_m"][3] == mc["mean_error_m"][0]
    with pytest.raises(InputError, match=r"uav\[0\]\.colour: unknown key"):
        uavtrack.sweep("paper", {"uav.colour": [1]}, runs=1, steps=1)
    with pytest.raises(InputError, match="grid.bogus"):
        uavtrack.sweep("paper", {"bogus": [1]}, runs=1, steps=1)
