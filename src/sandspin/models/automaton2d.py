"""The 2D surface automaton: h(x, y) in the bucket's frame, relaxed by Coulomb's cone.

The grid of a container, the initial surfaces and :func:`advance`, which
turns the bucket step by step with the compiled kernel (``_kernel2d``).
Rules and choices: docs/model.md, "The 2D surface".

Examples
--------
>>> import numpy as np
>>> from sandspin.params2d import Container, SurfaceParams
>>> p = SurfaceParams(alpha=45, dR=0.25, container=Container.disk(1.0))
>>> g = Grid.of(p)
>>> int(g.mask.sum())
49
>>> h = initial_surface(p, g)
>>> stats = advance(h, p, g, np.radians(90 + 0.6 * np.arange(1, 11)), np.full(10, np.radians(45)))
>>> bool(abs(h[g.mask].sum() - initial_surface(p, g)[g.mask].sum()) < 1e-12)
True
"""

import math
from dataclasses import dataclass

import numpy as np

from . import _kernel1d, _kernel2d


def _segments(mask):
    """The runs of consecutive cells in the mask, row by row: ``(rows, 2 × most runs)``, ``-1`` padded."""
    runs = []
    for row in mask:
        padded = np.concatenate(([False], row, [False])).astype(np.int8)
        edges = np.flatnonzero(np.diff(padded))
        runs.append(np.column_stack((edges[::2], edges[1::2] - 1)).ravel())
    width = max(2, max(r.size for r in runs))
    segs = np.full((mask.shape[0], width), -1, dtype=np.int64)
    for j, r in enumerate(runs):
        segs[j, : r.size] = r
    return segs


@dataclass(frozen=True, eq=False)
class Grid:
    """The cells of a container on a square grid of spacing ``dR``, axis at the origin.

    ``mask[j, i]`` says whether the cell centred at ``x = (i + x_off) dR``,
    ``y = (j + y_off) dR`` lies in the container. The outermost rows and
    columns are never in it (a frame that spares the kernel bound checks).
    """

    mask: np.ndarray
    x_off: float
    y_off: float
    dR: float

    @classmethod
    def of(cls, params):
        """The grid of ``params.container`` at spacing ``params.dR``."""
        mask, x_off, y_off = params.container.cells(params.dR)
        return cls(mask, x_off, y_off, params.dR)

    @property
    def x(self):
        """Cell centres along x (columns)."""
        return (np.arange(self.mask.shape[1]) + self.x_off) * self.dR

    @property
    def y(self):
        """Cell centres along y (rows)."""
        return (np.arange(self.mask.shape[0]) + self.y_off) * self.dR

    @property
    def n_bonds(self):
        """Bonds between neighbouring cells that are both in the container."""
        m = self.mask
        return int((m[:, 1:] & m[:, :-1]).sum() + (m[1:, :] & m[:-1, :]).sum())

    def row_segments(self):
        return _segments(self.mask)

    def column_segments(self):
        return _segments(self.mask.T)


def initial_surface(params, grid, surface=None, alpha=None):
    """The surface before spinning, mean height ``params.fill`` over the container (0 outside).

    ``"level"``: the free surface of the bucket tilted at rest by ``alpha``
    and seen at phase ``phase0_deg``, ``h = fill - tan α (sin φ0 x + cos φ0 y)``
    (along the +x axis, the 1D model's level start). ``"cone"``: a conical
    heap at the angle of repose, apex on the axis.
    """
    surface = {"tilt": "level", "spin-then-tilt": "cone"}[params.init] if surface is None else surface
    alpha = params.alpha if alpha is None else alpha
    x, y = np.meshgrid(grid.x, grid.y)
    if surface == "level":
        p0 = math.radians(params.phase0_deg)
        h = params.fill - math.tan(math.radians(alpha)) * (math.sin(p0) * x + math.cos(p0) * y)
    else:
        cone = -math.tan(math.radians(params.theta_f)) * np.hypot(x, y)
        h = params.fill + cone - cone[grid.mask].mean()
    return np.where(grid.mask, h, 0.0)


@dataclass
class StepStats:
    """What :func:`advance` saw: per-cell extremes, saved frames, relaxation rounds per step."""

    h_min: np.ndarray
    h_max: np.ndarray
    frames: np.ndarray
    rounds: np.ndarray


def advance(h, params, grid, phases, alphas, frame_steps=()):
    """Turn the bucket through ``phases`` at tilts ``alphas`` (radians), relaxing ``h`` in place.

    ``frame_steps`` (increasing step indices) selects the surfaces to keep.
    Returns the :class:`StepStats` of these steps.

    Raises
    ------
    RuntimeError
        If a step needs more than ``params.max_rounds`` rounds of relaxation.
    """
    phases = np.ascontiguousarray(phases, dtype=float)
    alphas = np.ascontiguousarray(alphas, dtype=float)
    frame_steps = np.asarray(frame_steps, dtype=np.int64)
    stats = StepStats(h.copy(), h.copy(), np.empty((frame_steps.size, *h.shape)), np.empty(phases.size, np.int64))
    status = _kernel2d.advance(
        h,
        grid.mask,
        grid.row_segments(),
        grid.column_segments(),
        float(grid.x_off),
        float(grid.y_off),
        grid.dR,
        phases,
        alphas,
        math.tan(math.radians(params.theta_f)),
        math.tan(math.radians(params.theta_f - params.stop_margin_deg)),
        params.sideways,
        params.slope_tol * grid.dR,
        _kernel1d.BACKWARD_CODES[params.backward],
        params.max_rounds,
        params.max_sweeps,
        stats.h_min,
        stats.h_max,
        frame_steps,
        stats.frames,
        stats.rounds,
    )
    if status < 0:
        raise RuntimeError(f"relaxation did not converge within max_rounds = {params.max_rounds}")
    return stats
