"""The ROS 2 nodes as separate processes, each test inside a fresh network
namespace holding only the loopback interface (``unshare -n``), with the
pinned localhost-only Fast DDS profile: no DDS packet leaves the machine.

* the closed loop planner + simulator over ROS gives mean errors within the
  Monte Carlo spread of ``uavtrack.simulate`` on the same scenario, and a
  plan for every UAV at every step;
* a client publishing odometry and detections, well-formed and malformed,
  finds plans every period, commands inside the UAVs' limits, a diagnostic
  ERROR for every kind of malformed message, a WARN for stale odometry,
  and the planner alive at the end.

Needs ``rclpy`` and the message packages (python/requirements-ros.txt,
installed by scripts/test.sh) and permission to create a network namespace
(root). Without them the tests skip, unless UAVTRACK_REQUIRE_ROS=1 (set by
scripts/test.sh), which makes a missing piece a failure.
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
from typing import Any, Dict, List

import numpy as np
import pytest

import uavtrack

HERE = pathlib.Path(__file__).resolve().parent
HARNESS = HERE / "ros_harness.py"
REQUIRE = os.environ.get("UAVTRACK_REQUIRE_ROS") == "1"


def _missing() -> str:
    try:
        import rclpy  # noqa: F401
        import diagnostic_msgs.msg  # noqa: F401
        import nav_msgs.msg  # noqa: F401
        import visualization_msgs.msg  # noqa: F401
    except ImportError as e:
        return f"ROS 2 Python packages missing ({e}); pip install -r python/requirements-ros.txt"
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        return "unshare or ip not found"
    p = subprocess.run(["unshare", "-n", "true"], capture_output=True)
    if p.returncode != 0:
        return f"cannot create a network namespace (unshare -n: {p.stderr.decode().strip()})"
    return ""


_WHY = _missing()
if _WHY:
    if REQUIRE:
        raise RuntimeError(_WHY)
    pytest.skip(_WHY, allow_module_level=True)


def harness(*args: str, timeout: float = 300.0) -> Dict[str, Any]:
    """Runs tests/ros_harness.py in a fresh loopback-only network namespace."""
    with tempfile.TemporaryDirectory(prefix="uavtrack-ros-log-") as logs:
        env = dict(os.environ, UAVTRACK_HARNESS_NETNS="1", ROS_LOG_DIR=logs)
        p = subprocess.run(
            ["unshare", "-n", "--", sys.executable, str(HARNESS), *args],
            capture_output=True,
            text=True,
            timeout=timeout,
            env=env,
            cwd=str(HERE),
        )
    assert p.returncode == 0, f"harness failed ({p.returncode}):\n{p.stderr[-4000:]}"
    return json.loads(p.stdout.strip().splitlines()[-1])


STEPS = 40
SEEDS = (11, 12, 13)


@pytest.fixture(scope="module")
def paper_spread() -> np.ndarray:
    """Mean errors of 30 in-process closed-loop runs (the same planner)."""
    table = uavtrack.montecarlo("paper", "multistart", runs=30, steps=STEPS, as_frame=False)
    return np.asarray(table["mean_error_m"], dtype=float)


def _check_loop(out: Dict[str, Any], n_uavs: int) -> None:
    sim = out["sim"]
    assert out["sim_returncode"] == 0, out["sim_output"]
    assert sim is not None
    assert out["planner_alive"], out["planner_log"]
    assert out["planner_returncode"] == 0, out["planner_log"]
    assert sim["late_steps"] == 0 and sim["missing_estimates"] == 0, sim
    dt_ns = int(round(out["dt"] * 1e9))
    t0 = 1000 * dt_ns
    want = [t0 + k * dt_ns for k in range(sim["steps"] + 1)]
    for j in range(n_uavs):
        plans = [p for p in out["plans"] if p["uav"] == j]
        # One plan per step, for every step, H + 1 finite poses each,
        # starting at the UAV's state of that step.
        assert sorted(p["stamp"] for p in plans) == want
        for p in plans:
            assert p["n_poses"] == out["horizon"] + 1 and p["finite"] and p["frame"] == "map"
            k = want.index(p["stamp"])
            assert np.allclose(p["first"], sim["uav_states"][k][j][:2], atol=1e-9)
        cmds = [c for c in out["cmds"] if c["uav"] == j]
        assert sorted(c["stamp"] for c in cmds) == want
    # The planner's diagnostics: OK status, never an ERROR in the loop.
    planner = [d for d in out["diags"] if d["name"].endswith(": planner")]
    assert planner and all(d["level"] < 2 for d in out["diags"]), [d for d in out["diags"] if d["level"] >= 2][:3]
    assert {"status", "objective", "solve_time_s", "deadline_misses", "deadline_s"} <= set(planner[-1]["values"])
    assert math.isfinite(float(planner[-1]["values"]["objective"]))


def test_closed_loop_over_ros_matches_simulate(paper_spread: np.ndarray) -> None:
    errors: List[float] = []
    for seed in SEEDS:
        out = harness("loop", "--preset", "paper", "--steps", str(STEPS), "--seed", str(seed))
        _check_loop(out, 1)
        errors.append(out["sim"]["mean_error_m"])
    lo, hi = float(paper_spread.min()), float(paper_spread.max())
    mu, sd = float(paper_spread.mean()), float(paper_spread.std(ddof=1))
    # Each run inside the in-process runs' range (a little widened), and
    # the mean of the runs within 3 standard errors of the in-process mean.
    for e in errors:
        assert 0.8 * lo <= e <= 1.25 * hi, (errors, lo, hi)
    assert abs(float(np.mean(errors)) - mu) <= 3.0 * sd / math.sqrt(len(errors)), (errors, mu, sd)


def test_closed_loop_over_ros_two_uavs_with_obstacles() -> None:
    # urban: 2 UAVs, 2 targets, wind, occluders, no-fly discs, separation.
    out = harness("loop", "--preset", "urban", "--steps", "12", "--seed", "2")
    _check_loop(out, 2)
    sim = out["sim"]
    assert all(math.isfinite(e) for e in sim["error_m"])
    spread = uavtrack.montecarlo("urban", "multistart", runs=8, steps=12, as_frame=False)
    e = np.asarray(spread["mean_error_m"], dtype=float)
    assert 0.5 * e.min() <= sim["mean_error_m"] <= 2.0 * e.max(), (sim["mean_error_m"], e)


def test_closed_loop_on_the_system_clock() -> None:
    # --real-time: the simulator steps every dt = 1 s of the system clock
    # and the planner ticks on its own timer, phase not locked: a plan per
    # step but at most one step may fall between two ticks.
    out = harness("loop", "--preset", "paper", "--steps", "6", "--seed", "11", "--real-time")
    sim = out["sim"]
    assert out["sim_returncode"] == 0 and out["planner_alive"] and out["planner_returncode"] == 0
    assert sim["missing_estimates"] <= 1, sim
    assert math.isfinite(sim["mean_error_m"]) and sim["mean_error_m"] < 20.0
    plans = [p for p in out["plans"] if p["uav"] == 0]
    assert len(plans) >= 6 and all(p["finite"] and p["n_poses"] == out["horizon"] + 1 for p in plans)


def test_planner_survives_malformed_and_missing_input() -> None:
    out = harness("client", "--preset", "team", "--period", "0.2", "--", "--time-limit", "0.1")
    assert out["planner_alive"], out["planner_log"]
    assert out["planner_returncode"] == 0, out["planner_log"]
    n, h, period = out["n_uavs"], out["horizon"], out["period"]
    limits = np.array(out["limits"])
    # Plans every period in every phase, never from NaN.
    for phase in ("good", "malformed", "no_odometry", "recovered", "old_stamps"):
        for j in range(n):
            plans = [p for p in out["plans"] if p["uav"] == j and p["phase"] == phase]
            assert len(plans) >= 3, (phase, j, len(plans))
    for j in range(n):
        plans = sorted((p for p in out["plans"] if p["uav"] == j), key=lambda p: p["wall"])
        assert all(p["n_poses"] == h + 1 and p["finite"] for p in plans)
        gaps = np.diff([p["wall"] for p in plans])
        assert 0.5 * period <= float(np.median(gaps)) <= 2.0 * period, gaps
        for c in out["cmds"]:
            if c["uav"] != j:
                continue
            v_min, v_max = limits[j, 2], limits[j, 3]
            assert v_min - 1e-9 <= c["speed"] <= v_max + 1e-9
            w_max = out["gravity"] * math.tan(limits[j, 1]) / v_min
            assert math.isfinite(c["turn_rate"]) and abs(c["turn_rate"]) <= w_max + 1e-9
    diags = out["diags"]
    errors = [d for d in diags if d["level"] == 2]
    # Every kind of malformed message was reported as an ERROR, and only
    # while they were sent (or just after).
    text = " | ".join(d["message"] for d in errors)
    for needle in (
        "odometry position: non-finite",
        "odometry pose covariance: non-finite",
        "odometry twist: non-finite",
        "zero quaternion",
        "unknown frame 'mars'",
        "detection point: non-finite",
        "unknown frame 'camera_optical'",
        f"frame 'uav{n + 5}': UAV index {n + 5} out of range",
        f"uav{n + 3}/odom: UAV index {n + 3} out of range",
        f"target{out['n_targets'] + 4}/detection: target index {out['n_targets'] + 4} out of range",
    ):
        assert needle in text, (needle, text[:2000])
    assert all(d["phase"] in ("malformed", "no_odometry") for d in errors), [
        (d["phase"], d["message"]) for d in errors if d["phase"] not in ("malformed", "no_odometry")
    ]
    assert not any(d["name"].endswith(": planner") and d["level"] == 2 for d in diags)
    # Stale odometry: WARN, and the planner keeps planning (checked above).
    for phase in ("no_odometry", "old_stamps"):
        warns = [d for d in diags if d["phase"] == phase and d["name"].endswith(": inputs") and d["level"] == 1]
        assert any("odometry older than two periods" in d["message"] for d in warns), phase
    # With fresh input again, no WARN about the odometry (the last ones of
    # the phase: the first may still see the gap).
    rec = [d for d in diags if d["phase"] == "recovered" and d["name"].endswith(": inputs")]
    assert rec and "odometry older" not in rec[-1]["message"], rec[-1]
    # Input ages are reported.
    last = [d for d in diags if d["name"].endswith(": inputs")][-1]
    assert {"uav0_odom_age_s", "target0_detection_age_s", "input_age_s"} <= set(last["values"])
    dropped = [int(d["values"]["dropped_messages"]) for d in diags if d["name"].endswith(": messages")]
    # Every malformed message on a subscribed topic is counted (those on a
    # topic beyond the scenario's counts from its discovery on).
    on_topics = sum(v for k, v in out["sent_malformed"].items() if "topic" not in k)
    assert max(dropped) >= on_topics


@pytest.mark.parametrize(
    "args, needle",
    [
        (["uavtrack.ros.planner", "--preset", "nope"], "preset: unknown preset 'nope'"),
        (["uavtrack.ros.planner", "--preset", "paper", "--period", "0"], "--period: must be a positive"),
        (["uavtrack.ros.planner", "--preset", "paper", "--time-limit", "nan"], "--time-limit: must be a positive"),
        (["uavtrack.ros.planner", "--preset", "paper", "--starts", "0"], "starts: must be >= 1"),
        (["uavtrack.ros.sim", "--scenario", "/nonexistent/s.toml"], "cannot read scenario file"),
        (["uavtrack.ros.sim", "--preset", "paper", "--steps", "0"], "--steps: must be >= 1"),
    ],
)
def test_bad_command_line_exits_2(args: List[str], needle: str) -> None:
    p = subprocess.run(
        ["unshare", "-n", "--", sys.executable, "-m", *args], capture_output=True, text=True, timeout=60
    )
    assert p.returncode == 2 and needle in p.stderr, (p.returncode, p.stderr)


def test_message_conversions() -> None:
    from geometry_msgs.msg import PointStamped, Quaternion

    from uavtrack.ros.conversions import (
        Malformed,
        body_to_world,
        detection_to_world,
        quaternion_from_yaw,
        world_to_body,
        yaw_from_quaternion,
    )

    for yaw in (-3.0, -1.0, 0.0, 0.5, 2.0, 3.1):
        assert math.isclose(yaw_from_quaternion(quaternion_from_yaw(yaw)), yaw, abs_tol=1e-12)
    # Not normalised: the same yaw.
    q = quaternion_from_yaw(0.7)
    q2 = Quaternion(x=0.0, y=0.0, z=3.0 * q.z, w=3.0 * q.w)
    assert math.isclose(yaw_from_quaternion(q2), 0.7, abs_tol=1e-12)
    with pytest.raises(Malformed, match="zero quaternion"):
        yaw_from_quaternion(Quaternion(x=0.0, y=0.0, z=0.0, w=0.0))
    state = [10.0, -5.0, 12.0, 0.9]
    p = np.array([3.0, 4.0])
    assert np.allclose(world_to_body(state, body_to_world(state, p)), p)
    assert np.allclose(body_to_world([1.0, 2.0, 10.0, math.pi / 2], [5.0, 0.0]), [1.0, 7.0])
    d = PointStamped()
    d.header.frame_id = "uav1/base_link"
    d.point.x, d.point.y = 1.0, 2.0
    xy, j = detection_to_world(d, ("map",), 2)
    assert j == 1 and np.allclose(xy, [1.0, 2.0])
    d.header.frame_id = "uav2"
    with pytest.raises(Malformed, match="UAV index 2 out of range"):
        detection_to_world(d, ("map",), 2)
    d.header.frame_id = ""
    with pytest.raises(Malformed, match="unknown frame"):
        detection_to_world(d, ("map",), 2)
    d.header.frame_id = "map"
    d.point.y = float("inf")
    with pytest.raises(Malformed, match="non-finite"):
        detection_to_world(d, ("map",), 2)
