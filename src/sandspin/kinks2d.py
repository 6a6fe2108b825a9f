"""The kinks of the 2D surface: the fluid-like region around the axis, its border, a fitted circle; and the
circles of slope break a change leaves frozen in the solid-like region outside it.

Examples
--------
>>> import numpy as np
>>> x = y = np.arange(-40, 41) * 0.05
>>> X, Y = np.meshgrid(x, y)
>>> mask = np.hypot(X, Y) <= 1.95
>>> height_range = np.where(np.hypot(X, Y) < 1.0, 0.3, 0.0)
>>> kink = find_kink(height_range, mask, x, y)
>>> round(kink.radius, 2), kink.centre_offset < 0.05, kink.residual < 0.05
(1.0, True, True)
"""

from dataclasses import dataclass

import numpy as np
from scipy import ndimage, optimize

from .kinks import ANGLE_REACH, KINK_ANGLE_THRESHOLD, angle_breaks, angle_jumps, fluid_between, solid_start


def axis_region(fluid, x, y, mask=None):
    """The connected fluid-like region (4-neighbour) that holds the container's cell nearest the axis, holes filled.

    Empty when that cell is solid-like. With the axis on a wall, that cell is
    the one beside it.
    """
    dist = np.hypot(*np.meshgrid(x, y))
    if mask is not None:
        dist = np.where(mask, dist, np.inf)
    j0, i0 = np.unravel_index(int(np.argmin(dist)), dist.shape)
    labels, _ = ndimage.label(fluid)
    if labels[j0, i0] == 0:
        return np.zeros_like(fluid)
    return ndimage.binary_fill_holes(labels == labels[j0, i0])


def border_points(region, mask, x, y):
    """Midpoints of the cell edges between ``region`` and solid cells of the container, shape ``(n, 2)``.

    Edges against the wall are not border: the kink is where fluid meets solid sand.
    """
    dx = x[1] - x[0]
    region_p, mask_p = np.pad(region, 1), np.pad(mask, 1)  # beyond the array is outside the container
    points = []
    for dj, di in ((0, 1), (0, -1), (1, 0), (-1, 0)):
        beyond = np.roll(region_p, (-dj, -di), (0, 1))[1:-1, 1:-1]
        inside = np.roll(mask_p, (-dj, -di), (0, 1))[1:-1, 1:-1]
        jj, ii = np.nonzero(region & ~beyond & inside)
        points.append(np.column_stack((x[ii] + 0.5 * di * dx, y[jj] + 0.5 * dj * dx)))
    return np.concatenate(points)


@dataclass(frozen=True)
class KinkCircle:
    """A circle fitted to the kink: centre ``(x0, y0)`` from the axis, ``radius``, relative rms ``residual``."""

    x0: float
    y0: float
    radius: float
    residual: float
    n_points: int

    @property
    def centre_offset(self):
        """Distance of the fitted centre from the axis."""
        return float(np.hypot(self.x0, self.y0))


def fit_circle(points):
    """Least-squares circle through ``points`` (geometric distance, started from the algebraic fit)."""
    p = np.asarray(points, dtype=float)
    a = np.column_stack((2 * p, np.ones(len(p))))
    cx, cy, c = np.linalg.lstsq(a, (p**2).sum(axis=1), rcond=None)[0]
    start = (cx, cy, np.sqrt(c + cx**2 + cy**2))
    fit = optimize.least_squares(lambda v: np.hypot(p[:, 0] - v[0], p[:, 1] - v[1]) - v[2], start)
    x0, y0, r = fit.x
    rms = float(np.sqrt(np.mean(fit.fun**2)))
    return KinkCircle(float(x0), float(y0), float(r), rms / float(r), len(p))


def region_kink(region, mask, x, y):
    """The circle fitted to the border of the fluid-like ``region`` around the axis, or ``None``.

    ``None`` when the region is empty (the axis is solid-like: no kink) or has
    no border with solid sand (it fills the container).
    """
    if not region.any():
        return None
    points = border_points(region, mask, x, y)
    return fit_circle(points) if len(points) >= 3 else None


