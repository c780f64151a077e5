"""uavtrack's range-dependent position sensor as a Stone Soup sensor.

It measures every target's ground position, ``z = G x + w``, ``w ~ N(0,
R)``, with (uavtrack's model, section 2)::

    d     = p - (x_uav, y_uav)           ground offset UAV -> target
    rho^2 = |d|^2 + h^2                  slant range squared
    sa    = floor + range_noise   * rho  (along the line of sight)
    sc    = floor + bearing_noise * rho  (across it)
    R     = sc^2 I + (sa^2 - sc^2) d d^T / rho^2
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Iterable, Union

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
        return r

    def measure(self, ground_truths: Iterable[Any], noise: Union[np.ndarray, bool] = True,
                **kwargs: Any) -> set:
        """One detection per ground truth, in the order given (so a list
        gives reproducible noise draws)."""
        uav = np.asarray(self.movement_controller.position, dtype=float).ravel()[:2]
        out = set()
        for truth in ground_truths:
            p = np.asarray(truth.state_vector, dtype=float).ravel()[list(self.mapping)]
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

