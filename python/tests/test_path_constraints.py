"""The whole-path constraints of spec §9 (v3) in the command-line tool equal
an independent numpy implementation (path_constraints_ref.py): `evaluate`
and `plan` report the violation of the segments flown between samples (not
only of the samples), and a closed loop on `urban` neither enters a no-fly
disc nor breaks the separation between samples, recomputed from its
steps.csv."""

from __future__ import annotations

import csv
import math
import pathlib
from typing import Any, Dict, List

import numpy as np
import pytest

import path_constraints_ref as ref
from path_constraints_ref import write

REPO = pathlib.Path(__file__).resolve().parents[2]
URBAN = REPO / "crates" / "uavtrack" / "src" / "scenario" / "presets" / "urban.toml"
TOL = 1e-9


def uav(x: float, y: float, heading: float, speed: float = 20.0, **kw: float) -> Dict[str, Any]:
    d = dict(x=x, y=y, speed=speed, heading_deg=heading, altitude=50.0,
             speed_min=kw.pop("speed_min", 10.0), speed_max=kw.pop("speed_max", 25.0),
             accel_max=3.0, bank_max_deg=30.0)
    d.update(kw)
    return d


def target(x: float, y: float) -> Dict[str, Any]:
    return dict(x=x, y=y, vx=1.0, vy=0.0, process_noise=0.5, pos_std=10.0, vel_std=2.0)


def disc(x: float, y: float, r: float, no_fly: bool = True, occludes: bool = True):
    return dict(x=x, y=y, radius=r, no_fly=no_fly, occludes=occludes)


def scenario(name: str, uavs, obstacles=(), horizon=3, wind=None, sep=None, targets=None):
    d: Dict[str, Any] = dict(name=name, dt=1.0, horizon=horizon)
    d["discrete"] = dict(accels=[-3.0, 0.0, 3.0], banks_deg=[-30.0, 0.0, 30.0])
    if wind is not None:
        d["wind"] = dict(vx=wind[0], vy=wind[1])
    if sep is not None:
        d["constraints"] = dict(min_separation=sep)
    d["uav"] = list(uavs)
    d["target"] = list(targets or [target(100.0, 50.0)])
    if obstacles:
        d["obstacle"] = list(obstacles)
    return d


def zero_plan(d: Dict[str, Any]) -> List[List[Dict[str, float]]]:
    return [[{"accel": 0.0, "bank_deg": 0.0} for _ in range(d["horizon"])] for _ in d["uav"]]


def random_plan(d: Dict[str, Any], rng: np.random.Generator):
    return [[{"accel": float(rng.uniform(-u["accel_max"], u["accel_max"])),
              "bank_deg": float(rng.uniform(-u["bank_max_deg"], u["bank_max_deg"]))}
             for _ in range(d["horizon"])] for u in d["uav"]]


def evaluated(cli_json, sc: pathlib.Path, plan: pathlib.Path) -> Dict[str, Any]:
    return cli_json("evaluate", "--scenario", sc, "--plan", plan)


def cli_positions(out: Dict[str, Any]) -> np.ndarray:
    return np.array([[[s["x"], s["y"]] for s in seq] for seq in out["uav_states"]])


def assert_agrees(out: Dict[str, Any], chk: ref.PathCheck, what: str) -> None:
    v = chk.violation
    assert abs(out["violation"] - v) <= TOL * max(1.0, v), f"{what}: {out['violation']} vs {v}"
    if v == 0.0 or v > TOL:
        assert out["feasible"] == chk.feasible, f"{what}: feasible {out['feasible']}, violation {v}"


# ---------------------------------------------------------------------------
# The reference itself, on cases worked by hand
# ---------------------------------------------------------------------------

