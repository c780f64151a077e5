"""The numpy models of the ROS nodes (uavtrack.ros.model) against the
library: the UAV kinematics with wind, the sensor's R, occlusion and the
Kalman recursion of the planner's filter reproduce ``evaluate``'s step
costs to 1e-9; the filter's predict over a step is §1's F and Q. No ROS
needed."""

from __future__ import annotations

import math

import numpy as np
import pytest

import uavtrack
from uavtrack.ros.model import ScenarioModel, Track, ncv_noise, ncv_transition


def _nbo_costs(model: ScenarioModel, controls: np.ndarray) -> np.ndarray:
    """The per-step costs tr(P_k) of §3 with the node's models: rollout,
    R at the nominal target positions, fused update of the visible UAVs."""
    roll = model.rollout(model.uav_states, controls)
    tracks = [
        Track(model.prior_means[i], model.prior_covs[i], model.process_noise[i])
        for i in range(model.n_targets)
    ]
    costs = []
    for k in range(1, controls.shape[1] + 1):
        c = 0.0
        for tr in tracks:
            tr.predict(model.dt)
            zs, rs = [], []
            for j in range(model.n_uavs):
                pos = roll[j, k, :2]
                if model.sees(pos, tr.mean[:2]):
                    rs.append(model.sensor_noise(j, pos, tr.mean[:2]))
                    zs.append(tr.mean[:2])  # the nominal measurement: the mean does not move
            tr.update_fused(zs, rs)
            c += float(np.trace(tr.cov))
        costs.append(c)
    return np.array(costs)


@pytest.mark.parametrize("preset", ["paper", "team", "urban"])
def test_models_reproduce_evaluate(preset: str) -> None:
    sc = uavtrack.Scenario.preset(preset)
    model = ScenarioModel(sc)
    rng = np.random.default_rng(5)
    for _ in range(3):
        a = rng.uniform(-1, 1, (model.n_uavs, model.horizon)) * model.limits[:, :1]
        b = rng.uniform(-1, 1, (model.n_uavs, model.horizon)) * np.degrees(model.limits[:, 1:2])
        controls = np.stack([a, b], axis=2)
        j, costs = uavtrack.evaluate(sc, controls)
        mine = _nbo_costs(model, controls)
        np.testing.assert_allclose(mine, costs, rtol=1e-9)
        assert math.isclose(mine.sum(), j, rel_tol=1e-9)


def test_urban_has_wind_and_occluders() -> None:
    # The evaluate check above covers wind and occlusion only if they matter.
    model = ScenarioModel(uavtrack.Scenario.preset("urban"))
    assert np.any(model.wind != 0.0)
    assert any(o.occludes for o in model.obstacles)
    assert any(not o.no_fly for o in model.obstacles)


def test_predict_is_ncv_model() -> None:
    q, dt = 0.5, 1.0
    tr = Track(np.array([1.0, 2.0, 3.0, 4.0]), np.eye(4), q)
    tr.predict(dt)
    f = ncv_transition(dt)
    np.testing.assert_allclose(tr.mean, [4.0, 6.0, 3.0, 4.0])
    np.testing.assert_allclose(tr.cov, f @ f.T + ncv_noise(q, dt))
    # Two half steps are one step (the model is exact for any step).
    tr2 = Track(np.array([1.0, 2.0, 3.0, 4.0]), np.eye(4), q)
    tr2.predict(0.5)
    tr2.predict(0.5)
    np.testing.assert_allclose(tr2.cov, tr.cov, rtol=1e-12)


def test_sensor_noise_formula() -> None:
    # §2 by hand: UAV at the origin, altitude 50, target at (30, 40).
    model = ScenarioModel(uavtrack.Scenario.preset("paper"))
    r = model.sensor_noise(0, [0.0, 0.0], [30.0, 40.0])
    rho = math.sqrt(30.0**2 + 40.0**2 + 50.0**2)
    rn, bn, fl = model.sensors[0]
    sa, sc = fl + rn * rho, fl + bn * rho
    d = np.array([30.0, 40.0])
    np.testing.assert_allclose(r, sc**2 * np.eye(2) + (sa**2 - sc**2) * np.outer(d, d) / rho**2)
    # Along the ground offset sc^2 + (sa^2 - sc^2) |d|^2 / rho^2, across it sc^2.
    u = d / np.linalg.norm(d)
    assert math.isclose(u @ r @ u, sc**2 + (sa**2 - sc**2) * 2500.0 / rho**2, rel_tol=1e-12)
    v = np.array([-u[1], u[0]])
    assert math.isclose(v @ r @ v, sc**2, rel_tol=1e-12)


def test_fused_update_is_sequential_update() -> None:
    tr = Track(np.zeros(4), np.diag([100.0, 100.0, 4.0, 4.0]), 0.5)
    r1 = np.array([[4.0, 1.0], [1.0, 9.0]])
    r2 = np.array([[16.0, -2.0], [-2.0, 5.0]])
    z1, z2 = np.array([1.0, -2.0]), np.array([3.0, 0.5])
    a = tr.copy()
    a.update_fused([z1, z2], [r1, r2])
    b = tr.copy()
    b.update(z1, r1)
    b.update(z2, r2)
    np.testing.assert_allclose(a.mean, b.mean, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(a.cov, b.cov, rtol=1e-10, atol=1e-12)
