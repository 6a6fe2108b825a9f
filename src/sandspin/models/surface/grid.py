"""The whole surface's space: a container's cells on a square grid, its lines of cells, its initial surfaces.

Every 2D rule (:mod:`sandspin.models.surface.rules`) works on this grid; what a rule builds on it (the
projection's lines and bonds, bond clipping's coloured segments) lives in the rule's own folder.

Examples
--------
>>> import numpy as np
>>> from sandspin.params import SurfaceParams
>>> p = SurfaceParams(alpha=45, dR=0.25, R_max=1.0)
>>> g = Grid.of(p)
>>> int(g.mask.sum()), g.n_bonds(4)
(49, 80)
>>> [len(run) for run in line_runs(g.mask, (0, 1))]
[5, 7, 7, 9, 7, 7, 5]
>>> h = initial_surface(p, g)
>>> bool(np.all(h[~g.mask] == 0.0))
True
"""

import math
from dataclasses import dataclass

import numpy as np

from ..base import surface_of_init

#: Bond directions ``(dj, di)`` for 4 and 8 neighbours.
DIRECTIONS = {4: ((0, 1), (1, 0)), 8: ((0, 1), (1, 0), (1, 1), (1, -1))}


@dataclass(frozen=True, eq=False)
class Grid:
    """The cells of a container on a square grid of spacing ``spacing``, axis at the origin.

    ``mask[j, i]`` says whether the cell centred at ``x = (i + x_off) spacing``,
    ``y = (j + y_off) spacing`` lies in the container (``spacing`` in the run's length unit: the
    parameters' ``spacing``, their ``dR`` or ``dr_mm`` in metres). The outermost rows and
    columns are never in it (a frame that spares the kernels bound checks).
    """

    mask: np.ndarray
    x_off: float
    y_off: float
    spacing: float

    @classmethod
    def of(cls, params):
        """The grid of ``params.geometry`` (a :class:`~sandspin.params.Container`) at ``params.spacing``."""
        mask, x_off, y_off = params.geometry.cells(params.spacing)
        return cls(mask, x_off, y_off, params.spacing)

    @property
    def x(self):
        """Cell centres along x (columns)."""
        return (np.arange(self.mask.shape[1]) + self.x_off) * self.spacing

    @property
    def y(self):
        """Cell centres along y (rows)."""
        return (np.arange(self.mask.shape[0]) + self.y_off) * self.spacing

    @property
    def dR(self):  # noqa: N802  (the name of earlier versions)
        """Deprecated (one release): :attr:`spacing`."""
        import warnings

        warnings.warn("Grid.dR is deprecated: use Grid.spacing", DeprecationWarning, stacklevel=2)
        return self.spacing

    def same_as(self, other):
        """Whether ``other`` is this grid or an equal one (the same cells at the same positions)."""
        return other is self or (
            (other.x_off, other.y_off, other.spacing) == (self.x_off, self.y_off, self.spacing)
            and np.array_equal(other.mask, self.mask)
        )

    def n_bonds(self, neighbours=4):
        """Bonds between neighbouring cells that are both in the container."""
        m = self.mask
        return int(sum((m & np.roll(m, (-dj, -di), (0, 1))).sum() for dj, di in DIRECTIONS[neighbours]))


def line_runs(mask, direction):
    """Every run of two or more consecutive cells of ``mask`` along ``direction`` ``(dj, di)``.

    Each run is a list of flat cell indices from its first cell on; runs come in the row-major order of their
    first cells. The mask's frame of empty cells ends every run.
    """
    nx = mask.shape[1]
    dj, di = direction
    runs = []
    for j, i in zip(*np.nonzero(mask), strict=True):
        if mask[j - dj, i - di]:
            continue  # not the first cell of its run
        run = []
        while mask[j, i]:
            run.append(j * nx + i)
            j, i = j + dj, i + di
        if len(run) > 1:
            runs.append(run)
    return runs


def initial_surface(params, grid, surface=None, alpha=None, fill=None):
    """The surface before spinning, mean height ``fill`` over the container (0 outside).

    ``"level"``: the free surface of the bucket tilted at rest by ``alpha``
    and seen at phase ``phase0_deg``, ``h = fill - tan α (sin φ0 x + cos φ0 y)``
    (along the +x axis, the 1D model's level start). ``"cone"``: a conical
    heap at the angle of repose, apex on the axis. The defaults are those of
    a dimensionless run (its ``init``, ``alpha`` and ``fill``).
    """
    surface = surface_of_init(params.init) if surface is None else surface
    alpha = params.alpha if alpha is None else alpha
    fill = params.fill if fill is None else fill
    x, y = np.meshgrid(grid.x, grid.y)
    if surface == "level":
        p0 = math.radians(params.phase0_deg)
        h = fill - math.tan(math.radians(alpha)) * (math.sin(p0) * x + math.cos(p0) * y)
    else:
        cone = -math.tan(math.radians(params.angles[1])) * np.hypot(x, y)
        h = fill + cone - cone[grid.mask].mean()
    return np.where(grid.mask, h, 0.0)
