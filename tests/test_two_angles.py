"""Two angles in the rule: a bond topples past the band of θ_start and stops in the band of θ_stop.

The 1D kernel against its slow twin with two angles: ``tests/models/diameter/test_kernel.py``."""

import math

import numpy as np
import pytest

from sandspin import protocols, run, theory
from sandspin._validate import ParameterError
from sandspin.materials import Material, material
from sandspin.models.diameter import advance, bond_radii, initial_profile
from sandspin.params import ExperimentParams, RunParams, SurfaceParams


def _steps(p, h):
    return np.diff(h) / p.dR


def test_a_slope_between_the_two_bands_is_left_alone():
    """Slack: every bond inside θ_start's band but outside θ_stop's stays where it is."""
    p = RunParams(alpha=45.0, R_max=1.0, dR=0.05, theta_start=40.0, theta_stop=30.0)
    phase = 200.0
    lo_start, _ = theory.stability_band(bond_radii(p), phase, p.alpha, 40.0)
    lo_stop, _ = theory.stability_band(bond_radii(p), phase, p.alpha, 30.0)
    slope = np.tan(np.radians(0.5 * (lo_start + lo_stop)))  # halfway between the two lower bounds
    h = np.concatenate(([0.0], np.cumsum(slope * p.dR)))
    before = h.copy()
    advance(h, p, np.radians([phase]), np.radians([p.alpha]), record=False)
    np.testing.assert_array_equal(h, before)
    assert np.all(np.degrees(np.arctan(_steps(p, h))) < lo_stop)  # outside the stopping band all the while


def test_a_toppled_bond_stops_at_the_band_of_theta_stop():
    """One bond below θ_start's band and its neighbours deep inside: it is made marginal in θ_stop's band."""
    p = RunParams(alpha=0.0, R_max=1.0, dR=0.1, theta_start=40.0, theta_stop=30.0)
    lo_stop, _ = theory.stability_band(bond_radii(p), 90.0, 0.0, 30.0)  # β = atan R at α = 0
    lo_start, hi_start = theory.stability_band(bond_radii(p), 90.0, 0.0, 40.0)
    h = np.concatenate(([0.0], np.cumsum(np.tan(np.radians(0.5 * (lo_stop + hi_start))) * p.dR)))
    k = p.n  # the bond from the axis outwards
    h[k + 1 :] -= h[k + 1] - h[k] - p.dR * math.tan(math.radians(lo_start[k] - 5.0))  # 5° past θ_start's band
    advance(h, p, np.radians([90.0]), np.radians([0.0]), record=False)
    step = np.degrees(np.arctan(_steps(p, h)))
    assert step[k] == pytest.approx(lo_stop[k], abs=1e-9)
    assert np.all(step >= lo_start - 1e-9) and np.all(step <= hi_start + 1e-9)


@pytest.mark.parametrize("alpha", [45.0, 70.0])
def test_equal_angles_are_the_paper_rule_to_the_bit(alpha):
    one = run(RunParams(alpha=alpha, R_max=2.0, dR=0.02))
    two = run(RunParams(alpha=alpha, R_max=2.0, dR=0.02, theta_start=34.0, theta_stop=34.0))
    np.testing.assert_array_equal(one.h.values, two.h.values)
    assert float(one.R_k) == float(two.R_k)


def test_two_angles_keep_mass_and_leave_every_bond_inside_the_band_of_theta_start():
    p = RunParams(alpha=60.0, R_max=2.0, dR=0.05, theta_start=38.0, theta_stop=34.0)
    h = initial_profile(p)
    mass = h.sum()
    phases = np.radians(90.0 + 0.6 * np.arange(1, 1201))
    record = advance(h, p, phases, np.full(phases.size, math.radians(60.0)))
    for step in (0, 599, 1199):
        lo, hi = theory.stability_band(bond_radii(p), np.degrees(phases[step]), 60.0, 38.0)
        angle = np.degrees(np.arctan(_steps(p, record[step])))
        assert np.all(angle >= lo - 1e-6) and np.all(angle <= hi + 1e-6)
    assert abs(h.sum() - mass) <= 1e-12 * np.abs(h).sum()


