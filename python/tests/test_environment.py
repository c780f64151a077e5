"""Scenarios with wind, occluders, no-fly discs and a separation (spec §9)
through the package: the continuous solvers return feasible plans, the
same as the command-line tool, and honest ones when none exists."""

from __future__ import annotations

import numpy as np
import pytest

import uavtrack

BASE = """
name = "pair-env"
dt = 1.0
horizon = 8
[objective]
kind = "trace"
[[uav]]
x = 0.0
y = -40.0
speed = 10.0
heading_deg = 0.0
altitude = 50.0
speed_min = 5.0
speed_max = 15.0
accel_max = 3.0
bank_max_deg = 25.0
[[uav]]
x = 0.0
y = 40.0
speed = 10.0
heading_deg = 0.0
altitude = 50.0
speed_min = 5.0
speed_max = 15.0
accel_max = 3.0
bank_max_deg = 25.0
[[target]]
x = 70.0
y = 0.0
vx = 0.5
vy = 0.0
process_noise = 0.5
pos_std = 10.0
vel_std = 2.0
"""

ENV = """
[wind]
vx = 1.5
vy = -0.5
[constraints]
min_separation = 75.0
[[obstacle]]
x = 45.0
y = -35.0
radius = 12.0
[[obstacle]]
x = 40.0
y = 25.0
radius = 8.0
no_fly = false
"""


@pytest.mark.parametrize("solver,kw", [("local", {}), ("multistart", dict(starts=4)),
                                       ("local", dict(algorithm="panoc"))])
def test_continuous_solvers_return_feasible_plans(solver, kw):
    free = uavtrack.Scenario.from_toml(BASE)
    env = uavtrack.Scenario.from_toml(BASE + ENV)
    r_free = uavtrack.plan(free, solver, **kw)
    r = uavtrack.plan(env, solver, **kw)
    assert r.info["feasible"] is True and r.info["violation"] == 0.0
    assert r.info["stages"] > 1
    # The reported objective is the exact J of the plan.
    j, costs = uavtrack.evaluate(env, r.controls)
    assert j == r.objective
    assert np.isclose(costs.sum(), j, rtol=1e-12)
    # The environment changes the plan.
    assert not np.array_equal(r.controls, r_free.controls)


def test_multistart_records_per_start_feasibility():
    env = uavtrack.Scenario.from_toml(BASE + ENV)
    r = uavtrack.plan(env, "multistart", starts=5)
    starts = r.info["starts"]
    assert len(starts) == 5
    feasible = [s for s in starts if s["feasible"]]
    assert feasible, "no start ended feasible"
    assert r.objective == min(s["objective"] for s in feasible)
    for s in starts:
        assert (s["violation"] == 0.0) == s["feasible"]


def test_an_unavoidable_violation_is_reported_not_hidden():
    # Step 1 is fixed by the initial state: (10, -40) is 2 m from the centre
    # of a 5 m disc, so every plan violates by at least 3 m.
    env = uavtrack.Scenario.from_toml(BASE + "[[obstacle]]\nx = 12.0\ny = -40.0\nradius = 5.0\n")
    for solver in ("local", "multistart"):
        r = uavtrack.plan(env, solver)
        assert r.info["feasible"] is False
        assert r.info["violation"] >= 3.0 - 1e-9
        assert np.isfinite(r.objective)


def _urban_discs():
    tomllib = pytest.importorskip("tomllib")
    doc = tomllib.loads(uavtrack.Scenario.preset("urban").to_toml())
    return [
        (o["x"], o["y"], o["radius"]) for o in doc["obstacle"] if o.get("no_fly", True)
    ]


def _min_clearance(uav_states) -> float:
    discs = _urban_discs()
    pos = np.asarray(uav_states)[..., :2].reshape(-1, 2)
    return min(
        float(np.min(np.hypot(pos[:, 0] - x, pos[:, 1] - y) - r)) for x, y, r in discs
    )


def test_blind_simulation_flies_in_the_real_environment():
    # The aware beam search keeps out of the no-fly discs of `urban`; the
    # same planner blind to them flies into one (the truth keeps the
    # environment), as the command-line tool's `simulate --blind` does.
    aware = uavtrack.simulate("urban", "beam", steps=20)
    blind = uavtrack.simulate("urban", "beam", steps=20, blind=True)
    assert _min_clearance(aware.uav_states) >= 0.0
    assert _min_clearance(blind.uav_states) < 0.0
    t = uavtrack.montecarlo("urban", "beam", runs=2, steps=5, blind=True, as_frame=False)
    assert list(t["run"]) == [0, 1]
