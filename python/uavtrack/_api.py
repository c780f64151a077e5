"""The public API: scenarios, planning, evaluation, closed loop, Monte Carlo.

Every function converts its inputs into owned values, releases the GIL for
the whole computation (two Python threads planning at once run in
parallel) and can be interrupted with Ctrl-C (``KeyboardInterrupt``).
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import os
from typing import (
    Any,
    Dict,
    Iterable,
    Iterator,
    List,
    Literal,
    Mapping,
    Optional,
    Sequence,
    Tuple,
    Union,
)

import numpy as np

from . import _uavtrack as _native
from ._errors import InputError

__all__ = [
    "SOLVERS",
    "AlgorithmName",
    "EvalResult",
    "PlanResult",
    "Scenario",
    "SimResult",
    "SolverName",
    "TreeMethodName",
    "evaluate",
    "montecarlo",
    "plan",
    "run_seed",
    "simulate",
    "sweep",
]

#: A solver name (the command-line tool's ``--solver``).
SolverName = Literal[
    "local", "multistart", "tree", "prune-a", "prune-b", "beam", "hybrid", "global"
]
#: A local algorithm (``algorithm=``).
AlgorithmName = Literal["pqn", "panoc", "box"]
#: An exact method of the ``tree`` solver (``tree_method=``).
TreeMethodName = Literal["bnb", "best-first", "enumerate"]

#: Names of every solver (the command-line tool's ``--solver``).
SOLVERS: Tuple[SolverName, ...] = (
    "local",
    "multistart",
    "tree",
    "prune-a",
    "prune-b",
    "beam",
    "hybrid",
    "global",
)

#: Planner keywords shared by :func:`plan`, :func:`simulate`,
#: :func:`montecarlo` and :func:`sweep`, with their defaults (those of the
#: command-line tool).
PLANNER_DEFAULTS: Dict[str, Any] = {
    "solver": "multistart",
    "algorithm": "pqn",
    "starts": 10,
    "seed": 1,
    "k": 10,
    "weight": 0.5,
    "node_budget": None,
    "tree_method": "bnb",
    "leaves": 5,
    "time_limit": None,
    "gap": None,
    "threads": None,
}

#: Columns of the Monte Carlo table (the command-line tool's ``runs.csv``).
RUN_COLUMNS: Tuple[str, ...] = (
    "planner",
    "run",
    "seed",
    "mean_error_m",
    "final_error_m",
    "mean_cov_trace",
    "mean_plan_time_s",
    "max_plan_time_s",
    "wall_time_s",
    "min_clearance_m",
    "min_separation_margin_m",
    "ospa_m",
    "swaps",
    "missed_share",
    "false_updates",
)

#: Columns that measure time: they differ from run to run of the same study;
#: every other column is identical, bit for bit, wherever the runs execute.
TIMING_COLUMNS: Tuple[str, ...] = ("mean_plan_time_s", "max_plan_time_s", "wall_time_s")


# --------------------------------------------------------------- scenarios


def _restore_scenario(toml: str, state: Optional[Tuple[Any, Any, Any]] = None) -> "Scenario":
    """Rebuilds a pickled :class:`Scenario` (its TOML text and, when it was
    changed with :meth:`Scenario.with_state`, its exact current state)."""
    native = _native.NativeScenario.from_toml(toml)
    if state is not None:
        u, m, c = state
        native = native.with_state(
            np.asarray(u, dtype=np.float64),
            np.asarray(m, dtype=np.float64),
            np.asarray(c, dtype=np.float64),
        )
    return Scenario(native, modified=state is not None)


class Scenario:
    """A validated scenario: UAVs, targets, horizon, step, objective.

    Build one with :meth:`preset`, :meth:`from_toml` or :meth:`load` (the
    scenario TOML format of the command-line tool); bad input raises
    :class:`uavtrack.InputError` naming the key. A scenario is immutable:
    :meth:`with_horizon` and :meth:`with_state` return new ones.

    Pickling (for Dask, multiprocessing) goes through the TOML text of
    :meth:`to_toml` (plus the exact UAV states and target beliefs when
    :meth:`with_state` changed them), so a pickled scenario compares equal
    to the original and gives bit-identical results.
    """

    __slots__ = ("_native", "_modified")

    def __init__(self, native: _native.NativeScenario, modified: bool = False) -> None:
        """Wraps a native scenario; use :meth:`preset`, :meth:`from_toml` or
        :meth:`load` instead."""
        if not isinstance(native, _native.NativeScenario):
            raise TypeError(
                "use Scenario.preset(name), Scenario.from_toml(text) or Scenario.load(path)"
            )
        self._native = native
        self._modified = modified

    @classmethod
    def preset(cls, name: str = "paper") -> "Scenario":
        """A built-in scenario by name (see :meth:`presets`); ``paper`` is the
        seed study's (one UAV, one target, H = 10)."""
        return cls(_native.NativeScenario.from_toml(_native.NativeScenario.preset_text(name)))

    @staticmethod
    def presets() -> List[str]:
        """Names of the built-in scenarios."""
        return list(_native.NativeScenario.preset_names())

    @classmethod
    def from_toml(cls, text: str) -> "Scenario":
        """Parses and validates scenario TOML text."""
        return cls(_native.NativeScenario.from_toml(text))

    @classmethod
    def load(cls, path: Union[str, "os.PathLike[str]"]) -> "Scenario":
        """Reads and validates a scenario TOML file."""
        return cls(_native.NativeScenario.load(os.fspath(path)))

    def to_toml(self) -> str:
        """The scenario as TOML text (:meth:`from_toml` of it gives an equal
        scenario). The UAV states and beliefs set by :meth:`with_state` are
        not part of it."""
        return self._native.to_toml()

    def with_horizon(self, horizon: int) -> "Scenario":
        """The same scenario with another planning horizon ``H`` (steps)."""
        return Scenario(self._native.with_horizon(int(horizon)), self._modified)

    def with_state(
        self,
        uav_states: Optional[Any] = None,
        target_means: Optional[Any] = None,
        target_covs: Optional[Any] = None,
    ) -> "Scenario":
        """The same scenario planned from another current state.

        ``uav_states``: shape ``(n_uavs, 4)``, rows ``[x, y, speed,
        heading_deg]`` (m, m/s, degrees counter-clockwise from +x).
        ``target_means``: ``(n_targets, 4)``, rows ``[px, py, vx, vy]``;
        ``target_covs``: ``(n_targets, 4, 4)``, symmetric positive definite,
        in the same order. This is how a tracker's beliefs (e.g. Stone
        Soup's tracks) become a planning problem.
        """
        u = None
        if uav_states is not None:
            u = np.array(uav_states, dtype=np.float64, copy=True)
            if u.ndim == 2 and u.shape[1] == 4:
                u[:, 3] = np.radians(u[:, 3])
        m = None if target_means is None else np.ascontiguousarray(target_means, dtype=np.float64)
        c = None if target_covs is None else np.ascontiguousarray(target_covs, dtype=np.float64)
        return Scenario(self._native.with_state(u, m, c), modified=True)

    def facts(self) -> Dict[str, Any]:
        """Every fixed figure of the scenario: ``name``, ``horizon``, ``dt``,
        ``gravity``, ``n_uavs``, ``n_targets``, ``objective_kind``,
        ``uav_limits`` ``(n_uavs, 5)`` = ``[accel_max, bank_max_deg,
        speed_min, speed_max, altitude]``, ``uav_states`` ``(n_uavs, 4)`` =
        ``[x, y, speed, heading_deg]``, ``uav_sensors`` ``(n_uavs, 3)`` =
        ``[range_noise, bearing_noise, floor]``, ``uav_footprints``
        ``(n_uavs, 5)`` = ``[max_range, fov_deg, fov_center_deg,
        detection_probability, clutter_rate]`` (``max_range`` ``inf`` when
        unlimited; spec §10), the closed loop's ``association``
        (``"known"`` or ``"gnn"``) and ``gate_probability``, ``process_noise``
        ``(n_targets,)``, the target beliefs ``target_means``
        ``(n_targets, 4)`` and ``target_covs`` ``(n_targets, 4, 4)``, the
        discrete action levels ``discrete_accels`` and
        ``discrete_banks_deg`` (``None`` without ``[discrete]``), and the
        environment: ``wind`` ``(2,)`` (m/s), ``obstacles`` (a list of
        ``{x, y, radius, no_fly, occludes}``) and ``min_separation`` (m, 0:
        none)."""
        f = dict(self._native.facts())
        _, means, covs = self._native.state()
        f["target_means"] = means
        f["target_covs"] = covs
        return f

    # ------------------------------------------------------------ builder

    @classmethod
    def build(
        cls,
        *,
        uavs: Sequence[Mapping[str, Any]],
        targets: Sequence[Mapping[str, Any]],
        name: str = "custom",
        dt: Optional[float] = None,
        horizon: Optional[int] = None,
        gravity: Optional[float] = None,
        objective: Optional[str] = None,
        discrete: Optional[Mapping[str, Sequence[float]]] = None,
        wind: Optional[Any] = None,
        obstacles: Optional[Sequence[Mapping[str, Any]]] = None,
        min_separation: Optional[float] = None,
        tracker: Optional[Mapping[str, Any]] = None,
    ) -> "Scenario":
        """A scenario from keyword arguments and one record per UAV and per
        target, validated exactly as scenario TOML is (errors name the key,
        ``uav[1].speed_min: must be > 0, got 0``).

        Records are mappings with the keys of the TOML format: a UAV
        ``x, y, speed, heading_deg, altitude, speed_min, speed_max,
        accel_max, bank_max_deg`` and its sensor ``range_noise,
        bearing_noise, floor`` and footprint ``max_range, fov_deg,
        fov_center_deg, detection_probability, clutter_rate`` (flat, or
        under ``"sensor"``; spec §10); a target
        ``x, y, vx, vy, process_noise, pos_std, vel_std``; an obstacle ``x,
        y, radius, no_fly, occludes``. ``discrete`` is ``{"accels": [...],
        "banks_deg": [...]}``, ``wind`` a pair ``(vx, vy)`` (m/s),
        ``objective`` ``"trace"`` or ``"position"`` and ``tracker``
        ``{"association": "known" | "gnn", "gate_probability": ...}`` (the
        closed loop's data association, spec §10). Keys are required or
        optional as in the TOML format (``dt``, ``horizon`` and every UAV
        and target key are required; the sensor, ``gravity``, ``objective``
        and the environment have defaults); ``None`` leaves a keyword out.

        Example::

            uav = dict(x=0, y=0, speed=10, heading_deg=0, altitude=50,
                       speed_min=5, speed_max=15, accel_max=5, bank_max_deg=5)
            Scenario.build(
                name="two", dt=1.0, horizon=8,
                uavs=[uav, {**uav, "x": 100, "bank_max_deg": 20, "range_noise": 0.2}],
                targets=[dict(x=50, y=50, vx=1, vy=0, process_noise=0.5,
                              pos_std=10, vel_std=2)],
            )
        """
        table: Dict[str, Any] = {"name": name}
        for key, val in (("dt", dt), ("horizon", horizon), ("gravity", gravity)):
            if val is not None:
                table[key] = val
        if objective is not None:
            table["objective"] = {"kind": objective}
        if discrete is not None:
            table["discrete"] = dict(discrete)
        if wind is not None:
            table["wind"] = _wind(wind)
        if min_separation is not None:
            table["constraints"] = {"min_separation": min_separation}
        if obstacles:
            table["obstacle"] = [dict(o) for o in obstacles]
        if tracker is not None:
            table["tracker"] = _tracker(tracker)
        table["uav"] = [_uav_record(u, f"uavs[{j}]") for j, u in enumerate(uavs)]
        table["target"] = [dict(t) for t in targets]
        return cls._from_table(table)

    @classmethod
    def _from_table(cls, table: Mapping[str, Any]) -> "Scenario":
        _check_finite(table, "")
        return cls(_native.NativeScenario.from_table_json(json.dumps(_plain(table))))

    def table(self) -> Dict[str, Any]:
        """The scenario as a dict with the keys of the TOML format (``uav``,
        ``target`` and ``obstacle`` lists of records); ``Scenario._from_table``
        of it and :meth:`to_toml` give equal scenarios."""
        if self._modified:
            raise InputError(
                "scenario: its state was changed by with_state, which the TOML "
                "format does not hold; derive variants before with_state"
            )
        return dict(json.loads(self._native.table_json()))

    def replace(self, **fields: Any) -> "Scenario":
        """A variant with top-level fields replaced: ``name``, ``dt``,
        ``horizon``, ``gravity``, ``objective``, ``discrete``, ``wind``,
        ``obstacles``, ``min_separation``, ``tracker``, ``uavs``,
        ``targets`` (the keywords of :meth:`build`; ``None`` removes the
        optional ``discrete``, ``wind``, ``obstacles``, ``min_separation``,
        ``tracker``).
        Validated as TOML."""
        t = self.table()
        for key, val in fields.items():
            if key in ("name", "dt", "horizon", "gravity"):
                if val is None:
                    t.pop(key, None)
                else:
                    t[key] = val
            elif key == "objective":
                if val is None:
                    t.pop("objective", None)
                else:
                    t["objective"] = {"kind": val}
            elif key == "discrete":
                _set_opt(t, "discrete", None if val is None else dict(val))
            elif key == "wind":
                _set_opt(t, "wind", None if val is None else _wind(val))
            elif key == "min_separation":
                _set_opt(t, "constraints", None if val is None else {"min_separation": val})
            elif key == "obstacles":
                _set_opt(t, "obstacle", [dict(o) for o in val] if val else None)
            elif key == "tracker":
                _set_opt(t, "tracker", None if val is None else _tracker(val))
            elif key == "uavs":
                t["uav"] = [_uav_record(u, f"uavs[{j}]") for j, u in enumerate(val)]
            elif key == "targets":
                t["target"] = [dict(x) for x in val]
            else:
                raise InputError(
                    f"{key}: unknown scenario field; available: {', '.join(BUILD_FIELDS)}"
                )
        return Scenario._from_table(t)

    def with_uav(self, index: Optional[int] = None, **fields: Any) -> "Scenario":
        """A variant with UAV ``index``'s fields changed (the record keys of
        :meth:`build`, sensor keys included), or with ``index=None`` a new
        UAV appended with ``fields``. A sensor key set to ``None`` is
        removed (its default applies)."""
        t = self.table()
        uavs = list(t.get("uav", []))
        rec = _uav_record(fields, "uav")
        if index is None:
            uavs.append(rec)
        else:
            i = _index(index, len(uavs), "uav")
            merged = dict(uavs[i])
            sensor = dict(merged.get("sensor", {}))
            nested = fields.get("sensor")
            removed = [k for k in _SENSOR_KEYS if k in fields and fields[k] is None]
            if isinstance(nested, Mapping):
                removed += [k for k, v in nested.items() if v is None]
            for k in removed:
                sensor.pop(k, None)
            sensor.update(rec.pop("sensor", {}))
            merged.update(rec)
            merged.pop("sensor", None)
            if sensor:
                merged["sensor"] = sensor
            uavs[i] = merged
        t["uav"] = uavs
        return Scenario._from_table(t)

    def without_uav(self, index: int) -> "Scenario":
        """A variant without UAV ``index``."""
        t = self.table()
        uavs = list(t.get("uav", []))
        del uavs[_index(index, len(uavs), "uav")]
        t["uav"] = uavs
        return Scenario._from_table(t)

    def with_target(self, index: Optional[int] = None, **fields: Any) -> "Scenario":
        """A variant with target ``index``'s fields changed, or with
        ``index=None`` a new target appended with ``fields``."""
        t = self.table()
        targets = list(t.get("target", []))
        if index is None:
            targets.append(dict(fields))
        else:
            i = _index(index, len(targets), "target")
            targets[i] = {**targets[i], **fields}
        t["target"] = targets
        return Scenario._from_table(t)

    def without_target(self, index: int) -> "Scenario":
        """A variant without target ``index``."""
        t = self.table()
        targets = list(t.get("target", []))
        del targets[_index(index, len(targets), "target")]
        t["target"] = targets
        return Scenario._from_table(t)

    def with_sensor(self, uav: Optional[int] = None, **fields: Any) -> "Scenario":
        """A variant with sensor parameters (``range_noise``,
        ``bearing_noise``, ``floor``, and the footprint and detection of
        spec §10: ``max_range``, ``fov_deg``, ``fov_center_deg``,
        ``detection_probability``, ``clutter_rate``) of UAV ``uav``, or of
        every UAV. A field set to ``None`` is removed (its default
        applies: no ``max_range`` is an unlimited range)."""
        t = self.table()
        uavs = [dict(u) for u in t.get("uav", [])]
        picked = range(len(uavs)) if uav is None else [_index(uav, len(uavs), "uav")]
        for j in picked:
            sensor = {**uavs[j].get("sensor", {}), **fields}
            uavs[j]["sensor"] = {k: v for k, v in sensor.items() if v is not None}
        t["uav"] = uavs
        return Scenario._from_table(t)

    def with_tracker(
        self, association: Optional[str] = None, gate_probability: Optional[float] = None
    ) -> "Scenario":
        """A variant with the closed loop's data association (spec §10):
        ``association`` ``"known"`` (labelled measurements, the default)
        or ``"gnn"`` (global nearest neighbour over unlabelled scans), and
        the chi-square gate's ``gate_probability`` in (0, 1) (default
        0.99). ``None`` keeps the current value."""
        tr = dict(self.table().get("tracker", {}))
        if association is not None:
            tr["association"] = association
        if gate_probability is not None:
            tr["gate_probability"] = gate_probability
        return self.replace(tracker=tr)

    def with_wind(self, vx: float, vy: float) -> "Scenario":
        """A variant with a constant wind ``(vx, vy)`` (m/s)."""
        return self.replace(wind=(vx, vy))

    def with_obstacle(
        self, x: float, y: float, radius: float, no_fly: bool = True, occludes: bool = True
    ) -> "Scenario":
        """A variant with one more obstacle (a disc; ``no_fly``: UAVs stay
        outside, ``occludes``: it blocks the line of sight)."""
        obs = list(self.table().get("obstacle", []))
        obs.append(dict(x=x, y=y, radius=radius, no_fly=no_fly, occludes=occludes))
        return self.replace(obstacles=obs)

    def with_separation(self, min_separation: Optional[float]) -> "Scenario":
        """A variant with a minimum distance between every pair of UAVs
        (m; ``None``: none)."""
        return self.replace(min_separation=min_separation)

    @property
    def name(self) -> str:
        """The scenario's name."""
        return self._native.name

    @property
    def horizon(self) -> int:
        """Planning horizon ``H`` (steps)."""
        return self._native.horizon

    @property
    def dt(self) -> float:
        """Step length (s)."""
        return self._native.dt

    @property
    def n_uavs(self) -> int:
        """Number of UAVs."""
        return self._native.n_uavs

    @property
    def n_targets(self) -> int:
        """Number of targets."""
        return self._native.n_targets

    def __reduce__(self) -> Tuple[Any, Tuple[Any, ...]]:
        state = self._native.state() if self._modified else None
        return (_restore_scenario, (self.to_toml(), state))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Scenario):
            return NotImplemented
        return bool(self._native == other._native)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (
            f"Scenario(name={self.name!r}, n_uavs={self.n_uavs}, "
            f"n_targets={self.n_targets}, horizon={self.horizon}, dt={self.dt})"
        )


