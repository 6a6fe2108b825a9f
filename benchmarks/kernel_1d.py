"""Benchmark ``kernel-1d``: the compiled 1D kernel against the slow reference, in one process run.

Case: α = 45°, θ_f = 34°, ΔR = 0.01, |R| <= 4 (800 bonds), δφ = (π/3)·10⁻² rad,
from the steady state, 20 rotations (12 000 steps). Figure of merit:
bond-steps per second = bonds × steps / wall time, one core. The reference
(pure Python, ``tests/reference/diameter.py``, band by the addition theorem
as the kernel computes it) runs the first ``--reference-steps`` steps of the
same case; both profiles after those steps are compared.

Also measured, each in a fresh process: the first call with an empty Numba
cache (compile) and with the cache this first process left (load).

    python benchmarks/kernel_1d.py [--write]     # --write: update docs/performance.md
"""

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from _common import machine, write_section

import sandspin
from sandspin.models.diameter import advance

FIRST_CALL = """
import time, math, numpy as np
t = time.perf_counter()
import sandspin
from sandspin.models.diameter import advance
from sandspin.params import RunParams
p = RunParams(R_max=0.1, dR=0.05)
advance(np.zeros(p.n_sites), p, np.array([1.0]), np.array([math.radians(45)]), record=False)
print(time.perf_counter() - t)
"""


def first_call_seconds(cache_dir):
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    out = subprocess.run([sys.executable, "-c", FIRST_CALL], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.strip())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rotations", type=int, default=20)
    parser.add_argument("--reference-steps", type=int, default=300, help="steps the slow reference runs")
    parser.add_argument("--repeat", type=int, default=5, help="best of this many timings of the kernel")
    parser.add_argument("--write", action="store_true", help="write the results into docs/performance.md")
    args = parser.parse_args()
    from reference import automaton1d as ref

    p = sandspin.RunParams(alpha=45.0, theta_f=34.0, dR=0.01, R_max=4.0, dphi_deg=0.6)
    start = sandspin.run(p).h.values[-1].copy()  # the steady state
    bonds = p.n_sites - 1
    spr = p.steps_per_rotation
    phases = math.radians(p.phase0_deg) + 2 * math.pi / spr * np.arange(1, args.rotations * spr + 1)
    alphas = np.full(phases.size, math.radians(p.alpha))

    advance(start.copy(), p, phases[:10], alphas[:10], record=False)  # compiled and loaded
    best = math.inf
    for _ in range(args.repeat):
        h = start.copy()
        t = time.perf_counter()
        advance(h, p, phases, alphas, record=False)
        best = min(best, time.perf_counter() - t)
    fast_rate = bonds * phases.size / best

    n = args.reference_steps
    tol = p.slope_tol * p.dR
    t = time.perf_counter()
    slow = ref.run(
        list(start), p.n, p.dR, phases[:n], alphas[:n], math.radians(p.theta_f), tol=tol, band=ref.band_by_addition
    )
    slow_time = time.perf_counter() - t
    slow_rate = bonds * n / slow_time
    fast = advance(start.copy(), p, phases[:n], alphas[:n])
    diff = float(np.abs(fast - np.array(slow)).max())

    with tempfile.TemporaryDirectory() as cache:
        compile_s = first_call_seconds(cache)
        load_s = first_call_seconds(cache)

    lines = [
        f"Machine: {machine()}.",
        "",
        "| what | value |",
        "|---|---|",
        f"| compiled kernel, {args.rotations} rotations ({phases.size} steps × {bonds} bonds), best of {args.repeat} "
        f"| {best:.4f} s, **{fast_rate:.3g} bond-steps/s** |",
        f"| slow reference (pure Python), first {n} steps | {slow_time:.2f} s, {slow_rate:.3g} bond-steps/s |",
        f"| ratio compiled / reference | **{fast_rate / slow_rate:.0f}×** |",
        f"| largest difference of the profiles over those {n} steps | {diff:.1e} |",
        f"| first call in a fresh process, empty Numba cache (import + compile) | {compile_s:.2f} s |",
        f"| first call in a fresh process, cache warm (import + load) | {load_s:.2f} s |",
    ]
    text = "\n".join(lines)
    print(text)
    if args.write:
        write_section("kernel-1d", text)
    if diff > 1e-12:
        raise SystemExit(f"the kernel and the reference differ by {diff:.3g} > 1e-12")


if __name__ == "__main__":
    main()
