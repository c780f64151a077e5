"""The NBO sensor manager and reward function: uavtrack's planner and
objective behind Stone Soup's :class:`~stonesoup.sensormanager.SensorManager`
and :class:`~stonesoup.sensormanager.reward.RewardFunction` interfaces.

How Stone Soup objects become a uavtrack planning problem (one call of
:meth:`NboSensorManager.choose_actions` or :class:`NboRewardFunction`):

- **Platforms → UAVs, by the order given.** UAV ``j`` of the problem is the
  ``j``-th platform of ``uav_platforms`` (or of ``platforms`` given as a
  list or tuple); a set of several platforms has no order and is refused.
  Each platform's :class:`FixedWingMovable` gives the UAV's state, limits,
  altitude, gravity and wind; its one :class:`RangeDependentPositionSensor`
  gives the sensor parameters, and its footprint and detection probability
  where it has them (``max_range`` in m, ``fov_angle`` in radians about the
  axis that the yaw of its ``rotation_offset`` turns from the heading,
  ``detection_probability``: uavtrack's ``max_range``, ``fov_deg``,
  ``fov_center_deg`` and ``detection_probability``, spec §10), so the plan
  keeps the targets in the footprint. The scenario gives the step ``dt``, the
  horizon, the objective, the discrete action levels, the obstacles and the
  separation; its UAV count must equal the number of platforms.
- **Tracks → targets, every track that exists at the call.** Each track's
  last state (a Gaussian ``[x, vx, y, vy]``, Stone Soup's order) is a
  target belief; its process noise ``q`` is the ``noise_diff_coeff`` of the
  track's own transition model (the one its last prediction carries, or the
  manager's ``transition_model``), which must be Stone Soup's
  constant-velocity model, ``CombinedLinearGaussianTransitionModel`` of two
  ``ConstantVelocity`` with one coefficient. A track whose state is older
  than the platforms' is predicted to their time with that model. The
  targets are sorted by their beliefs' numbers, so the plan does not depend
  on the order in which a set of tracks is iterated. New tracks join and
  deleted tracks leave the problem at the next call; with no track, every
  UAV flies straight (accel 0, bank 0).
- **Timestamps.** ``timestamp`` must be one step ``dt`` after the
  platforms' state (the end of the step the chosen actions fill).
"""

from __future__ import annotations

import datetime
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
from stonesoup.base import Property
from stonesoup.models.transition.linear import (
    CombinedLinearGaussianTransitionModel,
    ConstantVelocity,
)
from stonesoup.platform import MovingPlatform, Obstacle
from stonesoup.platform.shape import Shape
from stonesoup.sensormanager import SensorManager
from stonesoup.sensormanager.reward import RewardFunction
from stonesoup.types.array import StateVector, StateVectors
from stonesoup.types.state import State

import uavtrack
from uavtrack._api import _scenario

from ._movable import FixedWingMovable
from ._sensor import RangeDependentPositionSensor

#: Stone Soup's ``[x, vx, y, vy]`` → uavtrack's ``[x, y, vx, vy]``.
SS_TO_UAVTRACK = [0, 2, 1, 3]

#: Sides of the polygon that stands for a uavtrack disc in Stone Soup
#: (circumscribed: the disc lies inside it).
DISC_SIDES = 32

_TIME_TOL_S = 1e-6


# ----------------------------------------------------------------- world


def make_obstacles(scenario: Any) -> List[Obstacle]:
    """Stone Soup :class:`~stonesoup.platform.Obstacle` platforms for the
    scenario's occluding discs: each a regular polygon of
    :data:`DISC_SIDES` sides circumscribing the disc. No-fly discs that do
    not occlude block nothing in Stone Soup (they constrain the planner
    only) and have no platform."""
    sc = _scenario(scenario)
    out = []
    k = np.arange(DISC_SIDES)
    for o in sc.facts()["obstacles"]:
        if not o["occludes"]:
            continue
        r = float(o["radius"]) / np.cos(np.pi / DISC_SIDES)
        ang = 2 * np.pi * k / DISC_SIDES
        verts = StateVectors([r * np.cos(ang), r * np.sin(ang)])
        out.append(Obstacle(
            states=[State(StateVector([float(o["x"]), float(o["y"])]))],
            position_mapping=(0, 1),
            shape=Shape(shape_data=verts)))
    return out


