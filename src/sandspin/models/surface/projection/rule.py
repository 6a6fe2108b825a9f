"""The whole surface as a sweeping process: each step moves ``h`` to the nearest stable surface.

The default 2D rule (``rule = "projection"``). At each step the surface becomes its L² projection onto the
surfaces whose every bond step lies in its band, the band of a bond direction being the slopes along it
that Coulomb's cone allows for some slope across (the support function of the stable gradients). The
projection conserves mass, is unique (no order of sweeping, no cycling) and is found exactly by a dual
active-set method on the forest of bonds held at a bound (``_kernel_dual``), warm-started from the previous
step's forest; the paper's 1D rule along every line is the other line map (``_kernel_sweep``). Rules and
choices: docs/model.md, "The whole surface as a sweeping process".

Examples
--------
>>> import numpy as np
>>> from sandspin.params import SurfaceParams
>>> from sandspin.models.surface.grid import Grid, initial_surface
>>> p = SurfaceParams(alpha=45, dR=0.25, R_max=1.0)
>>> g = Grid.of(p)
>>> h = initial_surface(p, g)
>>> state = SweepState.of(p, g)
>>> stats = advance(h, p, g, np.radians(90 + 0.6 * np.arange(1, 21)), np.full(20, np.radians(45)), state=state)
>>> bool(abs(h[g.mask].sum() - initial_surface(p, g)[g.mask].sum()) < 1e-12)
True
>>> bool(stable(h, p, g, np.radians(90 + 0.6 * 20), np.radians(45)))
True
"""

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ...diameter import _kernel as _kernel1d
from ..grid import DIRECTIONS, Grid, line_runs
from ..rules import state_for, step_arguments
from . import _kernel_dual, _kernel_sweep


def lines_of(grid, neighbours):
    """The :class:`~sandspin.models.surface.projection._kernel_sweep.Lines` of ``grid``: its lines of cells
    (:func:`~sandspin.models.surface.grid.line_runs`), direction by direction."""
    directions = DIRECTIONS[neighbours]
    per_direction = [line_runs(grid.mask, d) for d in directions]
    nx = grid.mask.shape[1]
    lengths = np.array([len(run) for runs in per_direction for run in runs], dtype=np.int64)
    family_ptr = np.cumsum([0] + [len(runs) for runs in per_direction])
    cells = np.concatenate([np.asarray(run, dtype=np.int64) for runs in per_direction for run in runs])
    line_ptr = np.concatenate(([0], np.cumsum(lengths))).astype(np.int64)
    family = np.repeat(np.repeat(np.arange(len(directions)), np.diff(family_ptr)), lengths)
    dirs = np.asarray(directions, dtype=float)  # (dj, di)
    norm = np.hypot(dirs[:, 0], dirs[:, 1])
    e = np.stack([dirs[:, 1] / norm, dirs[:, 0] / norm], axis=1)  # (e_x, e_y)
    j, i = np.divmod(cells, nx)
    x_mid = (i + grid.x_off + 0.5 * dirs[family, 1]) * grid.spacing
    y_mid = (j + grid.y_off + 0.5 * dirs[family, 0]) * grid.spacing
    along = x_mid * e[family, 0] + y_mid * e[family, 1]
    across = -x_mid * e[family, 1] + y_mid * e[family, 0]
    # along and across as rows of one block, as the bands are (_kernel_sweep.new_work): on the AMD EPYC of
    # docs/performance.md four arrays of one size allocated apart made all_bands 2.4 times slower.
    along, across = np.stack([along, across])
    return _kernel_sweep.Lines(
        cells=cells.astype(np.int64),
        line_ptr=line_ptr,
        family_ptr=np.asarray(family_ptr, dtype=np.int64),
        along=along,
        across=across,
        e=e,
        length=norm * grid.spacing,
        n_cells=int(grid.mask.size),
    )


