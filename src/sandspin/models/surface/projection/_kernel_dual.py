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
from numba import njit, prange

from .... import _numba_cache  # noqa: F401  (before any cached function: where their caches live)

#: Most neighbours a cell has.
_DEGREE = 8


class Forest(NamedTuple):
    """The bonds held at a bound, kept from one step to the next (``projection.rule.SweepState`` makes it).

    Attributes
    ----------
    lam : ndarray of float, one per slot
        Each bond's multiplier: grains moved across it in the step, from its far cell to its near one.
    side : ndarray of int8, one per slot
        ``1``: held at its upper bound, ``-1``: at its lower, ``0``: not in the forest.
    adj : ndarray of int64, shape (n_cells, 8)
        The forest's bonds (slots) at each cell, ``deg[c]`` of them.
    nbr : ndarray of int64, shape (n_cells, 8)
        The cell at the other end of each of them (a walk over a tree then reads no bond's cells).
    deg : ndarray of int64, one per cell
    members : ndarray of int64, one per slot
        The forest's bonds, ``count[0]`` of them first (in no order), so that a step's work on the forest
        goes over its bonds, not over the lattice.
    place : ndarray of int64, one per slot
        Where a bond of the forest is in ``members``.
    count : ndarray of int64, one element
    """

    lam: np.ndarray
    side: np.ndarray
    adj: np.ndarray
    nbr: np.ndarray
    deg: np.ndarray
    members: np.ndarray
    place: np.ndarray
    count: np.ndarray


class Work(NamedTuple):
    """Scratch of :func:`project`, per cell and per slot (``new_work``).

    ``solved`` lists the cells :func:`project_again` solves again; ``seen`` holds the clock at which a cell
    was last listed (there, or among the cells one :func:`_bring_to_bound` moved); ``heap_key``/``heap_bond``
    are the heap of broken bonds of :func:`_dual_moves`, ``heaped`` the amount each bond was last heaped by (-1:
    not heaped); ``moves`` counts the moves of :func:`_dual_moves` and the cells they changed, which no result
    reads (``benchmarks/kernel_sweep_counts.py`` does).
    """

    h0: np.ndarray
    offset: np.ndarray
    below: np.ndarray
    order1: np.ndarray
    par1: np.ndarray
    up1: np.ndarray
    size1: np.ndarray
    order2: np.ndarray
    par2: np.ndarray
    up2: np.ndarray
    size2: np.ndarray
    stamp: np.ndarray
    clock: np.ndarray
    queue: np.ndarray
    queued: np.ndarray
    solved: np.ndarray
    seen: np.ndarray
    heap_key: np.ndarray
    heap_bond: np.ndarray
    heaped: np.ndarray
    moves: np.ndarray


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
        np.zeros((n_cells, _DEGREE), np.int64),
        np.zeros(n_cells, np.int64),
        np.zeros(n_slots, np.int64),
        np.zeros(n_slots, np.int64),
        np.zeros(1, np.int64),
    )


#: The fields of a :class:`Forest` that hold its state; the others index them (:func:`index_forest`).
FOREST_STATE = ("lam", "side", "adj", "deg")


def index_forest(forest, graph):
    """Rebuild the forest's indexes (``nbr``, ``members``, ``place``, ``count``) from its state, in place.

    The order of ``members`` differs from the one the steps left, which no result depends on: the bonds
    leave the forest by slot and the trees are laid out from their lowest cell.
    """
    held = np.flatnonzero(forest.side != 0)
    forest.members[: held.size] = held
    forest.place[held] = np.arange(held.size)
    forest.count[0] = held.size
    for c in np.flatnonzero(forest.deg):
        for q in range(forest.deg[c]):
            s = forest.adj[c, q]
            forest.nbr[c, q] = graph.far[s] if graph.near[s] == c else graph.near[s]


def new_work(n_slots, n_cells):
    cell = lambda dtype=np.float64: np.zeros(n_cells, dtype)  # noqa: E731
    return Work(
        h0=cell(),
        offset=cell(),
        below=cell(),
        order1=cell(np.int64),
        par1=cell(np.int64),
        up1=cell(np.int64),
        size1=cell(np.int64),
        order2=cell(np.int64),
        par2=cell(np.int64),
        up2=cell(np.int64),
        size2=cell(np.int64),
        stamp=cell(np.int64),
        clock=np.zeros(1, np.int64),
        queue=np.zeros(n_slots, np.int64),
        queued=np.zeros(n_slots, np.bool_),
        solved=cell(np.int64),
        seen=cell(np.int64),
        heap_key=np.zeros(2 * n_slots + 64),
        heap_bond=np.zeros(2 * n_slots + 64, np.int64),
        heaped=np.full(n_slots, -1.0),
        moves=np.zeros(2, np.int64),
    )


