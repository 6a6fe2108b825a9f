"""Numba kernels of the 2D surface automaton: the cone band of a bond and the relaxation.

The slow, obvious twin lives in ``tests/reference/automaton2d.py``; the tests
hold the two to 1e-12. Rules and choices: docs/model.md, "The 2D surface".

Grid (docs/physics.md conventions): ``h[j, i]`` is the height of the cell
centred at ``x = (i + x_off) Δ``, ``y = (j + y_off) Δ`` relative to the axis,
in units of ``g/ω²``. Cells outside the container's ``mask`` are ignored, and
the grid has a frame of such cells, so every cell in the mask has four
neighbours in the array. An x-bond ``(j, i)`` joins cells ``(j, i)`` and
``(j, i+1)``; a y-bond ``(j, i)`` joins ``(j, i)`` and ``(j+1, i)``. A bond's
step is ``h[upper end] - h[lower end]`` and its band ``[lo, hi]`` the allowed
steps.

At phase Φ the frictionless normal (Eq. 5) in the bucket's Cartesian frame is
``n_h = (sin α sin Φ - X, sin α cos Φ - Y, cos α)``; along the +x axis this is
the 1D model's diameter at phase Φ.
"""

import math

import numpy as np
from numba import njit, prange

from ._kernel1d import _relax_range


@njit(cache=True, inline="always")
def cone_band(b, n_cross, n_z, q, tan_f, cos_f2, dr, sideways):
    """``(lo, hi)``: the allowed steps of a bond by Coulomb's cone, given the cross slope ``q``.

    ``b = -n_e`` is minus the component of ``n_h`` along the bond, ``n_cross``
    its component across (``ẑ × e``), ``n_z = cos α``. The normals of slope
    ``s`` along the bond and ``q`` across lie in one plane; the cone of
    half-angle θ_f about ``n_h`` cuts it in an interval of in-plane angles
    centred on the projection of ``n_h`` (``tan β' = b C / A``) with
    half-width θ' (``cos θ' = cos θ_f / cos γ'``, γ' the angle between
    ``n_h`` and the plane). The slopes are ``C tan(β' ± θ')``, with
    ``C = sqrt(1 + q²)``, from the cosines and sines of those angles (no
    trigonometric call); an angle past ±90° is no bound (a face steeper than
    vertical does not exist). Where the plane misses the cone
    (``cos γ' < cos θ_f``), the cross slope alone is unstable: no slope along
    the bond can help, and the bond sets no bound until the crossing bonds
    have relaxed that cross slope. The same holds, by choice, where the
    plane's own up direction faces away from ``n_h`` (``u <= 0``, a cross
    slope steeper than the surface can stand under ``n_h``). There the true
    cone can still allow a half-line of slopes, but bounding the bond by it
    made the relaxation cycle (docs/model.md).

    ``sideways=False`` lets the bond feel only the part of ``n_h`` in its own
    vertical plane (the cross part carried by constraints, as in the 1D
    model): ``n_cross`` and ``q`` are then 0 and θ' = θ_f, which is Eq. 3 with
    the radial β, computed with the same arithmetic as ``_kernel1d.band_one``.
    """
    if not sideways:
        t = b / n_z
        den = 1.0 - t * tan_f
        hi = (t + tan_f) / den * dr if den > 0.0 else np.inf
        den = 1.0 + t * tan_f
        lo = (t - tan_f) / den * dr if den > 0.0 else -np.inf
        return lo, hi
    # In the plane's own axes: u along its up direction, v along -e; K = |n_h| cos θ_f, S = sqrt(ρ² - K²).
    c = math.sqrt(1.0 + q * q)
    u = (n_z - q * n_cross) / c
    n2 = b * b + n_cross * n_cross + n_z * n_z
    k2 = cos_f2 * n2
    gap = u * u + b * b - k2
    if u <= 0.0 or gap <= 0.0:
        return -np.inf, np.inf
    k = math.sqrt(k2)
    sq = math.sqrt(gap)
    # cos and sin (times ρ²) of the upper and lower in-plane angles β' ± θ'.
    cos_up, sin_up = u * k - b * sq, b * k + u * sq
    cos_lo, sin_lo = u * k + b * sq, b * k - u * sq
    hi = c * sin_up / cos_up * dr if cos_up > 0.0 else np.inf
    lo = c * sin_lo / cos_lo * dr if cos_lo > 0.0 else -np.inf
    return lo, hi


