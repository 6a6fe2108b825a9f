"""The exact projection of a surface onto its stable set: a dual active-set method on a forest of bonds.

The projection ``min ½ Σ (h - h0)²`` subject to ``lo_b ≤ h[far] - h[near] ≤ hi_b`` for every bond has a
solution of a simple shape: the bonds held at a bound form a forest (bands that vary in space are not
consistent around a loop), each tree of it is a rigid block at the mean height of ``h0`` minus its offsets,
and each bond's multiplier ``λ`` (the grains moved across it, positive from its far cell to its near one)
is the sum of ``h - h0`` over the part of its tree on its near side. The method is Goldfarb and Idnani's
dual active-set method written for this forest: starting from the previous step's forest (its bonds whose
multiplier took the wrong sign dropped), each bond that breaks its band is brought to its bound by moving
grains across it between the two trees it joins (each moving as a block), and a tree bond whose multiplier
reaches zero on the way leaves the forest (the tree splits); a bond inside one tree first turns grains
round the loop it closes until a bond of the loop drops out. Every move raises the dual objective, so it
ends, exactly, in finitely many moves; the last forest is then solved afresh from ``h0`` and checked by
the Karush–Kuhn–Tucker conditions. Rules and choices: docs/model.md, "The whole surface as a sweeping
process"; the slow, obvious twin is ``tests/reference/sweeping2d.py``.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from .. import _numba_cache  # noqa: F401  (before any cached function: where their caches live)

#: Most neighbours a cell has.
_DEGREE = 8


class Forest(NamedTuple):
    """The bonds held at a bound, kept from one step to the next (``sweeping.SweepState`` makes it).

    Attributes
    ----------
    lam : ndarray of float, one per slot
        Each bond's multiplier: grains moved across it in the step, from its far cell to its near one.
    side : ndarray of int8, one per slot
        ``1``: held at its upper bound, ``-1``: at its lower, ``0``: not in the forest.
    adj : ndarray of int64, shape (n_cells, 8)
        The forest's bonds (slots) at each cell, ``deg[c]`` of them.
    deg : ndarray of int64, one per cell
    """

    lam: np.ndarray
    side: np.ndarray
    adj: np.ndarray
    deg: np.ndarray


class Work(NamedTuple):
    """Scratch of :func:`project`, per cell and per slot (``new_work``)."""

    h0: np.ndarray
    offset: np.ndarray
    below: np.ndarray
    order1: np.ndarray
    par1: np.ndarray
    size1: np.ndarray
    order2: np.ndarray
    par2: np.ndarray
    size2: np.ndarray
    stamp: np.ndarray
    clock: np.ndarray
    queue: np.ndarray
    queued: np.ndarray


class Graph(NamedTuple):
    """The bonds of the lattice as the method reads them.

    Attributes
    ----------
    near, far : ndarray of int64, one per slot
        The cells a slot's bond joins (``far = -1`` at a line's last slot, which has no bond).
    bonds : ndarray of int64
        The slots that are bonds.
    cell_bonds : ndarray of int64, shape (n_cells, 8)
        The bonds at each cell, ``cell_nb[c]`` of them.
    cell_nb : ndarray of int64, one per cell
    cells : ndarray of int64
        The cells of the container.
    """

    near: np.ndarray
    far: np.ndarray
    bonds: np.ndarray
    cell_bonds: np.ndarray
    cell_nb: np.ndarray
    cells: np.ndarray


def new_forest(n_slots, n_cells):
    return Forest(
        np.zeros(n_slots),
        np.zeros(n_slots, np.int8),
        np.zeros((n_cells, _DEGREE), np.int64),
        np.zeros(n_cells, np.int64),
    )


def new_work(n_slots, n_cells):
    cell = lambda dtype=np.float64: np.zeros(n_cells, dtype)  # noqa: E731
    return Work(
        h0=cell(),
        offset=cell(),
        below=cell(),
        order1=cell(np.int64),
        par1=cell(np.int64),
        size1=cell(np.int64),
        order2=cell(np.int64),
        par2=cell(np.int64),
        size2=cell(np.int64),
        stamp=cell(np.int64),
        clock=np.zeros(1, np.int64),
        queue=np.zeros(n_slots, np.int64),
        queued=np.zeros(n_slots, np.bool_),
    )


@njit(cache=True, inline="always")
def _other(graph, s, v):
    return graph.far[s] if graph.near[s] == v else graph.near[s]


@njit(cache=True)
def _link(forest, graph, s, side):
    forest.side[s] = side
    for c in (graph.near[s], graph.far[s]):
        forest.adj[c, forest.deg[c]] = s
        forest.deg[c] += 1


@njit(cache=True)
def _unlink(forest, graph, s):
    forest.side[s] = 0
    forest.lam[s] = 0.0
    for c in (graph.near[s], graph.far[s]):
        n = forest.deg[c]
        for q in range(n):
            if forest.adj[c, q] == s:
                forest.adj[c, q] = forest.adj[c, n - 1]
                forest.deg[c] = n - 1
                break


@njit(cache=True)
def _tree(forest, graph, root, order, par, size, stamp, now):
    """Breadth first over the tree of ``root``: ``order``, each node's bond to its parent, subtree sizes."""
    order[0] = root
    par[root] = -1
    stamp[root] = now
    head, tail = 0, 1
    while head < tail:
        v = order[head]
        head += 1
        for q in range(forest.deg[v]):
            s = forest.adj[v, q]
            w = _other(graph, s, v)
            if stamp[w] != now:
                stamp[w] = now
                par[w] = s
                order[tail] = w
                tail += 1
    for q in range(tail):
        size[order[q]] = 1
    for q in range(tail - 1, 0, -1):
        v = order[q]
        size[_other(graph, par[v], v)] += size[v]
    return tail


