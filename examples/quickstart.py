"""The README's hero plot from Python: the base pressure of a poured wedge, lattice against the
continuum OSL solution, in radial units sigma_zz/(rho g h) against x/(chi h).

    pip install ./python matplotlib
    python examples/quickstart.py                 # writes quickstart_base.png
    python examples/quickstart.py --layers 1600 --out deep.png

Points: the lattice's sites; solid: the lattice averaged over 50 equal bins; dashed: the
continuum solution integrated along the characteristics (result.json's theory.base_profile).
"""

import argparse
import time
from pathlib import Path

import numpy as np

import forcelattice as fl

ROOT = Path(__file__).resolve().parents[1]


def binned(x, y, edges):
    """Mean of y in each bin of x (NaN where a bin is empty)."""
    idx = np.digitize(x, edges) - 1
    sums = np.bincount(idx, weights=y, minlength=len(edges) + 1)[: len(edges) - 1]
    counts = np.bincount(idx, minlength=len(edges) + 1)[: len(edges) - 1]
    with np.errstate(invalid="ignore"):
        return sums / counts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--layers", type=int, default=400)
    ap.add_argument("--out", default="quickstart_base.png")
    a = ap.parse_args()

    t0 = time.perf_counter()
    r = fl.run(ROOT / "scenarios" / "poured_wedge.json", set={"lattice.layers": a.layers})
    t_run = time.perf_counter() - t0

    h = r.theory.height
    chi = r.scenario["lattice"]["surface_slope"]
    rho_g = r.theory.rho_g
    u = r.base.x / (chi * h)
    s = r.base.sigma_zz / (rho_g * h)
    cont = r.theory.base_profile.sigma_zz / (rho_g * h)
    edges = np.linspace(-1, 1, 51)
    mid = 0.5 * (edges[1:] + edges[:-1])
    c = r.comparison.base.sigma_zz
    print(
        f"run: {a.layers} layers, {r.lattice.grains} grains in {t_run:.3f} s "
        f"(propagation {r.timing.seconds:.3f} s); continuum L1 {100 * c.l1_rel:.2f} % "
        f"(binned {100 * c.l1_rel_binned:.2f} %); continuum: {cont[np.argmin(np.abs(u))]:.3f} rho g h "
        f"under the apex, peak {cont.max():.3f} at |x| = {abs(r.base.x[np.argmax(cont)]) / h:.3f} h"
    )

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t1 = time.perf_counter()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(u, s, ".", ms=2, color="0.65", label="lattice sites")
    ax.plot(mid, binned(u, s, edges), "-", color="C0", lw=1.8, label="lattice, 50 bins")
    ax.plot(u, cont, "--", color="C3", lw=1.5, label="continuum OSL")
    ax.set_xlabel(r"$x/(\chi h)$")
    ax.set_ylabel(r"$\sigma_{zz}/(\rho g h)$")
    ax.set_title(f"Poured wedge, repose 25°, {a.layers} layers: the central dip")
    ax.set_xlim(-1, 1)
    ax.set_ylim(bottom=0)
    ax.legend(loc="lower center")
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(f"plot: {a.out} in {time.perf_counter() - t1:.2f} s")


if __name__ == "__main__":
    main()
