"""The NBO sensor manager: uavtrack's planner behind Stone Soup's
:class:`~stonesoup.sensormanager.SensorManager` interface."""

from __future__ import annotations

import time
from typing import Any, Dict, List, Optional, Sequence

import numpy as np
from stonesoup.base import Property
from stonesoup.platform import MovingPlatform
from stonesoup.sensormanager import SensorManager
from stonesoup.types.array import StateVector
from stonesoup.types.state import State

import uavtrack

from ._movable import FixedWingMovable
from ._sensor import RangeDependentPositionSensor

#: Stone Soup's ``[x, vx, y, vy]`` → uavtrack's ``[x, y, vx, vy]``.
SS_TO_UAVTRACK = [0, 2, 1, 3]


def make_platform(scenario: uavtrack.Scenario, j: int, timestamp: Any,
                  rng: Optional[np.random.Generator] = None,
                  bank_levels_deg: Optional[Sequence[float]] = None,
                  accel_levels: Optional[Sequence[float]] = None) -> MovingPlatform:
    """A Stone Soup platform for UAV ``j`` of ``scenario``: a
    :class:`FixedWingMovable` with the UAV's state and limits at
    ``timestamp``, carrying a :class:`RangeDependentPositionSensor` with its
    sensor parameters (noise drawn from ``rng``). The generators iterate
    over ``bank_levels_deg`` / ``accel_levels`` (default: the scenario's
    ``[discrete]`` levels, if any)."""
    f = scenario.facts()
    acc_max, bank_max, vmin, vmax, alt = (float(v) for v in f["uav_limits"][j])
    x, y, v, hdg = (float(c) for c in f["uav_states"][j])
    rn, bn, fl = (float(c) for c in f["uav_sensors"][j])
    if bank_levels_deg is None and f.get("discrete_banks_deg") is not None:
        bank_levels_deg = [float(b) for b in f["discrete_banks_deg"]]
    if accel_levels is None and f.get("discrete_accels") is not None:
        accel_levels = [float(a) for a in f["discrete_accels"]]
    movable = FixedWingMovable(
        states=[State(StateVector([x, y, v, np.radians(hdg)]), timestamp=timestamp)],
        accel_max=acc_max, bank_max_deg=bank_max, speed_min=vmin, speed_max=vmax,
        altitude=alt, gravity=float(f["gravity"]),
        bank_levels_deg=bank_levels_deg, accel_levels=accel_levels)
    sensor = RangeDependentPositionSensor(range_noise=rn, bearing_noise=bn, floor=fl, rng=rng)
    return MovingPlatform(movement_controller=movable, sensors=[sensor])


class NboSensorManager(SensorManager):
    """Chooses every platform's acceleration and bank by nominal
    belief-state optimisation over the scenario's horizon.

    At each call of :meth:`choose_actions` the manager reads each track's
    state vector ``[x, vx, y, vy]`` and covariance (the beliefs), each
    platform's :class:`FixedWingMovable` state, builds uavtrack's planning
    problem from them (:meth:`uavtrack.Scenario.with_state`; horizon, step,
    limits, sensor and process noise from :attr:`scenario`), solves it with
    :attr:`solver` and returns the first step's controls as actions.

    Platforms are paired with the scenario's UAVs, and tracks with its
    targets (process noise), in the order of their ``id`` s; the numbers
    must match. The previous plan, shifted by one step, warm-starts the next
    solve (as uavtrack's closed loop does).
    """

    scenario: uavtrack.Scenario = Property(
        doc="Horizon, step, UAV limits, sensor parameters and process noise.")
    solver: str = Property(default="multistart", doc="Any uavtrack solver name.")
    planner_options: Dict[str, Any] = Property(
        default_factory=dict,
        doc="Keywords of uavtrack.plan (starts, seed, algorithm, k, time_limit, ...).")
    warm_start: bool = Property(default=True, doc="Warm-start with the shifted last plan.")
    state_mapping: Sequence[int] = Property(
        default=(0, 2, 1, 3), doc="Indices of (x, y, vx, vy) in the tracks' state vectors.")

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._last_plan: Optional[np.ndarray] = None
        #: The :class:`uavtrack.PlanResult` of the last call.
        self.last_result: Optional[uavtrack.PlanResult] = None
        #: Wall time of the last call's planning (s).
        self.last_plan_time_s: float = 0.0

    def _ordered_platforms(self) -> List[Any]:
        return sorted(self.platforms, key=lambda p: str(p.id))

    def choose_actions(self, tracks: Any, timestamp: Any, nchoose: int = 1,
                       **kwargs: Any) -> List[Dict[Any, List[Any]]]:
        """The first step of the NBO plan, as ``[{platform: [accel_action,
        bank_action]}]`` for every platform (``nchoose`` must be 1: the
        planner returns one best plan).

        Parameters
        ----------
        tracks:
            The set of :class:`~stonesoup.types.track.Track` at the current
            time (their last state: a Gaussian mean and covariance).
        timestamp:
            The time the chosen actions run until (one step ``dt`` ahead).
        """
        if nchoose != 1:
            raise ValueError("NboSensorManager chooses one configuration (nchoose=1)")
        sc = self.scenario
        platforms = self._ordered_platforms()
        tracks = sorted(tracks, key=lambda t: str(t.id))
        if len(platforms) != sc.n_uavs:
            raise uavtrack.InputError(
                f"platforms: the scenario has {sc.n_uavs} UAVs, the manager {len(platforms)}")
        if len(tracks) != sc.n_targets:
            raise uavtrack.InputError(
                f"tracks: the scenario has {sc.n_targets} targets, got {len(tracks)} tracks")
        idx = list(self.state_mapping)
        means = np.array([np.asarray(t.state_vector, dtype=float).ravel()[idx] for t in tracks])
        covs = np.array([np.asarray(t.covar, dtype=float)[np.ix_(idx, idx)] for t in tracks])
        uavs = np.array([
            [float(p.movement_controller.state_vector[0, 0]),
             float(p.movement_controller.state_vector[1, 0]),
             float(p.movement_controller.speed),
             float(np.degrees(p.movement_controller.heading))]
            for p in platforms])
        problem = sc.with_state(uav_states=uavs, target_means=means, target_covs=covs)
        initial = self._last_plan if self.warm_start else None
        t0 = time.perf_counter()
        result = uavtrack.plan(problem, self.solver, initial=initial, **self.planner_options)
        self.last_plan_time_s = time.perf_counter() - t0
        self.last_result = result
        shifted = np.concatenate([result.controls[:, 1:], result.controls[:, -1:]], axis=1)
        self._last_plan = shifted
        config: Dict[Any, List[Any]] = {}
        for j, p in enumerate(platforms):
            accel, bank = (float(v) for v in result.controls[j, 0])
            actions = []
            for gen in p.actions(timestamp):
                value = accel if gen.attribute == "accel" else bank
                action = gen.action_from_value(value)
                if action is None:
                    raise uavtrack.InternalError(
                        f"planned {gen.attribute} {value} is outside the platform's bounds")
                actions.append(action)
            config[p] = actions
        return [config]
