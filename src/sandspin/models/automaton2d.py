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

#: Bond directions ``(dj, di)`` for 4 and 8 neighbours.
DIRECTIONS = {4: ((0, 1), (1, 0)), 8: ((0, 1), (1, 0), (1, 1), (1, -1))}


def _colour(dj, di, j, i):
    """The group of the line through ``(j, i)``: lines a cross slope reads (one cell aside) get the other."""
    if (dj, di) == (0, 1):
        return j % 2
    if (dj, di) == (1, 0):
        return i % 2
    # Diagonals: one cell aside is two diagonals away.
    return ((i - j) // 2) % 2 if di == 1 else ((i + j) // 2) % 2


@dataclass(frozen=True, eq=False)
class Segments:
    """Every run of consecutive cells in the mask along each direction, as flat cell indices.

    Segment ``s`` holds ``cells[ptr[s]:ptr[s+1]]``; ``groups[gptr[g]:gptr[g+1]]``
    lists the segments of group ``g``: direction ``g // 2``, colour ``g % 2``.
    ``slots[d, c]`` is the index into ``cells`` of cell ``c`` in its segment of
    direction ``d`` (-1 where it has none); bond ``k`` of a segment, from its
    cell ``k`` to ``k + 1``, has the slot of cell ``k``. The bonds of segment
    ``s`` fall into chunks ``chunk_ptr[s] … chunk_ptr[s+1]-1`` of
    ``_kernel2d._CHUNK`` bonds; ``chunk_of[slot]`` is the chunk of a slot.
    """

    directions: np.ndarray
    ptr: np.ndarray
    cells: np.ndarray
    groups: np.ndarray
    gptr: np.ndarray
    slots: np.ndarray
    chunk_of: np.ndarray
    chunk_ptr: np.ndarray

    @classmethod
    def of(cls, mask, neighbours):
        nx = mask.shape[1]
        directions = DIRECTIONS[neighbours]
        cells, ptr, members = [], [0], [[] for _ in range(2 * len(directions))]
        slots = np.full((len(directions), mask.size), -1, dtype=np.int64)
        for d, (dj, di) in enumerate(directions):
            for j, i in zip(*np.nonzero(mask), strict=True):
                if mask[j - dj, i - di]:
                    continue  # not the first cell of its run
                run = []
                while mask[j, i]:
                    run.append(j * nx + i)
                    j, i = j + dj, i + di
                if len(run) > 1:
                    members[2 * d + _colour(dj, di, j, i)].append(len(ptr) - 1)
                    cells.extend(run)
                    ptr.append(len(cells))
                    slots[d, run] = np.arange(len(cells) - len(run), len(cells))
        gptr = np.cumsum([0] + [len(m) for m in members])
        ptr = np.array(ptr, dtype=np.int64)
        lengths = np.diff(ptr)
        per_segment = (lengths - 2) // _kernel2d._CHUNK + 1  # chunks of n - 1 bonds
        chunk_ptr = np.concatenate(([0], np.cumsum(per_segment))).astype(np.int64)
        position = np.arange(ptr[-1]) - np.repeat(ptr[:-1], lengths)
        chunk_of = (
            np.repeat(chunk_ptr[:-1], lengths) + np.minimum(position, lengths.repeat(lengths) - 2) // _kernel2d._CHUNK
        )
        return cls(
            np.array(directions, dtype=np.int64),
            ptr,
            np.array(cells, dtype=np.int64),
            np.array(sum(members, []), dtype=np.int64),
            gptr.astype(np.int64),
            slots,
            chunk_of.astype(np.int64),
            chunk_ptr,
        )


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

    def n_bonds(self, neighbours=4):
        """Bonds between neighbouring cells that are both in the container."""
        m = self.mask
        return int(sum((m & np.roll(m, (-dj, -di), (0, 1))).sum() for dj, di in DIRECTIONS[neighbours]))

    def segments(self, neighbours=4):
        """The :class:`Segments` of this grid for 4 or 8 neighbours."""
        return Segments.of(self.mask, neighbours)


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
    if not h.flags.c_contiguous:
        raise ValueError("h must be C-contiguous: it is relaxed in place")
    stats = StepStats(h.copy(), h.copy(), np.empty((frame_steps.size, *h.shape)), np.empty(phases.size, np.int64))
    segs = grid.segments(params.neighbours)
    nx = grid.mask.shape[1]
    offs = np.array([di * nx - dj for dj, di in segs.directions], dtype=np.int64)
    lattice = (
        grid.mask.reshape(-1),
        nx,
        float(grid.x_off),
        float(grid.y_off),
        grid.dR,
        segs.slots,
        offs,
        segs.chunk_of,
        segs.chunk_ptr,
    )
    rule = (
        math.tan(math.radians(params.theta_f)),
        math.tan(math.radians(params.theta_f - params.stop_margin_deg)),
        params.sideways,
        params.slope_tol * grid.dR,
        _kernel1d.BACKWARD_CODES[params.backward],
        params.max_sweeps,
    )
    record = (
        stats.h_min.reshape(-1),
        stats.h_max.reshape(-1),
        stats.frames.reshape(frame_steps.size, h.size),
        stats.rounds,
    )
    status = _kernel2d.advance(
        h.reshape(-1),
        lattice,
        segs.directions,
        segs.ptr,
        segs.cells,
        segs.groups,
        segs.gptr,
        phases,
        alphas,
        rule,
        params.max_rounds,
        record,
        frame_steps,
    )
    if status < 0:
        raise RuntimeError(
            f"relaxation did not converge (max_rounds = {params.max_rounds}, max_sweeps = {params.max_sweeps})"
        )
    return stats
