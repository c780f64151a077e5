"""Independent numpy implementation of the whole-path constraints of spec §9
(v3), written from the specification alone.

Within step k every UAV moves at constant ground velocity, so its path is
the segment from `p_jk` to `p_j,k+1`:

* a no-fly disc (centre `c`, radius `r`) constrains the distance from `c`
  to each segment, `dist(c, [p_jk, p_j,k+1]) >= r`;
* the separation constrains the closest approach of each pair during each
  step, `min over tau in [0, 1] of |w + tau v| >= min_separation` with
  `w = p_jk - p_lk`, `v = Delta_jk - Delta_lk`, `Delta_jk = p_j,k+1 - p_jk`
  (the relative motion is linear: the minimiser is `-w.v / |v|^2` clamped
  into [0, 1]);
* the violation of a plan is the largest shortfall `r - dist` and
  `min_separation - closest approach` over all steps, discs and pairs, or 0
  when every constraint holds; the plan is feasible when it is 0.

The kinematics (spec §1 with the wind of §9) roll a plan out to the sampled
positions: `x' = x + (V cos(theta) + wind.vx) T`, `y' = y + (V sin(theta) +
wind.vy) T`, `theta' = theta + g T tan(phi) / V`, `V' = clamp(V + a T,
speed_min, speed_max)`.

Used by test_path_constraints.py against `uavtrack evaluate`, `plan` and
`simulate`.
"""

from __future__ import annotations

import json
import math
import pathlib
import tomllib
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence

import numpy as np


@dataclass
class Disc:
    center: np.ndarray
    radius: float
    no_fly: bool
    occludes: bool


@dataclass
class Env:
    """What the constraints need of a scenario."""

    dt: float
    gravity: float
    wind: np.ndarray
    min_separation: float
    discs: List[Disc]
    uavs: List[Dict[str, Any]] = field(default_factory=list)

    @property
    def no_fly(self) -> List[Disc]:
        return [d for d in self.discs if d.no_fly]


def env_from_dict(d: Dict[str, Any]) -> Env:
    """The scenario's dt, gravity, wind, discs, separation and UAVs (with
    the spec's defaults: gravity 9.81, no wind, no separation, discs no-fly
    and occluding)."""
    wind = d.get("wind", {})
    discs = [
        Disc(np.array([float(o["x"]), float(o["y"])]), float(o["radius"]),
             bool(o.get("no_fly", True)), bool(o.get("occludes", True)))
        for o in d.get("obstacle", [])
    ]
    return Env(
        dt=float(d["dt"]),
        gravity=float(d.get("gravity", 9.81)),
        wind=np.array([float(wind.get("vx", 0.0)), float(wind.get("vy", 0.0))]),
        min_separation=float(d.get("constraints", {}).get("min_separation", 0.0)),
        discs=discs,
        uavs=list(d["uav"]),
    )


def env_from_toml(text: str) -> Env:
    return env_from_dict(tomllib.loads(text))


def rollout(env: Env, controls: Sequence[Sequence[Dict[str, float]]]) -> np.ndarray:
    """Ground positions of every UAV at steps 0..H, shape (n_uav, H + 1, 2),
    for the plan JSON's `controls` (per UAV, per step `accel`, `bank_deg`)."""
    T, g = env.dt, env.gravity
    out = []
    for u, seq in zip(env.uavs, controls):
        x, y = float(u["x"]), float(u["y"])
        V, th = float(u["speed"]), math.radians(float(u["heading_deg"]))
        pts = [(x, y)]
        for c in seq:
            a, phi = float(c["accel"]), math.radians(float(c["bank_deg"]))
            x, y, th, V = (
                x + (V * math.cos(th) + env.wind[0]) * T,
                y + (V * math.sin(th) + env.wind[1]) * T,
                th + g * T * math.tan(phi) / V,
                min(max(V + a * T, float(u["speed_min"])), float(u["speed_max"])),
            )
            pts.append((x, y))
        out.append(pts)
    return np.array(out, dtype=float)


