"""The 2D surface automaton written out plainly, in pure Python.

Two references for ``sandspin.models._kernel2d``:

- :func:`cone_band_by_search` finds the allowed steps of a bond by testing
  surface normals against Coulomb's cone directly (angle between the normal
  and ``n_h`` at most θ_f), by bisection, with no formula of the kernel.
- :func:`relax` and :func:`run` follow the kernel's rules with none of its
  shortcuts: every row and every column is checked in every round, in the
  order even rows, odd rows, even columns, odd columns; the band uses the
  same arithmetic as the kernel, since a threshold automaton turns one-ulp
  differences into different avalanches (see ``automaton1d.band_by_addition``).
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
    c = math.sqrt(1.0 + q * q)
    u = (n_z - q * n_cross) / c
    k2 = cos_f2 * (b * b + n_cross * n_cross + n_z * n_z)
    gap = u * u + b * b - k2
    if u <= 0.0 or gap <= 0.0:
        return -math.inf, math.inf
    k, sq = math.sqrt(k2), math.sqrt(gap)
    cos_up, sin_up = u * k - b * sq, b * k + u * sq
    cos_lo, sin_lo = u * k + b * sq, b * k - u * sq
    hi = c * sin_up / cos_up * dr if cos_up > 0.0 else math.inf
    lo = c * sin_lo / cos_lo * dr if cos_lo > 0.0 else -math.inf
    return lo, hi


def slope_across(h, mask, j, i, dr):
    """``dh/dy`` at cell ``(j, i)``: minmod of the two one-sided differences, one-sided at a wall."""
    up, down = mask[j + 1][i], mask[j - 1][i]
    if up and down:
        a, b = h[j + 1][i] - h[j][i], h[j][i] - h[j - 1][i]
        return 0.0 if a * b <= 0.0 else (a if abs(a) < abs(b) else b) / dr
    if up:
        return (h[j + 1][i] - h[j][i]) / dr
    if down:
        return (h[j][i] - h[j - 1][i]) / dr
    return 0.0


def _transpose(rows):
    return [list(col) for col in zip(*rows, strict=True)]


def _bond_band(h, mask, j, k, x_off, y_off, dr, up_x, up_y, n_z, tan, sideways):
    b = (k + x_off + 0.5) * dr - up_x
    if not sideways:
        return cone_band(b, 0.0, n_z, 0.0, tan, dr, sideways=False)
    q = 0.5 * (slope_across(h, mask, j, k, dr) + slope_across(h, mask, j, k + 1, dr))
    return cone_band(b, up_y - (j + y_off) * dr, n_z, q, tan, dr)


def _relax_rows(h, mask, x_off, y_off, dr, up_x, up_y, n_z, tan_f, tan_s, sideways, tol, backward, parity):
    """Relax every run of cells in the rows of one parity; True if a cell moved.

    A bond outside the band of ``tan_f`` is unstable; its violated bound is
    replaced by the stopping band's (``tan_s``), where that lies inside.
    """
    moved = False
    for j in range(parity, len(h), 2):
        i = 0
        while i < len(h[j]):
            if not mask[j][i]:
                i += 1
                continue
            start = i
            while i + 1 < len(h[j]) and mask[j][i + 1]:
                i += 1
            stop = i
            i += 1
            cells = h[j][start : stop + 1]
            los, his, unstable = [], [], False
            for k in range(start, stop):
                lo, hi = _bond_band(h, mask, j, k, x_off, y_off, dr, up_x, up_y, n_z, tan_f, sideways)
                d = cells[k + 1 - start] - cells[k - start]
                below, above = d < lo - tol, d > hi + tol
                if (below or above) and tan_s < tan_f:
                    lo_s, hi_s = _bond_band(h, mask, j, k, x_off, y_off, dr, up_x, up_y, n_z, tan_s, sideways)
                    lo, hi = (lo_s if below and lo < lo_s <= hi else lo), (hi_s if above and lo <= hi_s < hi else hi)
                unstable |= below or above
                los.append(lo)
                his.append(hi)
            if not unstable:
                continue
            relax_with_bands(cells, los, his, backward, tol)
            if cells != h[j][start : stop + 1]:
                moved = True
                h[j][start : stop + 1] = cells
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
    sideways=True,
    backward="front",
    tol=1e-12,
    max_rounds=100_000,
):
    """Relax the nested list ``h`` in place at one phase; returns the number of rounds.

    Angles in radians; avalanches stop at ``theta_stop`` (default: ``theta_f``, exactly marginal).
    """
    sin_a = math.sin(alpha)
    up_x, up_y, n_z = sin_a * math.sin(phase), sin_a * math.cos(phase), math.cos(alpha)
    tan_f = math.tan(theta_f)
    tan_s = tan_f if theta_stop is None else math.tan(theta_stop)
    for rnd in range(max_rounds):
        moved = False
        for parity in (0, 1):
            moved |= _relax_rows(
                h, mask, x_off, y_off, dr, up_x, up_y, n_z, tan_f, tan_s, sideways, tol, backward, parity
            )
        ht, mt = _transpose(h), _transpose(mask)
        for parity in (0, 1):
            moved |= _relax_rows(
                ht, mt, y_off, x_off, dr, up_y, up_x, n_z, tan_f, tan_s, sideways, tol, backward, parity
            )
        h[:] = _transpose(ht)
        if not moved:
            return rnd + 1
    raise RuntimeError("no convergence")


def run(h, mask, x_off, y_off, dr, phases, alpha, theta_f, **options):
    """Relax ``h`` at each phase; returns the surface after every step."""
    out = []
    for phase in phases:
        relax(h, mask, x_off, y_off, dr, phase, alpha, theta_f, **options)
        out.append([list(row) for row in h])
    return out
