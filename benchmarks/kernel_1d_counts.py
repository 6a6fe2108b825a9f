"""The work of one step of the ``kernel-1d`` case, the machine's constants, and the floor they set.

Counts the kernel's own operations on the benchmark case (the kernel adds them
up when handed a counter), measures three constants of this machine with
compiled micro-kernels, and prints the floor
``t_step >= 3 moves t_sub + bands t_band + checks t_check`` beside the
measured time of a step.

    python benchmarks/kernel_1d_counts.py [--write]
"""

import argparse
import math
import time

import numpy as np
from _common import machine, write_section
from numba import njit

import sandspin
from sandspin.models.diameter import _kernel as _kernel1d
from sandspin.models.diameter import advance, bond_radii


@njit(cache=True)
def _dependent_subtractions(n, x, y):
    for _ in range(n):
        x = (x - y) - y
    return x


@njit(cache=True)
def _checks(h, lo, hi, tol, n):
    bad = False
    for _ in range(n):
        for k in range(lo.shape[0]):
            d = h[k + 1] - h[k]
            bad |= (d < lo[k] - tol) | (d > hi[k] + tol)
    return bad


def _best(f, repeat=5):
    f()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def constants(p):
    """``t_sub`` (latency), ``t_band`` and ``t_check`` (throughput per bond), seconds."""
    n = 50_000_000
    t_sub = _best(lambda: _dependent_subtractions(n, 1.0, 1e-9)) / (2 * n)
    rb = bond_radii(p)
    lo, hi = np.empty(rb.size), np.empty(rb.size)
    a, tan_f = math.radians(p.alpha), math.tan(math.radians(p.theta_f))
    reps = 20_000

    def bands():
        for i in range(reps):
            _kernel1d.band_steps(rb, 1.0, p.dR, 0.001 * i, math.sin(a), math.cos(a), tan_f, 0, lo, hi)

    t_band = _best(bands) / (reps * rb.size)
    h = np.zeros(rb.size + 1)
    t_check = _best(lambda: _checks(h, lo, hi, 1e-12, reps)) / (reps * rb.size)
    return t_sub, t_band, t_check


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rotations", type=int, default=20)
    parser.add_argument("--write", action="store_true", help="write the results into docs/performance.md")
    args = parser.parse_args()
    p = sandspin.RunParams(alpha=45.0)
    start = sandspin.run(p).h.values[-1].copy()
    spr = p.steps_per_rotation
    phases = math.radians(p.phase0_deg) + 2 * math.pi / spr * np.arange(1, args.rotations * spr + 1)
    alphas = np.full(phases.size, math.radians(p.alpha))
    counts = np.zeros(5, dtype=np.int64)
    advance(start.copy(), p, phases, alphas, record=False, counts=counts)
    checks, topples, moves, sweeps, bands = counts / phases.size
    step = _best(lambda: advance(start.copy(), p, phases, alphas, record=False)) / phases.size
    t_sub, t_band, t_check = constants(p)
    floor = 3 * moves * t_sub + bands * t_band + checks * t_check
    bonds = p.n_sites - 1
    ns = 1e9
    text = "\n".join(
        [
            f"Machine: {machine()}.",
            "",
            "| per step (average) | count | machine constant | floor share |",
            "|---|---|---|---|",
            f"| bonds whose band is computed (the active range) | {bands:.1f} | t_band = {t_band * ns:.2f} ns "
            f"| {bands * t_band * ns:.0f} ns |",
            f"| stability checks (both passes of every sweep) | {checks:.1f} | t_check = {t_check * ns:.2f} ns "
            f"| {checks * t_check * ns:.0f} ns |",
            f"| backward-propagation moves | {moves:.1f} | 3 t_sub = {3 * t_sub * ns:.2f} ns "
            f"| {3 * moves * t_sub * ns:.0f} ns |",
            f"| topples (half-excess moves) | {topples:.1f} | (not in the floor) | |",
            f"| sweeps (the last one finds nothing) | {sweeps:.2f} | | |",
            f"| **floor of one step** | | | **{floor * ns:.0f} ns = {bonds / floor:.3g} bond-steps/s** |",
            f"| **measured step** | | | **{step * ns:.0f} ns = {bonds / step:.3g} bond-steps/s "
            f"({100 * floor / step:.0f} % of the floor's speed)** |",
        ]
    )
    print(text)
    if args.write:
        write_section("kernel-1d-counts", text)


if __name__ == "__main__":
    main()