def make_platform(scenario: Any, j: int, timestamp: Any,
                  rng: Optional[np.random.Generator] = None,
                  bank_levels_deg: Optional[Sequence[float]] = None,
                  accel_levels: Optional[Sequence[float]] = None,
                  obstacles: Optional[Sequence[Obstacle]] = None) -> MovingPlatform:
    """A Stone Soup platform for UAV ``j`` of ``scenario``: a
    :class:`FixedWingMovable` with the UAV's state, limits and the
    scenario's wind at ``timestamp``, carrying a
    :class:`RangeDependentPositionSensor` with its sensor parameters and
    footprint (``max_range``, ``fov_angle`` in radians, the
    ``rotation_offset`` yaw of ``fov_center_deg``, ``detection_probability``;
    noise and detections drawn from ``rng``) whose line of sight
    ``obstacles`` block (default:
    :func:`make_obstacles` of the scenario). The generators iterate over
    ``bank_levels_deg`` / ``accel_levels`` (default: the scenario's
    ``[discrete]`` levels, if any)."""
    sc = _scenario(scenario)
    f = sc.facts()
    if not 0 <= int(j) < int(f["n_uavs"]):
        raise uavtrack.InputError(f"j: the scenario has {f['n_uavs']} UAVs, got index {j}")
    acc_max, bank_max, vmin, vmax, alt = (float(v) for v in f["uav_limits"][j])
    x, y, v, hdg = (float(c) for c in f["uav_states"][j])
    rn, bn, fl = (float(c) for c in f["uav_sensors"][j])
    if bank_levels_deg is None and f.get("discrete_banks_deg") is not None:
        bank_levels_deg = [float(b) for b in f["discrete_banks_deg"]]
    if accel_levels is None and f.get("discrete_accels") is not None:
        accel_levels = [float(a) for a in f["discrete_accels"]]
    wx, wy = (float(w) for w in f["wind"])
    movable = FixedWingMovable(
        states=[State(StateVector([x, y, v, np.radians(hdg)]), timestamp=timestamp)],
        accel_max=acc_max, bank_max_deg=bank_max, speed_min=vmin, speed_max=vmax,
        altitude=alt, gravity=float(f["gravity"]), wind_x=wx, wind_y=wy,
        bank_levels_deg=bank_levels_deg, accel_levels=accel_levels)
    if obstacles is None:
        obstacles = make_obstacles(sc)
    max_range, fov_deg, fov_center_deg, pd, _ = (float(c) for c in f["uav_footprints"][j])
    sensor = RangeDependentPositionSensor(
        range_noise=rn, bearing_noise=bn, floor=fl, rng=rng, obstacles=set(obstacles),
        max_range=max_range, fov_angle=float(np.radians(fov_deg)), detection_probability=pd,
        rotation_offset=StateVector([0.0, 0.0, float(np.radians(fov_center_deg))]))
    return MovingPlatform(movement_controller=movable, sensors=[sensor])


# ------------------------------------------------------ problem building


def _ordered(platforms: Any, where: str) -> List[Any]:
    if isinstance(platforms, (list, tuple)):
        out = list(platforms)
    else:
        out = list(platforms or ())
        if len(out) > 1:
            raise uavtrack.InputError(
                f"{where}: a set of {len(out)} platforms has no order; give them as a list "
                "or tuple in the order of the scenario's UAVs (UAV j = platform j)")
    if len({id(p) for p in out}) != len(out):
        raise uavtrack.InputError(f"{where}: a platform is listed twice")
    return out


