"""The bond-clip 2D automaton (``rule = "bond-clip"``) against its references, the 1D model and conservation of mass."""

import math

import numpy as np
import pytest
import xarray as xr

from reference import automaton2d as ref
from reference.kinks import equivalent_radius
from sandspin import theory
from sandspin.models import diameter
from sandspin.models.diameter import _kernel as _kernel1d
from sandspin.models.surface.bondclip import _kernel as _kernel2d
from sandspin.models.surface.bondclip import rule as bondclip
from sandspin.models.surface.bondclip.options import BondClipOptions
from sandspin.models.surface.grid import Grid, initial_surface
from sandspin.params import Container, RunParams
from sandspin.params import SurfaceParams as _SurfaceParams


def SurfaceParams(**kw):  # noqa: N802  (this file tests the bond-clip rule: its parameters, that rule)
    return _SurfaceParams(**{"rule": "bond-clip", **kw})


SurfaceParams.from_attrs = _SurfaceParams.from_attrs

THETA_F = math.radians(34.0)
TAN_F = math.tan(THETA_F)
COS_F2 = 1.0 / (1.0 + TAN_F * TAN_F)


def test_cone_band_matches_a_search_over_normals():
    """Every bound the formula gives is where the normal leaves Coulomb's cone, where the cross slope allows one."""
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(300):
        n_e, n_cross = rng.uniform(-1.5, 1.5, 2)
        n_z = rng.uniform(0.2, 1.0)
        q = rng.uniform(-1.5, 1.5)
        lo, hi = _kernel2d.cone_band(-n_e, n_cross, n_z, q, TAN_F, COS_F2, 1.0, True)
        assert (lo, hi) == ref.cone_band(-n_e, n_cross, n_z, q, TAN_F, 1.0)
        lo_s, hi_s = ref.cone_band_by_search(n_e, n_cross, n_z, q, THETA_F)
        if n_z - q * n_cross <= 0.0 or (lo_s, hi_s) == (-math.inf, math.inf):
            # The cross slope itself is unstable: by choice the band of a cross slope the cone allows.
            assert lo <= hi
            continue
        for got, want in ((lo, lo_s), (hi, hi_s)):
            if math.isinf(want) or abs(want) > 1e4:
                assert math.isinf(got) or abs(got) > 1e4
            else:
                assert got == pytest.approx(want, rel=1e-5, abs=1e-6)
                checked += 1
    assert checked > 200  # most bounds are finite


def test_cone_band_without_cross_slope_or_sideways_load_is_eq3_bit_for_bit():
    """``sideways=False`` is the 1D band (Eq. 3 with the radial β), to the last bit."""
    for r in np.linspace(-3, 3, 61):
        for phase in np.radians([0, 37, 90, 180, 270, 301]):
            up_x = math.sin(math.radians(50)) * math.sin(phase)
            got = _kernel2d.cone_band(r - up_x, 0.7, math.cos(math.radians(50)), 0.4, TAN_F, COS_F2, 0.01, False)
            want = _kernel1d.band_one(r, 1.0, 0.01, up_x, 0.3, math.cos(math.radians(50)), TAN_F, 0)
            assert got == want


def test_cone_band_with_no_cross_slope_is_the_cone_cut_by_the_bond_plane():
    """With ``q = 0`` the cone is cut by the bond's own vertical plane: a band about the radial β,
    narrower than Eq. 3 by the angle γ of ``n_h`` out of that plane (cos θ' = cos θ_f / cos γ)."""
    n_e, n_cross, n_z = -0.3, 0.25, 0.8
    lo, hi = _kernel2d.cone_band(-n_e, n_cross, n_z, 0.0, TAN_F, COS_F2, 1.0, True)
    beta = math.atan2(-n_e, n_z)
    gamma = math.asin(n_cross / math.sqrt(n_e**2 + n_cross**2 + n_z**2))
    half = math.acos(math.cos(THETA_F) / math.cos(gamma))
    assert (lo, hi) == pytest.approx((math.tan(beta - half), math.tan(beta + half)), rel=1e-12)
    assert half < THETA_F