def test_the_angles_in_force_and_their_checks():
    assert RunParams(theta_f=30.0).angles == (30.0, 30.0)
    assert RunParams(theta_start=38.0, theta_stop=34.0).two_angles
    assert ExperimentParams(material="dem-spheres").angles == (42.6, 34.5)
    # a new material brings its own two angles, unless some are given
    assert ExperimentParams(material="dem-spheres").replace(material="sand").angles == (34.0, 34.0)
    assert ExperimentParams(material="dem-spheres", theta_f=30.0).angles == (30.0, 30.0)
    assert ExperimentParams(theta_start=36.0).angles == (36.0, 34.0)
    with pytest.raises(ParameterError, match=r"theta_stop = 36 is out of range: allowed theta_stop <= theta_start"):
        RunParams(theta_start=35.0, theta_stop=36.0)
    with pytest.raises(ParameterError, match="theta_start = 30 is out of range"):
        RunParams(theta_start=30.0)  # below theta_f = 34, the stopping angle
    with pytest.raises(ParameterError, match=r"theta_start = 90(.0)? is out of range: allowed 0 < theta_start < 90"):
        RunParams(theta_start=90.0)
    with pytest.raises(ValueError, match="theta_stop = 40 is out of range"):
        Material("grit", 35.0, theta_start=38.0, theta_stop=40.0)
    assert material("dem-spheres").theta_f == 34.5


def test_the_angles_in_force_are_in_the_dataset_and_read_back():
    bucket = ExperimentParams(material="dem-spheres", dr_mm=1.5, dphi_deg=6.0, radius_cm=3.0)
    ds = run(bucket, protocols.tilt_then_spin(45.0, 230.0))
    assert (float(ds.attrs["start_angle"]), float(ds.attrs["stop_angle"])) == (42.6, 34.5)
    s = run(SurfaceParams(dR=0.25, R_max=1.5, max_rotations=2, dphi_deg=6.0, theta_start=36.0))
    assert (float(s.attrs["start_angle"]), float(s.attrs["stop_angle"])) == (36.0, 34.0)


def _surface(alpha, **kw):
    from sandspin.models.surface.grid import Grid, initial_surface

    p = SurfaceParams(alpha=alpha, dR=0.25, R_max=1.5, **kw)
    grid = Grid.of(p)
    return p, grid, initial_surface(p, grid)


def _phases(alpha, n):
    return np.radians(90.0 + 0.6 * np.arange(1, n + 1)), np.full(n, math.radians(alpha))


@pytest.mark.parametrize("alpha", [45.0, 70.0])
def test_each_two_angle_step_of_the_whole_surface_is_the_one_a_qp_solver_finds(alpha):
    """The kernel's step against the plain rule with Clarabel's QP (to its accuracy), from the surfaces of a run."""
    from reference import sweeping2d as ref2d
    from sandspin.models.surface.projection import rule as projection

    p, grid, h = _surface(alpha, theta_start=40.0, theta_stop=32.0)
    phases, alphas = _phases(alpha, 30)
    state = projection.SweepState.of(p, grid)
    first = h.copy()
    stats = projection.advance(h, p, grid, phases, alphas, frame_steps=np.arange(30), state=state)
    checked = 0
    for k in (0, 1, 15, 29):
        before = first if k == 0 else stats.frames[k - 1]
        start = ref2d.bands(grid, 8, phases[k], alphas[k], math.radians(40.0))
        stop = ref2d.bands(grid, 8, phases[k], alphas[k], math.radians(32.0))
        want = ref2d.project_two_angles_by_qp(before, grid.mask, start, stop)
        assert np.abs(stats.frames[k] - want)[grid.mask].max() <= 1e-6
        checked += np.abs(before - want)[grid.mask].max() > 1e-4
    assert checked >= 1  # some of these steps avalanche
    assert projection.stable(h, p, grid, phases[-1], alphas[-1])  # within θ_start's band


def test_each_projection_of_a_two_angle_step_is_the_one_from_the_steps_start():
    """The kernel projects again from its last projection (``_kernel_dual.project_again``); the rule as written
    projects the step's surface from its start each time the toppled bonds grow. Both give the same surfaces, to
    the rounding of the moves."""
    from reference import sweeping2d as ref2d
    from sandspin.models.surface.projection import rule as projection

    p, grid, h = _surface(60.0, theta_start=40.0, theta_stop=32.0)
    n_steps = 60
    phases, alphas = _phases(60.0, n_steps)
    twin = h.reshape(-1).copy()
    stats = projection.advance(h, p, grid, phases, alphas, frame_steps=np.arange(n_steps))
    state = projection.SweepState.of(p, grid)  # the twin's own forest and scratch
    worst, again = 0.0, 0
    for k in range(n_steps):
        twin, _, times = ref2d.two_angle_step_from_start(twin, state, phases[k], alphas[k])
        again += times
        worst = max(worst, float(np.abs(stats.frames[k].reshape(-1) - twin).max()))
    assert again >= n_steps  # bonds toppled while held, in most steps
    assert worst <= 1e-12