#: The fields of :meth:`Scenario.build` and :meth:`Scenario.replace`.
BUILD_FIELDS: Tuple[str, ...] = (
    "name",
    "dt",
    "horizon",
    "gravity",
    "objective",
    "discrete",
    "wind",
    "obstacles",
    "min_separation",
    "tracker",
    "uavs",
    "targets",
)

# The keys of a `[uav.sensor]` table, from the library's parser.
_SENSOR_KEYS = tuple(_native.SENSOR_KEYS)


def _uav_record(rec: Mapping[str, Any], where: str) -> Dict[str, Any]:
    if not isinstance(rec, Mapping):
        raise InputError(f"{where}: expected a mapping of UAV fields, got {type(rec).__name__}")
    out = {k: v for k, v in rec.items() if k not in _SENSOR_KEYS}
    nested = out.get("sensor")
    if nested is not None and not isinstance(nested, Mapping):
        raise InputError(
            f"{where}.sensor: expected a mapping of sensor fields, got {type(nested).__name__}")
    sensor = dict(nested or {})
    for k in _SENSOR_KEYS:
        if k in rec:
            if k in sensor:
                raise InputError(f"{where}.{k}: given both flat and under \"sensor\"")
            sensor[k] = rec[k]
    # A sensor key of None is left out (its default applies).
    sensor = {k: v for k, v in sensor.items() if v is not None}
    out.pop("sensor", None)
    if sensor:
        out["sensor"] = sensor
    return out