def test_reference_on_hand_worked_cases():
    c = np.array([10.0, 3.0])
    a, b = np.array([0.0, 0.0]), np.array([20.0, 0.0])
    assert ref.segment_distance(c, a, b) == 3.0
    assert ref.segment_distance(np.array([25.0, 12.0]), a, b) == 13.0
    assert ref.segment_distance(np.array([-3.0, 4.0]), a, b) == 5.0
    assert ref.segment_distance(np.array([3.0, 4.0]), a, a) == 5.0
    # Two UAVs on perpendicular courses meet at tau = 1/2.
    pj = np.array([[-10.0, 0.0], [10.0, 0.0], [30.0, 0.0]])
    pl = np.array([[0.0, -10.0], [0.0, 10.0], [0.0, 30.0]])
    m = ref.closest_approach(pj, pl)
    assert m[0] == 0.0 and math.isclose(m[1], math.hypot(10.0, 10.0))
    # Parallel at constant offset: the distance itself.
    assert ref.closest_approach(pj, pj + [0.0, 7.0]).tolist() == [7.0, 7.0]
    # Receding: the start of the step.
    assert ref.closest_approach(pj[1:], pl[1:])[0] == math.hypot(10.0, 10.0)


# ---------------------------------------------------------------------------
# evaluate: the segments, not only the samples
# ---------------------------------------------------------------------------

# Each cut happens in step 1 or 2 (whose segments the controls move), so a
# feasible plan exists; the all-zero plan cuts it.
CORNER = scenario("corner", [uav(0.0, 0.0, 0.0)], [disc(30.0, 3.0, 4.0)])
CROSS = scenario("cross", [uav(-50.0, 0.0, 0.0), uav(0.0, -50.0, 90.0)], sep=10.0, horizon=4)
# The same crossing one step sooner: no plan avoids it (the UAVs cannot turn
# away in one step); the least violation, by brute force over the first
# step's controls at a grid of 11 x 11 per UAV (the later steps do not move
# step 1), is reached at the bounds.
CROSS_SOON = scenario("cross-soon", [uav(-30.0, 0.0, 0.0), uav(0.0, -30.0, 90.0)], sep=10.0)
WIND = scenario("wind-drift", [uav(0.0, 0.0, 0.0, speed=10.0, speed_min=5.0)],
                [disc(16.0, 13.0, 2.5)], wind=(0.0, 10.0))


@pytest.mark.parametrize("d,expected", [
    (CORNER, 1.0),                      # segment 1 passes 3 m from the centre, r = 4
    (CROSS, 10.0),                      # the UAVs meet half-way through step 2
    (CROSS_SOON, 10.0),                 # the UAVs meet half-way through step 1
    (WIND, 2.5 - 3.0 / math.sqrt(2.0)),  # the wind pushes the path onto the line y = x
])
def test_samples_clear_but_segment_not(cli_json, tmp_path, d, expected):
    sc, (plan,) = write(tmp_path, d["name"], d, [zero_plan(d)])
    env = ref.env_from_dict(d)
    pos = ref.rollout(env, zero_plan(d))
    # Every sampled position is clear: v2 would call this plan feasible.
    assert ref.sampled_shortfall(env, pos) < 0.0
    chk = ref.check_path(env, pos)
    assert math.isclose(chk.violation, expected, rel_tol=1e-12, abs_tol=1e-12)
    out = evaluated(cli_json, sc, plan)
    assert np.allclose(cli_positions(out), pos, rtol=0.0, atol=1e-9)
    assert out["feasible"] is False
    assert_agrees(out, chk, d["name"])


def test_wind_is_what_breaks_it(cli_json, tmp_path):
    calm = dict(WIND, name="calm")
    del calm["wind"]
    sc, (plan,) = write(tmp_path, "calm", calm, [zero_plan(calm)])
    out = evaluated(cli_json, sc, plan)
    assert out["feasible"] is True and out["violation"] == 0.0
    assert ref.check_plan(ref.env_from_dict(calm), zero_plan(calm)).feasible


MANY = [
    scenario("three-sep-wind",
             [uav(0.0, 0.0, 0.0), uav(0.0, 60.0, -10.0), uav(-40.0, 120.0, -30.0)],
             [disc(70.0, 15.0, 12.0), disc(60.0, 75.0, 10.0), disc(120.0, 40.0, 15.0, no_fly=False),
              disc(30.0, 100.0, 8.0, occludes=False), disc(140.0, 110.0, 14.0)],
             horizon=8, wind=(1.5, -2.0), sep=35.0,
             targets=[target(120.0, 40.0), target(150.0, 90.0)]),
    scenario("corridor",
             [uav(0.0, 0.0, 0.0, speed=15.0)],
             [disc(60.0, 22.0, 16.0), disc(60.0, -22.0, 16.0)],
             horizon=8, targets=[target(140.0, 0.0)]),
    scenario("crossing-pair",
             [uav(0.0, 0.0, 45.0), uav(0.0, 100.0, -45.0)],
             [disc(55.0, 50.0, 6.0, occludes=False)], horizon=6, sep=12.0, wind=(-1.0, 0.5),
             targets=[target(90.0, 60.0)]),
]