@njit(cache=True, inline="always")
def _slope_across(h, mask, j, i, dr):
    """``dh/dy`` at cell ``(j, i)``: the smaller one-sided difference, 0 at a crest or trough or between two walls.

    A minmod estimate: a cliff or a one-cell spike on one side does not make a
    steep cross slope for its neighbours; next to a wall the one side there is
    counts alone.
    """
    up = mask[j + 1, i]
    down = mask[j - 1, i]
    if up and down:
        a = h[j + 1, i] - h[j, i]
        b = h[j, i] - h[j - 1, i]
        if a * b <= 0.0:
            return 0.0
        return (a if abs(a) < abs(b) else b) / dr
    if up:
        return (h[j + 1, i] - h[j, i]) / dr
    if down:
        return (h[j, i] - h[j - 1, i]) / dr
    return 0.0


@njit(cache=True, inline="always")
def _bond_band(h, mask, j, i, x_off, y_off, dr, up_x, up_y, n_z, tan_f, cos_f2, sideways):
    """The band of the x-bond from cell ``(j, i)`` to ``(j, i+1)``.

    Columns are relaxed as the rows of the transposed grid (x and y swapped
    everywhere). That mirrors the frame, which flips the signs of both the
    cross component of ``n_h`` and the cross slope; the band depends on
    their product and squares only, so it is unchanged.
    """
    b = (i + x_off + 0.5) * dr - up_x
    if not sideways:
        return cone_band(b, 0.0, n_z, 0.0, tan_f, cos_f2, dr, False)
    n_cross = up_y - (j + y_off) * dr
    q = 0.5 * (_slope_across(h, mask, j, i, dr) + _slope_across(h, mask, j, i + 1, dr))
    return cone_band(b, n_cross, n_z, q, tan_f, cos_f2, dr, True)


@njit(cache=True)
def _relax_line(
    h,
    mask,
    line,
    start,
    stop,
    x_off,
    y_off,
    dr,
    up_x,
    up_y,
    n_z,
    tan_f,
    tan_s,
    cos_f2,
    sideways,
    tol,
    backward_code,
    max_sweeps,
    lo,
    hi,
    before,
    counts,
):
    """Check the bonds of the segment ``start … stop`` of row ``line`` and relax it if one is unstable.

    The segment's bands are computed once from the current neighbours, then
    the 1D relaxation (``_kernel1d._relax_range`` over the whole segment: the
    same topples and backward propagation) makes every bond of the segment
    stable. Returns ``(first, last)`` of the cells that moved (``first >
    last``: none), or ``(-1, -2)`` when the relaxation did not converge.
    ``counts`` adds up bonds checked and segments relaxed.
    """
    nb = stop - start
    unstable = False
    cos_s2 = 1.0 / (1.0 + tan_s * tan_s)
    for k in range(nb):
        lo[k], hi[k] = _bond_band(h, mask, line, start + k, x_off, y_off, dr, up_x, up_y, n_z, tan_f, cos_f2, sideways)
        d = h[line, start + k + 1] - h[line, start + k]
        below, above = d < lo[k] - tol, d > hi[k] + tol
        if (below or above) and tan_s < tan_f:
            # An avalanche stops at θ_stop < θ_f: the violated bound moves to the stopping cone's.
            lo_s, hi_s = _bond_band(
                h, mask, line, start + k, x_off, y_off, dr, up_x, up_y, n_z, tan_s, cos_s2, sideways
            )
            if below and lo[k] < lo_s <= hi[k]:
                lo[k] = lo_s
            if above and lo[k] <= hi_s < hi[k]:
                hi[k] = hi_s
        unstable |= below | above
    counts[0] += nb
    if not unstable:
        return 0, -1
    cells = h[line, start : stop + 1]
    before[: nb + 1] = cells
    bounds = np.empty(2, dtype=np.int64)
    bounds[0], bounds[1] = 0, nb - 1
    # The whole segment is in range, so _relax_range never computes a 1D band itself.
    sweeps = _relax_range(
        cells,
        lo,
        hi,
        bounds,
        tol,
        backward_code,
        max_sweeps,
        lo,
        1.0,
        dr,
        0.0,
        0.0,
        1.0,
        tan_f,
        0,
        np.empty(0, dtype=np.int64),
    )
    if sweeps < 0:
        return -1, -2
    counts[1] += 1
    first, last = nb + 1, -1
    for k in range(nb + 1):
        if cells[k] != before[k]:
            first = min(first, k)
            last = k
    return start + first, start + last


