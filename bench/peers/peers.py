#!/usr/bin/env python3
"""Side-by-side runs of uavtrack and peer solvers on the same NBO instances.

Run through bench/peers/run.sh (it sets up the Python environment). Writes
bench/peers/out/peers.md (Markdown table, also printed), out/peers.json (all
raw numbers), out/scenarios/*.toml (every instance), out/plans/ (starting
plans) and out/minlp/ (exported MINLP files).

Parts:
 1. Continuous: the paper and team presets and N seeded random scenarios
    (H = 10). The 10 starting plans come from uavtrack's multi-start
    ("starts"[i]["initial_controls"]); every method starts from those same
    plans: uavtrack local (panoc, pqn, box) and multi-start, IPOPT on the box of
    controls and on the speeds-as-variables form, NLopt LD_SLSQP and LD_LBFGS.
 2. Cross-check: CasADi's J at every plan uavtrack returned equals
    uavtrack's J to 1e-9 relative, and uavtrack evaluate at the peers' best
    plans equals the numpy J.
 3. Discrete: SCIP on `uavtrack export-minlp` files against
    `uavtrack plan --solver tree|prune-a|prune-b`, plus a brute-force /
    pruning re-implementation in Python.
"""

from __future__ import annotations

import argparse
import datetime as dt
import itertools
import json
import math
import os
import platform
import subprocess
import sys
import time
import traceback
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE))
import nbo  # noqa: E402
import solvers  # noqa: E402

HIT_TOL = 1e-6        # "within 1e-6 of the best known", relative
XCHECK_TOL = 1e-9     # CasADi J vs uavtrack J, relative
DISC_TOL = 1e-6       # SCIP optimum vs uavtrack tree optimum, relative
TARGET_SHARE = 0.95   # multi-start <= IPOPT best-of-10 on >= 95 % of instances
TARGET_SPEEDUP = 20.0
TARGET_TREE_SPEEDUP = 1000.0


class PeerError(RuntimeError):
    pass


# ---------------------------------------------------------------------------
# uavtrack command line
# ---------------------------------------------------------------------------

class Uavtrack:
    def __init__(self, binary: Path, threads: int = 1):
        self.binary = binary
        self.threads = threads
        self.error = None if binary.exists() else f"binary {binary} not found"

    @property
    def ok(self) -> bool:
        return self.error is None

    def raw(self, *args, timeout=900) -> subprocess.CompletedProcess:
        if not self.ok:
            raise PeerError(self.error)
        cmd = [str(self.binary), "--threads", str(self.threads), *map(str, args)]
        try:
            p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            raise PeerError(f"no answer within {timeout} s: {' '.join(cmd[1:])}") from None
        if p.returncode != 0:
            lines = p.stderr.strip().splitlines() or ["(no message)"]
            msg = next((ln for ln in lines if ln.lower().startswith("error")), lines[-1])
            raise PeerError(f"exit {p.returncode}: {msg}")
        return p

    def json(self, *args, timeout=900) -> dict:
        p = self.raw(*args, "--json", timeout=timeout)
        out = p.stdout.strip()
        try:
            return json.loads(out)
        except json.JSONDecodeError:
            i = out.find("{")
            if i < 0:
                raise PeerError(f"no JSON in the output of {' '.join(map(str, args))}") from None
            return json.loads(out[i:])

    def version(self) -> str:
        try:
            return subprocess.run([str(self.binary), "--version"], capture_output=True,
                                  text=True, timeout=30).stdout.strip()
        except Exception as e:  # noqa: BLE001
            return f"unknown ({e})"


# Local algorithm of uavtrack's multi-start (the CLI default).
MULTISTART_ALGORITHM = "pqn"

def build_uavtrack(log: Path) -> str | None:
    """cargo build --release; returns an error text or None."""
    t0 = time.perf_counter()
    p = subprocess.run(["cargo", "build", "--release"], cwd=ROOT, capture_output=True, text=True)
    log.write_text(p.stdout + p.stderr)
    print(f"cargo build --release: exit {p.returncode} in {time.perf_counter() - t0:.0f} s",
          file=sys.stderr)
    if p.returncode != 0:
        return f"cargo build --release failed (exit {p.returncode}), see {log}"
    return None


def plan_controls(v):
    """Accept a plan JSON object or its "controls" list."""
    if isinstance(v, dict):
        v = v.get("controls", v)
    return v


def time_of(d: dict, *keys) -> float:
    for k in keys:
        if k in d and isinstance(d[k], (int, float)):
            return float(d[k])
    return math.nan


# ---------------------------------------------------------------------------
# Part 1 + 2: continuous
# ---------------------------------------------------------------------------

def rel(p: Path) -> str:
    try:
        return str(Path(p).resolve().relative_to(ROOT))
    except ValueError:
        return str(p)


def method_order(cont: list) -> list:
    keys = []
    for inst in cont:
        for k in inst["methods"]:
            if k not in keys:
                keys.append(k)
    return keys


def discover_algorithms(ut: Uavtrack) -> list:
    """uavtrack's local algorithms, from its error message for an unknown one."""
    try:
        ut.raw("plan", "--solver", "local", "--algorithm", "?", "--json", timeout=60)
    except PeerError as e:
        msg = str(e)
        if "available:" in msg:
            names = [a.strip(" .'\"") for a in msg.split("available:", 1)[1].split(",")]
            names = [a for a in names if a]
            if names:
                return names
    return ["panoc"]


