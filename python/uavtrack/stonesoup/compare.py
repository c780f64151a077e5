"""NBO against Stone Soup's brute-force sensor manager, in Stone Soup.

``python -m uavtrack.stonesoup.compare --json [--runs N] [--steps S]``

Each run simulates, in Stone Soup, the targets of a uavtrack scenario
(default ``paper``) with Stone Soup's constant-velocity transition model
(``ConstantVelocity(q)`` per axis, ``q`` the scenario's process noise), a
:class:`~uavtrack.stonesoup.RangeDependentPositionSensor` on each UAV's
:class:`~uavtrack.stonesoup.FixedWingMovable` platform, and a Kalman
tracker (``KalmanPredictor`` / ``KalmanUpdater``). The same truths, the
same initial tracks and the same standardised measurement noise (common
random numbers) are tracked twice:

- ``nbo``: :class:`~uavtrack.stonesoup.NboSensorManager`, planning over the
  scenario's horizon with a uavtrack solver (default multistart);
- ``stonesoup_bruteforce``: Stone Soup's ``BruteForceSensorManager`` with
  its ``UncertaintyRewardFunction`` (one step ahead), choosing among the
  scenario's discrete bank levels (and acceleration levels).

A run's error is the mean over its steps of the target-location error
(averaged over targets), as in uavtrack's Monte Carlo. It prints one JSON
object ``{"nbo": {"mean_error_m", "plan_time_s"}, "stonesoup_bruteforce":
{...}, "runs": N}`` (with ``--json``; a table otherwise) and writes the CDF
of the runs' errors to ``OUT/cdf.png``.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import sys
import time
from typing import Any, Dict, List, Optional, Sequence

import numpy as np
from stonesoup.hypothesiser.distance import DistanceHypothesiser  # noqa: F401 (API check)
from stonesoup.models.transition.linear import (
    CombinedLinearGaussianTransitionModel,
    ConstantVelocity,
)
from stonesoup.predictor.kalman import KalmanPredictor
from stonesoup.sensormanager import BruteForceSensorManager
from stonesoup.sensormanager.reward import UncertaintyRewardFunction
from stonesoup.types.groundtruth import GroundTruthPath, GroundTruthState
from stonesoup.types.hypothesis import SingleHypothesis
from stonesoup.types.prediction import GaussianStatePrediction
from stonesoup.types.state import GaussianState
from stonesoup.types.track import Track
from stonesoup.updater.kalman import KalmanUpdater

import uavtrack

from ._manager import (
    SS_TO_UAVTRACK,
    NboRewardFunction,
    NboSensorManager,
    make_obstacles,
    make_platform,
)

MANAGERS = ("nbo", "stonesoup_bruteforce")


def _transition(q: float) -> CombinedLinearGaussianTransitionModel:
    return CombinedLinearGaussianTransitionModel([ConstantVelocity(q), ConstantVelocity(q)])


def baseline_reward(scenario: uavtrack.Scenario, platforms: Sequence[Any]) -> Any:
    """The reward function of the brute-force baseline: Stone Soup's
    ``UncertaintyRewardFunction`` (one step ahead, one predictor for every
    track) where every target shares one process noise; otherwise — where
    that one predictor would give tracks another target's noise —
    :class:`~uavtrack.stonesoup.NboRewardFunction` with ``horizon=1`` (the
    same one-step covariance reduction, each track with its own model)."""
    q = {float(v) for v in scenario.facts()["process_noise"]}
    if len(q) == 1:
        return UncertaintyRewardFunction(predictor=KalmanPredictor(_transition(q.pop())),
                                         updater=KalmanUpdater(measurement_model=None))
    return NboRewardFunction(scenario=scenario, uav_platforms=list(platforms), horizon=1)


def baseline_name(scenario: uavtrack.Scenario) -> str:
    """Which reward function the baseline uses (:func:`baseline_reward`)."""
    q = {float(v) for v in scenario.facts()["process_noise"]}
    return "UncertaintyRewardFunction" if len(q) == 1 else "NboRewardFunction(horizon=1)"


def run_once(
    scenario: uavtrack.Scenario,
    manager: str,
    seed: int,
    steps: int,
    solver: str = "multistart",
    planner_options: Optional[Dict[str, Any]] = None,
) -> Dict[str, Any]:
    """One Stone Soup run tracked with ``manager`` (``nbo`` or
    ``stonesoup_bruteforce``); the truths, initial tracks and
    standardised noise depend only on ``seed``. Returns the run's mean
    error (m), mean planning time per step (s) and per-step errors."""
    f = scenario.facts()
    dt = datetime.timedelta(seconds=float(f["dt"]))
    start = datetime.datetime(2026, 1, 1)
    q = [float(v) for v in f["process_noise"]]
    models = [_transition(qi) for qi in q]
    truth_rng = np.random.default_rng([seed, 1])
    meas_rng = np.random.default_rng([seed, 2])
    # Stone Soup's state order [x, vx, y, vy].
    inv = np.argsort(SS_TO_UAVTRACK)
    truths: List[GroundTruthPath] = []
    priors: List[GaussianState] = []
    for i, model in enumerate(models):
        mean = np.asarray(f["target_means"][i])[inv]
        cov = np.asarray(f["target_covs"][i])[np.ix_(inv, inv)]
        x0 = mean + np.linalg.cholesky(cov) @ truth_rng.standard_normal(4)
        path = GroundTruthPath([GroundTruthState(x0.reshape(-1, 1), timestamp=start)])
        for k in range(1, steps + 1):
            qm = model.covar(time_interval=dt)
            w = np.linalg.cholesky(qm) @ truth_rng.standard_normal(4)
            x = model.function(path[-1], noise=w.reshape(-1, 1), time_interval=dt)
            path.append(GroundTruthState(x, timestamp=start + k * dt))
        truths.append(path)
        # The tracker's prior: the scenario's belief (mean and covariance),
        # carrying the target's transition model as every prediction does.
        priors.append(GaussianStatePrediction(mean.reshape(-1, 1), cov, timestamp=start,
                                              transition_model=model))

    obstacles = make_obstacles(scenario)
    # UAV j is platform j (an explicit order, never a set's).
    platforms = [make_platform(scenario, j, start, rng=meas_rng, obstacles=obstacles)
                 for j in range(f["n_uavs"])]
    # One predictor per target: each track carries its own model.
    predictors = [KalmanPredictor(m) for m in models]
    updater = KalmanUpdater(measurement_model=None)
    if manager == "nbo":
        sm: Any = NboSensorManager(scenario=scenario, platforms=platforms, solver=solver,
                                   planner_options=dict(planner_options or {}))
    elif manager == "stonesoup_bruteforce":
        sm = BruteForceSensorManager(platforms=set(platforms),
                                     reward_function=baseline_reward(scenario, platforms))
    else:
        raise uavtrack.InputError(f"manager: unknown manager '{manager}'")

    tracks = [Track([p]) for p in priors]
    errors = []
    plan_time = 0.0
    for k in range(1, steps + 1):
        t = start + k * dt
        t0 = time.perf_counter()
        config = sm.choose_actions(set(tracks), t)[0]
        plan_time += time.perf_counter() - t0
        for actionable, actions in config.items():
            actionable.add_actions(actions)
        for p in platforms:
            p.act(t)
        truth_states = [path[k] for path in truths]
        predictions = [pr.predict(tr[-1], timestamp=t) for pr, tr in zip(predictors, tracks)]
        states = list(predictions)
        for p in platforms:
            for sensor in p.sensors:
                dets = sensor.measure(truth_states, noise=True)
                by_truth = {id(d.groundtruth_path): d for d in dets}
                for i, ts in enumerate(truth_states):
                    det = by_truth.get(id(ts))
                    if det is not None:
                        states[i] = updater.update(SingleHypothesis(states[i], det))
        err = []
        for i, (tr, st) in enumerate(zip(tracks, states)):
            tr.append(st)
            d = np.asarray(st.state_vector, dtype=float).ravel()[[0, 2]] - np.asarray(
                truth_states[i].state_vector, dtype=float).ravel()[[0, 2]]
            err.append(float(np.hypot(d[0], d[1])))
        errors.append(float(np.mean(err)))
    return {
        "mean_error_m": float(np.mean(errors)),
        "plan_time_s": plan_time / steps,
        "errors_m": errors,
    }


def compare(
    scenario: uavtrack.Scenario,
    runs: int = 20,
    steps: int = 50,
    seed: int = 1,
    solver: str = "multistart",
    planner_options: Optional[Dict[str, Any]] = None,
) -> Dict[str, Any]:
    """Both managers over ``runs`` runs of ``steps`` steps; per manager the
    mean of the runs' errors (m), the mean planning time per step (s) and
    the runs' errors."""
    if runs < 1:
        raise uavtrack.InputError(f"runs: must be >= 1, got {runs}")
    if steps < 1:
        raise uavtrack.InputError(f"steps: must be >= 1, got {steps}")
    out: Dict[str, Any] = {}
    for m in MANAGERS:
        res = [run_once(scenario, m, seed * 1_000_003 + r, steps, solver, planner_options)
               for r in range(runs)]
        out[m] = {
            "mean_error_m": float(np.mean([r["mean_error_m"] for r in res])),
            "plan_time_s": float(np.mean([r["plan_time_s"] for r in res])),
            "run_errors_m": [r["mean_error_m"] for r in res],
        }
    out["runs"] = runs
    out["baseline_reward"] = baseline_name(scenario)
    return out


