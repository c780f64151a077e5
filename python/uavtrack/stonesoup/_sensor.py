"""uavtrack's range-dependent position sensor as a Stone Soup sensor.

It measures every target's ground position, ``z = G x + w``, ``w ~ N(0,
R)``, with (uavtrack's model, section 2)::

    d     = p - (x_uav, y_uav)           ground offset UAV -> target
    rho^2 = |d|^2 + h^2                  slant range squared
    sa    = floor + range_noise   * rho  (along the line of sight)
    sc    = floor + bearing_noise * rho  (across it)
    R     = sc^2 I + (sa^2 - sc^2) d d^T / rho^2

A target hidden behind one of the sensor's :attr:`obstacles` (Stone Soup
:class:`~stonesoup.platform.Obstacle` platforms: the ground segment from
the UAV to the target crosses the obstacle's polygon) gives no detection,
as an occluding disc does in uavtrack (spec §9).

The footprint and detection of spec §10, with Stone Soup's names and
units: a target is detectable when its ground range ``|d|`` is at most
:attr:`max_range` (m) and the angle of ``d`` from the sensor's axis lies
within ``+-fov_angle / 2`` (radians, the full width as in Stone Soup's
radars); the axis is the platform's heading turned by the yaw of the
sensor's ``rotation_offset`` (Stone Soup's mounting rotation; uavtrack's
``fov_center_deg``). A detectable target is detected with probability
:attr:`detection_probability` (drawn from :attr:`rng`; with 1, the
default, no draw is made, so the noise stream is the same as without).
"""

from __future__ import annotations

from collections.abc import Sequence
import math
from typing import Any, Iterable, Set, Union

import numpy as np
from stonesoup.base import Property
from stonesoup.models.measurement.linear import LinearGaussian
from stonesoup.sensor.sensor import Sensor
from stonesoup.types.array import CovarianceMatrix, StateVector
from stonesoup.types.detection import TrueDetection