def harness_starts(sc: nbo.Scenario, n: int, seed: int) -> list:
    """Starting plans drawn here when uavtrack's multi-start is not available."""
    rng = np.random.default_rng(seed)
    lo, hi = sc.box_bounds()
    return [nbo.flat_to_plan(rng.uniform(lo, hi), sc) for _ in range(n)]


def run_continuous_instance(name: str, path: Path, ut: Uavtrack, args, plan_dir: Path) -> dict:
    sc = nbo.load_scenario(path)
    inst = {"name": name, "scenario": rel(path), "n_uav": sc.n_uav,
            "n_target": len(sc.targets), "horizon": sc.horizon, "methods": {}, "notes": [],
            "xcheck": [], "reverse_xcheck": []}
    casadi_J = nbo.casadi_function(sc)
    plan_dir.mkdir(parents=True, exist_ok=True)

    def xcheck(label, controls, reported):
        try:
            u = nbo.plan_to_flat(controls, sc)
            Jc = float(casadi_J(u)[0])
            rel = abs(Jc - reported) / abs(Jc)
            inst["xcheck"].append({"what": label, "uavtrack": reported, "casadi": Jc, "rel": rel})
        except Exception as e:  # noqa: BLE001
            inst["xcheck"].append({"what": label, "error": str(e), "rel": math.inf})

    # uavtrack multi-start: also gives the common starting plans.
    starts = None
    ms_runs = []
    try:
        ms = ut.json("plan", "--scenario", path, "--solver", "multistart", "--starts", args.starts,
                     "--seed", args.seed, "--algorithm", MULTISTART_ALGORITHM)
        starts = [plan_controls(s["initial_controls"]) for s in ms["starts"]]
        for s in ms["starts"]:
            ms_runs.append({"objective": float(s["objective"]),
                            "time_s": time_of(s, "solve_time_s", "time_s"),
                            "status": s.get("status", "?"), "iterations": s.get("iterations"),
                            "ok": s.get("status") == "converged"})
        inst["methods"]["uavtrack multistart"] = {
            "runs": ms_runs, "best": float(ms["objective"]),
            "total_time_s": time_of(ms, "solve_time_s", "time_s"),
            "status": ms.get("status", "?")}
        xcheck("multistart best plan", ms["controls"], float(ms["objective"]))
    except Exception as e:  # noqa: BLE001
        inst["methods"]["uavtrack multistart"] = {"runs": [], "error": str(e)}
        inst["notes"].append(f"uavtrack multistart failed ({e}); starting plans drawn by the "
                             f"harness (numpy default_rng({args.seed}), uniform in the box)")
    if starts is None or len(starts) == 0:
        starts = harness_starts(sc, args.starts, args.seed)
    start_files = []
    for i, s in enumerate(starts):
        f = plan_dir / f"start-{i}.json"
        f.write_text(json.dumps({"controls": s}, indent=1))
        start_files.append(f)
    starts_u = [nbo.plan_to_flat(s, sc) for s in starts]

    # uavtrack local algorithms from each start.
    for alg in args.algorithms:
        key = f"uavtrack {alg}"
        runs = []
        for i, f in enumerate(start_files):
            try:
                r = ut.json("plan", "--scenario", path, "--solver", "local", "--algorithm", alg,
                            "--plan", f)
                runs.append({"objective": float(r["objective"]),
                             "time_s": time_of(r, "solve_time_s", "time_s"),
                             "status": r.get("status", "?"), "iterations": r.get("iterations"),
                             "ok": r.get("status") == "converged"})
                xcheck(f"{alg} from start {i}", r["controls"], float(r["objective"]))
            except Exception as e:  # noqa: BLE001
                runs.append({"objective": math.nan, "time_s": math.nan,
                             "status": f"error: {e}", "ok": False})
        inst["methods"][key] = {"runs": runs}

    # Peers.
    peer_best_u = {}
    for key, make in (("IPOPT box", lambda: solvers.IpoptBox(sc, args.ipopt_max_wall)),
                      ("IPOPT speeds", lambda: solvers.IpoptSpeeds(sc, args.ipopt_max_wall)),
                      ("NLopt LD_SLSQP", lambda: solvers.NloptBox(sc, "LD_SLSQP")),
                      ("NLopt LD_LBFGS", lambda: solvers.NloptBox(sc, "LD_LBFGS"))):
        try:
            t0 = time.perf_counter()
            peer = make()
            build_s = time.perf_counter() - t0
        except Exception as e:  # noqa: BLE001
            inst["methods"][key] = {"runs": [], "error": f"setup failed: {e}"}
            continue
        runs = []
        best = (math.inf, None)
        for u0 in starts_u:
            r = peer.solve(u0)
            if r["u"] is not None and r["objective"] < best[0]:
                best = (r["objective"], r["u"])
            r = {k: v for k, v in r.items() if k != "u"}
            runs.append(r)
        inst["methods"][key] = {"runs": runs, "setup_s": build_s}
        if best[1] is not None:
            peer_best_u[key] = best

    # uavtrack evaluate at the peers' best plans.
    for key, (J, u) in peer_best_u.items():
        try:
            f = plan_dir / f"best-{key.replace(' ', '_')}.json"
            plan = nbo.flat_to_plan(u, sc)
            f.write_text(json.dumps({"controls": plan}, indent=1))
            Jn = nbo.objective_numpy(sc, nbo.plan_to_flat(plan, sc))
            r = ut.json("evaluate", "--scenario", path, "--plan", f)
            inst["reverse_xcheck"].append({"what": key, "numpy": Jn,
                                           "uavtrack": float(r["objective"]),
                                           "rel": abs(Jn - float(r["objective"])) / abs(Jn)})
        except Exception as e:  # noqa: BLE001
            inst["reverse_xcheck"].append({"what": key, "error": str(e), "rel": math.inf})

    # Scores.
    all_J = [r["objective"] for m in inst["methods"].values() for r in m.get("runs", [])
             if isinstance(r.get("objective"), float) and math.isfinite(r["objective"])]
    all_J += [m["best"] for m in inst["methods"].values() if "best" in m]
    inst["best_known"] = min(all_J) if all_J else math.nan
    for m in inst["methods"].values():
        summarise_method(m, inst["best_known"])
    return inst