def _tracker(tr: Any) -> Dict[str, Any]:
    if not isinstance(tr, Mapping):
        raise InputError(
            "tracker: expected a mapping {\"association\": \"known\" | \"gnn\", "
            "\"gate_probability\": p}"
        )
    # A key of None is left out (its default applies).
    return {k: v for k, v in tr.items() if v is not None}


def _wind(w: Any) -> Dict[str, Any]:
    if isinstance(w, Mapping):
        return dict(w)
    try:
        vx, vy = w
    except (TypeError, ValueError):
        raise InputError("wind: expected a pair (vx, vy) in m/s") from None
    return {"vx": vx, "vy": vy}


def _set_opt(t: Dict[str, Any], key: str, val: Any) -> None:
    if val is None:
        t.pop(key, None)
    else:
        t[key] = val


def _index(i: Any, n: int, what: str) -> int:
    try:
        j = int(i)
    except (TypeError, ValueError):
        raise InputError(f"{what}: expected an index, got {i!r}") from None
    if not 0 <= j < n:
        raise InputError(f"{what}[{j}]: no such {what} (the scenario has {n})")
    return j


def _plain(v: Any) -> Any:
    """numpy scalars and arrays as plain Python values."""
    if isinstance(v, Mapping):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, np.ndarray):
        return _plain(v.tolist())
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating):
        return float(v)
    return v


