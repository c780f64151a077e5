"""Measures the Python call's overhead against the Rust call, and the Dask
Monte Carlo's wall time against the in-process one (BENCHMARKS.md,
section "Python bindings").

    python python/bench/overhead.py [--calls 300] [--runs 40] [--steps 100]

Prints a Markdown table. The Rust-side time of a call is the library's own
measurement returned with the result (`solve_time_s` + `info
["precompute_time_s"]`); the Python call's wall time adds the conversions,
the worker thread and the GIL hand-over.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import uavtrack


def median_us(xs):
    return statistics.median(xs) * 1e6


def plan_overhead(s, calls, threads):
    wall, inner = [], []
    for _ in range(calls):
        t0 = time.perf_counter()
        r = uavtrack.plan(s, "multistart", starts=10, threads=threads)
        wall.append(time.perf_counter() - t0)
        inner.append(r.solve_time_s + r.info["precompute_time_s"])
    return median_us(wall), median_us(inner), median_us([w - i for w, i in zip(wall, inner)])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--calls", type=int, default=300)
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--no-dask", action="store_true")
    a = ap.parse_args()
    s = uavtrack.Scenario.preset("paper")
    uavtrack.plan(s, "multistart", starts=10)  # warm-up
    print("| call (paper, H = 10) | Python wall (median) | Rust time inside | overhead |")
    print("|---|---|---|---|")
    for threads in (None, 1):
        w, i, o = plan_overhead(s, a.calls, threads)
        label = "all cores" if threads is None else "1 thread"
        print(f"| `plan(s, 'multistart', starts=10)`, {label} | {w:.1f} µs | {i:.1f} µs | "
              f"{o:.1f} µs ({o / w * 100:.1f} %) |")
    zero = np.zeros((1, s.horizon, 2))
    ev = []
    for _ in range(a.calls * 10):
        t0 = time.perf_counter()
        uavtrack.evaluate(s, zero)
        ev.append(time.perf_counter() - t0)
    print(f"| `evaluate(s, zeros)` (J alone ≈ 1 µs in Rust) | {median_us(ev):.1f} µs | | |")

    if a.no_dask:
        return
    from dask.distributed import Client, LocalCluster

    t0 = time.perf_counter()
    local = uavtrack.montecarlo(s, "multistart", runs=a.runs, steps=a.steps, as_frame=False)
    t_in = time.perf_counter() - t0
    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=40)
    client = Client(cluster)
    t_up = time.perf_counter() - t0
    t0 = time.perf_counter()
    remote = uavtrack.montecarlo(s, "multistart", runs=a.runs, steps=a.steps, client=client,
                                 as_frame=False)
    t_dask = time.perf_counter() - t0
    same = all(np.array_equal(local[c], remote[c]) for c in ("seed", "mean_error_m",
                                                             "final_error_m", "mean_cov_trace"))
    t0 = time.perf_counter()
    uavtrack.sweep(s, {"solver": ["local", "multistart"], "horizon": [4, 6]}, runs=a.runs // 4,
                   steps=a.steps, client=client, as_frame=False)
    t_sweep = time.perf_counter() - t0
    client.close()
    cluster.close()
    print()
    print(f"| Monte Carlo, multistart(10), {a.runs} runs × {a.steps} steps | wall |")
    print("|---|---|")
    print(f"| in-process (`montecarlo`, rayon, 2 threads) | {t_in:.2f} s |")
    print(f"| Dask LocalCluster, 2 worker processes × 1 thread (start-up {t_up:.2f} s not "
          f"included) | {t_dask:.2f} s (table identical: {same}) |")
    print(f"| Dask sweep, 4 cases × {a.runs // 4} runs (local/multistart × H = 4/6) | "
          f"{t_sweep:.2f} s |")


if __name__ == "__main__":
    main()
