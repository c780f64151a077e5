"""The closed loop's sensing metrics (spec §10) in the Python package:
`uavtrack.simulate` and `uavtrack.montecarlo` against the independent
reference of sensing_ref.py (OSPA and swaps recomputed from a run's truth
and estimate arrays), their run-level summaries against the per-step
arrays, and against the command-line tool's tables."""

from __future__ import annotations

import csv
import math
import os
import pathlib
import subprocess
from typing import Any, Dict, List

import numpy as np
import pytest

import uavtrack
from uavtrack import Scenario

import sensing_ref as ref

METRICS = ("ospa_m", "swaps", "missed_share", "false_updates")
REPO = pathlib.Path(__file__).resolve().parents[2]


def _uav(x: float, y: float, heading: float, **sensor: Any) -> Dict[str, Any]:
    return dict(x=x, y=y, speed=12.0, heading_deg=heading, altitude=50.0, speed_min=5.0,
                speed_max=20.0, accel_max=3.0, bank_max_deg=30.0, **sensor)


def _target(x: float, y: float, vx: float, vy: float) -> Dict[str, Any]:
    return dict(x=x, y=y, vx=vx, vy=vy, process_noise=0.5, pos_std=10.0, vel_std=2.0)


def crossing(clutter: float = 1.5, pd: float = 0.8, association: str = "gnn",
             max_range: Any = 250.0, fov: float = 120.0) -> Scenario:
    """Two UAVs with forward footprints, two targets whose tracks cross."""
    s = dict(fov_deg=fov, detection_probability=pd, clutter_rate=clutter, max_range=max_range)
    return Scenario.build(
        name="crossing", dt=1.0, horizon=4,
        uavs=[_uav(-60.0, -40.0, 30.0, **s), _uav(-60.0, 60.0, -20.0, **s)],
        targets=[_target(40.0, -20.0, 1.5, 1.0), _target(40.0, 20.0, 1.5, -1.0)],
        tracker={"association": association, "gate_probability": 0.99},
        discrete={"accels": [0.0], "banks_deg": [-30.0, 0.0, 30.0]})


def check_run(r: uavtrack.SimResult) -> None:
    """Per record: OSPA and swaps equal the reference's from the run's
    truth and estimate; the missed share is a share (NaN at k = 0), the
    false updates a count. Over the run: the summaries of the records."""
    n = len(r.time_s)
    for col in METRICS:
        assert np.shape(getattr(r, col)) == (n,), col
    for k in range(n):
        est, truth = r.estimate[k, :, :2], r.truth[k, :, :2]
        assert r.ospa_m[k] == pytest.approx(ref.ospa(est, truth), rel=1e-12, abs=1e-12), k
        assert int(r.swaps[k]) == int(ref.is_swap(est, truth)), k
        ms = float(r.missed_share[k])
        assert math.isnan(ms) or 0.0 <= ms <= 1.0, (k, ms)
        assert r.false_updates[k] >= 0
    assert math.isnan(r.missed_share[0])
    assert r.swaps[0] == int(ref.is_swap(r.estimate[0, :, :2], r.truth[0, :, :2]))
    assert r.false_updates[0] == 0
    assert r.mean_ospa_m == pytest.approx(float(np.mean(r.ospa_m[1:])), rel=1e-12)
    assert r.total_swaps == int(np.sum(r.swaps[1:]))
    assert r.total_false_updates == int(np.sum(r.false_updates[1:]))
    shares = r.missed_share[1:][~np.isnan(r.missed_share[1:])]
    if shares.size:
        assert shares.min() - 1e-12 <= r.run_missed_share <= shares.max() + 1e-12
    else:
        assert math.isnan(r.run_missed_share)


def test_simulate_records_the_metrics_of_the_reference_with_gnn_and_clutter() -> None:
    r = uavtrack.simulate(crossing(), "local", steps=25, seed=1)
    check_run(r)
    # The case exercises the metrics: detections are missed, the OSPA moves.
    assert np.nanmax(r.missed_share) > 0.0
    assert np.ptp(r.ospa_m[1:]) > 0.0
    # Heavy clutter in a smaller footprint: false alarms update tracks and
    # tracks swap.
    r = uavtrack.simulate(crossing(clutter=20.0, max_range=150.0), "local", steps=30, seed=1)
    check_run(r)
    assert r.total_false_updates > 0 and r.total_swaps > 0


def test_simulate_without_sensing_keys_misses_nothing() -> None:
    for preset in ("paper", "team", "urban"):
        r = uavtrack.simulate(preset, "tree", steps=6, seed=2)
        check_run(r)
        assert r.total_false_updates == 0
        # Pd = 1 and no footprint: every covered pair is detected (the
        # urban preset's occluders leave some pairs uncovered).
        assert np.all(np.isnan(r.missed_share[1:]) | (r.missed_share[1:] == 0.0)), preset