def summarise_method(m: dict, best_known: float) -> None:
    runs = m.get("runs", [])
    J = np.array([r.get("objective", math.nan) for r in runs], dtype=float)
    J = J[np.isfinite(J)]
    t = np.array([r["time_s"] for r in runs], dtype=float)
    t = t[np.isfinite(t)]
    m["n_runs"] = len(runs)
    m["n_failed"] = sum(1 for r in runs if not r.get("ok", True))  # not converged
    m["n_errors"] = sum(1 for r in runs if str(r.get("status", "")).startswith("error"))
    m["n_no_result"] = len(runs) - len(J)
    if "best" not in m:
        m["best"] = float(J.min()) if len(J) else math.nan
    m["mean"] = float(J.mean()) if len(J) else math.nan
    scale = max(abs(best_known), 1e-300)
    m["hits"] = int(np.sum((J - best_known) / scale <= HIT_TOL)) if len(J) else 0
    m["median_time_s"] = float(np.median(t)) if len(t) else math.nan
    if "total_time_s" not in m:
        m["total_time_s"] = float(t.sum()) if len(t) else math.nan
    statuses = {}
    for r in runs:
        statuses[str(r.get("status"))] = statuses.get(str(r.get("status")), 0) + 1
    m["statuses"] = statuses


def continuous_instances(args, scen_dir: Path) -> list:
    out = [("paper", HERE / "scenarios" / "paper.toml"), ("team", HERE / "scenarios" / "team.toml")]
    n = args.random if args.random is not None else (3 if args.quick else 20)
    for seed in range(1, n + 1):
        d = nbo.random_scenario_dict(seed, n_uav=(1, 2), n_target=(1, 3), horizon=10,
                                     kinds=("trace",), name=f"random-{seed}")
        p = scen_dir / f"random-{seed}.toml"
        p.write_text(nbo.scenario_toml(d))
        out.append((f"random-{seed}", p))
    return out


# ---------------------------------------------------------------------------
# Part 3: discrete
# ---------------------------------------------------------------------------

def tree_python(sc: nbo.Scenario, method: str, k: int | None = None, weight: float = 0.5):
    """Independent tree search: full enumeration or PrunMethod-A/B, then the best
    surviving leaf by numpy J. Returns (J, plan controls, n_leaves)."""
    H, T, g = sc.horizon, sc.dt, sc.gravity
    disc = sc.discrete
    actions = [(float(a), math.radians(float(b))) for a in disc["accels"] for b in disc["banks_deg"]]
    joint = list(itertools.product(range(len(actions)), repeat=sc.n_uav))
    # Nominal target positions at depths 1..H.
    tpos = []
    for tgt in sc.targets:
        xi, seq = tgt.xi0, []
        for _ in range(H):
            xi = sc.F @ xi
            seq.append(xi[:2].copy())
        tpos.append(seq)

    def step(state, uav, a, phi):
        x, y, V, th = state
        return (x + V * T * math.cos(th), y + V * T * math.sin(th),
                min(max(V + a * T, uav.speed_min), uav.speed_max),
                th + g * T * math.tan(phi) / V)

    def tr_R(states, depth):
        s = 0.0
        for j, uav in enumerate(sc.uavs):
            for i in range(len(sc.targets)):
                s += float(np.trace(nbo.sensor_R(uav, states[j][0], states[j][1],
                                                 tpos[i][depth - 1])))
        return s

    root = (tuple((u.x, u.y, u.speed, u.heading) for u in sc.uavs), (), 0.0)
    level = [root]
    for depth in range(1, H + 1):
        children = []
        for states, seq, bcost in level:
            for ja in joint:
                ns = tuple(step(states[j], sc.uavs[j], *actions[ja[j]]) for j in range(sc.n_uav))
                trr = tr_R(ns, depth)
                score = trr if method == "prune-a" else weight * trr + (1 - weight) * bcost
                children.append((score, ns, seq + (ja,), bcost + trr))
        if method != "tree" and len(children) > k:
            # k smallest scores, ties by the lexicographic action sequence; the
            # kept nodes stay in lexicographic order.
            children.sort(key=lambda c: (c[0], c[2]))
            children = sorted(children[:k], key=lambda c: c[2])
        level = [(ns, seq, bc) for _, ns, seq, bc in children]
    best = (math.inf, None)
    for _, seq, _ in level:
        plan = [[{"accel": actions[ja[j]][0], "bank_deg": math.degrees(actions[ja[j]][1])}
                 for ja in seq] for j in range(sc.n_uav)]
        u = np.empty(sc.n_controls)
        for j in range(sc.n_uav):
            for kk, ja in enumerate(seq):
                u[(j * H + kk) * 2], u[(j * H + kk) * 2 + 1] = actions[ja[j]]
        J = nbo.objective_numpy(sc, u)
        if J < best[0]:
            best = (J, plan)
    return best[0], best[1], len(level)


