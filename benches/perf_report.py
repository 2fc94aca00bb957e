#!/usr/bin/env python3
"""The performance table of issue 15 in one run: forcelattice against NumPy, checked against
unchecked, wide rows against cache-resident rows, ensembles on one and two threads.

Run through `bash benches/perf_report.sh` (it builds the release binary first). Every forcelattice
figure is a whole process: `forcelattice run SCENARIO --out DIR` started, run and its output
written; updates are `timing.grain_updates` of its result.json. Two rates are given: the best wall
clock rate of the repetitions and the rate per CPU second (user + system time of the process, the
fairer per-core figure on a shared machine). Ratios use the per-CPU-second rates of this run:
ours / NumPy (NumPy measured the same way, `time.process_time()` around the layer loop), checked /
unchecked. NumPy runs the code a physicist would write: one array expression per layer (np.roll
for the neighbours), a Python loop over the layers (`benches/numpy_baseline.py`).
"""

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402

import numpy_baseline as nb  # noqa: E402

WIDTH = 4096


def child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_rust(binary, scenario, sets, reps, threads=1, env=None):
    """(best wall rate, rate per CPU second, updates) of `reps` whole-process runs."""
    best, cpu_total, upd_total, updates = 0.0, 0.0, 0, 0
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "s.json")
        with open(path, "w") as f:
            json.dump(scenario, f)
        out = os.path.join(d, "out")
        args = [binary, "run", path, "--out", out, "--overwrite", "--no-plots",
                "--threads", str(threads)]
        for s in sets:
            args += ["--set", s]
        e = dict(os.environ, RAYON_NUM_THREADS=str(threads), **(env or {}))
        for _ in range(reps):
            c0, t0 = child_cpu(), time.perf_counter()
            subprocess.run(args, check=True, capture_output=True, env=e)
            wall, cpu = time.perf_counter() - t0, child_cpu() - c0
            with open(os.path.join(out, "result.json")) as f:
                updates = json.load(f)["timing"]["grain_updates"]
            best = max(best, updates / wall)
            cpu_total += cpu
            upd_total += updates
    return best, upd_total / cpu_total if cpu_total > 0 else float("nan"), updates


def run_numpy(f, args, updates, reps):
    """(best wall rate, rate per CPU second) of `reps` calls."""
    best, cpu = 0.0, 0.0
    for _ in range(reps):
        c0, t0 = time.process_time(), time.perf_counter()
        f(*args)
        best = max(best, updates / (time.perf_counter() - t0))
        cpu += time.process_time() - c0
    return best, reps * updates / cpu


def scenario(rule, width, layers, sides="periodic", samples=1, tension="allow", load=None):
    return {
        "name": "perf",
        "lattice": {"kind": "slab", "width": width, "layers": layers, "sides": sides},
        "rule": rule,
        "load": load or {"grain_weight": 1.0},
        "samples": samples,
        "seed": 1,
        "tension": tension,
    }