def _check_finite(v: Any, path: str) -> None:
    """Non-finite numbers have no TOML form: named here."""
    if isinstance(v, Mapping):
        for k, x in v.items():
            _check_finite(x, f"{path}.{k}" if path else str(k))
    elif isinstance(v, (list, tuple)):
        for i, x in enumerate(v):
            _check_finite(x, f"{path}[{i}]")
    elif isinstance(v, (float, np.floating)) and not math.isfinite(float(v)):
        raise InputError(f"{path}: must be finite, got {float(v)}")
    elif v is None:
        raise InputError(f"{path}: expected a value, got None")


def _record_key(key: str) -> Optional[Tuple[str, Optional[int], str]]:
    """``uav.KEY`` / ``uav[i].KEY`` / ``target.KEY`` / ``target[i].KEY``
    as ``(kind, index or None, KEY)``."""
    import re

    m = re.fullmatch(r"(uav|target)(?:\[(\d+)\])?\.(\w+)", key)
    if m is None:
        return None
    return m.group(1), None if m.group(2) is None else int(m.group(2)), m.group(3)


def _apply_field(s: Scenario, key: str, val: Any) -> Scenario:
    rk = _record_key(key)
    if rk is None:
        return s.replace(**{key: val})
    kind, index, field = rk
    n = s.n_uavs if kind == "uav" else s.n_targets
    out = s
    for i in range(n) if index is None else [index]:
        if kind == "uav":
            out = out.with_uav(i, **{field: val})
        else:
            out = out.with_target(i, **{field: val})
    return out


def _blind(b: Any) -> Union[bool, str]:
    """What the closed loop's planner is blind to: ``False`` (nothing),
    ``True`` (the environment), or ``"environment"``, ``"sensing"``,
    ``"all"`` (the command-line tool's ``--blind-to``; checked natively)."""
    if isinstance(b, (bool, np.bool_)):
        return bool(b)
    if isinstance(b, str):
        return b
    raise InputError(
        f"blind: must be False, True, 'environment', 'sensing' or 'all', got {b!r}")


def _scenario(s: Any) -> Scenario:
    if isinstance(s, Scenario):
        return s
    if isinstance(s, str):
        return Scenario.preset(s)
    raise TypeError(f"scenario: expected a uavtrack.Scenario or a preset name, got {type(s).__name__}")


def _options(**kw: Any) -> Dict[str, Any]:
    opts = dict(PLANNER_DEFAULTS)
    opts.update(kw)
    return opts


# ------------------------------------------------------------------ results


