"""Planning works in child processes made by every multiprocessing start
method after the parent has planned (multi-start and Monte Carlo use
worker threads; a process made by ``fork`` has none of its parent's
threads, so the native module builds its thread pools per call)."""

from __future__ import annotations

import multiprocessing as mp

import pytest

import uavtrack


def _child_objective(_: int) -> float:
    s = uavtrack.Scenario.preset("paper")
    return uavtrack.plan(s, "multistart", starts=8, threads=2).objective


def _child_table(_: int) -> list:
    t = uavtrack.montecarlo("paper", runs=2, steps=3, starts=2, as_frame=False)
    return [float(v) for v in t["mean_error_m"]]


@pytest.mark.parametrize("method", ["fork", "spawn", "forkserver"])
def test_planning_in_children_after_the_parent_planned(method: str) -> None:
    if method not in mp.get_all_start_methods():
        pytest.skip(f"start method {method} is not available here")
    s = uavtrack.Scenario.preset("paper")
    # The parent plans first, with several worker threads.
    ref = uavtrack.plan(s, "multistart", starts=8, threads=2).objective
    ref_table = _child_table(0)
    ctx = mp.get_context(method)
    with ctx.Pool(2) as pool:
        got = pool.map_async(_child_objective, range(2), chunksize=1).get(timeout=120)
        tables = pool.map_async(_child_table, range(2), chunksize=1).get(timeout=120)
    # Results do not depend on the process or the thread count.
    assert got == [ref, ref]
    assert tables == [ref_table, ref_table]