def _q_of(model: Any, where: str) -> float:
    """The process noise ``q`` of Stone Soup's constant-velocity model."""
    if isinstance(model, CombinedLinearGaussianTransitionModel):
        parts = list(model.model_list)
        if len(parts) == 2 and all(type(m) is ConstantVelocity for m in parts):
            qs = [float(m.noise_diff_coeff) for m in parts]
            if qs[0] != qs[1]:
                raise uavtrack.InputError(
                    f"{where}: the two ConstantVelocity models have noise coefficients "
                    f"{qs[0]} and {qs[1]}; uavtrack's target model has one q per target")
            return qs[0]
    names = type(model).__name__
    if isinstance(model, CombinedLinearGaussianTransitionModel):
        names += "[" + ", ".join(type(m).__name__ for m in model.model_list) + "]"
    raise uavtrack.InputError(
        f"{where}: transition model {names} is not one uavtrack plans with; it needs "
        "CombinedLinearGaussianTransitionModel([ConstantVelocity(q), ConstantVelocity(q)]) "
        "(2-D nearly constant velocity)")


def _model_of(state: Any) -> Any:
    """The transition model of the prediction a state came from (through
    the chain of updates: a state updated by several sensors is an update
    of an update of a prediction)."""
    for _ in range(64):
        m = getattr(state, "transition_model", None)
        if m is not None:
            return m
        hyp = getattr(state, "hypothesis", None)
        if hyp is None:
            return None
        pred = getattr(hyp, "prediction", None)
        if pred is None:
            # Multi-hypothesis updates carry several single hypotheses.
            try:
                pred = next((h.prediction for h in hyp if getattr(h, "prediction", None)
                             is not None), None)
            except TypeError:
                pred = None
        if pred is None:
            return None
        state = pred
    return None


def _seconds(a: Any, b: Any) -> float:
    d = a - b
    return d.total_seconds() if isinstance(d, datetime.timedelta) else float(d)


def _uav_rows(platforms: List[Any], n_uavs: int, where: str) -> Tuple[List[Dict[str, Any]], Any]:
    if len(platforms) != n_uavs:
        raise uavtrack.InputError(
            f"{where}: the scenario has {n_uavs} UAVs, the manager {len(platforms)} platforms "
            "(UAV j is platform j)")
    rows = []
    times = []
    for j, p in enumerate(platforms):
        mc = getattr(p, "movement_controller", None)
        if not isinstance(mc, FixedWingMovable):
            raise uavtrack.InputError(
                f"{where}[{j}]: movement controller {type(mc).__name__} is not a "
                "uavtrack.stonesoup.FixedWingMovable (uavtrack plans the acceleration and bank "
                "of fixed-wing kinematics)")
        sensors = list(getattr(p, "sensors", ()))
        ours = [s for s in sensors if isinstance(s, RangeDependentPositionSensor)]
        if len(ours) != 1 or len(sensors) != 1:
            kinds = ", ".join(type(s).__name__ for s in sensors) or "none"
            raise uavtrack.InputError(
                f"{where}[{j}]: carries sensors [{kinds}]; uavtrack plans with exactly one "
                "RangeDependentPositionSensor per UAV")
        s = ours[0]
        sensor = dict(range_noise=float(s.range_noise), bearing_noise=float(s.bearing_noise),
                      floor=float(s.floor))
        sensor.update(_footprint(s, f"{where}[{j}]"))
        times.append(mc.states[-1].timestamp)
        rows.append(dict(
            state=[float(mc.state_vector[0, 0]), float(mc.state_vector[1, 0]),
                   float(mc.speed), float(np.degrees(mc.heading))],
            altitude=float(mc.altitude), speed_min=float(mc.speed_min),
            speed_max=float(mc.speed_max), accel_max=float(mc.accel_max),
            bank_max_deg=float(mc.bank_max_deg),
            sensor=sensor,
            gravity=float(mc.gravity), wind=(float(mc.wind_x), float(mc.wind_y))))
    t0 = times[0]
    for j, t in enumerate(times):
        if (t is None) != (t0 is None) or (t is not None and abs(_seconds(t, t0)) > _TIME_TOL_S):
            raise uavtrack.InputError(
                f"{where}[{j}]: its state is at {t}, platform 0's at {t0}; the platforms must "
                "share one time")
    return rows, t0


