"""A fixed-wing movement controller whose actions are acceleration and bank.

Kinematics (uavtrack's model, one step of length ``T``)::

    x'     = x + (V cos(theta) + wind_x) T
    y'     = y + (V sin(theta) + wind_y) T
    theta' = theta + g T tan(phi) / V
    V'     = clamp(V + a T, speed_min, speed_max)

with the control ``(a, phi)`` held over the step.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Iterator, Optional, Set

import numpy as np
from stonesoup.base import Property
from stonesoup.movable import Movable
from stonesoup.sensormanager.action import Action, ActionableProperty, RealNumberActionGenerator
from stonesoup.types.array import StateVector
from stonesoup.types.state import State

_EPS = 1e-9


class ControlAction(Action):
    """Hold a control value (acceleration in m/s² or bank in degrees) until
    :attr:`end_time`."""

    def act(self, current_time: Any, timestamp: Any, init_value: Any, **kwargs: Any) -> float:
        """The control value during the action (it is held, not ramped)."""
        return float(self.target_value)


class _ControlGenerator(RealNumberActionGenerator):
    """Actions that set one control of a :class:`FixedWingMovable` to a
    value in ``[-limit, limit]``. Iterating yields the discrete ``levels``
    (for search-based sensor managers); :meth:`action_from_value` gives the
    action of any value within the bounds (for the NBO manager)."""

    limit: float = Property(doc="Bound on the control's magnitude.")
    levels: Optional[Sequence[float]] = Property(
        default=None, doc="Discrete values yielded by iteration; default (-limit, 0, limit).")

    @property
    def initial_value(self) -> float:
        """The control's current value."""
        return float(self.current_value)

    @property
    def min(self) -> float:
        """Lower bound, ``-limit``."""
        return -float(self.limit)

    @property
    def max(self) -> float:
        """Upper bound, ``limit``."""
        return float(self.limit)

    @property
    def default_action(self) -> ControlAction:
        """Keep the current value."""
        return ControlAction(generator=self, end_time=self.end_time,
                             target_value=float(self.current_value))

    def _levels(self) -> Sequence[float]:
        if self.levels is not None:
            return [float(v) for v in self.levels]
        if self.limit > 0:
            return [-float(self.limit), 0.0, float(self.limit)]
        return [0.0]

    def __contains__(self, item: Any) -> bool:
        """Whether an action or a value lies within the bounds."""
        value = item.target_value if isinstance(item, ControlAction) else item
        try:
            v = float(value)
        except (TypeError, ValueError):
            return False
        return math.isfinite(v) and abs(v) <= float(self.limit) * (1 + _EPS) + _EPS

    def __iter__(self) -> Iterator[ControlAction]:
        """One action per discrete level."""
        for v in self._levels():
            yield ControlAction(generator=self, end_time=self.end_time, target_value=v)

    def action_from_value(self, value: Any) -> Optional[ControlAction]:
        """The action that sets the control to ``value`` (clipped to the
        bounds by at most a rounding error), or ``None`` outside them."""
        if value not in self:
            return None
        v = float(np.clip(float(value), self.min, self.max))
        return ControlAction(generator=self, end_time=self.end_time, target_value=v)


class AccelActionGenerator(_ControlGenerator):
    """Acceleration actions (m/s²) within ``[-accel_max, accel_max]``."""


class BankActionGenerator(_ControlGenerator):
    """Bank-angle actions (degrees) within ``[-bank_max_deg, bank_max_deg]``."""