def graph_of(lines):
    """The :class:`~sandspin.models.surface.projection._kernel_dual.Graph` of ``lines``: each bond's cells, the
    bonds at each cell."""
    n_slots = lines.cells.shape[0]
    last = np.zeros(n_slots, dtype=bool)
    last[lines.line_ptr[1:] - 1] = True
    bonds = np.flatnonzero(~last)
    far = np.full(n_slots, -1, dtype=np.int64)
    far[bonds] = lines.cells[bonds + 1]
    ends = np.concatenate([lines.cells[bonds], far[bonds]])
    slots = np.concatenate([bonds, bonds])
    order = np.argsort(ends, kind="stable")
    cell_nb = np.bincount(ends, minlength=lines.n_cells).astype(np.int64)
    cell_bonds = np.full((lines.n_cells, _kernel_dual._DEGREE), -1, dtype=np.int64)
    start = np.concatenate(([0], np.cumsum(cell_nb)[:-1]))
    rank = np.arange(ends.size) - np.repeat(start, cell_nb)
    cell_bonds[ends[order], rank] = slots[order]
    return _kernel_dual.Graph(
        near=lines.cells.astype(np.int64),
        far=far,
        bonds=bonds.astype(np.int64),
        cell_bonds=cell_bonds,
        cell_nb=cell_nb,
        cells=np.unique(lines.cells).astype(np.int64),
    )


def rule_of(params, grid):
    """The kernel's :class:`~sandspin.models.surface.projection._kernel_sweep.Rule` of ``params`` on ``grid``
    (tolerance in height)."""
    start, stop = (math.radians(a) for a in params.angles)
    return _kernel_sweep.Rule(
        tan_f=math.tan(start),
        sin_f=math.sin(start),
        tan_r=math.tan(stop),
        sin_r=math.sin(stop),
        sideways=bool(params.sideways),
        exact=params.rule_options.line_map == "exact",
        tol=float(params.slope_tol * grid.spacing),
        backward_code=int(_kernel1d.BACKWARD_CODES[params.backward]),
        max_rounds=int(params.max_rounds),
        max_sweeps=int(params.max_sweeps),
    )


@dataclass(frozen=True, eq=False)
class SweepState:
    """What the projection keeps between calls of :func:`advance`: the lines, the rule, the forest of bonds.

    The forest (the bonds held at a bound, and their multipliers: the grains the last step moved across
    each) is the warm start of the next step; the surfaces do not depend on it beyond the tolerance.
    """

    grid: Grid
    neighbours: int
    lines: _kernel_sweep.Lines
    rule: _kernel_sweep.Rule
    graph: _kernel_dual.Graph
    forest: _kernel_dual.Forest
    work: _kernel_sweep.Work
    dual_work: _kernel_dual.Work

    @classmethod
    def of(cls, params, grid):
        """A fresh state for ``grid`` and the rule of ``params``: no bond held at a bound."""
        lines = lines_of(grid, params.neighbours)
        n_slots, n_cells = lines.cells.shape[0], lines.n_cells
        return cls(
            grid,
            int(params.neighbours),
            lines,
            rule_of(params, grid),
            graph_of(lines),
            _kernel_dual.new_forest(n_slots, n_cells),
            _kernel_sweep.new_work(lines),
            _kernel_dual.new_work(n_slots, n_cells),
        )

    def arrays(self):
        """The forest, as a checkpoint keeps it: the surfaces depend on the warm start to the last bit."""
        return {f"forest_{k}": getattr(self.forest, k) for k in _kernel_dual.FOREST_STATE}

    def restore(self, arrays):
        """Take back the forest that :meth:`arrays` gave, and index it."""
        for k, v in arrays.items():
            getattr(self.forest, k.removeprefix("forest_"))[...] = v
        _kernel_dual.index_forest(self.forest, self.graph)

    @cached_property
    def _transport(self):
        """``(near, far, vector)`` of every bond: its cells, and the way a unit of sand moved across it from its
        far cell to its near one goes, ``-L e`` (its length times its direction, reversed)."""
        lines, g = self.lines, self.graph
        family = np.repeat(np.repeat(np.arange(lines.e.shape[0]), np.diff(lines.family_ptr)), np.diff(lines.line_ptr))
        vector = -(lines.e * lines.length[:, None])[family[g.bonds]]
        return g.near[g.bonds], g.far[g.bonds], vector

    def cell_flux(self, bond_flux):
        """The sand carried across the surface at each cell, ``(q_x, q_y)`` of shape ``(2, ny, nx)``, from the
        grains moved across each bond (``bond_flux``, one per slot, from its far cell to its near one).

        A bond that moves ``λ`` (a height over one cell) along ``-L e`` carries ``λ L`` of transport per unit
        area, a length squared: half is given to each of its cells. Summed over the cells it is the first moment
        of the height change, ``Σ (h - h0) r``, the centre of mass moved times the mass.
        """
        near, far, vector = self._transport
        n_cells = self.lines.n_cells
        half = 0.5 * bond_flux[self.graph.bonds]
        out = np.empty((2, n_cells))
        for k in range(2):
            w = half * vector[:, k]
            out[k] = np.bincount(near, w, n_cells) + np.bincount(far, w, n_cells)
        return out.reshape(2, *self.grid.mask.shape)

    def check(self, params, grid):
        """Raise ``ValueError`` unless this state was made for ``grid`` and the rule of ``params``."""
        if not self.grid.same_as(grid):
            raise ValueError("state was made for another grid: make one with SweepState.of(params, grid)")
        if int(params.neighbours) != self.neighbours or rule_of(params, grid) != self.rule:
            raise ValueError("state was made for other parameters: make one with SweepState.of(params, grid)")


