#!/usr/bin/env python3
"""IPOPT (CasADi) beside uavtrack's aware multi-start on the constrained
problem of spec §9 (v3): wind, occluders, no-fly discs on the whole path and
a minimum separation during every step.

Run through `bash bench/peers/run.sh --constrained` (it sets up the Python
environment). For each scenario (the `urban` preset and the constrained
scenarios of bench/peers/scenarios/constrained-*.toml):

1. `uavtrack plan --solver multistart --starts 10 --seed 1 --threads 1`:
   its plan, exact J, feasibility, time per start and in total; its 10
   starting plans ("starts"[i]["initial_controls"]) are the peer's starts.
2. IPOPT from each of those starts on the same problem written as a smooth
   NLP (module `Model` below):
   * variables: the speeds form of the controls (V_1..V_H and the banks per
     UAV, |V_k - V_{k-1}| <= accel_max T as linear constraints, J smooth in
     them; the kinematics with the wind), plus one unit vector per segment
     and constraint (see below);
   * objective: J with the smoothed occlusion of uavtrack's continuous
     solvers, each measurement's information weighted by
     v = prod_o sigma(beta (dist(c_o, [uav, target]) - r_o)),
     sigma(z) = 1 / (1 + e^-z), with the same continuation: beta = 1/w for
     w = 10, 2.5, 0.625 m (uavtrack's smoothing stages), then a sharper
     stage w = 0.156 m standing in for uavtrack's exact-visibility polish
     (IPOPT needs a smooth J); each stage starts from the previous one's
     point. Without occluders one stage (J is smooth);
   * no-fly discs on the whole path: a segment [a, b] keeps distance >= r
     from c exactly when some unit vector n has n.(a - c) >= r and
     n.(b - c) >= r (a separating line between the disc and the segment,
     which are convex); so per UAV, step and disc, variables n (|n|^2 <= 1)
     and two bilinear inequalities, smooth and exact. The separation is the
     same for the relative motion of each pair: the segment from
     p_jk - p_lk to p_j,k+1 - p_l,k+1 keeps distance >= min_separation from
     0. Both are tightened by uavtrack's constraint margin, 1e-3 m.
   The result of a start is the best stage plan (feasible first, then by
   exact J, as uavtrack ranks its stages); its exact J and feasibility are
   those `uavtrack evaluate` reports. Time: IPOPT's t_wall_total summed over
   the stages (CasADi's symbolic set-up excluded).
3. Cross-checks: the numpy exact J (with the occlusion and the wind) and the
   v3 violation of this module equal `uavtrack evaluate` at every plan; the
   CasADi J with a 0.1 mm smoothing width equals the exact J at the starts.

Writes bench/peers/constrained.json (every number) and
bench/peers/constrained.md (the table, also printed).
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import math
import os
import subprocess
import sys
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE))
import nbo  # noqa: E402
import peers  # noqa: E402

URBAN = ROOT / "crates" / "uavtrack" / "src" / "scenario" / "presets" / "urban.toml"
MARGIN = 1e-3                       # uavtrack's LocalSettings::constraint_margin (m)
WIDTHS = (10.0, 2.5, 0.625, 0.15625)  # smoothing widths of the stages (m)
XCHECK_TOL = 1e-9
GRAZE_TIE = 1e-9  # a line of sight this close to an occluder's edge: a tie (sight_graze)
TARGET_SPEEDUP = 10.0
IPOPT_OPTIONS = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "ipopt.tol": 1e-8,
    "ipopt.max_iter": 3000,
    "ipopt.hessian_approximation": "exact",
    "print_time": False,
    "record_time": True,
}


# ---------------------------------------------------------------------------
# Scenario with its environment
# ---------------------------------------------------------------------------

@dataclass
class Disc:
    c: np.ndarray
    r: float
    no_fly: bool
    occludes: bool


@dataclass
class EnvScenario:
    sc: nbo.Scenario
    wind: np.ndarray
    discs: list
    min_sep: float

    @property
    def no_fly(self):
        return [d for d in self.discs if d.no_fly]

    @property
    def occluders(self):
        return [d for d in self.discs if d.occludes]


def load(path: Path) -> EnvScenario:
    d = tomllib.loads(Path(path).read_text())
    wind = d.pop("wind", {})
    cons = d.pop("constraints", {})
    obst = d.pop("obstacle", [])
    sc = nbo.parse_scenario(nbo.scenario_toml(d))
    discs = [Disc(np.array([float(o["x"]), float(o["y"])]), float(o["radius"]),
                  bool(o.get("no_fly", True)), bool(o.get("occludes", True))) for o in obst]
    return EnvScenario(sc, np.array([float(wind.get("vx", 0.0)), float(wind.get("vy", 0.0))]),
                       discs, float(cons.get("min_separation", 0.0)))


# ---------------------------------------------------------------------------
# numpy: positions, exact J with occlusion, v3 violation
# ---------------------------------------------------------------------------

def positions(es: EnvScenario, u) -> np.ndarray:
    """Positions at steps 0..H, shape (n_uav, H + 1, 2), of box-form controls u."""
    sc = es.sc
    H, T, g = sc.horizon, sc.dt, sc.gravity
    u = np.asarray(u, dtype=float).reshape(sc.n_uav, H, 2)
    out = np.empty((sc.n_uav, H + 1, 2))
    for j, uav in enumerate(sc.uavs):
        x, y, V, th = uav.x, uav.y, uav.speed, uav.heading
        out[j, 0] = (x, y)
        for k in range(H):
            a, phi = u[j, k]
            x, y, th, V = (x + (V * math.cos(th) + es.wind[0]) * T,
                           y + (V * math.sin(th) + es.wind[1]) * T,
                           th + g * T * math.tan(phi) / V,
                           min(max(V + a * T, uav.speed_min), uav.speed_max))
            out[j, k + 1] = (x, y)
    return out


def seg_dist(c, a, b) -> float:
    ab = b - a
    L2 = float(ab @ ab)
    t = 0.0 if L2 == 0.0 else min(max(float((c - a) @ ab) / L2, 0.0), 1.0)
    return float(np.linalg.norm(a + t * ab - c))


def exact_J(es: EnvScenario, u) -> float:
    """J of spec §3 with the exact occlusion of §9 (information form)."""
    sc = es.sc
    pos = positions(es, u)
    G = np.hstack([np.eye(2), np.zeros((2, 2))])
    J = 0.0
    for tgt in sc.targets:
        Q = sc.Q(tgt.q)
        xi, P = tgt.xi0, tgt.P0
        for k in range(sc.horizon):
            xi = sc.F @ xi
            info = np.linalg.inv(sc.F @ P @ sc.F.T + Q)
            for j, uav in enumerate(sc.uavs):
                p = pos[j, k + 1]
                if all(seg_dist(o.c, p, xi[:2]) >= o.r for o in es.occluders):
                    info = info + G.T @ np.linalg.inv(nbo.sensor_R(uav, p[0], p[1], xi[:2])) @ G
            P = np.linalg.inv(info)
            J += float(np.trace(P) if sc.kind == "trace" else P[0, 0] + P[1, 1])
    return J


def sight_graze(es: EnvScenario, u) -> float:
    """Smallest |dist(c, [uav, target]) - r| over the lines of sight of the
    plan and the occluders (m): where it is at rounding level, the exact
    visibility (and J) is a tie that two correct implementations may break
    differently."""
    sc = es.sc
    pos = positions(es, u)
    m = math.inf
    for tgt in sc.targets:
        xi = tgt.xi0
        for k in range(sc.horizon):
            xi = sc.F @ xi
            for j in range(sc.n_uav):
                for o in es.occluders:
                    m = min(m, abs(seg_dist(o.c, pos[j, k + 1], xi[:2]) - o.r))
    return m


def violation(es: EnvScenario, u) -> float:
    """The v3 violation: segments against the no-fly discs, the closest
    approach of each pair during each step."""
    pos = positions(es, u)
    n, H = pos.shape[0], pos.shape[1] - 1
    v = 0.0
    for j in range(n):
        for k in range(H):
            for o in es.no_fly:
                v = max(v, o.r - seg_dist(o.c, pos[j, k], pos[j, k + 1]))
    if es.min_sep > 0:
        for j in range(n):
            for l in range(j + 1, n):
                for k in range(H):
                    w0 = pos[j, k] - pos[l, k]
                    w1 = pos[j, k + 1] - pos[l, k + 1]
                    v = max(v, es.min_sep - seg_dist(np.zeros(2), w0, w1))
    return v


# ---------------------------------------------------------------------------
# CasADi model
# ---------------------------------------------------------------------------

class Model:
    """The smooth NLP (module docs). x = [speeds form (nbo layout); normals]."""

    def __init__(self, es: EnvScenario):
        import casadi as ca

        self.es = es
        sc = es.sc
        H, T, g = sc.horizon, sc.dt, sc.gravity
        nw = sc.n_controls
        w = ca.SX.sym("w", nw)
        beta = ca.SX.sym("beta")
        # Kinematics in the wind (speeds form).
        P = []
        for j, uav in enumerate(sc.uavs):
            x, y, V, th = uav.x, uav.y, uav.speed, uav.heading
            seq = [(x, y)]
            for k in range(H):
                phi = w[j * 2 * H + H + k]
                x, y, th, V = (x + (V * ca.cos(th) + es.wind[0]) * T,
                               y + (V * ca.sin(th) + es.wind[1]) * T,
                               th + g * T * ca.tan(phi) / V, w[j * 2 * H + k])
                seq.append((x, y))
            P.append(seq)
        self.P = P
        J = self._objective(P, beta)
        # Linear rate constraints.
        gs, lbw, ubw, lbg, ubg = nbo.speed_rate_constraints(sc, w)
        # Separating lines: (segment end a, end b, centre c, radius r).
        self.lines = []
        for j in range(sc.n_uav):
            for k in range(H):
                for o in es.no_fly:
                    self.lines.append(((j, k), (j, k + 1), None, o.c, o.r))
        if es.min_sep > 0:
            for j in range(sc.n_uav):
                for l in range(j + 1, sc.n_uav):
                    for k in range(H):
                        self.lines.append(((j, k), (j, k + 1), (l, k, k + 1), np.zeros(2),
                                           es.min_sep))
        nn = 2 * len(self.lines)
        nvec = ca.SX.sym("n", nn)
        for i, (ea, eb, rel, c, r) in enumerate(self.lines):
            n = nvec[2 * i: 2 * i + 2]
            for e, kk in ((ea, 1), (eb, 2)):
                px, py = P[e[0]][e[1]]
                if rel is not None:
                    qx, qy = P[rel[0]][rel[kk]]
                    px, py = px - qx, py - qy
                gs.append(n[0] * (px - c[0]) + n[1] * (py - c[1]) - (r + MARGIN))
                lbg.append(0.0)
                ubg.append(math.inf)
            gs.append(n[0] * n[0] + n[1] * n[1])
            lbg.append(-math.inf)
            ubg.append(1.0)
        self.nw, self.nn = nw, nn
        x = ca.vertcat(w, nvec)
        self.lbx = np.concatenate([lbw, -np.ones(nn)])
        self.ubx = np.concatenate([ubw, np.ones(nn)])
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        self.solver = ca.nlpsol("ipopt_constrained", "ipopt",
                                {"x": x, "p": beta, "f": J, "g": ca.vertcat(*gs)},
                                IPOPT_OPTIONS)
        self.J_fn = ca.Function("J", [w, beta], [J])
        self.pos_fn = ca.Function("pos", [w], [ca.vertcat(*[ca.vertcat(*p) for s in P
                                                            for p in s])])

    def _objective(self, P, beta):
        """J with the smoothed occlusion; covariance-form sequential updates
        with the information weighted by v: P <- P - v P G' (v G P G' + R)^-1 G P."""
        import casadi as ca

        es, sc = self.es, self.es.sc
        H = sc.horizon
        F = ca.DM(sc.F)
        J = 0
        for tgt in sc.targets:
            Q = ca.DM(sc.Q(tgt.q))
            xi = tgt.xi0.copy()
            Pc = ca.SX(ca.DM(tgt.P0))
            for k in range(H):
                xi = sc.F @ xi
                Pc = ca.mtimes([F, Pc, F.T]) + Q
                tx, ty = float(xi[0]), float(xi[1])
                for j, uav in enumerate(sc.uavs):
                    ux, uy = P[j][k + 1]
                    v = 1
                    for o in es.occluders:
                        # dist(c, [uav, target]), t clamped into [0, 1].
                        abx, aby = tx - ux, ty - uy
                        L2 = abx * abx + aby * aby
                        t = ca.fmin(ca.fmax(((o.c[0] - ux) * abx + (o.c[1] - uy) * aby)
                                            / ca.fmax(L2, 1e-300), 0), 1)
                        qx, qy = ux + t * abx - o.c[0], uy + t * aby - o.c[1]
                        d = ca.sqrt(qx * qx + qy * qy + 1e-12)  # finite gradient at d = 0
                        v = v * 0.5 * (1 + ca.tanh(0.5 * beta * (d - o.r)))
                    dx, dy = tx - ux, ty - uy
                    rho2 = dx * dx + dy * dy + uav.altitude ** 2
                    rho = ca.sqrt(rho2)
                    sa = uav.floor + uav.range_noise * rho
                    sc_ = uav.floor + uav.bearing_noise * rho
                    c2, e = sc_ * sc_, (sa * sa - sc_ * sc_) / rho2
                    r11, r12, r22 = c2 + e * dx * dx, e * dx * dy, c2 + e * dy * dy
                    s11, s12, s22 = v * Pc[0, 0] + r11, v * Pc[0, 1] + r12, v * Pc[1, 1] + r22
                    det = s11 * s22 - s12 * s12
                    Si = ca.vertcat(ca.horzcat(s22, -s12), ca.horzcat(-s12, s11)) / det
                    PGt = Pc[:, 0:2]
                    Pc = Pc - v * ca.mtimes([PGt, Si, PGt.T])
                    Pc = 0.5 * (Pc + Pc.T)
                J = J + Pc[0, 0] + Pc[1, 1] + ((Pc[2, 2] + Pc[3, 3]) if sc.kind == "trace" else 0)
        return J

    def normals0(self, w0) -> np.ndarray:
        """Initial normals: from each disc's centre towards the segment's
        nearest point at the start plan."""
        pos = np.array(self.pos_fn(w0)).reshape(-1, 2)
        H1 = self.es.sc.horizon + 1
        at = lambda j, k: pos[j * H1 + k]  # noqa: E731
        out = np.empty(self.nn)
        for i, (ea, eb, rel, c, r) in enumerate(self.lines):
            a, b = at(*ea), at(*eb)
            if rel is not None:
                a, b = a - at(rel[0], rel[1]), b - at(rel[0], rel[2])
            ab = b - a
            L2 = ab @ ab
            t = 0.0 if L2 == 0 else min(max((c - a) @ ab / L2, 0.0), 1.0)
            q = a + t * ab - c
            nq = np.linalg.norm(q)
            out[2 * i: 2 * i + 2] = q / nq if nq > 0 else (1.0, 0.0)
        return out

    def solve(self, u0) -> dict:
        """Staged IPOPT solve from box-form controls u0; returns the best
        stage plan (box form) and the stages' statistics."""
        es = self.es
        w = nbo.speeds_from_box(u0, es.sc)
        x = np.concatenate([w, self.normals0(w)])
        widths = WIDTHS if es.occluders else (WIDTHS[0],)
        stages, best = [], None
        t_total = 0.0
        for width in widths:
            r = self.solver(x0=x, p=1.0 / width, lbx=self.lbx, ubx=self.ubx,
                            lbg=self.lbg, ubg=self.ubg)
            st = self.solver.stats()
            t_total += float(st["t_wall_total"])
            x = np.array(r["x"]).ravel()
            u = nbo.box_from_speeds(x[: self.nw], es.sc, clip=True)
            J, viol = exact_J(es, u), violation(es, u)
            stages.append({"width_m": width, "status": st["return_status"],
                           "iterations": int(st["iter_count"]), "time_s": float(st["t_wall_total"]),
                           "exact_J": J, "violation": viol})
            key = (viol > 0.0, viol if viol > 0.0 else J)
            if best is None or key < best[0]:
                best = (key, u, J, viol)
        return {"u": best[1], "exact_J": best[2], "violation": best[3], "time_s": t_total,
                "stages": stages, "status": stages[-1]["status"],
                "iterations": sum(s["iterations"] for s in stages)}