class FixedWingMovable(Movable):
    """An actionable fixed-wing UAV with uavtrack's kinematics.

    State vector ``[x, y, speed, heading]`` (m, m/s, rad counter-clockwise
    from +x), position mapping ``(0, 1)``; it flies at :attr:`altitude`.
    Its actionable properties :attr:`accel` and :attr:`bank_deg` are set by
    :class:`ControlAction` s from :class:`AccelActionGenerator` and
    :class:`BankActionGenerator`, and held over each step of :meth:`move`.
    """

    accel: float = ActionableProperty(
        generator_cls=AccelActionGenerator,
        generator_kwargs_mapping={"limit": "accel_max", "levels": "accel_levels"},
        default=0.0,
        doc="Along-track acceleration (m/s²) applied by the next move.")
    bank_deg: float = ActionableProperty(
        generator_cls=BankActionGenerator,
        generator_kwargs_mapping={"limit": "bank_max_deg", "levels": "bank_levels_deg"},
        default=0.0,
        doc="Bank angle (degrees) applied by the next move.")
    accel_max: float = Property(default=5.0, doc="Bound on |accel| (m/s²).")
    bank_max_deg: float = Property(default=5.0, doc="Bound on |bank| (degrees), < 90.")
    speed_min: float = Property(default=5.0, doc="Minimum speed (m/s), > 0.")
    speed_max: float = Property(default=15.0, doc="Maximum speed (m/s).")
    altitude: float = Property(default=50.0, doc="Flight altitude (m), used by the sensor.")
    gravity: float = Property(default=9.81, doc="Gravity (m/s²).")
    wind_x: float = Property(default=0.0, doc="Constant wind, east component (m/s).")
    wind_y: float = Property(default=0.0, doc="Constant wind, north component (m/s).")
    accel_levels: Optional[Sequence[float]] = Property(
        default=None, doc="Acceleration levels yielded by iterating its generator.")
    bank_levels_deg: Optional[Sequence[float]] = Property(
        default=None, doc="Bank levels (degrees) yielded by iterating its generator.")

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("position_mapping", (0, 1))
        super().__init__(*args, **kwargs)

    def validate_timestamp(self) -> bool:
        """Always valid: the time is that of the last state."""
        return True

    @property
    def speed(self) -> float:
        """Current speed (m/s)."""
        return float(self.state_vector[2, 0])

    @property
    def heading(self) -> float:
        """Current heading (rad, counter-clockwise from +x)."""
        return float(self.state_vector[3, 0])

    @property
    def velocity(self) -> StateVector:
        """Ground velocity ``[V cos(heading) + wind_x, V sin(heading) +
        wind_y]`` (m/s)."""
        v, th = self.speed, self.heading
        return StateVector([v * math.cos(th) + float(self.wind_x),
                            v * math.sin(th) + float(self.wind_y)])

    @property
    def orientation(self) -> StateVector:
        """``[roll, pitch, yaw] = [0, 0, heading]`` (rad)."""
        return StateVector([0.0, 0.0, self.heading])

    @property
    def is_moving(self) -> bool:
        """A fixed-wing UAV always moves (speed >= speed_min > 0)."""
        return True

    def _set_position(self, value: StateVector) -> None:
        raise AttributeError("the position of a FixedWingMovable changes only by moving")

    def _get_rotated_offset(self, offset: StateVector) -> StateVector:
        # Sensors are mounted at the reference point; no rotation needed.
        return offset

    def actions(self, timestamp: Any, start_timestamp: Any = None) -> Set[Any]:
        """One generator per actionable property (acceleration, bank),
        valid from ``start_timestamp`` (default: the current time) to
        ``timestamp``."""
        if start_timestamp is None:
            start_timestamp = self.states[-1].timestamp
        gens = set()
        for name, prop in self._actionable_properties.items():
            gens.add(prop.generator_cls(
                owner=self, attribute=name, start_time=start_timestamp, end_time=timestamp,
                **{k: getattr(self, v) for k, v in prop.generator_kwargs_mapping.items()}))
        return gens

    def add_actions(self, actions: Sequence[Action]) -> bool:
        """Schedule actions (at most one per control) for the next move."""
        for a in actions:
            self.scheduled_actions[a.generator.attribute] = a
        return True

    def act(self, timestamp: Any, **kwargs: Any) -> None:
        """Apply the scheduled controls (or keep the current ones) and move
        to ``timestamp``."""
        now = self.states[-1].timestamp
        for name in self._actionable_properties:
            a = self.scheduled_actions.pop(name, None)
            if a is not None:
                setattr(self, name, a.act(now, timestamp, getattr(self, name)))
        self.move(timestamp)

    def move(self, timestamp: Any, noise: bool = False, **kwargs: Any) -> None:
        """One step of the kinematics from the current time to
        ``timestamp`` with the current :attr:`accel` and :attr:`bank_deg`."""
        last = self.states[-1]
        if last.timestamp is None:
            last.timestamp = timestamp
            return
        t = (timestamp - last.timestamp).total_seconds()
        x, y, v, th = (float(c) for c in np.asarray(last.state_vector).ravel()[:4])
        if t > 0:
            a = float(np.clip(self.accel, -self.accel_max, self.accel_max))
            phi = math.radians(float(np.clip(self.bank_deg, -self.bank_max_deg,
                                             self.bank_max_deg)))
            x, y, th, v = (
                x + (v * math.cos(th) + float(self.wind_x)) * t,
                y + (v * math.sin(th) + float(self.wind_y)) * t,
                th + self.gravity * t * math.tan(phi) / v,
                min(max(v + a * t, self.speed_min), self.speed_max),
            )
        self.states.append(State(StateVector([x, y, v, th]), timestamp=timestamp))