@pytest.mark.parametrize("d", MANY, ids=[d["name"] for d in MANY])
def test_evaluate_equals_reference_on_random_plans(cli_json, tmp_path, d):
    rng = np.random.default_rng(25)
    plans = [zero_plan(d)] + [random_plan(d, rng) for _ in range(40)]
    sc, files = write(tmp_path, d["name"], d, plans)
    env = ref.env_from_dict(d)
    kinds = {"feasible": 0, "infeasible": 0, "samples clear, path not": 0}
    for i, (p, f) in enumerate(zip(plans, files)):
        pos = ref.rollout(env, p)
        chk = ref.check_path(env, pos)
        out = evaluated(cli_json, sc, f)
        assert np.allclose(cli_positions(out), pos, rtol=0.0, atol=1e-9), f"plan {i}"
        assert_agrees(out, chk, f"{d['name']} plan {i}")
        kinds["feasible" if chk.feasible else "infeasible"] += 1
        if not chk.feasible and ref.sampled_shortfall(env, pos) <= 0.0:
            kinds["samples clear, path not"] += 1
    # The plans exercise both outcomes.
    assert kinds["feasible"] > 0 and kinds["infeasible"] > 0, kinds


def test_segment_cases_in_the_random_plans(tmp_path):
    """Among the random plans of the scenarios above, some have every
    sample clear and a segment not (so the comparison above covers them)."""
    n = 0
    for d in MANY:
        rng = np.random.default_rng(25)
        env = ref.env_from_dict(d)
        for p in [zero_plan(d)] + [random_plan(d, rng) for _ in range(40)]:
            pos = ref.rollout(env, p)
            n += (not ref.check_path(env, pos).feasible) and ref.sampled_shortfall(env, pos) <= 0.0
    assert n > 0


# ---------------------------------------------------------------------------
# plan: the returned plan's feasibility and violation
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("d", MANY + [CORNER, CROSS, WIND], ids=lambda d: d["name"])
@pytest.mark.parametrize("flags", [["--solver", "multistart", "--starts", "4", "--seed", "2"],
                                   ["--solver", "local"]], ids=["multistart", "local"])
def test_plan_reports_the_reference_violation(cli_json, tmp_path, d, flags):
    sc, _ = write(tmp_path, d["name"], d)
    out = cli_json("plan", "--scenario", sc, "--threads", "1", *flags)
    chk = ref.check_plan(ref.env_from_dict(d), out["controls"])
    assert_agrees(out, chk, d["name"])
    # A feasible plan exists for every one of these scenarios.
    assert out["feasible"] is True, (d["name"], out["violation"])


def least_violation_cross_soon() -> float:
    env = ref.env_from_dict(CROSS_SOON)
    grid = np.linspace(-1.0, 1.0, 11)
    rest = [{"accel": 0.0, "bank_deg": 0.0}] * (CROSS_SOON["horizon"] - 1)
    best = math.inf
    for a0 in grid:
        for b0 in grid:
            for a1 in grid:
                for b1 in grid:
                    plan = [[{"accel": 3.0 * a0, "bank_deg": 30.0 * b0}] + rest,
                            [{"accel": 3.0 * a1, "bank_deg": 30.0 * b1}] + rest]
                    best = min(best, ref.check_plan(env, plan).violation)
    return best


@pytest.mark.parametrize("flags", [["--solver", "multistart", "--starts", "4", "--seed", "2"],
                                   ["--solver", "local"]], ids=["multistart", "local"])
def test_plan_without_a_feasible_plan_reports_its_violation(cli_json, tmp_path, flags):
    sc, _ = write(tmp_path, "cross-soon", CROSS_SOON)
    out = cli_json("plan", "--scenario", sc, "--threads", "1", *flags)
    chk = ref.check_plan(ref.env_from_dict(CROSS_SOON), out["controls"])
    assert_agrees(out, chk, "cross-soon")
    assert out["feasible"] is False
    # No plan of the grid violates less than the one returned, beyond the
    # grid's resolution (the least violation sits at the bounds).
    assert out["violation"] <= least_violation_cross_soon() + 1e-6