# ---------------------------------------------------------------------------
# Harness
# ---------------------------------------------------------------------------

def scenarios() -> list:
    out = [("urban", URBAN)]
    out += [(p.stem.removeprefix("constrained-"), p)
            for p in sorted((HERE / "scenarios").glob("constrained-*.toml"))]
    return out


def run_scenario(name: str, path: Path, ut: peers.Uavtrack, args, plan_dir: Path) -> dict:
    es = load(path)
    inst = {"name": name, "scenario": peers.rel(path), "n_uav": es.sc.n_uav,
            "n_target": len(es.sc.targets), "horizon": es.sc.horizon,
            "n_no_fly": len(es.no_fly), "n_occluders": len(es.occluders),
            "min_separation": es.min_sep, "wind": es.wind.tolist(), "xcheck": []}

    def evaluate(label: str, controls) -> dict:
        f = plan_dir / f"{name}-{label}.json"
        f.write_text(json.dumps({"controls": controls}, indent=1))
        r = ut.json("evaluate", "--scenario", path, "--plan", f)
        u = nbo.plan_to_flat(controls, es.sc)
        Jn, vn = exact_J(es, u), violation(es, u)
        graze = sight_graze(es, u)
        inst["xcheck"].append({"what": label, "J_uavtrack": r["objective"], "J_numpy": Jn,
                               "sight_graze_m": graze, "tie": graze <= GRAZE_TIE,
                               "J_rel": abs(Jn - r["objective"]) / abs(r["objective"]),
                               "violation_uavtrack": r["violation"], "violation_numpy": vn,
                               "violation_abs": abs(vn - r["violation"])})
        return r

    ms = ut.json("plan", "--scenario", path, "--solver", "multistart", "--starts", args.starts,
                 "--seed", args.seed)
    ev = evaluate("uavtrack-multistart", ms["controls"])
    inst["uavtrack"] = {
        "objective": ev["objective"], "feasible": ev["feasible"], "violation": ev["violation"],
        "reported_objective": ms["objective"], "reported_feasible": ms["feasible"],
        "total_time_s": float(ms["solve_time_s"]), "status": ms["status"],
        "total_times_s": [float(ms["solve_time_s"])],
        "runs": [{"objective": s["objective"], "feasible": s["feasible"],
                  "violation": s["violation"], "time_s": float(s["solve_time_s"]),
                  "status": s["status"], "iterations": s["iterations"]} for s in ms["starts"]],
    }
    starts = [peers.plan_controls(s["initial_controls"]) for s in ms["starts"]]

    t0 = time.perf_counter()
    model = Model(es)
    inst["ipopt_setup_s"] = time.perf_counter() - t0
    # The CasADi model with a 0.1 mm smoothing width equals the exact J at
    # every start (where no line of sight grazes an occluder).
    inst["model_check_max_rel"] = 0.0
    for s in starts:
        u0 = nbo.plan_to_flat(s, es.sc)
        Jc = float(model.J_fn(nbo.speeds_from_box(u0, es.sc), 1e4))
        inst["model_check_max_rel"] = max(inst["model_check_max_rel"],
                                          abs(Jc - exact_J(es, u0)) / exact_J(es, u0))
    runs, best = [], None
    for i, s in enumerate(starts):
        r = model.solve(nbo.plan_to_flat(s, es.sc))
        plan = nbo.flat_to_plan(r["u"], es.sc)
        ev = evaluate(f"ipopt-start-{i}", plan)
        run = {"objective": ev["objective"], "feasible": ev["feasible"],
               "violation": ev["violation"], "time_s": r["time_s"], "status": r["status"],
               "iterations": r["iterations"], "stages": r["stages"]}
        runs.append(run)
        key = (not ev["feasible"], ev["violation"] if not ev["feasible"] else ev["objective"])
        if best is None or key < best[0]:
            best = (key, run)
    # uavtrack again after IPOPT (the load of a shared machine drifts): the
    # same plan (deterministic), its time the median of the runs.
    for _ in range(args.repeats - 1):
        again = ut.json("plan", "--scenario", path, "--solver", "multistart", "--starts",
                        args.starts, "--seed", args.seed)
        if again["controls"] != ms["controls"]:
            raise peers.PeerError(f"{name}: uavtrack's plan changed between runs")
        inst["uavtrack"]["total_times_s"].append(float(again["solve_time_s"]))
        for r, s in zip(inst["uavtrack"]["runs"], again["starts"]):
            r.setdefault("times_s", [r["time_s"]]).append(float(s["solve_time_s"]))
    inst["uavtrack"]["total_time_s"] = float(np.median(inst["uavtrack"]["total_times_s"]))
    for r in inst["uavtrack"]["runs"]:
        r["time_s"] = float(np.median(r.get("times_s", [r["time_s"]])))
    inst["ipopt"] = {"runs": runs, "objective": best[1]["objective"],
                     "feasible": best[1]["feasible"], "violation": best[1]["violation"],
                     "total_time_s": float(sum(r["time_s"] for r in runs))}
    u, p = inst["uavtrack"], inst["ipopt"]
    for m in (u, p):
        t = [r["time_s"] for r in m["runs"]]
        m["median_time_s"] = float(np.median(t))
        m["n_feasible"] = sum(bool(r["feasible"]) for r in m["runs"])
    inst["speedup_total"] = p["total_time_s"] / u["total_time_s"]
    inst["speedup_median"] = p["median_time_s"] / u["median_time_s"]
    inst["J_rel_gap"] = (u["objective"] - p["objective"]) / abs(p["objective"])
    inst["equal_or_better"] = bool(u["feasible"] and (not p["feasible"]
                                                     or inst["J_rel_gap"] <= 1e-6))
    return inst


