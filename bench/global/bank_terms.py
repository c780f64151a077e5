"""The terms of dJ/dphi on the `paper` preset, in an independent numpy
implementation of spec §1-3 (docs/research/global-bound.md, "What the open targets need").

    dJ/dphi_i = -sum_j tr(W_j dY_j/dphi_i),  W_j = G P_j Psi_j P_j G^T >= 0,

with Y_j = R_j^-1 the information of step j and Psi_j = I + F^T A_{j+1}^T
Psi_{j+1} A_{j+1} F, A = P Pp^-1 (the adjoint weight of the later steps).
At random plans of the control box the script checks the formula against
central differences of J, and reports, per (bank i, step j): the smallest
term, the smallest eigenvalue of dY_j/dphi_i relative to its largest, the
largest anisotropy (l1 - l2)/(l1 + l2) of W_j, and the anisotropy the
term tolerates in the worst orientation of W_j.

    python3 bench/global/bank_terms.py [H] [SAMPLES]     (needs numpy)
"""

import sys

import numpy as np

# The `paper` preset (crates/uavtrack/src/scenario/presets/paper.toml).
T, g, ALT = 1.0, 9.81, 50.0
RANGE_NOISE, BEARING_NOISE, FLOOR = 0.1, 0.0314, 1.0
AMAX, BMAX, VMIN, VMAX = 5.0, np.radians(5.0), 5.0, 15.0
UAV0 = (0.0, 0.0, 10.0, 0.0)  # x, y, speed, heading
XI0 = np.array([40.0, 40.0, 1.0, 0.5])
P0 = np.diag([100.0, 100.0, 4.0, 4.0])
QN = 0.5

F = np.eye(4)
F[0, 2] = F[1, 3] = T
Q = QN * np.block([[T**3 / 3 * np.eye(2), T**2 / 2 * np.eye(2)], [T**2 / 2 * np.eye(2), T * np.eye(2)]])
G = np.zeros((2, 4))
G[0, 0] = G[1, 1] = 1.0


def information(d):
    """R^-1 for the ground offset d (UAV -> target), spec §2."""
    rho2 = d @ d + ALT * ALT
    rho = np.sqrt(rho2)
    sa = FLOOR + RANGE_NOISE * rho
    sc = FLOOR + BEARING_NOISE * rho
    r = sc * sc * np.eye(2) + (sa * sa - sc * sc) * np.outer(d, d) / rho2
    return np.linalg.inv(r)


def positions(u, h):
    x, y, v, th = UAV0
    out = []
    for k in range(h):
        a, ph = u[2 * k], u[2 * k + 1]
        x, y, th, v = x + v * T * np.cos(th), y + v * T * np.sin(th), th + g * T * np.tan(ph) / v, min(max(v + a * T, VMIN), VMAX)
        out.append(np.array([x, y]))
    return out


def run(u, h):
    s = positions(u, h)
    p, xi = P0.copy(), XI0.copy()
    total, post, prior = 0.0, [], []
    for k in range(h):
        xi = F @ xi
        pp = F @ p @ F.T + Q
        p = np.linalg.inv(np.linalg.inv(pp) + G.T @ information(G @ xi - s[k]) @ G)
        total += np.trace(p)
        post.append(p)
        prior.append(pp)
    return total, post, prior


def main():
    h = int(sys.argv[1]) if len(sys.argv) > 1 else 6
    samples = int(sys.argv[2]) if len(sys.argv) > 2 else 2000
    rng = np.random.default_rng(1)
    lo = np.tile([-AMAX, -BMAX], h)
    hi = -lo
    shape = (h - 1, h)
    term_min = np.full(shape, np.inf)
    eig_ratio = np.full(shape, np.inf)
    aniso = np.zeros(h)
    tolerated = np.full(shape, np.inf)
    worst_fd = 0.0
    eps = 1e-6
    for _ in range(samples):
        u = lo + (hi - lo) * rng.random(2 * h)
        _, post, prior = run(u, h)
        a = [post[k] @ np.linalg.inv(prior[k]) for k in range(h)]
        psi = [None] * h
        psi[h - 1] = np.eye(4)
        for k in range(h - 2, -1, -1):
            m = a[k + 1] @ F
            psi[k] = np.eye(4) + m.T @ psi[k + 1] @ m
        w = [G @ post[k] @ psi[k] @ post[k] @ G.T for k in range(h)]
        for k in range(h):
            ev = np.linalg.eigvalsh(w[k])
            aniso[k] = max(aniso[k], (ev[1] - ev[0]) / (ev[1] + ev[0]))
        for i in range(h - 1):
            up, um = u.copy(), u.copy()
            up[2 * i + 1] += eps
            um[2 * i + 1] -= eps
            sp, sm = positions(up, h), positions(um, h)
            xi = XI0.copy()
            grad = 0.0
            for k in range(h):
                xi = F @ xi
                dy = (information(G @ xi - sp[k]) - information(G @ xi - sm[k])) / (2 * eps)
                t = np.trace(w[k] @ dy)
                grad -= t
                if k > i:
                    term_min[i, k] = min(term_min[i, k], t)
                    mu = np.linalg.eigvalsh(dy)
                    eig_ratio[i, k] = min(eig_ratio[i, k], mu[0] / abs(mu[1]))
                    tolerated[i, k] = min(tolerated[i, k], (mu[0] + mu[1]) / (mu[1] - mu[0]))
            fd = (run(up, h)[0] - run(um, h)[0]) / (2 * eps)
            worst_fd = max(worst_fd, abs(grad - fd) / max(1.0, abs(fd)))
    np.set_printoptions(precision=3, suppress=True, linewidth=160)
    print(f"paper H = {h}, {samples} random plans; rows: bank i, columns: step j (positions 1..H)")
    print(f"adjoint formula against central differences: largest relative error {worst_fd:.1e}")
    print("smallest term tr(W_j dY_j/dphi_i) (inf: no term)")
    print(term_min)
    print("smallest eigenvalue of dY_j/dphi_i over its largest")
    print(eig_ratio)
    print("largest anisotropy of W_j, per step")
    print(aniso)
    print("anisotropy of W_j the term tolerates in the worst orientation")
    print(tolerated)


if __name__ == "__main__":
    main()
