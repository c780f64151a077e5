"""The ROS 2 node ``uavtrack_sim``: the truth of the closed loop (§5) over ROS.

    python -m uavtrack.ros.sim --preset paper --steps 60 --seed 3 [--out run.json]

It plays what :func:`uavtrack.simulate` plays in-process, with the planner
node in the loop instead of an in-process planner: the true targets start
from a draw of the prior ``N(xi_0, P_0)`` and move with the
nearly-constant-velocity model and noise ``N(0, Q)``; every step each UAV
that covers a target (line of sight, §9; range, field of view and
detection probability, §10) measures it with noise ``N(0, R(true position,
UAV position))`` (labelled detections: §10's false alarms are not played);
the UAVs fly the commands they receive.

Publishes ``uav{j}/odom`` (``nav_msgs/Odometry``, world frame), one per step;
``target{i}/detection`` (``geometry_msgs/PointStamped``), one per UAV that
detected the target, in that UAV's body frame ``uav{j}`` (x forward, y left;
``--detection-frame world`` for the world frame); ``target{i}/truth``
(``geometry_msgs/PointStamped``, the true position, for display); and,
unless ``--real-time``, ``/clock``.

Subscribes ``uav{j}/cmd`` (``geometry_msgs/TwistStamped``): ``linear.x`` the
speed after the step, ``angular.z`` the turn rate; one step of UAV ``j``
flies ``theta' = theta + angular.z dt`` and ``V' = linear.x``, the speed
change limited to ``accel_max dt`` and the turn rate to the one of the bank
limit, ``g tan(bank_max) / V`` (§1). A UAV without a command flies straight
at constant speed; a non-finite command is ignored. Subscribes ``tracks``
(the planner's ``visualization_msgs/MarkerArray``) to score the loop: the
step's error is the mean over targets of ``|G (chi_k - xi_k)|``, the track
position of the planner's tick at the step's time.

Time: by default the node runs on simulated time (start the planner with
``--use-sim-time``): step k is stamped ``t_k = t_0 + k dt``; the node
publishes the step's odometry and detections, then ``/clock = t_k``, and
waits until the planner's commands and tracks stamped ``t_k`` have arrived
(lockstep; at most ``--max-wait`` wall seconds, after which it applies the
latest commands and counts the step as late). The loop then runs as fast as
the planner plans. With ``--real-time`` the node steps every ``dt`` wall
seconds on the system clock and applies the latest commands.

At the end (``--steps`` steps) it prints one JSON object (and writes it to
``--out``): ``mean_error_m`` (the mean over steps 1..N, as ``simulate``'s
metric), the per-step errors, the true target and UAV states, and the
counts of late steps and missing plans.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile

from geometry_msgs.msg import Point, PointStamped, TwistStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from visualization_msgs.msg import MarkerArray

from .. import _api
from .._errors import UavtrackError
from . import _common
from .conversions import stamp_ns, state_to_odometry, time_msg, world_to_body
from .model import ScenarioModel, ncv_noise, ncv_transition

NODE_NAME = "uavtrack_sim"


class SimNode(Node):
    """The simulator node (see the module documentation)."""

    def __init__(
        self,
        scenario: _api.Scenario,
        seed: int = 0,
        frame: str = "map",
        detection_frame: str = "body",
        real_time: bool = False,
        node_name: str = NODE_NAME,
    ) -> None:
        super().__init__(node_name)
        self.model = ScenarioModel(scenario)
        self.frame = frame
        self.detection_frame = detection_frame
        self.real_time = real_time
        self.rng = np.random.default_rng(seed)
        n, m = self.model.n_uavs, self.model.n_targets
        mdl = self.model
        # Initial truth: a draw of the prior.
        self.truth = np.array(
            [self.rng.multivariate_normal(mdl.prior_means[i], mdl.prior_covs[i]) for i in range(m)]
        ).reshape(m, 4)
        self.uavs = np.array(mdl.uav_states, dtype=float)
        self.f = ncv_transition(mdl.dt)
        self.q_sqrt = [np.linalg.cholesky(ncv_noise(q, mdl.dt) + 1e-15 * np.eye(4)) for q in mdl.process_noise]
        self.cmds: List[Optional[TwistStamped]] = [None] * n
        self.bad_commands = 0
        self.estimates: Dict[int, np.ndarray] = {}
        qos = QoSProfile(depth=50)
        self.odom_pubs = [self.create_publisher(Odometry, f"uav{j}/odom", qos) for j in range(n)]
        self.det_pubs = [self.create_publisher(PointStamped, f"target{i}/detection", qos) for i in range(m)]
        self.truth_pubs = [self.create_publisher(PointStamped, f"target{i}/truth", 10) for i in range(m)]
        self.clock_pub = None if real_time else self.create_publisher(Clock, "/clock", 10)
        self.cmd_subs = [
            self.create_subscription(TwistStamped, f"uav{j}/cmd", lambda msg, j=j: self._on_cmd(j, msg), qos)
            for j in range(n)
        ]
        self.tracks_sub = self.create_subscription(MarkerArray, "tracks", self._on_tracks, qos)

    # ------------------------------------------------------------ inputs

    def _on_cmd(self, j: int, msg: TwistStamped) -> None:
        if math.isfinite(msg.twist.linear.x) and math.isfinite(msg.twist.angular.z):
            self.cmds[j] = msg
        else:
            self.bad_commands += 1

    def _on_tracks(self, msg: MarkerArray) -> None:
        est = np.full((self.model.n_targets, 2), np.nan)
        stamp = None
        for mk in msg.markers:
            if mk.ns == "track" and 0 <= mk.id < self.model.n_targets:
                est[mk.id] = (mk.pose.position.x, mk.pose.position.y)
                stamp = stamp_ns(mk.header.stamp)
        if stamp is not None:
            self.estimates[stamp] = est

    def connected(self) -> bool:
        """True when the planner subscribes to every output and publishes
        every command (and the tracks)."""
        return (
            all(p.get_subscription_count() > 0 for p in self.odom_pubs + self.det_pubs)
            and all(s.get_publisher_count() > 0 for s in self.cmd_subs)
            and self.tracks_sub.get_publisher_count() > 0
        )

    # ------------------------------------------------------------- truth

    def fly(self) -> int:
        """Every UAV flies its latest command for one step; returns how
        many UAVs had none."""
        mdl = self.model
        missing = 0
        for j in range(mdl.n_uavs):
            s = self.uavs[j]
            a_max, b_max = mdl.limits[j, 0], mdl.limits[j, 1]
            c = self.cmds[j]
            if c is None:
                missing += 1
                speed, turn = float(s[2]), 0.0
            else:
                dv = a_max * mdl.dt
                speed = min(s[2] + dv, max(s[2] - dv, float(c.twist.linear.x)))
                w_max = mdl.gravity * math.tan(b_max) / float(s[2])
                turn = min(w_max, max(-w_max, float(c.twist.angular.z)))
            self.uavs[j] = mdl.uav_turn_step(j, s, speed, turn)
        return missing

    def move_targets(self) -> None:
        for i in range(self.model.n_targets):
            self.truth[i] = self.f @ self.truth[i] + self.q_sqrt[i] @ self.rng.standard_normal(4)

    def publish_step(self, t: int, measure: bool) -> int:
        """Publishes the odometry, the truth and (``measure``) the
        detections of the current step stamped ``t``; returns the number of
        detections."""
        mdl = self.model
        for j in range(mdl.n_uavs):
            self.odom_pubs[j].publish(
                state_to_odometry(self.uavs[j], mdl.limits[j, 4], t, self.frame, f"uav{j}")
            )
        dets = 0
        for i in range(mdl.n_targets):
            p = self.truth[i, :2]
            tr = PointStamped()
            tr.header.stamp = time_msg(t)
            tr.header.frame_id = self.frame
            tr.point = Point(x=float(p[0]), y=float(p[1]), z=0.0)
            self.truth_pubs[i].publish(tr)
            if not measure:
                continue
            for j in range(mdl.n_uavs):
                s = self.uavs[j]
                noise = self.rng.standard_normal(2)
                hit = self.rng.random()
                if not mdl.covers(j, s, p) or hit >= mdl.sensor_limits[j].detection_probability:
                    continue
                r = mdl.sensor_noise(j, s[:2], p)
                z = p + np.linalg.cholesky(r) @ noise
                msg = PointStamped()
                msg.header.stamp = time_msg(t)
                if self.detection_frame == "world":
                    msg.header.frame_id = self.frame
                    xy = z
                else:
                    msg.header.frame_id = f"uav{j}"
                    xy = world_to_body(s, z)
                msg.point = Point(x=float(xy[0]), y=float(xy[1]), z=-float(mdl.limits[j, 4]))
                self.det_pubs[i].publish(msg)
                dets += 1
        return dets

    def publish_clock(self, t: int) -> None:
        if self.clock_pub is not None:
            self.clock_pub.publish(Clock(clock=time_msg(t)))

    def commands_at(self, t: int) -> bool:
        return all(c is not None and stamp_ns(c.header.stamp) == t for c in self.cmds)


def spin_for(node: Node, seconds: float) -> None:
    end = time.monotonic() + seconds
    while True:
        left = end - time.monotonic()
        if left <= 0:
            return
        rclpy.spin_once(node, timeout_sec=min(left, 0.05))


def run(node: SimNode, steps: int, max_wait: float, step_wall: float, connect_timeout: float) -> Dict[str, Any]:
    """The closed loop of ``steps`` steps (see the module documentation)."""
    mdl = node.model
    dt_ns = int(round(mdl.dt * 1e9))
    t_end = time.monotonic() + connect_timeout
    while not node.connected():
        if time.monotonic() > t_end:
            raise TimeoutError("no planner: nothing subscribes to the odometry or publishes commands")
        spin_for(node, 0.05)
    spin_for(node, 0.2)  # let the discovery settle on both sides
    if node.real_time:
        t0 = int(node.get_clock().now().nanoseconds)
    else:
        t0 = 1000 * dt_ns  # on a multiple of dt: the planner's timer ticks on it
    truth = [node.truth[:, :2].copy()]
    uavs = [node.uavs.copy()]
    stamps = [t0]
    late = 0
    detections = 0
    wall0 = time.monotonic()
    for k in range(steps + 1):
        w_step = time.monotonic()
        if k > 0:
            node.fly()
            node.move_targets()
            truth.append(node.truth[:, :2].copy())
            uavs.append(node.uavs.copy())
        t = t0 + k * dt_ns if not node.real_time else int(node.get_clock().now().nanoseconds)
        if k > 0:
            stamps.append(t)
        detections += node.publish_step(t, measure=k > 0)
        if node.real_time:
            spin_for(node, max(0.0, mdl.dt - (time.monotonic() - w_step)))
            continue
        spin_for(node, 0.02)
        node.publish_clock(t)
        deadline = time.monotonic() + max_wait
        while not (node.commands_at(t) and t in node.estimates):
            if time.monotonic() > deadline:
                late += 1
                break
            rclpy.spin_once(node, timeout_sec=0.01)
        rest = step_wall - (time.monotonic() - w_step)
        if rest > 0:
            spin_for(node, rest)
    if node.real_time:
        spin_for(node, 0.5)
    errors = []
    missing = 0
    for k in range(1, steps + 1):
        est = node.estimates.get(stamps[k])
        if est is None or not np.all(np.isfinite(est)):
            missing += 1
            errors.append(float("nan"))
            continue
        errors.append(float(np.mean(np.linalg.norm(truth[k] - est, axis=1))))
    finite = [e for e in errors if math.isfinite(e)]
    return {
        "scenario": mdl.name,
        "steps": steps,
        "mean_error_m": float(np.mean(finite)) if finite else float("nan"),
        "error_m": errors,
        "late_steps": late,
        "missing_estimates": missing,
        "detections": detections,
        "bad_commands": node.bad_commands,
        "wall_time_s": time.monotonic() - wall0,
        "truth": [t.tolist() for t in truth],
        "uav_states": [[[s[0], s[1], s[2], math.degrees(s[3])] for s in u] for u in uavs],
    }


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m uavtrack.ros.sim",
        description="ROS 2 node uavtrack_sim: plays the truth of the closed loop for uavtrack_planner.",
    )
    _common.add_scenario_args(p)
    p.add_argument("--steps", type=int, default=60, help="steps of the run (default 60)")
    p.add_argument("--seed", type=int, default=0, help="seed of every random number of the truth")
    p.add_argument("--detection-frame", choices=["body", "world"], default="body")
    p.add_argument("--real-time", action="store_true", help="step every dt seconds of the system clock")
    p.add_argument("--max-wait", type=float, default=10.0, help="wall seconds to wait for a step's plan")
    p.add_argument("--step-wall", type=float, default=0.0, help="least wall seconds per step")
    p.add_argument("--connect-timeout", type=float, default=60.0, help="wall seconds to wait for the planner")
    p.add_argument("--out", metavar="FILE", help="also write the result JSON here")
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    own, ros_args = _common.split_ros_args(sys.argv[1:] if argv is None else argv)
    a = build_parser().parse_args(own)
    try:
        scenario = _common.load_scenario(a)
    except UavtrackError as e:
        _common.fail(str(e))
    if a.steps < 1:
        _common.fail(f"--steps: must be >= 1, got {a.steps}")
    rclpy.init(args=["uavtrack_sim"] + ros_args)
    node = SimNode(scenario, seed=a.seed, frame=a.frame, detection_frame=a.detection_frame, real_time=a.real_time)
    try:
        result = run(node, a.steps, a.max_wait, a.step_wall, a.connect_timeout)
    except TimeoutError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    text = json.dumps(result)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text + "\n")
    print(json.dumps({k: result[k] for k in ("scenario", "steps", "mean_error_m", "late_steps", "missing_estimates", "wall_time_s")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
