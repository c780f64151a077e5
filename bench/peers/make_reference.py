#!/usr/bin/env python3
"""Generate crates/uavtrack/tests/data/reference_objective.json.

Each case holds a scenario (full TOML text), a plan (plan JSON "controls"
shape, degrees) and the NBO objective of that plan computed independently of
uavtrack:

* "objective" and "step_costs": filterpy's KalmanFilter (Joseph-form update,
  one sequential update per UAV);
* "objective_numpy": plain numpy information-form recursion.

Both must agree to 1e-12 relative, and the CasADi expression used by the
benchmark harness is checked against them too; the script stops if not.

Usage (from the repository root):
    bench/peers/.venv/bin/python bench/peers/make_reference.py
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import nbo  # noqa: E402

ROOT = HERE.parent.parent
OUT_DIR = ROOT / "crates" / "uavtrack" / "tests" / "data"
REL_TOL = 1e-12


def random_plan(sc: nbo.Scenario, rng, mode: str) -> list:
    """A plan inside the bounds. mode: uniform | up | down | updown | extreme."""
    H = sc.horizon
    plan = []
    for uav in sc.uavs:
        seq = []
        for k in range(H):
            if mode == "uniform":
                a = round(float(rng.uniform(-uav.accel_max, uav.accel_max)), 6)
                b = round(float(rng.uniform(-uav.bank_max_deg, uav.bank_max_deg)), 6)
            elif mode == "up":
                a = uav.accel_max
                b = round(float(rng.uniform(-uav.bank_max_deg, uav.bank_max_deg)), 6)
            elif mode == "down":
                a = -uav.accel_max
                b = round(float(rng.uniform(-uav.bank_max_deg, uav.bank_max_deg)), 6)
            elif mode == "updown":
                a = uav.accel_max if k < (H + 1) // 2 else -uav.accel_max
                b = uav.bank_max_deg if k % 2 == 0 else -uav.bank_max_deg
            elif mode == "extreme":
                a = float(rng.choice([-uav.accel_max, uav.accel_max]))
                b = float(rng.choice([-uav.bank_max_deg, uav.bank_max_deg]))
            else:
                raise ValueError(mode)
            seq.append({"accel": a, "bank_deg": b})
        plan.append(seq)
    return plan


def zero_plan(sc: nbo.Scenario) -> list:
    return [[{"accel": 0.0, "bank_deg": 0.0} for _ in range(sc.horizon)] for _ in sc.uavs]


def speed_clamp_binds(sc: nbo.Scenario, u) -> bool:
    H = sc.horizon
    u = np.asarray(u).reshape(sc.n_uav, H, 2)
    for j, uav in enumerate(sc.uavs):
        V = uav.speed
        for k in range(H):
            raw = V + u[j, k, 0] * sc.dt
            if raw < uav.speed_min or raw > uav.speed_max:
                return True
            V = min(max(raw, uav.speed_min), uav.speed_max)
    return False


def make_case(name: str, toml_text: str, plan: list, casadi_fns: dict) -> dict:
    sc = nbo.parse_scenario(toml_text)
    u = nbo.plan_to_flat(plan, sc)
    J_f, steps_f = nbo.objective_filterpy(sc, u, return_steps=True)
    J_n, steps_n = nbo.objective_numpy(sc, u, return_steps=True)
    if toml_text not in casadi_fns:
        casadi_fns[toml_text] = nbo.casadi_function(sc)
    J_c = float(casadi_fns[toml_text](u)[0])
    for label, other in (("numpy", J_n), ("casadi", J_c)):
        rel = abs(other - J_f) / abs(J_f)
        if rel > REL_TOL:
            raise SystemExit(f"{name}: filterpy and {label} differ by {rel:.3e} relative")
    if np.max(np.abs(steps_f - steps_n) / np.abs(steps_f)) > REL_TOL:
        raise SystemExit(f"{name}: step costs differ")
    return {"name": name, "scenario_toml": toml_text, "controls": plan,
            "objective": J_f, "step_costs": [float(c) for c in steps_f],
            "objective_numpy": J_n,
            "_clamp": speed_clamp_binds(sc, u)}


def main() -> None:
    import filterpy

    casadi_fns: dict = {}
    cases = []
    rng = np.random.default_rng(20240601)

    paper = (HERE / "scenarios" / "paper.toml").read_text()
    team = (HERE / "scenarios" / "team.toml").read_text()
    sc_paper = nbo.parse_scenario(paper)
    sc_team = nbo.parse_scenario(team)

    cases.append(make_case("paper-zero", paper, zero_plan(sc_paper), casadi_fns))
    for i in range(3):
        cases.append(make_case(f"paper-random-{i}", paper,
                               random_plan(sc_paper, rng, "uniform"), casadi_fns))
    cases.append(make_case("paper-speed-clamp-up", paper,
                           random_plan(sc_paper, rng, "up"), casadi_fns))
    cases.append(make_case("paper-speed-clamp-down", paper,
                           random_plan(sc_paper, rng, "down"), casadi_fns))
    for i in range(3):
        cases.append(make_case(f"team-random-{i}", team,
                               random_plan(sc_team, rng, "uniform"), casadi_fns))

    modes = ["uniform", "up", "down", "updown", "extreme", "uniform"]
    dts = [1.0, 0.5, 1.0, 2.0, 1.0, 0.25]
    for i in range(12):
        seed = 1000 + i
        d = nbo.random_scenario_dict(
            seed, n_uav=(1, 3), n_target=(1, 3),
            horizon=int(np.random.default_rng(seed + 7).integers(3, 13)),
            kinds=("trace", "position"),
            custom_sensor_prob=1.0 if i in (3, 9) else 0.2,
            custom_gravity_prob=1.0 if i in (3, 9) else 0.2,
            name=f"reference-random-{i}")
        d["dt"] = dts[i % len(dts)]
        if i % 4 == 1:
            d["objective"]["kind"] = "position"
        elif i % 4 == 2:
            d["objective"]["kind"] = "trace"
        text = nbo.scenario_toml(d)
        sc = nbo.parse_scenario(text)
        for p, m in enumerate((modes[i % len(modes)], "uniform")):
            cases.append(make_case(f"random-{i}-plan{p}-{m}", text, random_plan(sc, rng, m),
                                   casadi_fns))

    n_clamp = sum(c.pop("_clamp") for c in cases)
    assert len({c["name"] for c in cases}) == len(cases)
    kinds = {nbo.parse_scenario(c["scenario_toml"]).kind for c in cases}
    assert kinds == {"trace", "position"}, kinds
    assert n_clamp >= 4, n_clamp

    OUT_DIR.mkdir(parents=True, exist_ok=True)
    path = OUT_DIR / "reference_objective.json"
    path.write_text(json.dumps(cases, indent=1) + "\n")
    readme = OUT_DIR / "README.md"
    readme.write_text(f"""# Test data

