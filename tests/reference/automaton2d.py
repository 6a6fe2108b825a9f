"""The 2D surface automaton written out plainly, in pure Python.

Two references for ``sandspin.models.surface.bondclip._kernel``:

- :func:`cone_band_by_search` finds the allowed steps of a bond by testing
  surface normals against Coulomb's cone directly (angle between the normal
  and ``n_h`` at most θ_f), by bisection, with no formula of the kernel.
- :func:`relax` and :func:`run` follow the kernel's rules with none of its
  shortcuts: every run of cells is checked in every round, direction by
  direction and colour by colour; the band uses the same arithmetic as the
  kernel, since a threshold automaton turns one-ulp differences into
  different avalanches (see ``reference/automaton1d.band_by_addition``).
"""

import math

from reference.automaton1d import relax_with_bands


def _angle_to(normal, n):
    dot = sum(a * b for a, b in zip(normal, n, strict=True))
    return math.acos(max(-1.0, min(1.0, dot / math.hypot(*normal) / math.hypot(*n))))


def cone_band_by_search(n_e, n_cross, n_z, q, theta_f, s_max=1e6):
    """``(lo, hi)`` slopes ``s`` along a bond with ``angle((-s, -q, 1), n_h) <= theta_f`` (radians).

    ``n_h = (n_e, n_cross, n_z)`` in the bond's frame (along, across, up).
    A bound beyond ``s_max`` is reported as ±inf; no stable slope at all
    gives ``(-inf, inf)`` (the kernel's "no bound" for that case).
    """
    n = (n_e, n_cross, n_z)

    def stable(s):
        return _angle_to((-s, -q, 1.0), n) <= theta_f

    # The slope nearest to n_h in the plane of these normals: minimise the angle by golden section.
    a, b = -s_max, s_max
    for _ in range(400):
        m1, m2 = a + 0.382 * (b - a), a + 0.618 * (b - a)
        if _angle_to((-m1, -q, 1.0), n) < _angle_to((-m2, -q, 1.0), n):
            b = m2
        else:
            a = m1
    best = 0.5 * (a + b)
    if not stable(best):
        return -math.inf, math.inf

    def edge(inside, outside):
        if stable(outside):
            return math.inf if outside > 0 else -math.inf
        for _ in range(200):
            mid = 0.5 * (inside + outside)
            inside, outside = (mid, outside) if stable(mid) else (inside, mid)
        return 0.5 * (inside + outside)

    return edge(best, -s_max), edge(best, s_max)


def cone_band(b, n_cross, n_z, q, tan_f, dr, sideways=True):
    """The kernel's band in plain Python, with the kernel's arithmetic (``_kernel2d.cone_band``)."""
    if not sideways:
        t = b / n_z
        hi = (t + tan_f) / (1.0 - t * tan_f) * dr if 1.0 - t * tan_f > 0.0 else math.inf
        lo = (t - tan_f) / (1.0 + t * tan_f) * dr if 1.0 + t * tan_f > 0.0 else -math.inf
        return lo, hi
    cos_f2 = 1.0 / (1.0 + tan_f * tan_f)
    k2 = cos_f2 * (b * b + n_cross * n_cross + n_z * n_z)

    def plane(q):
        c = math.sqrt(1.0 + q * q)
        u = (n_z - q * n_cross) / c
        return c, u, u * u + b * b - k2

    c, u, gap = plane(q)
    if u <= 0.0 or gap <= 0.0:
        # The cross slope alone is unstable: the band at 9/10 of the way from n_h's own cross slope
        # to the edge of those the cone allows (bisection, as the kernel).
        good, bad = -n_cross / n_z, q
        for _ in range(40):
            mid = 0.5 * (good + bad)
            _, um, gm = plane(mid)
            good, bad = (mid, bad) if um > 0.0 and gm > 0.0 else (good, mid)
        q_star = -n_cross / n_z
        q = q_star + 0.9 * (good - q_star)
        c, u, gap = plane(q)
        if u <= 0.0 or gap <= 0.0:
            return -math.inf, math.inf
    k, sq = math.sqrt(k2), math.sqrt(gap)
    cos_up, sin_up = u * k - b * sq, b * k + u * sq
    cos_lo, sin_lo = u * k + b * sq, b * k - u * sq
    hi = c * sin_up / cos_up * dr if cos_up > 0.0 else math.inf
    lo = c * sin_lo / cos_lo * dr if cos_lo > 0.0 else -math.inf
    return lo, hi


def slope_across(h, mask, j, i, pj, pi, length):
    """The slope at cell ``(j, i)`` towards ``(j + pj, i + pi)``: minmod of the one-sided differences."""
    up, down = mask[j + pj][i + pi], mask[j - pj][i - pi]
    if up and down:
        a, b = h[j + pj][i + pi] - h[j][i], h[j][i] - h[j - pj][i - pi]
        return 0.0 if a * b <= 0.0 else (a if abs(a) < abs(b) else b) / length
    if up:
        return (h[j + pj][i + pi] - h[j][i]) / length
    if down:
        return (h[j][i] - h[j - pj][i - pi]) / length
    return 0.0