def test_one_row_without_sideways_motion_is_the_1d_model():
    """A one-cell-wide strip along a diameter with ``sideways=False`` gives the 1D profiles at every step."""
    n, dR = 60, 0.02
    p1 = RunParams(alpha=45, dR=dR, R_max=n * dR, fill=2.0)
    p2 = SurfaceParams(alpha=45, dR=dR, box=((2 * n + 1) * dR, dR), sideways=False, rule_options=BondClipOptions(0.0))
    grid = Grid.of(p2)
    h1, h2 = diameter.initial_profile(p1), initial_surface(p2, grid)
    np.testing.assert_array_equal(h2[1, 1:-1], h1)
    steps = 900
    phases = np.radians(90 + 0.6 * np.arange(1, steps + 1))
    alphas = np.full(steps, np.radians(45))
    record = diameter.advance(h1, p1, phases, alphas)
    stats = bondclip.advance(h2, p2, grid, phases, alphas, frame_steps=np.arange(steps))
    assert np.abs(stats.frames[:, 1, 1:-1] - record).max() <= 1e-9
    assert np.ptp(record[-300:], axis=0).max() > 0.05  # the strip really avalanched


def _small_case(alpha=45.0, radius=0.3, dR=0.05):
    p = SurfaceParams(alpha=alpha, dR=dR, R_max=radius)
    grid = Grid.of(p)
    return p, grid, initial_surface(p, grid)


@pytest.mark.parametrize("neighbours", [4, 8])
def test_kernel_matches_the_plain_reference_on_a_small_disk(neighbours):
    p, grid, h = _small_case()
    p = p.replace(dphi_deg=6.0, neighbours=neighbours)
    steps = 60
    phases = np.radians(90 + 6.0 * np.arange(1, steps + 1))
    stats = bondclip.advance(h.copy(), p, grid, phases, np.full(steps, np.radians(45)), frame_steps=np.arange(steps))
    assert stats.rounds.max() > 1  # it avalanched
    assert np.abs(stats.frames - _reference_frames(p, grid, h, phases)).max() <= 1e-12


def _steps(p, steps, dphi_deg=0.6):
    """Phases (from 90°, ``dphi_deg`` apart) and tilts (``p.alpha``) of ``steps`` steps, in radians."""
    return np.radians(90 + dphi_deg * np.arange(1, steps + 1)), np.full(steps, np.radians(p.alpha))


def _reference_frames(p, grid, h, phases, **options):
    return np.array(
        ref.run(
            h.tolist(),
            grid.mask.tolist(),
            grid.x_off,
            grid.y_off,
            grid.spacing,
            phases,
            math.radians(p.alpha),
            math.radians(p.theta_f),
            theta_stop=math.radians(p.theta_f - p.rule_options.stop_margin_deg),
            neighbours=p.neighbours,
            tol=p.slope_tol * grid.spacing,
            **options,
        )
    )


@pytest.mark.slow
def test_kernel_matches_the_plain_reference_on_a_larger_disk_at_1_and_2_threads():
    """Radius 1.5, ΔR 0.1, 8 neighbours: segments of up to 30 bonds, longer than a chunk (16), one rotation
    of 8° steps. Bonds, chunks and segments are found stable at every phase (and then skipped), and the
    surfaces are the reference's, and the same to the bit at 1 and at 2 threads."""
    import numba

    p, grid, h = _small_case(radius=1.5, dR=0.1)
    p = p.replace(dphi_deg=8.0, neighbours=8)
    steps = 45
    phases, alphas = _steps(p, steps, 8.0)
    runs = {}
    before = numba.get_num_threads()
    try:
        for threads in (1, 2):
            numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
            state = bondclip.KernelState.of(p, grid)
            stats = bondclip.advance(h.copy(), p, grid, phases, alphas, frame_steps=np.arange(steps), state=state)
            runs[threads] = stats, state
    finally:
        numba.set_num_threads(before)
    stats, state = runs[1]
    assert np.diff(state.lattice.seg_ptr).max() - 1 > _kernel2d._CHUNK
    marks = state.marks
    assert (marks.safe > 0).any() and (marks.chunk_safe > 0).any() and (marks.seg_safe > 0).any()
    assert stats.rounds.max() > 1 and np.ptp(stats.frames, axis=0).max() > 0.5  # it avalanched
    assert np.array_equal(runs[2][0].frames, stats.frames) and np.array_equal(runs[2][0].rounds, stats.rounds)
    assert np.abs(stats.frames - _reference_frames(p, grid, h, phases)).max() <= 1e-12


