"""The whole surface as a sweeping process (``sandspin.models.surface.projection``): bands, projection, rule.

References: ``tests/reference/sweeping2d.py`` (bands by a search over normals, the projection by a
general QP solver) and the 1D automaton (``sandspin.models.diameter``).
"""

import math

import numpy as np
import pytest

from reference import sweeping2d as ref
from reference.kinks import equivalent_radius
from sandspin.models import diameter
from sandspin.models.diameter import _kernel as _kernel1d
from sandspin.models.surface.bondclip.options import BondClipOptions
from sandspin.models.surface.grid import Grid, initial_surface
from sandspin.models.surface.projection import _kernel_dual, _kernel_sweep
from sandspin.models.surface.projection import rule as projection
from sandspin.models.surface.projection.options import ProjectionOptions
from sandspin.params import RunParams, SurfaceParams


def _steps(alpha, steps, dphi_deg=0.6, start=1):
    phases = np.radians(90 + dphi_deg * np.arange(start, start + steps))
    return phases, np.full(steps, np.radians(alpha))


@pytest.mark.parametrize("seed", range(4))
def test_direction_band_is_the_slopes_that_coulombs_cone_allows(seed):
    """The closed form (cone projected on the bond's vertical plane) against a search over tangent planes."""
    rng = np.random.default_rng(seed)
    theta = math.radians(34)
    for _ in range(10):
        n = np.array([rng.normal(0, 0.8), rng.normal(0, 0.8), rng.uniform(0.3, 1.0)])
        angle = rng.uniform(0, 2 * math.pi)
        e = (math.cos(angle), math.sin(angle))
        # The kernel's arguments: n_h = (up_x - X, up_y - Y, cos α) with X, Y the midpoint (w2g = 1).
        up_x, up_y, X, Y = 0.3, -0.2, 0.3 - n[0], -0.2 - n[1]
        along, across = X * e[0] + Y * e[1], -X * e[1] + Y * e[0]
        lo, hi = _kernel_sweep.direction_band(
            along, across, e[0], e[1], 1.0, 1.0, up_x, up_y, n[2], math.tan(theta), math.sin(theta), True
        )
        want = ref.direction_band_by_search(n, e, theta)
        for got, expected in zip((lo, hi), want, strict=True):
            if math.isinf(expected):
                assert got == expected or abs(got) > 1e3
            else:
                assert got == pytest.approx(expected, abs=1e-7 * max(1.0, abs(expected)))


def test_without_sideways_motion_the_band_is_eq3():
    """With sideways motion off a bond along +x gets the 1D band (``band_one``) to the bit."""
    t, s = math.tan(math.radians(34)), math.sin(math.radians(34))
    for r in np.linspace(-2, 2, 41):
        for phase in np.radians([0, 37, 90, 200, 270]):
            up_x, up_y = math.sin(math.radians(45)) * math.sin(phase), math.sin(math.radians(45)) * math.cos(phase)
            got = _kernel_sweep.direction_band(
                r, 0.7, 1.0, 0.0, 0.05, 1.0, up_x, up_y, math.cos(math.radians(45)), t, s, False
            )
            want = _kernel1d.band_one(r, 1.0, 0.05, up_x, up_y, math.cos(math.radians(45)), t, 0)
            assert got == want


def _disk(alpha=45.0, dR=0.25, radius=1.5, **kw):
    p = SurfaceParams(alpha=alpha, dR=dR, R_max=radius, **kw)
    grid = Grid.of(p)
    return p, grid, initial_surface(p, grid)