@njit(cache=True)
def solve_forest(h, h0, lo, hi, forest, graph, work):
    """``h`` and the forest's multipliers from ``h0``: each tree a rigid block at its mean height."""
    stamp, order, par, offset, below = work.stamp, work.order1, work.par1, work.offset, work.below
    work.clock[0] += 1
    now = work.clock[0]
    for c0 in graph.cells:
        if forest.deg[c0] == 0:  # most cells: a block of one
            h[c0] = h0[c0]
            continue
        if stamp[c0] == now:
            continue
        n = _tree(forest, graph, c0, order, par, work.size1, stamp, now)
        offset[c0] = 0.0
        total = h0[c0]
        for q in range(1, n):
            w = order[q]
            s = par[w]
            step = hi[s] if forest.side[s] > 0 else lo[s]
            offset[w] = offset[_other(graph, s, w)] + (step if w == graph.far[s] else -step)
            total += h0[w] - offset[w]
        level = total / n
        for q in range(n):
            v = order[q]
            h[v] = level + offset[v]
            below[v] = h[v] - h0[v]
        for q in range(n - 1, 0, -1):
            v = order[q]
            s = par[v]
            forest.lam[s] = below[v] if v == graph.near[s] else -below[v]
            below[_other(graph, s, v)] += below[v]


@njit(cache=True, inline="always")
def _excess(h, lo, hi, graph, s):
    """How far bond ``s`` breaks its band: ``(amount, side)``, side 1 above ``hi``, -1 below ``lo``, 0 inside."""
    d = h[graph.far[s]] - h[graph.near[s]]
    if d > hi[s]:
        return d - hi[s], 1
    if d < lo[s]:
        return lo[s] - d, -1
    return 0.0, 0


