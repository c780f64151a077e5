"""A Monte Carlo study and a parameter sweep on a local Dask cluster.

Run it as a script (``python python/examples/dask_study.py``). It takes
about a minute on a 4-core laptop (see python/README.md). The
``if __name__ == "__main__":`` guard is required: Dask starts its worker
processes by importing this file again (the ``spawn`` start method), and
without the guard each worker would start a cluster of its own.
"""

import time

import uavtrack
from dask.distributed import Client, LocalCluster


def main() -> None:
    # One worker process per core, one thread each: the parallelism comes
    # from the processes, so each planning call runs on one thread
    # (threads=1 below) instead of every worker starting a thread per core
    # and the workers fighting over the same cores. Results do not depend
    # on the thread count.
    with LocalCluster(n_workers=4, threads_per_worker=1, processes=True) as cluster, \
            Client(cluster) as client:
        paper = uavtrack.Scenario.preset("paper")
        t0 = time.perf_counter()
        table = uavtrack.montecarlo(paper, ["local", "multistart"], runs=100, steps=100,
                                    threads=1, client=client)
        print(table.groupby("planner").mean_error_m.describe())
        # A sweep over planner keywords and scenario fields.
        grid = {"solver": ["local", "multistart"], "horizon": [4, 8],
                "target.process_noise": [0.1, 1.0]}
        sweep = uavtrack.sweep(paper, grid, runs=25, steps=50, threads=1, client=client)
        print(sweep.groupby(["solver", "horizon", "target.process_noise"])
              .mean_error_m.mean())
        print(f"{time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