def test_the_missed_share_follows_pd() -> None:
    # No footprint limits, labelled measurements, Pd = 0.6: the share
    # missed of 2 UAVs x 2 targets x N steps x runs is binomial around 0.4.
    s = crossing(clutter=0.0, pd=0.6, association="known", max_range=None, fov=360.0)
    runs, steps = 5, 40
    t = uavtrack.montecarlo(s, "tree", runs=runs, steps=steps, seed=1, as_frame=False)
    share = float(np.mean(t["missed_share"]))
    sd = math.sqrt(0.4 * 0.6 / (4 * steps * runs))
    assert abs(share - 0.4) <= 5 * sd, (share, sd)


def test_montecarlo_columns_equal_the_runs_of_simulate() -> None:
    s = crossing()
    steps = 12
    runs, per = uavtrack.montecarlo(s, "local", runs=2, steps=steps, seed=3, as_frame=False,
                                    per_step=True)
    for col in METRICS:
        assert col in runs and col in per, col
    assert list(runs)[-4:] == list(METRICS)
    for i in range(2):
        r = uavtrack.simulate(s, "local", steps=steps, run=i, seed=3)
        check_run(r)
        assert runs["ospa_m"][i] == r.mean_ospa_m
        assert runs["swaps"][i] == r.total_swaps
        assert runs["false_updates"][i] == r.total_false_updates
        np.testing.assert_array_equal(runs["missed_share"][i], r.run_missed_share)
        rows = np.asarray(per["run"]) == i
        np.testing.assert_array_equal(np.asarray(per["ospa_m"])[rows], r.ospa_m)
        np.testing.assert_array_equal(np.asarray(per["swaps"])[rows], r.swaps)
        np.testing.assert_array_equal(np.asarray(per["missed_share"])[rows], r.missed_share)
        np.testing.assert_array_equal(np.asarray(per["false_updates"])[rows], r.false_updates)


def _binary() -> pathlib.Path:
    env = os.environ.get("UAVTRACK_BIN")
    return pathlib.Path(env) if env else REPO / "target" / "release" / "uavtrack"


def _read(path: pathlib.Path) -> List[Dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_simulate_equals_the_command_line_tables(tmp_path: pathlib.Path) -> None:
    b = _binary()
    if not b.exists():
        pytest.skip(f"the uavtrack binary is not built ({b})")
    s = crossing()
    sc = tmp_path / "crossing.toml"
    sc.write_text(s.to_toml())
    out = tmp_path / "sim"
    p = subprocess.run([str(b), "simulate", "--scenario", str(sc), "--solver", "local",
                        "--steps", "10", "--seed", "4", "--run", "1", "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    rows = _read(out / "steps.csv")
    assert list(rows[0])[-4:] == list(METRICS)
    r = uavtrack.simulate(s, "local", steps=10, run=1, seed=4)
    for k, row in enumerate(rows):
        assert float(row["ospa_m"]) == pytest.approx(float(r.ospa_m[k]), rel=1e-12, abs=1e-12)
        assert int(row["swaps"]) == int(r.swaps[k])
        if row["missed_share"] == "":
            assert math.isnan(r.missed_share[k]), k
        else:
            assert float(row["missed_share"]) == pytest.approx(float(r.missed_share[k]),
                                                               rel=1e-12)
        assert int(row["false_updates"]) == int(r.false_updates[k])


def test_planning_blind_to_sensing() -> None:
    """``blind="sensing"``: the planner is given the scenario without the
    §10 limits, the truth keeps them; without §10 keys nothing changes."""
    plain = uavtrack.simulate("team", "tree", steps=4, seed=5)
    blind = uavtrack.simulate("team", "tree", steps=4, seed=5, blind="sensing")
    np.testing.assert_array_equal(plain.estimate, blind.estimate)
    np.testing.assert_array_equal(plain.controls, blind.controls)
    s = crossing(clutter=0.0, association="known", max_range=80.0, fov=60.0)
    aware = uavtrack.simulate(s, "local", steps=8, seed=5)
    blind = uavtrack.simulate(s, "local", steps=8, seed=5, blind="sensing")
    check_run(blind)
    assert not np.array_equal(aware.controls, blind.controls)
    # The planner's objective is that of the problem without limits: the
    # first plan's J is smaller than the aware planner's, which sees less.
    assert blind.planned_objective[0] < aware.planned_objective[0]
    with pytest.raises(uavtrack.InputError, match="blind"):
        uavtrack.simulate(s, "local", steps=2, blind="nothing")
    with pytest.raises(uavtrack.InputError, match="blind"):
        uavtrack.simulate(s, "local", steps=2, blind=3)  # type: ignore[arg-type]