def _footprint(sensor: Any, where: str) -> Dict[str, float]:
    """The §10 sensor keys of a Stone Soup sensor, from the attributes it
    has: ``max_range`` (m), ``fov_angle`` (rad, full width), the yaw of
    ``rotation_offset`` (the axis from the heading) and
    ``detection_probability``. Absent attributes (or an unlimited range, a
    full circle) leave the key out."""
    out: Dict[str, float] = {}
    rng = getattr(sensor, "max_range", None)
    if rng is not None and not np.isposinf(float(rng)):
        if not float(rng) > 0.0 or not np.isfinite(float(rng)):
            raise uavtrack.InputError(
                f"{where}: the sensor's max_range must be > 0 m (or inf), got {rng}")
        out["max_range"] = float(rng)
    fov = getattr(sensor, "fov_angle", None)
    if fov is not None:
        if not float(fov) > 0.0 or not np.isfinite(float(fov)):
            raise uavtrack.InputError(
                f"{where}: the sensor's fov_angle must be in (0, 2 pi] rad, got {fov}")
        # A full circle (or more; 2 pi to rounding) sees every direction.
        if float(fov) < 2 * np.pi * (1.0 - 1e-12):
            out["fov_deg"] = float(np.degrees(float(fov)))
    off = getattr(sensor, "rotation_offset", None)
    if off is not None:
        o = np.asarray(off, dtype=float).ravel()
        if o.size >= 3:
            if o[0] != 0.0 or o[1] != 0.0:
                raise uavtrack.InputError(
                    f"{where}: the sensor's rotation_offset has roll {o[0]} and pitch {o[1]} "
                    "rad; uavtrack's footprint is a sector on the ground about the heading "
                    "turned by the yaw only (roll and pitch must be 0)")
            if not np.isfinite(o[2]):
                raise uavtrack.InputError(
                    f"{where}: the sensor's rotation_offset yaw must be finite, got {o[2]}")
            yaw = float(np.degrees(o[2]))
            if yaw != 0.0:
                out["fov_center_deg"] = float((yaw + 180.0) % 360.0 - 180.0)
    pd = getattr(sensor, "detection_probability", None)
    if pd is not None and float(pd) != 1.0:
        if not 0.0 < float(pd) <= 1.0:
            raise uavtrack.InputError(
                f"{where}: the sensor's detection_probability must be in (0, 1], got {pd}")
        out["detection_probability"] = float(pd)
    return out


def _targets(tracks: Any, t_now: Any, default_model: Any, mapping: Sequence[int],
             ) -> List[Tuple[np.ndarray, np.ndarray, float]]:
    """Every track as (mean, cov) in uavtrack's order and its q, at the
    platforms' time, sorted by their numbers."""
    idx = list(mapping)
    if sorted(idx) != [0, 1, 2, 3]:
        raise uavtrack.InputError(
            f"state_mapping: expected a permutation of (0, 1, 2, 3) giving (x, y, vx, vy), "
            f"got {tuple(idx)}")
    out = []
    for n, track in enumerate(tracks):
        where = f"tracks[{n}] (id {getattr(track, 'id', '?')})"
        state = track.state if hasattr(track, "state") else track[-1]
        sv = np.asarray(state.state_vector, dtype=float).ravel()
        if sv.size != 4:
            raise uavtrack.InputError(
                f"{where}: its state has {sv.size} dimensions; uavtrack plans 2-D targets with "
                "4: [x, vx, y, vy] (Stone Soup's order; see state_mapping)")
        covar = getattr(state, "covar", None)
        if covar is None:
            raise uavtrack.InputError(f"{where}: its state is not Gaussian (no covar)")
        cov = np.asarray(covar, dtype=float)
        model = _model_of(state) or default_model
        if model is None:
            raise uavtrack.InputError(
                f"{where}: its states carry no transition model; give the manager a "
                "transition_model")
        q = _q_of(model, where)
        ts = state.timestamp
        if ts is not None and t_now is not None:
            lag = _seconds(t_now, ts)
            if lag < -_TIME_TOL_S:
                raise uavtrack.InputError(
                    f"{where}: its state at {ts} is after the platforms' state at {t_now}")
            if lag > _TIME_TOL_S:
                tau = datetime.timedelta(seconds=lag) if isinstance(t_now, datetime.datetime) \
                    else lag
                f = np.asarray(model.matrix(time_interval=tau), dtype=float)
                qm = np.asarray(model.covar(time_interval=tau), dtype=float)
                sv = f @ sv
                cov = f @ cov @ f.T + qm
        mean = sv[idx]
        c = cov[np.ix_(idx, idx)]
        out.append((mean, 0.5 * (c + c.T), q))
    out.sort(key=lambda t: (tuple(t[0]), tuple(t[1].ravel()), t[2]))
    return out


