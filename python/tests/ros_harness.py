"""Test harness of the ROS nodes, run by tests/test_ros_nodes.py inside a
fresh network namespace that holds only the loopback interface
(``unshare -n``): it brings ``lo`` up, sets the pinned localhost-only
middleware settings, starts the nodes as separate processes, watches their
topics from a node of its own and prints one JSON object of what it saw.

    python ros_harness.py loop   --preset paper --steps 40 --seed 11 [--real-time] [-- planner options]
    python ros_harness.py client --preset team [-- planner options]

``loop``: ``uavtrack_planner`` (simulated time) and ``uavtrack_sim`` close
the loop; the harness records every plan, command and diagnostics message.
``client``: ``uavtrack_planner`` (system clock, period 0.2 s) and the
harness as its client: it publishes odometry and detections, well-formed
and malformed ones (non-finite numbers, unknown frames, UAV and target
indices out of range, a zero quaternion), stops the odometry for a while,
and records what the planner publishes in each phase.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from typing import Any, Dict, List, Optional

if os.environ.get("UAVTRACK_HARNESS_NETNS") != "1":
    sys.exit("ros_harness.py runs inside a fresh network namespace (see tests/test_ros_nodes.py)")

# Inside the namespace: the loopback interface up, then the middleware settings.
subprocess.run(["ip", "link", "set", "lo", "up"], check=True)

from uavtrack.ros import localhost_environment  # noqa: E402

os.environ.update(localhost_environment(os.environ))

import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PointStamped, TwistStamped  # noqa: E402
from nav_msgs.msg import Odometry, Path  # noqa: E402
from rclpy.node import Node  # noqa: E402

import uavtrack  # noqa: E402
from uavtrack.ros.conversions import quaternion_from_yaw, stamp_ns, time_msg  # noqa: E402
from uavtrack.ros.model import ScenarioModel  # noqa: E402


def _level(b: Any) -> int:
    return b[0] if isinstance(b, (bytes, bytearray)) else int(b)


class Monitor(Node):
    def __init__(self, model: ScenarioModel) -> None:
        super().__init__("uavtrack_test_monitor")
        self.model = model
        self.phase = "start"
        self.plans: List[Dict[str, Any]] = []
        self.cmds: List[Dict[str, Any]] = []
        self.diags: List[Dict[str, Any]] = []
        for j in range(model.n_uavs):
            self.create_subscription(Path, f"uav{j}/plan", lambda m, j=j: self._plan(j, m), 50)
            self.create_subscription(TwistStamped, f"uav{j}/cmd", lambda m, j=j: self._cmd(j, m), 50)
        self.create_subscription(DiagnosticArray, "/diagnostics", self._diag, 100)

    def wait_for_planner(self, timeout: float = 60.0) -> None:
        """Spins until the planner publishes to every subscription here."""
        end = time.monotonic() + timeout
        subs = list(self.subscriptions)
        while time.monotonic() < end and not all(s.get_publisher_count() > 0 for s in subs):
            self.spin(0.05)
        self.spin(0.3)

    def _plan(self, j: int, m: Path) -> None:
        xy = [[p.pose.position.x, p.pose.position.y] for p in m.poses]
        self.plans.append(
            {
                "uav": j,
                "stamp": stamp_ns(m.header.stamp),
                "frame": m.header.frame_id,
                "n_poses": len(m.poses),
                "finite": bool(np.all(np.isfinite(np.array(xy, dtype=float)))) if xy else False,
                "first": xy[0] if xy else None,
                "wall": time.monotonic(),
                "phase": self.phase,
            }
        )

    def _cmd(self, j: int, m: TwistStamped) -> None:
        self.cmds.append(
            {
                "uav": j,
                "stamp": stamp_ns(m.header.stamp),
                "speed": m.twist.linear.x,
                "turn_rate": m.twist.angular.z,
                "wall": time.monotonic(),
                "phase": self.phase,
            }
        )

    def _diag(self, m: DiagnosticArray) -> None:
        for st in m.status:
            self.diags.append(
                {
                    "name": st.name,
                    "level": _level(st.level),
                    "message": st.message,
                    "values": {kv.key: kv.value for kv in st.values},
                    "wall": time.monotonic(),
                    "phase": self.phase,
                }
            )

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(self, timeout_sec=0.02)


def _start_planner(src: List[str], extra: List[str], sim_time: bool, log: Any) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "uavtrack.ros.planner", *src, *extra]
    if sim_time:
        cmd.append("--use-sim-time")
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)


def _stop(p: subprocess.Popen) -> Optional[int]:
    """SIGINT, then the exit status (None: it had died before)."""
    alive = p.poll() is None
    if alive:
        p.send_signal(signal.SIGINT)
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
            return -9
    return p.returncode if alive else None


def run_loop(a: argparse.Namespace, src: List[str], extra: List[str]) -> Dict[str, Any]:
    sc = uavtrack.Scenario.load(a.scenario) if a.scenario else uavtrack.Scenario.preset(a.preset)
    model = ScenarioModel(sc)
    rclpy.init()
    mon = Monitor(model)
    with tempfile.TemporaryDirectory() as tmp:
        log = open(os.path.join(tmp, "planner.log"), "w+")
        planner = _start_planner(src, extra, not a.real_time, log)
        mon.wait_for_planner()
        out = os.path.join(tmp, "run.json")
        sim = subprocess.Popen(
            [sys.executable, "-m", "uavtrack.ros.sim", *src, "--steps", str(a.steps), "--seed", str(a.seed), "--out", out]
            + (["--real-time"] if a.real_time else []),
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        t_end = time.monotonic() + a.timeout
        while sim.poll() is None and time.monotonic() < t_end:
            mon.spin(0.1)
        if sim.poll() is None:
            sim.kill()
        sim_out = sim.communicate()[0]
        mon.spin(0.3)
        alive = planner.poll() is None
        rc = _stop(planner)
        log.seek(0)
        plog = log.read()
        result = json.load(open(out)) if os.path.exists(out) else None
    mon.destroy_node()
    rclpy.shutdown()
    return {
        "sim": result,
        "sim_returncode": sim.returncode,
        "sim_output": sim_out[-3000:],
        "planner_alive": alive,
        "planner_returncode": rc,
        "planner_log": plog[-3000:],
        "plans": mon.plans,
        "cmds": mon.cmds,
        "diags": mon.diags,
        "horizon": model.horizon,
        "dt": model.dt,
    }


def run_client(a: argparse.Namespace, src: List[str], extra: List[str]) -> Dict[str, Any]:
    sc = uavtrack.Scenario.load(a.scenario) if a.scenario else uavtrack.Scenario.preset(a.preset)
    model = ScenarioModel(sc)
    n, m = model.n_uavs, model.n_targets
    rclpy.init()
    mon = Monitor(model)
    odom_pubs = [mon.create_publisher(Odometry, f"uav{j}/odom", 50) for j in range(n)]
    det_pubs = [mon.create_publisher(PointStamped, f"target{i}/detection", 50) for i in range(m)]
    extra_odom = mon.create_publisher(Odometry, f"uav{n + 3}/odom", 10)
    extra_det = mon.create_publisher(PointStamped, f"target{m + 4}/detection", 10)
    rng = np.random.default_rng(1)
    uav = np.array(model.uav_states, dtype=float)
    tgt = np.array(model.prior_means, dtype=float)
    t_start = time.monotonic()
    sent: Dict[str, int] = {}

    def odom(
        j: int, x: float, y: float, yaw: float, v: float, frame: str = "map", q: Any = None, age: float = 0.0
    ) -> Odometry:
        o = Odometry()
        o.header.stamp = time_msg(mon.get_clock().now().nanoseconds - int(age * 1e9))
        o.header.frame_id = frame
        o.child_frame_id = f"uav{j}/base_link"
        o.pose.pose.position.x, o.pose.pose.position.y, o.pose.pose.position.z = x, y, 50.0
        o.pose.pose.orientation = q if q is not None else quaternion_from_yaw(yaw)
        o.twist.twist.linear.x = v
        return o

    def det(x: float, y: float, frame: str = "map") -> PointStamped:
        d = PointStamped()
        d.header.stamp = mon.get_clock().now().to_msg()
        d.header.frame_id = frame
        d.point.x, d.point.y = x, y
        return d

    def good(with_odom: bool, age: float = 0.0) -> None:
        dt = 0.1
        for j in range(n):
            uav[j, 0] += uav[j, 2] * math.cos(uav[j, 3]) * dt
            uav[j, 1] += uav[j, 2] * math.sin(uav[j, 3]) * dt
            if with_odom:
                odom_pubs[j].publish(odom(j, uav[j, 0], uav[j, 1], uav[j, 3], uav[j, 2], age=age))
        for i in range(m):
            tgt[i, :2] += tgt[i, 2:] * dt
            z = tgt[i, :2] + rng.normal(0.0, 2.0, 2)
            det_pubs[i].publish(det(float(z[0]), float(z[1])))

    def bad(kind: str) -> None:
        sent[kind] = sent.get(kind, 0) + 1
        nan = float("nan")
        if kind == "odom_nan":
            odom_pubs[0].publish(odom(0, nan, 0.0, 0.0, 10.0))
        elif kind == "odom_nan_covariance":
            o = odom(0, 0.0, 0.0, 0.0, 10.0)
            cov = [0.0] * 36
            cov[7] = nan
            o.pose.covariance = cov
            odom_pubs[0].publish(o)
        elif kind == "odom_inf_speed":
            odom_pubs[0].publish(odom(0, 0.0, 0.0, 0.0, float("inf")))
        elif kind == "odom_zero_quaternion":
            from geometry_msgs.msg import Quaternion

            odom_pubs[0].publish(odom(0, 0.0, 0.0, 0.0, 10.0, q=Quaternion(x=0.0, y=0.0, z=0.0, w=0.0)))
        elif kind == "odom_unknown_frame":
            odom_pubs[0].publish(odom(0, 0.0, 0.0, 0.0, 10.0, frame="mars"))
        elif kind == "det_nan":
            det_pubs[0].publish(det(nan, 1.0))
        elif kind == "det_unknown_frame":
            det_pubs[0].publish(det(1.0, 1.0, frame="camera_optical"))
        elif kind == "det_uav_out_of_range":
            det_pubs[0].publish(det(1.0, 1.0, frame=f"uav{n + 5}"))
        elif kind == "odom_topic_out_of_range":
            extra_odom.publish(odom(n + 3, 0.0, 0.0, 0.0, 10.0))
        elif kind == "det_topic_out_of_range":
            extra_det.publish(det(1.0, 1.0))

    with tempfile.TemporaryDirectory() as tmp:
        log = open(os.path.join(tmp, "planner.log"), "w+")
        planner = _start_planner(src, ["--period", str(a.period), *extra], False, log)
        # Wait for the planner's subscriptions.
        t_end = time.monotonic() + 60.0
        while time.monotonic() < t_end and not all(
            p.get_subscription_count() > 0 for p in odom_pubs + det_pubs
        ):
            mon.spin(0.05)
        mon.spin(0.5)
        phases = [
            ("good", 2.0),
            ("malformed", 3.0),
            ("no_odometry", 1.5),
            ("recovered", 1.5),
            ("old_stamps", 1.5),  # odometry stamped 1 s (five periods) in the past
        ]
        kinds = [
            "odom_nan",
            "odom_nan_covariance",
            "odom_inf_speed",
            "odom_zero_quaternion",
            "odom_unknown_frame",
            "det_nan",
            "det_unknown_frame",
            "det_uav_out_of_range",
            "odom_topic_out_of_range",
            "det_topic_out_of_range",
        ]
        phase_walls = {}
        for name, secs in phases:
            mon.phase = name
            phase_walls[name] = time.monotonic()
            end = time.monotonic() + secs
            tick = 0
            while time.monotonic() < end:
                good(with_odom=name != "no_odometry", age=1.0 if name == "old_stamps" else 0.0)
                if name == "malformed":
                    bad(kinds[tick % len(kinds)])
                tick += 1
                mon.spin(0.1)
        mon.phase = "end"
        mon.spin(0.5)
        alive = planner.poll() is None
        rc = _stop(planner)
        log.seek(0)
        plog = log.read()
    mon.destroy_node()
    rclpy.shutdown()
    return {
        "planner_alive": alive,
        "planner_returncode": rc,
        "planner_log": plog[-4000:],
        "plans": mon.plans,
        "cmds": mon.cmds,
        "diags": mon.diags,
        "sent_malformed": sent,
        "phase_walls": phase_walls,
        "t_start": t_start,
        "period": a.period,
        "horizon": model.horizon,
        "n_uavs": n,
        "n_targets": m,
        "limits": model.limits.tolist(),
        "gravity": model.gravity,
    }


def main() -> int:
    argv = sys.argv[1:]
    extra: List[str] = []
    if "--" in argv:
        i = argv.index("--")
        argv, extra = argv[:i], argv[i + 1 :]
    p = argparse.ArgumentParser()
    p.add_argument("mode", choices=["loop", "client"])
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--scenario")
    g.add_argument("--preset")
    p.add_argument("--steps", type=int, default=40)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--period", type=float, default=0.2)
    p.add_argument("--timeout", type=float, default=240.0)
    p.add_argument("--real-time", action="store_true", help="loop: both nodes on the system clock")
    a = p.parse_args(argv)
    src = ["--scenario", a.scenario] if a.scenario else ["--preset", a.preset]
    out = run_loop(a, src, extra) if a.mode == "loop" else run_client(a, src, extra)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