def discrete_instances(args, scen_dir: Path) -> list:
    """(label, scenario path, horizon, solver, k)."""
    paper = HERE / "scenarios" / "paper.toml"
    team = HERE / "scenarios" / "team.toml"
    d = nbo.parse_scenario(paper.read_text()).raw
    d = json.loads(json.dumps(d))
    d["name"] = "paper-3-banks"
    d["discrete"] = {"accels": [0.0], "banks_deg": [-5.0, 0.0, 5.0]}
    paper3 = scen_dir / "paper-3-banks.toml"
    paper3.write_text(nbo.scenario_toml(d))
    d["name"] = "paper-2-banks"
    d["discrete"] = {"accels": [0.0], "banks_deg": [-5.0, 5.0]}
    paper2 = scen_dir / "paper-2-banks.toml"
    paper2.write_text(nbo.scenario_toml(d))
    if args.quick:
        return [("paper-2-banks H=2", paper2, 2, "tree", None),
                ("paper-3-banks H=2", paper3, 2, "tree", None),
                ("paper H=2", paper, 2, "tree", None),
                ("paper-3-banks H=3", paper3, 3, "tree", None),
                ("paper H=5 prune-b K=5", paper, 5, "prune-b", 5)]
    return [("paper-2-banks H=2", paper2, 2, "tree", None),
            ("paper-2-banks H=3", paper2, 3, "tree", None),
            ("paper-2-banks H=4", paper2, 4, "tree", None),
            ("paper-3-banks H=2", paper3, 2, "tree", None),
            ("paper-3-banks H=3", paper3, 3, "tree", None),
            ("paper-3-banks H=4", paper3, 4, "tree", None),
            ("paper H=2", paper, 2, "tree", None),
            ("paper H=3", paper, 3, "tree", None),
            ("paper H=4", paper, 4, "tree", None),
            ("team H=2", team, 2, "tree", None),
            ("paper H=5 prune-a K=5", paper, 5, "prune-a", 5),
            ("paper H=5 prune-b K=5", paper, 5, "prune-b", 5),
            ("paper H=10 prune-a K=3", paper, 10, "prune-a", 3),
            ("paper H=10 prune-b K=3", paper, 10, "prune-b", 3),
            ("paper H=10 prune-b K=10", paper, 10, "prune-b", 10)]


def run_discrete_instance(label, path, H, solver, k, ut: Uavtrack, args, lp_dir: Path) -> dict:
    sc = nbo.load_scenario(path).with_horizon(H)
    res = {"name": label, "scenario": rel(path), "horizon": H,
           "solver": solver, "k": k, "notes": []}
    extra = ["--k", k] if k is not None else []
    # uavtrack tree / pruning.
    try:
        r = ut.json("plan", "--scenario", path, "--horizon", H, "--solver", solver, *extra)
        res["uavtrack"] = {"objective": float(r["objective"]),
                           "time_s": time_of(r, "time_s", "solve_time_s"),
                           "solve_time_s": time_of(r, "solve_time_s"),
                           "precompute_time_s": time_of(r, "precompute_time_s"),
                           "status": r.get("status"), "stats": r.get("stats"),
                           "controls": r.get("controls")}
    except Exception as e:  # noqa: BLE001
        res["uavtrack"] = {"error": str(e)}
    # Python re-implementation.
    try:
        t0 = time.perf_counter()
        J, plan, n_leaves = tree_python(sc, solver, k)
        res["python"] = {"objective": J, "time_s": time.perf_counter() - t0,
                         "leaves": n_leaves, "controls": plan}
    except Exception as e:  # noqa: BLE001
        res["python"] = {"error": str(e)}
    # Export and SCIP.
    lp = lp_dir / (label.replace(" ", "_").replace("=", "") + ".lp")
    try:
        solver_args = ["--solver", solver, "--k", k] if solver != "tree" else []
        ex_args = ("export-minlp", "--scenario", path, "--horizon", H, *solver_args, "--out", lp)
        try:
            res["export"] = ut.json(*ex_args)
        except (PeerError, json.JSONDecodeError):
            ut.raw(*ex_args)
        res["lp_file"] = rel(lp)
        res["lp_bytes"] = lp.stat().st_size
        res["scip"] = solvers.scip_solve(str(lp), args.scip_time_limit)
    except Exception as e:  # noqa: BLE001
        res["scip"] = {"status": f"export failed: {e}"}
    return res


# ---------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------

def fnum(x, fmt="{:.6f}"):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    return fmt.format(x)


def ftime(t):
    if t is None or not math.isfinite(t):
        return "–"
    if t >= 1:
        return f"{t:.2f} s"
    if t >= 1e-3:
        return f"{t * 1e3:.2f} ms"
    return f"{t * 1e6:.0f} µs"


def fratio(r, fmt="{:.3g}"):
    if r is None or math.isnan(r):
        return "–"
    if math.isinf(r):
        return "∞"
    if fmt != "{:.3g}":
        return fmt.format(r)
    return f"{r:.3g}"


def machine_info() -> dict:
    cpu = "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = "?"
    try:
        kb = int(Path("/proc/meminfo").read_text().split()[1])
        mem = f"{kb / 2 ** 20:.0f} GiB"
    except (OSError, ValueError, IndexError):
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "memory": mem,
            "os": platform.platform(), "python": platform.python_version()}