@dataclasses.dataclass(frozen=True, eq=False)
class PlanResult:
    """The result of :func:`plan` (picklable).

    ``controls`` has shape ``(n_uavs, H, 2)``: ``[..., 0]`` the acceleration
    (m/s²), ``[..., 1]`` the bank angle (degrees). ``objective`` is the J of
    these controls and ``step_costs`` its terms per step (shape ``(H,)``).
    ``status`` is the solver's status (``converged``, ``optimal``,
    ``heuristic``, ``time_limit``, ``iteration_limit``,
    ``numerical_trouble``, ...). ``feasible`` and ``violation`` are the
    plan's feasibility against the scenario's constraints (as the
    command-line tool's JSON: ``violation`` the largest violation in m, 0
    when feasible). ``uav_path`` ``(n_uavs, H+1, 4)`` is the predicted UAV
    path under the plan (rows ``[x, y, speed, heading_deg]``, step 0 the
    current state) and ``posterior_covs`` ``(n_targets, H, 4, 4)`` the
    predicted posterior covariances of steps ``1..H`` (state ``[px, py,
    vx, vy]``). ``info`` holds the solver's statistics as
    in the command-line tool's ``plan --json`` (iterations, evaluations,
    pre-computation time, every start of the multi-start, node counts).
    """

    solver: str
    status: str
    objective: float
    controls: np.ndarray
    step_costs: np.ndarray
    solve_time_s: float
    info: Dict[str, Any]
    feasible: bool = True
    violation: float = 0.0
    uav_path: Optional[np.ndarray] = None
    posterior_covs: Optional[np.ndarray] = None

    def to_json(self) -> Dict[str, Any]:
        """The plan in the command-line tool's plan-file shape,
        ``{"controls": [[{"accel": .., "bank_deg": ..}, ...], ...]}``."""
        return {
            "controls": [
                [{"accel": float(a), "bank_deg": float(b)} for a, b in row]
                for row in self.controls
            ]
        }


@dataclasses.dataclass(frozen=True, eq=False)
class EvalResult:
    """The result of :func:`evaluate` (picklable), as the command-line
    tool's ``evaluate --json``: ``objective`` (J), ``step_costs`` ``(H,)``,
    ``feasible``, ``violation`` (largest constraint violation, m; 0 when
    feasible), and the predicted ``uav_path`` ``(n_uavs, H+1, 4)`` (rows
    ``[x, y, speed, heading_deg]``) and ``posterior_covs`` ``(n_targets, H,
    4, 4)``.

    It unpacks and indexes as the pair ``(objective, step_costs)``.
    """

    objective: float
    step_costs: np.ndarray
    feasible: bool
    violation: float
    uav_path: np.ndarray
    posterior_covs: np.ndarray

    def __iter__(self) -> Iterator[Any]:
        return iter((self.objective, self.step_costs))

    def __getitem__(self, i: int) -> Any:
        return (self.objective, self.step_costs)[i]

    def __len__(self) -> int:
        return 2


@dataclasses.dataclass(frozen=True, eq=False)
class SimResult:
    """One closed-loop run of :func:`simulate` (picklable).

    Arrays over the records ``k = 0..N`` (``k = 0`` is the initial state):
    ``time_s`` ``(N+1,)``, ``truth`` and ``estimate`` ``(N+1, n_targets,
    4)`` (``px, py, vx, vy``), ``cov`` ``(N+1, n_targets, 4, 4)``,
    ``error_m`` ``(N+1, n_targets)`` (target-location error),
    ``uav_states`` ``(N+1, n_uavs, 4)`` (``x, y, speed, heading_deg``).
    Per planning step ``k = 1..N``: ``controls`` ``(N, n_uavs, 2)`` (accel,
    bank in degrees), ``planned_objective``, ``status``, ``plan_time_s``.
    The run's metric ``mean_error_m`` is the mean of the errors over steps
    ``1..N`` (averaged over targets). ``clearance_m`` and
    ``separation_margin_m`` ``(N+1,)`` are the true UAVs' clearance to the
    no-fly discs and separation margin at each record (m, negative: a
    violation; NaN when the scenario has no discs / no separation), and
    ``min_clearance_m``, ``min_separation_margin_m`` their minima (the
    Monte Carlo table's columns).

    The sensing metrics of spec §10, in every run, at each record
    ``(N+1,)``: ``ospa_m`` (OSPA distance of order 2, cut-off 100 m,
    between the track and the true positions), ``swaps`` (1 when some
    track is closer to another target than to its own, else 0),
    ``missed_share`` (share of the covered UAV-target pairs whose detection
    was missed; NaN where no pair was covered, as at ``k = 0``) and
    ``false_updates`` (false alarms that updated a track); over the run
    (the Monte Carlo table's ``ospa_m``, ``swaps``, ``missed_share``,
    ``false_updates``): ``mean_ospa_m`` (mean over ``1..N``),
    ``total_swaps`` (steps with a swap), ``run_missed_share`` (share over
    the run; NaN where no pair was covered) and ``total_false_updates``.
    """

    solver: str
    run: int
    run_seed: int
    time_s: np.ndarray
    truth: np.ndarray
    estimate: np.ndarray
    cov: np.ndarray
    error_m: np.ndarray
    uav_states: np.ndarray
    controls: np.ndarray
    planned_objective: np.ndarray
    status: List[str]
    plan_time_s: np.ndarray
    mean_error_m: float
    final_error_m: float
    mean_cov_trace: float
    wall_time_s: float
    clearance_m: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    separation_margin_m: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    min_clearance_m: float = math.nan
    min_separation_margin_m: float = math.nan
    ospa_m: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    swaps: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    missed_share: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    false_updates: np.ndarray = dataclasses.field(
        default_factory=lambda: np.zeros(0, dtype=np.int64))
    mean_ospa_m: float = math.nan
    total_swaps: int = 0
    run_missed_share: float = math.nan
    total_false_updates: int = 0


# ---------------------------------------------------------------- functions