@pytest.mark.parametrize("w2g", [4.0, 0.25, (2 * math.pi) ** 2 / 9.80665])
def test_physical_run_is_the_dimensionless_one_at_the_same_positions_times_w2g(w2g):
    """At ``w2g = ω²/g`` a grid of spacing d and heights H is the dimensionless run of spacing d ω²/g and
    heights H ω²/g. With w2g a power of 2 every product is exact: 300 steps of avalanches agree to the bit.
    At 60 rpm (a bucket of radius 15 cm on a 12 mm grid) positions and slopes differ in the last bit, and
    one ulp of one cell grows into another avalanche within a few steps of this start (the automaton is a
    threshold one): there the first step, an avalanche of several rounds, agrees to 1e-12."""
    p, grid, _ = _small_case(radius=0.6)
    exact = math.frexp(w2g)[0] == 0.5
    d = 0.05 / w2g
    physical = Grid(grid.mask, grid.x_off, grid.y_off, d)
    dimensionless = Grid(grid.mask, grid.x_off, grid.y_off, d * w2g)
    h_phys = initial_surface(p, dimensionless) / w2g
    h_dim = h_phys * w2g
    phases, alphas = _steps(p, 300 if exact else 1, 6.0)
    phys = bondclip.advance(h_phys, p, physical, phases, alphas, w2g=w2g)
    dim = bondclip.advance(h_dim, p, dimensionless, phases, alphas)
    assert dim.rounds.max() > 5 and np.ptp(dim.h_max - dim.h_min) > 0.01  # it avalanched
    assert np.abs(h_phys * w2g - h_dim).max() <= 1e-12 * np.abs(h_dim).max()
    if exact:
        assert np.array_equal(h_phys * w2g, h_dim) and np.array_equal(phys.rounds, dim.rounds)


@pytest.mark.slow
def test_w2g_changing_at_every_step_matches_the_plain_reference():
    """ω²/g from 0.6 to 1.4 over 120 steps, one value per step (the kernel forgetting the bonds stable at
    every phase whenever it changes), in two calls sharing one state: the reference's surfaces to 1e-12."""
    p, grid, h = _small_case(radius=0.6)
    steps = half = 60
    phases, alphas = _steps(p, 2 * steps, 6.0)
    w2gs = np.linspace(0.6, 1.4, 2 * steps)
    state = bondclip.KernelState.of(p, grid)
    fast, frames, rounds = h.copy(), [], []
    for part in (slice(0, half), slice(half, 2 * half)):
        stats = bondclip.advance(
            fast, p, grid, phases[part], alphas[part], w2g=w2gs[part], frame_steps=np.arange(half), state=state
        )
        frames.append(stats.frames)
        rounds.append(stats.rounds)
    assert np.concatenate(rounds).max() > 1  # it avalanched
    assert np.abs(np.concatenate(frames) - _reference_frames(p, grid, h, phases, w2gs=w2gs)).max() <= 1e-12


def _same_stats(a, b):
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in ("h_min", "h_max", "frames", "rounds"))


