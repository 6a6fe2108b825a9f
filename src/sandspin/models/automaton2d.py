"""The 2D surface automaton: h(x, y) in the bucket's frame, relaxed by Coulomb's cone.

The grid of a container, the initial surfaces, :class:`KernelState` (what
the compiled kernel keeps from one call to the next) and :func:`advance`,
which turns the bucket step by step with the compiled kernel
(``_kernel2d``). Rules and choices: docs/model.md, "The 2D surface".

Examples
--------
>>> import numpy as np
>>> from sandspin.params import SurfaceParams
>>> p = SurfaceParams(alpha=45, dR=0.25, R_max=1.0)
>>> g = Grid.of(p)
>>> int(g.mask.sum())
49
>>> h = initial_surface(p, g)
>>> state = KernelState.of(p, g)
>>> phases = np.radians(90 + 0.6 * np.arange(1, 21))
>>> stats = advance(h, p, g, phases[:10], np.full(10, np.radians(45)), state=state)
>>> stats = advance(h, p, g, phases[10:], np.full(10, np.radians(45)), state=state)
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
        """The grid of ``params.geometry`` (a :class:`~sandspin.params.Container`) at ``params.spacing``."""
        mask, x_off, y_off = params.geometry.cells(params.spacing)
        return cls(mask, x_off, y_off, params.spacing)

    @property
    def x(self):
        """Cell centres along x (columns)."""
        return (np.arange(self.mask.shape[1]) + self.x_off) * self.dR

    @property
    def y(self):
        """Cell centres along y (rows)."""
        return (np.arange(self.mask.shape[0]) + self.y_off) * self.dR

    def same_as(self, other):
        """Whether ``other`` is this grid or an equal one (the same cells at the same positions)."""
        return other is self or (
            (other.x_off, other.y_off, other.dR) == (self.x_off, self.y_off, self.dR)
            and np.array_equal(other.mask, self.mask)
        )

    def n_bonds(self, neighbours=4):
        """Bonds between neighbouring cells that are both in the container."""
        m = self.mask
        return int(sum((m & np.roll(m, (-dj, -di), (0, 1))).sum() for dj, di in DIRECTIONS[neighbours]))

    def segments(self, neighbours=4):
        """The :class:`Segments` of this grid for 4 or 8 neighbours."""
        return Segments.of(self.mask, neighbours)


def initial_surface(params, grid, surface=None, alpha=None, fill=None):
    """The surface before spinning, mean height ``fill`` over the container (0 outside).

    ``"level"``: the free surface of the bucket tilted at rest by ``alpha``
    and seen at phase ``phase0_deg``, ``h = fill - tan α (sin φ0 x + cos φ0 y)``
    (along the +x axis, the 1D model's level start). ``"cone"``: a conical
    heap at the angle of repose, apex on the axis. The defaults are those of
    a dimensionless run (its ``init``, ``alpha`` and ``fill``).
    """
    surface = {"tilt": "level", "spin-then-tilt": "cone"}[params.init] if surface is None else surface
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


@dataclass
class StepStats:
    """What :func:`advance` saw: per-cell extremes, saved frames, relaxation rounds per step."""

    h_min: np.ndarray
    h_max: np.ndarray
    frames: np.ndarray
    rounds: np.ndarray


def _rule(params, grid):
    """The kernel's :class:`~sandspin.models._kernel2d.Rule` of ``params`` on ``grid`` (tolerance in height).

    A bond topples outside the band of θ_start and stops at θ_stop less the rule's stopping margin.
    """
    start, stop = params.angles
    return _kernel2d.Rule(
        tan_f=math.tan(math.radians(start)),
        tan_s=math.tan(math.radians(stop - params.stop_margin_deg)),
        sideways=bool(params.sideways),
        tol=float(params.slope_tol * grid.dR),
        backward_code=int(_kernel1d.BACKWARD_CODES[params.backward]),
        max_sweeps=int(params.max_sweeps),
    )


@dataclass(frozen=True, eq=False)
class KernelState:
    """What the compiled kernel keeps between calls of :func:`advance`, for one grid and one rule.

    Make it once with :meth:`of` and pass it as ``state=`` to every call:
    the segments are not built again, and the kernel's record of the bonds
    that are stable at every phase (and need no look until a neighbour
    moves) carries on from one call to the next instead of being learnt
    anew. That record only spares work: the surfaces are those of a fresh
    state, to the bit. It is forgotten when the tilt or ``ω²/g`` changes,
    and the cells of ``h`` that differ from the surface the last call left
    count as moved, so ``h`` may be changed, or another surface passed,
    between calls.

    Attributes
    ----------
    grid : Grid
        The grid it was made for.
    neighbours : int
        4 or 8, as ``params.neighbours``.
    segments : Segments
        The segments of ``grid`` for ``neighbours``.
    lattice : sandspin.models._kernel2d.Lattice
        The grid and its segments as the kernel reads them.
    rule : sandspin.models._kernel2d.Rule
        The relaxation rule of the parameters it was made for.
    marks : sandspin.models._kernel2d.Marks
        The kernel's record of what it looked at (arrays updated in place by each call).
    """

    grid: Grid
    neighbours: int
    segments: Segments
    lattice: _kernel2d.Lattice
    rule: _kernel2d.Rule
    marks: _kernel2d.Marks

    @classmethod
    def of(cls, params, grid):
        """A fresh state for ``grid`` and the rule of ``params`` (neighbours, θ_f, stopping margin, sideways,
        tolerance, backward propagation, sweeps), with every bond unseen."""
        segs = grid.segments(params.neighbours)
        nx = grid.mask.shape[1]
        lattice = _kernel2d.Lattice(
            mask=np.array(grid.mask, dtype=bool).reshape(-1),  # a writable copy: one kernel signature
            nx=int(nx),
            x_off=float(grid.x_off),
            y_off=float(grid.y_off),
            dr=float(grid.dR),
            directions=segs.directions,
            offs=np.array([di * nx - dj for dj, di in segs.directions], dtype=np.int64),
            seg_ptr=segs.ptr,
            seg_cells=segs.cells,
            groups=segs.groups,
            group_ptr=segs.gptr,
            slot_of=segs.slots,
            chunk_of=segs.chunk_of,
            chunk_ptr=segs.chunk_ptr,
        )
        return cls(grid, int(params.neighbours), segs, lattice, _rule(params, grid), _kernel2d.new_marks(lattice))

    def arrays(self):
        """Nothing for a checkpoint: the record only spares work, and a fresh one gives the same surfaces."""
        return {}

    def restore(self, arrays):
        """Nothing to take back (:meth:`arrays`)."""

    def check(self, params, grid):
        """Raise ``ValueError`` unless this state was made for ``grid`` (or an equal one) and the rule of ``params``."""
        if not self.grid.same_as(grid):
            raise ValueError("state was made for another grid: make one with KernelState.of(params, grid)")
        if int(params.neighbours) != self.neighbours or _rule(params, grid) != self.rule:
            raise ValueError(
                "state was made for other parameters (neighbours, theta_f, stop_margin_deg, sideways, slope_tol, "
                "backward or max_sweeps): make one with KernelState.of(params, grid)"
            )


def state_for(kind, state, params, grid):
    """The kernel state a 2D ``advance`` uses: ``state`` checked against ``params`` and ``grid``, or a fresh
    ``kind`` (:class:`KernelState`, ``sweeping.SweepState``) for them when it is ``None``."""
    if state is None:
        return kind.of(params, grid)
    state.check(params, grid)
    return state


def step_arguments(h, grid, phases, alphas, w2g, frame_steps):
    """The arguments of a 2D ``advance`` as its kernel takes them, and a fresh :class:`StepStats` for its record.

    Writable C-contiguous copies, so each kernel is only ever compiled for one signature (``_kernel2d.advance``).
    Refuses integer ``w2g`` (step indices meant for ``frame_steps``) and an ``h`` the kernel cannot change in place.
    """
    if np.ndim(w2g) and np.asarray(w2g).dtype.kind in "biu":
        # Step indices where frame_steps came sixth, before w2g did.
        raise TypeError(f"w2g must be floats (omega^2/g), not {np.asarray(w2g).dtype}: pass frame_steps=... by name")
    phases = np.array(phases, dtype=float)
    alphas = np.array(alphas, dtype=float)
    w2gs = np.array(np.broadcast_to(np.asarray(w2g, dtype=float), phases.shape))
    frame_steps = np.array(frame_steps, dtype=np.int64)
    if not h.flags.c_contiguous or not h.flags.writeable or h.dtype != np.float64 or h.shape != grid.mask.shape:
        raise ValueError(
            f"h must be a writable C-contiguous float64 array of shape {grid.mask.shape}: it is changed in place"
        )
    stats = StepStats(h.copy(), h.copy(), np.empty((frame_steps.size, *h.shape)), np.empty(phases.size, np.int64))
    return phases, alphas, w2gs, frame_steps, stats


def advance(h, params, grid, phases, alphas, w2g=1.0, frame_steps=(), state=None):
    """Turn the bucket through ``phases`` at tilts ``alphas`` (radians), relaxing ``h`` in place.

    ``w2g`` is ``ω²/g`` in the inverse length unit of the run, one value or
    one per step: 1 for a dimensionless run (lengths in ``g/ω²``), the
    current ``ω²/g`` (1/m) for a physical one whose grid spacing and heights
    are in metres; the load at a bond depends on its position times ``w2g``.
    ``frame_steps`` (increasing step indices) selects the surfaces to keep.
    ``state`` (:class:`KernelState`, made for ``params`` and ``grid``) is
    carried on from an earlier call; ``None`` makes a fresh one (and
    forgets it). Returns the :class:`StepStats` of these steps.

    Raises
    ------
    RuntimeError
        If a step needs more than ``params.max_rounds`` rounds of relaxation.
    TypeError
        If ``w2g`` is an array of integers (step indices meant for ``frame_steps``, which comes seventh).
    ValueError
        If ``h`` is not a writable C-contiguous float array of the grid's shape, ``w2g`` has neither one
        value nor one per step, or ``state`` was made for another grid or rule.
    """
    phases, alphas, w2gs, frame_steps, stats = step_arguments(h, grid, phases, alphas, w2g, frame_steps)
    state = state_for(KernelState, state, params, grid)
    record = _kernel2d.StepRecord(
        stats.h_min.reshape(-1),
        stats.h_max.reshape(-1),
        stats.frames.reshape(frame_steps.size, h.size),
        stats.rounds,
    )
    status = _kernel2d.advance(
        h.reshape(-1),
        state.lattice,
        phases,
        alphas,
        w2gs,
        state.rule,
        params.max_rounds,
        state.marks,
        record,
        frame_steps,
    )
    if status < 0:
        raise RuntimeError(
            f"relaxation did not converge (max_rounds = {params.max_rounds}, max_sweeps = {params.max_sweeps})"
        )
    return stats
