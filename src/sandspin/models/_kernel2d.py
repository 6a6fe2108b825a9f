"""Numba kernels of the 2D surface automaton: the cone band of a bond and the relaxation.

The slow, obvious twin lives in ``tests/reference/automaton2d.py``; the tests
hold the two to 1e-12. Rules and choices: docs/model.md, "The 2D surface".

Grid (docs/physics.md conventions): ``h[j, i]`` is the height of the cell
centred at ``x = (i + x_off) Δ``, ``y = (j + y_off) Δ`` relative to the axis,
in units of ``g/ω²``. Cells outside the container's ``mask`` are ignored, and
the grid has a frame of such cells, so every cell in the mask has all its
neighbours in the array. Bonds join a cell to the next along one of the
*directions* ``(dj, di)``: ``(0, 1)`` (x), ``(1, 0)`` (y) and, with 8
neighbours, ``(1, 1)`` and ``(1, -1)``. A *segment* is a run of consecutive
cells in the mask along one direction, held as flat indices ``j * nx + i``;
the kernel relaxes segments one at a time with the 1D rules. A bond's step is
``h[far end] - h[near end]`` and its band ``[lo, hi]`` the allowed steps.

At phase Φ the frictionless normal (Eq. 5) in the bucket's Cartesian frame is
``n_h = (sin α sin Φ - X, sin α cos Φ - Y, cos α)``; along the +x axis this is
the 1D model's diameter at phase Φ.
"""

import math

import numpy as np
from numba import njit, prange

from ._kernel1d import _relax_range, band_one