@pytest.mark.parametrize("alpha", [45.0, 60.0, 80.0])
def test_each_step_is_the_projection_a_qp_solver_finds(alpha):
    """From the surfaces of a run, one step of the kernel and Clarabel's QP agree to its accuracy."""
    p, grid, h = _disk(alpha)
    phases, alphas = _steps(alpha, 40)
    state = projection.SweepState.of(p, grid)
    stats = projection.advance(h, p, grid, phases, alphas, frame_steps=np.arange(40), state=state)
    for k in (0, 1, 20, 39):
        before = initial_surface(p, grid) if k == 0 else stats.frames[k - 1]
        want = ref.project_by_qp(before, grid.mask, ref.bands(grid, 8, phases[k], alphas[k], math.radians(34)))
        moved = np.abs(before - stats.frames[k]).max()
        assert moved > 1e-4 or k > 0  # the first step avalanches
        assert np.abs(stats.frames[k] - want)[grid.mask].max() <= 1e-6  # Clarabel solves to about 1e-8


def test_a_step_meets_the_karush_kuhn_tucker_conditions():
    """The multipliers the kernel keeps certify its surface: h - h0 is the divergence of grains moved across
    bonds at their bounds, each of its bound's sign, and every bond is within its band."""
    p, grid, h = _disk(60.0, dR=0.1, radius=2.0)
    state = projection.SweepState.of(p, grid)
    phases, alphas = _steps(60.0, 301)
    projection.advance(h, p, grid, phases[:300], alphas[:300], state=state)
    h0 = h.copy()
    projection.advance(h, p, grid, phases[300:], alphas[300:], state=state)
    lam, side, g = state.forest.lam, state.forest.side, state.graph
    change = np.zeros(h.size)
    np.add.at(change, g.near[g.bonds], lam[g.bonds])
    np.add.at(change, g.far[g.bonds], -lam[g.bonds])
    assert np.abs(change - (h - h0).reshape(-1)).max() <= 1e-12
    held = side[g.bonds] != 0
    assert held.sum() > 50  # a real avalanche
    assert (lam[g.bonds][~held] == 0).all()
    assert (lam[g.bonds] * side[g.bonds] >= -1e-12).all()
    assert projection.violation(h, p, grid, phases[300], alphas[300]) <= p.slope_tol * p.dR
    lo, hi = np.empty(side.size), np.empty(side.size)
    _kernel_sweep.all_bands(state.lines, 1.0, phases[300], alphas[300], state.rule, lo, hi)
    step = h.reshape(-1)[g.far[g.bonds]] - h.reshape(-1)[g.near[g.bonds]]
    bound = np.where(side[g.bonds] > 0, hi[g.bonds], lo[g.bonds])
    assert np.abs(step - bound)[held].max() <= 1e-12


def _first_moment(dh, grid):
    """``Σ Δh (x, y)`` over the container: the centre of mass moved, times the mass (per unit cell area)."""
    x, y = np.meshgrid(grid.x, grid.y)
    inside = grid.mask
    return np.array([(dh * x)[inside].sum(), (dh * y)[inside].sum()])


@pytest.mark.parametrize("angles", [{}, {"theta_start": 38.0, "theta_stop": 32.0}])
def test_the_sand_carried_moves_the_centre_of_mass_as_far_as_the_surface_does(angles):
    """The flux, added up over many steps, carries the first moment of the height change to rounding: each
    step's multipliers are those of its own move (with two angles a step in which nothing topples moves no
    grain, however its forest was left)."""
    p, grid, h = _disk(60.0, dR=0.1, radius=2.0, **angles)
    state = projection.SweepState.of(p, grid)
    phases, alphas = _steps(60.0, 400)
    projection.advance(h, p, grid, phases[:200], alphas[:200], state=state)
    h0 = h.copy()
    stats = projection.advance(h, p, grid, phases[200:], alphas[200:], state=state)
    moment = _first_moment(h - h0, grid)
    carried = stats.flux[:, grid.mask].sum(axis=1)
    assert np.abs(moment).max() > 1e-2  # the avalanches carry sand a long way
    assert np.abs(carried - moment).max() <= 1e-10 * np.abs(moment).max()
    assert (stats.flux[:, ~grid.mask] == 0).all()