def cdf_plot(result: Dict[str, Any], path: str, title: str) -> str:
    """Writes the empirical CDF of the runs' mean errors of both managers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    labels = {"nbo": "uavtrack NBO (NboSensorManager)",
              "stonesoup_bruteforce": "Stone Soup BruteForceSensorManager"}
    for m in MANAGERS:
        e = np.sort(result[m]["run_errors_m"])
        ax.step(e, np.arange(1, len(e) + 1) / len(e), where="post",
                label=f"{labels[m]}: mean {result[m]['mean_error_m']:.2f} m")
    ax.set_xlabel("mean target-location error of a run (m)")
    ax.set_ylabel("empirical CDF (fraction of runs)")
    ax.set_ylim(0, 1.02)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Command-line entry point; exit status 2 on bad input."""
    ap = argparse.ArgumentParser(prog="python -m uavtrack.stonesoup.compare",
                                 description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=20, help="runs per manager (default 20)")
    ap.add_argument("--steps", type=int, default=50, help="steps per run (default 50)")
    ap.add_argument("--seed", type=int, default=1, help="master seed")
    ap.add_argument("--preset", default="paper", help="uavtrack preset (default paper)")
    ap.add_argument("--scenario", default=None, help="uavtrack scenario file (TOML)")
    ap.add_argument("--horizon", type=int, default=None, help="override the horizon")
    ap.add_argument("--solver", default="multistart", help="uavtrack solver of the NBO manager")
    ap.add_argument("--starts", type=int, default=10, help="starts of the multi-start")
    ap.add_argument("--out", default="results/stonesoup", help="folder of cdf.png")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args(argv)
    try:
        sc = uavtrack.Scenario.load(a.scenario) if a.scenario else uavtrack.Scenario.preset(
            a.preset)
        if a.horizon is not None:
            sc = sc.with_horizon(a.horizon)
        res = compare(sc, runs=a.runs, steps=a.steps, seed=a.seed, solver=a.solver,
                      planner_options={"starts": a.starts})
    except uavtrack.InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    png = cdf_plot(res, os.path.join(a.out, "cdf.png"),
                   f"{sc.name}: {a.runs} runs x {a.steps} steps (H = {sc.horizon})")
    summary = {m: {"mean_error_m": res[m]["mean_error_m"], "plan_time_s": res[m]["plan_time_s"]}
               for m in MANAGERS}
    summary["runs"] = res["runs"]
    summary["baseline_reward"] = res["baseline_reward"]
    if a.json:
        print(json.dumps({**summary, "cdf_plot": png}))
    else:
        for m in MANAGERS:
            print(f"{m:<22} mean error {summary[m]['mean_error_m']:8.3f} m   "
                  f"planning {summary[m]['plan_time_s'] * 1e3:8.3f} ms/step")
        print(f"runs {res['runs']}; wrote {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