class RangeDependentPositionSensor(Sensor):
    """Measures target positions with a covariance that grows with slant
    range (uavtrack's sensor model). Each detection carries a
    :class:`~stonesoup.models.measurement.linear.LinearGaussian` model with
    the ``R`` of its geometry, so a Kalman updater built with
    ``measurement_model=None`` uses the right noise."""

    ndim_state: int = Property(default=4, doc="Dimension of the target state.")
    mapping: Sequence[int] = Property(default=(0, 2), doc="Target position in its state.")
    range_noise: float = Property(default=0.1, doc="Along-range noise per metre of range.")
    bearing_noise: float = Property(default=0.0314, doc="Cross-range noise per metre.")
    floor: float = Property(default=1.0, doc="Standard deviation floor (m).")
    rng: Any = Property(default=None,
                        doc="numpy Generator of the measurement noise (default: a new one).")
    obstacles: Any = Property(
        default=None,
        doc="Stone Soup Obstacle platforms that block the line of sight (default: none).")
    max_range: float = Property(
        default=math.inf, doc="Largest ground range of a detection (m; default unlimited).")
    fov_angle: float = Property(
        default=2 * math.pi,
        doc="Full width of the angular footprint about the sensor's axis (radians, in "
            "(0, 2 pi]; default 2 pi: every direction).")
    detection_probability: float = Property(
        default=1.0, doc="Probability of detecting a target inside the footprint, in (0, 1].")

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if self.rng is None:
            self.rng = np.random.default_rng()

    @property
    def measurement_model(self) -> LinearGaussian:
        """The model at the default geometry (UAV above the target)."""
        return LinearGaussian(ndim_state=self.ndim_state, mapping=self.mapping,
                              noise_covar=CovarianceMatrix(self.covariance(np.zeros(2))))

    def _altitude(self) -> float:
        return float(getattr(self.movement_controller, "altitude", 0.0))

    def covariance(self, offset: np.ndarray) -> np.ndarray:
        """``R`` for a ground offset UAV -> target (m)."""
        d = np.asarray(offset, dtype=float).ravel()[:2]
        h = self._altitude()
        rho2 = float(d @ d) + h * h
        rho = np.sqrt(rho2)
        sa = self.floor + self.range_noise * rho
        sc = self.floor + self.bearing_noise * rho
        r = sc * sc * np.eye(2)
        if rho2 > 0:
            r = r + (sa * sa - sc * sc) * np.outer(d, d) / rho2
        return np.asarray(r, dtype=float)

    def axis(self) -> float:
        """Direction of the footprint's axis (rad, counter-clockwise from
        +x): the platform's heading plus the yaw of ``rotation_offset``."""
        heading = float(np.asarray(self.movement_controller.orientation, dtype=float).ravel()[2])
        return heading + self.fov_center()

    def fov_center(self) -> float:
        """Yaw of the sensor's ``rotation_offset`` (rad): the footprint's
        axis relative to the heading."""
        if self.rotation_offset is None:
            return 0.0
        return float(np.asarray(self.rotation_offset, dtype=float).ravel()[2])

    def covers(self, target_xy: np.ndarray) -> bool:
        """Whether ``target_xy`` lies in the footprint (range and angle) and
        in sight."""
        uav = np.asarray(self.movement_controller.position, dtype=float).ravel()[:2]
        d = np.asarray(target_xy, dtype=float).ravel()[:2] - uav
        if math.hypot(d[0], d[1]) > self.max_range:
            return False
        if self.fov_angle < 2 * math.pi:
            # The bearing of d in the frame of the axis, in (-pi, pi] (a
            # target directly below is at bearing 0), as uavtrack's core.
            sn, cs = math.sin(self.axis()), math.cos(self.axis())
            rel = math.atan2(cs * d[1] - sn * d[0], cs * d[0] + sn * d[1])
            if abs(rel) > self.fov_angle / 2:
                return False
        return self.sees(target_xy)

    def sees(self, target_xy: np.ndarray) -> bool:
        """Whether the ground segment from the UAV to ``target_xy`` misses
        every obstacle polygon (and neither end lies inside one)."""
        if not self.obstacles:
            return True
        a = np.asarray(self.movement_controller.position, dtype=float).ravel()[:2]
        b = np.asarray(target_xy, dtype=float).ravel()[:2]
        for obs in self.obstacles:
            v = np.asarray(obs.vertices, dtype=float)[:2]
            if _segment_hits_polygon(a, b, v):
                return False
        return True

    def measure(self, ground_truths: Iterable[Any], noise: Union[np.ndarray, bool] = True,
                **kwargs: Any) -> Set[Any]:
        """One detection per ground truth in the footprint, in the order
        given (so a list gives reproducible noise draws), each kept with
        probability :attr:`detection_probability`."""
        uav = np.asarray(self.movement_controller.position, dtype=float).ravel()[:2]
        out = set()
        for truth in ground_truths:
            p = np.asarray(truth.state_vector, dtype=float).ravel()[list(self.mapping)]
            if not self.covers(p):
                continue
            if self.detection_probability < 1.0 and \
                    self.rng.random() >= self.detection_probability:
                continue
            r = self.covariance(p - uav)
            model = LinearGaussian(ndim_state=self.ndim_state, mapping=self.mapping,
                                   noise_covar=CovarianceMatrix(r))
            if isinstance(noise, np.ndarray):
                w = np.asarray(noise, dtype=float).ravel()[:2]
            elif noise:
                w = np.linalg.cholesky(r) @ self.rng.standard_normal(2)
            else:
                w = np.zeros(2)
            out.add(TrueDetection(state_vector=StateVector(p + w), timestamp=truth.timestamp,
                                  measurement_model=model, groundtruth_path=truth))
        return out



def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def _segments_cross(p1: np.ndarray, p2: np.ndarray, q1: np.ndarray, q2: np.ndarray) -> bool:
    d1, d2 = _cross(q1, q2, p1), _cross(q1, q2, p2)
    d3, d4 = _cross(p1, p2, q1), _cross(p1, p2, q2)
    return (d1 > 0) != (d2 > 0) and (d3 > 0) != (d4 > 0)


def _inside(p: np.ndarray, poly: np.ndarray) -> bool:
    n = poly.shape[1]
    inside = False
    for i in range(n):
        a, b = poly[:, i], poly[:, (i + 1) % n]
        if (a[1] > p[1]) != (b[1] > p[1]):
            x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
            if p[0] < x:
                inside = not inside
    return inside


def _segment_hits_polygon(a: np.ndarray, b: np.ndarray, poly: np.ndarray) -> bool:
    """Whether segment ``[a, b]`` meets the polygon with vertices ``poly``
    (2 x n, in order)."""
    n = poly.shape[1]
    for i in range(n):
        if _segments_cross(a, b, poly[:, i], poly[:, (i + 1) % n]):
            return True
    return _inside(a, poly) or _inside(b, poly)
