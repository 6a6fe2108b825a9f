"""Bond clipping, the earlier 2D rule (``rule = "bond-clip"``), kept for comparison: the paper's 1D rule
along every line of cells, each bond's band read with a cross slope from the lines beside it.

Its kink radius moves with the grid (docs/model.md, "The 2D surface"); the default rule is the projection
(:mod:`sandspin.models.surface.projection`). :class:`KernelState` is what the compiled kernel (``_kernel``)
keeps from one call to the next; :func:`advance` turns the bucket step by step with it.

Examples
--------
>>> import numpy as np
>>> from sandspin.params import SurfaceParams
>>> from sandspin.models.surface.grid import Grid, initial_surface
>>> p = SurfaceParams(alpha=45, dR=0.25, R_max=1.0, rule="bond-clip")
>>> g = Grid.of(p)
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

from ...diameter import _kernel as _kernel1d
from ..grid import DIRECTIONS, Grid, line_runs
from ..rules import state_for, step_arguments
from . import _kernel as _kernel2d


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
    ``bondclip._kernel._CHUNK`` bonds; ``chunk_of[slot]`` is the chunk of a slot.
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
            for run in line_runs(mask, (dj, di)):
                j, i = divmod(run[-1], nx)
                members[2 * d + _colour(dj, di, j + dj, i + di)].append(len(ptr) - 1)  # by the cell past its end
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


def _rule(params, grid):
    """The kernel's :class:`~sandspin.models.surface.bondclip._kernel.Rule` of ``params`` on ``grid`` (tolerance
    in height).

    A bond topples outside the band of θ_start and stops at θ_stop less the rule's stopping margin.
    """
    start, stop = params.angles
    return _kernel2d.Rule(
        tan_f=math.tan(math.radians(start)),
        tan_r=math.tan(math.radians(stop - params.rule_options.stop_margin_deg)),
        sideways=bool(params.sideways),
        tol=float(params.slope_tol * grid.spacing),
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
    lattice : sandspin.models.surface.bondclip._kernel.Lattice
        The grid and its segments as the kernel reads them.
    rule : sandspin.models.surface.bondclip._kernel.Rule
        The relaxation rule of the parameters it was made for.
    marks : sandspin.models.surface.bondclip._kernel.Marks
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
        segs = Segments.of(grid.mask, params.neighbours)
        nx = grid.mask.shape[1]
        lattice = _kernel2d.Lattice(
            mask=np.array(grid.mask, dtype=bool).reshape(-1),  # a writable copy: one kernel signature
            nx=int(nx),
            x_off=float(grid.x_off),
            y_off=float(grid.y_off),
            spacing=float(grid.spacing),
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
    status = _kernel2d.advance(
        h.reshape(-1),
        state.lattice,
        _kernel1d.Steps(phases=phases, alphas=alphas, w2gs=w2gs),
        state.rule,
        params.max_rounds,
        state.marks,
        stats.record(frame_steps),
    )
    if status < 0:
        raise RuntimeError(
            f"relaxation did not converge (max_rounds = {params.max_rounds}, max_sweeps = {params.max_sweeps})"
        )
    return stats


def new_state(params, grid):
    """A fresh :class:`KernelState` for ``grid`` and the rule of ``params`` (what
    :mod:`sandspin.models.surface.rules` asks of a rule's stepping module)."""
    return KernelState.of(params, grid)
