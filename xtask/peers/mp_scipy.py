"""Peer: the multi-position fit |M^-1 (l - B)| = g (9 parameters, lower-triangular M) by
scipy.optimize.least_squares on the same poses imu-lsq fits, for MD (pose means weighted by
1/sqrt(g^T C g)) and RD (every sample, unit weights). Prints JSON: parameters, time.

Run: python3 xtask/peers/mp_scipy.py POSES.json REPEATS   (numpy, scipy)
POSES.json: {"gravity": g, "poses": [[[x, y, z], ...], ...]} (written by `cargo xtask peers`).
"""
import json
import statistics
import sys
import time

import numpy as np
from scipy.optimize import least_squares

POS = [(0, 0), (1, 1), (2, 2), (1, 0), (2, 0), (2, 1)]


def unpack(x):
    m = np.zeros((3, 3))
    for k, (r, c) in enumerate(POS):
        m[r, c] = x[3 + k]
    return m, x[:3]


def main():
    d = json.load(open(sys.argv[1]))
    reps = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    g = d["gravity"]
    poses = [np.array(p) for p in d["poses"]]
    means = np.array([p.mean(axis=0) for p in poses])
    covs = np.array([np.cov(p.T, ddof=1) / len(p) for p in poses])
    samples = np.vstack(poses)
    x0 = np.array([0, 0, 0, 1, 1, 1, 0, 0, 0], dtype=float)

    def res_md(x):
        m, b = unpack(x)
        q = np.linalg.inv(m)
        a = (means - b) @ q.T
        s = np.linalg.norm(a, axis=1)
        gg = (a @ q) / s[:, None]
        return (s - g) / np.sqrt(np.einsum("ni,nij,nj->n", gg, covs, gg))

    def res_rd(x):
        m, b = unpack(x)
        a = (samples - b) @ np.linalg.inv(m).T
        return np.linalg.norm(a, axis=1) - g

    out = {}
    for name, f in [("md", res_md), ("rd", res_rd)]:
        times = []
        for _ in range(reps):
            t0 = time.perf_counter()
            r = least_squares(f, x0, method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12)
            times.append(time.perf_counter() - t0)
        out[name] = {"x": r.x.tolist(), "median_s": statistics.median(times), "nfev": int(r.nfev)}
    import scipy
    out["versions"] = {"numpy": np.__version__, "scipy": scipy.__version__}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
