"""ROS 2 nodes of uavtrack: the planner node ``uavtrack_planner`` and the
closed-loop simulator ``uavtrack_sim``.

    python -m uavtrack.ros.planner --preset paper --use-sim-time
    python -m uavtrack.ros.sim --preset paper --steps 60
    python -m uavtrack.ros.launch --preset paper --steps 60   # both at once

They need ROS 2's Python client library and messages (``pip install
'uavtrack[ros]'``: ``ros-rclpy`` and the message packages from PyPI, with
the Fast DDS middleware). :mod:`uavtrack.ros.planner` and
:mod:`uavtrack.ros.sim` document the topics. Importing this package does
not import ``rclpy``; :func:`localhost_environment` gives the pinned
localhost-only middleware settings (:data:`LOCALHOST_PROFILE`).
"""

from ._common import LOCALHOST_PROFILE, localhost_environment

__all__ = ["LOCALHOST_PROFILE", "localhost_environment"]
