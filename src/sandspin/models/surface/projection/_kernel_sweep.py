"""Numba kernels of the whole surface as a sweeping process: the band of a bond direction, and the step.

At each step every bond gets the band of steps that Coulomb's cone allows along its direction
(:func:`direction_band`, heights do not enter), and the surface is moved to the nearest surface (in the L²
sense) whose every bond lies in its band, Moreau's catching-up step of a sweeping process
(``_kernel_dual.project``). The other line map relaxes every line (run of cells along a direction) by the
paper's 1D rule, direction after direction, until nothing moves. Rules and choices: docs/model.md, "The
whole surface as a sweeping process"; the slow, obvious twin is ``tests/reference/sweeping2d.py``.

Conventions as in ``bondclip._kernel``: flat cells ``j * nx + i``; a bond joins the cells of slots ``s`` and ``s + 1``
of its line, its step is ``h[far] - h[near]``, its band ``[lo, hi]`` the allowed steps. At phase Φ the
frictionless normal is ``n_h = (sin α sin Φ - X, sin α cos Φ - Y, cos α)`` with ``X = x ω²/g``.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange, types
from numba.extending import overload

from .... import _numba_cache  # noqa: F401  (before any cached function: where their caches live)
from ...diameter._kernel import LineBands, Relaxation, _relax_range, band_one, line_band
from ._kernel_dual import _excess, project, project_again


class Lines(NamedTuple):
    """The container's lines, grouped by direction, as the kernel reads them (``projection.rule.SweepState`` builds it).

    Attributes
    ----------
    cells : ndarray of int64, one per slot
        The flat cell of each slot; line ``k`` holds slots ``line_ptr[k] … line_ptr[k+1]-1``.
    line_ptr : ndarray of int64
        Where each line starts, and the end of the last.
    family_ptr : ndarray of int64
        The lines of direction ``f`` are ``family_ptr[f] … family_ptr[f+1]-1``.
    along, across : ndarray of float, one per slot
        The midpoint of the bond from slot ``s`` to ``s + 1`` projected on the direction ``e`` and on
        ``p = ẑ × e``, in the run's length unit (meaningless at a line's last slot).
    e : ndarray of float, shape (n_directions, 2)
        The unit vector ``(e_x, e_y)`` of each direction.
    length : ndarray of float, one per direction
        The length of its bonds.
    n_cells : int
        Cells of the flat grid (mask or not).
    """

    cells: np.ndarray
    line_ptr: np.ndarray
    family_ptr: np.ndarray
    along: np.ndarray
    across: np.ndarray
    e: np.ndarray
    length: np.ndarray
    n_cells: int


class Rule(NamedTuple):
    """The rule of the projection.

    Attributes
    ----------
    tan_f, sin_f : float
        ``tan θ_start`` and ``sin θ_start``: a bond outside the band of this angle is unstable.
    tan_r, sin_r : float
        ``tan θ_stop`` and ``sin θ_stop``: the band an unstable bond is brought back to (equal to the
        above for the paper's one angle).
    sideways : bool
        Whether a bond's band is that of Coulomb's cone projected on its vertical plane (the support
        function of the stable gradients along the bond) or Eq. 3 in that plane alone.
    exact : bool
        The line map: the exact projection of a line (True) or the paper's 1D rule (False).
    tol : float
        Slack of the stability test, in height.
    backward_code : int
        Backward propagation of the paper's rule, a value of ``diameter._kernel.BACKWARD_CODES``.
    max_rounds : int
        Most rounds of the projection, or sweeps over the directions of the paper's rule, in one step
        (``params.max_rounds``).
    max_sweeps : int
        Most sweeps of the paper's rule along one line (``params.max_sweeps``).
    """

    tan_f: float
    sin_f: float
    tan_r: float
    sin_r: float
    sideways: bool
    exact: bool
    tol: float
    backward_code: int
    max_rounds: int
    max_sweeps: int


class Bands(NamedTuple):
    """The bands of bonds, computed beforehand: as ``diameter._kernel.line_band`` reads them for the paper's rule.

    Attributes
    ----------
    lo, hi : ndarray of float
        The allowed height steps of each bond (each slot, or the bonds of one line).
    """

    lo: np.ndarray
    hi: np.ndarray


class Work(NamedTuple):
    """The scratch of :func:`advance`, kept from call to call (:func:`new_work`; ``SweepState.work``).

    Attributes
    ----------
    lo, hi : ndarray of float, one per slot
        Each bond's band of θ_start at the step.
    line_buf : ndarray of float, one per slot
        The heights of each line as the paper's rule relaxes it.
    stamp : ndarray of int64, one per cell
        When each cell last moved (a value of ``clock``).
    visited : ndarray of int64, one per line
        When each line was last relaxed.
    moves : ndarray of float, one per line
        How far each line moved in its direction's last pass (-1: its relaxation failed).
    clock : ndarray of int64, one element
        The current time; it only grows.
    no_counts : ndarray of int64, empty
        No work counter for ``diameter._kernel._relax_range``.
    lo_stop, hi_stop : ndarray of float, one per slot
        Each bond's band of θ_stop at the step (two angles only).
    toppled : ndarray of bool, one per slot
        Which bonds toppled in the step (two angles, the projection; all false between steps).
    """

    lo: np.ndarray
    hi: np.ndarray
    line_buf: np.ndarray
    stamp: np.ndarray
    visited: np.ndarray
    moves: np.ndarray
    clock: np.ndarray
    no_counts: np.ndarray
    lo_stop: np.ndarray
    hi_stop: np.ndarray
    toppled: np.ndarray


class Dual(NamedTuple):
    """The exact projection's objects (``_kernel_dual``), as :func:`advance` hands them to ``project``.

    Attributes
    ----------
    forest : _kernel_dual.Forest
        The bonds held at a bound, carried on from step to step (the warm start).
    graph : _kernel_dual.Graph
        The lattice's bonds.
    work : _kernel_dual.Work
        The projection's scratch.
    marked : ndarray of int64
        Room for the cells a move changed.
    flux : ndarray of float, one per slot
        The grains moved across each bond (from its far cell to its near one) by the steps of one
        :func:`advance`, added up: each step's multipliers, ``forest.lam``. Zeroed by the caller.
    """

    forest: tuple
    graph: tuple
    work: tuple
    marked: np.ndarray
    flux: np.ndarray


@overload(line_band)
def _line_band_sweep(ctx, k):
    if isinstance(ctx, types.BaseNamedTuple) and ctx.instance_class is Bands:

        def band(ctx, k):
            return ctx.lo[k], ctx.hi[k]

        return band
    return None


@njit(cache=True, inline="always")
def direction_band(along, across, e_x, e_y, length, w2g, up_x, up_y, cos_a, tan_f, sin_f, sideways):
    """``(lo, hi)``: the steps allowed along a bond, the band of the gradients Coulomb's cone allows.

    The surface is stable where its normal ``(-∇h, 1)`` lies within θ_f of ``n_h``. A slope ``s`` along the
    bond is possible for some cross slope exactly when the cone's projection on the bond's vertical plane
    holds the direction ``(-s, 1)``: the projection of a cone of half-angle θ_f whose axis leaves that plane
    by γ is a wedge about ``n_h``'s own projection of half-angle θ'' with ``sin θ'' = sin θ_f / cos γ``
    (the whole half-plane where that reaches 1). Without sideways motion θ'' = θ_f, Eq. 3 in the plane.
    """
    pull = up_x * e_x + up_y * e_y
    tan_b = tan_f
    whole = False
    if sideways:
        n_e = pull - along * w2g
        n_p = (up_y * e_x - up_x * e_y) - across * w2g
        in_plane = n_e * n_e + cos_a * cos_a
        s2 = sin_f * sin_f * (in_plane + n_p * n_p) / in_plane
        whole = s2 >= 1.0
        tan_b = math.sqrt(s2 / (1.0 - s2))  # not a number where whole: replaced below
    lo, hi = band_one(along, w2g, length, pull, 0.0, cos_a, tan_b, 0)
    if whole:
        return -np.inf, np.inf
    return lo, hi


#: Pieces each direction's bonds are cut into for :func:`all_bands`'s threads.
_PIECES = 4


@njit(cache=True, parallel=True, error_model="numpy")
def all_bands(lines, w2g, phase, alpha, rule, lo, hi, stop=False):
    """Fill ``lo``/``hi`` with the band of every bond at ``(phase, alpha, w2g)`` (:func:`direction_band`).

    The band of θ_start, or of θ_stop where ``stop``.

    A direction's slots are contiguous, so each piece is one branch-free loop the compiler vectorises (the
    numpy error model: a division by zero gives an infinity, not an exception).
    """
    sin_a = math.sin(alpha)
    cos_a = math.cos(alpha)
    up_x = sin_a * math.sin(phase)
    up_y = sin_a * math.cos(phase)
    tan_f = rule.tan_r if stop else rule.tan_f
    sin_f = rule.sin_r if stop else rule.sin_f
    n_directions = lines.family_ptr.shape[0] - 1
    for task in prange(n_directions * _PIECES):
        f = task // _PIECES
        piece = task - f * _PIECES
        first = lines.line_ptr[lines.family_ptr[f]]
        n = lines.line_ptr[lines.family_ptr[f + 1]] - first
        e_x, e_y, length = lines.e[f, 0], lines.e[f, 1], lines.length[f]
        for s in range(first + n * piece // _PIECES, first + n * (piece + 1) // _PIECES):
            lo[s], hi[s] = direction_band(
                lines.along[s],
                lines.across[s],
                e_x,
                e_y,
                length,
                w2g,
                up_x,
                up_y,
                cos_a,
                tan_f,
                sin_f,
                rule.sideways,
            )


@njit(cache=True, inline="always")
def _stop_bands(rule, work):
    """The bands an unstable bond is brought back to: those of θ_stop with two angles, else those of θ_start."""
    if rule.tan_r != rule.tan_f:
        return Bands(work.lo_stop, work.hi_stop)
    return Bands(work.lo, work.hi)


@njit(cache=True)
def _relax_line(h, lines, line, rule, work, stop):
    """Relax line ``line`` by the paper's 1D rule into ``work.line_buf``; returns how far it moved, or -1 if it failed.

    Its bonds topple outside ``work.lo``/``work.hi`` and stop in ``stop`` (:class:`Bands`;
    ``diameter._kernel._relax_range``).
    """
    out = work.line_buf
    first = lines.line_ptr[line]
    last = lines.line_ptr[line + 1] - 1
    for s in range(first, last + 1):
        out[s] = h[lines.cells[s]]
    bounds = np.empty(2, dtype=np.int64)
    bounds[0], bounds[1] = 0, last - first - 1
    band = Bands(work.lo[first:last], work.hi[first:last])
    line_stop = Bands(stop.lo[first:last], stop.hi[first:last])
    sweeps = _relax_range(
        out[first : last + 1],
        bounds,
        LineBands(band.lo, band.hi, band),
        LineBands(line_stop.lo, line_stop.hi, line_stop),
        Relaxation(rule.tol, rule.backward_code, rule.max_sweeps),
        work.no_counts,
    )
    if sweeps < 0:
        return -1.0
    moved = 0.0
    for s in range(first, last + 1):
        moved = max(moved, abs(out[s] - h[lines.cells[s]]))
    return moved


@njit(cache=True, parallel=True)
def _sweep_family(h, lines, f, rule, work, stop, now, first_sweep):
    """Relax every line of direction ``f`` that a cell moved on since its last visit (all in a step's first sweep).

    Each line's move lands in ``work.moves``; its bands are those of :func:`_relax_line`.
    """
    out, stamp, visited, moves = work.line_buf, work.stamp, work.visited, work.moves
    l0 = lines.family_ptr[f]
    for q in prange(lines.family_ptr[f + 1] - l0):
        line = l0 + q
        first, last = lines.line_ptr[line], lines.line_ptr[line + 1] - 1
        moves[line] = 0.0
        if not first_sweep:
            dirty = False
            for s in range(first, last + 1):
                dirty |= stamp[lines.cells[s]] > visited[line]
            if not dirty:
                continue
        visited[line] = now
        moved = _relax_line(h, lines, line, rule, work, stop)
        moves[line] = moved
        if moved > 0.0:
            for s in range(first, last + 1):
                c = lines.cells[s]
                if out[s] != h[c]:
                    h[c] = out[s]
                    stamp[c] = now


@njit(cache=True)
def _relax_by_lines(h, lines, rule, work):
    """The paper's rule along every line, direction after direction, until a sweep moves nothing.

    Bonds topple outside the bands ``work.lo``/``work.hi`` and stop in those of :func:`_stop_bands`.
    """
    stop = _stop_bands(rule, work)
    clock, moves = work.clock, work.moves
    for sweep in range(rule.max_rounds):
        worst = 0.0
        for f in range(lines.family_ptr.shape[0] - 1):
            clock[0] += 1
            _sweep_family(h, lines, f, rule, work, stop, clock[0], sweep == 0)
            for line in range(lines.family_ptr[f], lines.family_ptr[f + 1]):
                if moves[line] < 0.0:
                    return -1
                worst = max(worst, moves[line])
        if worst <= rule.tol:
            return sweep + 1
    return -1


@njit(cache=True)
def _project_two(h, rule, work, dual):
    """The projection with two angles: the bonds that topple are held to the band of θ_stop, the others to θ_start.

    A bond topples when the step's surface breaks its band of θ_start (``work.lo``/``work.hi``), or when the
    projection holds it at that band's bound with a positive multiplier: the grains moved by the others would
    carry it past the bound, the whole surface's backward propagation. Each such bond's band becomes its band
    of θ_stop (``work.lo_stop``/``work.hi_stop``) and the step's surface is projected again (``dual``, a
    :class:`Dual`; at most ``rule.max_rounds`` rounds each), until no bond is added. Each projection after the
    first starts from the last (``_kernel_dual.project_again``): a bond that topples while held keeps its
    side, so only its tree moves. ``work.lo``/``work.hi`` are overwritten. Returns the rounds of every
    projection, added up, or -1.
    """
    lo, hi, lo_r, hi_r, toppled = work.lo, work.hi, work.lo_stop, work.hi_stop, work.toppled
    tol = rule.tol
    forest, graph = dual.forest, dual.graph
    listed = np.empty(graph.bonds.shape[0], np.int64)
    n = 0
    for s in graph.bonds:
        if _excess(h, lo, hi, graph, s)[0] > tol:
            listed[n] = s
            toppled[s] = True
            lo[s], hi[s] = lo_r[s], hi_r[s]
            n += 1
    if n == 0:
        # Nothing topples: every bond stays where it is, and no grain moves across a held one.
        for k in range(forest.count[0]):
            forest.lam[forest.members[k]] = 0.0
        return 1
    total = project(h, lo, hi, tol, forest, graph, dual.work, dual.marked, rule.max_rounds)
    seeds = np.empty(graph.bonds.shape[0], np.int64)
    while total >= 0:
        added = 0
        for k in range(forest.count[0]):
            s = forest.members[k]
            if not toppled[s] and forest.side[s] * forest.lam[s] > tol:
                listed[n] = s
                toppled[s] = True
                lo[s], hi[s] = lo_r[s], hi_r[s]
                seeds[added] = graph.near[s]
                n += 1
                added += 1
        if added == 0:
            break
        rounds = project_again(h, lo, hi, tol, forest, graph, dual.work, dual.marked, rule.max_rounds, seeds[:added])
        total = total + rounds if rounds >= 0 else -1
    for k in range(n):
        toppled[listed[k]] = False
    return total


def new_work(lines):
    """The :class:`Work` of :func:`advance` for ``lines``: bands, a line buffer, time stamps, one sweep's moves.

    Then the bands of θ_stop and which bonds toppled in it (two angles).
    """
    n_slots = lines.cells.shape[0]
    n_lines = lines.line_ptr.shape[0] - 1
    band = np.empty((2, n_slots + 256))[:, :n_slots]  # lo and hi half a page further apart than along, across
    stop = np.empty((2, n_slots + 256))[:, :n_slots]
    return Work(
        lo=band[0],
        hi=band[1],
        line_buf=np.empty(n_slots),
        stamp=np.zeros(lines.n_cells, dtype=np.int64),
        visited=np.zeros(n_lines, dtype=np.int64),
        moves=np.zeros(n_lines),
        clock=np.zeros(1, dtype=np.int64),
        no_counts=np.empty(0, dtype=np.int64),
        lo_stop=stop[0],
        hi_stop=stop[1],
        toppled=np.zeros(n_slots, dtype=np.bool_),
    )


@njit(cache=True)
def advance(h, lines, steps, rule, work, dual, record):
    """Step ``h`` through every step of ``steps``, tracking each cell's extremes and keeping frames.

    ``steps`` is a ``diameter._kernel.Steps`` (phase, tilt and ω²/g of each step), ``rule`` a :class:`Rule`,
    ``work`` a :class:`Work`, ``dual`` a :class:`Dual` and ``record`` a ``rules.StepRecord``. Each step
    computes the bands and then projects ``h`` exactly (``rule.exact``, ``_kernel_dual.project``, the forest
    carried on from step to step) or relaxes it by the paper's rule along the lines. ``record.h_min`` and
    ``record.h_max`` are updated in place, ``record.frames[f]`` receives the surface after step
    ``record.frame_steps[f]`` and ``record.rounds`` the rounds (projection) or sweeps (lines) of every step;
    the projection adds each step's multipliers (the grains it moved across each bond) to ``dual.flux``.
    Returns 0, or -1 as soon as a step did not converge.
    """
    phases, alphas, w2gs = steps.phases, steps.alphas, steps.w2gs
    h_min, h_max, frames, rounds, frame_steps = (
        record.h_min,
        record.h_max,
        record.frames,
        record.rounds,
        record.frame_steps,
    )
    graph = dual.graph
    lo, hi = work.lo, work.hi
    two = rule.tan_r != rule.tan_f
    f = 0
    for k in range(phases.shape[0]):
        all_bands(lines, w2gs[k], phases[k], alphas[k], rule, lo, hi)
        if two:
            all_bands(lines, w2gs[k], phases[k], alphas[k], rule, work.lo_stop, work.hi_stop, True)
        if rule.exact and two:
            n = _project_two(h, rule, work, dual)
        elif rule.exact:
            n = project(h, lo, hi, rule.tol, dual.forest, graph, dual.work, dual.marked, rule.max_rounds)
        else:
            n = _relax_by_lines(h, lines, rule, work)
        rounds[k] = n
        if n < 0:
            return -1
        if rule.exact:
            forest = dual.forest
            for q in range(forest.count[0]):
                s = forest.members[q]
                dual.flux[s] += forest.lam[s]
        for c in graph.cells:  # cells outside the container never move
            h_min[c] = min(h_min[c], h[c])
            h_max[c] = max(h_max[c], h[c])
        if f < frame_steps.shape[0] and frame_steps[f] == k:
            frames[f] = h
            f += 1
    return 0