def segment_distance(c: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from the point `c` (shape (2,)) to the segments `[a, b]`
    (arrays of shape (..., 2))."""
    ab = b - a
    len2 = np.einsum("...i,...i->...", ab, ab)
    num = np.einsum("...i,...i->...", c - a, ab)
    t = np.where(len2 > 0.0, num / np.where(len2 > 0.0, len2, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    q = a + t[..., None] * ab - c
    return np.sqrt(np.einsum("...i,...i->...", q, q))


def closest_approach(pj: np.ndarray, pl: np.ndarray) -> np.ndarray:
    """Smallest distance of two UAVs during each step: `pj`, `pl` are their
    positions at steps 0..H (shape (H + 1, 2)); returns shape (H,)."""
    w = pj[:-1] - pl[:-1]
    v = (pj[1:] - pj[:-1]) - (pl[1:] - pl[:-1])
    vv = np.einsum("ki,ki->k", v, v)
    wv = np.einsum("ki,ki->k", w, v)
    tau = np.where(vv > 0.0, -wv / np.where(vv > 0.0, vv, 1.0), 0.0)
    tau = np.clip(tau, 0.0, 1.0)
    m = w + tau[:, None] * v
    return np.sqrt(np.einsum("ki,ki->k", m, m))


@dataclass
class PathCheck:
    """Per-step clearances and margins of a path (steps 0..H-1, segment k
    from sample k to sample k + 1)."""

    # (n_uav, n_no_fly, H): dist(c, segment) - r.
    disc_margin: np.ndarray
    # (pairs, H): closest approach - min_separation; pairs in (j, l), j < l order.
    pair_margin: np.ndarray
    pairs: List[tuple]

    @property
    def clearance(self) -> Optional[np.ndarray]:
        """Per step: min over UAVs and no-fly discs of dist - r (None without discs)."""
        if self.disc_margin.shape[1] == 0:
            return None
        return self.disc_margin.min(axis=(0, 1))

    @property
    def separation_margin(self) -> Optional[np.ndarray]:
        """Per step: smallest pairwise distance during the step - min_separation."""
        if self.pair_margin.shape[0] == 0:
            return None
        return self.pair_margin.min(axis=0)

    @property
    def violation(self) -> float:
        v = 0.0
        if self.disc_margin.size:
            v = max(v, float(-self.disc_margin.min()))
        if self.pair_margin.size:
            v = max(v, float(-self.pair_margin.min()))
        return v

    @property
    def feasible(self) -> bool:
        return self.violation == 0.0


def check_path(env: Env, positions: np.ndarray) -> PathCheck:
    """The constraints on the path through `positions` (n_uav, H + 1, 2)."""
    n, h1, _ = positions.shape
    H = h1 - 1
    discs = env.no_fly
    dm = np.empty((n, len(discs), H))
    for j in range(n):
        for i, d in enumerate(discs):
            dm[j, i] = segment_distance(d.center, positions[j, :-1], positions[j, 1:]) - d.radius
    pairs = []
    pm = []
    if env.min_separation > 0.0:
        for j in range(n):
            for l in range(j + 1, n):
                pairs.append((j, l))
                pm.append(closest_approach(positions[j], positions[l]) - env.min_separation)
    pm_arr = np.array(pm, dtype=float).reshape(len(pairs), H)
    return PathCheck(dm, pm_arr, pairs)


def check_plan(env: Env, controls) -> PathCheck:
    return check_path(env, rollout(env, controls))


def sampled_shortfall(env: Env, positions: np.ndarray) -> float:
    """The largest shortfall of the sampled positions alone (v2's
    constraints; negative when every sample is clear), for the tests that
    need a plan whose samples are all clear."""
    v = -math.inf
    n = positions.shape[0]
    for d in env.no_fly:
        dist = np.linalg.norm(positions - d.center, axis=-1)
        v = max(v, float((d.radius - dist).max()))
    if env.min_separation > 0.0:
        for j in range(n):
            for l in range(j + 1, n):
                dist = np.linalg.norm(positions[j] - positions[l], axis=-1)
                v = max(v, float((env.min_separation - dist).max()))
    return v


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return '"' + v + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    raise TypeError(v)


def to_toml(d: Dict[str, Any]) -> str:
    """A scenario dict (the TOML's shape) as TOML text."""
    out = []
    for k, v in d.items():
        if not isinstance(v, (dict, list)) or (isinstance(v, list) and v and not isinstance(v[0], dict)):
            out.append(f"{k} = {_fmt(v)}")
    for k, v in d.items():
        if isinstance(v, dict):
            out += ["", f"[{k}]"] + [f"{a} = {_fmt(b)}" for a, b in v.items()]
    for k, v in d.items():
        if isinstance(v, list) and v and isinstance(v[0], dict):
            for item in v:
                out += ["", f"[[{k}]]"]
                out += [f"{a} = {_fmt(b)}" for a, b in item.items() if not isinstance(b, dict)]
                for a, b in item.items():
                    if isinstance(b, dict):
                        out += [f"[{k}.{a}]"] + [f"{x} = {_fmt(y)}" for x, y in b.items()]
    return "\n".join(out) + "\n"


def write(tmp: pathlib.Path, name: str, d: Dict[str, Any],
          plans: Sequence[Any] = ()) -> tuple:
    """Writes the scenario `d` as `tmp/NAME.toml` and each plan's controls
    as `tmp/NAME-plan-I.json`; returns the scenario's path and the plans'
    paths (the files the command line reads)."""
    sc = tmp / f"{name}.toml"
    sc.write_text(to_toml(d))
    files = []
    for i, p in enumerate(plans):
        f = tmp / f"{name}-plan-{i}.json"
        f.write_text(json.dumps({"controls": p}))
        files.append(f)
    return sc, files