@njit(cache=True)
def _link(forest, graph, s, side):
    forest.side[s] = side
    forest.place[s] = forest.count[0]
    forest.members[forest.count[0]] = s
    forest.count[0] += 1
    p, q = graph.near[s], graph.far[s]
    for c, other in ((p, q), (q, p)):
        forest.adj[c, forest.deg[c]] = s
        forest.nbr[c, forest.deg[c]] = other
        forest.deg[c] += 1


@njit(cache=True)
def _unlink(forest, graph, s):
    forest.side[s] = 0
    forest.lam[s] = 0.0
    forest.count[0] -= 1
    last = forest.members[forest.count[0]]
    forest.members[forest.place[s]] = last
    forest.place[last] = forest.place[s]
    for c in (graph.near[s], graph.far[s]):
        n = forest.deg[c]
        for q in range(n):
            if forest.adj[c, q] == s:
                forest.adj[c, q] = forest.adj[c, n - 1]
                forest.nbr[c, q] = forest.nbr[c, n - 1]
                forest.deg[c] = n - 1
                break


@njit(cache=True)
def _tree(forest, root, order, par, up, size, stamp, now):
    """Breadth first over the tree of ``root``: ``order``, each node's bond to its parent and that parent
    (``par``, ``up``), subtree sizes."""
    order[0] = root
    par[root] = -1
    up[root] = -1
    stamp[root] = now
    head, tail = 0, 1
    while head < tail:
        v = order[head]
        head += 1
        for q in range(forest.deg[v]):
            w = forest.nbr[v, q]
            if stamp[w] != now:
                stamp[w] = now
                par[w] = forest.adj[v, q]
                up[w] = v
                order[tail] = w
                tail += 1
    for q in range(tail):
        size[order[q]] = 1
    for q in range(tail - 1, 0, -1):
        v = order[q]
        size[up[v]] += size[v]
    return tail


@njit(cache=True)
def solve_forest(h, h0, lo, hi, forest, graph, work, seeds, solved, mark):
    """``h`` on trees of the forest, and their multipliers, from ``h0``: each tree a rigid block at its mean height.

    The trees are those of the cells ``seeds`` (cells outside the forest among them are set to ``h0``), or
    every tree if ``seeds`` is empty; other cells are left as they are (``project`` keeps them at ``h0``
    outside the forest). Each tree is laid out from its lowest cell, so that its sums are taken in one
    order whichever cell finds it. Each cell set is appended to ``solved`` (when it has room) unless
    ``work.seen`` already holds ``mark`` there; returns how many were appended.
    """
    stamp, order, par, up, offset, below = work.stamp, work.order1, work.par1, work.up1, work.offset, work.below
    start = work.clock[0] + 1
    every = seeds.shape[0] == 0
    record = solved.shape[0] > 0
    n_solved = 0
    for k in range(graph.cells.shape[0] if every else seeds.shape[0]):
        root = graph.cells[k] if every else seeds[k]
        if forest.deg[root] == 0:
            h[root] = h0[root]
            if record and work.seen[root] != mark:
                work.seen[root] = mark
                solved[n_solved] = root
                n_solved += 1
            continue
        if stamp[root] >= start:
            continue
        work.clock[0] += 1
        n = _tree(forest, root, order, par, up, work.size1, stamp, work.clock[0])
        lowest = root if every else order[:n].min()  # the scan over every cell meets the lowest first
        if lowest != root:
            root = lowest
            work.clock[0] += 1
            _tree(forest, root, order, par, up, work.size1, stamp, work.clock[0])
        offset[root] = 0.0
        total = h0[root]
        for q in range(1, n):
            w = order[q]
            s = par[w]
            step = hi[s] if forest.side[s] > 0 else lo[s]
            offset[w] = offset[up[w]] + (step if w == graph.far[s] else -step)
            total += h0[w] - offset[w]
        level = total / n
        for q in range(n):
            v = order[q]
            h[v] = level + offset[v]
            below[v] = h[v] - h0[v]
            if record and work.seen[v] != mark:
                work.seen[v] = mark
                solved[n_solved] = v
                n_solved += 1
        for q in range(n - 1, 0, -1):
            v = order[q]
            s = par[v]
            forest.lam[s] = below[v] if v == graph.near[s] else -below[v]
            below[up[v]] += below[v]
    return n_solved