def test_the_whole_surface_with_equal_angles_is_the_one_angle_rule_to_the_bit():
    from sandspin.models.surface.projection import rule as projection

    phases, alphas = _phases(60.0, 200)
    surfaces = []
    for kw in ({}, {"theta_start": 34.0, "theta_stop": 34.0}):
        p, grid, h = _surface(60.0, **kw)
        projection.advance(h, p, grid, phases, alphas)
        surfaces.append(h)
    np.testing.assert_array_equal(*surfaces)


def test_two_angles_on_the_whole_surface_keep_mass_and_leave_slack():
    """Mass is kept; a surface that stops at θ_stop moves less often than the one-angle surface."""
    from sandspin.models.surface.projection import rule as projection

    phases, alphas = _phases(60.0, 600)
    moved = []
    for kw in ({}, {"theta_start": 38.0, "theta_stop": 34.0}):
        p, grid, h = _surface(60.0, **kw)
        mass = h[grid.mask].sum()
        stats = projection.advance(h, p, grid, phases, alphas, frame_steps=np.arange(600))
        assert abs(h[grid.mask].sum() - mass) <= 1e-12 * np.abs(h[grid.mask]).sum()
        steps = np.abs(np.diff(stats.frames, axis=0))[:, grid.mask].max(axis=1)
        moved.append(int((steps > 1e-9).sum()))
    assert moved[1] < moved[0]


def _cli(*args):
    import contextlib
    import io

    from sandspin.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


@pytest.mark.parametrize(
    "flags, parameter",
    [
        (["--theta-start", "33"], "theta_start"),  # below theta_f = 34, the stopping angle
        (["--theta-start", "36", "--theta-stop", "37"], "theta_stop"),
        (["--theta-stop", "0"], "theta_stop"),
        (["--theta-start", "95"], "theta_start"),
    ],
)
def test_the_command_line_refuses_bad_angles_with_one_line_and_exit_code_2(flags, parameter, tmp_path):
    import json

    code, out, err = _cli("run", "--alpha", "45", "--out", tmp_path / "r.nc", *flags, "--json")
    assert code == 2 and "Traceback" not in err
    assert json.loads(out)["parameter"] == parameter
    assert not (tmp_path / "r.nc").exists()
    code, _, err = _cli("run", "--alpha", "45", *flags)
    assert code == 2 and len(err.strip().splitlines()) == 1 and parameter in err


def test_the_command_line_runs_two_angles_and_the_law():
    import json

    code, out, _ = _cli("run", "--alpha", "45", "--dR", "0.02", "--theta-start", "38", "--theta-stop", "34", "--json")
    result = json.loads(out)
    assert code == 0 and (result["theta_start"], result["theta_stop"]) == (38.0, 34.0)
    code, out, _ = _cli("critical-radius", "--alpha", "45", "--json")
    assert code == 0 and json.loads(out)["R_k"] == pytest.approx(float(theory.kink_radius(45, 34)), abs=1e-15)


def test_a_schedule_carries_the_two_angles(tmp_path):
    from sandspin.protocols import read_toml

    path = tmp_path / "two.toml"
    path.write_text("alpha = 45\ntheta_start = 38\ntheta_stop = 34\n[[segment]]\nrotations = 4\n")
    schedule = read_toml(path)
    assert (schedule.theta_start, schedule.theta_stop) == (38.0, 34.0)
    ds = run(RunParams(R_max=2.0, dR=0.02), schedule)
    assert (float(ds.attrs["start_angle"]), float(ds.attrs["stop_angle"])) == (38.0, 34.0)
    path.write_text("alpha = 45\ntheta_start = 34\ntheta_stop = 38\n[[segment]]\nrotations = 4\n")
    with pytest.raises(ParameterError, match=r"^theta_stop = 38 is out of range: allowed theta_stop <= theta_start"):
        read_toml(path)


def test_a_sweep_over_theta_start(tmp_path):
    from sandspin.sweeps import sweep

    ds = sweep(
        tmp_path / "s.zarr",
        {"theta_start": [34.0, 40.0], "alpha": [37.0]},
        RunParams(R_max=2.0, dR=0.02, dphi_deg=1.2),
        workers=1,
        processes=False,
    )
    assert ds.status.values.tolist() == [[1], [1]]
    assert ds.R_k.sel(theta_start=34.0).item() > 0.0 and ds.R_k.sel(theta_start=40.0).item() == 0.0  # past 37°
