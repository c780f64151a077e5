"""Monte Carlo outputs: the per-step table (error over time) and a study
recorded in a folder, resumable as the command line's ``--out`` /
``--resume``."""

from __future__ import annotations

import json

import numpy as np
import pytest

import uavtrack
from uavtrack import InputError

from conftest import read_csv

KW = dict(runs=4, steps=5, starts=2, seed=3, as_frame=False)


def test_the_per_step_table_is_the_runs_error_over_time():
    runs, steps = uavtrack.montecarlo("team", "multistart", per_step=True, **KW)
    assert len(steps["run"]) == 4 * 6
    assert list(steps["step"][:6]) == [0, 1, 2, 3, 4, 5]
    np.testing.assert_array_equal(steps["time_s"][:6], np.arange(6) * 1.0)
    for r in range(4):
        rows = steps["run"] == r
        # Steps 1..N average to the run's metric.
        assert np.mean(steps["error_m"][rows][1:]) == pytest.approx(runs["mean_error_m"][r],
                                                                    rel=1e-12)
        assert np.mean(steps["cov_trace"][rows][1:]) == pytest.approx(runs["mean_cov_trace"][r],
                                                                      rel=1e-12)
    # Run r equals simulate's run r.
    sim = uavtrack.simulate("team", "multistart", steps=5, run=2, starts=2, seed=3)
    np.testing.assert_allclose(steps["error_m"][steps["run"] == 2], sim.error_m.mean(axis=1),
                               rtol=1e-12)
    # Without per_step the table alone, identical.
    alone = uavtrack.montecarlo("team", "multistart", **KW)
    np.testing.assert_array_equal(alone["mean_error_m"], runs["mean_error_m"])


def _journal_lines(d):
    return (d / "runs.jsonl").read_text().splitlines(keepends=True)


def test_a_recorded_study_resumes_only_the_missing_runs(tmp_path, cli):
    d = tmp_path / "study"
    first = uavtrack.montecarlo("paper", ["local", "multistart"], out=d, **KW)
    for f in ("manifest.json", "runs.jsonl", "runs.csv", "cdf.png", "cdf.svg"):
        assert (d / f).stat().st_size > 0
    csv = read_csv(d / "runs.csv")
    assert [r["planner"] for r in csv] == list(first["planner"])
    assert [float(r["mean_error_m"]) for r in csv] == list(first["mean_error_m"])
    # The same numbers as the command line's study.
    cli("montecarlo", "--solvers", "local,multistart", "--runs", "4", "--steps", "5",
        "--starts", "2", "--seed", "3", "--out", str(tmp_path / "cli"), "--quiet")
    cli_rows = read_csv(tmp_path / "cli" / "runs.csv")
    for key in ("planner", "run", "seed", "mean_error_m", "final_error_m", "mean_cov_trace"):
        assert [r[key] for r in cli_rows] == [r[key] for r in csv], key
    # An interruption after 3 of the 8 runs: the journal keeps 3 records.
    lines = _journal_lines(d)
    (d / "runs.jsonl").write_text("".join(lines[:3]))
    kept = {(json.loads(x.split("\t")[0])["planner"], json.loads(x.split("\t")[0])["run"])
            for x in lines[:3]}
    with pytest.raises(InputError, match="unfinished|resume"):
        uavtrack.montecarlo("paper", ["local", "multistart"], out=d, **KW)
    with pytest.raises(InputError, match="seed"):
        uavtrack.montecarlo("paper", ["local", "multistart"], out=d, resume=True,
                            **{**KW, "seed": 4})
    again = uavtrack.montecarlo("paper", ["local", "multistart"], out=d, resume=True, **KW)
    for key in ("run", "seed", "mean_error_m", "final_error_m", "mean_cov_trace"):
        np.testing.assert_array_equal(again[key], first[key])
    # Resumed runs keep their recorded timings; the others ran again.
    for i, (p, r) in enumerate(zip(first["planner"], first["run"])):
        if (p, int(r)) in kept:
            assert again["wall_time_s"][i] == pytest.approx(first["wall_time_s"][i], rel=1e-9)
    assert len(_journal_lines(d)) == 8
    with pytest.raises(InputError, match="resume: needs out"):
        uavtrack.montecarlo("paper", resume=True, **KW)
    with pytest.raises(InputError, match="per_step"):
        uavtrack.montecarlo("paper", out=d, per_step=True, **KW)
