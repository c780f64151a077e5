"""uavtrack in Stone Soup's sensor management.

Importing this module needs Stone Soup (``pip install stonesoup``). It
provides:

- :class:`FixedWingMovable`, an actionable movement controller with
  uavtrack's fixed-wing kinematics (speed clamp, coordinated turn); its
  actionable properties are the acceleration ``accel`` (m/s²) and the bank
  angle ``bank_deg`` (degrees), each with a
  :class:`~stonesoup.sensormanager.action.RealNumberActionGenerator`
  (:class:`AccelActionGenerator`, :class:`BankActionGenerator`) bounded by
  the scenario's limits;
- :class:`RangeDependentPositionSensor`, the position sensor of uavtrack's
  model (range/bearing error ellipse growing with slant range);
- :class:`NboSensorManager`, a
  :class:`~stonesoup.sensormanager.SensorManager` whose
  :meth:`~NboSensorManager.choose_actions` reads the tracks that exist at
  the call (each with its own constant-velocity transition model) and the
  platforms (in the order given: UAV ``j`` is platform ``j``), plans over
  the horizon with any uavtrack solver, and returns the first step's
  actions of every platform in Stone Soup's ``[{actionable: [actions]}]``
  shape (with ``return_reward=True`` also ``-J``);
- :class:`NboRewardFunction`, a Stone Soup
  :class:`~stonesoup.sensormanager.reward.RewardFunction` whose reward of a
  configuration is ``-J`` (uavtrack's objective), for Stone Soup's
  ``BruteForceSensorManager``;
- :func:`make_platform`, a Stone Soup platform for UAV ``j`` of a scenario
  (with its wind), :func:`make_obstacles`, Stone Soup ``Obstacle``
  platforms for its occluding discs, and :func:`build_problem`, the
  planning problem of platforms and tracks (the exact mapping is in the
  docs of ``uavtrack.stonesoup._manager``).

``python -m uavtrack.stonesoup.compare --json`` compares the manager with
Stone Soup's own ``BruteForceSensorManager``.

State conventions: Stone Soup's target state is ``[x, vx, y, vy]``
(``CombinedLinearGaussianTransitionModel`` of two ``ConstantVelocity``,
whose noise is exactly uavtrack's nearly-constant-velocity ``Q`` with
``q = noise_diff_coeff``); uavtrack's is ``[x, y, vx, vy]``. The movable's
state vector is ``[x, y, speed, heading]`` (m, m/s, rad), position
mapping ``(0, 1)``.
"""

from __future__ import annotations

from ._movable import (
    AccelActionGenerator,
    BankActionGenerator,
    ControlAction,
    FixedWingMovable,
)
from ._sensor import RangeDependentPositionSensor
from ._manager import (
    NboRewardFunction,
    NboSensorManager,
    build_problem,
    make_obstacles,
    make_platform,
)

__all__ = [
    "AccelActionGenerator",
    "BankActionGenerator",
    "ControlAction",
    "FixedWingMovable",
    "NboRewardFunction",
    "NboSensorManager",
    "RangeDependentPositionSensor",
    "build_problem",
    "make_obstacles",
    "make_platform",
]
