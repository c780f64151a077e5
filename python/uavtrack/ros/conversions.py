"""Conversions between ROS 2 messages and uavtrack's numbers.

Message checks raise :class:`Malformed` with a sentence naming the problem
(a non-finite number, an unknown frame, a UAV index out of range); the
nodes drop such a message and report it as a diagnostic ERROR.
"""

from __future__ import annotations

import math
import re
from typing import Any, Iterable, Optional, Sequence, Tuple

import numpy as np

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, PointStamped, Pose, PoseStamped, Quaternion, TwistStamped
from nav_msgs.msg import Odometry, Path

#: A 1-D array or sequence of floats.
Vector = Any

__all__ = [
    "Malformed",
    "detection_to_world",
    "odometry_to_state",
    "plan_to_path",
    "quaternion_from_yaw",
    "stamp_ns",
    "state_to_odometry",
    "time_msg",
    "uav_frame_index",
    "yaw_from_quaternion",
]

#: Frame names taken for the world frame besides the node's own.
WORLD_FRAMES: Tuple[str, ...] = ("map", "world", "odom")

_UAV_FRAME = re.compile(r"^/?uav(\d+)(/.*)?$")


class Malformed(ValueError):
    """A message that the nodes drop (non-finite number, unknown frame, UAV
    index out of range)."""


def stamp_ns(t: Time) -> int:
    """A ``builtin_interfaces/Time`` in integer nanoseconds."""
    return int(t.sec) * 1_000_000_000 + int(t.nanosec)


def time_msg(ns: int) -> Time:
    """Integer nanoseconds as a ``builtin_interfaces/Time``."""
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def yaw_from_quaternion(q: Quaternion) -> float:
    """The yaw (rad, counter-clockwise from +x) of an orientation; raises
    :class:`Malformed` for a non-finite or zero quaternion."""
    x, y, z, w = float(q.x), float(q.y), float(q.z), float(q.w)
    if not all(math.isfinite(v) for v in (x, y, z, w)):
        raise Malformed("orientation: non-finite quaternion")
    n = x * x + y * y + z * z + w * w
    if n < 1e-12:
        raise Malformed("orientation: zero quaternion")
    # Scale-invariant form: a quaternion need not be normalised.
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


def quaternion_from_yaw(yaw: float) -> Quaternion:
    """The orientation of a level UAV with heading ``yaw`` (rad)."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def uav_frame_index(frame: str) -> Optional[int]:
    """The UAV index of a frame named ``uav{j}`` or ``uav{j}/...`` (e.g.
    ``uav1/base_link``), else None."""
    m = _UAV_FRAME.match(frame)
    return int(m.group(1)) if m else None


def _finite(name: str, values: Iterable[float]) -> None:
    for v in values:
        if not math.isfinite(float(v)):
            raise Malformed(f"{name}: non-finite number")


def odometry_to_state(msg: Odometry, world_frames: Sequence[str]) -> np.ndarray:
    """``[x, y, speed, heading]`` of an odometry message in the world
    frame: position x, y; heading the orientation's yaw; speed
    ``twist.twist.linear.x``. Raises :class:`Malformed`."""
    if msg.header.frame_id.lstrip("/") not in world_frames:
        raise Malformed(
            f"odometry: unknown frame '{msg.header.frame_id}' (expected one of {', '.join(world_frames)})"
        )
    p = msg.pose.pose.position
    _finite("odometry position", (p.x, p.y, p.z))
    yaw = yaw_from_quaternion(msg.pose.pose.orientation)
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    _finite("odometry twist", (v.x, v.y, v.z, w.x, w.y, w.z))
    _finite("odometry pose covariance", msg.pose.covariance)
    _finite("odometry twist covariance", msg.twist.covariance)
    return np.array([float(p.x), float(p.y), float(v.x), yaw])


def detection_to_world(
    msg: PointStamped,
    world_frames: Sequence[str],
    n_uavs: int,
) -> Tuple[np.ndarray, Optional[int]]:
    """A detection's point and the frame it is expressed in: ``(xy, None)``
    for the world frame, ``(xy, j)`` for UAV ``j``'s body frame (``uav{j}``
    or ``uav{j}/...``: x forward, y left, from the UAV's position). Raises
    :class:`Malformed` for a non-finite number, an unknown frame or a UAV
    index out of range."""
    p = msg.point
    _finite("detection point", (p.x, p.y, p.z))
    frame = msg.header.frame_id
    if frame.lstrip("/") in world_frames:
        return np.array([float(p.x), float(p.y)]), None
    j = uav_frame_index(frame)
    if j is None:
        raise Malformed(
            f"detection: unknown frame '{frame}' (expected one of {', '.join(world_frames)} or uav<j>)"
        )
    if j >= n_uavs:
        raise Malformed(f"detection: frame '{frame}': UAV index {j} out of range (the scenario has {n_uavs})")
    return np.array([float(p.x), float(p.y)]), j


def body_to_world(state: Vector, xy: Vector) -> np.ndarray:
    """A point of a UAV's body frame (x forward, y left) in the world frame."""
    c, s = math.cos(float(state[3])), math.sin(float(state[3]))
    return np.array([state[0] + c * xy[0] - s * xy[1], state[1] + s * xy[0] + c * xy[1]])


def world_to_body(state: Vector, xy: Vector) -> np.ndarray:
    """A world point in a UAV's body frame (inverse of :func:`body_to_world`)."""
    c, s = math.cos(float(state[3])), math.sin(float(state[3]))
    dx, dy = xy[0] - state[0], xy[1] - state[1]
    return np.array([c * dx + s * dy, -s * dx + c * dy])


def state_to_odometry(
    state: Vector, altitude: float, stamp: int, frame: str, child: str
) -> Odometry:
    """An odometry message of a UAV state ``[x, y, speed, heading]``."""
    m = Odometry()
    m.header.stamp = time_msg(stamp)
    m.header.frame_id = frame
    m.child_frame_id = child
    m.pose.pose.position = Point(x=float(state[0]), y=float(state[1]), z=float(altitude))
    m.pose.pose.orientation = quaternion_from_yaw(float(state[3]))
    m.twist.twist.linear.x = float(state[2])
    return m


def plan_to_path(states: np.ndarray, altitude: float, stamp: int, dt: float, frame: str) -> Path:
    """A ``nav_msgs/Path`` of one UAV's predicted states ``(H + 1, 4)``,
    the pose of step k stamped ``stamp + k dt``."""
    path = Path()
    path.header.stamp = time_msg(stamp)
    path.header.frame_id = frame
    for k, s in enumerate(states):
        ps = PoseStamped()
        ps.header.stamp = time_msg(stamp + int(round(k * dt * 1e9)))
        ps.header.frame_id = frame
        ps.pose = Pose(
            position=Point(x=float(s[0]), y=float(s[1]), z=float(altitude)),
            orientation=quaternion_from_yaw(float(s[3])),
        )
        path.poses.append(ps)
    return path


def command(speed: float, turn_rate: float, stamp: int, frame: str) -> TwistStamped:
    """A ``geometry_msgs/TwistStamped`` command: ``linear.x`` the speed
    after the step, ``angular.z`` the turn rate (rad/s)."""
    m = TwistStamped()
    m.header.stamp = time_msg(stamp)
    m.header.frame_id = frame
    m.twist.linear.x = float(speed)
    m.twist.angular.z = float(turn_rate)
    return m