def find_kink(height_range, mask, x, y, threshold=0.01):
    """The kink circle of a surface from its height range over one rotation, or ``None`` (:func:`region_kink`)."""
    fluid = fluid_between(np.zeros_like(height_range), height_range, threshold, mask)
    return region_kink(axis_region(fluid, x, y, mask), mask, x, y)


def persistent_region(regions, x, y, mask):
    """The cells fluid-like in every one of ``regions`` (one boolean map per rotation), around the axis.

    Examples
    --------
    >>> x = y = np.arange(-3, 4) * 1.0
    >>> r = np.hypot(*np.meshgrid(x, y))
    >>> region = persistent_region([r <= 2, r <= 1], x, y, r <= 3)
    >>> int(region.sum())
    5
    """
    every = np.logical_and.reduce(np.asarray(regions, dtype=bool), axis=0)
    return axis_region(every, x, y, mask)


#: Rays from the axis along which :func:`frozen_circles` reads the surface.
FROZEN_RAYS = 72

#: The share of the rays long enough to reach a radius on which a break must be seen there to be a circle.
FROZEN_SHARE = 0.5


def ray_profiles(h, mask, x, y, n_rays=FROZEN_RAYS):
    """The surface along ``n_rays`` rays from the axis, read every grid spacing by bilinear interpolation.

    Returns ``(r, profiles)``: the radii ``r`` (0, Δ, 2Δ, …) and one profile per ray (its azimuth
    ``2π k / n_rays``, from +x towards +y), from where the ray enters the container (nan before: an axis on a
    wall) to where it leaves it, read only where all four cells around the point are in the container (a wall's
    missing neighbours would read as a slope). A ray that never enters it is empty.

    Examples
    --------
    >>> x = y = np.arange(-10, 11) * 0.1
    >>> X, Y = np.meshgrid(x, y)
    >>> r, profiles = ray_profiles(np.hypot(X, Y), np.hypot(X, Y) <= 0.95, x, y, n_rays=4)
    >>> [len(p) for p in profiles], np.allclose(profiles[1], r[: len(profiles[1])])
    ([10, 10, 10, 10], True)
    """
    spacing = float(x[1] - x[0])
    reach = int(np.hypot(np.abs(x).max(), np.abs(y).max()) / spacing) + 1
    r = np.arange(reach) * spacing
    phi = 2.0 * np.pi * np.arange(n_rays) / n_rays
    cols = (np.outer(np.cos(phi), r) - x[0]) / spacing  # index coordinates of every point, (rays, radii)
    rows = (np.outer(np.sin(phi), r) - y[0]) / spacing
    points = np.stack((rows.ravel(), cols.ravel()))
    inside = ndimage.map_coordinates(mask.astype(float), points, order=1, cval=0.0).reshape(rows.shape)
    heights = ndimage.map_coordinates(np.where(mask, h, 0.0), points, order=1, cval=0.0).reshape(rows.shape)
    profiles = []
    for k in range(n_rays):
        valid = inside[k] >= 1.0 - 1e-9
        first = int(np.argmax(valid)) if valid.any() else reach  # never in: an empty profile
        out = np.nonzero(~valid[first:])[0]
        end = first + out[0] if out.size else reach
        profiles.append(np.concatenate((np.full(first, np.nan), heights[k, first:end])) if end > first else r[:0])
    return r, profiles


@dataclass(frozen=True)
class FrozenCircle:
    """A circle of slope break in the solid-like region: its ``radius`` from the axis, the median change of the
    outward surface angle across it (``jump_deg``) and the ``share`` of the rays that reach it on which it is seen."""

    radius: float
    jump_deg: float
    share: float


