"""Where a step of the whole surface's projection goes, counted: the work of the moves against the size of the trees.

For each case (as ``kernel_sweep.py``: bucket, α, one angle) the surface is turned ``--warm`` rotations from the
level start, then ``--steps`` more steps are made by the kernel's own pieces, one at a time, counting per step:
the bonds that break their band after the forest's solve, the moves (``_bring_to_bound``), the cells those moves
changed and the bonds held at a bound. A move walks both trees it joins, so "cells a move changes" is the size
of the trees, and the step's cost follows it (docs/performance.md).

    python benchmarks/kernel_sweep_counts.py [--warm 3] [--steps 100]
"""

import argparse

import numpy as np
from _common import machine
from _sweep_case import steps
from kernel_sweep import ALPHAS, GRIDS
from numba import njit

from sandspin.models.surface.grid import Grid, initial_surface
from sandspin.models.surface.projection import _kernel_dual as dual
from sandspin.models.surface.projection import _kernel_sweep
from sandspin.models.surface.projection import rule as projection
from sandspin.params import SurfaceParams


@njit
def _counted_moves(h, lo, hi, tol, forest, graph, work, marked, n_queue, counts):
    """``_kernel_dual._dual_moves``, counting the moves (``counts[0]``) and the cells they change (``counts[1]``)."""
    head = 0
    while head < n_queue:
        b = work.queue[head % work.queue.shape[0]]
        head += 1
        work.queued[b] = False
        if forest.side[b] != 0:
            continue
        amount, sgn = dual._excess(h, lo, hi, graph, b)
        if amount <= tol:
            continue
        n_marked = dual._bring_to_bound(b, sgn, h, lo, hi, forest, graph, work, marked)
        counts[0] += 1
        counts[1] += n_marked
        for k in range(n_marked):
            n_queue = dual._enqueue_broken(h, lo, hi, tol, forest, graph, work, marked[k], n_queue)


def count(grid_name, alpha, warm, n):
    p = SurfaceParams(alpha=alpha, **GRIDS[grid_name])
    g = Grid.of(p)
    h = initial_surface(p, g)
    state = projection.SweepState.of(p, g)
    projection.advance(h, p, g, *steps(alpha, 1, 600 * warm), state=state)
    flat, work, forest, graph, rule = h.reshape(-1), state.dual_work, state.forest, state.graph, state.rule
    lo, hi = state.work.lo, state.work.hi
    marked = np.empty(4 * state.lines.n_cells, np.int64)
    none = np.empty(0, np.int64)
    counts = np.zeros(2, np.int64)
    broken = held = 0
    for phase, tilt in zip(*steps(alpha, 600 * warm + 1, n), strict=True):
        _kernel_sweep.all_bands(state.lines, 1.0, phase, tilt, rule, lo, hi)
        work.h0[graph.cells] = flat[graph.cells]
        dual._unlink_where(forest, graph, lo, hi, rule.tol, True, marked)
        dual.solve_forest(flat, work.h0, lo, hi, forest, graph, work, none, none, 0)
        dual._dual_feasible(flat, work.h0, lo, hi, rule.tol, forest, graph, work, marked, none, 0)
        n_queue = dual._broken_bonds(flat, lo, hi, rule.tol, forest, graph, work.queue, work.queued)
        broken += n_queue
        _counted_moves(flat, lo, hi, rule.tol, forest, graph, work, marked, n_queue, counts)
        held += forest.count[0]
    return {
        "broken": broken / n,
        "moves": counts[0] / n,
        "cells_moved": counts[1] / n,
        "per_move": counts[1] / max(counts[0], 1),
        "held": held / n,
        "cells": int(g.mask.sum()),
    }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--warm", type=int, default=3)
    parser.add_argument("--steps", type=int, default=100)
    args = parser.parse_args()
    print(f"Machine: {machine()}; one angle (θ_f = 34°), {args.steps} steps after {args.warm} rotations.\n")
    print("| bucket | α | cells | bonds held | broken after the solve | moves | cells the moves change | per move |")
    print("|---|---|---|---|---|---|---|---|")
    for grid_name in GRIDS:
        for alpha in ALPHAS:
            c = count(grid_name, alpha, args.warm, args.steps)
            print(
                f"| {grid_name} | {alpha:g}° | {c['cells']} | {c['held']:.0f} | {c['broken']:.0f} | {c['moves']:.0f} | "
                f"{c['cells_moved']:.0f} | {c['per_move']:.0f} |",
                flush=True,
            )