@njit(cache=True, parallel=True)
def _relax_colour(
    h,
    mask,
    segs,
    colour,
    dirty,
    other_dirty,
    x_off,
    y_off,
    dr,
    up_x,
    up_y,
    n_z,
    tan_f,
    tan_s,
    cos_f2,
    sideways,
    tol,
    backward_code,
    max_sweeps,
    scratch,
    counts,
):
    """Process every dirty row of one colour (parity), in parallel.

    Lines of one parity never read each other's cells (a bond's cross slope
    looks only at the lines on either side), so they relax independently and
    the result does not depend on the number of threads. A line that moved
    marks itself and its two neighbours dirty, and the crossing lines through
    its moved cells and their neighbours. Returns the number of lines that
    moved, or -1 when one did not converge.
    """
    n_lines = segs.shape[0]
    moved = np.zeros(n_lines, dtype=np.int64)
    for line in prange(n_lines):
        if line % 2 != colour or not dirty[line] or segs[line, 0] < 0:
            continue
        dirty[line] = False
        row = scratch[line]
        n_seg = segs.shape[1] // 2
        for s in range(n_seg):
            start, stop = segs[line, 2 * s], segs[line, 2 * s + 1]
            if start < 0:
                break
            if stop == start:
                continue
            nb = stop - start
            first, last = _relax_line(
                h,
                mask,
                line,
                start,
                stop,
                x_off,
                y_off,
                dr,
                up_x,
                up_y,
                n_z,
                tan_f,
                tan_s,
                cos_f2,
                sideways,
                tol,
                backward_code,
                max_sweeps,
                row[0:nb],
                row[nb : 2 * nb],
                row[2 * nb : 3 * nb + 1],
                counts[line],
            )
            if first == -1 and last == -2:
                moved[line] = -(n_lines + 1)
                break
            if first <= last:
                moved[line] += 1
                for other in range(max(first - 1, 0), min(last + 2, other_dirty.shape[0])):
                    other_dirty[other] = True
        if moved[line] > 0:
            dirty[line] = True
            if line > 0:
                dirty[line - 1] = True
            if line + 1 < n_lines:
                dirty[line + 1] = True
    total = 0
    for line in range(n_lines):
        if moved[line] < 0:
            return -1
        total += moved[line] > 0
    return total