def plan(
    scenario: Union[Scenario, str],
    solver: SolverName = "multistart",
    *,
    starts: int = 10,
    seed: int = 1,
    algorithm: AlgorithmName = "pqn",
    k: int = 10,
    weight: float = 0.5,
    time_limit: Optional[float] = None,
    threads: Optional[int] = None,
    node_budget: Optional[int] = None,
    tree_method: TreeMethodName = "bnb",
    leaves: int = 5,
    gap: Optional[float] = None,
    initial: Optional[Any] = None,
) -> PlanResult:
    """Solves the NBO planning problem of ``scenario`` (the command-line
    tool's ``uavtrack plan``).

    Parameters
    ----------
    scenario:
        A :class:`Scenario` or the name of a preset.
    solver:
        ``local``, ``multistart``, ``tree`` (exact optimum of the discretised
        problem), ``prune-a``, ``prune-b``, ``beam``, ``hybrid`` or ``global``
        (certified global optimum: ``info`` carries ``lower_bound`` and
        ``gap``).
    starts, seed:
        Starts of the multi-start and the master seed of every random number.
    algorithm:
        Local algorithm of ``local``, ``multistart`` and ``hybrid``: ``pqn``
        (projected quasi-Newton), ``panoc`` (OpEn) or ``box``.
    k, weight:
        Nodes kept per depth (``prune-a``, ``prune-b``, ``beam``) and the
        weight ``w`` of PrunMethod-B.
    time_limit:
        Wall-clock limit in seconds; the solver returns its best plan with
        status ``time_limit`` when it trips; every solver honours it.
    threads:
        Worker threads (default: all cores). Results do not depend on it.
    node_budget, tree_method:
        Node budget of the tree solvers and the exact method of ``tree``
        (``bnb``, ``best-first``, ``enumerate``).
    leaves:
        Discrete leaves refined by ``hybrid`` (the command-line tool's
        ``--hybrid-leaves``).
    gap:
        Relative gap target of ``global`` (default 1e-4).
    initial:
        Optional initial plan, shape ``(n_uavs, H, 2)`` (accel, bank in
        degrees): the local solver's start and the multi-start's first.

    Returns
    -------
    PlanResult
        ``objective``, ``controls`` ``(n_uavs, H, 2)``, ``step_costs``
        ``(H,)``, ``status``, ``solve_time_s``, ``info``.

    Raises
    ------
    InputError
        Bad scenario, option or initial plan (the message names it).
    NumericalError
        A numerical failure inside the solver.
    """
    sc = _scenario(scenario)
    opts = _options(
        solver=solver,
        starts=starts,
        seed=seed,
        algorithm=algorithm,
        k=k,
        weight=weight,
        time_limit=time_limit,
        gap=gap,
        threads=threads,
        node_budget=node_budget,
        tree_method=tree_method,
        leaves=leaves,
    )
    init = None if initial is None else np.ascontiguousarray(initial, dtype=np.float64)
    d = _native.plan(sc._native, opts, init)
    return PlanResult(**d)


def evaluate(scenario: Union[Scenario, str], controls: Any) -> EvalResult:
    """Evaluates a plan (the command-line tool's ``uavtrack evaluate``):
    an :class:`EvalResult` with ``objective``, ``step_costs``,
    ``feasible``, ``violation``, ``uav_path`` and ``posterior_covs`` (it
    unpacks as ``(J, step_costs)``).

    ``controls`` has shape ``(n_uavs, H, 2)``: acceleration (m/s²) and bank
    angle (degrees) per UAV and step; a :class:`PlanResult` is accepted too.
    A plan whose shape does not match the scenario, or whose controls are
    non-finite or outside the UAVs' bounds, raises :class:`InputError`
    naming the control (``controls[0][3].bank_deg: ...``).
    """
    sc = _scenario(scenario)
    if isinstance(controls, PlanResult):
        controls = controls.controls
    arr = np.ascontiguousarray(controls, dtype=np.float64)
    d: Dict[str, Any] = _native.evaluate(sc._native, arr)
    return EvalResult(
        objective=float(d["objective"]),
        step_costs=d["step_costs"],
        feasible=bool(d["feasible"]),
        violation=float(d["violation"]),
        uav_path=d["uav_path"],
        posterior_covs=d["posterior_covs"],
    )


def simulate(
    scenario: Union[Scenario, str],
    solver: SolverName = "multistart",
    *,
    steps: int = 100,
    run: int = 0,
    warm_start: bool = True,
    blind: Union[bool, str] = False,
    starts: int = 10,
    seed: int = 1,
    algorithm: AlgorithmName = "pqn",
    k: int = 10,
    weight: float = 0.5,
    time_limit: Optional[float] = None,
    threads: Optional[int] = None,
    node_budget: Optional[int] = None,
    tree_method: TreeMethodName = "bnb",
    leaves: int = 5,
) -> SimResult:
    """One receding-horizon closed-loop run (the command-line tool's
    ``uavtrack simulate``): plan, apply the first control, move the true
    targets, measure, filter, ``steps`` times.

    Every random number comes from the master ``seed`` and the ``run``
    index: run ``r`` here is run ``r`` of :func:`montecarlo` with the same
    seed, and equals the command-line tool's ``simulate --run r``.
    ``time_limit`` applies to every planning call (see :func:`plan`); the
    planner keywords are those of :func:`plan`. ``warm_start=False`` is the
    command-line tool's ``--no-warm-start``; ``blind=True`` its ``--blind``
    (the planner is given the scenario without wind, obstacles or
    separation, the truth keeps them), ``blind="sensing"`` its ``--blind-to
    sensing`` (the planner is given the scenario without the sensing limits
    of spec §10) and ``blind="all"`` both (``"environment"`` is ``True``).
    """
    sc = _scenario(scenario)
    opts = _options(
        solver=solver,
        starts=starts,
        seed=seed,
        algorithm=algorithm,
        k=k,
        weight=weight,
        time_limit=time_limit,
        threads=threads,
        node_budget=node_budget,
        tree_method=tree_method,
        leaves=leaves,
    )
    d = _native.simulate(sc._native, opts, int(steps), int(run), bool(warm_start), _blind(blind))
    return SimResult(**d)


def run_seed(master: int, run: int) -> int:
    """The seed of run ``run`` of a study with master seed ``master``
    (``master XOR splitmix64(run)``), as the library and the command-line
    tool derive it."""
    return int(_native.run_seed(int(master), int(run)))


def _pandas() -> Any:
    try:
        import pandas
    except ImportError:
        return None
    return pandas


def _table(columns: Dict[str, Any], as_frame: Optional[bool]) -> Any:
    pd = _pandas()
    if as_frame is None:
        as_frame = pd is not None
    if as_frame:
        if pd is None:
            raise ImportError("as_frame=True needs pandas")
        return pd.DataFrame(columns)
    return columns


