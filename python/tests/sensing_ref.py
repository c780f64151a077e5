"""Independent numpy implementation of the planning objective with sensing
limits (spec §3, §9, §10) and of the closed-loop metrics and data
association of §10, written from the specification alone.

Planning objective (§3 with the wind and occlusion of §9 and the footprint
and detection probability of §10):

* the UAVs roll out with `x' = x + (V cos(theta) + wind.vx) T`,
  `y' = y + (V sin(theta) + wind.vy) T`, `theta' = theta + g T tan(phi) / V`,
  `V' = clamp(V + a T, speed_min, speed_max)`;
* each target's nominal mean follows `xi_{k+1} = F xi_k`; its covariance
  `Pp_{k+1} = F P_k F^T + Q`, `P_{k+1} = (Pp^-1 + sum_j Pd_j G^T R_j^-1 G)^-1`
  where the sum runs over the UAVs that *cover* the target at step k+1;
* UAV j covers target i at step k when the ground offset `d = G xi_k -
  (x_jk, y_jk)` has `|d| <= max_range`, the angle of `d` relative to
  `theta_jk + fov_center` wrapped to (-180, 180] degrees lies within
  `+-fov / 2` (always for 360), and no occluding disc is closer to the
  segment UAV -> target than its radius;
* `R = sc^2 I + (sa^2 - sc^2) d d^T / rho^2`, `rho^2 = |d|^2 + h^2`,
  `sa = floor + range_noise rho`, `sc = floor + bearing_noise rho`;
* `J = sum_{k=1..H} sum_i c(P_k)`, `c = trace(P)` or `trace(G P G^T)`.

Metrics: OSPA of order p = 2 with cut-off c = 100 m between the track
positions and the true positions (an optimal assignment of the cut-off
squared distances), *swaps* (some track closer to another target than to
its own).

Data association (GNN of one scan): for track i, `S_i = G Pp_i G^T +
R(G xi_i)`, `d2_ij = (z_j - G xi_i)^T S_i^-1 (z_j - G xi_i)`, gated when
`d2_ij <= gamma = chi2_2(gate_probability)`; the assignment minimises
`sum_assigned (d2 + ln det S) + sum_unassigned (gamma + ln det S)`, solved
by the Hungarian algorithm on a matrix with one dummy column per track.

Used by test_sensing.py against `uavtrack evaluate` and `simulate`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.stats import chi2

G = np.hstack([np.eye(2), np.zeros((2, 2))])

OSPA_ORDER = 2.0
OSPA_CUTOFF_M = 100.0


# ---------------------------------------------------------------- scenario


@dataclass
class Sensor:
    range_noise: float = 0.1
    bearing_noise: float = 0.0314
    floor: float = 1.0
    max_range: float = math.inf
    fov_deg: float = 360.0
    fov_center_deg: float = 0.0
    detection_probability: float = 1.0


@dataclass
class Uav:
    state: np.ndarray  # x, y, V, theta (rad)
    altitude: float
    speed_min: float
    speed_max: float
    sensor: Sensor


@dataclass
class Target:
    mean: np.ndarray  # px, py, vx, vy
    cov: np.ndarray
    q: float


@dataclass
class Model:
    dt: float
    horizon: int
    gravity: float
    kind: str
    wind: np.ndarray
    occluders: List[Tuple[np.ndarray, float]]
    uavs: List[Uav]
    targets: List[Target]


def sensor_from_dict(s: Dict[str, Any]) -> Sensor:
    return Sensor(
        range_noise=float(s.get("range_noise", 0.1)),
        bearing_noise=float(s.get("bearing_noise", 0.0314)),
        floor=float(s.get("floor", 1.0)),
        max_range=float(s.get("max_range", math.inf)),
        fov_deg=float(s.get("fov_deg", 360.0)),
        fov_center_deg=float(s.get("fov_center_deg", 0.0)),
        detection_probability=float(s.get("detection_probability", 1.0)),
    )


def model_from_dict(d: Dict[str, Any]) -> Model:
    """The scenario dict (the TOML's shape) with the spec's defaults."""
    wind = d.get("wind", {})
    occ = [
        (np.array([float(o["x"]), float(o["y"])]), float(o["radius"]))
        for o in d.get("obstacle", [])
        if bool(o.get("occludes", True))
    ]
    uavs = [
        Uav(
            state=np.array([float(u["x"]), float(u["y"]), float(u["speed"]),
                            math.radians(float(u["heading_deg"]))]),
            altitude=float(u["altitude"]),
            speed_min=float(u["speed_min"]),
            speed_max=float(u["speed_max"]),
            sensor=sensor_from_dict(u.get("sensor", {})),
        )
        for u in d["uav"]
    ]
    targets = [
        Target(
            mean=np.array([float(t["x"]), float(t["y"]), float(t["vx"]), float(t["vy"])]),
            cov=np.diag([float(t["pos_std"]) ** 2] * 2 + [float(t["vel_std"]) ** 2] * 2),
            q=float(t["process_noise"]),
        )
        for t in d["target"]
    ]
    return Model(
        dt=float(d["dt"]),
        horizon=int(d["horizon"]),
        gravity=float(d.get("gravity", 9.81)),
        kind=str(d.get("objective", {}).get("kind", "trace")),
        wind=np.array([float(wind.get("vx", 0.0)), float(wind.get("vy", 0.0))]),
        occluders=occ,
        uavs=uavs,
        targets=targets,
    )


# ----------------------------------------------------------------- physics


def transition(T: float) -> np.ndarray:
    F = np.eye(4)
    F[0, 2] = F[1, 3] = T
    return F


def process_noise(T: float, q: float) -> np.ndarray:
    I = np.eye(2)
    return q * np.block([[T ** 3 / 3 * I, T ** 2 / 2 * I], [T ** 2 / 2 * I, T * I]])


def rollout(m: Model, controls: Sequence[Sequence[Dict[str, float]]]) -> np.ndarray:
    """UAV states (x, y, V, theta) at steps 0..H, shape (n_uav, H + 1, 4)."""
    T, g = m.dt, m.gravity
    out = []
    for u, seq in zip(m.uavs, controls):
        x, y, V, th = (float(v) for v in u.state)
        states = [(x, y, V, th)]
        for c in seq:
            a, phi = float(c["accel"]), math.radians(float(c["bank_deg"]))
            x, y, th, V = (
                x + (V * math.cos(th) + m.wind[0]) * T,
                y + (V * math.sin(th) + m.wind[1]) * T,
                th + g * T * math.tan(phi) / V,
                min(max(V + a * T, u.speed_min), u.speed_max),
            )
            states.append((x, y, V, th))
        out.append(states)
    return np.array(out, dtype=float)


def measurement_cov(s: Sensor, altitude: float, d: np.ndarray) -> np.ndarray:
    """R of §2 for the ground offset UAV -> target `d`."""
    rho2 = float(d @ d) + altitude * altitude
    rho = math.sqrt(rho2)
    sa = s.floor + s.range_noise * rho
    sc = s.floor + s.bearing_noise * rho
    return sc * sc * np.eye(2) + (sa * sa - sc * sc) * np.outer(d, d) / rho2


def segment_distance(c: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    len2 = float(ab @ ab)
    t = 0.0 if len2 == 0.0 else min(max(float((c - a) @ ab) / len2, 0.0), 1.0)
    return float(np.linalg.norm(a + t * ab - c))


def visible(m: Model, uav_xy: np.ndarray, p: np.ndarray) -> bool:
    return all(segment_distance(c, uav_xy, p) >= r for c, r in m.occluders)


def wrap_deg(a: float) -> float:
    """`a` wrapped to (-180, 180]."""
    w = math.fmod(a, 360.0)
    if w > 180.0:
        w -= 360.0
    elif w <= -180.0:
        w += 360.0
    return w


def in_footprint(s: Sensor, uav_state: np.ndarray, p: np.ndarray) -> bool:
    """Range and angle part of the footprint (not the line of sight)."""
    d = p - uav_state[:2]
    if math.hypot(d[0], d[1]) > s.max_range:
        return False
    if s.fov_deg >= 360.0:
        return True
    # A target directly below the UAV is at relative bearing 0 (the
    # project's documented choice where the spec is silent).
    if d[0] == 0.0 and d[1] == 0.0:
        return True
    rel = wrap_deg(math.degrees(math.atan2(d[1], d[0]))
                   - math.degrees(uav_state[3]) - s.fov_center_deg)
    return abs(rel) <= s.fov_deg / 2.0


def covers(m: Model, j: int, uav_state: np.ndarray, p: np.ndarray) -> bool:
    return in_footprint(m.uavs[j].sensor, uav_state, p) and visible(m, uav_state[:2], p)


# --------------------------------------------------------------- objective


@dataclass
class Evaluation:
    objective: float
    step_costs: np.ndarray        # (H,)
    posterior: np.ndarray         # (n_targets, H, 4, 4)
    coverage: np.ndarray          # (H, n_uav, n_targets) bool, steps 1..H


def evaluate(m: Model, controls: Sequence[Sequence[Dict[str, float]]]) -> Evaluation:
    """J of a plan (the plan JSON's `controls`)."""
    T, H = m.dt, m.horizon
    F = transition(T)
    states = rollout(m, controls)
    n_u, n_t = len(m.uavs), len(m.targets)
    costs = np.zeros(H)
    post = np.zeros((n_t, H, 4, 4))
    cov = np.zeros((H, n_u, n_t), dtype=bool)
    for i, t in enumerate(m.targets):
        Q = process_noise(T, t.q)
        xi, P = t.mean.copy(), t.cov.copy()
        for k in range(1, H + 1):
            xi = F @ xi
            Pp = F @ P @ F.T + Q
            info = np.linalg.inv(Pp)
            p = G @ xi
            for j, u in enumerate(m.uavs):
                s = states[j, k]
                if not covers(m, j, s, p):
                    continue
                cov[k - 1, j, i] = True
                R = measurement_cov(u.sensor, u.altitude, p - s[:2])
                info = info + u.sensor.detection_probability * G.T @ np.linalg.inv(R) @ G
            P = np.linalg.inv(info)
            P = 0.5 * (P + P.T)
            post[i, k - 1] = P
            costs[k - 1] += np.trace(P) if m.kind == "trace" else np.trace(G @ P @ G.T)
    return Evaluation(float(costs.sum()), costs, post, cov)


# ----------------------------------------------------------------- metrics


def ospa(tracks: np.ndarray, truths: np.ndarray, c: float = OSPA_CUTOFF_M,
         p: float = OSPA_ORDER) -> float:
    """OSPA distance of order p, cut-off c between two sets of 2-D points
    (rows). Empty against empty is 0; one empty set gives c."""
    X = np.asarray(tracks, dtype=float).reshape(-1, 2)
    Y = np.asarray(truths, dtype=float).reshape(-1, 2)
    m, n = len(X), len(Y)
    if m == 0 and n == 0:
        return 0.0
    if m == 0 or n == 0:
        return c
    if m > n:
        X, Y, m, n = Y, X, n, m
    D = np.linalg.norm(X[:, None, :] - Y[None, :, :], axis=-1)
    C = np.minimum(D, c) ** p
    rows, cols = linear_sum_assignment(C)
    total = float(C[rows, cols].sum()) + c ** p * (n - m)
    return (total / n) ** (1.0 / p)


def is_swap(tracks: np.ndarray, truths: np.ndarray) -> bool:
    """Whether some track i is closer to another target j != i than to its
    own target i (tracks and targets in the same order)."""
    X = np.asarray(tracks, dtype=float).reshape(-1, 2)
    Y = np.asarray(truths, dtype=float).reshape(-1, 2)
    D = np.linalg.norm(X[:, None, :] - Y[None, :, :], axis=-1)
    for i in range(len(X)):
        for j in range(len(Y)):
            if j != i and D[i, j] < D[i, i]:
                return True
    return False


# ----------------------------------------------------------- association


def gate_threshold(gate_probability: float) -> float:
    """gamma = chi-square quantile with 2 degrees of freedom."""
    return float(chi2.ppf(gate_probability, 2))


@dataclass
class Association:
    # assigned[i] = index of the measurement of track i, or None.
    assigned: List[Optional[int]]
    cost: float
    d2: np.ndarray        # (n_tracks, n_meas)
    logdet: np.ndarray    # (n_tracks,)
    gated: np.ndarray     # (n_tracks, n_meas) bool


def _scan_terms(means: Sequence[np.ndarray], covs: Sequence[np.ndarray],
                R_of: Callable[[np.ndarray], np.ndarray], z: np.ndarray, gamma: float):
    n, mz = len(means), len(z)
    d2 = np.zeros((n, mz))
    logdet = np.zeros(n)
    for i, (xi, Pp) in enumerate(zip(means, covs)):
        p = G @ np.asarray(xi, dtype=float)
        S = G @ np.asarray(Pp, dtype=float) @ G.T + R_of(p)
        Si = np.linalg.inv(S)
        logdet[i] = math.log(np.linalg.det(S))
        for j in range(mz):
            r = z[j] - p
            d2[i, j] = float(r @ Si @ r)
    return d2, logdet, d2 <= gamma


def gnn(means: Sequence[np.ndarray], covs: Sequence[np.ndarray],
        R_of: Callable[[np.ndarray], np.ndarray], measurements: Any,
        gate_probability: float = 0.99) -> Association:
    """The §10 GNN assignment of one scan: tracks (predicted means and
    covariances, uavtrack's state order), `R_of(p)` the measurement
    covariance at a predicted target position `p`, the scan's measurements
    (rows of 2). Hungarian algorithm on the tracks x (measurements + one
    dummy per track) matrix; non-gated pairs are forbidden."""
    z = np.asarray(measurements, dtype=float).reshape(-1, 2)
    gamma = gate_threshold(gate_probability)
    d2, logdet, gated = _scan_terms(means, covs, R_of, z, gamma)
    n, mz = d2.shape
    C = np.full((n, mz + n), np.inf)
    C[:, :mz] = np.where(gated, d2 + logdet[:, None], np.inf)
    for i in range(n):
        C[i, mz + i] = gamma + logdet[i]
    rows, cols = linear_sum_assignment(C)
    assigned: List[Optional[int]] = [None] * n
    for i, j in zip(rows, cols):
        if j < mz:
            assigned[i] = int(j)
    return Association(assigned, float(C[rows, cols].sum()), d2, logdet, gated)


def gnn_brute_force(means, covs, R_of, measurements, gate_probability=0.99) -> Association:
    """The same assignment by enumerating every admissible one (small scans
    only): each track gets one gated measurement or none, no measurement
    twice."""
    z = np.asarray(measurements, dtype=float).reshape(-1, 2)
    gamma = gate_threshold(gate_probability)
    d2, logdet, gated = _scan_terms(means, covs, R_of, z, gamma)
    n, mz = d2.shape
    best: Tuple[float, List[Optional[int]]] = (math.inf, [None] * n)
    options = [[None] + [j for j in range(mz) if gated[i, j]] for i in range(n)]
    for choice in itertools.product(*options):
        used = [j for j in choice if j is not None]
        if len(used) != len(set(used)):
            continue
        cost = sum(gamma + logdet[i] if j is None else d2[i, j] + logdet[i]
                   for i, j in enumerate(choice))
        if cost < best[0]:
            best = (cost, list(choice))
    return Association(best[1], float(best[0]), d2, logdet, gated)
