#!/usr/bin/env python3
"""SCIP on the continuous NBO problem, side by side with `uavtrack plan --solver global`.

Run through `bash bench/peers/run.sh --global [options]` (it sets up the
Python environment). For each horizon H and time limit T it

1. writes the continuous problem of the scenario (default preset `paper`)
   at horizon H as a PySCIPOpt model (see `build_model`) and runs SCIP with
   `limits/time = T` and `limits/gap` = the same relative gap target as
   uavtrack (1e-4), recording SCIP's dual bound, primal (incumbent) value,
   status and node count;
2. runs `uavtrack plan --preset P --horizon H --solver global --time-limit T
   --json` and records its `lower_bound`, `objective`, `gap`, status and
   node count;
3. turns SCIP's incumbent into a plan file (spec §7) and checks that
   `uavtrack evaluate` and the numpy J (`nbo.objective_numpy`) give the J
   SCIP reports.

Output: bench/peers/out/scip_global.md (Markdown table, also printed) and
out/scip_global.json (every number); SCIP's plans in out/scip_global/.

The model (speeds formulation, spec §1; the clamp of the speed is
equivalent to speeds V_1..V_{H-1} in [speed_min, speed_max] with
|V_k - V_{k-1}| <= accel_max T, and J depends on the controls only through
the speeds and banks):

* per UAV and step k: speed V_k (V_0 fixed), t_k = tan(bank_k) in
  [-tan(bank_max), tan(bank_max)] (tan is increasing, so the box of banks
  is the box of t), heading theta_k, position (x_k, y_k), c_k = cos(theta_k),
  s_k = sin(theta_k) (SCIP's trigonometric expressions), with
  (theta_{k+1} - theta_k) V_k = g T t_k and x_{k+1} = x_k + T V_k c_k,
  y_{k+1} = y_k + T V_k s_k;
* per UAV, target and step: slant range rho (rho^2 = |d|^2 + h^2,
  rho >= h), its inverse r (r rho = 1) and the three entries of the
  measurement covariance R as variables:
  R = sc^2 I + m d d^T with sa = floor + range_noise rho,
  sc = floor + bearing_noise rho and
  m = (sa^2 - sc^2) / rho^2 = (range_noise - bearing_noise)(2 floor r
  + range_noise + bearing_noise);
* per target and step, the Kalman step in gain form, one measurement after
  the other (spec §3 allows sequential updates): the prediction
  Pp = F P F^T + Q is linear in P; S = Pp[0:2, 0:2] + R; the gain K (4x2
  variables) solves K S = Pp[:, 0:2] (8 bilinear equalities); the
  posterior (10 variables, the upper triangle) is P = Pp - K Pp[0:2, :]
  (10 bilinear equalities). Given the controls every variable is fixed by
  these equalities, so the model's optimum is J's;
* objective: the sum over steps and targets of trace(P) (or of the
  position block, objective kind "position"), linear.

Every variable has finite bounds derived from the scenario (reachable
ranges of position and heading, the prediction-only covariance as an upper
bound of every posterior); the bounds are valid for every control in the
box, so they do not cut the problem. SCIP's dual bound is valid up to its
feasibility tolerance (numerics/feastol, default 1e-6, absolute on each
equality): it is a bound on a relaxation of the equalities by that
tolerance, not a certificate in exact arithmetic.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import math
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE))
import nbo  # noqa: E402

GAP = 1e-4            # relative gap target of both solvers
J_TOL = 1e-6          # SCIP's J against uavtrack evaluate and numpy, relative


# ---------------------------------------------------------------------------
# The model
# ---------------------------------------------------------------------------

def _prediction_only(sc: nbo.Scenario) -> list[list[np.ndarray]]:
    """Per target, the covariances P̄_1..P̄_H with no measurement (upper bounds)."""
    out = []
    for tgt in sc.targets:
        P, Q, seq = tgt.P0, sc.Q(tgt.q), []
        for _ in range(sc.horizon):
            P = sc.F @ P @ sc.F.T + Q
            seq.append(P)
        out.append(seq)
    return out


def build_model(sc: nbo.Scenario):
    """The continuous NBO problem as a PySCIPOpt model (see the module docs).

    Returns (model, handles) with handles["speed"][j][k] (k = 1..H-1) and
    handles["tan"][j][k] (k = 0..H-2), the variables a plan is read from.
    """
    import pyscipopt
    from pyscipopt import cos, sin

    m = pyscipopt.Model(f"nbo_{sc.name}_H{sc.horizon}")
    H, T, g = sc.horizon, sc.dt, sc.gravity
    F = sc.F
    big = _prediction_only(sc)

    def var(name, lb, ub):
        return m.addVar(name=name, vtype="C", lb=float(lb), ub=float(ub))

    # Kinematics: positions at steps 1..H use the state at steps 0..H-1.
    pos = []          # pos[j][k] = (x, y) at step k+1, k = 0..H-1 (expr or var)
    speeds, tans = [], []
    for j, u in enumerate(sc.uavs):
        V = [u.speed]
        t = []
        for k in range(1, H):
            V.append(var(f"V_{j}_{k}", u.speed_min, u.speed_max))
            m.addCons(V[k] - V[k - 1] <= u.accel_max * T, name=f"acc_up_{j}_{k}")
            m.addCons(V[k - 1] - V[k] <= u.accel_max * T, name=f"acc_dn_{j}_{k}")
        tb = math.tan(u.bank_max)
        for k in range(H - 1):
            t.append(var(f"t_{j}_{k}", -tb, tb))
        rate = g * T * tb / u.speed_min     # largest heading change per step
        th = [u.heading]
        for k in range(1, H):
            th.append(var(f"theta_{j}_{k}", u.heading - k * rate, u.heading + k * rate))
            m.addCons((th[k] - th[k - 1]) * V[k - 1] == g * T * t[k - 1], name=f"turn_{j}_{k}")
        x, y = u.x, u.y
        seq = []
        for k in range(H):
            if k == 0:
                x = x + T * u.speed * math.cos(u.heading)
                y = y + T * u.speed * math.sin(u.heading)
            else:
                c = var(f"c_{j}_{k}", -1, 1)
                s = var(f"s_{j}_{k}", -1, 1)
                m.addCons(c == cos(th[k]), name=f"cos_{j}_{k}")
                m.addCons(s == sin(th[k]), name=f"sin_{j}_{k}")
                reach = (k + 1) * u.speed_max * T
                xn = var(f"x_{j}_{k + 1}", u.x - reach, u.x + reach)
                yn = var(f"y_{j}_{k + 1}", u.y - reach, u.y + reach)
                m.addCons(xn == x + T * V[k] * c, name=f"x_{j}_{k + 1}")
                m.addCons(yn == y + T * V[k] * s, name=f"y_{j}_{k + 1}")
                x, y = xn, yn
            seq.append((x, y))
        pos.append(seq)
        speeds.append(V[1:])
        tans.append(t)

    # Sensor and Kalman step.
    idx = [(a, b) for a in range(4) for b in range(a, 4)]
    objective = 0
    for i, tgt in enumerate(sc.targets):
        Q = sc.Q(tgt.q)
        xi = tgt.xi0
        P = [[float(tgt.P0[a, b]) for b in range(4)] for a in range(4)]
        for k in range(H):
            xi = F @ xi
            Pb = big[i][k]
            sd = np.sqrt(np.diag(Pb))
            # Prediction (linear): Pp = F P F^T + Q.
            Pp = [[sum(F[a, p] * F[b, q] * P[p][q] for p in range(4) for q in range(4)) + Q[a, b]
                   for b in range(4)] for a in range(4)]
            for j, u in enumerate(sc.uavs):
                ux, uy = pos[j][k]
                dx = float(xi[0]) - ux
                dy = float(xi[1]) - uy
                if isinstance(ux, float):
                    dmax = math.hypot(dx, dy)
                else:
                    reach = (k + 1) * u.speed_max * T
                    dmax = math.hypot(xi[0] - u.x, xi[1] - u.y) + math.sqrt(2) * reach
                h = u.altitude
                rmax = math.sqrt(dmax ** 2 + h ** 2)
                rn, bn, fl = u.range_noise, u.bearing_noise, u.floor
                tag = f"{i}_{j}_{k + 1}"
                rho = var(f"rho_{tag}", h, rmax)
                rinv = var(f"rinv_{tag}", 1.0 / rmax, 1.0 / h)
                m.addCons(rho * rho == dx * dx + dy * dy + h * h, name=f"rho_{tag}")
                m.addCons(rho * rinv == 1, name=f"rinv_{tag}")
                sa = fl + rn * rho
                scs = fl + bn * rho
                mm = (rn - bn) * (2 * fl * rinv + rn + bn)
                s_lo = min(fl + rn * h, fl + bn * h) ** 2
                s_hi = max(fl + rn * rmax, fl + bn * rmax) ** 2
                r11 = var(f"R11_{tag}", s_lo, s_hi)
                r22 = var(f"R22_{tag}", s_lo, s_hi)
                r12 = var(f"R12_{tag}", -s_hi, s_hi)
                m.addCons(r11 == scs * scs + mm * dx * dx, name=f"R11_{tag}")
                m.addCons(r22 == scs * scs + mm * dy * dy, name=f"R22_{tag}")
                m.addCons(r12 == mm * dx * dy, name=f"R12_{tag}")
                # Gain: K S = Pp[:, 0:2], S = Pp[0:2, 0:2] + R.
                S = [[Pp[0][0] + r11, Pp[0][1] + r12], [Pp[1][0] + r12, Pp[1][1] + r22]]
                # |K[a, :]| <= |Pp[a, 0:2]| / lambda_min(S) and Pp <= P̄ (Loewner).
                kb = [float(np.sqrt(Pb[a, a] * (Pb[0, 0] + Pb[1, 1])) / s_lo) for a in range(4)]
                K = [[var(f"K{a}{c}_{tag}", -kb[a], kb[a]) for c in range(2)] for a in range(4)]
                for a in range(4):
                    for c in range(2):
                        m.addCons(K[a][0] * S[0][c] + K[a][1] * S[1][c] == Pp[a][c],
                                  name=f"gain{a}{c}_{tag}")
                # Posterior: P = Pp - K Pp[0:2, :] (upper triangle).
                Pn = [[None] * 4 for _ in range(4)]
                for a, b in idx:
                    lo = 0.0 if a == b else -sd[a] * sd[b]
                    v = var(f"P{a}{b}_{tag}", lo, sd[a] * sd[b])
                    m.addCons(v == Pp[a][b] - K[a][0] * Pp[0][b] - K[a][1] * Pp[1][b],
                              name=f"post{a}{b}_{tag}")
                    Pn[a][b] = Pn[b][a] = v
                Pp = Pn
            P = Pp
            diag = range(4) if sc.kind == "trace" else range(2)
            objective = objective + sum(P[a][a] for a in diag)
    m.setObjective(objective, "minimize")
    return m, {"speed": speeds, "tan": tans}


def plan_from_solution(m, handles, sc: nbo.Scenario, sol) -> list:
    """SCIP's solution -> plan JSON "controls" (accel from the speeds, bank = atan t)."""
    H, T = sc.horizon, sc.dt
    out = []
    for j, u in enumerate(sc.uavs):
        V = [u.speed] + [m.getSolVal(sol, v) for v in handles["speed"][j]]
        t = [m.getSolVal(sol, v) for v in handles["tan"][j]] + [0.0]
        seq = []
        for k in range(H):
            a = (V[k + 1] - V[k]) / T if k + 1 < H else 0.0
            a = min(max(a, -u.accel_max), u.accel_max)
            b = math.degrees(math.atan(t[k]))
            b = min(max(b, -u.bank_max_deg), u.bank_max_deg)
            seq.append({"accel": a, "bank_deg": b})
        out.append(seq)
    return out