def build_problem(scenario: Any, platforms: Sequence[Any], tracks: Any, timestamp: Any,
                  transition_model: Any = None, state_mapping: Sequence[int] = (0, 2, 1, 3),
                  where: str = "platforms") -> Optional[uavtrack.Scenario]:
    """The uavtrack planning problem of ``platforms`` (in UAV order) and
    ``tracks`` at ``timestamp`` (module docs); ``None`` without tracks."""
    sc = _scenario(scenario)
    rows, t_now = _uav_rows(list(platforms), sc.n_uavs, where)
    if timestamp is not None and t_now is not None:
        ahead = _seconds(timestamp, t_now)
        if abs(ahead - sc.dt) > _TIME_TOL_S * max(1.0, sc.dt):
            raise uavtrack.InputError(
                f"timestamp: {timestamp} is {ahead:g} s after the platforms' state ({t_now}); "
                f"the planner chooses the step of dt = {sc.dt:g} s that ends at timestamp")
    targets = _targets(tracks, t_now, transition_model, state_mapping)
    if not targets:
        return None
    g = {r["gravity"] for r in rows}
    w = {r["wind"] for r in rows}
    if len(g) != 1 or len(w) != 1:
        raise uavtrack.InputError(
            f"{where}: the platforms' movables have different gravity or wind; uavtrack has one "
            "environment")
    table = sc.table()
    uavs = []
    for row, rec in zip(rows, table["uav"]):
        # Positions and headings of the scenario keep the table valid (its
        # separation check); the current states are set below.
        uavs.append({
            "x": rec["x"], "y": rec["y"], "heading_deg": rec["heading_deg"],
            "speed": row["state"][2], "altitude": row["altitude"],
            "speed_min": row["speed_min"], "speed_max": row["speed_max"],
            "accel_max": row["accel_max"], "bank_max_deg": row["bank_max_deg"],
            "sensor": row["sensor"]})
    table["uav"] = uavs
    table["gravity"] = g.pop()
    wx, wy = w.pop()
    if wx != 0.0 or wy != 0.0:
        table["wind"] = {"vx": wx, "vy": wy}
    else:
        table.pop("wind", None)
    table["target"] = [
        {"x": float(m[0]), "y": float(m[1]), "vx": float(m[2]), "vy": float(m[3]),
         "process_noise": q, "pos_std": 1.0, "vel_std": 1.0}
        for m, _, q in targets]
    base = uavtrack.Scenario._from_table(table)
    return base.with_state(
        uav_states=np.array([r["state"] for r in rows]),
        target_means=np.array([m for m, _, _ in targets]),
        target_covs=np.array([c for _, c, _ in targets]))


# --------------------------------------------------------------- manager


