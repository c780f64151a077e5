"""The public API: scenarios, planning, evaluation, closed loop, Monte Carlo.

Every function converts its inputs into owned values, releases the GIL for
the whole computation (two Python threads planning at once run in
parallel) and can be interrupted with Ctrl-C (``KeyboardInterrupt``).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _uavtrack as _native
from ._errors import InputError

__all__ = [
    "SOLVERS",
    "PlanResult",
    "Scenario",
    "SimResult",
    "evaluate",
    "montecarlo",
    "plan",
    "run_seed",
    "simulate",
    "sweep",
]

#: Names of every solver (the command-line tool's ``--solver``).
SOLVERS: Tuple[str, ...] = (
    "local",
    "multistart",
    "tree",
    "prune-a",
    "prune-b",
    "beam",
    "hybrid",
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
        ``[range_noise, bearing_noise, floor]``, ``process_noise``
        ``(n_targets,)``, and the target beliefs ``target_means``
        ``(n_targets, 4)`` and ``target_covs`` ``(n_targets, 4, 4)``."""
        f = dict(self._native.facts())
        _, means, covs = self._native.state()
        f["target_means"] = means
        f["target_covs"] = covs
        return f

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
    ``numerical_trouble``, ...). ``info`` holds the solver's statistics as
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
    ``1..N`` (averaged over targets).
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


# ---------------------------------------------------------------- functions


def plan(
    scenario: Union[Scenario, str],
    solver: str = "multistart",
    *,
    starts: int = 10,
    seed: int = 1,
    algorithm: str = "pqn",
    k: int = 10,
    weight: float = 0.5,
    time_limit: Optional[float] = None,
    threads: Optional[int] = None,
    node_budget: Optional[int] = None,
    tree_method: str = "bnb",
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


def evaluate(scenario: Union[Scenario, str], controls: Any) -> Tuple[float, np.ndarray]:
    """``(J, step_costs)`` of a plan (the command-line tool's ``uavtrack
    evaluate``).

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
    j, costs = _native.evaluate(sc._native, arr)
    return float(j), costs


def simulate(
    scenario: Union[Scenario, str],
    solver: str = "multistart",
    *,
    steps: int = 100,
    run: int = 0,
    warm_start: bool = True,
    blind: bool = False,
    starts: int = 10,
    seed: int = 1,
    algorithm: str = "pqn",
    k: int = 10,
    weight: float = 0.5,
    time_limit: Optional[float] = None,
    threads: Optional[int] = None,
    node_budget: Optional[int] = None,
    tree_method: str = "bnb",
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
    separation, the truth keeps them).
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
    d = _native.simulate(sc._native, opts, int(steps), int(run), bool(warm_start), bool(blind))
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
    blind: bool = False,
) -> Dict[str, Any]:
    """Runs the given run indices of one Monte Carlo study (the unit of work
    sent to a Dask worker: every argument pickles — the scenario through its
    TOML text, the rest are plain Python values — and so does the result, a
    dict of numpy arrays)."""
    name, cols = _native.montecarlo_runs(
        scenario._native, options, steps, warm_start, runs, bool(blind)
    )
    out: Dict[str, Any] = {"planner": np.array([name] * len(runs), dtype=object)}
    out.update(cols)
    return out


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
    solver: Union[str, Sequence[str]] = "multistart",
    *,
    runs: int = 100,
    steps: int = 100,
    warm_start: bool = True,
    blind: bool = False,
    starts: int = 10,
    seed: int = 1,
    algorithm: str = "pqn",
    k: int = 10,
    weight: float = 0.5,
    time_limit: Optional[float] = None,
    threads: Optional[int] = None,
    node_budget: Optional[int] = None,
    tree_method: str = "bnb",
    leaves: int = 5,
    client: Any = None,
    chunk_size: Optional[int] = None,
    as_frame: Optional[bool] = None,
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
    ``--blind``).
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
    jobs = [(sc, o) for o in optss]
    parts = _run_jobs(
        jobs, int(runs), int(steps), bool(warm_start), client, chunk_size, bool(blind)
    )
    return _table(_concat(parts), as_frame)


def _run_jobs(
    jobs: Sequence[Tuple[Scenario, Dict[str, Any]]],
    runs: int,
    steps: int,
    warm_start: bool,
    client: Any,
    chunk_size: Optional[int],
    blind: bool = False,
) -> List[Dict[str, Any]]:
    if client is None:
        return [_mc_chunk(sc, o, steps, warm_start, list(range(runs)), blind) for sc, o in jobs]
    if chunk_size is None:
        per = 4 * _n_workers(client)
        chunk_size = max(1, math.ceil(runs * len(jobs) / per))
    if int(chunk_size) < 1:
        raise InputError(f"chunk_size: must be >= 1, got {chunk_size}")
    futures = []
    for sc, o in jobs:
        for idx in _chunks(runs, int(chunk_size)):
            futures.append(
                client.submit(_mc_chunk, sc, o, steps, warm_start, idx, blind, pure=False)
            )
    results = client.gather(futures)
    # Back in order: per job, its chunks in run order.
    n_chunks = len(_chunks(runs, int(chunk_size)))
    return [_concat(results[j * n_chunks : (j + 1) * n_chunks]) for j in range(len(jobs))]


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
    ``grid`` (a mapping from a planner keyword of :func:`plan`, or
    ``horizon``, to the list of its values; the grid is their Cartesian
    product) is one case; each case is a :func:`montecarlo` study of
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
    allowed = set(PLANNER_DEFAULTS) | {"horizon"}
    grid_lists: Dict[str, List[Any]] = {}
    for key, values in dict(grid or {}).items():
        if key not in allowed:
            raise InputError(
                f"grid.{key}: unknown key; available: {', '.join(sorted(allowed))}"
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
                else:
                    o[key] = val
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
