"""Speed of the whole surface's projection rule (issue 12, item 4), measured in one run.

1. The rate on the default disk (radius 3.5, ΔR = 0.05, 141 cells across) at α = 45° once its fluid region has
   formed: bond updates per second, counted as bonds × rounds of the projection per step (each round looks at
   every bond), the median over five rotations timed one by one (and their range), and the ratio to the plain
   reference of the same rule (tests/reference/sweeping2d.py: bands in pure Python, the projection by cvxpy's
   Clarabel) on the same steps.
2. A 201 × 201 disk (ΔR = 0.035) run to its steady kink against today's bond-clip kernel for 10 rotations on the
   same machine, in the same process.

    python benchmarks/sweep_reference.py [--steady-rotations 50] [--skip-201]
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from _common import machine

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from reference import sweeping2d as ref  # noqa: E402
from sandspin.models.surface.bondclip import rule as bondclip
from sandspin.models.surface.grid import Grid, initial_surface  # noqa: E402
from sandspin.models.surface.projection import rule as projection  # noqa: E402
from sandspin.params import SurfaceParams  # noqa: E402


def _steps(alpha, start, n):
    return np.radians(90 + 0.6 * np.arange(start, start + n)), np.full(n, np.radians(alpha))


def rate(alpha=45.0, dR=0.05, warm_rotations=3, reference_steps=5, blocks=5):
    p = SurfaceParams(alpha=alpha, dR=dR)
    grid = Grid.of(p)
    h = initial_surface(p, grid)
    state = projection.SweepState.of(p, grid)
    projection.advance(h, p, grid, *_steps(alpha, 1, warm_rotations * 600), state=state)
    n_bonds = state.graph.bonds.size
    start = warm_rotations * 600 + 1
    rates, seconds, rounds = [], [], []
    for block in range(blocks):  # one rotation each: the rate's spread on a shared machine
        t0 = time.perf_counter()
        stats = projection.advance(h, p, grid, *_steps(alpha, start + 600 * block, 600), state=state)
        seconds.append(time.perf_counter() - t0)
        rounds.append(stats.rounds.sum())
        rates.append(n_bonds * rounds[-1] / seconds[-1])
    per_step = float(np.median(seconds)) / 600
    phases, alphas = _steps(alpha, start + 600 * blocks, reference_steps)
    h_ref = h.copy()
    t0 = time.perf_counter()
    frames = ref.run(h_ref, grid, 8, phases, alphas[0], np.radians(p.theta_f))
    reference = (time.perf_counter() - t0) / reference_steps
    stats = projection.advance(h, p, grid, phases, alphas, frame_steps=np.arange(reference_steps), state=state)
    agree = float(np.abs(stats.frames - frames)[:, grid.mask].max())
    return {
        "cells": int(grid.mask.sum()),
        "bonds": int(n_bonds),
        "rounds_per_step": float(np.sum(rounds) / (600 * blocks)),
        "bond_updates_per_s": float(np.median(rates)),
        "rate_range": (float(min(rates)), float(max(rates))),
        "kernel_s_per_step": per_step,
        "reference_s_per_step": reference,
        "ratio": reference / per_step,
        "kernel_vs_reference": agree,
    }


def against_bond_clip(steady_rotations):
    out = {}
    for rule, rotations in (("bond-clip", 10), ("projection", steady_rotations)):
        p = SurfaceParams(alpha=45.0, dR=0.035, rule=rule)
        grid = Grid.of(p)
        h = initial_surface(p, grid)
        module, state_class = (
            (projection, projection.SweepState) if rule == "projection" else (bondclip, bondclip.KernelState)
        )
        state = state_class.of(p, grid)
        module.advance(h, p, grid, *_steps(45.0, 1, 2), state=state)  # compiled, warm
        h = initial_surface(p, grid)
        state = state_class.of(p, grid)
        t0 = time.perf_counter()
        module.advance(h, p, grid, *_steps(45.0, 1, rotations * 600), state=state)
        out[rule] = {"rotations": rotations, "wall_s": time.perf_counter() - t0, "cells_across": grid.mask.shape[1] - 2}
    out["ratio"] = out["projection"]["wall_s"] / out["bond-clip"]["wall_s"]
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steady-rotations", type=int, default=50)
    parser.add_argument("--skip-201", action="store_true")
    args = parser.parse_args()
    print(f"machine: {machine()}")
    r = rate()
    print(
        f"default disk: {r['cells']} cells, {r['bonds']} bonds, {r['rounds_per_step']:.2f} rounds a step: "
        f"{r['bond_updates_per_s']:.3g} bond updates/s (median of 5 rotations; "
        f"{r['rate_range'][0]:.3g} to {r['rate_range'][1]:.3g}), {1e3 * r['kernel_s_per_step']:.2f} ms a step; "
        f"plain reference {r['reference_s_per_step']:.2f} s a step: ratio {r['ratio']:.0f}x "
        f"(surfaces agree to {r['kernel_vs_reference']:.1e})"
    )
    if not args.skip_201:
        c = against_bond_clip(args.steady_rotations)
        print(
            f"201 x 201 disk: projection, {c['projection']['rotations']} rotations (its steady kink): "
            f"{c['projection']['wall_s']:.1f} s; bond-clip, 10 rotations: {c['bond-clip']['wall_s']:.1f} s; "
            f"ratio {c['ratio']:.2f}"
        )
