"""The ROS 2 node ``uavtrack_planner``: receding-horizon planning on a robot.

    python -m uavtrack.ros.planner --preset paper --period 1.0 [solver options]

Topic names are relative (a namespace or a remapping moves them); ``n`` UAVs
``j = 0..n-1`` and ``m`` targets ``i = 0..m-1`` as in the scenario.

Subscribes
    ``uav{j}/odom`` (``nav_msgs/Odometry``): position x, y; heading the
    orientation's yaw; speed ``twist.twist.linear.x`` (clamped into the
    UAV's speed range). Frame: the world frame (``--frame``, default
    ``map``; ``world`` and ``odom`` are taken as the same frame).
    ``target{i}/detection`` (``geometry_msgs/PointStamped``): a position
    measurement of target ``i``, in the world frame or in UAV ``j``'s body
    frame (``uav{j}`` or ``uav{j}/...``: x forward, y left, from the UAV's
    position at the stamp). The node runs the Kalman filter of the
    specification (§5) on them, with ``R`` of the scenario's sensor model
    (§2) at the predicted target position and the measuring UAV's position
    (a world-frame detection is taken as the nearest UAV's).

Publishes, once per ``--period`` (ROS time)
    ``uav{j}/plan`` (``nav_msgs/Path``): the H + 1 predicted poses of the
    plan (the first is the state planned from); ``uav{j}/cmd``
    (``geometry_msgs/TwistStamped``): ``linear.x`` the commanded speed after
    the first step ``clamp(V + a dt)``, ``angular.z`` the commanded turn
    rate ``g tan(phi) / V`` (rad/s); ``tracks``
    (``visualization_msgs/MarkerArray``): track positions, their 2-sigma
    covariance ellipses, obstacles and sensor footprints where the scenario
    has them; ``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``). Paths
    and markers are in the world frame of the latest odometry (``--frame``
    before any).

Every planning call has a wall-clock deadline (``--time-limit``, default
half the period) with the command-line tool's ``time_limit`` semantics: the
best plan so far is used. Late or missing input (odometry older than two
periods or none, no detection of a target for two periods; an input's age
runs from its stamp or its arrival, the earlier) is a diagnostic
WARN and the node plans from what it has (the scenario's initial UAV state
until a UAV's first odometry, the predicted track without detections). A
malformed message (a non-finite number, an unknown frame, a UAV index out
of range, also on a topic ``uav{j}/odom`` or ``target{i}/detection``
beyond the scenario's counts) is dropped with a diagnostic ERROR; a plan
is published only from finite inputs and when it is finite itself.
"""

from __future__ import annotations

import argparse
import collections
import math
import re
import sys
import time
from typing import Any, Deque, Dict, List, Optional, Sequence, Tuple

import numpy as np

import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PointStamped, TwistStamped
from nav_msgs.msg import Odometry, Path
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from .. import _api
from .._errors import UavtrackError
from . import _common
from .conversions import (
    WORLD_FRAMES,
    Malformed,
    body_to_world,
    command,
    detection_to_world,
    odometry_to_state,
    plan_to_path,
    stamp_ns,
    time_msg,
)
from .markers import track_markers
from .model import ScenarioModel, Track

NODE_NAME = "uavtrack_planner"
#: Detections and odometry readings kept per UAV / target between ticks.
BUFFER = 1000
ODOM_HISTORY = 50


def _kv(key: str, value: Any) -> KeyValue:
    if isinstance(value, float):
        value = f"{value:.6g}"
    return KeyValue(key=key, value=str(value))


