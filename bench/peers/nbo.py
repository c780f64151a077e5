"""Independent Python implementation of the uavtrack NBO objective.

This module is used by the side-by-side harness (peers.py) and by the
reference-data generator (make_reference.py). It implements the model of the
uavtrack scenario format from scratch:

* ``load_scenario`` reads a scenario TOML file (or text) with the documented
  defaults (gravity 9.81, objective kind "trace", sensor range_noise 0.1,
  bearing_noise 0.0314, floor 1.0).
* ``objective_numpy`` evaluates J(u) with plain float64 numpy, using the
  information form of the Kalman update literally:
  ``P = inv(inv(Pp) + sum_j G^T inv(R_j) G)``.
* ``objective_filterpy`` evaluates J(u) with filterpy's ``KalmanFilter``
  (predict, then one Joseph-form update per UAV).
* ``casadi_box`` / ``casadi_speeds`` build CasADi SX expressions of J for the
  two continuous formulations (box of controls with the speed clamp, and
  speeds as variables), so IPOPT gets exact derivatives. The CasADi filter
  uses sequential covariance-form updates with explicit 2x2 inverses, a
  third algebraically equivalent route.

Flat control layout (box form): for UAV j and step k,
``u[(j*H + k)*2 + 0]`` is the acceleration (m/s^2) and ``u[(j*H + k)*2 + 1]``
the bank angle (radians).

Speeds form layout: for UAV j, ``w[j*2H + k]`` (k = 0..H-1) is the speed
V_{k+1} after step k and ``w[j*2H + H + k]`` is the bank angle phi_k (radians).
The acceleration of step k is recovered as (V_{k+1} - V_k) / T.

Angles are degrees in every file (scenario TOML, plan JSON) and radians in
this module's numeric arrays.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

DEFAULT_GRAVITY = 9.81
DEFAULT_SENSOR = {"range_noise": 0.1, "bearing_noise": 0.0314, "floor": 1.0}

_TOP_KEYS = {"name", "dt", "horizon", "gravity", "objective", "discrete", "uav", "target"}
_UAV_KEYS = {"x", "y", "speed", "heading_deg", "altitude", "speed_min", "speed_max",
             "accel_max", "bank_max_deg", "sensor"}
_SENSOR_KEYS = set(DEFAULT_SENSOR)
_TARGET_KEYS = {"x", "y", "vx", "vy", "process_noise", "pos_std", "vel_std"}


class ScenarioError(ValueError):
    """A scenario file that does not follow the format."""


@dataclass
class Uav:
    x: float
    y: float
    speed: float
    heading: float  # radians
    altitude: float
    speed_min: float
    speed_max: float
    accel_max: float
    bank_max: float  # radians
    bank_max_deg: float
    range_noise: float
    bearing_noise: float
    floor: float


@dataclass
class Target:
    x: float
    y: float
    vx: float
    vy: float
    q: float
    pos_std: float
    vel_std: float

    @property
    def xi0(self) -> np.ndarray:
        return np.array([self.x, self.y, self.vx, self.vy], dtype=float)

    @property
    def P0(self) -> np.ndarray:
        p2, v2 = self.pos_std ** 2, self.vel_std ** 2
        return np.diag([p2, p2, v2, v2]).astype(float)


@dataclass
class Scenario:
    name: str
    dt: float
    horizon: int
    gravity: float
    kind: str
    uavs: list[Uav]
    targets: list[Target]
    discrete: dict | None = None
    raw: dict = field(default_factory=dict)

    @property
    def n_uav(self) -> int:
        return len(self.uavs)

    @property
    def n_controls(self) -> int:
        return 2 * self.n_uav * self.horizon

    def with_horizon(self, horizon: int) -> "Scenario":
        s = Scenario(**{**self.__dict__})
        s.horizon = int(horizon)
        return s

    # Model matrices -------------------------------------------------------
    @property
    def F(self) -> np.ndarray:
        T = self.dt
        F = np.eye(4)
        F[0, 2] = T
        F[1, 3] = T
        return F

    def Q(self, q: float) -> np.ndarray:
        T = self.dt
        a, b, c = T ** 3 / 3.0, T ** 2 / 2.0, T
        return q * np.array([[a, 0, b, 0],
                             [0, a, 0, b],
                             [b, 0, c, 0],
                             [0, b, 0, c]], dtype=float)

    # Bounds of the flat box-form control vector ------------------------------
    def box_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.empty(self.n_controls)
        hi = np.empty(self.n_controls)
        H = self.horizon
        for j, u in enumerate(self.uavs):
            for k in range(H):
                i = (j * H + k) * 2
                lo[i], hi[i] = -u.accel_max, u.accel_max
                lo[i + 1], hi[i + 1] = -u.bank_max, u.bank_max
        return lo, hi


def _check_keys(table: dict, allowed: set, where: str) -> None:
    for key in table:
        if key not in allowed:
            raise ScenarioError(f"unknown key {where}{key}")


def _num(table: dict, key: str, where: str, default=None) -> float:
    if key not in table:
        if default is None:
            raise ScenarioError(f"missing key {where}{key}")
        return float(default)
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ScenarioError(f"{where}{key} must be a finite number")
    return float(v)


def parse_scenario(text: str) -> Scenario:
    """Parse scenario TOML text."""
    d = tomllib.loads(text)
    _check_keys(d, _TOP_KEYS, "")
    dt = _num(d, "dt", "")
    if dt <= 0:
        raise ScenarioError("dt must be > 0")
    if "horizon" not in d or not isinstance(d["horizon"], int) or d["horizon"] < 1:
        raise ScenarioError("horizon must be an integer >= 1")
    g = _num(d, "gravity", "", DEFAULT_GRAVITY)
    obj = d.get("objective", {})
    _check_keys(obj, {"kind"}, "objective.")
    kind = obj.get("kind", "trace")
    if kind not in ("trace", "position"):
        raise ScenarioError("objective.kind must be \"trace\" or \"position\"")
    uavs = []
    for j, t in enumerate(d.get("uav", [])):
        w = f"uav[{j}]."
        _check_keys(t, _UAV_KEYS, w)
        sens = t.get("sensor", {})
        _check_keys(sens, _SENSOR_KEYS, w + "sensor.")
        bank_deg = _num(t, "bank_max_deg", w)
        u = Uav(
            x=_num(t, "x", w), y=_num(t, "y", w), speed=_num(t, "speed", w),
            heading=math.radians(_num(t, "heading_deg", w)),
            altitude=_num(t, "altitude", w),
            speed_min=_num(t, "speed_min", w), speed_max=_num(t, "speed_max", w),
            accel_max=_num(t, "accel_max", w),
            bank_max=math.radians(bank_deg), bank_max_deg=bank_deg,
            range_noise=_num(sens, "range_noise", w + "sensor.", DEFAULT_SENSOR["range_noise"]),
            bearing_noise=_num(sens, "bearing_noise", w + "sensor.", DEFAULT_SENSOR["bearing_noise"]),
            floor=_num(sens, "floor", w + "sensor.", DEFAULT_SENSOR["floor"]),
        )
        if not (0 < u.speed_min <= u.speed <= u.speed_max):
            raise ScenarioError(f"{w}speed_min: need 0 < speed_min <= speed <= speed_max")
        if not (0 <= bank_deg < 90):
            raise ScenarioError(f"{w}bank_max_deg must be in [0, 90)")
        if u.altitude <= 0:
            raise ScenarioError(f"{w}altitude must be > 0")
        uavs.append(u)
    if not uavs:
        raise ScenarioError("missing key uav")
    targets = []
    for i, t in enumerate(d.get("target", [])):
        w = f"target[{i}]."
        _check_keys(t, _TARGET_KEYS, w)
        targets.append(Target(
            x=_num(t, "x", w), y=_num(t, "y", w), vx=_num(t, "vx", w), vy=_num(t, "vy", w),
            q=_num(t, "process_noise", w), pos_std=_num(t, "pos_std", w),
            vel_std=_num(t, "vel_std", w)))
    if not targets:
        raise ScenarioError("missing key target")
    disc = d.get("discrete")
    if disc is not None:
        _check_keys(disc, {"accels", "banks_deg"}, "discrete.")
    return Scenario(name=str(d.get("name", "")), dt=dt, horizon=d["horizon"], gravity=g,
                    kind=kind, uavs=uavs, targets=targets, discrete=disc, raw=d)


def load_scenario(path: str | Path) -> Scenario:
    return parse_scenario(Path(path).read_text())


# ---------------------------------------------------------------------------
# TOML writer (the scenario format only)
# ---------------------------------------------------------------------------

def _fmt(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    raise TypeError(v)


def scenario_toml(d: dict) -> str:
    """Write a scenario dict (same shape as the parsed TOML) as TOML text.

    Keys are written in the order of the format description.
    """
    out = []
    for key in ("name", "dt", "horizon", "gravity"):
        if key in d:
            out.append(f"{key} = {_fmt(d[key])}")
    if "objective" in d:
        out += ["", "[objective]"] + [f"{k} = {_fmt(v)}" for k, v in d["objective"].items()]
    if "discrete" in d and d["discrete"] is not None:
        out += ["", "[discrete]"] + [f"{k} = {_fmt(v)}" for k, v in d["discrete"].items()]
    for u in d["uav"]:
        out += ["", "[[uav]]"]
        out += [f"{k} = {_fmt(v)}" for k, v in u.items() if k != "sensor"]
        if "sensor" in u:
            out += ["[uav.sensor]"] + [f"{k} = {_fmt(v)}" for k, v in u["sensor"].items()]
    for t in d["target"]:
        out += ["", "[[target]]"] + [f"{k} = {_fmt(v)}" for k, v in t.items()]
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------------------
# Plans
# ---------------------------------------------------------------------------

def plan_to_flat(controls: list, sc: Scenario) -> np.ndarray:
    """Plan JSON "controls" (list per UAV of {"accel", "bank_deg"}) -> flat box vector."""
    H = sc.horizon
    if len(controls) != sc.n_uav or any(len(c) != H for c in controls):
        raise ValueError("plan shape does not match the scenario")
    u = np.empty(sc.n_controls)
    for j, seq in enumerate(controls):
        for k, c in enumerate(seq):
            u[(j * H + k) * 2] = float(c["accel"])
            u[(j * H + k) * 2 + 1] = math.radians(float(c["bank_deg"]))
    return u


def flat_to_plan(u, sc: Scenario) -> list:
    """Flat box vector -> plan JSON "controls"; values are clipped to the bounds."""
    H = sc.horizon
    u = np.asarray(u, dtype=float)
    out = []
    for j, uav in enumerate(sc.uavs):
        seq = []
        for k in range(H):
            a = float(np.clip(u[(j * H + k) * 2], -uav.accel_max, uav.accel_max))
            b = math.degrees(float(u[(j * H + k) * 2 + 1]))
            b = min(max(b, -uav.bank_max_deg), uav.bank_max_deg)
            seq.append({"accel": a, "bank_deg": b})
        out.append(seq)
    return out


def speeds_from_box(u, sc: Scenario) -> np.ndarray:
    """Box vector -> speeds-form vector (speeds after the clamp, same banks)."""
    H = sc.horizon
    u = np.asarray(u, dtype=float).reshape(sc.n_uav, H, 2)
    w = np.empty(sc.n_controls)
    for j, uav in enumerate(sc.uavs):
        V = uav.speed
        for k in range(H):
            V = min(max(V + u[j, k, 0] * sc.dt, uav.speed_min), uav.speed_max)
            w[j * 2 * H + k] = V
            w[j * 2 * H + H + k] = u[j, k, 1]
    return w


def box_from_speeds(w, sc: Scenario, clip: bool = True) -> np.ndarray:
    """Speeds-form vector -> box vector, a_k = (V_{k+1} - V_k) / T."""
    H = sc.horizon
    w = np.asarray(w, dtype=float)
    u = np.empty((sc.n_uav, H, 2))
    for j, uav in enumerate(sc.uavs):
        Vprev = uav.speed
        for k in range(H):
            V = w[j * 2 * H + k]
            u[j, k, 0] = (V - Vprev) / sc.dt
            u[j, k, 1] = w[j * 2 * H + H + k]
            Vprev = V
    u = u.ravel()
    if clip:
        lo, hi = sc.box_bounds()
        u = np.clip(u, lo, hi)
    return u


# ---------------------------------------------------------------------------
# numpy reference
# ---------------------------------------------------------------------------

def sensor_R(uav: Uav, ux: float, uy: float, p: np.ndarray) -> np.ndarray:
    d = np.array([p[0] - ux, p[1] - uy])
    rho2 = d @ d + uav.altitude ** 2
    rho = math.sqrt(rho2)
    sa = uav.floor + uav.range_noise * rho
    sc_ = uav.floor + uav.bearing_noise * rho
    return sc_ ** 2 * np.eye(2) + (sa ** 2 - sc_ ** 2) * np.outer(d, d) / rho2


def uav_positions(sc: Scenario, u) -> np.ndarray:
    """Positions of every UAV at steps 1..H, shape (n_uav, H, 2)."""
    H, T, g = sc.horizon, sc.dt, sc.gravity
    u = np.asarray(u, dtype=float).reshape(sc.n_uav, H, 2)
    pos = np.empty((sc.n_uav, H, 2))
    for j, uav in enumerate(sc.uavs):
        x, y, V, th = uav.x, uav.y, uav.speed, uav.heading
        for k in range(H):
            a, phi = u[j, k]
            x, y, th, V = (x + V * T * math.cos(th), y + V * T * math.sin(th),
                           th + g * T * math.tan(phi) / V,
                           min(max(V + a * T, uav.speed_min), uav.speed_max))
            pos[j, k] = (x, y)
    return pos


def _cost(P: np.ndarray, kind: str) -> float:
    return float(np.trace(P) if kind == "trace" else P[0, 0] + P[1, 1])


def objective_numpy(sc: Scenario, u, return_steps: bool = False):
    """J(u) with the information-form Kalman recursion (float64 numpy)."""
    H = sc.horizon
    pos = uav_positions(sc, u)
    G = np.hstack([np.eye(2), np.zeros((2, 2))])
    F = sc.F
    steps = np.zeros(H)
    for tgt in sc.targets:
        Q = sc.Q(tgt.q)
        xi, P = tgt.xi0, tgt.P0
        for k in range(H):
            xi = F @ xi
            Pp = F @ P @ F.T + Q
            info = np.linalg.inv(Pp)
            for j, uav in enumerate(sc.uavs):
                R = sensor_R(uav, pos[j, k, 0], pos[j, k, 1], xi[:2])
                info = info + G.T @ np.linalg.inv(R) @ G
            P = np.linalg.inv(info)
            steps[k] += _cost(P, sc.kind)
    J = float(steps.sum())
    return (J, steps) if return_steps else J


def objective_filterpy(sc: Scenario, u, return_steps: bool = False):
    """J(u) computed with filterpy's KalmanFilter (Joseph-form updates).

    Every UAV's measurement is fused by one sequential update; the
    measurement equals the predicted measurement (zero innovation), so the
    filter's mean follows the nominal model.
    """
    from filterpy.kalman import KalmanFilter

    H = sc.horizon
    pos = uav_positions(sc, u)
    steps = np.zeros(H)
    for tgt in sc.targets:
        kf = KalmanFilter(dim_x=4, dim_z=2)
        kf.F = sc.F
        kf.Q = sc.Q(tgt.q)
        kf.H = np.hstack([np.eye(2), np.zeros((2, 2))])
        kf.x = tgt.xi0.reshape(4, 1)
        kf.P = tgt.P0
        for k in range(H):
            kf.predict()
            p = kf.x[:2, 0].copy()
            for j, uav in enumerate(sc.uavs):
                R = sensor_R(uav, pos[j, k, 0], pos[j, k, 1], p)
                kf.update(kf.H @ kf.x, R=R)
            steps[k] += _cost(kf.P, sc.kind)
    J = float(steps.sum())
    return (J, steps) if return_steps else J


# ---------------------------------------------------------------------------
# CasADi symbolic objective
# ---------------------------------------------------------------------------

def _casadi_filter(sc: Scenario, positions):
    """Symbolic J given positions[j][k] = (x, y) SX expressions of UAV j at step k+1.

    Covariance-form sequential updates with explicit 2x2 inverses (each UAV's
    measurement in turn), algebraically equivalent to the information form.
    """
    import casadi as ca

    H = sc.horizon
    F = ca.DM(sc.F)
    J = 0
    step_costs = [0] * H
    for tgt in sc.targets:
        Q = ca.DM(sc.Q(tgt.q))
        xi = tgt.xi0.copy()
        P = ca.SX(ca.DM(tgt.P0))
        for k in range(H):
            xi = sc.F @ xi  # nominal mean: numeric
            P = ca.mtimes([F, P, F.T]) + Q
            for j, uav in enumerate(sc.uavs):
                ux, uy = positions[j][k]
                dx, dy = float(xi[0]) - ux, float(xi[1]) - uy
                rho2 = dx * dx + dy * dy + uav.altitude ** 2
                rho = ca.sqrt(rho2)
                sa = uav.floor + uav.range_noise * rho
                sc_ = uav.floor + uav.bearing_noise * rho
                c2, e = sc_ * sc_, (sa * sa - sc_ * sc_) / rho2
                r11, r12, r22 = c2 + e * dx * dx, e * dx * dy, c2 + e * dy * dy
                s11, s12, s22 = P[0, 0] + r11, P[0, 1] + r12, P[1, 1] + r22
                det = s11 * s22 - s12 * s12
                Si = ca.vertcat(ca.horzcat(s22, -s12), ca.horzcat(-s12, s11)) / det
                PGt = P[:, 0:2]
                K = ca.mtimes(PGt, Si)
                P = P - ca.mtimes(K, PGt.T)
                P = 0.5 * (P + P.T)
            c = P[0, 0] + P[1, 1] + ((P[2, 2] + P[3, 3]) if sc.kind == "trace" else 0)
            step_costs[k] = step_costs[k] + c
            J = J + c
    return J, step_costs


def _casadi_kinematics(sc: Scenario, speed_of, bank_of, clamp: bool, accel_of=None):
    import casadi as ca

    H, T, g = sc.horizon, sc.dt, sc.gravity
    positions = []
    for j, uav in enumerate(sc.uavs):
        x, y, V, th = uav.x, uav.y, uav.speed, uav.heading
        seq = []
        for k in range(H):
            phi = bank_of(j, k)
            nx = x + V * T * ca.cos(th)
            ny = y + V * T * ca.sin(th)
            nth = th + g * T * ca.tan(phi) / V
            if clamp:
                nV = ca.fmin(ca.fmax(V + accel_of(j, k) * T, uav.speed_min), uav.speed_max)
            else:
                nV = speed_of(j, k)
            x, y, th, V = nx, ny, nth, nV
            seq.append((x, y))
        positions.append(seq)
    return positions


def casadi_box(sc: Scenario):
    """(u, J, step_costs): SX symbol of the flat box-form controls and J(u)."""
    import casadi as ca

    H = sc.horizon
    u = ca.SX.sym("u", sc.n_controls)
    pos = _casadi_kinematics(sc, None, lambda j, k: u[(j * H + k) * 2 + 1], True,
                             lambda j, k: u[(j * H + k) * 2])
    J, steps = _casadi_filter(sc, pos)
    return u, J, steps


def speed_rate_constraints(sc, w):
    """The box and the rate constraints of the speeds parametrisation.

    `w` holds per UAV its H speeds, then its H banks. Returns the lists
    `(g, lbw, ubw, lbg, ubg)`: the bounds of `w` (speed limits, bank
    limits) and the speed changes `g` with their bounds `±accel_max T`.
    """
    H, T = sc.horizon, sc.dt
    gs, lbw, ubw, lbg, ubg = [], [], [], [], []
    for j, uav in enumerate(sc.uavs):
        lbw += [uav.speed_min] * H + [-uav.bank_max] * H
        ubw += [uav.speed_max] * H + [uav.bank_max] * H
        prev = uav.speed
        for k in range(H):
            gs.append(w[j * 2 * H + k] - prev)
            prev = w[j * 2 * H + k]
            lbg.append(-uav.accel_max * T)
            ubg.append(uav.accel_max * T)
    return gs, lbw, ubw, lbg, ubg


def casadi_speeds(sc: Scenario):
    """(w, J, g, lbw, ubw, lbg, ubg) for the speeds-as-variables form.

    g holds V_k - V_{k-1} for every UAV and step (V_0 the fixed initial speed),
    bounded by +-accel_max*T.
    """
    import casadi as ca

    H, T = sc.horizon, sc.dt
    w = ca.SX.sym("w", sc.n_controls)
    pos = _casadi_kinematics(sc, lambda j, k: w[j * 2 * H + k],
                             lambda j, k: w[j * 2 * H + H + k], False)
    J, _ = _casadi_filter(sc, pos)
    gs, lbw, ubw, lbg, ubg = speed_rate_constraints(sc, w)
    return (w, J, ca.vertcat(*gs), np.array(lbw), np.array(ubw),
            np.array(lbg), np.array(ubg))


def casadi_function(sc: Scenario):
    """CasADi Function u -> (J, step costs) of the box form."""
    import casadi as ca

    u, J, steps = casadi_box(sc)
    return ca.Function("J", [u], [J, ca.vertcat(*steps)])


# ---------------------------------------------------------------------------
# Seeded random scenarios
# ---------------------------------------------------------------------------

def random_scenario_dict(seed: int, *, n_uav=(1, 2), n_target=(1, 3), horizon=10,
                         kinds=("trace",), custom_sensor_prob=0.0,
                         custom_gravity_prob=0.0, name=None) -> dict:
    """A scenario dict drawn by numpy's default_rng(seed) (PCG64).

    Ranges: UAVs within 100 m of the origin, heading 0-360 deg, altitude
    30-100 m, speed_min 3-8 m/s, speed_max speed_min + 5-15 m/s, speed inside,
    accel_max 1-5 m/s^2, bank_max 5-30 deg. Each target lies 30-250 m from a
    randomly chosen UAV, velocity components in [-3, 3] m/s, process noise
    0.05-1, pos_std 5-20 m, vel_std 1-3 m/s. Numbers are rounded to 3
    decimals so the TOML reads well. The [discrete] table has accels
    [-a, 0, a] (a = accel_max rounded down to an integer, at least 1 when
    possible) or [0], and banks [-b, 0, b] with b = floor(bank_max_deg).
    """
    rng = np.random.default_rng(seed)
    r3 = lambda v: round(float(v), 3)  # noqa: E731
    nu = int(rng.integers(n_uav[0], n_uav[1] + 1))
    nt = int(rng.integers(n_target[0], n_target[1] + 1))
    uavs = []
    for _ in range(nu):
        r, ang = rng.uniform(0, 100), rng.uniform(0, 2 * math.pi)
        vmin = r3(rng.uniform(3, 8))
        vmax = r3(vmin + rng.uniform(5, 15))
        u = {"x": r3(r * math.cos(ang)), "y": r3(r * math.sin(ang)),
             "speed": r3(rng.uniform(vmin, vmax)), "heading_deg": r3(rng.uniform(0, 360)),
             "altitude": r3(rng.uniform(30, 100)), "speed_min": vmin, "speed_max": vmax,
             "accel_max": r3(rng.uniform(1, 5)), "bank_max_deg": r3(rng.uniform(5, 30))}
        u["speed"] = min(max(u["speed"], vmin), vmax)
        if rng.uniform() < custom_sensor_prob:
            u["sensor"] = {"range_noise": r3(rng.uniform(0.02, 0.3)),
                           "bearing_noise": r3(rng.uniform(0.005, 0.08)),
                           "floor": r3(rng.uniform(0.1, 3.0))}
        uavs.append(u)
    targets = []
    for _ in range(nt):
        host = uavs[int(rng.integers(nu))]
        r, ang = rng.uniform(30, 250), rng.uniform(0, 2 * math.pi)
        targets.append({"x": r3(host["x"] + r * math.cos(ang)),
                        "y": r3(host["y"] + r * math.sin(ang)),
                        "vx": r3(rng.uniform(-3, 3)), "vy": r3(rng.uniform(-3, 3)),
                        "process_noise": r3(rng.uniform(0.05, 1.0)),
                        "pos_std": r3(rng.uniform(5, 20)), "vel_std": r3(rng.uniform(1, 3))})
    a = float(math.floor(min(u["accel_max"] for u in uavs)))
    b = float(math.floor(min(u["bank_max_deg"] for u in uavs)))
    d = {"name": name or f"random-{seed}", "dt": 1.0, "horizon": int(horizon)}
    if rng.uniform() < custom_gravity_prob:
        d["gravity"] = r3(rng.uniform(3.0, 12.0))
    d["objective"] = {"kind": str(kinds[int(rng.integers(len(kinds)))])}
    d["discrete"] = {"accels": [-a, 0.0, a] if a >= 1 else [0.0], "banks_deg": [-b, 0.0, b]}
    d["uav"] = uavs
    d["target"] = targets
    return d
