"""Where a step of the whole surface's projection goes, counted: the work of the moves against the size of the trees.

For each case (as ``kernel_sweep.py``: bucket, α, one angle) the surface is turned ``--warm`` rotations from the
level start, then ``--steps`` more steps are made by the kernel's own pieces, one at a time, counting per step:
the bonds that break their band after the forest's solve, the moves (``_bring_to_bound``), the cells those moves
changed, the bonds held at a bound and the bonds that leave the forest (cuts: at the solve, by the sign of their
multiplier, and in the moves). A move walks both trees it joins, so "cells a move changes" is the size of the
trees, and the step's cost follows it (docs/performance.md). A second table gives the shape of the largest trees
after the last step: their cells, the bonds from them to other trees (their boundary), the bonds that close a
loop inside them (a move changes the steps of the boundary's only), and the mean and largest depth of their cells
below the lowest one (the length of the path a rooted tree walks from a cell to its root).

    python benchmarks/kernel_sweep_counts.py [--warm 3] [--steps 100]
"""

import argparse

import numpy as np
import scipy.sparse
from _common import machine
from _sweep_case import steps
from kernel_sweep import ALPHAS, GRIDS
from scipy.sparse.csgraph import connected_components, shortest_path

from sandspin.models.surface.grid import Grid, initial_surface
from sandspin.models.surface.projection import _kernel_dual as dual
from sandspin.models.surface.projection import _kernel_sweep
from sandspin.models.surface.projection import rule as projection
from sandspin.params import SurfaceParams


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
    counts = work.moves  # the kernel's own count of its moves and the cells they change
    counts[:] = 0
    broken = held = cut_at_solve = cut_in_moves = 0
    for phase, tilt in zip(*steps(alpha, 600 * warm + 1, n), strict=True):
        _kernel_sweep.all_bands(state.lines, 1.0, phase, tilt, rule, lo, hi)
        work.h0[graph.cells] = flat[graph.cells]
        before = forest.count[0]
        dual._unlink_where(forest, graph, lo, hi, rule.tol, True, marked)
        dual.solve_forest(flat, work.h0, lo, hi, forest, graph, work, none, none, 0)
        dual._dual_feasible(flat, work.h0, lo, hi, rule.tol, forest, graph, work, marked, none, 0)
        cut_at_solve += before - forest.count[0]
        n_queue = dual._broken_bonds(flat, lo, hi, rule.tol, forest, graph, work.queue, work.queued)
        broken += n_queue
        before, moves = forest.count[0], counts[0]
        dual._dual_moves(flat, lo, hi, rule.tol, forest, graph, work, marked, n_queue)
        cut_in_moves += counts[0] - moves - (forest.count[0] - before)  # each move links one bond
        held += forest.count[0]
    return {
        "broken": broken / n,
        "moves": counts[0] / n,
        "cells_moved": counts[1] / n,
        "per_move": counts[1] / max(counts[0], 1),
        "held": held / n,
        "cut_at_solve": cut_at_solve / n,
        "cut_in_moves": cut_in_moves / n,
        "cells": int(g.mask.sum()),
        "largest_trees": tree_shapes(forest, graph, flat.size),
    }


def tree_shapes(forest, graph, n_cells, largest=3):
    """``(cells, boundary bonds, loop bonds, mean depth, most depth)`` of the forest's ``largest`` trees, largest
    first; depths in bonds below the tree's lowest cell."""
    bonds = graph.bonds
    held = bonds[forest.side[bonds] != 0]
    links = scipy.sparse.coo_matrix((np.ones(held.size), (graph.near[held], graph.far[held])), (n_cells, n_cells))
    tree = connected_components(links, directed=False)[1]
    free = bonds[forest.side[bonds] == 0]
    a, b = tree[graph.near[free]], tree[graph.far[free]]
    size = np.bincount(tree[graph.cells], minlength=tree.max() + 1)
    boundary = np.bincount(a[a != b], minlength=size.size) + np.bincount(b[a != b], minlength=size.size)
    loops = np.bincount(a[a == b], minlength=size.size)
    shapes = []
    for t in np.argsort(size)[::-1][:largest]:
        cells = np.flatnonzero(tree == t)
        depth = shortest_path(links, directed=False, unweighted=True, indices=cells.min())[cells]
        shapes.append((int(size[t]), int(boundary[t]), int(loops[t]), float(depth.mean()), int(depth.max())))
    return shapes


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--warm", type=int, default=3)
    parser.add_argument("--steps", type=int, default=100)
    args = parser.parse_args()
    print(f"Machine: {machine()}; one angle (θ_f = 34°), {args.steps} steps after {args.warm} rotations.\n")
    print(
        "| bucket | α | cells | bonds held | broken after the solve | moves | cells the moves change | per move "
        "| cuts at the solve / in the moves |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    shapes = []
    for grid_name in GRIDS:
        for alpha in ALPHAS:
            c = count(grid_name, alpha, args.warm, args.steps)
            print(
                f"| {grid_name} | {alpha:g}° | {c['cells']} | {c['held']:.0f} | {c['broken']:.0f} | {c['moves']:.0f} | "
                f"{c['cells_moved']:.0f} | {c['per_move']:.0f} | {c['cut_at_solve']:.1f} / {c['cut_in_moves']:.1f} |",
                flush=True,
            )
            shapes.append((grid_name, alpha, c["largest_trees"]))
    print("\nThe largest trees after the last step: cells, boundary bonds, loop bonds, depth (mean / most).\n")
    print("| bucket | α | largest | second | third |")
    print("|---|---|---|---|---|")
    for grid_name, alpha, trees in shapes:
        cells = (f"{n}, {b}, {lp}, {d:.0f} / {dmax}" for n, b, lp, d, dmax in trees)
        print(f"| {grid_name} | {alpha:g}° | " + " | ".join(cells) + " |")