def test_one_steps_flux_is_that_of_the_qp_solvers_multipliers():
    """Bond by bond, against Clarabel's dual solution: the grains moved across each bond held at its upper bound
    go from its far cell to its near one, those at its lower bound the other way."""
    p, grid, h = _disk(45.0)
    state = projection.SweepState.of(p, grid)
    phases, alphas = _steps(45.0, 21)
    projection.advance(h, p, grid, phases[:20], alphas[:20], state=state)
    before = h.copy()
    stats = projection.advance(h, p, grid, phases[20:], alphas[20:], state=state)
    bonds = ref.bands(grid, 8, phases[20], alphas[20], math.radians(34))
    after, lam = ref.project_by_qp(before, grid.mask, bonds, multipliers=True)
    flat = after.reshape(-1)
    near, far = np.array([b[0] for b in bonds]), np.array([b[1] for b in bonds])
    upper = np.abs(flat[far] - flat[near] - np.array([b[3] for b in bonds])) < 1e-6
    signed = 0.5 * np.where(upper, lam, -lam)  # the QP's objective is Σ (h - h0)², twice the kernel's
    nx = grid.mask.shape[1]
    dj, di = np.divmod(near - far + nx + 1, nx)  # far cell to near cell, in cells: (di, dj) in -1..1, plus 1
    step = np.stack([di - 1, dj - 1], axis=1) * grid.spacing
    want = np.zeros((2, h.size))
    for k in range(2):
        np.add.at(want[k], near, 0.5 * signed * step[:, k])
        np.add.at(want[k], far, 0.5 * signed * step[:, k])
    assert np.abs(signed).max() > 1e-4  # the step moves sand
    assert np.abs(stats.flux.reshape(2, -1) - want).max() <= 1e-6  # Clarabel solves to about 1e-8


def test_a_restored_forest_is_indexed_as_the_steps_left_it():
    """A checkpoint keeps the forest's state alone; its indexes rebuilt from it are those the steps kept (the
    list of held bonds up to order), and the run goes on to the same surface to the bit."""
    p, grid, h = _disk(60.0, dR=0.1, radius=2.0)
    phases, alphas = _steps(60.0, 400)
    state = projection.SweepState.of(p, grid)
    projection.advance(h, p, grid, phases[:300], alphas[:300], state=state)
    f, g = state.forest, state.graph
    n = f.count[0]
    assert n > 50 and set(f.members[:n]) == set(np.flatnonzero(f.side))
    assert (f.place[f.members[:n]] == np.arange(n)).all()
    for c in np.flatnonzero(f.deg):
        for q in range(f.deg[c]):
            assert {c, f.nbr[c, q]} == {g.near[f.adj[c, q]], g.far[f.adj[c, q]]}
    fresh = projection.SweepState.of(p, grid)
    fresh.restore({k: v.copy() for k, v in state.arrays().items()})
    assert fresh.forest.count[0] == n and set(fresh.forest.members[:n]) == set(f.members[:n])
    listed = np.arange(f.nbr.shape[1]) < f.deg[:, None]  # beyond deg[c]: what earlier bonds left
    np.testing.assert_array_equal(fresh.forest.nbr[listed], f.nbr[listed])
    h_restored = h.copy()
    projection.advance(h, p, grid, phases[300:], alphas[300:], state=state)
    projection.advance(h_restored, p, grid, phases[300:], alphas[300:], state=fresh)
    assert np.array_equal(h_restored, h)


def test_every_step_ends_stable_with_theta_f_alone_and_mass_is_kept():
    """No stopping margin: after every step of 20 rotations every bond lies in its band, and Σh stays."""
    p, grid, h = _disk(45.0, dR=0.2, radius=2.0)
    mass = h[grid.mask].sum()
    state = projection.SweepState.of(p, grid)
    steps = 20 * 600
    phases, alphas = _steps(45.0, steps)
    for start in range(0, steps, 600):
        stats = projection.advance(
            h,
            p,
            grid,
            phases[start : start + 600],
            alphas[start : start + 600],
            frame_steps=np.arange(0, 600, 50),
            state=state,
        )
        for f, k in enumerate(range(0, 600, 50)):
            assert projection.violation(stats.frames[f], p, grid, phases[start + k], alphas[start + k]) <= 1e-12
    assert abs(h[grid.mask].sum() - mass) / mass <= 1e-12
    assert stats.rounds.max() <= 3