# name, rule, NumPy function (None: no NumPy form), Rust layers, samples, sides, targets
CASES = [
    ("three-neighbour θ=35° α=0.7", {"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7},
     nb.three_neighbour, 20000, 1, "periodic", "≥10× (unchecked ≥20×)"),
    ("symmetric θ=30°", {"kind": "symmetric", "theta_deg": 30},
     nb.symmetric, 20000, 1, "periodic", "≥10×"),
    ("asymmetric θL=40° θR=20°",
     {"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20},
     nb.asymmetric, 20000, 1, "periodic", "≥10×"),
    ("q-model N=2, q=0.3", {"kind": "q_model", "neighbours": 2, "q": 0.3},
     nb.q_model2, 20000, 1, "periodic", "≥10×"),
    ("q-model N=3, q=[0.2,0.5,0.3]", {"kind": "q_model", "neighbours": 3, "q": [0.2, 0.5, 0.3]},
     nb.q_model3, 20000, 1, "periodic", "≥10×"),
    ("Trollope θ=30° k=0.5 (walls)", {"kind": "trollope", "theta_deg": 30, "k": 0.5},
     nb.trollope, 8000, 1, "walls", "≥10×"),
    ("rectified Trollope θ=30° k=0.5 (walls)",
     {"kind": "trollope_rectified", "theta_deg": 30, "k": 0.5},
     nb.trollope_rectified, 8000, 1, "walls", "≥10×"),
    ("noisy q-model N=2, \"uniform_simplex\"",
     {"kind": "q_model", "neighbours": 2, "q": "uniform_simplex"},
     nb.noisy_q_model, 2000, 8, "periodic", "≥10×"),
    ("noisy q-model N=2, q ~ U[0,1]",
     {"kind": "q_model", "neighbours": 2, "q": {"uniform": [0, 1]}},
     nb.noisy_q_model, 2000, 8, "periodic", "≥10×"),
    ("noisy q-model N=3, \"uniform_simplex\" (NumPy: rng.dirichlet)",
     {"kind": "q_model", "neighbours": 3, "q": "uniform_simplex"},
     nb.noisy_q_model3, 2000, 8, "periodic", "≥10×"),
    ("noisy three-neighbour α ~ U[0,1.4]",
     {"kind": "three_neighbour", "theta_deg": 35, "alpha": {"uniform": [0, 1.4]}},
     nb.noisy_three_neighbour, 2000, 8, "periodic", "≥10×"),
]


def fmt(x):
    return f"{x:.2e}" if x == x else "–"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--binary", default="target/release/forcelattice")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--numpy-layers", type=int, default=1000)
    ap.add_argument("--quick", action="store_true", help="fewer layers (a smoke test)")
    a = ap.parse_args()
    if not os.path.exists(a.binary):
        sys.exit(f"{a.binary} not found: run `cargo build --release` first")
    scale = 0.1 if a.quick else 1.0
    isa = os.environ.get("FORCELATTICE_ISA", "best the CPU has")
    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
        flags = open("/proc/cpuinfo").read()
        best = "avx512" if "avx512f" in flags else ("avx2" if "avx2" in flags else "portable")
    except (OSError, StopIteration):
        best = "?"
    load0 = os.getloadavg()
    print(f"machine: {cpu}, {os.cpu_count()} CPUs, {platform.system()}; ISA level: "
          f"FORCELATTICE_ISA={isa} (CPU's best: {best}); NumPy {np.__version__}; "
          f"load average {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f} at start")
    print(f"date: {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    print()
    print("Rates: grain updates per CPU second of the whole process (best wall-clock rate in "
          "brackets); one thread; periodic slab of width 4096 unless named; checked = the "
          "default, unchecked = \"tension\": \"unchecked\".")
    print()
    print("| case | NumPy | ours, unchecked | ours, checked (default) | checked / unchecked "
          "| ours / NumPy, checked | ours / NumPy, unchecked | target |")
    print("|---|---|---|---|---|---|---|---|")
    resident = {}
    for name, rule, f, layers, samples, sides, target in CASES:
        layers = max(16, int(layers * scale))
        nl = max(16, int(a.numpy_layers * scale))
        rng = np.random.default_rng(1)
        noisy = samples > 1
        args = (WIDTH, nl, rng) if noisy else (WIDTH, nl)
        np_wall, np_cpu = run_numpy(f, args, WIDTH * nl, a.reps)
        rates = {}
        for tension in ("unchecked", "allow"):
            sc = scenario(rule, WIDTH, layers, sides, samples, tension)
            rates[tension] = run_rust(a.binary, sc, [], a.reps)
        u, c = rates["unchecked"], rates["allow"]
        resident[name] = c[1]
        print(f"| {name} | {fmt(np_cpu)} ({fmt(np_wall)}) | {fmt(u[1])} ({fmt(u[0])}) "
              f"| {fmt(c[1])} ({fmt(c[0])}) | {u[1] / c[1]:.2f}× slower "
              f"| {c[1] / np_cpu:.1f}× | {u[1] / np_cpu:.1f}× | {target} |")
    sys.stdout.flush()

    # the `wide` cases: whole processes on scenario overrides (the CLI's --set), so they measure
    # whatever the engine does with wide rows and ensembles
    print()
    print("| wide rows and ensembles (whole process, default checks) | rate per CPU s "
          "(best wall) | against | ratio | target |")
    print("|---|---|---|---|---|")
    tn = {"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7}
    wl = max(16, int(100 * scale))
    w_wall = run_rust(a.binary, scenario(tn, 2_000_000, wl), [], 1)
    ref = resident["three-neighbour θ=35° α=0.7"]
    print(f"| three-neighbour, width 2e6, {wl} layers, 1 thread | {fmt(w_wall[1])} "
          f"({fmt(w_wall[0])}) | width 4096 (cache-resident): {fmt(ref)} "
          f"| {w_wall[0] / ref:.2f} (wall / resident) | ≥ 0.8 |")
    ntn = {"kind": "three_neighbour", "theta_deg": 35, "alpha": {"uniform": [0, 1.4]}}
    el = max(16, int(1000 * scale))
    ens = scenario(ntn, WIDTH, el, samples=32)
    e1 = run_rust(a.binary, ens, [], 1, threads=1)
    e2 = run_rust(a.binary, ens, [], 1, threads=2)
    print(f"| ensemble, 32 × noisy three-neighbour, 4096 × {el}, 2 threads | {fmt(e2[1])} "
          f"({fmt(e2[0])}) | 1 thread: {fmt(e1[0])} (wall) | {e2[0] / e1[0]:.2f}× (wall) "
          f"| ≥ 1.85× |")
    short = scenario(ntn, 1_000_000, 16, samples=max(2, int(16 * scale)))
    s1 = run_rust(a.binary, short, [], 1, threads=1)
    ref = resident["noisy three-neighbour α ~ U[0,1.4]"]
    print(f"| short wide ensemble, {short['samples']} × 1e6 × 16 layers, 1 thread "
          f"| {fmt(s1[1])} ({fmt(s1[0])}) | 4096 wide: {fmt(ref)} | {s1[0] / ref:.2f} "
          f"(wall / resident) | not dominated by page zeroing |")
    load1 = os.getloadavg()
    print()
    print(f"load average at the end: {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f} "
          f"(other tenants share the CPUs: the per-CPU-second rates and same-run ratios are "
          f"the figures to compare)")


if __name__ == "__main__":
    main()