def render(meta: dict, insts: list) -> str:
    L = []
    w = L.append
    w("# uavtrack aware multi-start beside IPOPT on the constrained problem (spec §9 v3)\n")
    w(f"Run {meta['date']} on {meta['machine']['cpu']} ({meta['machine']['cores']} cores), "
      f"load before the run: {meta['load_before']}, after: {meta['load_after']}.")
    w("Versions: " + ", ".join(f"{k} {v}" for k, v in meta["versions"].items()) + ".")
    w(f"Command: `{meta['command']}`\n")
    w("Both from the same 10 starts (uavtrack's `--starts 10 --seed 1`); J is the exact J of "
      "`uavtrack evaluate` at each method's best plan (feasible first), feasibility the v3 "
      "one (whole path). Time: uavtrack's `solve_time_s` (one thread), IPOPT's "
      "`t_wall_total` summed over its stages; per start (median) and for all 10 starts; "
      f"uavtrack's times are medians of {meta['repeats']} runs (one before IPOPT, the rest "
      "after).\n")
    w("| scenario | UAVs/targets/no-fly/occluders/sep | uavtrack J | feasible | IPOPT J | "
      "feasible | ΔJ rel | uavtrack feasible starts | IPOPT feasible starts | "
      "uavtrack median / total | IPOPT median / total | speed-up median / total |")
    w("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for i in insts:
        u, p = i["uavtrack"], i["ipopt"]
        w(f"| {i['name']} | {i['n_uav']}/{i['n_target']}/{i['n_no_fly']}/{i['n_occluders']}/"
          f"{i['min_separation']:g} | {u['objective']:.6f} | {u['feasible']} | "
          f"{p['objective']:.6f} | {p['feasible']} | {i['J_rel_gap']:+.2e} | "
          f"{u['n_feasible']}/10 | {p['n_feasible']}/10 | "
          f"{peers.ftime(u['median_time_s'])} / {peers.ftime(u['total_time_s'])} | "
          f"{peers.ftime(p['median_time_s'])} / {peers.ftime(p['total_time_s'])} | "
          f"{i['speedup_median']:.1f}× / {i['speedup_total']:.1f}× |")
    sp = [i["speedup_total"] for i in insts]
    ok = sum(i["equal_or_better"] for i in insts)
    w("")
    w(f"Speed-up (IPOPT time / uavtrack time, 10 starts): median {np.median(sp):.1f}×, "
      f"min {min(sp):.1f}×. uavtrack's J equal (1e-6 relative) or better with a feasible plan "
      f"on {ok}/{len(insts)} scenarios. Target: ≥ {TARGET_SPEEDUP:g}× at equal or better J: "
      f"{'met' if min(sp) >= TARGET_SPEEDUP and ok == len(insts) else 'not met'}.")
    diff = [i for i in insts if abs(i["uavtrack"]["reported_objective"] - i["uavtrack"]["objective"])
            > XCHECK_TOL * abs(i["uavtrack"]["objective"])]
    if diff:
        w("`uavtrack plan` reported another J than `uavtrack evaluate` gives for the plan it "
          "printed on: " + ", ".join(f"{i['name']} ({i['uavtrack']['reported_objective']:.6f} "
                                     f"reported, {i['uavtrack']['objective']:.6f} evaluated)"
                                     for i in diff)
          + " (the table has the evaluated J).")
    xs = [x for i in insts for x in i["xcheck"]]
    ties = [x for x in xs if x["tie"]]
    xj = max((x["J_rel"] for x in xs if not x["tie"]), default=0.0)
    xv = max(x["violation_abs"] for i in insts for x in i["xcheck"])
    w(f"Cross-check at every plan ({sum(len(i['xcheck']) for i in insts)}): numpy exact J vs "
      f"`uavtrack evaluate` max rel {xj:.1e}, v3 violation max abs {xv:.1e} m "
      f"(tolerance {XCHECK_TOL:g}); J not compared at {len(ties)} plans whose line of sight "
      f"grazes an occluder to within {GRAZE_TIE:g} m (a tie of the exact visibility"
      + (": " + ", ".join(f"{x['what']} J {x['J_uavtrack']:.6f} vs numpy {x['J_numpy']:.6f}, "
                           f"graze {x['sight_graze_m']:.1e} m" for x in ties) if ties else "")
      + f"). IPOPT's CasADi J with a 0.1 mm smoothing width vs the "
      f"exact J at the 10 starts: max rel {max(i['model_check_max_rel'] for i in insts):.1e}.")
    return "\n".join(L) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--no-build", action="store_true", help="skip cargo build --release")
    ap.add_argument("--binary", type=Path, default=ROOT / "target" / "release" / "uavtrack")
    ap.add_argument("--starts", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=3,
                    help="uavtrack runs per scenario (one before IPOPT, the rest after); "
                         "its times are their medians")
    ap.add_argument("--only", default=None, help="comma-separated scenario names")
    ap.add_argument("--out", type=Path, default=HERE / "constrained.json")
    args = ap.parse_args()
    out_dir = HERE / "out"
    out_dir.mkdir(exist_ok=True)
    if not args.no_build:
        err = peers.build_uavtrack(out_dir / "cargo-build.log")
        if err:
            print(err, file=sys.stderr)
            return 1
    ut = peers.Uavtrack(args.binary, threads=1)
    if not ut.ok:
        print(ut.error, file=sys.stderr)
        return 1
    plan_dir = out_dir / "constrained-plans"
    plan_dir.mkdir(exist_ok=True)
    load_before = " ".join(f"{x:.2f}" for x in os.getloadavg())
    insts = []
    for name, path in scenarios():
        if args.only and name not in args.only.split(","):
            continue
        print(f"{name} ...", file=sys.stderr, flush=True)
        insts.append(run_scenario(name, path, ut, args, plan_dir))
        i = insts[-1]
        print(f"  uavtrack J {i['uavtrack']['objective']:.6f} ({i['uavtrack']['feasible']}) "
              f"in {i['uavtrack']['total_time_s']:.3f} s; IPOPT J {i['ipopt']['objective']:.6f} "
              f"({i['ipopt']['feasible']}) in {i['ipopt']['total_time_s']:.3f} s",
              file=sys.stderr, flush=True)
    import casadi

    meta = {"date": dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "machine": peers.machine_info(), "load_before": load_before,
            "load_after": " ".join(f"{x:.2f}" for x in os.getloadavg()),
            "versions": {"uavtrack": ut.version(),
                         "uavtrack commit": subprocess.run(
                             ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                             capture_output=True, text=True).stdout.strip(),
                         "casadi": casadi.__version__, "ipopt": peers.ipopt_version(),
                         "numpy": np.__version__},
            "command": "bash bench/peers/run.sh --constrained " + " ".join(sys.argv[1:]),
            "repeats": args.repeats, "ipopt_options": IPOPT_OPTIONS, "widths_m": WIDTHS, "margin_m": MARGIN}
    text = render(meta, insts)
    args.out.write_text(json.dumps({"meta": meta, "scenarios": insts}, indent=1))
    args.out.with_suffix(".md").write_text(text)
    print(text)
    bad = [x for i in insts for x in i["xcheck"]
           if (x["J_rel"] > XCHECK_TOL and not x["tie"]) or x["violation_abs"] > XCHECK_TOL]
    if bad:
        print(f"cross-check failed at {len(bad)} plans: {bad[:3]}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