def ipopt_version() -> str:
    code = ("import casadi as ca\nx=ca.SX.sym('x')\n"
            "s=ca.nlpsol('s','ipopt',{'x':x,'f':(x-1)**2},{'ipopt.print_level':5})\ns(x0=0)\n")
    try:
        p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
        for line in p.stdout.splitlines():
            if "Ipopt version" in line:
                return line.split("Ipopt version", 1)[1].split(",")[0].strip()
    except Exception:  # noqa: BLE001
        pass
    return "?"


def peer_versions(ut: Uavtrack) -> dict:
    import casadi
    import filterpy
    import nlopt
    import pyscipopt

    try:
        scip = str(pyscipopt.Model().version())
    except Exception:  # noqa: BLE001
        scip = "?"
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                                capture_output=True, text=True).stdout.strip() or "no commit"
    except Exception:  # noqa: BLE001
        commit = "?"
    return {"uavtrack": ut.version(), "uavtrack commit": commit,
            "casadi": casadi.__version__, "ipopt": ipopt_version(),
            "pyscipopt": pyscipopt.__version__, "scip": scip,
            "nlopt": f"{nlopt.version_major()}.{nlopt.version_minor()}.{nlopt.version_bugfix()}",
            "numpy": np.__version__, "filterpy": filterpy.__version__}


def render(meta: dict, cont: list, disc: list, args) -> str:
    L = []
    w = L.append
    w(f"# uavtrack side by side with peer solvers\n")
    w(f"Run {meta['date']} on {meta['machine']['cpu']} ({meta['machine']['cores']} cores, "
      f"{meta['machine']['memory']}), {meta['machine']['os']}, Python {meta['machine']['python']}.\n")
    w("Versions: " + ", ".join(f"{k} {v}" for k, v in meta["versions"].items()) + ".\n")
    w(f"Command: `{meta['command']}`\n")
    if meta.get("continuous_from"):
        w(f"Parts 1-2 (continuous, cross-check) are the results of the run of "
          f"{meta['continuous_from']['date']} read from `{meta['continuous_from']['file']}`.\n")
    if meta.get("discrete_from"):
        w(f"Part 3 (discrete) is the result of the run of "
          f"{meta['discrete_from']['date']} read from `{meta['discrete_from']['file']}`.\n")
    if meta.get("build_error"):
        w(f"**uavtrack build failed**: {meta['build_error']}\n")
    targets = []
    if cont:
        targets += render_continuous(w, cont, args)
    if disc:
        targets += render_discrete(w, disc, args)
    if targets:
        w("## Targets\n")
        w("| target | result | verdict |")
        w("|---|---|---|")
        for t in targets:
            w(f"| {t[0]} | {t[1]} | {t[2]} |")
        w("")
    return "\n".join(L) + "\n"


def _ratio(a, b):
    if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)):
        return math.nan
    if b == 0:
        return math.inf if a > 0 else (1.0 if a == 0 else math.nan)
    return a / b