@njit(cache=True)
def _unlink_where(forest, graph, lo, hi, tol, infinite, cells):
    """Drop the forest's bonds whose multiplier has the wrong sign (``infinite``: whose bound is infinite).

    They go in the order of their slots, so each cell's list of bonds, and with it the order of every walk,
    stays what it would be for any listing of the forest. Their cells are written to ``cells``; returns how
    many there are.
    """
    n = 0
    dropped = np.empty(forest.count[0], np.int64)
    for k in range(forest.count[0]):
        s = forest.members[k]
        if infinite:
            wrong = forest.side[s] > 0 and hi[s] == np.inf or forest.side[s] < 0 and lo[s] == -np.inf
        else:
            wrong = forest.side[s] * forest.lam[s] < -tol
        if wrong:
            dropped[n] = s
            n += 1
    dropped = np.sort(dropped[:n])
    for k in range(n):
        s = dropped[k]
        _unlink(forest, graph, s)
        cells[2 * k] = graph.near[s]
        cells[2 * k + 1] = graph.far[s]
    return 2 * n


@njit(cache=True, inline="always")
def _excess(h, lo, hi, graph, s):
    """How far bond ``s`` breaks its band: ``(amount, side)``, side 1 above ``hi``, -1 below ``lo``, 0 inside."""
    d = h[graph.far[s]] - h[graph.near[s]]
    if d > hi[s]:
        return d - hi[s], 1
    if d < lo[s]:
        return lo[s] - d, -1
    return 0.0, 0


#: Pieces of the lattice the scan for broken bonds is cut into, for its threads.
_PIECES = 8