def _in_two_calls(p, grid, h, phases, alphas, state_of, between=lambda h: None, w2gs=1.0):
    """Half the steps, ``between(h)``, the other half: each call with the state ``state_of()``; the second
    call's stats (every surface kept)."""
    half = phases.size // 2
    w2gs = np.broadcast_to(w2gs, phases.shape)
    bondclip.advance(h, p, grid, phases[:half], alphas[:half], w2gs[:half], state=state_of())
    between(h)
    return bondclip.advance(
        h, p, grid, phases[half:], alphas[half:], w2gs[half:], frame_steps=np.arange(half), state=state_of()
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    ("radius", "dR", "dphi_deg", "tilts", "w2gs", "marked"),
    [
        (1.0, 0.05, 0.6, (45.0, 45.0), (1.0, 1.0), 1),
        (2.0, 0.1, 8.0, (45.0, 45.0), (1.0, 1.0), 1000),
        (2.0, 0.1, 8.0, (45.0, 60.0), (1.0, 1.0), 1000),
        (2.0, 0.1, 8.0, (45.0, 45.0), (1.0, 1.3), 1000),
    ],
    ids=["radius-1", "radius-2", "radius-2-tilt-changed", "radius-2-w2g-changed"],
)
def test_one_call_equals_two_calls_sharing_a_state_and_two_with_fresh_states(radius, dR, dphi_deg, tilts, w2gs, marked):
    """The kernel's record of the bonds stable at every phase survives from one call to the next and only
    spares work: one call of N steps from the level start at α = 45°, two of N/2 sharing one
    :class:`KernelState` and two with fresh states give the same surfaces and rounds, to the bit; with the
    same tilt and ω²/g in both halves, or another in the second (where the marks must be forgotten). The
    first half leaves ``marked`` bonds or more marked stable at every phase since their cells last moved
    (few on the disk of radius 1, most of it fluid-like or close to; more than a third on that of radius
    2)."""
    p, grid, h = _small_case(radius=radius, dR=dR)
    steps = half = 300 if dphi_deg < 1 else 45
    phases = np.radians(90 + dphi_deg * np.arange(1, 2 * steps + 1))
    alphas = np.radians(np.repeat(tilts, steps))
    w2gs = np.repeat(w2gs, steps)
    whole_h, shared_h, fresh_h = h.copy(), h.copy(), h.copy()
    whole = bondclip.advance(whole_h, p, grid, phases, alphas, w2gs, frame_steps=np.arange(half, 2 * half))
    state = bondclip.KernelState.of(p, grid)
    carried = []
    shared = _in_two_calls(
        p, grid, shared_h, phases, alphas, lambda: state, lambda h: carried.append(_n_safe(state)), w2gs
    )
    fresh = _in_two_calls(p, grid, fresh_h, phases, alphas, lambda: bondclip.KernelState.of(p, grid), w2gs=w2gs)
    assert whole.rounds.max() > 1 and np.ptp(whole.frames, axis=0).max() > 0.05  # it avalanched
    assert carried[0] >= marked
    assert np.array_equal(shared_h, whole_h) and np.array_equal(fresh_h, whole_h)
    assert np.array_equal(shared.frames, whole.frames) and np.array_equal(shared.rounds, whole.rounds[half:])
    assert _same_stats(shared, fresh)


def _n_safe(state):
    """How many bonds are marked stable at every phase since their cells last moved."""
    return int((state.marks.safe > state.marks.bond_time).sum())


def _cell_with_every_bond_safe(state):
    """A cell of the mask all of whose bonds, and those whose cross slopes read it, are marked stable at every
    phase since their cells last moved: the kernel would look at none of them (``_kernel2d._mark_moved``)."""
    lat, marks = state.lattice, state.marks
    for c in np.flatnonzero(lat.mask):
        slots = np.array([lat.slot_of[d, c + s * lat.offs[d]] for d in range(lat.offs.size) for s in (0, 1, -1)])
        if (slots < 0).any():
            continue  # next to the wall
        bonds = np.concatenate([slots, slots - 1])
        bonds = bonds[~np.isin(bonds + 1, lat.seg_ptr)]  # no bond leaves the last cell of a segment
        if (marks.safe[bonds] > marks.bond_time[bonds]).all():
            return np.unravel_index(c, state.grid.mask.shape)
    raise AssertionError("no cell has every bond safe")


