"""uavtrack: UAV path planning for target tracking.

One or more UAVs carry a sensor whose error grows with range; targets move;
a Kalman filter tracks them. :func:`plan` chooses every UAV's acceleration
and bank angle over a horizon of ``H`` steps to minimise the sum of the
predicted posterior covariance traces (nominal belief-state optimisation),

    J(u) = sum_{k=1..H} sum_targets tr(P_k),

with the solvers of the Rust library (local, multi-start, exact tree
search, pruning, beam, hybrid). :func:`simulate` and :func:`montecarlo` run
the receding-horizon closed loop; :func:`sweep` runs Monte Carlo studies
over scenarios and parameter grids, in-process or on a Dask cluster.

Units are SI; angles are degrees in every user-facing value (bank angles,
headings), as in the command-line tool. Results are identical to the
command-line tool's for the same scenario, solver and seed.
"""

from __future__ import annotations

from ._errors import InputError, InternalError, NumericalError, UavtrackError
from ._api import (
    SOLVERS,
    AlgorithmName,
    EvalResult,
    PlanResult,
    Scenario,
    SimResult,
    SolverName,
    TreeMethodName,
    evaluate,
    montecarlo,
    plan,
    run_seed,
    simulate,
    sweep,
)
from ._uavtrack import __version__

__all__ = [
    "SOLVERS",
    "AlgorithmName",
    "EvalResult",
    "InputError",
    "InternalError",
    "NumericalError",
    "PlanResult",
    "Scenario",
    "SimResult",
    "SolverName",
    "TreeMethodName",
    "UavtrackError",
    "__version__",
    "evaluate",
    "montecarlo",
    "plan",
    "run_seed",
    "simulate",
    "sweep",
]