def advance(h, params, grid, phases, alphas, w2g=1.0, frame_steps=(), state=None):
    """Turn the bucket through ``phases`` at tilts ``alphas`` (radians), projecting ``h`` in place at each step.

    ``w2g`` is ``ω²/g`` in the run's inverse length unit, one value or one per step; ``frame_steps``
    (increasing step indices) selects the surfaces to keep; ``state`` (:class:`SweepState`) is carried on from
    an earlier call, ``None`` makes a fresh one. Returns the :class:`~sandspin.models.surface.rules.StepStats` of
    these steps (every rule's ``advance`` takes and gives these, :mod:`sandspin.models.surface.rules`); its
    ``rounds`` are the rounds of each step, and with the exact line map its ``flux`` is the sand the steps
    carried (:meth:`SweepState.cell_flux` of the multipliers, added up over the steps).

    Raises
    ------
    RuntimeError
        If a step needs more than ``params.max_rounds`` rounds (or the paper's line map more than
        ``params.max_sweeps`` sweeps along a line).
    TypeError
        If ``w2g`` is an array of integers (step indices meant for ``frame_steps``).
    ValueError
        If ``h`` is not a writable C-contiguous float array of the grid's shape, or ``state`` was made for
        another grid or rule.
    """
    phases, alphas, w2gs, frame_steps, stats = step_arguments(h, grid, phases, alphas, w2g, frame_steps)
    state = state_for(SweepState, state, params, grid)
    bond_flux = np.zeros(state.lines.cells.shape[0])
    status = _kernel_sweep.advance(
        h.reshape(-1),
        state.lines,
        _kernel1d.Steps(phases=phases, alphas=alphas, w2gs=w2gs),
        state.rule,
        state.work,
        _kernel_sweep.Dual(
            forest=state.forest,
            graph=state.graph,
            work=state.dual_work,
            marked=np.empty(4 * state.lines.n_cells, dtype=np.int64),  # cells a move changed
            flux=bond_flux,
        ),
        stats.record(frame_steps),
    )
    if status < 0:
        raise RuntimeError(
            f"projection did not converge (max_rounds = {params.max_rounds} rounds of one step; with the paper's "
            f"line map, max_sweeps = {params.max_sweeps} sweeps along one line)"
        )
    if state.rule.exact:  # the paper's line map moves sand along lines by its own rule: no multipliers
        stats.flux = state.cell_flux(bond_flux)
    return stats


def violation(h, params, grid, phase, alpha, w2g=1.0):
    """The largest amount (in height) by which a bond step of ``h`` leaves its band at ``(phase, alpha)``."""
    lines = lines_of(grid, params.neighbours)
    rule = rule_of(params, grid)
    n_slots = lines.cells.shape[0]
    lo, hi = np.empty(n_slots), np.empty(n_slots)
    _kernel_sweep.all_bands(lines, w2g, phase, alpha, rule, lo, hi)
    flat = h.reshape(-1)
    last = np.zeros(n_slots, dtype=bool)
    last[lines.line_ptr[1:] - 1] = True
    near = lines.cells[~last]
    far = lines.cells[np.flatnonzero(~last) + 1]
    d = flat[far] - flat[near]
    return float(np.max(np.maximum(lo[~last] - d, d - hi[~last]), initial=-np.inf))


def stable(h, params, grid, phase, alpha, w2g=1.0):
    """Whether every bond of ``h`` lies in its band at ``(phase, alpha)``, to the rule's tolerance."""
    return violation(h, params, grid, phase, alpha, w2g) <= params.slope_tol * grid.spacing


def new_state(params, grid):
    """A fresh :class:`SweepState` for ``grid`` and the rule of ``params`` (what
    :mod:`sandspin.models.surface.rules` asks of a rule's stepping module)."""
    return SweepState.of(params, grid)
