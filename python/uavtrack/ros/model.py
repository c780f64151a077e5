"""The models of the specification in numpy, for the ROS nodes.

The planner node runs its own Kalman filter on the detections it receives,
and the simulator node plays the truth; both need the scenario's models
outside the Rust library's closed loop:

* UAV kinematics (§1, with the wind of §9): :meth:`ScenarioModel.uav_step`;
* the nearly-constant-velocity target model (§1) for any time step:
  :func:`ncv_transition`, :func:`ncv_noise`;
* the sensor's measurement covariance ``R`` (§2):
  :meth:`ScenarioModel.sensor_noise`;
* line of sight (§9) and the sensor's footprint (§10):
  :meth:`ScenarioModel.sees`, :meth:`ScenarioModel.covers`;
* the Kalman filter of §5: :class:`Track`.

The figures come from :meth:`uavtrack.Scenario.facts` and, for the parts
that ``facts`` does not carry (wind, obstacles, sensing limits), from the
scenario's TOML text (:meth:`uavtrack.Scenario.to_toml`). Units are SI,
angles radians inside (headings, bank angles), as in the library.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

#: A 1-D array or sequence of floats.
Vector = Any

try:  # Python >= 3.11
    import tomllib as _toml
except ImportError:  # pragma: no cover - Python 3.9/3.10
    import tomli as _toml  # type: ignore[no-redef]

from .._api import Scenario

__all__ = [
    "Obstacle",
    "ScenarioModel",
    "SensorLimits",
    "Track",
    "ncv_noise",
    "ncv_transition",
    "segment_distance",
    "wrap_angle",
]


def ncv_transition(dt: float) -> np.ndarray:
    """``F`` of the nearly-constant-velocity model over ``dt`` seconds."""
    f = np.eye(4)
    f[0, 2] = f[1, 3] = dt
    return f


def ncv_noise(q: float, dt: float) -> np.ndarray:
    """``Q`` of the nearly-constant-velocity model over ``dt`` seconds
    (``q`` the process noise, m²/s³)."""
    a, b, c = dt**3 / 3.0, dt**2 / 2.0, dt
    return q * np.array(
        [[a, 0.0, b, 0.0], [0.0, a, 0.0, b], [b, 0.0, c, 0.0], [0.0, b, 0.0, c]]
    )


def wrap_angle(a: float) -> float:
    """``a`` (rad) wrapped to ``(-pi, pi]``."""
    w = math.fmod(a + math.pi, 2.0 * math.pi)
    if w <= 0.0:
        w += 2.0 * math.pi
    return w - math.pi


def segment_distance(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    """Distance from point ``c`` to the segment ``a``–``b`` (2-D)."""
    ab = b - a
    den = float(ab @ ab)
    t = 0.0 if den == 0.0 else min(1.0, max(0.0, float((c - a) @ ab) / den))
    return float(np.linalg.norm(a + t * ab - c))


@dataclasses.dataclass(frozen=True)
class Obstacle:
    """A disc on the ground (§9)."""

    x: float
    y: float
    radius: float
    no_fly: bool = True
    occludes: bool = True


@dataclasses.dataclass(frozen=True)
class SensorLimits:
    """A sensor's footprint and detection probability (§10); the defaults
    are a sensor without limits."""

    max_range: float = math.inf
    fov: float = 2.0 * math.pi  # rad, full width
    fov_center: float = 0.0  # rad, relative to the heading
    detection_probability: float = 1.0


class ScenarioModel:
    """The fixed figures of a scenario, as the models above use them.

    Attributes: ``dt``, ``gravity``, ``horizon``, ``n_uavs``,
    ``n_targets``; per UAV ``limits`` rows ``[accel_max, bank_max (rad),
    speed_min, speed_max, altitude]`` and ``sensors`` rows
    ``[range_noise, bearing_noise, floor]``; ``sensor_limits`` (§10),
    ``wind`` (m/s), ``obstacles``, ``min_separation``; per target
    ``process_noise`` and the prior ``prior_means`` ``(n, 4)`` and
    ``prior_covs`` ``(n, 4, 4)``; ``uav_states`` the initial UAV states
    ``[x, y, speed, heading (rad)]``.
    """

    def __init__(self, scenario: Scenario) -> None:
        f = scenario.facts()
        self.scenario = scenario
        self.name: str = f["name"]
        self.dt: float = float(f["dt"])
        self.gravity: float = float(f["gravity"])
        self.horizon: int = int(f["horizon"])
        self.n_uavs: int = int(f["n_uavs"])
        self.n_targets: int = int(f["n_targets"])
        lim = np.array(f["uav_limits"], dtype=float)
        lim[:, 1] = np.radians(lim[:, 1])
        self.limits: np.ndarray = lim
        self.sensors: np.ndarray = np.array(f["uav_sensors"], dtype=float)
        st = np.array(f["uav_states"], dtype=float)
        st[:, 3] = np.radians(st[:, 3])
        self.uav_states: np.ndarray = st
        self.process_noise: np.ndarray = np.array(f["process_noise"], dtype=float)
        self.prior_means: np.ndarray = np.array(f["target_means"], dtype=float)
        self.prior_covs: np.ndarray = np.array(f["target_covs"], dtype=float)
        doc: Dict[str, Any] = _toml.loads(scenario.to_toml())
        wind = doc.get("wind", {})
        self.wind: np.ndarray = np.array([float(wind.get("vx", 0.0)), float(wind.get("vy", 0.0))])
        self.min_separation: float = float(doc.get("constraints", {}).get("min_separation", 0.0))
        self.obstacles: List[Obstacle] = [
            Obstacle(
                float(o["x"]),
                float(o["y"]),
                float(o["radius"]),
                bool(o.get("no_fly", True)),
                bool(o.get("occludes", True)),
            )
            for o in doc.get("obstacle", [])
        ]
        self.sensor_limits: List[SensorLimits] = []
        for u in doc.get("uav", [])[: self.n_uavs]:
            s = u.get("sensor", {})
            self.sensor_limits.append(
                SensorLimits(
                    max_range=float(s.get("max_range", math.inf)),
                    fov=math.radians(float(s.get("fov_deg", 360.0))),
                    fov_center=math.radians(float(s.get("fov_center_deg", 0.0))),
                    detection_probability=float(s.get("detection_probability", 1.0)),
                )
            )
        while len(self.sensor_limits) < self.n_uavs:
            self.sensor_limits.append(SensorLimits())

    # ---------------------------------------------------------------- UAVs

    def uav_step(self, j: int, state: np.ndarray, accel: float, bank: float) -> np.ndarray:
        """UAV ``j``'s state ``[x, y, V, theta]`` after one step ``dt`` with
        acceleration ``accel`` and bank ``bank`` (rad), both clamped into its
        bounds (§1, wind of §9)."""
        a_max, b_max, v_min, v_max, _ = self.limits[j]
        a = min(a_max, max(-a_max, accel))
        phi = min(b_max, max(-b_max, bank))
        return self.uav_turn_step(j, state, state[2] + a * self.dt, self.gravity * math.tan(phi) / state[2])

    def uav_turn_step(self, j: int, state: np.ndarray, speed: float, turn_rate: float) -> np.ndarray:
        """UAV ``j``'s state after one step flown with the commanded speed
        after the step ``speed`` (clamped into its speed range) and turn
        rate ``turn_rate`` (rad/s): position and heading use the speed
        before the step, as in §1. ``uav_step`` with ``speed = V + a dt``
        and ``turn_rate = g tan(phi) / V``."""
        _, _, v_min, v_max, _ = self.limits[j]
        x, y, v, th = (float(s) for s in state)
        t = self.dt
        return np.array(
            [
                x + (v * math.cos(th) + self.wind[0]) * t,
                y + (v * math.sin(th) + self.wind[1]) * t,
                min(v_max, max(v_min, speed)),
                th + turn_rate * t,
            ]
        )

    def rollout(self, states: np.ndarray, controls: np.ndarray) -> np.ndarray:
        """UAV positions along a plan: ``states`` ``(n_uavs, 4)``,
        ``controls`` ``(n_uavs, H, 2)`` (accel, bank in *degrees*, as
        :class:`uavtrack.PlanResult` has them). Returns ``(n_uavs, H + 1,
        4)`` states, the first the given ones."""
        n, h = controls.shape[0], controls.shape[1]
        out = np.zeros((n, h + 1, 4))
        for j in range(n):
            s = np.array(states[j], dtype=float)
            out[j, 0] = s
            for k in range(h):
                s = self.uav_step(j, s, float(controls[j, k, 0]), math.radians(float(controls[j, k, 1])))
                out[j, k + 1] = s
        return out

    # -------------------------------------------------------------- sensor

    def sensor_noise(self, j: int, uav_xy: Vector, target_xy: Vector) -> np.ndarray:
        """``R`` (2×2) of UAV ``j``'s sensor at ``uav_xy`` for a target at
        ``target_xy`` (§2)."""
        range_noise, bearing_noise, floor = self.sensors[j]
        h = self.limits[j, 4]
        d = np.asarray(target_xy, dtype=float) - np.asarray(uav_xy, dtype=float)
        rho2 = float(d @ d) + h * h
        rho = math.sqrt(rho2)
        sa = floor + range_noise * rho
        sc = floor + bearing_noise * rho
        return sc * sc * np.eye(2) + (sa * sa - sc * sc) * np.outer(d, d) / rho2

    def sees(self, uav_xy: Vector, target_xy: Vector) -> bool:
        """Line of sight (§9): no occluding disc cuts the ground segment."""
        a = np.asarray(uav_xy, dtype=float)
        b = np.asarray(target_xy, dtype=float)
        return all(
            segment_distance(a, b, np.array([o.x, o.y])) >= o.radius
            for o in self.obstacles
            if o.occludes
        )

    def covers(self, j: int, uav_state: Vector, target_xy: Vector) -> bool:
        """UAV ``j`` in state ``uav_state`` covers the target (§10): within
        range, inside the angular footprint, and in sight (§9)."""
        lim = self.sensor_limits[j]
        d = np.asarray(target_xy, dtype=float) - np.asarray(uav_state[:2], dtype=float)
        dist = float(np.hypot(d[0], d[1]))
        if dist > lim.max_range:
            return False
        if lim.fov < 2.0 * math.pi and dist > 0.0:
            rel = wrap_angle(math.atan2(d[1], d[0]) - (float(uav_state[3]) + lim.fov_center))
            if abs(rel) > lim.fov / 2.0:
                return False
        return self.sees(uav_state[:2], target_xy)


class Track:
    """One target's Gaussian belief and its Kalman filter (§5): predict
    with the nearly-constant-velocity model over any time step, update
    with a position measurement ``z = G chi + w``, ``w ~ N(0, R)``."""

    def __init__(self, mean: np.ndarray, cov: np.ndarray, q: float) -> None:
        self.mean = np.array(mean, dtype=float)
        self.cov = np.array(cov, dtype=float)
        self.q = float(q)
        #: The time the belief refers to (ROS time, ns), None until set.
        self.time: Optional[int] = None

    def copy(self) -> "Track":
        t = Track(self.mean, self.cov, self.q)
        t.time = self.time
        return t

    def predict(self, dt: float) -> None:
        """Moves the belief ``dt`` seconds ahead (``dt >= 0``)."""
        if dt <= 0.0:
            return
        f = ncv_transition(dt)
        self.mean = f @ self.mean
        self.cov = f @ self.cov @ f.T + ncv_noise(self.q, dt)
        self.cov = 0.5 * (self.cov + self.cov.T)

    def update(self, z: Vector, r: np.ndarray) -> None:
        """The Kalman update with one position measurement."""
        g = np.zeros((2, 4))
        g[0, 0] = g[1, 1] = 1.0
        s = g @ self.cov @ g.T + r
        k = np.linalg.solve(s, g @ self.cov).T  # P G^T S^-1 (S symmetric)
        innov = np.asarray(z, dtype=float) - g @ self.mean
        mean = self.mean + k @ innov
        ikg = np.eye(4) - k @ g
        cov = ikg @ self.cov @ ikg.T + k @ r @ k.T  # Joseph form
        cov = 0.5 * (cov + cov.T)
        if np.all(np.isfinite(mean)) and np.all(np.isfinite(cov)):
            self.mean, self.cov = mean, cov

    def update_fused(self, zs: Sequence[Vector], rs: Sequence[np.ndarray]) -> None:
        """The update with several independent measurements of one
        instant (one per UAV), fused as in the library's closed loop:
        ``R_eff = (sum R_j^-1)^-1``, ``z_eff = R_eff sum R_j^-1 z_j``
        (algebraically the same as updating with each in turn)."""
        if not zs:
            return
        infos = [np.linalg.inv(r) for r in rs]
        r_eff = np.linalg.inv(sum(infos))
        z_eff = r_eff @ sum(i @ np.asarray(z, dtype=float) for i, z in zip(infos, zs))
        self.update(z_eff, 0.5 * (r_eff + r_eff.T))


def position_ellipse(cov: np.ndarray, n_sigma: float = 2.0) -> Tuple[float, float, float]:
    """Semi-axes (m) and orientation (rad) of the ``n_sigma`` ellipse of
    a belief's position covariance ``G P G^T``."""
    c = np.asarray(cov, dtype=float)[:2, :2]
    w, v = np.linalg.eigh(0.5 * (c + c.T))
    w = np.clip(w, 0.0, None)
    return (
        n_sigma * math.sqrt(float(w[1])),
        n_sigma * math.sqrt(float(w[0])),
        math.atan2(float(v[1, 1]), float(v[0, 1])),
    )


def all_finite(*values: Optional[float]) -> bool:
    """True when every value is a finite number."""
    try:
        return all(v is not None and math.isfinite(float(v)) for v in values)
    except (TypeError, ValueError):
        return False
