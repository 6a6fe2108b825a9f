"""The kink of the 2D surface: the fluid-like region around the axis, its border, a fitted circle.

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

from .kinks import fluid_between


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