def frozen_circles(
    h, mask, x, y, border, threshold=KINK_ANGLE_THRESHOLD, reach=ANGLE_REACH, n_rays=FROZEN_RAYS, min_share=FROZEN_SHARE
):
    """The circles of slope break, centred on the axis, in the solid-like region outside ``border``.

    The 2D twin of the diameter's frozen kinks (:func:`sandspin.kinks.find_kinks`): along each ray of
    :func:`ray_profiles` the outward surface angle's breaks beyond ``2 reach`` grid spacings outside the live
    ``border`` (0: none) are found as on the diameter (:func:`~sandspin.kinks.angle_jumps`,
    :func:`~sandspin.kinks.angle_breaks`, ``threshold`` degrees). A circle is a radius at which breaks of one
    sign lie within two grid spacings (each break is placed to one) on at least ``min_share`` of the rays that
    reach that far; the most widely seen is taken first, and its breaks are not counted again. A slope break
    that only some rays cross (a facet, a corner of the container) is no circle. ``border`` nan (the fluid region
    reaches the wall) leaves no solid region: no circles. Outermost first.

    Examples
    --------
    >>> x = y = np.arange(-40, 41) * 0.05
    >>> r = np.hypot(*np.meshgrid(x, y))
    >>> h = 0.2 * r + 0.8 * np.maximum(r - 1.2, 0.0)   # a cone whose slope steepens at r = 1.2
    >>> [(round(c.radius, 2), round(c.jump_deg), c.share) for c in frozen_circles(h, r <= 1.95, x, y, 0.5)]
    [(1.2, 34, 1.0)]
    """
    if not np.isfinite(border):
        return []
    r, profiles = ray_profiles(h, mask, x, y, n_rays)
    spacing = float(r[1])
    start = solid_start(border, spacing, reach)
    breaks = [_closed_breaks(r[: len(p)], p, threshold, start, reach) for p in profiles]
    lengths = np.array([len(p) for p in profiles])
    circles = []
    while True:
        best = None
        for site, jump in {b for ray in breaks for b in ray}:
            matched = [(k, b) for k, ray in enumerate(breaks) for b in ray if _same_circle(b, site, jump)]
            rays = {k for k, _ in matched}
            reaching = int(np.sum(lengths > site + reach))
            share = len(rays) / reaching if reaching else 0.0
            if best is None or share > best[0]:
                best = (share, matched)
        if best is None or best[0] < min_share:
            break
        share, matched = best
        sites = np.array([b[0] for _, b in matched])
        jumps = np.array([b[1] for _, b in matched])
        circles.append(FrozenCircle(float(np.median(sites)) * spacing, float(np.median(jumps)), float(share)))
        for k, b in matched:
            breaks[k].remove(b)
    return sorted(circles, key=lambda c: -c.radius)


def _closed_breaks(r, profile, threshold, start, reach):
    """The breaks of one ray's ``profile`` (:func:`~sandspin.kinks.angle_breaks`) whose run of strong jumps is
    closed at both ends: it ends before the wall's unmeasured sites and begins beyond ``start``. A run cut off at
    either end has no place: it would pile up at the wall's last measured site, or at ``start`` where the live
    border's own change of slope runs on."""
    if np.isfinite(profile).sum() <= 2 * reach:
        return []
    jump = angle_jumps(r, profile, reach)[1]
    strong = np.abs(jump) > threshold  # nan (unmeasured) is not strong
    closed = []
    for site, size in angle_breaks(jump, threshold, start, reach):
        weak_after = np.nonzero(~strong[site:])[0]
        ends_before_wall = weak_after.size and np.isfinite(jump[site + weak_after[0]])
        first = site
        while first > start and strong[first - 1] and np.sign(jump[first - 1]) == np.sign(size):
            first -= 1
        begins_beyond_start = first > start or not (strong[start - 1] and np.sign(jump[start - 1]) == np.sign(size))
        if ends_before_wall and begins_beyond_start:
            closed.append((site, size))
    return closed


def _same_circle(b, site, jump):
    """Whether break ``b`` ``(site, jump)`` lies within two sites of ``site`` with the sign of ``jump``."""
    return abs(b[0] - site) <= 2 and np.sign(b[1]) == np.sign(jump)