@pytest.mark.parametrize("d", [CORNER, WIND], ids=lambda d: d["name"])
@pytest.mark.parametrize("solver", ["tree", "beam"])
def test_discrete_solvers_keep_only_whole_path_feasible_nodes(cli_json, tmp_path, d, solver):
    """The tree (every node, H = 3, 9 actions a step) and the beam return a
    plan whose every segment is clear, though the all-zero plan of the
    action set cuts the disc between two clear samples."""
    sc, _ = write(tmp_path, d["name"], d)
    flags = ["--k", "4"] if solver == "beam" else []
    out = cli_json("plan", "--scenario", sc, "--solver", solver, *flags)
    chk = ref.check_plan(ref.env_from_dict(d), out["controls"])
    assert_agrees(out, chk, d["name"])
    assert out["feasible"] is True and chk.feasible


# ---------------------------------------------------------------------------
# simulate: the segments flown on urban
# ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def urban_run(cli_json, tmp_path_factory) -> tuple:
    out_dir = tmp_path_factory.mktemp("urban")
    summary = cli_json("simulate", "--preset", "urban", "--steps", "30", "--threads", "1",
                 "--out", out_dir)
    with open(out_dir / "steps.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return summary, rows


def _uav_track(rows: List[Dict[str, str]], n_uav: int, col: str) -> np.ndarray:
    return np.array([[float(r[f"uav{j}_{col}"]) for r in rows] for j in range(n_uav)])


def test_urban_closed_loop_flies_straight_segments(urban_run):
    """The positions in steps.csv follow the kinematics in the wind: the
    path of each step is the segment between consecutive rows."""
    _, rows = urban_run
    env = ref.env_from_toml(URBAN.read_text())
    n = len(env.uavs)
    x, y = _uav_track(rows, n, "x_m"), _uav_track(rows, n, "y_m")
    V, th = _uav_track(rows, n, "speed_mps"), np.radians(_uav_track(rows, n, "heading_deg"))
    T = env.dt
    assert len(rows) == 31
    assert np.allclose(x[:, 1:], x[:, :-1] + (V[:, :-1] * np.cos(th[:, :-1]) + env.wind[0]) * T,
                       rtol=0.0, atol=1e-9)
    assert np.allclose(y[:, 1:], y[:, :-1] + (V[:, :-1] * np.sin(th[:, :-1]) + env.wind[1]) * T,
                       rtol=0.0, atol=1e-9)


def test_urban_closed_loop_is_safe_between_samples(urban_run):
    summary, rows = urban_run
    env = ref.env_from_toml(URBAN.read_text())
    n = len(env.uavs)
    pos = np.stack([_uav_track(rows, n, "x_m"), _uav_track(rows, n, "y_m")], axis=-1)
    chk = ref.check_path(env, pos)
    clearance, margin = chk.clearance, chk.separation_margin
    assert clearance is not None and margin is not None
    # Never inside a no-fly disc, never closer than min_separation, at any
    # instant of any step.
    assert clearance.min() >= 0.0, (int(clearance.argmin()), float(clearance.min()))
    assert margin.min() >= 0.0, (int(margin.argmin()), float(margin.min()))
    # The CSV's columns are those of the segments flown: row k (k >= 1)
    # covers the step from row k - 1 to row k; row 0 the initial positions.
    c_csv = np.array([float(r["clearance_m"]) for r in rows])
    s_csv = np.array([float(r["separation_margin_m"]) for r in rows])
    p0 = np.repeat(pos[:, :1], 2, axis=1)
    chk0 = ref.check_path(env, p0)
    assert abs(c_csv[0] - chk0.clearance[0]) <= TOL
    assert abs(s_csv[0] - chk0.separation_margin[0]) <= TOL
    assert np.allclose(c_csv[1:], clearance, rtol=0.0, atol=TOL)
    assert np.allclose(s_csv[1:], margin, rtol=0.0, atol=TOL)
    # The run's minima.
    assert abs(summary["min_clearance_m"] - c_csv.min()) <= TOL
    assert abs(summary["min_separation_margin_m"] - s_csv.min()) <= TOL
