"""Command-line pieces shared by the ROS nodes."""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any, Dict, List, Mapping, Sequence, Tuple

from .._api import SOLVERS, Scenario

#: The Fast DDS profile that keeps DDS traffic on the loopback interface.
LOCALHOST_PROFILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "fastdds_localhost.xml")


def localhost_environment(env: Mapping[str, str]) -> Dict[str, str]:
    """``env`` with the pinned localhost-only middleware settings: Fast DDS
    (``RMW_IMPLEMENTATION=rmw_fastrtps_cpp``), its profile
    :data:`LOCALHOST_PROFILE` (UDP on 127.0.0.1 only, no shared memory, no
    multicast) and ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``."""
    out = dict(env)
    out["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    out["FASTDDS_DEFAULT_PROFILES_FILE"] = LOCALHOST_PROFILE
    out["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    out.pop("ROS_STATIC_PEERS", None)
    return out


def add_scenario_args(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--scenario", metavar="FILE", help="scenario TOML file")
    g.add_argument("--preset", metavar="NAME", help="built-in scenario (" + ", ".join(Scenario.presets()) + ")")
    p.add_argument("--horizon", type=int, default=None, metavar="H", help="override the scenario's horizon")
    p.add_argument("--frame", default="map", help="world frame of every message (default: map)")
    p.add_argument(
        "--use-sim-time",
        action="store_true",
        help="run on the /clock topic (ROS parameter use_sim_time), as with uavtrack_sim",
    )


def add_solver_args(p: argparse.ArgumentParser) -> None:
    """The planner options of the command-line tool's ``plan``."""
    p.add_argument("--solver", default="multistart", choices=list(SOLVERS) + ["global"])
    p.add_argument("--starts", type=int, default=10)
    p.add_argument("--seed", type=int, default=1, help="master seed of the solver")
    p.add_argument("--algorithm", default="pqn", choices=["pqn", "panoc", "box"])
    p.add_argument("--k", type=int, default=10)
    p.add_argument("--weight", type=float, default=0.5)
    p.add_argument("--node-budget", type=int, default=None)
    p.add_argument("--tree-method", default="bnb", choices=["bnb", "best-first", "enumerate"])
    p.add_argument("--hybrid-leaves", dest="leaves", type=int, default=5)
    p.add_argument("--gap", type=float, default=None)
    p.add_argument("--threads", type=int, default=None)
    p.add_argument(
        "--time-limit",
        type=float,
        default=None,
        metavar="SECONDS",
        help="wall-clock deadline of every planning call (default: half the period)",
    )


def solver_options(a: argparse.Namespace) -> Dict[str, Any]:
    return dict(
        solver=a.solver,
        starts=a.starts,
        seed=a.seed,
        algorithm=a.algorithm,
        k=a.k,
        weight=a.weight,
        node_budget=a.node_budget,
        tree_method=a.tree_method,
        leaves=a.leaves,
        gap=a.gap,
        threads=a.threads,
    )


def load_scenario(a: argparse.Namespace) -> Scenario:
    sc = Scenario.load(a.scenario) if a.scenario else Scenario.preset(a.preset)
    if a.horizon is not None:
        sc = sc.with_horizon(a.horizon)
    return sc


def split_ros_args(argv: Sequence[str]) -> Tuple[List[str], List[str]]:
    """``(own arguments, ROS arguments)`` of a command line: everything
    from ``--ros-args`` on is for rclpy."""
    argv = list(argv)
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        return argv[:i], argv[i:]
    return argv, []


def fail(msg: str) -> None:
    """Bad input: the message on stderr, exit status 2."""
    print(f"error: {msg}", file=sys.stderr)
    raise SystemExit(2)