def test_below_the_threshold_the_surface_settles_and_its_creep_dies_out():
    """At α = 30° < θ_f spinning up moves sand outwards in the first rotation; after it the surface only creeps,
    less in each rotation (bonds left exactly at their bounds are pushed by the band's turn, ever less as the
    surface nears one stable at every phase; docs/model.md)."""
    p, grid, h = _disk(30.0, dR=0.1, radius=2.0)
    moves = []
    for r in range(6):
        before = h.copy()
        projection.advance(h, p, grid, *_steps(30.0, 600, start=1 + 600 * r))
        moves.append(np.abs(h - before).max())
    assert moves[0] > 0.5
    assert all(b < a for a, b in zip(moves[1:], moves[2:], strict=False))
    assert moves[-1] < 1e-3 * moves[0]
    # Creep is not flow: the run finds no fluid-like region and no kink (fluid_between's floor, 1 % of a cell).
    from sandspin.simulate import run

    ds = run(p.replace(max_rotations=12, kink_rotations=4))
    assert float(ds.R_k) == 0.0 and not ds.fluid.values.any()
    assert 0.0 < float(ds.height_range.max()) < 0.01 * p.dR


def _strip(line_map, n=60, dR=0.02, alpha=45.0):
    p1 = RunParams(alpha=alpha, dR=dR, R_max=n * dR, fill=2.0)
    p2 = SurfaceParams(
        alpha=alpha, dR=dR, box=((2 * n + 1) * dR, dR), sideways=False, rule_options=ProjectionOptions(line_map)
    )
    grid = Grid.of(p2)
    return p1, p2, grid


def test_one_row_with_the_papers_line_map_is_the_1d_model():
    p1, p2, grid = _strip("paper")
    h1, h2 = diameter.initial_profile(p1), initial_surface(p2, grid)
    np.testing.assert_array_equal(h2[1, 1:-1], h1)
    steps = 900
    phases, alphas = _steps(45.0, steps)
    record = diameter.advance(h1, p1, phases, alphas)
    stats = projection.advance(h2, p2, grid, phases, alphas, frame_steps=np.arange(steps))
    assert np.abs(stats.frames[:, 1, 1:-1] - record).max() <= 1e-12
    assert np.ptp(record[-300:], axis=0).max() > 0.05  # the strip really avalanched


def test_the_exact_line_map_conserves_mass_and_differs_from_the_papers_rule():
    """Along one row the exact projection is another map than the paper's topples: both keep the mass."""
    _, p, grid = _strip("exact")
    _, q, _ = _strip("paper")
    phases, alphas = _steps(45.0, 300)
    h, k = initial_surface(p, grid), initial_surface(q, grid)
    projection.advance(h, p, grid, phases, alphas)
    projection.advance(k, q, grid, phases, alphas)
    assert abs(h.sum() - k.sum()) <= 1e-12 * abs(k.sum())
    assert np.abs(h - k).max() > 1e-3


def test_a_state_is_for_one_grid_and_rule():
    p, grid, h = _disk()
    state = projection.SweepState.of(p, grid)
    with pytest.raises(ValueError, match="other parameters"):
        projection.advance(h, p.replace(theta_f=30.0), grid, *_steps(45.0, 2), state=state)
    with pytest.raises(ValueError, match="another grid"):
        q = p.replace(R_max=1.0)
        projection.advance(initial_surface(q, Grid.of(q)), q, Grid.of(q), *_steps(45.0, 2), state=state)