@njit(cache=True, inline="always")
def _plane(q, b, n_cross, n_z, k2):
    """``(C, u, gap)`` of the plane of normals with cross slope ``q``: it meets the cone where ``u > 0 < gap``."""
    c = math.sqrt(1.0 + q * q)
    u = (n_z - q * n_cross) / c
    return c, u, u * u + b * b - k2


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
    (``cos γ' < cos θ_f``) or faces away from ``n_h`` (``u <= 0``), the cross
    slope alone is unstable and no slope along the bond can help. The band is
    then that of a cross slope the cone allows: 9/10 of the way from the cross
    slope of ``n_h`` itself to the edge of the allowed ones (found by
    bisection). Without a bound there, the surface ran away where ``n_h`` is
    steep (docs/model.md).

    ``sideways=False`` lets the bond feel only the part of ``n_h`` in its own
    vertical plane (the cross part carried by constraints, as in the 1D
    model): ``n_cross`` and ``q`` are then 0 and θ' = θ_f, which is Eq. 3 with
    the radial β, computed with the same arithmetic as ``_kernel1d.band_one``.
    """
    if not sideways:
        # Eq. 3 with the radial β: the 1D kernel's own band, x = b, t = b / cos α.
        return band_one(b, 1.0, dr, 0.0, 0.0, n_z, tan_f, 0)
    # In the plane's own axes: u along its up direction, v along -e; K = |n_h| cos θ_f, S = sqrt(ρ² - K²).
    k2 = cos_f2 * (b * b + n_cross * n_cross + n_z * n_z)
    c, u, gap = _plane(q, b, n_cross, n_z, k2)
    if u <= 0.0 or gap <= 0.0:
        # The cross slope alone is unstable: take the band at a cross slope the cone allows, between
        # n_h's own (q*) and q, 9/10 of the way to the edge found by bisection.
        q_star = -n_cross / n_z
        good, bad = q_star, q
        for _ in range(40):
            mid = 0.5 * (good + bad)
            _, um, gm = _plane(mid, b, n_cross, n_z, k2)
            if um > 0.0 and gm > 0.0:
                good = mid
            else:
                bad = mid
        c, u, gap = _plane(q_star + 0.9 * (good - q_star), b, n_cross, n_z, k2)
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
def _slope_across(h, mask, c, off, length):
    """The slope of the flat ``h`` at cell ``c`` towards ``c + off``: minmod of the one-sided differences.

    The smaller one-sided difference, 0 at a crest or trough; next to a wall
    the one side there counts alone, and between two walls the slope is 0.
    A cliff or a one-cell spike on one side thus does not make a steep cross
    slope for its neighbours.
    """
    up = mask[c + off]
    down = mask[c - off]
    if up and down:
        a = h[c + off] - h[c]
        b = h[c] - h[c - off]
        if a * b <= 0.0:
            return 0.0
        return (a if abs(a) < abs(b) else b) / length
    if up:
        return (h[c + off] - h[c]) / length
    if down:
        return (h[c] - h[c - off]) / length
    return 0.0


@njit(cache=True, inline="always")
def _bond_band(h, mask, nx, c, dj, di, x_off, y_off, dr, up_x, up_y, n_z, tan_f, cos_f2, sideways):
    """The band of the bond from flat cell ``c`` to ``c + dj * nx + di``.

    The bond's direction is ``e = (di, dj)/|.|`` and its cross direction
    ``p = ẑ × e``; the cross slope is the mean of the two ends' slopes along
    ``p`` (:func:`_slope_across`), and the band's steps are slopes times the
    bond's length.
    """
    j, i = c // nx, c % nx
    norm = math.sqrt(di * di + dj * dj)
    e_x, e_y = di / norm, dj / norm
    length = norm * dr
    b = ((i + x_off + 0.5 * di) * dr * e_x + (j + y_off + 0.5 * dj) * dr * e_y) - (up_x * e_x + up_y * e_y)
    if not sideways:
        return cone_band(b, 0.0, n_z, 0.0, tan_f, cos_f2, length, False)
    # p = (-e_y, e_x): one cell along p is dj columns back and di rows up.
    n_cross = (up_y * e_x - up_x * e_y) - ((j + y_off + 0.5 * dj) * dr * e_x - (i + x_off + 0.5 * di) * dr * e_y)
    off = di * nx - dj
    far = c + dj * nx + di
    q = 0.5 * (_slope_across(h, mask, c, off, length) + _slope_across(h, mask, far, off, length))
    return cone_band(b, n_cross, n_z, q, tan_f, cos_f2, length, True)


@njit(cache=True)
def _relax_segment(
    h,
    mask,
    nx,
    cells,
    dj,
    di,
    x_off,
    y_off,
    dr,
    up_x,
    up_y,
    n_z,
    tan_f,
    tan_s,
    sideways,
    tol,
    backward_code,
    max_sweeps,
    buf,
    lo,
    hi,
    before,
    stamp,
    now,
):
    """Check the bonds of one segment and relax it if one is unstable.

    The bands are computed once from the current neighbours. A bond outside
    the band of ``tan_f`` is unstable, and its violated bound moves to the
    stopping band's (``tan_s``) where that lies inside. Then the 1D relaxation
    (``_kernel1d._relax_range`` over the whole segment: the same topples and
    backward propagation) brings every bond into its band. The cells that
    moved get ``stamp = now``. Returns 1 if a cell moved, 0 if none did, -1
    if the relaxation did not converge.
    """
    n = cells.shape[0]
    nb = n - 1
    cos_f2 = 1.0 / (1.0 + tan_f * tan_f)
    cos_s2 = 1.0 / (1.0 + tan_s * tan_s)
    unstable = False
    for k in range(n):
        buf[k] = h[cells[k]]
    for k in range(nb):
        lo[k], hi[k] = _bond_band(
            h, mask, nx, cells[k], dj, di, x_off, y_off, dr, up_x, up_y, n_z, tan_f, cos_f2, sideways
        )
        d = buf[k + 1] - buf[k]
        below, above = d < lo[k] - tol, d > hi[k] + tol
        if (below or above) and tan_s < tan_f:
            # An avalanche stops at θ_stop < θ_f: the violated bound moves to the stopping cone's.
            lo_s, hi_s = _bond_band(
                h, mask, nx, cells[k], dj, di, x_off, y_off, dr, up_x, up_y, n_z, tan_s, cos_s2, sideways
            )
            if below and lo[k] < lo_s <= hi[k]:
                lo[k] = lo_s
            if above and lo[k] <= hi_s < hi[k]:
                hi[k] = hi_s
        unstable |= below | above
    if not unstable:
        return 0
    before[:n] = buf[:n]
    bounds = np.empty(2, dtype=np.int64)
    bounds[0], bounds[1] = 0, nb - 1
    # The whole segment is in range, so _relax_range never computes a 1D band itself.
    sweeps = _relax_range(
        buf[:n],
        lo[:nb],
        hi[:nb],
        bounds,
        tol,
        backward_code,
        max_sweeps,
        lo[:nb],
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
        return -1
    moved = 0
    for k in range(n):
        if buf[k] != before[k]:
            h[cells[k]] = buf[k]
            stamp[cells[k]] = now
            moved = 1
    return moved


@njit(cache=True, parallel=True)
def _relax_group(
    h,
    mask,
    nx,
    seg_ptr,
    seg_cells,
    group,
    dj,
    di,
    x_off,
    y_off,
    dr,
    up_x,
    up_y,
    n_z,
    tan_f,
    tan_s,
    sideways,
    tol,
    backward_code,
    max_sweeps,
    stamp,
    done,
    now,
    scratch,
):
    """Relax, in parallel, the segments ``group`` of one direction that may have become unstable.

    The segments of a group never read each other's cells (a bond's cross
    slope looks only one cell to either side), so they relax independently
    and the result does not depend on the number of threads. A segment is
    looked at only if a cell of it, or a cell beside it, changed (``stamp``)
    since it was last looked at (``done``). Returns the number of segments
    that moved, or -1 if one did not converge.
    """
    moved = np.zeros(group.shape[0], dtype=np.int64)
    off = di * nx - dj
    for g in prange(group.shape[0]):
        s = group[g]
        cells = seg_cells[seg_ptr[s] : seg_ptr[s + 1]]
        latest = -1
        for c in cells:
            latest = max(latest, stamp[c])
            if mask[c + off]:
                latest = max(latest, stamp[c + off])
            if mask[c - off]:
                latest = max(latest, stamp[c - off])
        if latest < done[s]:
            continue
        done[s] = now
        row = scratch[g]
        n = cells.shape[0]
        m = _relax_segment(
            h,
            mask,
            nx,
            cells,
            dj,
            di,
            x_off,
            y_off,
            dr,
            up_x,
            up_y,
            n_z,
            tan_f,
            tan_s,
            sideways,
            tol,
            backward_code,
            max_sweeps,
            row[:n],
            row[n : 2 * n],
            row[2 * n : 3 * n],
            row[3 * n : 4 * n],
            stamp,
            now,
        )
        moved[g] = m
    total = 0
    for g in range(group.shape[0]):
        if moved[g] < 0:
            return -1
        total += moved[g]
    return total


@njit(cache=True)
def relax(
    h,
    mask,
    nx,
    directions,
    seg_ptr,
    seg_cells,
    groups,
    group_ptr,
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
    stamp,
    done,
    scratch,
):
    """Relax the flat ``h`` at one phase until no bond in the mask moves.

    A bond is unstable outside the band of ``tan_f``; an unstable bond's
    avalanche stops at the band of ``tan_s`` (``tan_s = tan_f``: exactly
    marginal, the 1D rule). One round relaxes, direction by direction, the
    two groups (colours) of segments of each direction; every segment starts
    the step unseen, and a round that moves nothing ends the step. Returns the
    number of rounds, or -1 if ``max_rounds`` passed or a segment did not
    converge.
    """
    sin_a = math.sin(alpha)
    up_x = sin_a * math.sin(phase)
    up_y = sin_a * math.cos(phase)
    n_z = math.cos(alpha)
    stamp[:] = 0
    done[:] = 0
    now = 1
    for rnd in range(max_rounds):
        moved = 0
        for g in range(group_ptr.shape[0] - 1):
            dj, di = directions[g // 2, 0], directions[g // 2, 1]
            m = _relax_group(
                h,
                mask,
                nx,
                seg_ptr,
                seg_cells,
                groups[group_ptr[g] : group_ptr[g + 1]],
                dj,
                di,
                x_off,
                y_off,
                dr,
                up_x,
                up_y,
                n_z,
                tan_f,
                tan_s,
                sideways,
                tol,
                backward_code,
                max_sweeps,
                stamp,
                done,
                now,
                scratch,
            )
            now += 1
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
    nx,
    directions,
    seg_ptr,
    seg_cells,
    groups,
    group_ptr,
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
    """Relax the flat ``h`` at each phase, tracking each cell's lowest and highest height and saving frames.

    ``frames[f]`` receives the surface after step ``frame_steps[f]``;
    ``rounds[step]`` the rounds that step took. Returns 0, or -1 as soon as
    a step did not converge. (It lives beside :func:`relax` because Numba's
    cache of a function is not refreshed when a function it calls, in
    another file, changes.)
    """
    longest = 1
    for s in range(seg_ptr.shape[0] - 1):
        longest = max(longest, seg_ptr[s + 1] - seg_ptr[s])
    widest = 1
    for g in range(group_ptr.shape[0] - 1):
        widest = max(widest, group_ptr[g + 1] - group_ptr[g])
    scratch = np.empty((widest, 4 * longest))
    stamp = np.zeros(h.shape[0], dtype=np.int64)
    done = np.zeros(seg_ptr.shape[0] - 1, dtype=np.int64)
    f = 0
    for step in range(phases.shape[0]):
        r = relax(
            h,
            mask,
            nx,
            directions,
            seg_ptr,
            seg_cells,
            groups,
            group_ptr,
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
            stamp,
            done,
            scratch,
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