@njit(cache=True, parallel=True)
def _broken_bonds(h, lo, hi, tol, forest, graph, queue, queued):
    """Put every bond outside the forest that breaks its band by more than ``tol`` in ``queue``, by slot.

    The slots are scanned in contiguous pieces, in parallel (a slot with ``far = -1`` ends a line and is no
    bond), each piece listing its bonds at its own place in ``queue``; the lists are then closed up.
    ``queued`` is true for these bonds; it must be false for every other (as a finished ``project`` leaves
    it). Returns their number.
    """
    n_slots = graph.near.shape[0]
    found = np.zeros(_PIECES, np.int64)
    for piece in prange(_PIECES):
        first = n_slots * piece // _PIECES
        n = 0
        for s in range(first, n_slots * (piece + 1) // _PIECES):
            if graph.far[s] >= 0 and forest.side[s] == 0 and _excess(h, lo, hi, graph, s)[0] > tol:
                queue[first + n] = s
                queued[s] = True
                n += 1
        found[piece] = n
    n_queue = found[0]
    for piece in range(1, _PIECES):
        first = n_slots * piece // _PIECES
        for k in range(found[piece]):  # to the left: a forward copy is safe
            queue[n_queue + k] = queue[first + k]
        n_queue += found[piece]
    return n_queue


@njit(cache=True)
def _bring_to_bound(b, sgn, h, lo, hi, forest, graph, work, marked):
    """Move grains across bond ``b`` until it sits at its bound (``sgn`` 1: upper), then add it to the forest.

    Cells whose height changed are recorded in ``marked``, as many as it holds. Returns the number of
    recorded cells, or -1 when no move can bring the bond to its bound (no stable surface).
    """
    p, q = graph.near[b], graph.far[b]
    n_marked = 0
    work.clock[0] += 1
    mark = work.clock[0]  # each changed cell is recorded once, however many moves change it
    for _ in range(4 * graph.bonds.shape[0] + 8):
        work.clock[0] += 1
        now1 = work.clock[0]
        n1 = _tree(forest, p, work.order1, work.par1, work.up1, work.size1, work.stamp, now1)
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
                v = work.up1[v]
            if drop < 0:
                return -1
            v = q
            while v != p:
                e = work.par1[v]
                forest.lam[e] += best * (sgn if v == graph.near[e] else -sgn)
                v = work.up1[v]
            forest.lam[b] += sgn * best
            _unlink(forest, graph, drop)
            continue
        work.clock[0] += 1
        now2 = work.clock[0]
        n2 = _tree(forest, q, work.order2, work.par2, work.up2, work.size2, work.stamp, now2)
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
                if work.seen[v] != mark and n_marked < marked.shape[0]:
                    work.seen[v] = mark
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


@njit(cache=True, inline="always")
def _push(key, bond, n, amount, b):
    """Put bond ``b`` with priority ``amount`` on the max-heap ``key``/``bond`` of ``n`` entries; returns ``n + 1``."""
    i = n
    key[i], bond[i] = amount, b
    while i > 0 and key[(i - 1) // 2] < key[i]:
        j = (i - 1) // 2
        key[i], key[j] = key[j], key[i]
        bond[i], bond[j] = bond[j], bond[i]
        i = j
    return n + 1


@njit(cache=True, inline="always")
def _pop(key, bond, n):
    """The bond of highest priority on the max-heap of ``n`` entries, removed; the heap keeps ``n - 1``."""
    top = bond[0]
    n -= 1
    key[0], bond[0] = key[n], bond[n]
    i = 0
    while True:
        left = 2 * i + 1
        m = i
        if left < n and key[left] > key[m]:
            m = left
        if left + 1 < n and key[left + 1] > key[m]:
            m = left + 1
        if m == i:
            return top
        key[i], key[m] = key[m], key[i]
        bond[i], bond[m] = bond[m], bond[i]
        i = m


@njit(cache=True)
def _dual_moves(h, lo, hi, tol, forest, graph, work, marked, n_queue):
    """Bring the bonds of ``work.queue[:n_queue]`` that break their band to it, one move at a time, the most
    broken first.

    Each move keeps the multipliers' signs (:func:`_bring_to_bound`); the bonds next to every cell a move
    changed are looked at again and, where broken, join the others by how far they break their band then. A
    bond already heaped is heaped again only when it breaks its band by more than it did then
    (``work.heaped``), and the older entry is passed over; its amount is taken again when it comes up. The most broken
    first takes a third fewer moves than first come, first served in the DEM bucket at 75° (docs/performance.md).
    Returns 1 when that ended with every changed cell recorded and every broken bond heaped (the Karush–Kuhn–Tucker
    conditions hold), 0 when ``marked`` or the heap overflowed (a fresh round is needed), -1 when a bond cannot be
    brought to its bound.
    """
    key, bond, heaped = work.heap_key, work.heap_bond, work.heaped
    n = 0
    for k in range(n_queue):
        b = work.queue[k % work.queue.shape[0]]
        work.queued[b] = False
        heaped[b] = _excess(h, lo, hi, graph, b)[0]
        n = _push(key, bond, n, heaped[b], b)
    complete = True  # every cell a move changed was recorded, and its broken bonds heaped
    while n > 0:
        top = key[0]
        b = _pop(key, bond, n)
        n -= 1
        if top < heaped[b]:
            continue  # heaped again since, by a larger amount: that entry stands for it
        heaped[b] = -1.0
        if forest.side[b] != 0:
            continue
        amount, sgn = _excess(h, lo, hi, graph, b)
        if amount <= tol:
            continue
        n_marked = _bring_to_bound(b, sgn, h, lo, hi, forest, graph, work, marked)
        if n_marked < 0:
            heaped[bond[:n]] = -1.0  # the next projection starts with no bond heaped
            return -1
        work.moves[0] += 1
        work.moves[1] += n_marked
        complete &= n_marked < marked.shape[0]
        for k in range(n_marked):
            v = marked[k]
            for q in range(graph.cell_nb[v]):
                s = graph.cell_bonds[v, q]
                if forest.side[s] == 0:
                    amount = _excess(h, lo, hi, graph, s)[0]
                    if amount > tol and amount > heaped[s]:  # not heaped, or heaped by a smaller amount
                        if n < key.shape[0]:
                            heaped[s] = amount
                            n = _push(key, bond, n, amount, s)
                        else:
                            complete = False
    return 1 if complete else 0


@njit(cache=True, inline="always")
def _enqueue_broken(h, lo, hi, tol, forest, graph, work, v, n_queue):
    """Append to ``work.queue`` each bond at cell ``v``, outside the forest and not queued, that breaks its band."""
    for q in range(graph.cell_nb[v]):
        s = graph.cell_bonds[v, q]
        if not work.queued[s] and forest.side[s] == 0 and _excess(h, lo, hi, graph, s)[0] > tol:
            work.queue[n_queue % work.queue.shape[0]] = s
            work.queued[s] = True
            n_queue += 1
    return n_queue


@njit(cache=True)
def _dual_feasible(h, h0, lo, hi, tol, forest, graph, work, marked, solved, mark):
    """Drop the forest's bonds whose multiplier has the wrong sign and solve their trees again, until none has.

    The cells solved again are appended to ``solved`` as :func:`solve_forest` does; returns how many.
    """
    n_solved = 0
    while True:
        n = _unlink_where(forest, graph, lo, hi, tol, False, marked)
        if n == 0:
            return n_solved
        n_solved += solve_forest(h, h0, lo, hi, forest, graph, work, marked[:n], solved[n_solved:], mark)


@njit(cache=True)
def _rounds(h, lo, hi, tol, forest, graph, work, marked, max_rounds):
    """Rounds of :func:`project` from ``work.h0`` and the forest; returns the rounds, or -1 if it failed."""
    h0 = work.h0
    every = np.empty(0, np.int64)
    for rnd in range(max_rounds):
        # Dual feasibility: the forest's blocks with every multiplier of its bound's sign (the trees that
        # lost a bond solved again, until none does). Solving every tree also puts every cell outside the
        # forest back at h0, where the last round's moves may have left one.
        solve_forest(h, h0, lo, hi, forest, graph, work, every, every, 0)
        _dual_feasible(h, h0, lo, hi, tol, forest, graph, work, marked, every, 0)
        n_queue = _broken_bonds(h, lo, hi, tol, forest, graph, work.queue, work.queued)
        status = _dual_moves(h, lo, hi, tol, forest, graph, work, marked, n_queue)
        if status < 0:
            return -1
        if status > 0:
            return rnd + 1
    return -1


@njit(cache=True)
def project(h, lo, hi, tol, forest, graph, work, marked, max_rounds):
    """Project ``h`` (flat, in place) onto the bands ``lo``/``hi``; returns the rounds, or -1 if it failed.

    A round solves the forest afresh from the step's surface and drops its bonds whose multiplier has the
    wrong sign (again until none has), then brings every bond that breaks its band by more than ``tol`` to its
    bound (:func:`_dual_moves`), looking again at the bonds next to every cell that moved. When that ends with
    every such cell recorded, the Karush–Kuhn–Tucker conditions hold and the round is the last; otherwise
    (more changed cells than ``marked`` holds) another round starts from a fresh solve.
    """
    h0 = work.h0
    for c in graph.cells:
        h0[c] = h[c]
    _unlink_where(forest, graph, lo, hi, tol, True, marked)
    return _rounds(h, lo, hi, tol, forest, graph, work, marked, max_rounds)


@njit(cache=True)
def project_again(h, lo, hi, tol, forest, graph, work, marked, max_rounds, seeds):
    """Project again from the surface of the last :func:`project` (``work.h0``) after the bands of forest
    bonds changed; ``seeds`` holds a cell of each.

    The last projection is the warm start: only the trees of ``seeds`` are solved again, and only the bonds
    next to the cells that moved are looked at (:func:`_dual_moves`); the same fresh rounds as :func:`project`
    follow where that does not end. Every band may only have narrowed at a bond held at its bound, so that
    no other bond can be broken. Returns the rounds (the warm start counts as one), or -1.
    """
    work.clock[0] += 1
    mark = work.clock[0]
    solved = work.solved
    n_solved = solve_forest(h, work.h0, lo, hi, forest, graph, work, seeds, solved, mark)
    n_solved += _dual_feasible(h, work.h0, lo, hi, tol, forest, graph, work, marked, solved[n_solved:], mark)
    n_queue = 0
    for k in range(n_solved):
        n_queue = _enqueue_broken(h, lo, hi, tol, forest, graph, work, solved[k], n_queue)
    status = _dual_moves(h, lo, hi, tol, forest, graph, work, marked, n_queue)
    if status < 0:
        return -1
    if status > 0:
        return 1
    rounds = _rounds(h, lo, hi, tol, forest, graph, work, marked, max_rounds)
    return rounds + 1 if rounds >= 0 else -1