def render_continuous(w, cont: list, args) -> list:
    ref = "uavtrack multistart"
    w("## 1. Continuous problem (H = 10)\n")
    w(f"Every method starts from the same {args.starts} plans: the initial controls of uavtrack's "
      f"multi-start (`--solver multistart --starts {args.starts} --seed {args.seed} --algorithm "
      f"{MULTISTART_ALGORITHM} --threads {args.threads}`). "
      "*best* / *mean*: final objective over the starts; *hits*: starts whose final objective "
      f"is within {HIT_TOL:g} (relative) of the best known (the best of every method on that "
      "instance); *median t*: median time per solve (uavtrack: `solve_time_s` of its JSON, "
      "per start for the multi-start; IPOPT: CasADi's `t_wall_total`, the symbolic set-up "
      "excluded, derivatives evaluated by CasADi's SX virtual machine; NLopt: wall time of "
      "`optimize()`, Python callbacks to CasADi included); *total t*: all starts (for the "
      "multi-start, its own total). The four ratios are uavtrack multi-start / this row, "
      "measured in this run, column by column: best (multi-start best vs best-of-10), mean, hits "
      "and median time per solve (below 1: uavtrack faster). Peers' objectives are the numpy J "
      "of their final plan clipped to the bounds (the speeds form is turned into accelerations "
      "a_k = (V_{k+1} - V_k) / T). IPOPT runs with tol 1e-10, exact Hessian, max_iter 3000 and "
      f"max_wall_time {args.ipopt_max_wall:g} s per solve; NLopt with ftol_rel "
      f"{solvers.NLOPT_FTOL_REL:g}, xtol_rel {solvers.NLOPT_XTOL_REL:g}, maxeval "
      f"{solvers.NLOPT_MAXEVAL}. *not converged*: the solver stopped on a limit or an error "
      "(its last plan still counts); *errors*: runs that raised an error.\n")
    # Summary over instances.
    w("### Summary over instances\n")
    w("| method | instances at best known | multi-start ≤ this best | mean hits | "
      "median t / solve | geo-mean time ratio | not converged | errors |")
    w("|---|---|---|---|---|---|---|---|")
    for key in method_order(cont):
        ms = [i["methods"].get(key) for i in cont]
        ms = [m for m in ms if m is not None]
        if not ms:
            continue
        at_best = sum(1 for i in cont if key in i["methods"] and
                      (i["methods"][key].get("best", math.nan) - i["best_known"])
                      / abs(i["best_known"]) <= HIT_TOL)
        le, n_le = 0, 0
        ratios = []
        for i in cont:
            r, pm = i["methods"].get(ref, {}), i["methods"].get(key, {})
            a, b = r.get("best", math.nan), pm.get("best", math.nan)
            if math.isfinite(a) and math.isfinite(b):
                n_le += 1
                le += a <= b + HIT_TOL * abs(b)
            tr = _ratio(r.get("median_time_s"), pm.get("median_time_s"))
            if math.isfinite(tr) and tr > 0:
                ratios.append(tr)
        hits = np.mean([m.get("hits", 0) for m in ms])
        times = [r["time_s"] for m in ms for r in m.get("runs", [])
                 if math.isfinite(r.get("time_s", math.nan))]
        geo = math.exp(np.mean(np.log(ratios))) if ratios else math.nan
        failed = sum(m.get("n_failed", 0) - m.get("n_errors", 0) for m in ms)
        errors = sum(m.get("n_errors", 0) for m in ms) + sum(1 for m in ms if "error" in m)
        n_runs = sum(m.get("n_runs", 0) for m in ms)
        w(f"| {key} | {at_best}/{len(cont)} | {le}/{n_le} | {hits:.1f}/{args.starts} | "
          f"{ftime(float(np.median(times)) if times else math.nan)} | {fratio(geo)} | "
          f"{failed}/{n_runs} | {errors} |")
    w("")
    # Per instance.
    w("### Per instance\n")
    for inst in cont:
        w(f"#### {inst['name']} ({inst['n_uav']} UAV, {inst['n_target']} target, "
          f"`{inst['scenario']}`) — best known {fnum(inst['best_known'], '{:.9f}')}\n")
        for n in inst["notes"]:
            w(f"Note: {n}\n")
        w("| method | best | mean | hits | median t | total t | ratio best | ratio mean | "
          "ratio hits | ratio t | statuses |")
        w("|---|---|---|---|---|---|---|---|---|---|---|")
        r = inst["methods"].get(ref, {})
        for key in method_order([inst]):
            m = inst["methods"].get(key)
            if m is None:
                continue
            if "error" in m and not m.get("runs"):
                w(f"| {key} | failed: {m['error']} | | | | | | | | | |")
                continue
            st = ", ".join(f"{k} ×{v}" for k, v in m.get("statuses", {}).items())
            w(f"| {key} | {fnum(m.get('best'))} | {fnum(m.get('mean'))} | "
              f"{m.get('hits', 0)}/{m.get('n_runs', 0)} | {ftime(m.get('median_time_s'))} | "
              f"{ftime(m.get('total_time_s'))} | {fratio(_ratio(r.get('best'), m.get('best')), '{:.7f}')} | "
              f"{fratio(_ratio(r.get('mean'), m.get('mean')), '{:.5f}')} | "
              f"{fratio(_ratio(float(r.get('hits', math.nan)), float(m.get('hits', math.nan))))} | "
              f"{fratio(_ratio(r.get('median_time_s'), m.get('median_time_s')))} | {st} |")
        w("")
    # Cross-check.
    w("## 2. Cross-check of the objective\n")
    xs = [x for i in cont for x in i["xcheck"]]
    bad = [x for x in xs if not x["rel"] <= XCHECK_TOL]
    worst = max((x["rel"] for x in xs), default=math.nan)
    w(f"CasADi's J at the {len(xs)} plans uavtrack returned (multi-start best and every local "
      f"solve) against uavtrack's reported J: largest relative difference {fnum(worst, '{:.2e}')}"
      f" (tolerance {XCHECK_TOL:g}); {len(bad)} outside.\n")
    for x in bad[:20]:
        w(f"- {x['what']}: {x.get('error') or ('uavtrack %r, CasADi %r' % (x['uavtrack'], x['casadi']))}")
    rs = [x for i in cont for x in i["reverse_xcheck"]]
    rbad = [x for x in rs if not x["rel"] <= XCHECK_TOL]
    rworst = max((x["rel"] for x in rs), default=math.nan)
    w(f"\n`uavtrack evaluate` at the {len(rs)} best plans of the peers against the numpy J: "
      f"largest relative difference {fnum(rworst, '{:.2e}')}; {len(rbad)} outside {XCHECK_TOL:g}.\n")
    for x in rbad[:20]:
        w(f"- {x['what']}: {x.get('error') or ('uavtrack %r, numpy %r' % (x['uavtrack'], x['numpy']))}")
    if rbad:
        w("")

    # Targets.
    out = []
    for label, keys in (("IPOPT box", ["IPOPT box"]), ("IPOPT speeds", ["IPOPT speeds"]),
                        ("IPOPT (better of both forms)", ["IPOPT box", "IPOPT speeds"])):
        n_ok, n_all, ratios = 0, 0, []
        for i in cont:
            ms = i["methods"].get("uavtrack multistart", {})
            peer = [i["methods"].get(k, {}) for k in keys]
            pb = min((p.get("best", math.nan) for p in peer), default=math.nan)
            pb = pb if math.isfinite(pb) else math.nan
            if not math.isfinite(ms.get("best", math.nan)) or not math.isfinite(pb):
                continue
            n_all += 1
            if ms["best"] <= pb * (1 + HIT_TOL) if pb > 0 else ms["best"] <= pb:
                n_ok += 1
        share = n_ok / n_all if n_all else math.nan
        verdict = "met" if n_all and share >= TARGET_SHARE else ("no data" if not n_all else "**MISSED**")
        out.append((f"uavtrack multi-start({args.starts}) objective ≤ {label} best-of-"
                    f"{args.starts} (within {HIT_TOL:g}) on ≥ 95 % of instances",
                    f"{n_ok}/{n_all} ({100 * share:.0f} %)" if n_all else "–", verdict))
    for key in ("IPOPT box", "IPOPT speeds"):
        sp = []
        for i in cont:
            a = i["methods"].get("uavtrack multistart", {}).get("median_time_s", math.nan)
            b = i["methods"].get(key, {}).get("median_time_s", math.nan)
            if math.isfinite(a) and math.isfinite(b) and a > 0:
                sp.append(b / a)
        if sp:
            med, lo = float(np.median(sp)), float(np.min(sp))
            verdict = "met" if lo >= TARGET_SPEEDUP else (
                "met on the median, **MISSED** on some instances" if med >= TARGET_SPEEDUP
                else "**MISSED**")
            out.append((f"≥ {TARGET_SPEEDUP:g}× less time per solve than {key} "
                        "(uavtrack multi-start median per-start time vs peer median per solve)",
                        f"speed-up median {med:.3g}×, smallest {lo:.3g}×", verdict))
        else:
            out.append((f"≥ {TARGET_SPEEDUP:g}× less time per solve than {key}", "–", "no data"))
    return out