## reference_objective.json

Reference values of the NBO objective J for `uavtrack`'s tests, computed
outside uavtrack by `bench/peers/make_reference.py` with filterpy
{filterpy.__version__} (Kalman filter, Joseph-form updates, one sequential
update per UAV) and cross-checked against a plain numpy {np.__version__}
information-form recursion and the CasADi expression of the benchmark harness
(all three agree to 1e-12 relative, otherwise the script stops).

The file is a JSON list of {len(cases)} cases. Each case has:

- `name`;
- `scenario_toml`: the full scenario file text;
- `controls`: the plan, in the plan JSON `"controls"` shape (one list per UAV
  of H items `{{"accel": m/s^2, "bank_deg": degrees}}`);
- `objective`: J of that plan (filterpy);
- `step_costs`: the H per-step costs, each summed over the targets
  (filterpy);
- `objective_numpy`: J from the numpy recursion.

Cases: the `paper` preset with an all-zero plan, 3 random plans and 2 plans
that drive the speed into its bounds; the `team` preset (2 UAVs, 3 targets)
with 3 random plans; 12 seeded random scenarios (1-3 UAVs, 1-3 targets,
H = 3..12, dt 0.25..2 s, both objective kinds, some with custom sensor
parameters and gravity), each with 2 plans. {n_clamp} of the cases have plans
where the speed clamp binds.

Floats are written with Python's `repr` (shortest text that round-trips to
the same float64).

Regenerate from the repository root:

    bash bench/peers/run.sh --setup-only
    bench/peers/.venv/bin/python bench/peers/make_reference.py
""")
    print(f"wrote {path} ({len(cases)} cases, {n_clamp} with the speed clamp binding)")


if __name__ == "__main__":
    main()