def test_a_surface_changed_between_calls_is_looked_at_anew():
    """A heap dropped, between two calls sharing a state, on a cell all of whose bonds were found stable at
    every phase: they are looked at again, and the result is that of a fresh state, to the bit."""
    p, grid, h = _small_case(radius=2.0, dR=0.1)
    phases, alphas = _steps(p, 90, 8.0)
    state = bondclip.KernelState.of(p, grid)
    dropped = []

    def drop(h):
        if not dropped:  # the first of the two runs, with the shared state: pick the cell
            dropped.append(_cell_with_every_bond_safe(state))
        h[dropped[0]] += 0.5

    shared_h, fresh_h = h.copy(), h.copy()
    shared = _in_two_calls(p, grid, shared_h, phases, alphas, lambda: state, drop)
    fresh = _in_two_calls(p, grid, fresh_h, phases, alphas, lambda: bondclip.KernelState.of(p, grid), drop)
    assert shared.h_max[dropped[0]] - shared.h_min[dropped[0]] > 0.1  # the heap slid
    assert _same_stats(shared, fresh) and np.array_equal(shared_h, fresh_h)


def test_advance_refuses_a_state_of_another_grid_or_rule_a_wrong_surface_and_step_indices_for_w2g():
    p, grid, h = _small_case()
    phases, alphas = _steps(p, 10)
    state = bondclip.KernelState.of(p, grid)
    other = Grid.of(p.replace(dR=0.06))
    with pytest.raises(ValueError, match="another grid"):
        bondclip.advance(initial_surface(p, other), p, other, phases, alphas, state=state)
    for other in (p.replace(neighbours=4), p.replace(theta_f=30.0), p.replace(slope_tol=1e-9)):
        with pytest.raises(ValueError, match="other parameters"):
            bondclip.advance(h.copy(), other, grid, phases, alphas, state=state)
    with pytest.raises(ValueError, match="C-contiguous float64 array of shape"):
        bondclip.advance(h[:-1].copy(), p, grid, phases, alphas)
    bondclip.advance(h.copy(), p, Grid.of(p), phases, alphas, state=state)  # an equal grid is fine
    with pytest.raises(TypeError, match="pass frame_steps=... by name"):
        bondclip.advance(h.copy(), p, grid, phases, alphas, np.arange(10))  # the former sixth argument


def test_the_kernel_has_one_signature_whatever_arrays_advance_is_given():
    """Scalar, per-step or read-only ω²/g, read-only or strided phases, frame steps as a tuple, a read-only
    mask: ``bondclip.advance`` hands the kernel writable C-contiguous copies of fixed dtypes, so it is
    compiled for one signature. (A second one, compiled in a process that loaded the parallel callees from
    Numba's cache, makes a cache entry that crashes the next process that loads it: Numba 0.68.)"""
    p, grid, h = _small_case()
    phases, alphas = _steps(p, 8)
    mask = grid.mask.copy()
    mask.flags.writeable = False
    read_only_grid = Grid(mask, grid.x_off, grid.y_off, grid.spacing)
    calls = [
        (grid, phases, {}),
        (grid, phases, {"w2g": np.full(8, 1.0), "frame_steps": (1, 3)}),
        (grid, np.broadcast_to(phases[:1], (8,)), {"w2g": np.broadcast_to(1.0, (8,))}),
        (read_only_grid, np.repeat(phases, 2)[::2], {"w2g": [1.0] * 8, "frame_steps": np.arange(8)[::2]}),
    ]
    for g, ph, options in calls:
        bondclip.advance(h.copy(), p, g, ph, alphas, **options)
    assert len(_kernel2d.advance.signatures) == 1, _kernel2d.advance.signatures
    for callee in (_kernel2d.relax, _kernel2d._relax_group, _kernel2d._relax_segment):
        assert len(callee.signatures) <= 1, callee.signatures  # none where advance came from the cache