class NboSensorManager(SensorManager):
    """Chooses every platform's acceleration and bank by nominal
    belief-state optimisation over the scenario's horizon.

    At each call of :meth:`choose_actions` the manager builds uavtrack's
    planning problem from the platforms (in UAV order) and the tracks that
    exist at that call (the module docs say exactly how), solves it with
    :attr:`solver` and returns the first step's controls as actions. The
    previous plan, shifted by one step, warm-starts the next solve (as
    uavtrack's closed loop does).

    Give the platforms as a list or tuple (``platforms=[p0, p1]``: UAV ``j``
    is platform ``j``) or in ``uav_platforms``; a set of several platforms
    is refused. The manager optimises uavtrack's NBO objective itself, so
    ``reward_function`` must be left unset (:class:`NboRewardFunction` is
    that objective for Stone Soup's own managers).
    """

    scenario: Any = Property(
        doc="A uavtrack.Scenario or a preset name: step, horizon, objective, discrete levels, "
            "obstacles, separation; its UAV count is the number of platforms.")
    solver: str = Property(default="multistart", doc="Any uavtrack solver name.")
    planner_options: Dict[str, Any] = Property(
        default_factory=dict,
        doc="Keywords of uavtrack.plan (starts, seed, algorithm, k, time_limit, ...).")
    warm_start: bool = Property(default=True, doc="Warm-start with the shifted last plan.")
    uav_platforms: Optional[Sequence[Any]] = Property(
        default=None, doc="The platforms in the order of the scenario's UAVs.")
    transition_model: Any = Property(
        default=None,
        doc="Transition model of tracks whose states carry none (their last prediction's "
            "model is used otherwise).")
    state_mapping: Sequence[int] = Property(
        default=(0, 2, 1, 3), doc="Indices of (x, y, vx, vy) in the tracks' state vectors.")

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        order = kwargs.get("uav_platforms")
        plats = kwargs.get("platforms")
        if order is None and isinstance(plats, (list, tuple)):
            order = list(plats)
        if plats is not None and not isinstance(plats, set):
            kwargs["platforms"] = set(plats)
        if plats is None and order is not None:
            kwargs["platforms"] = set(order)
        kwargs["uav_platforms"] = None if order is None else list(order)
        super().__init__(*args, **kwargs)
        if self.reward_function is not None:
            raise uavtrack.InputError(
                "reward_function: NboSensorManager optimises uavtrack's NBO objective over the "
                "horizon and takes no reward function; use NboRewardFunction with a Stone Soup "
                "manager to rank configurations by it")
        self.scenario = _scenario(self.scenario)
        self._order = _ordered(self.uav_platforms if self.uav_platforms is not None
                               else self.platforms, "platforms")
        if self.uav_platforms is not None and set(map(id, self._order)) != set(
                map(id, self.platforms)):
            raise uavtrack.InputError(
                "uav_platforms: must hold the same platforms as platforms")
        _uav_rows(self._order, self.scenario.n_uavs, "platforms")
        self._last_plan: Optional[np.ndarray] = None
        #: The :class:`uavtrack.PlanResult` of the last call (``None`` after
        #: a call without tracks).
        self.last_result: Optional[uavtrack.PlanResult] = None
        #: The planning problem of the last call.
        self.last_problem: Optional[uavtrack.Scenario] = None
        #: Wall time of the last call's planning (s).
        self.last_plan_time_s: float = 0.0

    def choose_actions(self, tracks: Any, timestamp: Any, nchoose: int = 1,
                       return_reward: bool = False, **kwargs: Any) -> Any:
        """The first step of the NBO plan, as ``[{platform: [accel_action,
        bank_action]}]`` for every platform (``nchoose`` must be 1: the
        planner returns one best plan). With ``return_reward=True``, the
        pair ``(configs, rewards)`` as Stone Soup's managers return it,
        ``rewards[0] = -J`` of the plan (0 without tracks).

        Parameters
        ----------
        tracks:
            The tracks at the current time (their last state: a Gaussian
            mean and covariance; any number, new or old).
        timestamp:
            The time the chosen actions run until: one step ``dt`` after the
            platforms' state.
        """
        if nchoose != 1:
            raise ValueError("NboSensorManager chooses one configuration (nchoose=1)")
        problem = build_problem(self.scenario, self._order, tracks, timestamp,
                                self.transition_model, self.state_mapping)
        self.last_problem = problem
        if problem is None:
            controls = np.zeros((len(self._order), 1, 2))
            self.last_result = None
            self.last_plan_time_s = 0.0
            reward = 0.0
        else:
            initial = self._last_plan if self.warm_start else None
            t0 = time.perf_counter()
            result = uavtrack.plan(problem, self.solver,  # type: ignore[arg-type]
                                   initial=initial,
                                   **self.planner_options)
            self.last_plan_time_s = time.perf_counter() - t0
            self.last_result = result
            controls = result.controls
            self._last_plan = np.concatenate([controls[:, 1:], controls[:, -1:]], axis=1)
            reward = -float(result.objective)
        config: Dict[Any, List[Any]] = {}
        for j, p in enumerate(self._order):
            accel, bank = (float(v) for v in controls[j, 0])
            actions = []
            for gen in sorted(p.actions(timestamp), key=lambda g: g.attribute):
                value = accel if gen.attribute == "accel" else bank
                action = gen.action_from_value(value)
                if action is None:
                    raise uavtrack.InternalError(
                        f"planned {gen.attribute} {value} of UAV {j} is outside its platform's "
                        "bounds")
                actions.append(action)
            config[p] = actions
        if return_reward:
            return [config], np.array([reward])
        return [config]


