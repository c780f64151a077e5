"""Monte Carlo and sweeps on a Dask cluster give the in-process table,
bit for bit (the timing columns aside)."""

from __future__ import annotations

import numpy as np
import pytest

import uavtrack
from uavtrack._api import RUN_COLUMNS, TIMING_COLUMNS

distributed = pytest.importorskip("dask.distributed")


@pytest.fixture(scope="module")
def client():
    # Two worker processes: every object really crosses by pickle.
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
        silence_logs=40,
    )
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def assert_same_table(a, b):
    for col in RUN_COLUMNS:
        if col in TIMING_COLUMNS:
            assert len(a[col]) == len(b[col])
            continue
        x, y = np.asarray(a[col]), np.asarray(b[col])
        # NaN: the scenario has no such constraint (an empty CSV cell).
        assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), col


def test_montecarlo_on_dask_equals_in_process(client, paper):
    kw = dict(runs=10, steps=6, seed=5, starts=3, as_frame=False)
    local = uavtrack.montecarlo(paper, ["local", "multistart"], **kw)
    remote = uavtrack.montecarlo(paper, ["local", "multistart"], client=client, chunk_size=3, **kw)
    assert_same_table(local, remote)
    assert list(remote["run"]) == list(range(10)) * 2
    assert list(remote["seed"][:10]) == [uavtrack.run_seed(5, r) for r in range(10)]


def test_sweep_on_dask_equals_in_process(client):
    scs = [uavtrack.Scenario.preset("paper"), uavtrack.Scenario.preset("team").with_horizon(3)]
    grid = {"solver": ["local", "multistart"], "horizon": [3, 4]}
    kw = dict(runs=3, steps=4, starts=2, as_frame=False)
    local = uavtrack.sweep(scs, grid, **kw)
    remote = uavtrack.sweep(scs, grid, client=client, **kw)
    assert_same_table(local, remote)
    for col in ("case", "scenario", "solver", "horizon"):
        assert list(local[col]) == list(remote[col])
    assert len(local["run"]) == 2 * 4 * 3
    # Each case equals its own Monte Carlo study.
    one = uavtrack.montecarlo(scs[1].with_horizon(4), "multistart", runs=3, steps=4, starts=2,
                              as_frame=False)
    sel = local["case"] == 7
    assert np.array_equal(local["mean_error_m"][sel], one["mean_error_m"])


def test_frames(paper):
    pd = pytest.importorskip("pandas")
    t = uavtrack.montecarlo(paper, "local", runs=3, steps=3)
    assert isinstance(t, pd.DataFrame) and list(t.columns) == list(RUN_COLUMNS)
    d = uavtrack.montecarlo(paper, "local", runs=3, steps=3, as_frame=False)
    assert isinstance(d, dict) and np.array_equal(d["mean_error_m"], t["mean_error_m"].to_numpy())