def render_discrete(w, disc: list, args) -> list:
    w("## 3. Discrete problem: SCIP on the exported MINLP\n")
    w(f"SCIP reads the file written by `uavtrack export-minlp` (`Model.readProblem`), with "
      f"limits/gap = {solvers.SCIP_GAP:g}, numerics/feastol = {solvers.SCIP_FEASTOL:g} and a time "
      f"limit of {args.scip_time_limit:g} s per instance; its time is `getSolvingTime()` "
      "(reading the file excluded). uavtrack's time is its JSON `time_s` (pre-computation + "
      "search). *python* is an independent re-implementation of the tree search (full "
      "enumeration or PrunMethod-A/B, best surviving leaf by the numpy J). *same optimum*: SCIP and "
      f"python against uavtrack, {DISC_TOL:g} relative. SCIP status `gaplimit` means solved to "
      "the gap limit; on a time-limit hit the SCIP column is its best plan found, if any.\n")
    w("| instance | uavtrack | uavtrack t | python | SCIP | SCIP status | SCIP t | binaries | "
      "same optimum | time ratio SCIP / uavtrack |")
    w("|---|---|---|---|---|---|---|---|---|---|")
    out_rows = []
    for d in disc:
        u = d.get("uavtrack", {})
        p = d.get("python", {})
        s = d.get("scip", {})
        uJ, pJ, sJ = u.get("objective"), p.get("objective"), s.get("objective")
        same = []
        if uJ is not None and pJ is not None:
            same.append("python " + ("yes" if abs(pJ - uJ) <= DISC_TOL * abs(uJ) else "**NO**"))
        status = s.get("status", "?")
        solved = status in ("optimal", "gaplimit")  # gaplimit: solved to limits/gap
        if uJ is not None and sJ is not None:
            ok = abs(sJ - uJ) <= DISC_TOL * abs(uJ)
            same.append("SCIP " + ("yes" if ok else ("**NO**" if solved else "no (not solved)")))
        ut_t, sc_t = u.get("time_s", math.nan), s.get("time_s", math.nan)
        ratio = sc_t / ut_t if (math.isfinite(ut_t) and ut_t > 0 and math.isfinite(sc_t)) else math.nan
        if status == "timelimit":
            db = s.get("dual_bound")
            db = fnum(db) if db is not None and abs(db) < 1e19 else "none"
            status = f"**time limit** ({args.scip_time_limit:g} s), dual bound {db}"
            rtxt = f"> {fratio(ratio)} (time limit)"
        else:
            rtxt = fratio(ratio)
        d["_ratio"], d["_solved"] = ratio, solved
        d["_same"] = solved and uJ is not None and sJ is not None and abs(sJ - uJ) <= DISC_TOL * abs(uJ)
        uJtxt = fnum(uJ) if uJ is not None else f"failed: {u.get('error')}"
        pJtxt = fnum(pJ) if pJ is not None else f"failed: {p.get('error')}"
        w(f"| {d['name']} | {uJtxt} | {ftime(ut_t)} | {pJtxt} | {fnum(sJ)} | {status} | "
          f"{ftime(sc_t)} | {s.get('n_binaries', '–')} | {', '.join(same) or '–'} | {rtxt} |")
    w("")
    solved = [d for d in disc if d["_solved"]]
    n_same = sum(1 for d in solved if d["_same"])
    ratios = [d["_ratio"] for d in solved if math.isfinite(d["_ratio"])]
    n_limit = sum(1 for d in disc if d.get("scip", {}).get("status") == "timelimit")
    n_other = len(disc) - len(solved) - n_limit
    out_rows.append(("identical optimum, SCIP vs uavtrack tree (1e-6 relative), instances SCIP "
                     "solved", f"{n_same}/{len(solved)}",
                     "met" if solved and n_same == len(solved) else ("no data" if not solved else "**MISSED**")))
    if ratios:
        lo = min(ratios)
        out_rows.append((f"uavtrack tree ≥ {TARGET_TREE_SPEEDUP:g}× faster than SCIP on the same "
                         "MINLP (instances SCIP solved)",
                         f"smallest ratio {lo:.3g}×, median {float(np.median(ratios)):.3g}×",
                         "met" if lo >= TARGET_TREE_SPEEDUP else "**MISSED**"))
    out_rows.append(("SCIP time-limit hits / other failures", f"{n_limit} / {n_other} of {len(disc)}",
                     "reported"))
    return out_rows


