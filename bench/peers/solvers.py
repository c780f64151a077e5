"""Peer solvers of the NBO problem: IPOPT (CasADi nlpsol), NLopt, SCIP.

Every solver returns a dict with the same keys:
    objective   J of the returned plan, evaluated by nbo.objective_numpy at
                the plan clipped to the control bounds (so every peer is
                scored by the same function on a feasible plan)
    u           flat box-form controls (numpy array) or None
    time_s      solve time (see each solver for what it measures)
    status      solver status text
    iterations  iteration count where the solver reports one
    ok          True when the solver ended normally
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time

import numpy as np

import nbo

IPOPT_OPTIONS = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "ipopt.tol": 1e-10,
    "ipopt.max_iter": 3000,
    "ipopt.hessian_approximation": "exact",
    "print_time": False,
    "record_time": True,
}

NLOPT_FTOL_REL = 1e-12
NLOPT_XTOL_REL = 1e-10
NLOPT_MAXEVAL = 3000


def _failed(status: str, t: float = math.nan) -> dict:
    return {"objective": math.nan, "u": None, "time_s": t, "status": status,
            "iterations": None, "ok": False}


def _score(sc: nbo.Scenario, u) -> tuple[np.ndarray, float]:
    lo, hi = sc.box_bounds()
    u = np.clip(np.asarray(u, dtype=float), lo, hi)
    return u, nbo.objective_numpy(sc, u)


def ipopt_options(max_wall: float | None = None) -> dict:
    opts = dict(IPOPT_OPTIONS)
    if max_wall:
        opts["ipopt.max_wall_time"] = float(max_wall)
    return opts


class IpoptBox:
    """IPOPT on the box of controls (accelerations and banks, speed clamp inside J)."""

    name = "IPOPT box"

    def __init__(self, sc: nbo.Scenario, max_wall: float | None = None):
        import casadi as ca

        self.sc = sc
        u, J, _ = nbo.casadi_box(sc)
        self.solver = ca.nlpsol("ipopt_box", "ipopt", {"x": u, "f": J}, ipopt_options(max_wall))
        self.lo, self.hi = sc.box_bounds()

    def solve(self, u0) -> dict:
        try:
            x0 = np.clip(np.asarray(u0, dtype=float), self.lo, self.hi)
            r = self.solver(x0=x0, lbx=self.lo, ubx=self.hi)
            st = self.solver.stats()
            u, J = _score(self.sc, np.array(r["x"]).ravel())
            return {"objective": J, "u": u, "time_s": float(st["t_wall_total"]),
                    "status": st["return_status"], "iterations": int(st["iter_count"]),
                    "ok": bool(st["success"]), "solver_objective": float(r["f"])}
        except Exception as e:  # noqa: BLE001 - a peer failure is a table entry
            return _failed(f"error: {e}")


class IpoptSpeeds:
    """IPOPT on the speeds-as-variables form (smooth J, linear rate constraints)."""

    name = "IPOPT speeds"

    def __init__(self, sc: nbo.Scenario, max_wall: float | None = None):
        import casadi as ca

        self.sc = sc
        w, J, g, self.lbw, self.ubw, self.lbg, self.ubg = nbo.casadi_speeds(sc)
        self.solver = ca.nlpsol("ipopt_speeds", "ipopt", {"x": w, "f": J, "g": g},
                                ipopt_options(max_wall))

    def solve(self, u0) -> dict:
        try:
            w0 = nbo.speeds_from_box(u0, self.sc)
            r = self.solver(x0=w0, lbx=self.lbw, ubx=self.ubw, lbg=self.lbg, ubg=self.ubg)
            st = self.solver.stats()
            u = nbo.box_from_speeds(np.array(r["x"]).ravel(), self.sc, clip=True)
            u, J = _score(self.sc, u)
            return {"objective": J, "u": u, "time_s": float(st["t_wall_total"]),
                    "status": st["return_status"], "iterations": int(st["iter_count"]),
                    "ok": bool(st["success"]), "solver_objective": float(r["f"])}
        except Exception as e:  # noqa: BLE001
            return _failed(f"error: {e}")


class NloptBox:
    """NLopt local gradient algorithm on the box form; gradients from CasADi.

    time_s is the wall time of opt.optimize(), which includes the Python
    callback that evaluates the CasADi function and its gradient.
    """

    def __init__(self, sc: nbo.Scenario, algorithm: str):
        import casadi as ca

        self.sc = sc
        self.algorithm = algorithm
        self.name = f"NLopt {algorithm}"
        u, J, _ = nbo.casadi_box(sc)
        self.fg = ca.Function("fg", [u], [J, ca.gradient(J, u)])
        self.lo, self.hi = sc.box_bounds()

    def solve(self, u0) -> dict:
        import nlopt

        n = self.sc.n_controls
        best = {"f": math.inf, "x": None, "evals": 0}

        def f(x, grad):
            J, g = self.fg(x)
            J = float(J)
            if grad.size > 0:
                grad[:] = np.array(g).ravel()
            best["evals"] += 1
            if J < best["f"]:
                best["f"], best["x"] = J, np.array(x, copy=True)
            return J

        try:
            opt = nlopt.opt(getattr(nlopt, self.algorithm), n)
            opt.set_lower_bounds(self.lo)
            opt.set_upper_bounds(self.hi)
            opt.set_min_objective(f)
            opt.set_ftol_rel(NLOPT_FTOL_REL)
            opt.set_xtol_rel(NLOPT_XTOL_REL)
            opt.set_maxeval(NLOPT_MAXEVAL)
            x0 = np.clip(np.asarray(u0, dtype=float), self.lo, self.hi)
            t0 = time.perf_counter()
            status = "?"
            try:
                opt.optimize(x0)
                code = opt.last_optimize_result()
                status = {1: "SUCCESS", 2: "STOPVAL_REACHED", 3: "FTOL_REACHED",
                          4: "XTOL_REACHED", 5: "MAXEVAL_REACHED",
                          6: "MAXTIME_REACHED"}.get(code, str(code))
                ok = code in (1, 2, 3, 4)
            except nlopt.RoundoffLimited:
                status, ok = "ROUNDOFF_LIMITED", True
            except Exception as e:  # noqa: BLE001
                status, ok = f"error: {type(e).__name__}: {e}", False
            t = time.perf_counter() - t0
            if best["x"] is None:
                return _failed(status, t)
            u, J = _score(self.sc, best["x"])
            return {"objective": J, "u": u, "time_s": t, "status": status,
                    "iterations": best["evals"], "ok": ok}
        except Exception as e:  # noqa: BLE001
            return _failed(f"error: {e}")


# ---------------------------------------------------------------------------
# SCIP on an exported MINLP (run in a child process so a crash or a hang is a
# table entry, not the end of the harness)
# ---------------------------------------------------------------------------

SCIP_GAP = 1e-6
SCIP_FEASTOL = 1e-7


def scip_worker(lp_path: str, time_limit: float) -> dict:
    import pyscipopt

    m = pyscipopt.Model()
    m.hideOutput()
    t0 = time.perf_counter()
    m.readProblem(lp_path)
    read_s = time.perf_counter() - t0
    size = {"n_vars": m.getNVars(), "n_conss": m.getNConss(), "n_binaries": m.getNBinVars()}
    m.setParam("limits/gap", SCIP_GAP)
    m.setParam("numerics/feastol", SCIP_FEASTOL)
    m.setParam("limits/time", float(time_limit))
    m.optimize()
    status = m.getStatus()
    out = {"status": status, "time_s": m.getSolvingTime(), "read_s": read_s, **size,
           "n_sols": m.getNSols(), "nodes": m.getNNodes()}
    try:
        out["dual_bound"] = m.getDualbound()
    except Exception:  # noqa: BLE001
        out["dual_bound"] = None
    if m.getNSols() > 0:
        out["objective"] = m.getObjVal()
        out["gap"] = m.getGap()
        try:
            sol = m.getBestSol()
            out["ones"] = sorted(v.name for v in m.getVars()
                                 if v.vtype() == "BINARY" and m.getSolVal(sol, v) > 0.5)
        except Exception:  # noqa: BLE001
            pass
    return out


def scip_solve(lp_path: str, time_limit: float) -> dict:
    """Run SCIP on an LP file in a child process; hard stop at 2x limit + 60 s."""
    cmd = [sys.executable, __file__, "--scip-worker", lp_path, str(time_limit)]
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=2 * time_limit + 60)
    except subprocess.TimeoutExpired:
        return {"status": "killed (no answer within 2x the time limit + 60 s)",
                "time_s": time.perf_counter() - t0}
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("{")]
    if p.returncode != 0 or not lines:
        err = (p.stderr.strip().splitlines() or ["no output"])[-1]
        return {"status": f"error (exit {p.returncode}): {err}",
                "time_s": time.perf_counter() - t0}
    return json.loads(lines[-1])


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--scip-worker":
        print(json.dumps(scip_worker(sys.argv[2], float(sys.argv[3]))))
    else:
        raise SystemExit("usage: solvers.py --scip-worker MODEL.lp TIME_LIMIT")