@njit(cache=True)
def _bring_to_bound(b, sgn, h, lo, hi, forest, graph, work, marked):
    """Move grains across bond ``b`` until it sits at its bound (``sgn`` 1: upper), then add it to the forest.

    Cells whose height changed are recorded in ``marked``, as many as it holds. Returns the number of
    recorded cells, or -1 when no move can bring the bond to its bound (no stable surface).
    """
    p, q = graph.near[b], graph.far[b]
    n_marked = 0
    for _ in range(4 * graph.bonds.shape[0] + 8):
        work.clock[0] += 1
        now1 = work.clock[0]
        n1 = _tree(forest, graph, p, work.order1, work.par1, work.size1, work.stamp, now1)
        if work.stamp[q] == now1:
            # b closes a loop: turn grains round it (no height changes) until a loop bond drops out.
            best, drop = np.inf, -1
            v = q
            while v != p:
                e = work.par1[v]
                rate = sgn if v == graph.near[e] else -sgn
                if forest.side[e] * rate < 0:
                    t = -forest.lam[e] / rate
                    if t < best:
                        best, drop = t, e
                v = _other(graph, e, v)
            if drop < 0:
                return -1
            v = q
            while v != p:
                e = work.par1[v]
                forest.lam[e] += best * (sgn if v == graph.near[e] else -sgn)
                v = _other(graph, e, v)
            forest.lam[b] += sgn * best
            _unlink(forest, graph, drop)
            continue
        work.clock[0] += 1
        now2 = work.clock[0]
        n2 = _tree(forest, graph, q, work.order2, work.par2, work.size2, work.stamp, now2)
        d = h[q] - h[p]
        need = d - hi[b] if sgn > 0 else lo[b] - d
        full = max(need, 0.0) / (1.0 / n1 + 1.0 / n2)
        best, drop = full, -1
        # Grains sgn·t enter p's tree at p and spread evenly; -sgn·t leave q's tree at q.
        for tree_sign, order, par, size, n in (
            (sgn, work.order1, work.par1, work.size1, n1),
            (-sgn, work.order2, work.par2, work.size2, n2),
        ):
            for k in range(1, n):
                v = order[k]
                e = par[v]
                rate = tree_sign * size[v] / n * (1.0 if v == graph.near[e] else -1.0)
                if forest.side[e] * rate < 0 and -forest.lam[e] / rate < best:
                    best, drop = -forest.lam[e] / rate, e
        for tree_sign, order, par, size, n in (
            (sgn, work.order1, work.par1, work.size1, n1),
            (-sgn, work.order2, work.par2, work.size2, n2),
        ):
            rise = tree_sign * best / n
            for k in range(n):
                v = order[k]
                h[v] += rise
                if n_marked < marked.shape[0]:
                    marked[n_marked] = v
                    n_marked += 1
                if k > 0:
                    e = par[v]
                    forest.lam[e] += tree_sign * best * size[v] / n * (1.0 if v == graph.near[e] else -1.0)
        forest.lam[b] += sgn * best
        if drop < 0:
            _link(forest, graph, b, sgn)
            return n_marked
        _unlink(forest, graph, drop)  # its multiplier reached 0
    return -1


@njit(cache=True)
def project(h, lo, hi, tol, forest, graph, work, marked, max_rounds):
    """Project ``h`` (flat, in place) onto the bands ``lo``/``hi``; returns the rounds, or -1 if it failed.

    A round solves the forest afresh from the step's surface and drops its bonds whose multiplier has the
    wrong sign (again until none has), then brings every bond that breaks its band by more than ``tol`` to its
    bound, looking again at the bonds next to every cell a move changed. When that ends with every such cell
    recorded, the Karush–Kuhn–Tucker conditions hold and the round is the last; otherwise (more changed cells
    than ``marked`` holds) another round starts from a fresh solve.
    """
    h0 = work.h0
    for c in graph.cells:
        h0[c] = h[c]
    for s in graph.bonds:
        if (forest.side[s] > 0 and hi[s] == np.inf) or (forest.side[s] < 0 and lo[s] == -np.inf):
            _unlink(forest, graph, s)
    for rnd in range(max_rounds):
        # Dual feasibility: the forest's blocks with every multiplier of its bound's sign.
        while True:
            solve_forest(h, h0, lo, hi, forest, graph, work)
            wrong = 0
            for s in graph.bonds:
                if forest.side[s] != 0 and forest.side[s] * forest.lam[s] < -tol:
                    _unlink(forest, graph, s)
                    wrong += 1
            if wrong == 0:
                break
        # Bring the bonds that break their band to it, one at a time, looking again where heights moved.
        n_queue = 0
        for s in graph.bonds:
            work.queued[s] = False
            if forest.side[s] == 0 and _excess(h, lo, hi, graph, s)[0] > tol:
                work.queue[n_queue] = s
                work.queued[s] = True
                n_queue += 1
        if n_queue == 0:
            return rnd + 1
        head = 0
        complete = True  # every cell a move changed was recorded, and its bonds looked at again
        while head < n_queue:
            b = work.queue[head % work.queue.shape[0]]
            head += 1
            work.queued[b] = False
            if forest.side[b] != 0:
                continue
            amount, sgn = _excess(h, lo, hi, graph, b)
            if amount <= tol:
                continue
            n_marked = _bring_to_bound(b, sgn, h, lo, hi, forest, graph, work, marked)
            if n_marked < 0:
                return -1
            complete &= n_marked < marked.shape[0]
            for k in range(n_marked):
                v = marked[k]
                for q in range(graph.cell_nb[v]):
                    s = graph.cell_bonds[v, q]
                    if not work.queued[s] and forest.side[s] == 0 and _excess(h, lo, hi, graph, s)[0] > tol:
                        work.queue[n_queue % work.queue.shape[0]] = s
                        work.queued[s] = True
                        n_queue += 1
        if complete:
            # Every move kept the multipliers' signs, and every bond next to a moved cell is within its band:
            # the conditions hold (the next step's forest solve starts afresh from this surface).
            return rnd + 1
    return -1