# ---------------------------------------------------------------------------

def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="3 random scenarios and 5 small MINLPs")
    ap.add_argument("--random", type=int, default=None,
                    help="number of random continuous scenarios (default 20, 3 with --quick)")
    ap.add_argument("--starts", type=int, default=10)
    ap.add_argument("--algorithms", default=None,
                    help="uavtrack local algorithms, comma separated (default: all it offers)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--scip-time-limit", type=float, default=60.0, help="seconds per instance")
    ap.add_argument("--bin", type=Path, default=ROOT / "target" / "release" / "uavtrack")
    ap.add_argument("--ipopt-max-wall", type=float, default=30.0,
                    help="IPOPT max_wall_time per solve in seconds (default 30; 0: none)")
    ap.add_argument("--threads", type=int, default=1,
                    help="uavtrack --threads (default 1: every solver on one core)")
    ap.add_argument("--no-build", action="store_true", help="do not run cargo build --release")
    ap.add_argument("--skip-continuous", action="store_true")
    ap.add_argument("--skip-discrete", action="store_true")
    ap.add_argument("--out", type=Path, default=HERE / "out")
    ap.add_argument("--continuous-from", type=Path, default=None,
                    help="take part 1-2 results from an earlier peers.json instead of running them")
    ap.add_argument("--discrete-from", type=Path, default=None,
                    help="take part 3 results from an earlier peers.json instead of running it")
    ap.add_argument("--only", default=None,
                    help="comma-separated instance names to run (e.g. 'paper,random-3,paper H=2')")
    args = ap.parse_args()
    args.only = [x.strip() for x in args.only.split(",")] if args.only else None

    out = args.out
    (out / "scenarios").mkdir(parents=True, exist_ok=True)
    (out / "minlp").mkdir(parents=True, exist_ok=True)
    build_error = None
    if not args.no_build:
        build_error = build_uavtrack(out / "cargo-build.log")
    ut = Uavtrack(args.bin, args.threads)
    if build_error:
        ut.error = build_error
    meta = {"date": dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z"),
            "machine": machine_info(), "versions": peer_versions(ut),
            "command": "bash bench/peers/run.sh " + " ".join(sys.argv[1:]),
            "build_error": build_error}
    if not ut.ok:
        print(f"warning: uavtrack unavailable: {ut.error}", file=sys.stderr)
    if args.algorithms:
        args.algorithms = [a.strip() for a in args.algorithms.split(",") if a.strip()]
    else:
        args.algorithms = discover_algorithms(ut) if ut.ok else ["panoc"]
    if MULTISTART_ALGORITHM in args.algorithms:  # the multi-start's algorithm first
        args.algorithms.remove(MULTISTART_ALGORITHM)
        args.algorithms.insert(0, MULTISTART_ALGORITHM)
    meta["algorithms"] = args.algorithms

    cont, disc = [], []
    if args.continuous_from:
        prev = json.loads(Path(args.continuous_from).read_text())
        cont = prev.get("continuous", [])
        meta["continuous_from"] = {"file": rel(args.continuous_from),
                                   "date": prev.get("meta", {}).get("date")}
    elif not args.skip_continuous:
        for name, path in continuous_instances(args, out / "scenarios"):
            if args.only and name not in args.only:
                continue
            t0 = time.perf_counter()
            try:
                inst = run_continuous_instance(name, path, ut, args, out / "plans" / name)
            except Exception:  # noqa: BLE001
                traceback.print_exc()
                continue
            cont.append(inst)
            m = inst["methods"]
            print(f"[continuous] {name}: best known {inst['best_known']:.9f}; " + "; ".join(
                f"{k} {m[k].get('best', math.nan):.6f}" for k in m) +
                f" ({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    if args.discrete_from:
        prev = json.loads(Path(args.discrete_from).read_text())
        disc = prev.get("discrete", [])
        meta["discrete_from"] = {"file": rel(args.discrete_from),
                                 "date": prev.get("meta", {}).get("date")}
    elif not args.skip_discrete:
        for label, path, H, solver, k in discrete_instances(args, out / "scenarios"):
            if args.only and label not in args.only:
                continue
            t0 = time.perf_counter()
            try:
                d = run_discrete_instance(label, path, H, solver, k, ut, args, out / "minlp")
            except Exception:  # noqa: BLE001
                traceback.print_exc()
                continue
            disc.append(d)
            print(f"[discrete] {label}: uavtrack {d.get('uavtrack', {}).get('objective')}, "
                  f"python {d.get('python', {}).get('objective')}, SCIP "
                  f"{d.get('scip', {}).get('objective')} ({d.get('scip', {}).get('status')}) "
                  f"({time.perf_counter() - t0:.0f} s)", file=sys.stderr)

    md = render(meta, cont, disc, args)
    (out / "peers.md").write_text(md)
    (out / "peers.json").write_text(json.dumps({"meta": meta, "continuous": cont,
                                                "discrete": disc}, indent=1, default=str))
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
