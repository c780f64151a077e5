"""Starts ``uavtrack_planner`` and ``uavtrack_sim`` together (a launch
without ROS's launch tools): one scenario, the planner on simulated time,
the pinned localhost-only middleware settings
(:func:`uavtrack.ros.localhost_environment`) unless ``--any-network``.

    python -m uavtrack.ros.launch --preset paper --steps 60 [--out run.json] \
        [-- planner options, e.g. --solver local]

Prints the simulator's result line and exits with its status; the planner
is stopped at the end.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
from typing import List, Optional, Sequence

from . import _common


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    extra: List[str] = []
    if "--" in args:
        i = args.index("--")
        args, extra = args[:i], args[i + 1 :]
    p = argparse.ArgumentParser(prog="python -m uavtrack.ros.launch", description=__doc__.split("\n\n")[0])
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--scenario", metavar="FILE")
    g.add_argument("--preset", metavar="NAME")
    p.add_argument("--steps", type=int, default=60)
    p.add_argument("--seed", type=int, default=0, help="seed of the simulated truth")
    p.add_argument("--out", metavar="FILE")
    p.add_argument("--any-network", action="store_true", help="keep the environment's middleware settings")
    a = p.parse_args(args)
    src = ["--scenario", a.scenario] if a.scenario else ["--preset", a.preset]
    env = dict(os.environ) if a.any_network else _common.localhost_environment(os.environ)
    py = sys.executable
    planner = subprocess.Popen([py, "-m", "uavtrack.ros.planner", *src, "--use-sim-time", *extra], env=env)
    try:
        sim_cmd = [py, "-m", "uavtrack.ros.sim", *src, "--steps", str(a.steps), "--seed", str(a.seed)]
        if a.out:
            sim_cmd += ["--out", a.out]
        return subprocess.call(sim_cmd, env=env)
    finally:
        planner.send_signal(signal.SIGINT)
        try:
            planner.wait(timeout=10)
        except subprocess.TimeoutExpired:
            planner.kill()
            planner.wait()


if __name__ == "__main__":
    sys.exit(main())
