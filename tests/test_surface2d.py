"""The 2D surface automaton against its references, the 1D model and conservation of mass."""

import math

import numpy as np
import pytest
import xarray as xr

from reference import automaton2d as ref
from sandspin import theory
from sandspin.models import _kernel1d, _kernel2d, automaton1d, automaton2d
from sandspin.params import RunParams
from sandspin.params2d import Container, SurfaceParams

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
    box = Container.rectangle((2 * n + 1) * dR, dR)
    p2 = SurfaceParams(alpha=45, dR=dR, container=box, sideways=False, stop_margin_deg=0.0)
    grid = automaton2d.Grid.of(p2)
    h1, h2 = automaton1d.initial_profile(p1), automaton2d.initial_surface(p2, grid)
    np.testing.assert_array_equal(h2[1, 1:-1], h1)
    steps = 900
    phases = np.radians(90 + 0.6 * np.arange(1, steps + 1))
    alphas = np.full(steps, np.radians(45))
    record = automaton1d.advance(h1, p1, phases, alphas)
    stats = automaton2d.advance(h2, p2, grid, phases, alphas, frame_steps=np.arange(steps))
    assert np.abs(stats.frames[:, 1, 1:-1] - record).max() <= 1e-9
    assert np.ptp(record[-300:], axis=0).max() > 0.05  # the strip really avalanched


def _small_case(alpha=45.0, radius=0.3, dR=0.05):
    p = SurfaceParams(alpha=alpha, dR=dR, container=Container.disk(radius))
    grid = automaton2d.Grid.of(p)
    return p, grid, automaton2d.initial_surface(p, grid)


@pytest.mark.parametrize("neighbours", [4, 8])
def test_kernel_matches_the_plain_reference_on_a_small_disk(neighbours):
    p, grid, h = _small_case()
    p = p.replace(dphi_deg=6.0, neighbours=neighbours)
    steps = 60
    phases = np.radians(90 + 6.0 * np.arange(1, steps + 1))
    stats = automaton2d.advance(h.copy(), p, grid, phases, np.full(steps, np.radians(45)), np.arange(steps))
    slow = ref.run(
        h.tolist(),
        grid.mask.tolist(),
        grid.x_off,
        grid.y_off,
        grid.dR,
        phases,
        math.radians(45),
        THETA_F,
        theta_stop=math.radians(p.theta_f - p.stop_margin_deg),
        neighbours=neighbours,
        tol=p.slope_tol * grid.dR,
    )
    assert stats.rounds.max() > 1  # it avalanched
    assert np.abs(stats.frames - np.array(slow)).max() <= 1e-12


def test_mass_is_conserved_and_nothing_leaves_the_container():
    p, grid, h = _small_case(radius=0.6)
    m0 = h[grid.mask].sum()
    steps = 20 * 60  # 20 rotations at 6° per step
    p = p.replace(dphi_deg=6.0)
    phases = np.radians(90 + 6.0 * np.arange(1, steps + 1))
    stats = automaton2d.advance(h, p, grid, phases, np.full(steps, np.radians(45)))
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
    automaton2d.advance(h, p, grid, phases[: 3 * n], np.full(3 * n, np.radians(alpha)))
    stats = automaton2d.advance(h, p, grid, phases[3 * n :], np.full(n, np.radians(alpha)))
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
        (lambda: SurfaceParams(dR=8.0), "dR = 8 is out of range"),
        (lambda: SurfaceParams(rotations=0), "rotations = 0 is out of range"),
    ],
)
def test_bad_containers_and_parameters_are_refused_with_the_parameter_named(make, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        make()


def test_parameters_survive_the_attribute_round_trip():
    p = SurfaceParams(alpha=50, container=Container.rectangle(4, 2, axis_x=-2), sideways=False)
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


def test_run2d_dataset_carries_the_surface_the_kink_and_the_parameters(tmp_path):
    from sandspin.simulate2d import run2d, save, summary2d

    p = SurfaceParams(alpha=60, dR=0.1, container=Container.disk(2.5), rotations=3, dphi_deg=3.0)
    ds = run2d(p, frames=4)
    assert ds.h_frames.sizes["frame"] == 4
    assert ds.attrs["kink"] == "circle" and 0 < ds.attrs["R_k"] < 2.5
    assert ds.attrs["kink_residual"] >= 0 and abs(ds.attrs["mass_drift"]) <= 1e-12
    assert int(ds.fluid.sum()) > 0 and np.isnan(ds.h.values[~ds["mask"].values.astype(bool)]).all()
    # The kink borders the sand fluid-like in every rotation of the window (here all 3).
    assert ds.attrs["kink_window"] == 3 and int(ds.fluid_rotations.max()) == 3
    assert (ds.fluid_rotations.values[ds.fluid.values == 1] == 3).all()
    save(ds, tmp_path / "r.nc")
    back = xr.open_dataset(tmp_path / "r.nc")
    assert SurfaceParams.from_attrs(back.attrs) == p
    assert summary2d(back)["R_k"] == pytest.approx(ds.attrs["R_k"])


def test_cli_run2d_writes_the_run_and_figure_1_and_refuses_bad_input(tmp_path, capsys):
    import json

    from sandspin.cli import main

    args = ["run2d", "--alpha", "50", "--dR", "0.25", "--radius", "2", "--rotations", "2", "--dphi-deg", "6"]
    assert main([*args, "--out", str(tmp_path), "--frames", "3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("png", "pdf", "nc", "csv", "gif", "run"):
        assert (tmp_path / out["paths"][key].split("/")[-1]).stat().st_size > 0
    assert out["kink"] in ("circle", "none")
    assert out["R_c_phi"] == pytest.approx(theory.azimuthal_critical_radius(50, 34))
    assert main(["run2d", "--radius", "-1"]) == 2
    assert "radius = -1.0 is out of range" in capsys.readouterr().err
    assert main(["run2d", "--box", "2", "2", "--axis", "3", "0"]) == 2
    assert "axis_x, axis_y = (3, 0) is out of range" in capsys.readouterr().err
    with pytest.raises(SystemExit) as stop:
        main(["run2d", "--kink-rotations", "0"])
    assert stop.value.code == 2
    assert "kink_rotations = 0 is out of range: allowed integer kink_rotations >= 1" in capsys.readouterr().err


def test_a_box_spun_about_an_axis_on_its_side_wall_has_a_kink_centred_on_that_wall():
    """The paper's rectangular box: the fluid-like region is a half disc on the wall through the axis."""
    from sandspin.simulate2d import run2d

    box = Container.rectangle(3.5, 7.0, axis_x=-1.75)  # the axis on the wall x = 0, halfway along it
    ds = run2d(SurfaceParams(alpha=45, dR=0.1, container=box, rotations=6))
    a = ds.attrs
    assert a["kink"] == "circle" and 1.0 < a["R_k"] < 2.5
    assert abs(a["kink_x0"]) <= 3 * 0.1 and abs(a["kink_y0"]) <= 3 * 0.1  # centred on the wall
    fluid = ds.fluid.values.astype(bool)
    assert fluid[:, 1].any() and not fluid[:, -2].any()  # against the axis wall, not the far one