def scip_worker(toml_path: str, horizon: int, time_limit: float, plan_path: str) -> dict:
    """Build and solve one model; write SCIP's best plan to plan_path."""
    sc = nbo.load_scenario(toml_path).with_horizon(horizon)
    t0 = time.perf_counter()
    m, handles = build_model(sc)
    build_s = time.perf_counter() - t0
    m.hideOutput()
    m.setParam("limits/time", float(time_limit))
    m.setParam("limits/gap", GAP)
    m.setParam("parallel/maxnthreads", 1)
    m.optimize()
    out = {"status": m.getStatus(), "time_s": m.getSolvingTime(), "build_s": build_s,
           "n_vars": m.getNVars(), "n_conss": m.getNConss(), "nodes": m.getNNodes(),
           "n_sols": m.getNSols(), "dual_bound": m.getDualbound(),
           "feastol": m.getParam("numerics/feastol")}
    if m.getNSols() > 0:
        sol = m.getBestSol()
        out["objective"] = m.getObjVal()
        out["gap"] = m.getGap()
        controls = plan_from_solution(m, handles, sc, sol)
        Path(plan_path).write_text(json.dumps({"controls": controls}, indent=1))
        out["plan"] = plan_path
        out["objective_numpy"] = nbo.objective_numpy(sc, nbo.plan_to_flat(controls, sc))
    return out


