"""The DEM pipeline end to end on a few hundred grains (the validation runs are in docs/validation.md)."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from reference import clearance as reference_clearance
from sandspin import theory
from sandspin.dem import analysis
from sandspin.dem.engine import available
from sandspin.dem.params import DEMMaterial, DEMRun
from sandspin.simulate import json_number
from sandspin.simulate import run as run_automaton

needs_lammps = pytest.mark.skipif(not available(), reason='LAMMPS is not installed: pip install "sandspin[dem]"')
pytestmark = pytest.mark.dem

TINY = DEMRun(
    grains=300, radius_cm=1.5, rotations=1, settle_s=0.15, tilt_s=0.05, spinup_s=0.05, snapshots_per_rotation=4
)


def test_bucket_frame_removes_the_rotation():
    """A grain carried round with the bucket has no velocity relative to it, wherever it is."""
    omega, theta = 20.0, 0.7
    x, y = np.array([0.01, -0.02]), np.array([0.03, 0.005])
    vx, vy = -omega * y, omega * x  # rigid rotation about +z
    xb, yb, vxb, vyb = analysis.bucket_frame(x, y, vx, vy, theta, omega)
    np.testing.assert_allclose(np.hypot(xb, yb), np.hypot(x, y))
    np.testing.assert_allclose([vxb, vyb], 0.0, atol=1e-15)


def test_border_of_the_mobile_region():
    r = np.arange(10) + 0.5
    assert analysis._border(r, np.array([1, 1, 0.8, 0.6, 0.4, 0.1, 0, 0, 0, 0.0])) == pytest.approx(4.0)  # 0.6 -> 0.4
    assert analysis._border(r, np.zeros(10)) == 0.0
    assert math.isnan(analysis._border(r, np.ones(10)))
    # the axis itself barely moves: a fluid ring next to it is enough
    assert analysis._border(r, np.array([0.2, 0.4, 0.8, 0.9, 0.8, 0.3, 0, 0, 0, 0.0])) == pytest.approx(4.5 + 0.3 / 0.5)


def test_bad_dem_parameters():
    with pytest.raises(ValueError, match="radius_cm = 0.5 is out of range: allowed at least 4 grain diameters"):
        DEMRun(radius_cm=0.5)
    with pytest.raises(ValueError, match="friction = -1 is out of range"):
        DEMMaterial(friction=-1)


def test_a_frictionless_side_wall_keeps_the_floors_friction():
    """The curved wall loses its sliding and rolling friction, the floor keeps the material's; by default the
    bucket is the one region it always was (old runs resume on the same script)."""
    from sandspin.dem.bucket import _physics

    plain = _physics(TINY, "0.0")
    assert "region bucket cylinder" in plain and "open 2 units box" in plain and "region side" not in plain
    script = _physics(TINY.replace(frictionless_side_wall=True), "0.0").splitlines()
    fixes = {line.split()[1]: line for line in script if line.startswith("fix") and "wall/gran/region" in line}
    regions = {line.split()[1]: line for line in script if line.startswith("region")}
    assert "open 2 open 3" in regions["floor"] and "open 1 open 2" in regions["side"]  # lower cap; curved side
    assert TINY.material.contact_model() in fixes["floor"]
    assert "mindlin NULL 1.0 0 " in fixes["side"] and "rolling sds 1000 0.5 0 " in fixes["side"]
    assert all("rotate v_theta" in line for line in regions.values())  # both turn with the bucket
    with pytest.raises(ValueError, match="frictionless_side_wall = 'yes' is not allowed: give True or False"):
        DEMRun(frictionless_side_wall="yes")


@pytest.mark.slow
@needs_lammps
def test_a_bucket_with_a_frictionless_side_wall_runs(tmp_path):
    from sandspin.dem.bucket import run_bucket

    snaps = run_bucket(TINY.replace(frictionless_side_wall=True), tmp_path)
    assert snaps.attrs["frictionless_side_wall"] == 1
    assert np.all(np.hypot(snaps.x, snaps.y) <= 0.015 + 1e-4)  # the side wall still holds the grains in
    assert snaps.sizes["snapshot"] >= 3


def test_a_folder_holding_another_run_is_refused_before_anything_runs(tmp_path):
    from sandspin.dem.bucket import RUN_RECORD, _claim_folder, run_bucket

    _claim_folder(TINY, tmp_path)
    record = json.loads((tmp_path / RUN_RECORD).read_text())
    assert record["grains"] == 300 and "rotations" not in record
    _claim_folder(TINY.replace(rotations=3), tmp_path)  # more rotations extend the same run
    with pytest.raises(ValueError, match="it holds the chunks of a run with grains = 300, not 400") as err:
        run_bucket(TINY.replace(grains=400), tmp_path)
    assert err.value.parameter == "folder"
    assert sorted(p.name for p in tmp_path.iterdir()) == [RUN_RECORD]  # nothing run, nothing written
    assert json.loads((tmp_path / RUN_RECORD).read_text()) == record
    args = ["--grains", "300", "--radius-cm", "1.5", "--rotations", "1", "--alpha", "60", "--theta-f", "30"]
    cli = subprocess.run(
        [sys.executable, "-m", "sandspin", "dem", "run", "--out", str(tmp_path), *args],
        capture_output=True,
        text=True,
    )
    assert cli.returncode == 2 and "alpha = 45.0, not 60.0" in cli.stderr and "Traceback" not in cli.stderr


@pytest.mark.slow
@needs_lammps
def test_bucket_pipeline_runs_resumes_and_reports(tmp_path):
    from sandspin.dem.compare import dem_experiment

    out = dem_experiment(TINY, tmp_path, theta_f=30.0, theta_f_err=1.0, surface=False)
    assert "R_k_surface" not in out and not (tmp_path / "surface_automata.json").exists()
    for name in ("snapshots.nc", "dem_topview.png", "dem_profile.png", "summary.json", "timings.json"):
        assert (tmp_path / name).stat().st_size > 0
    snaps = xr.load_dataset(tmp_path / "snapshots.nc")
    assert 290 <= snaps.sizes["grain"] <= 300 and snaps.sizes["snapshot"] >= 3  # a few may not fit in at filling
    assert float(snaps.radius.min()) >= 0.5 * 0.003 * 0.9 - 1e-12
    assert np.all(np.hypot(snaps.x, snaps.y) <= 0.015 + 1e-4)  # inside the bucket
    assert out["R_c"] == pytest.approx(float(theory.critical_radius(45.0, 30.0)))
    assert out["cost_us_per_grain_step"] > 0
    # the second criterion and the paths are in the summary; the paths need a whole rotation of snapshots
    assert out["inertial_threshold"] == analysis.QUASI_STATIC_I
    assert len(out["flowing_fraction_last"]) == len(out["mobile_fraction_last"])
    whole = snaps.sizes["snapshot"] >= TINY.snapshots_per_rotation + 1
    assert (tmp_path / "dem_paths.png").exists() == whole and (out["paths_last_rotation"] is not None) == whole
    assert out["R_k_automaton"] is None  # this bucket (R = 0.74 at 210 rpm) is smaller than the automaton's kink
    assert json.loads((tmp_path / "summary.json").read_text())["grains"] == 300
    timings = json.loads((tmp_path / "timings.json").read_text())
    again = dem_experiment(TINY, tmp_path, theta_f=30.0)  # every chunk is there: nothing is run again
    assert json.loads((tmp_path / "timings.json").read_text()) == timings
    assert again["R_k_dem"] == out["R_k_dem"]
    # the whole-surface automaton the first call left out is added
    assert again["surface_automata"]["30/30"]["R_k"] == again["R_k_surface"]


def test_the_whole_surface_automaton_of_a_run_is_kept_and_not_run_again(tmp_path, monkeypatch):
    from sandspin.dem import compare

    first = compare.surface_kink(TINY, tmp_path, 30.0)
    params, schedule = compare._automaton_setup(TINY, 30.0, 1.0, surface=True)
    direct = run_automaton(params, schedule)
    assert first == {
        "R_k": json_number(direct.R_k),
        "steady": bool(direct.steady),
        "rotations": direct.rotations,
        "bucket": [TINY.alpha, TINY.rpm, TINY.radius_cm],
        "R_k_by_rotation": [json_number(round(v, 4)) for v in direct.R_k_history.values],
    }
    assert list(tmp_path.iterdir()) == [tmp_path / "surface_automata.json"]  # its checkpoint is gone
    real = compare.run_automaton
    monkeypatch.setattr(compare, "run_automaton", lambda *a, **k: pytest.fail("ran again"))
    assert compare.surface_kink(TINY, tmp_path, 30.0) == first
    # another bucket in the same folder is not taken for it
    monkeypatch.setattr(compare, "run_automaton", real)
    assert compare.surface_kink(TINY.replace(alpha=30.0), tmp_path, 30.0)["bucket"][0] == 30.0


def test_an_unfinished_whole_surface_drive_reports_its_kink_so_far(tmp_path):
    """Stopped after 2 rotations, the two-angle drive's checkpoint gives the kink radius of each, r ω²/g, flagged
    unfinished; no checkpoint, nothing; a checkpoint of another bucket is refused."""
    from sandspin.dem import compare
    from sandspin.drive import drive

    bucket = TINY.replace(radius_cm=3.0)  # wide enough for a kink inside after 2 rotations
    assert compare.surface_kink_so_far(bucket, tmp_path, 30.0, 40.0) is None
    params, schedule = compare._automaton_setup(bucket, 30.0, 1.0, 40.0, surface=True)
    state = drive(params, schedule, checkpoint=tmp_path / "surface_automaton_40_30.ckpt", every=1, stop_after=2)
    expected = np.array(state.history) * (2 * math.pi * bucket.rpm / 60) ** 2 / params.g
    so_far = compare.surface_kink_so_far(bucket, tmp_path, 30.0, 40.0)
    np.testing.assert_allclose(so_far["R_k_by_rotation"], expected, atol=5e-5)  # kept to 4 decimals
    assert so_far["R_k"] == pytest.approx(expected[-1], rel=1e-12)
    assert {k: v for k, v in so_far.items() if k not in ("R_k", "R_k_by_rotation")} == {
        "steady": False,
        "rotations": 2,
        "bucket": [bucket.alpha, bucket.rpm, bucket.radius_cm],
        "finished": False,
    }
    with pytest.raises(ValueError, match="belongs to another run"):
        compare.surface_kink_so_far(bucket.replace(alpha=30.0), tmp_path, 30.0, 40.0)


@pytest.mark.slow
@needs_lammps
def test_a_heap_comes_to_rest_below_the_angle_at_which_a_bed_fails(tmp_path):
    """Two angles of one material (Jaeger-Nagel): a heap's flank (angle of repose, here on two MPI ranks) rests
    below the tilt at which a packed bed of it starts to flow (angle of maximum stability), where the kinetic
    energy jumps a hundredfold."""
    from sandspin.dem.repose import measure_failure, measure_repose

    heap = measure_repose(tmp_path / "heap", grains=300, radius_cm=1.2, settle_s=0.1, slump_s=0.15, ranks=2)
    assert 290 <= heap.sizes["grain"] <= 300
    bed = measure_failure(tmp_path / "bed", grains=400, width_cm=1.5, settle_s=0.25, rate_deg_s=100.0)
    failure = float(bed.failure_angle)
    assert float(heap.theta_f) + 2 * float(heap.theta_f_err) < failure
    before = bed.kinetic_energy.values[bed.tilt.values < failure]
    assert float(bed.kinetic_energy.max()) > 100 * float(np.median(before[: max(3, before.size // 10)]))
    assert float(bed.creep_angle) <= failure <= float(bed.flow_angle)  # decades 10, 100 and 10⁴ of one curve


@needs_lammps
@pytest.mark.slow
def test_dem_command_line(tmp_path):
    args = ["--grains", "300", "--radius-cm", "1.5", "--rotations", "1", "--snapshots-per-rotation", "4"]
    out = subprocess.run(
        [sys.executable, "-m", "sandspin", "dem", "run", "--out", "run", "--theta-f", "30", "--json", *args],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["grains"] == 300 and "R_k_dem" in data and "free_flight_mean" in data
    bad = subprocess.run(
        [sys.executable, "-m", "sandspin", "dem", "run", "--out", "x", "--json"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert bad.returncode == 2 and "give either --repose DIR or --theta-f" in bad.stderr


def _synthetic_snapshots(rotations=6, per=4, r_fluid=0.012, radius=0.03, d=0.003, rpm=120.0, airborne_inside=0):
    """One layer of grains on a square lattice, turning with the bucket; those inside ``r_fluid`` move a grain
    diameter along a circle every rotation (fluid-like), the rest stay put. ``airborne_inside`` interior grains and
    every grain next to the wall touch nothing."""
    omega = 2 * math.pi * rpm / 60.0
    g = np.arange(-radius, radius + 1e-12, d)
    X, Y = (a.ravel() for a in np.meshgrid(g, g))
    keep = np.hypot(X, Y) <= radius - 0.5 * d
    X, Y = X[keep], Y[keep]
    n, steps = X.size, rotations * per
    r = np.hypot(X, Y)
    fluid = r < r_fluid
    period = 2 * math.pi / omega
    time = np.arange(steps) * period / per
    theta = omega * time
    xs, ys = np.empty((steps, n)), np.empty((steps, n))
    for k in range(steps):
        turn = (k // per) * (1.3 * d) / np.maximum(r, d)  # a step of 1.3 diameters each rotation inside
        phi = np.arctan2(Y, X) + np.where(fluid, turn, 0.0)
        xb, yb = r * np.cos(phi), r * np.sin(phi)
        c, s = math.cos(theta[k]), math.sin(theta[k])
        xs[k], ys[k] = c * xb - s * yb, s * xb + c * yb  # lab frame
    contacts = np.full((steps, n), 3)
    contacts[:, r > radius - 2 * d] = 0
    inside = np.flatnonzero(r <= radius - 2 * d)
    contacts[:, inside[:airborne_inside]] = 0
    zeros = np.zeros((steps, n))
    return xr.Dataset(
        {
            "x": (("snapshot", "grain"), xs),
            "y": (("snapshot", "grain"), ys),
            "z": (("snapshot", "grain"), zeros + 0.01),
            "vx": (("snapshot", "grain"), -omega * ys),
            "vy": (("snapshot", "grain"), omega * xs),
            "vz": (("snapshot", "grain"), zeros),
            "radius": ("grain", np.full(n, 0.5 * d)),
            "contacts": (("snapshot", "grain"), contacts),
            "theta": ("snapshot", theta),
            "time": ("snapshot", time),
        },
        attrs={
            "rpm": rpm,
            "snapshots_per_rotation": per,
            "radius_cm": 100 * radius,
            "alpha": 45.0,
            "material_density": 2500.0,
        },
    )


def test_the_kink_after_every_rotation_and_whether_it_is_steady():
    ds = _synthetic_snapshots()
    history = analysis.border_history(ds)
    assert history.rotation.values.tolist() == [2, 3, 4, 5, 6]
    # the fluid-like disc ends at 0.012 m: the border lies within one ring (3 mm) of it after every rotation
    assert np.all(np.abs(history.r_k.values - 0.012) <= 0.003)
    is_steady, spread = analysis.steady(history)
    assert is_steady and spread == pytest.approx(0.0, abs=1e-12)
    moved = history.copy()
    moved["r_k"] = moved.r_k + xr.DataArray([0, 0, 0, 0.004, 0.0], dims="rotation")
    assert analysis.steady(moved) == (False, pytest.approx(0.004))


def test_free_flight_counts_the_wall_band_apart():
    ds = _synthetic_snapshots(airborne_inside=5)
    inner, wall = analysis.airborne(ds, [0, 1])
    assert np.all(wall == 1.0)  # every grain at the wall is off the ground in this set-up
    assert np.all((inner > 0) & (inner < 0.1))


def test_clearance_is_the_smallest_gap_to_any_other_grain():
    rng = np.random.default_rng(3)
    positions = rng.uniform(0.0, 0.02, (300, 3))
    radii = rng.uniform(0.00135, 0.00165, 300)  # the DEM beds' ±10 % spread
    grains = [0, 7, 150, 299]
    expected = reference_clearance.clearance(positions.tolist(), radii.tolist(), grains)
    assert analysis.clearance(positions, radii, grains) == pytest.approx(expected, abs=1e-15)
    lonely = positions.copy()
    lonely[7] = [0.5, 0.5, 0.5]  # far beyond its 8 nearest centres' reach: the search must widen to be exact
    expected = reference_clearance.clearance(lonely.tolist(), radii.tolist(), grains)
    assert analysis.clearance(lonely, radii, grains) == pytest.approx(expected, abs=1e-15)


def test_separated_grains_are_those_clear_of_every_other_grain():
    ds = _synthetic_snapshots(airborne_inside=5)
    # the 5 interior grains touch nothing but sit in the lattice, a gap of 0 to their neighbours: not separated
    inner, wall = analysis.airborne(ds, [0, 1], clearance_diameters=0.5)
    assert np.all(inner == 0.0) and np.all(wall == 0.0)
    lifted = ds.copy(deep=True)
    d = 2.0 * float(ds.radius.mean())
    r = np.hypot(ds.x.isel(snapshot=0).values, ds.y.isel(snapshot=0).values)
    inside = np.flatnonzero((ds.contacts.isel(snapshot=0).values == 0) & (r <= 0.03 - 2 * d))
    # two of the 5, two diameters apart in one row, lifted by 1.6 d: a gap of (√(1 + 1.6²) − 1) d = 0.89 d to the
    # lattice, separated at 0.5 d, not at 1 d; the other 3 stay in the lattice
    lifted["z"].values[:, inside[[1, 3]]] += 1.6 * d
    separated, _ = analysis.airborne(lifted, [0, 1], clearance_diameters=0.5)
    only_lifted = lifted.copy(deep=True)
    only_lifted["contacts"].values[:, inside[[0, 2, 4]]] = 3
    assert separated == pytest.approx(analysis.airborne(only_lifted, [0, 1])[0]) and np.all(separated > 0)
    assert np.all(analysis.airborne(lifted, [0, 1], clearance_diameters=1.0)[0] == 0.0)


def test_free_flight_over_the_last_rotations_is_the_mean_of_their_snapshots():
    ds = _synthetic_snapshots(rotations=6, per=4, airborne_inside=5)
    flight = analysis.free_flight(ds, last=4)
    inner, wall = analysis.airborne(ds, list(range(8, 24)))
    assert flight["snapshots"] == 16
    assert flight["share"] == pytest.approx(inner.mean()) and flight["share_max"] == pytest.approx(inner.max())
    # the standard error of the mean over the 16 snapshots, taken as independent
    assert flight["share_err"] == pytest.approx(inner.std(ddof=1) / 4.0)
    assert flight["wall_band_share"] == 1.0  # every grain at the wall is off the ground in this set-up
    # rotation by rotation: more grains leave the surface in the third rotation only (snapshots 8-11)
    ds["contacts"].values[8:12, : ds.sizes["grain"] // 2] = 0
    by_rotation = analysis.free_flight(ds, last=4)["by_rotation"]
    each = [analysis.airborne(ds, range(4 * k, 4 * k + 4))[0].mean() for k in range(6)]
    assert by_rotation == pytest.approx(each) and len(by_rotation) == 6
    assert by_rotation[2] > 5 * max(by_rotation[1], by_rotation[3])


def test_the_summary_says_how_well_the_bucket_resolves_the_kink():
    from sandspin.dem.compare import resolution

    ds = _synthetic_snapshots()
    result = analysis.analyse(ds)
    out = resolution(DEMRun(radius_cm=3.0, rpm=120.0), ds, result)
    assert out["grain_mm"] == pytest.approx(3.0)
    assert out["grains_axis_to_kink"] == pytest.approx(float(result.r_k) / 0.003)
    assert 3.5 <= out["grains_axis_to_kink"] <= 5.0  # the fluid disc ends 4 diameters out
    assert out["bucket_over_kink"] == pytest.approx(0.03 / float(result.r_k))
    assert out["bed_depth_at_axis_grains"] == pytest.approx((0.01 + 0.0015) / 0.003)
    assert out["R_wall"] == pytest.approx(0.03 * (2 * math.pi * 2) ** 2 / 9.81)


def test_the_profile_figure_says_when_there_is_no_kink_and_keeps_the_grains_readable():
    from sandspin.figures.dem import plot_dem_profile

    r = np.linspace(0.0015, 0.0855, 29)
    fluid = xr.Dataset(
        {
            "profile": ("r", 0.5 * r),
            "mobile_fraction": ("r", np.ones(29)),
            "r_k": ((), np.nan),
            "r_k_err": ((), 0.0015),
            "R_k": ((), np.nan),
            "R_k_err": ((), 0.03),
        },
        coords={"r": r},
    )
    column = np.where(r > 0.084, 1.8, 0.5 * r)  # the automaton's column at the wall, metres above the grains
    fig = plot_dem_profile(fluid, {"r": r, "h": column, "r_k": 0.06, "R_k": 1.32, "label": "automaton"})
    ax = fig.axes[0]
    assert "no kink: fluid-like to the wall" in ax.get_title()
    dem = 100 * (0.5 * r - (0.5 * r).mean())
    assert ax.get_ylim()[1] == pytest.approx(dem.max() + (dem.max() - dem.min()))


def _sheared_bed(
    shear, r_fluid=0.012, creep=0.0, jitter=0.0, radius=0.03, d=0.003, rpm=120.0, alpha=45.0, rotations=3, per=4
):
    """Six layers of grains on a square lattice of spacing ``d``, turning with the bucket. Inside ``r_fluid`` the
    layers above the second slide round the axis at ``shear · d · (layer - 1)`` (a uniform shear rate ``shear``
    in the top four layers); outside it every layer slides at ``creep`` diameters a rotation, as one block.
    ``jitter`` (m/s) adds a random velocity along the axis to every grain that moves no grain: the contacts'
    vibration, fast at the instant and of no amplitude."""
    omega = 2 * math.pi * rpm / 60.0
    g = np.arange(-radius, radius + 1e-12, d)
    X, Y = (a.ravel() for a in np.meshgrid(g, g))
    keep = np.hypot(X, Y) <= radius - 0.5 * d
    layers = 6
    X, Y = np.tile(X[keep], layers), np.tile(Y[keep], layers)
    layer = np.repeat(np.arange(layers), keep.sum())
    Z = (layer + 0.5) * d
    r = np.hypot(X, Y)
    period = 2 * math.pi / omega
    speed = np.where(r < r_fluid, shear * d * np.maximum(layer - 1, 0), creep * d / period)  # azimuthal, m/s
    steps = rotations * per
    fields = {k: np.empty((steps, X.size)) for k in ("x", "y", "vx", "vy")}
    theta = omega * np.arange(steps) * period / per
    for k in range(steps):
        phi = np.arctan2(Y, X) + speed * (k * period / per) / r
        xb, yb = r * np.cos(phi), r * np.sin(phi)
        vxb, vyb = -speed * np.sin(phi), speed * np.cos(phi)
        c, s = math.cos(theta[k]), math.sin(theta[k])
        fields["x"][k], fields["y"][k] = c * xb - s * yb, s * xb + c * yb  # lab frame
        ux, uy = c * vxb - s * vyb, s * vxb + c * vyb
        fields["vx"][k], fields["vy"][k] = ux - omega * fields["y"][k], uy + omega * fields["x"][k]
    zeros = np.zeros((steps, X.size))
    shake = jitter * np.random.default_rng(7).standard_normal((steps, X.size))
    return xr.Dataset(
        {
            **{k: (("snapshot", "grain"), v) for k, v in fields.items()},
            "z": (("snapshot", "grain"), zeros + Z),
            "vz": (("snapshot", "grain"), shake),
            "radius": ("grain", np.full(X.size, 0.5 * d)),
            "contacts": (("snapshot", "grain"), zeros + 4),
            "theta": ("snapshot", theta),
            "time": ("snapshot", theta / omega),
        },
        attrs={
            "rpm": rpm,
            "snapshots_per_rotation": per,
            "radius_cm": 100 * radius,
            "alpha": alpha,
            "material_density": 2500.0,
        },
    )


def test_the_inertial_number_of_a_sheared_top_layer_is_its_shear_over_the_pressure_of_its_weight():
    """Analytic: the upper layer (two lattice layers, ``1/d²`` grains per layer and unit area) weighs
    ``P = 2 m g cos α / d²`` on the lower; the two layers' mean heights are ``2 d`` apart and their mean speeds
    ``2 γ̇ d``. So ``I = γ̇ d / sqrt(P / ρ_s) = γ̇ d / sqrt(π d g cos α / 3)``. A polar bin counts whole lattice
    sites, about 10 % off its area's share at the radii used (four sectors, rings 2–3 diameters out and more)."""
    d, shear, alpha = 0.003, 0.8, 45.0
    ds = _sheared_bed(shear, alpha=alpha)
    ring, inertial = analysis.inertial_numbers(ds, 0, n_az=4)
    want = shear * d / math.sqrt(math.pi * d * analysis.G * math.cos(math.radians(alpha)) / 3)
    inside = (ring >= 2) & (ring < 4)  # the shear reaches 4 diameters out
    assert np.median(inertial[inside]) == pytest.approx(want, rel=0.1)
    np.testing.assert_array_equal(inertial[ring >= 4], 0.0)  # a bed at rest in the bucket does not flow