@njit(cache=True)
def relax(
    h,
    mask,
    row_segs,
    col_segs,
    x_off,
    y_off,
    dr,
    phase,
    alpha,
    tan_f,
    tan_s,
    sideways,
    tol,
    backward_code,
    max_rounds,
    max_sweeps,
    row_scratch,
    col_scratch,
    row_counts,
    col_counts,
):
    """Relax ``h`` at one phase until every bond in the mask is stable.

    A bond is unstable outside the band of ``tan_f``; an unstable bond's
    avalanche stops at the band of ``tan_s`` (``tan_s = tan_f``: exactly
    marginal, the 1D rule).

    One round relaxes the dirty rows (even, then odd), then the dirty columns
    (even, then odd); every line starts dirty, and a round that moves nothing
    ends the step. Returns the number of rounds, or -1 if ``max_rounds``
    passed or a line did not converge.
    """
    sin_a = math.sin(alpha)
    up_x = sin_a * math.sin(phase)
    up_y = sin_a * math.cos(phase)
    n_z = math.cos(alpha)
    cos_f2 = 1.0 / (1.0 + tan_f * tan_f)
    rows_dirty = np.ones(row_segs.shape[0], dtype=np.bool_)
    cols_dirty = np.ones(col_segs.shape[0], dtype=np.bool_)
    for rnd in range(max_rounds):
        moved = 0
        for colour in range(2):
            m = _relax_colour(
                h,
                mask,
                row_segs,
                colour,
                rows_dirty,
                cols_dirty,
                x_off,
                y_off,
                dr,
                up_x,
                up_y,
                n_z,
                tan_f,
                tan_s,
                cos_f2,
                sideways,
                tol,
                backward_code,
                max_sweeps,
                row_scratch,
                row_counts,
            )
            if m < 0:
                return -1
            moved += m
        if col_segs.shape[1] > 0:
            for colour in range(2):
                m = _relax_colour(
                    h.T,
                    mask.T,
                    col_segs,
                    colour,
                    cols_dirty,
                    rows_dirty,
                    y_off,
                    x_off,
                    dr,
                    up_y,
                    up_x,
                    n_z,
                    tan_f,
                    tan_s,
                    cos_f2,
                    sideways,
                    tol,
                    backward_code,
                    max_sweeps,
                    col_scratch,
                    col_counts,
                )
                if m < 0:
                    return -1
                moved += m
        if moved == 0:
            return rnd + 1
    return -1


@njit(cache=True)
def advance(
    h,
    mask,
    row_segs,
    col_segs,
    x_off,
    y_off,
    dr,
    phases,
    alphas,
    tan_f,
    tan_s,
    sideways,
    tol,
    backward_code,
    max_rounds,
    max_sweeps,
    h_min,
    h_max,
    frame_steps,
    frames,
    rounds,
):
    """Relax ``h`` at each phase, tracking each cell's lowest and highest height and saving frames.

    ``frames[f]`` receives the surface after step ``frame_steps[f]``;
    ``rounds[step]`` the rounds that step took. Returns 0, or -1 as soon as
    a step did not converge. (It lives beside :func:`relax` because Numba's
    cache of a function is not refreshed when a function it calls, in
    another file, changes.)
    """
    row_scratch = np.empty((row_segs.shape[0], 3 * h.shape[1] + 1))
    col_scratch = np.empty((col_segs.shape[0], 3 * h.shape[0] + 1))
    row_counts = np.zeros((row_segs.shape[0], 2), dtype=np.int64)
    col_counts = np.zeros((col_segs.shape[0], 2), dtype=np.int64)
    f = 0
    for step in range(phases.shape[0]):
        r = relax(
            h,
            mask,
            row_segs,
            col_segs,
            x_off,
            y_off,
            dr,
            phases[step],
            alphas[step],
            tan_f,
            tan_s,
            sideways,
            tol,
            backward_code,
            max_rounds,
            max_sweeps,
            row_scratch,
            col_scratch,
            row_counts,
            col_counts,
        )
        rounds[step] = r
        if r < 0:
            return -1
        np.minimum(h_min, h, h_min)
        np.maximum(h_max, h, h_max)
        if f < frame_steps.shape[0] and frame_steps[f] == step:
            frames[f] = h
            f += 1
    return 0