class PlannerNode(Node):
    """The planner node (see the module documentation)."""

    def __init__(
        self,
        scenario: _api.Scenario,
        options: Dict[str, Any],
        period: Optional[float] = None,
        time_limit: Optional[float] = None,
        frame: str = "map",
        use_sim_time: bool = False,
        warm_start: bool = True,
        node_name: str = NODE_NAME,
    ) -> None:
        overrides = [Parameter("use_sim_time", Parameter.Type.BOOL, True)] if use_sim_time else []
        super().__init__(node_name, parameter_overrides=overrides)
        self.model = ScenarioModel(scenario)
        self.scenario = scenario
        self.options = dict(options)
        self.period = float(period if period is not None else self.model.dt)
        self.period_ns = int(round(self.period * 1e9))
        self.time_limit = float(time_limit) if time_limit is not None else 0.5 * self.period
        self.frame = frame
        self.world_frames = tuple(dict.fromkeys((frame,) + WORLD_FRAMES))
        self.warm_start = warm_start
        n, m = self.model.n_uavs, self.model.n_targets
        # Inputs.
        self.odom: List[Optional[Tuple[int, np.ndarray]]] = [None] * n
        self.odom_recv: List[Optional[int]] = [None] * n
        self.odom_history: List[Deque[Tuple[int, np.ndarray]]] = [
            collections.deque(maxlen=ODOM_HISTORY) for _ in range(n)
        ]
        self.det_buffer: Deque[Tuple[int, int, np.ndarray, Optional[int]]] = collections.deque(maxlen=BUFFER)
        self.det_recv: List[Optional[int]] = [None] * m
        # Tracker.
        self.tracks = [
            Track(self.model.prior_means[i], self.model.prior_covs[i], self.model.process_noise[i])
            for i in range(m)
        ]
        # Counters.
        self.plans = 0
        self.deadline_misses = 0
        self.time_limit_hits = 0
        self.dropped = 0
        self.out_of_sequence = 0
        self.unplaced = 0
        self.last_error = ""
        self.last_error_time: Optional[int] = None
        self.last_result: Optional[_api.PlanResult] = None
        self.last_status = "none"
        self.warm: Optional[np.ndarray] = None
        # Best-effort subscriptions match reliable and best-effort
        # (sensor-data) publishers alike.
        qos = QoSProfile(depth=50, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.BEST_EFFORT)
        self._qos_in = qos
        self.plan_pubs = [self.create_publisher(Path, f"uav{j}/plan", 10) for j in range(n)]
        self.cmd_pubs = [self.create_publisher(TwistStamped, f"uav{j}/cmd", 10) for j in range(n)]
        self.tracks_pub = self.create_publisher(MarkerArray, "tracks", 10)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        for j in range(n):
            self.create_subscription(Odometry, f"uav{j}/odom", lambda msg, j=j: self._on_odom(j, msg), qos)
        for i in range(m):
            self.create_subscription(
                PointStamped, f"target{i}/detection", lambda msg, i=i: self._on_detection(i, msg), qos
            )
        # Topics beyond the scenario's counts: found in the graph, then
        # subscribed so that their messages are reported (and dropped).
        self._extra: Dict[str, Any] = {}
        prefix = self.resolve_topic_name("uav0/odom")[: -len("uav0/odom")]
        self._extra_re = re.compile("^" + re.escape(prefix) + r"(uav(\d+)/odom|target(\d+)/detection)$")
        self.create_timer(1.0, self._scan_graph)
        self.timer = self.create_timer(self.period, self._tick)

    # ------------------------------------------------------------ inputs

    def _now(self) -> int:
        return int(self.get_clock().now().nanoseconds)

    def _malformed(self, topic: str, why: str) -> None:
        self.dropped += 1
        self.last_error = f"{topic}: {why}"
        self.last_error_time = self._now()
        self.get_logger().error(f"dropped a malformed message on {topic}: {why}")
        st = self._messages_status()
        self.diag_pub.publish(DiagnosticArray(header=self._header(self._now()), status=[st]))

    def _on_odom(self, j: int, msg: Odometry) -> None:
        topic = f"uav{j}/odom"
        try:
            state = odometry_to_state(msg, self.world_frames)
        except Malformed as e:
            self._malformed(topic, str(e))
            return
        except Exception as e:  # a message of another shape
            self._malformed(topic, f"unreadable message ({type(e).__name__}: {e})")
            return
        now = self._now()
        t = stamp_ns(msg.header.stamp) or now  # an unset stamp: the arrival
        if self.odom[j] is None or t >= self.odom[j][0]:  # type: ignore[index]
            self.odom[j] = (t, state)
            # Outputs in the world frame the odometry uses (map, world, odom).
            self.frame = msg.header.frame_id.lstrip("/")
            # Its age runs from its stamp or its arrival, the earlier.
            self.odom_recv[j] = min(now, t)
        self.odom_history[j].append((t, state))

    def _on_detection(self, i: int, msg: PointStamped) -> None:
        topic = f"target{i}/detection"
        try:
            xy, uav = detection_to_world(msg, self.world_frames, self.model.n_uavs)
        except Malformed as e:
            self._malformed(topic, str(e))
            return
        except Exception as e:
            self._malformed(topic, f"unreadable message ({type(e).__name__}: {e})")
            return
        now = self._now()
        t = stamp_ns(msg.header.stamp) or now  # an unset stamp: the arrival
        self.det_buffer.append((t, i, xy, uav))
        last = self.det_recv[i]
        self.det_recv[i] = min(now, t) if last is None else max(last, min(now, t))

    def _scan_graph(self) -> None:
        try:
            names = self.get_topic_names_and_types()
        except Exception:
            return
        for name, _types in names:
            if name in self._extra:
                continue
            m = self._extra_re.match(name)
            if not m:
                continue
            if m.group(2) is not None and int(m.group(2)) >= self.model.n_uavs:
                why = f"UAV index {m.group(2)} out of range (the scenario has {self.model.n_uavs})"
                self._extra[name] = self.create_subscription(
                    Odometry, name, lambda _msg, n=name, w=why: self._malformed(n, w), self._qos_in
                )
            elif m.group(3) is not None and int(m.group(3)) >= self.model.n_targets:
                why = f"target index {m.group(3)} out of range (the scenario has {self.model.n_targets})"
                self._extra[name] = self.create_subscription(
                    PointStamped, name, lambda _msg, n=name, w=why: self._malformed(n, w), self._qos_in
                )

    def _uav_state_at(self, j: int, t: int) -> Optional[np.ndarray]:
        """UAV ``j``'s odometry at stamp ``t``: the reading with that stamp,
        else the latest before it, else the earliest kept."""
        hist = self.odom_history[j]
        if not hist:
            return None
        best = None
        for ts, s in hist:
            if ts == t:
                return s
            if ts <= t:
                best = s
        return best if best is not None else hist[0][1]

    def _filter(self, until: int) -> int:
        """Runs the Kalman filter on the buffered detections stamped up to
        ``until``; returns how many were used."""
        ready = sorted((d for d in self.det_buffer if d[0] <= until), key=lambda d: (d[0], d[1]))
        keep = [d for d in self.det_buffer if d[0] > until]
        self.det_buffer.clear()
        self.det_buffer.extend(keep)
        used = 0
        # Group by (stamp, target): one fused update per instant.
        groups: Dict[Tuple[int, int], List[Tuple[np.ndarray, Optional[int]]]] = collections.OrderedDict()
        for t, i, xy, uav in ready:
            groups.setdefault((t, i), []).append((xy, uav))
        for (t, i), dets in groups.items():
            tr = self.tracks[i]
            if tr.time is None:
                tr.time = t  # the prior refers to the first detection
            t_track = tr.time
            if t < t_track:
                self.out_of_sequence += len(dets)
                continue
            pred = tr.copy()
            pred.predict((t - t_track) * 1e-9)
            zs, rs = [], []
            for xy, uav in dets:
                if uav is None:
                    # World frame: the nearest UAV's sensor.
                    cands: List[Tuple[int, np.ndarray]] = []
                    for j in range(self.model.n_uavs):
                        sj = self._uav_state_at(j, t)
                        if sj is not None:
                            cands.append((j, sj))
                    if cands:
                        uav, state = min(cands, key=lambda c: float(np.hypot(*(c[1][:2] - xy))))
                    else:
                        uav, state = 0, self.model.uav_states[0]
                    z = xy
                else:
                    at = self._uav_state_at(uav, t)
                    if at is None:
                        self.unplaced += 1  # no pose to place a body-frame detection
                        continue
                    state = at
                    z = body_to_world(state, xy)
                rs.append(self.model.sensor_noise(uav, state[:2], pred.mean[:2]))
                zs.append(z)
            if not zs:
                continue
            pred.update_fused(zs, rs)
            if np.all(np.isfinite(pred.mean)) and np.all(np.isfinite(pred.cov)):
                tr.mean, tr.cov = pred.mean, pred.cov
                tr.time = t
                used += len(zs)
        return used

    # -------------------------------------------------------------- tick

    def _header(self, stamp: int) -> Header:
        return Header(stamp=time_msg(stamp), frame_id=self.frame)

    def _messages_status(self) -> DiagnosticStatus:
        now = self._now()
        recent = self.last_error_time is not None and now - self.last_error_time <= 2 * self.period_ns
        return DiagnosticStatus(
            level=DiagnosticStatus.ERROR if recent else DiagnosticStatus.OK,
            name=f"{self.get_name()}: messages",
            hardware_id="uavtrack",
            message=(f"dropped a malformed message: {self.last_error}" if recent else "ok"),
            values=[_kv("dropped_messages", self.dropped), _kv("last_error", self.last_error or "none")],
        )

    def _tick(self) -> None:
        try:
            self._tick_inner()
        except Exception as e:  # never let a tick take the node down
            self.get_logger().error(f"planning tick failed: {type(e).__name__}: {e}")
            self.last_status = f"error: {e}"
            try:
                self._publish_diagnostics(self._now(), None, [f"tick failed: {e}"], [], 0.0)
            except Exception:
                pass

    def _tick_inner(self) -> None:
        w0 = time.perf_counter()
        now = self._now()
        n, m = self.model.n_uavs, self.model.n_targets
        stale_ns = 2 * self.period_ns
        warnings: List[str] = []
        # UAV states: the latest odometry (its stamp is the plan's time).
        states = np.array(self.model.uav_states, dtype=float)
        fresh_stamps = []
        for j in range(n):
            od = self.odom[j]
            if od is None:
                warnings.append(f"uav{j}: no odometry yet (planning from the scenario's initial state)")
                continue
            t, s = od
            states[j] = s
            if now - (self.odom_recv[j] or 0) > stale_ns:
                warnings.append(f"uav{j}: odometry older than two periods")
            else:
                fresh_stamps.append(t)
        t_plan = max(fresh_stamps) if fresh_stamps else now
        # Speeds into the UAVs' ranges.
        for j in range(n):
            v_min, v_max = self.model.limits[j, 2], self.model.limits[j, 3]
            if not (v_min <= states[j, 2] <= v_max):
                warnings.append(f"uav{j}: speed {states[j, 2]:.3g} m/s outside [{v_min:g}, {v_max:g}], clamped")
                states[j, 2] = min(v_max, max(v_min, states[j, 2]))
        late, unplaced = self.out_of_sequence, self.unplaced
        self._filter(t_plan)
        if self.out_of_sequence > late:
            warnings.append(
                f"{self.out_of_sequence - late} detections older than their track (out of sequence), dropped"
            )
        if self.unplaced > unplaced:
            warnings.append(
                f"{self.unplaced - unplaced} detections in a UAV's body frame before that UAV's odometry, dropped"
            )
        for tr in self.tracks:
            if tr.time is None:
                tr.time = t_plan  # the prior refers to the first tick
        for i in range(m):
            r = self.det_recv[i]
            if r is None:
                warnings.append(f"target{i}: no detection yet")
            elif now - r > stale_ns:
                warnings.append(f"target{i}: no detection for two periods")
        # Beliefs at the plan's time.
        beliefs = []
        for tr in self.tracks:
            b = tr.copy()
            b.predict((t_plan - (tr.time if tr.time is not None else t_plan)) * 1e-9)
            beliefs.append(b)
        means = np.array([b.mean for b in beliefs])
        covs = np.array([b.cov for b in beliefs])
        errors: List[str] = []
        result: Optional[_api.PlanResult] = None
        if not (np.all(np.isfinite(states)) and np.all(np.isfinite(means)) and np.all(np.isfinite(covs))):
            errors.append("non-finite planning state: no plan")
        else:
            try:
                deg = states.copy()
                deg[:, 3] = np.degrees(deg[:, 3])
                sc = self.scenario.with_state(deg, means, covs)
                init = self.warm if (self.warm_start and self.warm is not None) else None
                result = _api.plan(sc, time_limit=self.time_limit, initial=init, **self.options)
            except UavtrackError as e:
                errors.append(f"planning failed: {e}")
                result = None
        published = False
        if result is not None:
            c = np.asarray(result.controls, dtype=float)
            if not (np.all(np.isfinite(c)) and math.isfinite(result.objective)):
                errors.append("the solver returned a non-finite plan: not published")
                result = None
            else:
                self._publish_plan(states, c, t_plan)
                self.warm = np.concatenate([c[:, 1:], c[:, -1:]], axis=1)
                published = True
                self.plans += 1
                self.last_status = result.status
                if result.status == "time_limit":
                    self.time_limit_hits += 1
        self.last_result = result
        self._publish_tracks(beliefs, states, t_plan)
        work = time.perf_counter() - w0
        if work > self.period:
            self.deadline_misses += 1
        if not published and not errors:
            errors.append("no plan")
        self._publish_diagnostics(t_plan, result, errors, warnings, work)

    def _publish_plan(self, states: np.ndarray, controls: np.ndarray, t_plan: int) -> None:
        roll = self.model.rollout(states, controls)
        for j in range(self.model.n_uavs):
            alt = float(self.model.limits[j, 4])
            self.plan_pubs[j].publish(plan_to_path(roll[j], alt, t_plan, self.model.dt, self.frame))
            v = float(states[j, 2])
            b_max = self.model.limits[j, 1]
            phi = min(b_max, max(-b_max, math.radians(float(controls[j, 0, 1]))))
            # The speed after the step, clamp(V + a dt) (a clamped too), and
            # the turn rate of the first bank angle at the current speed.
            speed = float(roll[j, 1, 2])
            turn = self.model.gravity * math.tan(phi) / v
            self.cmd_pubs[j].publish(command(speed, turn, t_plan, f"uav{j}"))

    def _publish_tracks(self, beliefs: Sequence[Track], states: np.ndarray, t_plan: int) -> None:
        arr = track_markers(self.model, beliefs, states, self._header(t_plan))
        self.tracks_pub.publish(arr)

    def _publish_diagnostics(
        self,
        t_plan: int,
        result: Optional[_api.PlanResult],
        errors: List[str],
        warnings: List[str],
        work: float,
    ) -> None:
        now = self._now()
        if errors:
            level, msg = DiagnosticStatus.ERROR, "; ".join(errors)
        elif result is not None and result.status == "time_limit":
            level, msg = DiagnosticStatus.WARN, "planning stopped at its deadline (best plan so far used)"
        elif result is not None and result.info.get("feasible") is False:
            level, msg = DiagnosticStatus.WARN, "no feasible plan found (least-violating plan used)"
        else:
            level, msg = DiagnosticStatus.OK, f"planned ({result.status})" if result else "ok"
        solver = DiagnosticStatus(
            level=level,
            name=f"{self.get_name()}: planner",
            hardware_id="uavtrack",
            message=msg,
            values=[
                _kv("solver", self.options.get("solver", "multistart")),
                _kv("status", result.status if result is not None else "none"),
                _kv("objective", float(result.objective) if result is not None else "nan"),
                _kv("solve_time_s", float(result.solve_time_s) if result is not None else 0.0),
                _kv("tick_time_s", float(work)),
                _kv("deadline_s", self.time_limit),
                _kv("period_s", self.period),
                _kv("deadline_misses", self.deadline_misses),
                _kv("time_limit_hits", self.time_limit_hits),
                _kv("plans", self.plans),
                _kv("feasible", result.info.get("feasible", True) if result is not None else "none"),
                _kv("violation_m", float(result.info.get("violation", 0.0)) if result is not None else 0.0),
            ],
        )
        ages = []
        values = []
        for j in range(self.model.n_uavs):
            r = self.odom_recv[j]
            age = math.inf if r is None else (now - r) * 1e-9
            ages.append(age)
            values.append(_kv(f"uav{j}_odom_age_s", age))
        for i in range(self.model.n_targets):
            r = self.det_recv[i]
            age = math.inf if r is None else (now - r) * 1e-9
            ages.append(age)
            values.append(_kv(f"target{i}_detection_age_s", age))
        values.append(_kv("input_age_s", max(ages) if ages else 0.0))
        values.append(_kv("out_of_sequence_detections", self.out_of_sequence))
        inputs = DiagnosticStatus(
            level=DiagnosticStatus.WARN if warnings else DiagnosticStatus.OK,
            name=f"{self.get_name()}: inputs",
            hardware_id="uavtrack",
            message="; ".join(warnings) if warnings else "ok",
            values=values,
        )
        arr = DiagnosticArray(header=self._header(t_plan), status=[solver, inputs, self._messages_status()])
        arr.header.frame_id = ""
        self.diag_pub.publish(arr)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m uavtrack.ros.planner",
        description="ROS 2 node uavtrack_planner: plans every UAV's path once per period "
        "from odometry and detections (see the module documentation for the topics).",
    )
    _common.add_scenario_args(p)
    _common.add_solver_args(p)
    p.add_argument(
        "--period", type=float, default=None, metavar="SECONDS", help="planning period (default: the scenario's dt)"
    )
    p.add_argument("--no-warm-start", action="store_true", help="do not start from the previous plan")
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    own, ros_args = _common.split_ros_args(sys.argv[1:] if argv is None else argv)
    a = build_parser().parse_args(own)
    try:
        scenario = _common.load_scenario(a)
        opts = _common.solver_options(a)
        from .._uavtrack import check_options

        check_options(dict(_api.PLANNER_DEFAULTS, **opts))
    except UavtrackError as e:
        _common.fail(str(e))
    if a.period is not None and not (math.isfinite(a.period) and a.period > 0):
        _common.fail(f"--period: must be a positive number of seconds, got {a.period}")
    if a.time_limit is not None and not (math.isfinite(a.time_limit) and a.time_limit > 0):
        _common.fail(f"--time-limit: must be a positive number of seconds, got {a.time_limit}")
    rclpy.init(args=["uavtrack_planner"] + ros_args)
    node = PlannerNode(
        scenario,
        opts,
        period=a.period,
        time_limit=a.time_limit,
        frame=a.frame,
        use_sim_time=a.use_sim_time,
        warm_start=not a.no_warm_start,
    )
    if node.time_limit >= node.period:
        node.get_logger().warn(
            f"--time-limit {node.time_limit:g} s is not inside the period {node.period:g} s: plans will be late"
        )
    node.get_logger().info(
        f"planning '{scenario.name}' ({node.model.n_uavs} UAVs, {node.model.n_targets} targets, "
        f"H = {node.model.horizon}) every {node.period:g} s, deadline {node.time_limit:g} s"
    )
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