def test_mass_is_conserved_and_nothing_leaves_the_container():
    p, grid, h = _small_case(radius=0.6)
    m0 = h[grid.mask].sum()
    steps = 20 * 60  # 20 rotations at 6° per step
    p = p.replace(dphi_deg=6.0)
    phases = np.radians(90 + 6.0 * np.arange(1, steps + 1))
    stats = bondclip.advance(h, p, grid, phases, np.full(steps, np.radians(45)))
    assert abs(h[grid.mask].sum() - m0) / m0 <= 1e-12
    assert np.all(h[~grid.mask] == 0.0)
    assert np.ptp(stats.h_max - stats.h_min) > 0.01


@pytest.mark.parametrize("alpha", [10.0, 30.0])
def test_surface_comes_to_rest_below_theta_f(alpha):
    """For α ≤ 30° the surface stops moving within three rotations: no fluid region, no kink."""
    from sandspin.kinks2d import find_kink

    p, grid, h = _small_case(alpha=alpha, radius=1.0)
    n = p.steps_per_rotation
    phases = np.radians(90 + 0.6 * np.arange(1, 4 * n + 1))
    bondclip.advance(h, p, grid, phases[: 3 * n], np.full(3 * n, np.radians(alpha)))
    stats = bondclip.advance(h, p, grid, phases[3 * n :], np.full(n, np.radians(alpha)))
    assert np.max(stats.h_max - stats.h_min) == 0.0
    assert find_kink(stats.h_max - stats.h_min, grid.mask, grid.x, grid.y) is None