def scip_solve(toml_path: Path, horizon: int, time_limit: float, plan_path: Path) -> dict:
    """Run scip_worker in a child process; hard stop at 2x the limit + 60 s."""
    cmd = [sys.executable, __file__, "--worker", str(toml_path), str(horizon), str(time_limit),
           str(plan_path)]
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=2 * time_limit + 60)
    except subprocess.TimeoutExpired:
        return {"status": "killed (no answer within 2x the time limit + 60 s)",
                "time_s": time.perf_counter() - t0}
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("{")]
    if p.returncode != 0 or not lines:
        err = (p.stderr.strip().splitlines() or ["no output"])[-1]
        return {"status": f"error (exit {p.returncode}): {err}", "time_s": time.perf_counter() - t0}
    return json.loads(lines[-1])


# ---------------------------------------------------------------------------
# uavtrack
# ---------------------------------------------------------------------------

def uavtrack_json(binary: Path, *args, timeout: float) -> dict:
    cmd = [str(binary), *map(str, args), "--json"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: exit {p.returncode}: {p.stderr.strip()}")
    return json.loads(p.stdout)


def uavtrack_global(binary: Path, preset: str, horizon: int, time_limit: float,
                    threads: int) -> dict:
    d = uavtrack_json(binary, "--threads", threads, "plan", "--preset", preset,
                      "--horizon", horizon, "--solver", "global", "--gap", GAP,
                      "--time-limit", time_limit, timeout=2 * time_limit + 120)
    return {k: d.get(k) for k in ("objective", "lower_bound", "gap", "status", "global_status",
                                  "nodes_expanded", "max_open", "solve_time_s", "root_objective")}


# ---------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------

def machine() -> dict:
    cpu = platform.processor() or "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "os": platform.platform(),
            "python": platform.python_version()}