def _concat(parts: Sequence[Mapping[str, Any]]) -> Dict[str, Any]:
    keys = list(parts[0].keys()) if parts else list(RUN_COLUMNS)
    out: Dict[str, Any] = {}
    for key in keys:
        vals = [p[key] for p in parts]
        out[key] = np.concatenate([np.asarray(v) for v in vals]) if vals else np.array([])
    return out


def _mc_chunk(
    scenario: Scenario,
    options: Dict[str, Any],
    steps: int,
    warm_start: bool,
    runs: List[int],
    blind: Union[bool, str] = False,
    per_step: bool = False,
) -> Dict[str, Any]:
    """Runs the given run indices of one Monte Carlo study (the unit of work
    sent to a Dask worker: every argument pickles — the scenario through its
    TOML text, the rest are plain Python values — and so does the result, a
    dict of numpy arrays; with ``per_step`` its ``"__steps__"`` entry holds
    the per-step table)."""
    name, cols, step_cols = _native.montecarlo_runs(
        scenario._native, options, steps, warm_start, runs, _blind(blind), bool(per_step)
    )
    out: Dict[str, Any] = {"planner": np.array([name] * len(runs), dtype=object)}
    out.update(cols)
    if step_cols is not None:
        st: Dict[str, Any] = {
            "planner": np.array([name] * len(step_cols["run"]), dtype=object)
        }
        st.update(step_cols)
        out["__steps__"] = st
    return out


def _split_steps(parts: List[Dict[str, Any]]) -> Tuple[List[Dict[str, Any]], List[Dict[str, Any]]]:
    steps = [p.pop("__steps__") for p in parts if "__steps__" in p]
    return parts, steps


def _solvers(solver: Union[str, Sequence[str]]) -> List[str]:
    if isinstance(solver, str):
        names = [s.strip() for s in solver.split(",")]
    else:
        names = [str(s).strip() for s in solver]
    if not names or any(not n for n in names):
        raise InputError("solver: expected one or more solver names")
    return names


def _chunks(n: int, size: int) -> List[List[int]]:
    return [list(range(a, min(a + size, n))) for a in range(0, n, size)]


def _check_counts(runs: int, steps: int) -> None:
    if int(runs) < 1:
        raise InputError(f"runs: must be >= 1, got {runs}")
    if int(steps) < 1:
        raise InputError(f"steps: must be >= 1, got {steps}")


def _n_workers(client: Any) -> int:
    try:
        return max(1, len(client.scheduler_info()["workers"]))
    except Exception:
        return 1


def montecarlo(
    scenario: Union[Scenario, str],
    solver: Union[SolverName, Sequence[SolverName]] = "multistart",
    *,
    runs: int = 100,
    steps: int = 100,
    warm_start: bool = True,
    blind: Union[bool, str] = False,
    starts: int = 10,
    seed: int = 1,
    algorithm: AlgorithmName = "pqn",
    k: int = 10,
    weight: float = 0.5,
    time_limit: Optional[float] = None,
    threads: Optional[int] = None,
    node_budget: Optional[int] = None,
    tree_method: TreeMethodName = "bnb",
    leaves: int = 5,
    client: Any = None,
    chunk_size: Optional[int] = None,
    as_frame: Optional[bool] = None,
    per_step: bool = False,
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    resume: bool = False,
) -> Any:
    """A Monte Carlo study of the closed loop (the command-line tool's
    ``uavtrack montecarlo``): ``runs`` independent runs of ``steps`` steps.

    Run ``r`` draws every random number from ``run_seed(seed, r)``, so the
    table is the same whatever the thread count and wherever the runs
    execute. ``solver`` may name several planners (a list, or a
    comma-separated string, like ``--solvers``); each takes the other
    planner keywords (see :func:`plan`).

    With ``client`` (a ``dask.distributed.Client``) the runs are split into
    chunks of ``chunk_size`` runs (default: about four chunks per worker)
    mapped over the cluster's workers; the table is identical, bit for bit,
    to the in-process one except for the timing columns
    (:data:`TIMING_COLUMNS`). What crosses to a worker: the scenario
    (pickled through its TOML text), a dict of planner options, the run
    indices; what comes back: a dict of numpy arrays.

    Returns one row per planner and run with the columns of the command-line
    tool's ``runs.csv`` (:data:`RUN_COLUMNS`): a pandas DataFrame where
    pandas is installed (or ``as_frame=True``), else a dict of numpy arrays.
    ``blind=True`` plans blind to the environment (the command-line tool's
    ``--blind``), ``blind="sensing"`` blind to the sensing limits (its
    ``--blind-to sensing``), ``blind="all"`` to both (see :func:`simulate`).

    ``per_step=True`` also returns the per-step table (error over time):
    the pair ``(runs_table, steps_table)``, the latter with one row per
    planner, run and record ``k = 0..steps``: ``planner``, ``run``,
    ``step``, ``time_s``, ``error_m`` (target-location error averaged over
    the targets), ``cov_trace`` (``Σ tr(P_k)``) and the sensing metrics of
    spec §10 (``ospa_m``, ``swaps``, ``missed_share``, ``false_updates``,
    as :class:`SimResult`'s per-record arrays).

    ``out`` records the study in a folder as the command-line tool's
    ``montecarlo --out DIR`` does (in-process only, not with ``client`` or
    ``per_step``): the folder is locked for the call, ``manifest.json``
    holds the arguments that fix the numbers, every finished run is
    appended at once to ``runs.jsonl``, and ``runs.csv`` and ``cdf.png`` /
    ``cdf.svg`` are written at the end. After an interruption (Ctrl-C, a
    crash), the same call with ``resume=True`` runs only the missing runs;
    with other arguments it is refused naming them. Without ``resume``, a
    folder holding an unfinished study is refused and a finished one is
    replaced. The timing columns of resumed runs are those recorded.
    """
    sc = _scenario(scenario)
    _check_counts(runs, steps)
    names = _solvers(solver)
    base = dict(
        starts=starts,
        seed=seed,
        algorithm=algorithm,
        k=k,
        weight=weight,
        time_limit=time_limit,
        threads=threads,
        node_budget=node_budget,
        tree_method=tree_method,
        leaves=leaves,
    )
    # Parse → validate: every planner before any work.
    optss = [_options(solver=n, **base) for n in names]
    for o in optss:
        _native.check_options(o)
    if out is not None:
        if client is not None or per_step:
            raise InputError("out: a recorded study runs in-process, without client or per_step")
        names_out, cols, _, _ = _native.montecarlo_study(
            sc._native, optss, int(steps), bool(warm_start), int(runs), os.fspath(out),
            bool(resume), _blind(blind)
        )
        parts_out = []
        for name, c in zip(names_out, cols):
            d: Dict[str, Any] = {"planner": np.array([name] * int(runs), dtype=object)}
            d.update(c)
            parts_out.append(d)
        return _table(_concat(parts_out), as_frame)
    if resume:
        raise InputError("resume: needs out (the folder of the study to resume)")
    jobs = [(sc, o) for o in optss]
    parts, step_parts = _split_steps(
        _run_jobs(
            jobs, int(runs), int(steps), bool(warm_start), client, chunk_size, _blind(blind),
            bool(per_step)
        )
    )
    table = _table(_concat(parts), as_frame)
    if per_step:
        return table, _table(_concat(step_parts), as_frame)
    return table