def test_rectangle_with_the_axis_on_a_side_wall():
    box = Container.rectangle(2.0, 4.0, axis_x=-1.0)
    assert box.axis_on_wall
    mask, x_off, y_off = box.cells(0.5)
    assert mask.shape == (10, 6) and mask.sum() == 32
    # The first column of cells is half a cell from the axis, on the wall's side x > 0.
    assert (1 + x_off) * 0.5 == pytest.approx(0.25)
    assert (1 + y_off) * 0.5 == pytest.approx(-1.75)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: Container.disk(1.0, axis_x=1.5), "axis_x, axis_y = (1.5, 0) is out of range"),
        (lambda: Container.rectangle(1.0, 1.0, axis_y=0.6), "axis_x, axis_y = (0, 0.6) is out of range"),
        (lambda: Container("triangle"), "shape = 'triangle' is not allowed"),
        (lambda: Container.disk(-1.0), "radius = -1.0 is out of range"),
        (lambda: Container.rectangle(1.01, 1.0).cells(0.1), "width = 1.01 is not allowed"),
        (lambda: SurfaceParams(alpha=90), "alpha = 90 is out of range"),
        (lambda: SurfaceParams(dR=8.0), "R_max = 3.5 is out of range: allowed 8 <= R_max"),
        (lambda: SurfaceParams(max_rotations=0), "max_rotations = 0 is out of range"),
    ],
)
def test_bad_containers_and_parameters_are_refused_with_the_parameter_named(make, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        make()


def test_parameters_survive_the_attribute_round_trip():
    p = SurfaceParams(alpha=50, box=(4, 2), axis=(-2, 0), sideways=False)
    assert SurfaceParams.from_attrs(p.as_attrs()) == p


def test_inside_cone_passes_only_slopes_inside_the_band():
    """The kernel's shortcut for a stable bond: whenever it holds, the cone band holds the slope too."""
    rng = np.random.default_rng(11)
    passed = 0
    for _ in range(20000):
        b, n_cross = rng.uniform(-2, 2, 2)
        n_z = math.cos(math.radians(rng.uniform(0, 80)))
        s, q = rng.normal(0, 1.5, 2)
        if _kernel2d.inside_cone(s, q, b, n_cross, n_z, COS_F2):
            passed += 1
            lo, hi = _kernel2d.cone_band(b, n_cross, n_z, q, TAN_F, COS_F2, 1.0, True)
            assert lo < s < hi
    assert passed > 500


def test_stable_at_every_phase_passes_only_bonds_stable_at_every_phase():
    """Near-marginal normals around the mean n_h: the test never passes one that leaves the cone at some
    of 3600 phases, and passes nearly all that stay a degree inside it."""
    rng = np.random.default_rng(7)
    phases = np.radians(np.arange(3600) / 10)
    passed = wrong = inside = missed = 0
    for _ in range(1500):
        alpha = math.radians(rng.uniform(35, 70))
        sin_a, n_z = math.sin(alpha), math.cos(alpha)
        m = rng.uniform(0.5, 4.0) * np.array([math.cos(t := rng.uniform(0, 2 * np.pi)), math.sin(t)])
        e = np.array([math.cos(t := rng.uniform(0, 2 * np.pi)), math.sin(t)])
        p = np.array([-e[1], e[0]])
        normal = np.array([-m[0], -m[1], n_z]) + rng.normal(0, 0.3, 3)  # near n_h's mean over a rotation
        s, q = -(normal[:2] @ e) / normal[2], -(normal[:2] @ p) / normal[2]
        n_vec = np.array([*(-s * e - q * p), 1.0])
        n_h = np.stack([sin_a * np.sin(phases) - m[0], sin_a * np.cos(phases) - m[1], np.full(phases.size, n_z)])
        worst = math.acos(min(1.0, (n_vec @ n_h / np.linalg.norm(n_vec) / np.linalg.norm(n_h, axis=0)).min()))
        ok = _kernel2d.stable_at_every_phase(s, q, m[0], m[1], e[0], e[1], sin_a, n_z, COS_F2)
        passed += ok
        wrong += ok and worst > THETA_F
        if worst < THETA_F - math.radians(1.0):
            inside += 1
            missed += not ok
    assert passed > 100 and wrong == 0
    assert missed <= 0.02 * inside


def _single_cell_motion(margin_deg, rotations=4, alpha=45.0, x=0.9, y=1.2):
    """Motion per rotation of one cell's gradient ``(s_x, s_y)`` under the bond rule, with no lattice.

    Each direction in turn is clipped to its cone band given the other (the
    rule of the kernel): to the stopping band when it leaves the band of θ_f.
    """
    a = math.radians(alpha)
    tan_s = math.tan(THETA_F - math.radians(margin_deg))
    cos_s2 = 1.0 / (1.0 + tan_s * tan_s)
    s = [0.0, 0.0]
    motion = []
    for rot in range(rotations):
        moved = 0.0
        for k in range(600):
            phase = math.radians(90 + 0.6 * (rot * 600 + k + 1))
            n = (math.sin(a) * math.sin(phase) - x, math.sin(a) * math.cos(phase) - y, math.cos(a))
            for e, p in ((0, 1), (1, 0)):
                lo, hi = _kernel2d.cone_band(-n[e], n[p], n[2], s[p], TAN_F, COS_F2, 1.0, True)
                lo_s, hi_s = _kernel2d.cone_band(-n[e], n[p], n[2], s[p], tan_s, cos_s2, 1.0, True)
                new = s[e]
                if s[e] < lo:
                    new = lo_s if lo < lo_s <= hi else lo
                elif s[e] > hi:
                    new = hi_s if lo <= hi_s < hi else hi
                moved += abs(new - s[e])
                s[e] = new
        motion.append(moved)
    return motion


def test_bond_rule_cycles_without_a_stopping_margin_and_settles_with_one():
    """Where slopes stable at every phase exist (α = 45°, R = 1.5 > R_c^φ = 0.93), clipping each
    direction to exact marginality never settles; stopping 2° short of θ_f does (docs/model.md)."""
    exact = _single_cell_motion(0.0)
    assert exact[-1] > 0.05 and exact[-1] == pytest.approx(exact[-2], rel=1e-6)  # a limit cycle
    assert _single_cell_motion(2.0)[1:] == [0.0, 0.0, 0.0]


def test_a_2d_run_carries_the_surface_the_kink_and_the_parameters(tmp_path):
    """The kink's circle, fitted to the border of the fluid-like region, has that region's area (to the rms
    distance of the border from the circle plus one cell), and lies outside R_c^φ, inside which no gradient is
    stable at every phase."""
    from sandspin.simulate import run, save, summary

    p = SurfaceParams(alpha=60, dR=0.1, R_max=2.5, max_rotations=3, dphi_deg=3.0)
    ds = run(p, frames=4)
    assert ds.sizes["step"] == 4 and ds.attrs["kink"] == "circle"
    R_k, residual = float(ds.R_k), float(ds.kink_residual)
    assert R_k == pytest.approx(equivalent_radius(ds), abs=residual * R_k + p.dR)
    assert R_k > float(ds.R_c_phi) == pytest.approx(theory.azimuthal_critical_radius(60, 34))
    assert residual >= 0 and abs(ds.attrs["mass_drift"]) <= 1e-12
    assert np.isnan(ds.h.values[:, ~ds["mask"].values.astype(bool)]).all()
    # The kink borders the sand fluid-like in every rotation of the window (here all 3).
    assert ds.attrs["kink_window"] == 3 and int(ds.fluid_rotations.max()) == 3
    assert (ds.fluid_rotations.values[ds.fluid.values == 1] == 3).all()
    save(ds, tmp_path / "r.nc")
    back = xr.open_dataset(tmp_path / "r.nc")
    assert SurfaceParams.from_attrs(back.attrs) == p
    assert summary(back)["R_k"] == pytest.approx(R_k)


def test_cli_run2d_writes_the_run_and_figure_1_and_refuses_bad_input(tmp_path, capsys):
    """The command line reports what the API computes, writes the folder, and refuses bad input."""
    import json

    from sandspin.cli import main
    from sandspin.simulate import run, summary

    args = ["run2d", "--alpha", "50", "--dR", "0.25", "--R-max", "2", "--rotations", "2", "--dphi-deg", "6"]
    args += ["--rule", "bond-clip"]
    assert main([*args, "--out", str(tmp_path), "--frames", "3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("png", "pdf", "nc", "csv", "gif", "run"):
        assert (tmp_path / out["paths"][key].split("/")[-1]).stat().st_size > 0
    same = summary(run(SurfaceParams(alpha=50, dR=0.25, R_max=2, max_rotations=2, min_rotations=2, dphi_deg=6)))
    assert {k: v for k, v in out.items() if k != "paths"} == same
    assert out["R_c_phi"] == pytest.approx(theory.azimuthal_critical_radius(50, 34))
    assert main(["run2d", "--R-max", "-1"]) == 2
    assert "R_max = -1.0 is out of range" in capsys.readouterr().err
    assert main(["run2d", "--box", "2", "2", "--axis", "3", "0"]) == 2
    assert "axis_x, axis_y = (3, 0) is out of range" in capsys.readouterr().err
    assert main(["run2d", "--kink-rotations", "0"]) == 2
    assert "kink_rotations = 0 is out of range: allowed integer kink_rotations >= 1" in capsys.readouterr().err


def test_a_box_spun_about_an_axis_on_its_side_wall_has_a_kink_centred_on_that_wall():
    """The paper's rectangular box: the fluid-like region is a half disc on the wall through the axis, its
    radius that of half a circle of the region's area (to the border's rms distance plus one cell)."""
    from sandspin.simulate import run

    # The axis on the wall x = 0, halfway along it.
    ds = run(SurfaceParams(alpha=45, dR=0.1, box=(3.5, 7.0), axis=(-1.75, 0.0), max_rotations=6))
    assert ds.attrs["kink"] == "circle"
    R_k, residual = float(ds.R_k), float(ds.kink_residual)
    assert R_k == pytest.approx(equivalent_radius(ds, part=0.5), abs=residual * R_k + 0.1)
    assert R_k > float(ds.R_c_phi)
    assert abs(float(ds.kink_x0)) <= 3 * 0.1 and abs(float(ds.kink_y0)) <= 3 * 0.1  # centred on the wall
    fluid = ds.fluid.values.astype(bool)
    assert fluid[:, 1].any() and not fluid[:, -2].any()  # against the axis wall, not the far one