# -------------------------------------------------------- reward function


class NboRewardFunction(RewardFunction):
    """uavtrack's NBO objective as a Stone Soup reward function: the reward
    of a configuration (each platform's accel and bank actions) is ``-J``,
    ``J`` the sum over ``horizon`` steps of the predicted posterior
    covariance costs of every track with those controls held over every step
    (the scenario's objective, obstacles and sensor model; the problem is
    built as for :class:`NboSensorManager`).

    With Stone Soup's ``BruteForceSensorManager`` this ranks every
    configuration of the platforms' discrete levels by uavtrack's objective
    (tested). Stone Soup's optimising managers (``OptimizeBruteSensorManager``,
    ...) search one value per *sensor* and do not act on a platform's
    movable, so they cannot steer these platforms.
    A platform without an action in the configuration keeps its current
    control. Configurations whose controls violate the scenario's
    constraints are ranked by ``J`` too (``feasible`` is not part of a
    reward); with no track every reward is 0.
    """

    scenario: Any = Property(doc="A uavtrack.Scenario or a preset name.")
    uav_platforms: Sequence[Any] = Property(
        doc="The platforms in the order of the scenario's UAVs (a list or tuple).")
    horizon: int = Property(
        default=1, doc="Steps the configuration's controls are held for (1: myopic).")
    transition_model: Any = Property(
        default=None, doc="Transition model of tracks whose states carry none.")
    state_mapping: Sequence[int] = Property(
        default=(0, 2, 1, 3), doc="Indices of (x, y, vx, vy) in the tracks' state vectors.")

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.scenario = _scenario(self.scenario)
        self._order = _ordered(self.uav_platforms, "uav_platforms")
        if int(self.horizon) < 1:
            raise uavtrack.InputError(f"horizon: must be >= 1, got {self.horizon}")
        self._base = self.scenario.with_horizon(int(self.horizon))
        _uav_rows(self._order, self.scenario.n_uavs, "uav_platforms")

    def __call__(self, config: Any, tracks: Any, metric_time: Any, *args: Any,
                 **kwargs: Any) -> float:
        """``-J`` of the configuration (see the class docs)."""
        problem = build_problem(self._base, self._order, tracks, metric_time,
                                self.transition_model, self.state_mapping, "uav_platforms")
        if problem is None:
            return 0.0
        h = problem.horizon
        controls = np.zeros((len(self._order), h, 2))
        for j, p in enumerate(self._order):
            mc = p.movement_controller
            values = {"accel": float(mc.accel), "bank_deg": float(mc.bank_deg)}
            for a in config.get(p, ()):
                attr = getattr(getattr(a, "generator", None), "attribute", None)
                if attr in values:
                    values[attr] = float(a.target_value)
            controls[j, :, 0] = values["accel"]
            controls[j, :, 1] = values["bank_deg"]
        return -float(uavtrack.evaluate(problem, controls).objective)