def test_the_second_criterion_tells_creep_at_the_rim_from_flow():
    """Outside the sheared core the whole bed creeps 0.6 diameters a rotation as one block: the half-diameter
    rule counts it fluid-like to the wall, the inertial number (no shear there) ends the flow at the core's rim."""
    d = 0.003
    ds = _sheared_bed(shear=0.8, creep=0.6)
    result = analysis.analyse(ds, n_az=4)  # bins of 4 d² and more: each holds a grain of the top layer
    assert math.isnan(float(result.r_k))  # fluid-like to the wall by the half-diameter rule
    assert float(result.r_k_flow) == pytest.approx(0.012, abs=d)  # the core's rim, within one ring
    assert float(result.inertial_median[1]) > analysis.QUASI_STATIC_I
    assert np.all(result.inertial_median.values[5:] == 0.0)
    top = 0.8 * d * 4 / math.sqrt(analysis.G * d)  # the top layer's speed, in sqrt(g d)
    # now and then the sheared lattice leaves a bin only a grain of the layer below (3/4 of the speed)
    assert float(result.surface_speed[2]) == pytest.approx(top, rel=1e-2)
    creep = 0.6 * d / 0.5 / math.sqrt(analysis.G * d)  # 0.6 d in a rotation of 0.5 s
    assert float(result.surface_speed[6]) == pytest.approx(creep, rel=1e-6)


def test_the_second_criterion_reads_the_mean_flow_not_the_contacts_jitter():
    """Every grain jitters along the axis at 5 mm/s without going anywhere (as the DEM's soft contacts do, at
    micrometre amplitudes): the instant's inertial number is far above the threshold everywhere, that of the mean
    flow over a rotation is zero outside the sheared core, whose rim stays the flowing border."""
    ds = _sheared_bed(shear=0.8, jitter=0.005)
    result = analysis.analyse(ds, n_az=4)
    outside = slice(5, 9)
    assert np.all(result.inertial_median_instant.values[outside] > 3 * analysis.QUASI_STATIC_I)
    np.testing.assert_array_equal(result.inertial_median.values[outside], 0.0)
    assert float(result.r_k_flow) == pytest.approx(0.012, abs=0.003)  # the core's rim, within one ring
