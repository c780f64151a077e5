"""Error classes: bad input is an InputError (a ValueError) naming the key;
numerical and internal failures have their own classes; nothing crashes."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import uavtrack


def test_classes():
    assert issubclass(uavtrack.InputError, ValueError)
    assert issubclass(uavtrack.InputError, uavtrack.UavtrackError)
    assert issubclass(uavtrack.NumericalError, uavtrack.UavtrackError)
    assert issubclass(uavtrack.NumericalError, ArithmeticError)
    assert not issubclass(uavtrack.NumericalError, ValueError)
    assert issubclass(uavtrack.InternalError, RuntimeError)


@pytest.mark.parametrize(
    "kw,key",
    [
        (dict(starts=0), "starts: must be >= 1, got 0"),
        (dict(k=0), "k: must be >= 1, got 0"),
        (dict(leaves=0), "leaves: must be >= 1, got 0"),
        (dict(weight=1.5), "weight: must be in [0, 1], got 1.5"),
        (dict(starts=10**7), "starts: must be at most 1000000, got 10000000"),
        (dict(gap=1.5), "gap: must be in [0, 1), got 1.5"),
        (dict(time_limit=-1.0), "time_limit: must be finite, > 0 and at most 1e9 s, got -1"),
        (dict(threads=0), "threads: must be >= 1, got 0"),
        (dict(starts=-2), "starts: must be >= 0, got -2"),
        (dict(seed=-1), "seed: must be in [0, 2^64), got -1"),
        (dict(algorithm="newton"), "algorithm"),
        (dict(tree_method="dfs"), "tree_method"),
    ],
)
def test_option_errors_name_the_keyword(paper, kw, key):
    with pytest.raises(uavtrack.InputError) as e:
        uavtrack.plan(paper, "tree" if "tree_method" in kw else "multistart", **kw)
    assert key in str(e.value)


def test_scenario_errors_name_the_key():
    text = uavtrack.Scenario.preset("paper").to_toml()
    with pytest.raises(uavtrack.InputError, match=r"^uav\[0\]\.bank_max_deg"):
        uavtrack.Scenario.from_toml(text.replace("bank_max_deg = 5.0", "bank_max_deg = 95.0"))
    with pytest.raises(uavtrack.InputError, match="wobble"):
        uavtrack.Scenario.from_toml(text + "\nwobble = 3\n")
    with pytest.raises(uavtrack.InputError, match="^preset: unknown preset 'nope'"):
        uavtrack.Scenario.preset("nope")
    with pytest.raises(uavtrack.InputError, match="^horizon: must be >= 1, got 0"):
        uavtrack.Scenario.preset("paper").with_horizon(0)
    with pytest.raises(uavtrack.InputError, match="cannot read scenario file"):
        uavtrack.Scenario.load("/nonexistent/scenario.toml")


def test_plan_shape_and_bounds(paper):
    h = paper.horizon
    with pytest.raises(uavtrack.InputError, match=r"^controls: expected an array of shape"):
        uavtrack.evaluate(paper, np.zeros((h, 2)))
    with pytest.raises(uavtrack.InputError, match=r"^controls: expected one list per UAV"):
        uavtrack.evaluate(paper, np.zeros((2, h, 2)))
    with pytest.raises(uavtrack.InputError, match=r"^controls\[0\]: expected 10 steps"):
        uavtrack.evaluate(paper, np.zeros((1, 3, 2)))
    bad = np.zeros((1, h, 2))
    bad[0, 2, 0] = 9.0
    with pytest.raises(uavtrack.InputError, match=r"^controls\[0\]\[2\]\.accel: must be within"):
        uavtrack.evaluate(paper, bad)
    bad[0, 2, 0] = np.nan
    with pytest.raises(uavtrack.InputError, match=r"^controls\[0\]\[2\]\.accel: must be finite"):
        uavtrack.evaluate(paper, bad)
    with pytest.raises(uavtrack.InputError, match=r"^controls"):
        uavtrack.plan(paper, "local", initial=np.zeros((1, h + 1, 2)))


def test_loop_errors(paper):
    with pytest.raises(uavtrack.InputError, match="^steps: must be >= 1, got 0"):
        uavtrack.simulate(paper, "local", steps=0)
    with pytest.raises(uavtrack.InputError, match="^runs: must be >= 1, got 0"):
        uavtrack.montecarlo(paper, "local", runs=0)
    with pytest.raises(uavtrack.InputError, match="^solver: unknown solver 'x'"):
        uavtrack.montecarlo(paper, ["local", "x"], runs=1)
    with pytest.raises(uavtrack.InputError, match="^grid.colour: unknown key"):
        uavtrack.sweep(paper, {"colour": ["red"]}, runs=1)


def test_with_state_errors(paper):
    with pytest.raises(uavtrack.InputError, match="uav_states"):
        paper.with_state(uav_states=np.zeros((2, 4)))
    with pytest.raises(uavtrack.InputError, match=r"uav_states\[0\]\.speed"):
        paper.with_state(uav_states=[[0.0, 0.0, 50.0, 0.0]])
    with pytest.raises(uavtrack.InputError, match=r"target_covs\[0\]: must be positive definite"):
        paper.with_state(target_means=[[0, 0, 0, 0]], target_covs=-np.eye(4)[None])


def test_wrong_types_are_type_errors(paper):
    with pytest.raises(TypeError):
        uavtrack.plan(paper, starts="ten")  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        uavtrack.plan(42, "local")  # type: ignore[arg-type]


def test_panic_becomes_an_exception():
    with pytest.raises(uavtrack.InternalError, match="deliberate test panic"):
        uavtrack._uavtrack._panic_for_test()
    # The interpreter and the module still work afterwards.
    assert uavtrack.plan(uavtrack.Scenario.preset("paper"), "local").objective > 0


def test_exceptions_pickle(paper):
    with pytest.raises(uavtrack.InputError) as e:
        uavtrack.plan(paper, starts=0)
    e2 = pickle.loads(pickle.dumps(e.value))
    assert type(e2) is uavtrack.InputError and str(e2) == str(e.value)