def _run_jobs(
    jobs: Sequence[Tuple[Scenario, Dict[str, Any]]],
    runs: int,
    steps: int,
    warm_start: bool,
    client: Any,
    chunk_size: Optional[int],
    blind: Union[bool, str] = False,
    per_step: bool = False,
) -> List[Dict[str, Any]]:
    if client is None:
        return [
            _mc_chunk(sc, o, steps, warm_start, list(range(runs)), blind, per_step)
            for sc, o in jobs
        ]
    if chunk_size is None:
        per = 4 * _n_workers(client)
        chunk_size = max(1, math.ceil(runs * len(jobs) / per))
    if int(chunk_size) < 1:
        raise InputError(f"chunk_size: must be >= 1, got {chunk_size}")
    futures = []
    for sc, o in jobs:
        for idx in _chunks(runs, int(chunk_size)):
            futures.append(
                client.submit(
                    _mc_chunk, sc, o, steps, warm_start, idx, blind, per_step, pure=False
                )
            )
    results = client.gather(futures)
    # Back in order: per job, its chunks in run order.
    n_chunks = len(_chunks(runs, int(chunk_size)))
    out = []
    for j in range(len(jobs)):
        chunk = list(results[j * n_chunks : (j + 1) * n_chunks])
        steps_parts = [c.pop("__steps__") for c in chunk if "__steps__" in c]
        merged = _concat(chunk)
        if steps_parts:
            merged["__steps__"] = _concat(steps_parts)
        out.append(merged)
    return out


def sweep(
    scenarios: Union[Scenario, str, Iterable[Union[Scenario, str]]],
    grid: Optional[Mapping[str, Sequence[Any]]] = None,
    *,
    runs: int = 100,
    steps: int = 100,
    warm_start: bool = True,
    client: Any = None,
    chunk_size: Optional[int] = None,
    as_frame: Optional[bool] = None,
    **options: Any,
) -> Any:
    """Monte Carlo studies over scenarios and a parameter grid.

    Every combination of a scenario in ``scenarios`` and a point of
    ``grid`` (a mapping from a key to the list of its values; the grid is
    their Cartesian product) is one case. A key is a planner keyword of
    :func:`plan`, a scenario field of :meth:`Scenario.replace`
    (``horizon``, ``dt``, ``wind``, ``min_separation``, ...), or a field of
    the UAV or target records, of one (``uav[1].bank_max_deg``,
    ``target[0].process_noise``) or of all (``uav.range_noise``,
    ``target.process_noise``); scenario variants are validated as TOML; each case is a :func:`montecarlo` study of
    ``runs`` runs. ``options`` sets the other planner keywords for every
    case. With ``client`` (a ``dask.distributed.Client``) the runs of all
    cases are mapped over the workers at once; the table equals the
    in-process one bit for bit (timing columns aside).

    Returns one row per case and run: the columns ``case``, ``scenario``,
    one per grid key, then :data:`RUN_COLUMNS`; a pandas DataFrame where
    pandas is installed, else a dict of numpy arrays.

    Example: ``sweep(Scenario.preset("paper"), {"solver": ["local",
    "multistart"], "horizon": [4, 6]}, runs=50, client=client)``.
    """
    if isinstance(scenarios, (Scenario, str)):
        scs = [_scenario(scenarios)]
    else:
        scs = [_scenario(s) for s in scenarios]
    if not scs:
        raise InputError("scenarios: expected at least one scenario")
    allowed = set(PLANNER_DEFAULTS) | set(BUILD_FIELDS)
    grid_lists: Dict[str, List[Any]] = {}
    for key, values in dict(grid or {}).items():
        if key not in allowed and _record_key(key) is None:
            raise InputError(
                f"grid.{key}: unknown key; available: {', '.join(sorted(allowed))}, "
                "uav.KEY, uav[i].KEY, target.KEY, target[i].KEY"
            )
        if isinstance(values, (str, bytes)) or len(list(values)) == 0:
            raise InputError(f"grid.{key}: expected a non-empty list of values")
        grid_lists[key] = list(values)
    for key in options:
        if key not in PLANNER_DEFAULTS:
            raise TypeError(f"sweep() got an unexpected keyword argument '{key}'")
    _check_counts(runs, steps)
    keys = list(grid_lists)
    points = list(itertools.product(*[grid_lists[k] for k in keys])) if keys else [()]
    jobs: List[Tuple[Scenario, Dict[str, Any]]] = []
    labels: List[Tuple[int, str, Tuple[Any, ...]]] = []
    for sc in scs:
        for point in points:
            o = _options(**options)
            s = sc
            for key, val in zip(keys, point):
                if key == "horizon":
                    s = s.with_horizon(int(val))
                elif key in PLANNER_DEFAULTS:
                    o[key] = val
                else:
                    s = _apply_field(s, key, val)
            _native.check_options(o)
            labels.append((len(jobs), s.name, point))
            jobs.append((s, o))
    parts = _run_jobs(jobs, int(runs), int(steps), bool(warm_start), client, chunk_size)
    cols: Dict[str, Any] = {
        "case": np.repeat(np.arange(len(jobs)), runs),
        "scenario": np.array([lab[1] for lab in labels for _ in range(runs)], dtype=object),
    }
    for i, key in enumerate(keys):
        cols[key] = np.array([lab[2][i] for lab in labels for _ in range(runs)], dtype=object)
    merged = _concat(parts)
    for key in RUN_COLUMNS:
        cols[key] = merged[key]
    return _table(cols, as_frame)
