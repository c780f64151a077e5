"""The ``tracks`` marker array of the planner node.

Namespaces (marker ids are the target, obstacle or UAV index):

* ``track``: a sphere at each track's estimated position;
* ``covariance``: a flat cylinder, the 2-sigma ellipse of the track's
  position covariance (``scale.x``, ``scale.y`` its full axes, the pose's
  yaw its orientation);
* ``obstacle``: a cylinder per disc of the scenario (red: no-fly, grey:
  occludes only);
* ``footprint``: a line strip, the outline of each UAV's sensor footprint
  where the scenario limits its range or field of view (§10).
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from .conversions import quaternion_from_yaw
from .model import ScenarioModel, Track, position_ellipse


def _marker(header: Any, ns: str, mid: int, kind: int, color: Sequence[float]) -> Marker:
    m = Marker()
    m.header = header
    m.ns = ns
    m.id = mid
    m.type = kind
    m.action = Marker.ADD
    m.color = ColorRGBA(r=color[0], g=color[1], b=color[2], a=color[3])
    m.pose.orientation.w = 1.0
    return m


def track_markers(
    model: ScenarioModel, tracks: Sequence[Track], uav_states: np.ndarray, header: Any
) -> MarkerArray:
    """Markers of the tracks, their covariance ellipses, the obstacles and
    the footprints (see the module documentation)."""
    arr = MarkerArray()
    for i, tr in enumerate(tracks):
        m = _marker(header, "track", i, Marker.SPHERE, (0.1, 0.4, 1.0, 1.0))
        m.pose.position.x, m.pose.position.y = float(tr.mean[0]), float(tr.mean[1])
        m.scale.x = m.scale.y = m.scale.z = 4.0
        arr.markers.append(m)
        a, b, ang = position_ellipse(tr.cov, 2.0)
        e = _marker(header, "covariance", i, Marker.CYLINDER, (0.1, 0.4, 1.0, 0.3))
        e.pose.position.x, e.pose.position.y = float(tr.mean[0]), float(tr.mean[1])
        e.pose.orientation = quaternion_from_yaw(ang)
        e.scale.x, e.scale.y, e.scale.z = max(2.0 * a, 1e-3), max(2.0 * b, 1e-3), 0.2
        arr.markers.append(e)
    for k, o in enumerate(model.obstacles):
        color = (0.9, 0.1, 0.1, 0.5) if o.no_fly else (0.5, 0.5, 0.5, 0.5)
        m = _marker(header, "obstacle", k, Marker.CYLINDER, color)
        m.pose.position.x, m.pose.position.y, m.pose.position.z = o.x, o.y, 5.0
        m.scale.x = m.scale.y = 2.0 * o.radius
        m.scale.z = 10.0
        arr.markers.append(m)
    for j, lim in enumerate(model.sensor_limits):
        if math.isinf(lim.max_range) and lim.fov >= 2.0 * math.pi:
            continue
        x, y, th = (float(v) for v in (uav_states[j, 0], uav_states[j, 1], uav_states[j, 3]))
        r = lim.max_range if math.isfinite(lim.max_range) else 1000.0
        m = _marker(header, "footprint", j, Marker.LINE_STRIP, (0.1, 0.8, 0.2, 0.8))
        m.scale.x = 0.5
        full = lim.fov >= 2.0 * math.pi
        n = 48
        a0 = th + lim.fov_center - lim.fov / 2.0
        pts = [] if full else [Point(x=x, y=y, z=0.0)]
        for s in range(n + 1):
            a = a0 + lim.fov * s / n
            pts.append(Point(x=x + r * math.cos(a), y=y + r * math.sin(a), z=0.0))
        if not full:
            pts.append(Point(x=x, y=y, z=0.0))
        m.points = pts
        arr.markers.append(m)
    return arr