def bond_band(h, mask, j, i, dj, di, x_off, y_off, dr, up_x, up_y, n_z, tan, sideways, w2g=1.0):
    """The band of the bond from ``(j, i)`` to ``(j + dj, i + di)``, with the kernel's arithmetic.

    Its midpoint enters the load times ``w2g`` (ω²/g), as a dimensionless position.
    """
    norm = math.sqrt(di * di + dj * dj)
    e_x, e_y = di / norm, dj / norm
    length = norm * dr
    x_mid, y_mid = (i + x_off + 0.5 * di) * dr * w2g, (j + y_off + 0.5 * dj) * dr * w2g
    b = (x_mid * e_x + y_mid * e_y) - (up_x * e_x + up_y * e_y)
    if not sideways:
        return cone_band(b, 0.0, n_z, 0.0, tan, length, sideways=False)
    n_cross = (up_y * e_x - up_x * e_y) - (y_mid * e_x - x_mid * e_y)
    # The cross direction ẑ × e, one cell: di rows up and dj columns back.
    q = 0.5 * (slope_across(h, mask, j, i, di, -dj, length) + slope_across(h, mask, j + dj, i + di, di, -dj, length))
    return cone_band(b, n_cross, n_z, q, tan, length)


def _runs(mask, dj, di):
    """Every run of two or more cells in the mask along ``(dj, di)``, as lists of ``(j, i)``."""
    runs = []
    for j in range(len(mask)):
        for i in range(len(mask[0])):
            if not mask[j][i] or mask[j - dj][i - di]:
                continue
            run, (y, x) = [], (j, i)
            while mask[y][x]:
                run.append((y, x))
                y, x = y + dj, x + di
            if len(run) > 1:
                runs.append(run)
    return runs


def _line_group(direction, cell):
    """0 or 1: the half of the lines of ``direction`` relaxed first or second in a round.

    Derived from the rule, not from the kernel: a bond's cross slope reads the cells one step across its line
    (for a row, the rows above and below; for a diagonal, the cells one step along the other diagonal). Number
    the lines by where they cross that step, ``k``: rows by ``j``, columns by ``i``, the diagonal ``(1, 1)`` by
    ``i - j`` and ``(1, -1)`` by ``i + j``. A step across moves ``k`` by 1 for rows and columns and by 2 for
    diagonals, so lines ``step`` apart read each other and go to the other half: the half is ``k // step``
    modulo 2.
    """
    j, i = cell
    k, step = {(0, 1): (j, 1), (1, 0): (i, 1), (1, 1): (i - j, 2), (1, -1): (i + j, 2)}[direction]
    return (k // step) % 2


def _relax_runs(h, mask, runs, dj, di, x_off, y_off, dr, up, n_z, tan_f, tan_s, sideways, tol, backward, w2g):
    """Relax each run in turn; True if a cell moved.

    A bond outside the band of ``tan_f`` is unstable; its violated bound is
    replaced by the stopping band's (``tan_s``), where that lies inside.
    """
    moved = False
    for run in runs:
        cells = [h[j][i] for j, i in run]
        los, his, unstable = [], [], False
        for k, (j, i) in enumerate(run[:-1]):
            lo, hi = bond_band(h, mask, j, i, dj, di, x_off, y_off, dr, *up, n_z, tan_f, sideways, w2g)
            d = cells[k + 1] - cells[k]
            below, above = d < lo - tol, d > hi + tol
            if (below or above) and tan_s < tan_f:
                lo_s, hi_s = bond_band(h, mask, j, i, dj, di, x_off, y_off, dr, *up, n_z, tan_s, sideways, w2g)
                lo, hi = (lo_s if below and lo < lo_s <= hi else lo), (hi_s if above and lo <= hi_s < hi else hi)
            unstable |= below or above
            los.append(lo)
            his.append(hi)
        if not unstable:
            continue
        relax_with_bands(cells, los, his, backward, tol)
        for (j, i), value in zip(run, cells, strict=True):
            if value != h[j][i]:
                moved = True
                h[j][i] = value
    return moved


def relax(
    h,
    mask,
    x_off,
    y_off,
    dr,
    phase,
    alpha,
    theta_f,
    theta_stop=None,
    neighbours=4,
    sideways=True,
    backward="front",
    tol=1e-12,
    max_rounds=100_000,
    w2g=1.0,
):
    """Relax the nested list ``h`` in place at one phase; returns the number of rounds.

    Angles in radians; avalanches stop at ``theta_stop`` (default: ``theta_f``,
    exactly marginal); positions times ``w2g`` (ω²/g) are the dimensionless
    ones. Each round takes the directions x, y (and, with 8 neighbours, the
    two diagonals) in turn, and for each the runs of colour 0, then of
    colour 1.
    """
    sin_a = math.sin(alpha)
    up, n_z = (sin_a * math.sin(phase), sin_a * math.cos(phase)), math.cos(alpha)
    tan_f = math.tan(theta_f)
    tan_s = tan_f if theta_stop is None else math.tan(theta_stop)
    directions = [(0, 1), (1, 0)] + ([(1, 1), (1, -1)] if neighbours == 8 else [])
    for rnd in range(max_rounds):
        moved = False
        for dj, di in directions:
            runs = _runs(mask, dj, di)
            for colour in (0, 1):
                mine = [r for r in runs if _line_group((dj, di), r[0]) == colour]
                moved |= _relax_runs(
                    h, mask, mine, dj, di, x_off, y_off, dr, up, n_z, tan_f, tan_s, sideways, tol, backward, w2g
                )
        if not moved:
            return rnd + 1
    raise RuntimeError("no convergence")


def run(h, mask, x_off, y_off, dr, phases, alpha, theta_f, w2gs=None, **options):
    """Relax ``h`` at each phase (and ``w2gs[k]``, ω²/g, default 1); returns the surface after every step."""
    out = []
    for k, phase in enumerate(phases):
        w2g = 1.0 if w2gs is None else float(w2gs[k])
        relax(h, mask, x_off, y_off, dr, phase, alpha, theta_f, w2g=w2g, **options)
        out.append([list(row) for row in h])
    return out