def test_rule_options_are_checked():
    from sandspin._validate import ParameterError

    assert SurfaceParams().rule_options == ProjectionOptions(line_map="exact")
    assert SurfaceParams(rule="bond-clip").rule_options == BondClipOptions(stop_margin_deg=2.0)
    with pytest.raises(ParameterError, match="rule = 'clip' is not allowed"):
        SurfaceParams(rule="clip")
    with pytest.raises(ParameterError, match="line_map"):
        SurfaceParams(rule_options=ProjectionOptions(line_map="nearest"))
    with pytest.raises(ParameterError, match="rule_options = .* is not allowed: give ProjectionOptions"):
        SurfaceParams(rule_options=BondClipOptions())
    with pytest.raises(
        ParameterError, match=r"stop_margin_deg = 40.0 is out of range: allowed 0 <= stop_margin_deg < 34"
    ):
        SurfaceParams(rule="bond-clip", rule_options=BondClipOptions(40.0))


def test_the_rule_options_of_earlier_versions_still_work_with_a_warning():
    """``line_map=`` and ``stop_margin_deg=`` (and reading them) warn for one release, and mean what they meant."""
    from sandspin._validate import ParameterError

    with pytest.warns(DeprecationWarning, match="line_map= is deprecated"):
        p = SurfaceParams(line_map="paper")
    assert p.rule_options == ProjectionOptions("paper")
    with pytest.warns(DeprecationWarning, match="params.line_map is deprecated"):
        assert p.line_map == "paper"
    with pytest.warns(DeprecationWarning):
        assert SurfaceParams(rule="bond-clip", stop_margin_deg=1.0).rule_options == BondClipOptions(1.0)
    with pytest.warns(DeprecationWarning), pytest.raises(ParameterError, match="stop_margin_deg = 2 is out of range"):
        SurfaceParams(stop_margin_deg=2.0)
    assert p.replace(alpha=50).rule_options == p.rule_options


@pytest.mark.slow
def test_the_default_rule_gives_a_circle_about_the_axis_and_a_half_disc_on_a_side_wall():
    """Two runs of the projection rule (ΔR = 0.1, the default 50 rotations): the fluid-like region is a disk centred
    on the axis, and in the paper's rectangular box spun about a point of its wall, half a disk on that wall;
    each circle's radius is that of its region's area to the border's rms distance plus one cell."""
    from sandspin.simulate import run

    disk = run(SurfaceParams(alpha=45, dR=0.1))
    box = run(SurfaceParams(alpha=45, dR=0.1, box=(3.5, 7.0), axis=(-1.75, 0.0)))
    for ds, part in ((disk, 1.0), (box, 0.5)):
        assert ds.attrs["kink"] == "circle"
        R_k, residual = float(ds.R_k), float(ds.kink_residual)
        assert residual < 0.05
        assert R_k == pytest.approx(equivalent_radius(ds, part), abs=residual * R_k + 0.1)
        assert math.hypot(float(ds.kink_x0), float(ds.kink_y0)) <= 0.1  # within a cell of the axis
    assert float(disk.R_k) > float(disk.R_c_phi)
    fluid = box.fluid.values.astype(bool)
    assert fluid[:, 1].any() and not fluid[:, -2].any()  # against the axis wall, not the far one


def _rooted_tree(forest, graph, root):
    """The cells of ``root``'s tree in breadth-first order from it, and each cell's bond to its parent."""
    order, parent = [root], {root: -1}
    for v in order:
        for q in range(forest.deg[v]):
            w = int(forest.nbr[v, q])
            if w not in parent:
                parent[w] = int(forest.adj[v, q])
                order.append(w)
    return order, parent