def loadavg() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "?"


def fmt(v, spec=".6f") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return format(v, spec)


def render(meta: dict, rows: list) -> str:
    L = []
    w = L.append
    w(f"Run {meta['started']} – {meta['finished']} UTC on {meta['machine']['cpu']} "
      f"({meta['machine']['cores']} cores, shared), load average {meta['load_before']} before, "
      f"{meta['load_after']} after. {meta['uavtrack']} (commit {meta['commit']}), "
      f"SCIP {meta['scip']} (PySCIPOpt {meta['pyscipopt']}, one thread), Python "
      f"{meta['machine']['python']}. Both with the relative gap target {GAP:g}; uavtrack with "
      f"`--threads {meta['threads']}`. Command: `{meta['command']}`.\n")
    w("| H | limit | SCIP dual bound | SCIP primal | SCIP gap | SCIP status | SCIP nodes "
      "| uavtrack lower bound | uavtrack J | uavtrack gap | uavtrack status | uavtrack nodes "
      "| SCIP J by `evaluate` (rel. diff) |")
    w("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        s, u = r["scip"], r["uavtrack"]
        sg = None
        if s.get("objective") is not None and s.get("dual_bound") is not None:
            sg = (s["objective"] - s["dual_bound"]) / abs(s["objective"])
        ev = r.get("evaluate")
        evs = "—"
        if ev is not None:
            evs = f"{ev:.6f} ({r['evaluate_rel']:.1e})"
        w(f"| {r['H']} | {r['limit']:g} s | {fmt(s.get('dual_bound'))} | {fmt(s.get('objective'))} "
          f"| {fmt(sg, '.1e')} | {s.get('status')} | {s.get('nodes', '—')} "
          f"| {fmt(u.get('lower_bound'))} | {fmt(u.get('objective'))} | {fmt(u.get('gap'), '.1e')} "
          f"| {u.get('global_status', u.get('status'))} | {u.get('nodes_expanded', '—')} | {evs} |")
    return "\n".join(L) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--preset", default="paper")
    ap.add_argument("--horizons", default="3,4,5,6", help="comma-separated")
    ap.add_argument("--limits", default="10,60", help="time limits (s), comma-separated")
    ap.add_argument("--threads", type=int, default=1, help="uavtrack --threads")
    ap.add_argument("--binary", default=str(ROOT / "target" / "release" / "uavtrack"))
    ap.add_argument("--out", default=str(HERE / "out"))
    ap.add_argument("--worker", nargs=4, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        toml, hz, tl, plan = args.worker
        print(json.dumps(scip_worker(toml, int(hz), float(tl), plan)))
        return 0
    import pyscipopt

    binary = Path(args.binary)
    out = Path(args.out)
    (out / "scip_global").mkdir(parents=True, exist_ok=True)
    toml = out / "scip_global" / f"{args.preset}.toml"
    toml.write_text(subprocess.run([str(binary), "preset", args.preset], capture_output=True,
                                   text=True, check=True).stdout)
    horizons = [int(h) for h in args.horizons.split(",")]
    limits = [float(t) for t in args.limits.split(",")]
    version = subprocess.run([str(binary), "--version"], capture_output=True,
                             text=True).stdout.strip()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                            capture_output=True, text=True).stdout.strip()
    meta = {"started": dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M"),
            "machine": machine(), "load_before": loadavg(), "uavtrack": version,
            "commit": commit, "scip": str(pyscipopt.Model().version()),
            "pyscipopt": pyscipopt.__version__, "threads": args.threads,
            "command": "bash bench/peers/run.sh --global " + " ".join(sys.argv[1:])}
    rows = []
    for H in horizons:
        for T in limits:
            plan = out / "scip_global" / f"{args.preset}_H{H}_T{T:g}.json"
            print(f"H = {H}, {T:g} s: SCIP ...", file=sys.stderr, flush=True)
            s = scip_solve(toml, H, T, plan)
            print(f"  SCIP {s.get('status')} dual {s.get('dual_bound')} primal "
                  f"{s.get('objective')}; uavtrack ...", file=sys.stderr, flush=True)
            try:
                u = uavtrack_global(binary, args.preset, H, T, args.threads)
            except Exception as e:  # noqa: BLE001
                u = {"status": f"error: {e}"}
            print(f"  uavtrack {u.get('status')} lb {u.get('lower_bound')} J {u.get('objective')}",
                  file=sys.stderr, flush=True)
            row = {"H": H, "limit": T, "scip": s, "uavtrack": u}
            if s.get("plan"):
                ev = uavtrack_json(binary, "evaluate", "--preset", args.preset, "--horizon", H,
                                   "--plan", s["plan"], timeout=60)["objective"]
                row["evaluate"] = ev
                row["evaluate_rel"] = abs(ev - s["objective"]) / abs(ev)
                row["numpy_rel"] = abs(s["objective_numpy"] - ev) / abs(ev)
            rows.append(row)
    meta["finished"] = dt.datetime.now(dt.timezone.utc).strftime("%H:%M")
    meta["load_after"] = loadavg()
    md = render(meta, rows)
    (out / "scip_global.md").write_text(md)
    (out / "scip_global.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))
    print(md)
    bad = [r for r in rows if r.get("evaluate_rel", 0.0) > J_TOL]
    for r in bad:
        print(f"H = {r['H']}, {r['limit']:g} s: SCIP's J {r['scip']['objective']} differs from "
              f"uavtrack evaluate {r['evaluate']} by {r['evaluate_rel']:.1e} (> {J_TOL:g})",
              file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
