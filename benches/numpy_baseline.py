#!/usr/bin/env python3
"""NumPy baseline for forcelattice's kernels, measured in the same run as the Rust engine.

What a physicist would write: the same rules on a periodic slab, one vectorised array operation
per layer (np.roll for the neighbours), a Python loop over the layers. Each case is timed on
NumPy, then the same scenario is run by the Rust binary (`forcelattice run`, one thread), and the
ratio of grain-update rates is printed as a table (and as JSON with --json).

Usage (from the repository root, after `cargo build --release`):

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE python3 benches/numpy_baseline.py

(OPENBLAS_* may be set on this machine for old OpenBLAS builds; they slow a current NumPy, so the
fair comparison unsets them for this command only. Elementwise NumPy does not call BLAS anyway.)
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

WIDTH = 4096


def three_neighbour(width, layers, theta_deg=35.0, alpha=0.7, w=1.0):
    t = math.radians(theta_deg)
    s, c = math.sin(t), math.cos(t)
    inv_sum, inv_sin = 1.0 / (c + alpha), 1.0 / s
    fx = np.zeros(width)
    fz = np.zeros(width)
    for _ in range(layers):
        sm = (fz + w) * inv_sum
        d = fx * inv_sin
        f1 = 0.5 * (sm - d)
        f3 = 0.5 * (sm + d)
        # grain a pushes f1 down-left (a-1), alpha*sum down (a), f3 down-right (a+1)
        fx = np.roll(f3 * s, 1) + np.roll(-f1 * s, -1)
        fz = np.roll(f3 * c, 1) + alpha * sm + np.roll(f1 * c, -1)
    return fz


def symmetric(width, layers, theta_deg=30.0, w=1.0):
    t = math.radians(theta_deg)
    s, c = math.sin(t), math.cos(t)
    fx = np.zeros(width)
    fz = np.zeros(width)
    for _ in range(layers):
        fzw = fz + w
        fl = 0.5 * (fzw / c - fx / s)
        fr = 0.5 * (fzw / c + fx / s)
        # staggered lattice: grain a pushes on a-1 (left) and a (right) of the next layer
        fx = np.roll(-fl * s, -1) + fr * s
        fz = np.roll(fl * c, -1) + fr * c
    return fz


def asymmetric(width, layers, theta_left_deg=40.0, theta_right_deg=20.0, w=1.0):
    tl, tr = math.radians(theta_left_deg), math.radians(theta_right_deg)
    sl, cl, sr, cr = math.sin(tl), math.cos(tl), math.sin(tr), math.cos(tr)
    inv = 1.0 / math.sin(tl + tr)
    fx = np.zeros(width)
    fz = np.zeros(width)
    for _ in range(layers):
        fzw = fz + w
        # fl along (-sl, cl), fr along (sr, cr), summing to (fx, fz + w)
        fl = (fzw * sr - fx * cr) * inv
        fr = (fx * cl + fzw * sl) * inv
        fx = np.roll(-fl * sl, -1) + fr * sr
        fz = np.roll(fl * cl, -1) + fr * cr
    return fz


def q_model2(width, layers, q=0.3, w=1.0):
    fz = np.zeros(width)
    for _ in range(layers):
        f = fz + w
        a = q * f
        fz = np.roll(a, -1) + (f - a)
    return fz


def q_model3(width, layers, q=(0.2, 0.5, 0.3), w=1.0):
    fz = np.zeros(width)
    for _ in range(layers):
        f = fz + w
        fz = np.roll(q[0] * f, -1) + q[1] * f + np.roll(q[2] * f, 1)
    return fz


def trollope(width, layers, theta_deg=30.0, k=0.5, w=1.0):
    t = math.radians(theta_deg)
    s, c = math.sin(t), math.cos(t)
    p_share, q_share = 1.0 / (c * (1.0 + k)), k / (c * (1.0 + k))
    r_share = (1.0 - k) * math.tan(t) / (1.0 + k)
    fx = np.zeros(width)
    fz = np.zeros(width)
    thrust = 0.0
    for _ in range(layers):
        # the diagonals p (down-right) and q (down-left) carried straight on, plus the shares of w
        p = 0.5 * (fz / c + fx / s) + w * p_share
        q = 0.5 * (fz / c - fx / s) + w * q_share
        # the row force grows by w r_share per grain toward the left wall
        thrust += width * w * r_share
        fx = np.roll(-q * s, -1) + p * s
        fz = np.roll(q * c, -1) + p * c
    return fz, thrust


def trollope_rectified(width, layers, theta_deg=30.0, k=0.5, w=1.0):
    t = math.radians(theta_deg)
    s, c, tt = math.sin(t), math.cos(t), math.tan(t)
    beta, g = (1.0 - k) * tt / (1.0 + k), (1.0 - k) / (1.0 + k)
    # r_out(j) = beta (Fz − Fx/t)(j) + g r_out(j + 1): a geometric filter from the right end,
    # truncated where g^L is below rounding (NumPy has no linear recurrence)
    taps = g ** np.arange(max(1, math.ceil(-53 * math.log(2) / math.log(g))))
    fx = np.zeros(width)
    fz = np.zeros(width)
    for _ in range(layers):
        fzw = fz + w
        a = beta * (fzw - fx / tt)
        r_out = np.convolve(a[::-1], taps)[:width][::-1]
        r_in = np.concatenate((r_out[1:], [0.0]))
        fxs = fx + (r_out - r_in)
        p = 0.5 * (fzw / c + fxs / s)
        q = 0.5 * (fzw / c - fxs / s)
        fx = np.roll(-q * s, -1) + p * s
        fz = np.roll(q * c, -1) + p * c
    return fz


def noisy_q_model3(width, layers, rng, w=1.0):
    fz = np.zeros(width)
    ones = np.ones(3)
    for _ in range(layers):
        q = rng.dirichlet(ones, width)
        f = fz + w
        fz = np.roll(q[:, 0] * f, -1) + q[:, 1] * f + np.roll(q[:, 2] * f, 1)
    return fz


def noisy_q_model(width, layers, rng, w=1.0):
    fz = np.zeros(width)
    for _ in range(layers):
        q = rng.random(width)
        f = fz + w
        fz = np.roll(q * f, -1) + (1.0 - q) * f
    return fz


def noisy_three_neighbour(width, layers, rng, theta_deg=35.0, w=1.0):
    t = math.radians(theta_deg)
    s, c = math.sin(t), math.cos(t)
    inv_sin = 1.0 / s
    fx = np.zeros(width)
    fz = np.zeros(width)
    for _ in range(layers):
        alpha = rng.uniform(0.0, 1.4, width)
        sm = (fz + w) / (c + alpha)
        d = fx * inv_sin
        f1 = 0.5 * (sm - d)
        f3 = 0.5 * (sm + d)
        fx = np.roll(f3 * s, 1) + np.roll(-f1 * s, -1)
        fz = np.roll(f3 * c, 1) + alpha * sm + np.roll(f1 * c, -1)
    return fz


CASES = [
    # name, numpy function, rust rule, layers, noisy
    ("three_neighbour", three_neighbour,
     {"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7}, 2000, False),
    ("symmetric", symmetric, {"kind": "symmetric", "theta_deg": 30}, 2000, False),
    ("noisy q_model (q ~ U[0,1])", noisy_q_model,
     {"kind": "q_model", "neighbours": 2, "q": {"uniform": [0, 1]}}, 1000, True),
    ("noisy q_model N=2 uniform_simplex (NumPy: rng.random)", noisy_q_model,
     {"kind": "q_model", "neighbours": 2, "q": "uniform_simplex"}, 1000, True),
    ("noisy q_model N=3 uniform_simplex (NumPy: rng.dirichlet)", noisy_q_model3,
     {"kind": "q_model", "neighbours": 3, "q": "uniform_simplex"}, 1000, True),
    ("noisy three_neighbour (alpha ~ U[0,1.4])", noisy_three_neighbour,
     {"kind": "three_neighbour", "theta_deg": 35, "alpha": {"uniform": [0, 1.4]}}, 1000, True),
]


def best_of(n, f):
    best = math.inf
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def rust_rate(binary, rule, layers, noisy, reps, tension):
    """Best grain-update rate of `reps` runs of the Rust binary on one thread (`tension`: the
    scenario key; "allow" checks every contact each layer, "unchecked" is the propagation alone,
    which is what the NumPy code does)."""
    # noisy: an ensemble of `samples` realisations of the same slab (each run also makes one
    # probe realisation, which the rate does not count: it is included in the time)
    samples = 8 if noisy else 1
    layers_r = layers if noisy else 2 * layers
    best = 0.0
    with tempfile.TemporaryDirectory() as d:
        sc = {
            "name": "numpy_cmp",
            "lattice": {"kind": "slab", "width": WIDTH, "layers": layers_r, "sides": "periodic"},
            "rule": rule,
            "load": {"grain_weight": 1.0},
            "samples": samples,
            "seed": 1,
            "tension": tension,
        }
        path = os.path.join(d, "s.json")
        with open(path, "w") as f:
            json.dump(sc, f)
        for _ in range(reps):
            out = os.path.join(d, "out")
            subprocess.run([binary, "run", path, "--out", out, "--overwrite", "--no-plots",
                            "--threads", "1"], check=True, capture_output=True,
                           env=dict(os.environ, RAYON_NUM_THREADS="1"))
            with open(os.path.join(out, "result.json")) as f:
                best = max(best, json.load(f)["timing"]["updates_per_second"])
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--binary", default="target/release/forcelattice")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--json", action="store_true", help="print the table as JSON")
    a = ap.parse_args()
    if not os.path.exists(a.binary):
        sys.exit(f"{a.binary} not found: run `cargo build --release` first")
    try:
        from threadpoolctl import threadpool_info
        blas = [(i.get("internal_api"), i.get("num_threads"), i.get("architecture"))
                for i in threadpool_info()]
    except ImportError:
        blas = "threadpoolctl not installed"
    rows = []
    for name, f, rule, layers, noisy in CASES:
        rng = np.random.default_rng(1)
        args = (WIDTH, layers, rng) if noisy else (WIDTH, layers)
        t = best_of(a.reps, lambda: f(*args))
        np_rate = WIDTH * layers / t
        rs_rate = rust_rate(a.binary, rule, layers, noisy, a.reps, "unchecked")
        rs_checked = rust_rate(a.binary, rule, layers, noisy, a.reps, "allow")
        rows.append({"case": name, "width": WIDTH, "numpy_updates_per_s": np_rate,
                     "rust_updates_per_s": rs_rate, "speedup": rs_rate / np_rate,
                     "rust_checked_updates_per_s": rs_checked,
                     "speedup_checked": rs_checked / np_rate})
    if a.json:
        print(json.dumps({"numpy": np.__version__, "blas": blas, "rows": rows}, indent=1))
        return
    print(f"numpy {np.__version__}, BLAS {blas}, width {WIDTH}, periodic slab, one thread")
    print("rust: tension = unchecked (propagation alone, like the NumPy code); "
          "checked: the default, every contact checked each layer")
    print(f"{'case':58s} {'numpy/s':>10s} {'rust/s':>10s} {'speedup':>8s} "
          f"{'checked/s':>10s} {'speedup':>8s}")
    for r in rows:
        print(f"{r['case']:58s} {r['numpy_updates_per_s']:10.3e} {r['rust_updates_per_s']:10.3e}"
              f" {r['speedup']:7.1f}x {r['rust_checked_updates_per_s']:10.3e}"
              f" {r['speedup_checked']:7.1f}x")


if __name__ == "__main__":
    main()
