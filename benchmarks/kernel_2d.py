"""Benchmark ``kernel-2d``: the compiled 2D kernel against the slow reference, in one process run.

Case: the defaults of ``SurfaceParams`` (α = 45°, θ_f = 34°, a disk of radius
3.5, ΔR = 0.05, 8 neighbours, avalanches stop 2° short of θ_f, δφ = 0.6°),
from the surface after ``--warm`` rotations, then ``--rotations`` more in one
call. Figure of merit: bond-steps per second = bonds × steps / wall time, on
all cores. Then ``--rotations`` more, one call per rotation, with a fresh
``KernelState`` each call and with one shared by all (what sharing saves). The
reference (pure Python, ``tests/reference/bondclip.py``) runs
``--reference-steps`` steps of a small disk (radius 1.5, ΔR = 0.1), where both
are compared, and the kernel the same steps. Last, a whole 2D run
(``sandspin.simulate.run``, as ``sandspin run --model 2d``) of a 201 × 201
disk (ΔR = 0.035) for 10 rotations, as issue 6 asks.

    python benchmarks/kernel_2d.py [--write]     # --write: update docs/performance.md
"""

import argparse
import math
import time

import numpy as np
from _common import machine, write_section

from sandspin.models.surface.bondclip import rule as bondclip
from sandspin.models.surface.grid import Grid, initial_surface
from sandspin.params import SurfaceParams
from sandspin.simulate import run


def _phases(p, first, count):
    return np.radians(p.phase0_deg + p.dphi_deg * np.arange(first, first + count)), np.full(
        count, math.radians(p.alpha)
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--warm", type=int, default=4, help="rotations before timing")
    parser.add_argument("--rotations", type=int, default=2, help="rotations timed")
    parser.add_argument("--reference-steps", type=int, default=60)
    parser.add_argument("--write", action="store_true", help="write the results into docs/performance.md")
    args = parser.parse_args()
    from reference import automaton2d as ref

    p = SurfaceParams()
    grid = Grid.of(p)
    h = initial_surface(p, grid)
    n = p.steps_per_rotation
    bondclip.advance(h, p, grid, *_phases(p, 1, args.warm * n))
    t = time.perf_counter()
    stats = bondclip.advance(h, p, grid, *_phases(p, 1 + args.warm * n, args.rotations * n))
    fast_time = time.perf_counter() - t
    bonds = grid.n_bonds(p.neighbours)
    fast_rate = bonds * args.rotations * n / fast_time

    # One call per rotation, as a driver makes them: a fresh KernelState each call, or one shared by all.
    per_rotation, ends = {}, {}
    for shared in (False, True):
        h_r = h.copy()
        state = bondclip.KernelState.of(p, grid) if shared else None
        t = time.perf_counter()
        for r in range(args.rotations):
            first = 1 + (args.warm + args.rotations + r) * n
            bondclip.advance(h_r, p, grid, *_phases(p, first, n), state=state)
        per_rotation[shared] = time.perf_counter() - t
        ends[shared] = h_r
    if not np.array_equal(ends[False], ends[True]):
        raise SystemExit("a shared KernelState changed the surface")

    small = p.replace(dR=0.1, R_max=1.5)
    sgrid = Grid.of(small)
    h0 = initial_surface(small, sgrid)
    steps = args.reference_steps
    phases, alphas = _phases(small, 1, steps)
    t = time.perf_counter()
    fast_small = bondclip.advance(h0.copy(), small, sgrid, phases, alphas, frame_steps=np.arange(steps))
    small_time = time.perf_counter() - t
    t = time.perf_counter()
    slow = ref.run(
        h0.tolist(),
        sgrid.mask.tolist(),
        sgrid.x_off,
        sgrid.y_off,
        sgrid.spacing,
        phases,
        alphas[0],
        math.radians(small.theta_f),
        theta_stop=math.radians(small.theta_f - small.rule_options.stop_margin_deg),
        neighbours=small.neighbours,
        tol=small.slope_tol * small.dR,
    )
    slow_time = time.perf_counter() - t
    sbonds = sgrid.n_bonds(small.neighbours)
    diff = float(np.abs(fast_small.frames - np.array(slow)).max())

    big = p.replace(dR=0.035, max_rotations=10)
    t = time.perf_counter()
    big_run = run(big)
    big_time = time.perf_counter() - t
    big_cells = big_run.sizes["x"] - 2  # less the frame of cells outside

    lines = [
        f"Machine: {machine()}.",
        "",
        "| what | value |",
        "|---|---|",
        f"| compiled kernel, default disk ({bonds} bonds), {args.rotations} rotations after {args.warm} "
        f"| {fast_time:.1f} s, **{fast_rate:.3g} bond-steps/s**; rounds per step: median "
        f"{np.median(stats.rounds):.0f}, most {stats.rounds.max()} |",
        f"| the next {args.rotations} rotations, one call each: a fresh state per call / one state shared "
        f"| {per_rotation[False]:.1f} s / **{per_rotation[True]:.1f} s** (the same surfaces) |",
        f"| small disk ({sbonds} bonds), {steps} steps: compiled | {small_time:.3f} s, "
        f"{sbonds * steps / small_time:.3g} bond-steps/s |",
        f"| the same steps, slow reference (pure Python) | {slow_time:.2f} s, {sbonds * steps / slow_time:.3g} "
        "bond-steps/s |",
        f"| ratio compiled / reference on the small disk | **{slow_time / small_time:.0f}×** |",
        f"| largest difference of the surfaces over those steps | {diff:.1e} |",
        f"| `run --model 2d`, disk {big_cells} × {big_cells} cells (ΔR = {big.dR}), {big.max_rotations} rotations "
        f"| **{big_time:.1f} s** |",
    ]
    text = "\n".join(lines)
    print(text)
    if args.write:
        write_section("kernel-2d", text)
    if diff > 1e-12:
        raise SystemExit(f"the kernel and the reference differ by {diff:.3g} > 1e-12")


if __name__ == "__main__":
    main()