def _first_to_vanish(forest, graph, h, h0, order, parent, entry, sign):
    """The tree's bonds whose multiplier reaches zero as grains enter the tree at ``entry`` (``sign`` 1; -1: leave
    it), by the grains that takes (docs/performance.md, "What the target needs", fact 3), checking on the way that
    each multiplier is ± (|S| L + K) over its child's subtree S, with L the tree's level and K the sum of
    ``offset - h0`` over S.

    A bond off the path from ``entry`` to the root reaches zero when L reaches ``-K / |S|``; a bond on it, when
    ``|S| L + K`` less the grains that crossed it reaches zero.
    """
    n, root = len(order), order[0]
    subtree = {v: {v} for v in order}
    for v in reversed(order[1:]):
        s = parent[v]
        subtree[graph.near[s] + graph.far[s] - v] |= subtree[v]
    level = h[root]
    times = {}
    for v in order[1:]:
        s, cells = parent[v], subtree[v]
        k = sum(h[u] - level - h0[u] for u in cells)
        toward_near = 1.0 if graph.near[s] in cells else -1.0
        assert forest.lam[s] == pytest.approx(toward_near * (len(cells) * level + k), abs=1e-12)
        rate = sign * (len(cells) / n - (entry in cells))  # of |S| L + K - (grains across), per grain
        t = (len(cells) * level + k) / -rate if entry in cells else sign * n * (-k / len(cells) - level)
        if t > 0 and forest.side[s] * toward_near * rate < 0:
            times[s] = t
    return sorted(times.items(), key=lambda item: item[1])


@pytest.mark.parametrize("alpha", [60.0, 75.0])
def test_the_bond_a_move_drops_is_the_one_whose_critical_level_the_tree_reaches_first(alpha):
    """A tree's multipliers are affine in its level, and the first to vanish is predicted without walking the tree.

    From a step's forest, grains are brought into (or out of) its largest trees at a cell of the rim, across a bond
    to a cell outside the forest, just past the amount at which the first multiplier vanishes; the kernel's move
    (``_kernel_dual._bring_to_bound``) then drops that bond and links the one it brought to its bound.
    """
    p, grid, h = _disk(alpha, dR=0.1, radius=2.0)
    state = projection.SweepState.of(p, grid)
    phases, alphas = _steps(alpha, 301)
    projection.advance(h, p, grid, phases, alphas, state=state)
    f, g = state.forest, state.graph
    trees, seen = [], set()
    for c in np.flatnonzero(f.deg):
        if c not in seen:
            cells = _rooted_tree(f, g, int(c))[0]
            seen.update(cells)
            trees.append(_rooted_tree(f, g, min(cells)))  # rooted at its lowest cell
    cases = []
    for order, parent in sorted(trees, key=lambda tree: -len(tree[0]))[:8]:
        rim = [  # bonds s from v to a lone cell; a move of s above its band raises near, lowers far
            (v, s, 1 if g.near[s] == v else -1)
            for v in order
            for s in g.cell_bonds[v, : g.cell_nb[v]]
            if f.side[s] == 0 and f.deg[g.near[s] + g.far[s] - v] == 0
        ]
        cases += [(order, parent, *rim[k]) for k in range(0, len(rim), max(1, len(rim) // 2))][:2]
    assert len(cases) >= 6 and len(cases[0][0]) > 100
    kept = {k: v.copy() for k, v in state.arrays().items()}
    checked = 0
    for order, parent, entry, b, sign in cases:
        fresh = projection.SweepState.of(p, grid)
        fresh.restore(kept)  # copied into the fresh state's own arrays
        flat, h0 = h.reshape(-1).copy(), state.dual_work.h0.copy()
        assert abs(sum(flat[v] - h0[v] for v in order)) <= 1e-12  # every tree ends a step balanced
        vanishing = _first_to_vanish(fresh.forest, g, flat, h0, order, parent, entry, sign)
        if len(vanishing) < 2:
            continue
        (first, t1), (_, t2) = vanishing[:2]
        grains = t1 + min(1e-3 * t1, 0.5 * (t2 - t1))
        lo, hi = state.work.lo.copy(), state.work.hi.copy()
        hi[b] = flat[g.far[b]] - flat[g.near[b]] - grains * (1.0 / len(order) + 1.0)  # the other tree: a lone cell
        held = set(np.flatnonzero(fresh.forest.side))
        marked = np.empty(4 * flat.size, np.int64)
        assert _kernel_dual._bring_to_bound(b, 1, flat, lo, hi, fresh.forest, g, fresh.dual_work, marked) >= 0
        after = set(np.flatnonzero(fresh.forest.side))
        assert held - after == {first}
        assert after - held == {b}
        checked += 1
    assert checked >= 4
