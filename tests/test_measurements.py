"""The paper's experimental claims, measured in physical units (cm, rpm) on the paper's beaker.

Where the model disagrees with the paper the test pins what the model does and
says so; docs/reproduction.md has the numbers and the reasons.
"""

import json
import math

import numpy as np
import pytest
import xarray as xr

import sandspin
from sandspin import measurements, protocols
from sandspin.figures import figure2_data
from sandspin.params import ExperimentParams, RunParams

BEAKER = ExperimentParams()
DR_CM = BEAKER.dr_mm / 10.0


@pytest.fixture(scope="module")
def figure2():
    return figure2_data(BEAKER)


@pytest.mark.parametrize("alpha", [45.0, 60.0])
def test_figure2_exponent_in_the_papers_range_and_R_k_constant(figure2, alpha):
    sub = figure2.sel(alpha=alpha)
    assert -0.2 <= float(sub.x) <= 0.1
    assert float(sub.x_err) < 0.02
    inside = sub.R_k.values[sub.inside.values]
    assert inside.size >= 10
    assert np.all(np.abs(inside / inside.mean() - 1.0) <= 0.10)


def test_figure2_says_where_the_kink_is_outside_the_beaker(figure2):
    """At 100 rpm, g/ω² = 9 cm: a kink at R_k ≈ 1 would sit outside the 5.25 cm beaker."""
    assert not figure2.inside.sel(alpha=45.0, rpm=100.0)
    assert np.isnan(figure2.r_k.sel(alpha=45.0, rpm=100.0))
    assert figure2.inside.sel(alpha=45.0, rpm=200.0)


def test_physical_run_is_the_dimensionless_run_in_other_units():
    """Choose ω and the bucket so that Δr ω²/g = 0.01 and the wall sits at R = 4: the paper's grid."""
    w2g = 0.01 / BEAKER.spacing
    rpm = 60.0 / (2.0 * math.pi) * math.sqrt(w2g * BEAKER.g)
    bucket = BEAKER.replace(radius_cm=100.0 * 4.0 / w2g)
    physical = sandspin.run(bucket, protocols.tilt_then_spin(45.0, rpm))
    plain = sandspin.run(RunParams(alpha=45.0))
    assert physical.sizes["r"] == plain.sizes["R"]
    np.testing.assert_allclose(physical.R.values, plain.R.values, rtol=0, atol=1e-12)
    assert abs(float(physical.R_k) - float(plain.R_k)) <= 0.01
    assert float(physical.r_k) == pytest.approx(float(physical.R_k) / w2g)


def test_omega_raised_new_kink_inside_old_one_washed_out():
    """Paper: a new kink inside the old one, the old one "can be frozen". Model: the old one is washed out.

    The solid region is marginal at the lower bound of its band; a faster ω
    raises that bound everywhere outside the new kink, so the old surface
    avalanches (docs/reproduction.md, claim 12).
    """
    out = measurements.omega_change(BEAKER, 150.0, 250.0)
    old, new = out["single_rate_border_cm"]["from"], out["single_rate_border_cm"]["to"]
    assert new < old
    assert abs(out["new_border_cm"] - new) <= 2 * DR_CM
    assert [k["kind"] for k in out["kinks_before"]] == ["border"]
    assert not out["old_kink_survives"]


def test_omega_lowered_new_kink_outside_old_one_washed_out():
    out = measurements.omega_change(BEAKER, 250.0, 150.0)
    old, new = out["single_rate_border_cm"]["from"], out["single_rate_border_cm"]["to"]
    assert new > old and abs(out["new_border_cm"] - new) <= 2 * DR_CM
    assert not out["old_kink_survives"]
    assert [k for k in out["kinks_after"] if k["kind"] == "border" and k["sides"] == "both"]


def test_final_kink_depends_only_on_the_final_rate():
    out = measurements.path_independence(BEAKER, 200.0)
    assert set(out["border_cm"]) == {"direct", "up", "down", "random"}
    assert out["spread_cm"] <= 2 * DR_CM
    assert len(out["rates"]["random"]) == 5


def test_alpha_jump_40_to_65():
    """Paper: a new, smaller kink, the old one stays. Model: the new kink is larger and swallows the old one."""
    out = measurements.alpha_jump(BEAKER, 40.0, 65.0, 230.0)
    assert abs(out["border_after_cm"] - out["single_tilt_border_cm"]) <= 2 * DR_CM
    assert out["border_after_cm"] > out["border_before_cm"]
    after = [k for k in out["kinks_after"] if k["kind"] == "border"]
    assert len(after) == 1
    old = out["border_before_cm"]
    assert not [k for k in out["kinks_after"] if abs(k["r_cm"] - old) <= 2 * DR_CM]
    assert not out["old_kink_survives"] and out["tolerance_cm"] == pytest.approx(2 * DR_CM)


def test_alpha_jump_65_to_40_gives_the_smaller_kink_of_the_lower_tilt():
    """The reading of the paper's α jump consistent with its rising R_k(α): down, 65° → 40°. The new border is the
    40° run's own (the law of Figure 3: R_k(40°) < R_k(65°)), within the two borders' grid spacings."""
    out = measurements.alpha_jump(BEAKER, 65.0, 40.0, 230.0)
    assert out["border_after_cm"] < out["border_before_cm"]
    assert abs(out["border_after_cm"] - out["single_tilt_border_cm"]) <= 2 * DR_CM
    near_old = [k for k in out["kinks_after"] if abs(k["r_cm"] - out["border_before_cm"]) <= 2 * DR_CM]
    assert out["old_kink_survives"] == bool(near_old)


def test_silica_gel_against_sand():
    """Paper: silica gel's R_k about 20 % smaller. Model: θ_f = 30° < 34° gives a larger kink."""
    out = measurements.materials_ratio(BEAKER, 45.0, 230.0)
    assert out["theta_f"] == {"silica-gel": 30.0, "sand": 34.0}
    assert 1.1 < out["ratio"] < 1.3


def test_materials_at_the_ends_of_their_angles_of_friction():
    """θ_f ± 1° moves each material's own angle, not the sand's onto the gel."""
    out = measurements.materials_ratio(BEAKER, 45.0, 230.0, theta_shift=-1.0)
    assert out["theta_f"] == {"silica-gel": 29.0, "sand": 33.0}


def test_below_30_degrees_the_surface_keeps_its_preparation_and_stands_still():
    """Paper: for α ≤ 30° the shape depends on the initial condition but does not change with time; Eq. 7: for
    α ≤ θ_f every slope that holds at one phase holds at all, so after the spin-up nothing moves."""
    out = measurements.low_tilt(RunParams(R_max=1.5, dR=0.05, dphi_deg=6.0), alpha=30.0)
    assert max(out["height_range"].values()) <= out["static_tol"]
    assert out["borders"] == {"tilt": 0, "spin-then-tilt": 0}
    assert out["profiles_differ"] > out["height_step"]


def test_kink_independent_of_the_container_and_flagged_when_outside():
    out = measurements.container_independence(BEAKER, (4.0, 5.25, 8.0), small_cm=1.5, rpm=200.0)
    assert out["spread_cm"] <= 2 * DR_CM
    assert not any(out["by_radius_cm"][str(r)]["kink_outside_container"] for r in (4.0, 5.25, 8.0))
    small = out["by_radius_cm"]["1.5"]
    assert small["kink_outside_container"] and small["r_k_cm"] is None


def test_physical_dataset_contents_and_netcdf_round_trip(tmp_path):
    ds = sandspin.run(BEAKER, protocols.omega_up())
    assert ds.h.dims == ("step", "r") and ds.r.attrs["units"] == "m" and "R" in ds.coords
    assert float(ds.r.max()) == pytest.approx(0.0525)
    np.testing.assert_allclose(ds.R.values, ds.r.values * (2 * np.pi * 250 / 60) ** 2 / 9.81)
    assert ds.rpm.values.tolist() == [250.0] * 600 and ds.segment_rpm.values.tolist() == [150.0, 250.0]
    assert ds.attrs["material"] == "sand" and ds.attrs["protocol"] == "omega-up"
    assert protocols.from_dict(json.loads(ds.attrs["schedule"])) == protocols.omega_up()
    path = tmp_path / "up.nc"
    sandspin.save(ds, path)
    back = xr.load_dataset(path)
    xr.testing.assert_identical(back, ds)
    assert ExperimentParams.from_attrs(back.attrs) == BEAKER
    summary = sandspin.summary(back)
    assert summary["r_k_cm"] == pytest.approx(100 * float(ds.r_k))
    assert summary["kinks"][-1]["kind"] == "border" and summary["kinks"][-1]["sides"] == "both"
    radii = [k["r_cm"] for k in summary["kinks"]]
    assert radii == sorted(radii, reverse=True)


def test_schedule_must_match_the_kind_of_run():
    with pytest.raises(ValueError, match="schedule is missing"):
        sandspin.run(BEAKER)
    with pytest.raises(ValueError, match="a run of ExperimentParams needs a schedule that sets rpm"):
        sandspin.run(BEAKER, protocols.tilt_then_spin(45.0))
    with pytest.raises(ValueError, match="needs a schedule without rpm"):
        sandspin.run(RunParams(), protocols.tilt_then_spin(45.0, 200.0))


def _circle_at(r_cm, kind="frozen"):
    return {"r_cm": r_cm, "kind": kind, "r_left_cm": r_cm, "r_right_cm": r_cm}


@pytest.mark.parametrize(
    "old, new, found, survives",
    [
        (4.0, 1.5, [_circle_at(4.05)], True),  # a frozen circle within 2Δr of the old border
        (4.0, 1.5, [_circle_at(3.5)], False),  # one further: not the old kink
        (1.5, 4.0, [], False),  # the old border inside the new fluid region: gone on any grid
        (4.6, 1.5, [], None),  # 0.65 cm from the wall: nearer than 11 cells of 1 mm
        (2.5, 1.5, [], None),  # 1.0 cm outside the new border: as near
    ],
)
def test_the_old_kinks_fate_is_told_only_where_the_grid_can_place_it(old, new, found, survives):
    """A frozen kink is placed 2·5 + 1 grid spacings from the live border and the wall or further
    (kinks.frozen_margin): nearer, the grid cannot tell whether it survives (None), which is not 'washed out'."""
    bucket = ExperimentParams(dr_mm=1.0)
    fate = measurements.old_kink(bucket, found + [_circle_at(new, "border")], old, new)
    assert fate["old_kink_survives"] is survives
    lo, hi = fate["frozen_range_cm"]
    assert (lo, hi) == pytest.approx((new + 1.1, bucket.radius_cm - 1.1))


def test_a_bonds_slack_is_the_kernels_band_read_as_angles():
    """measurements.slope_slack (Eq. 3 through theory.stability_band) against the 1D kernel's own bands
    (band_steps: tan(β ± θ_f) by the addition theorem), phase by phase, on a random profile."""
    from sandspin.models.diameter._kernel import band_steps

    rng = np.random.default_rng(30)
    r = np.linspace(-0.05, 0.05, 41)
    h = np.cumsum(rng.uniform(-1.5, 1.5, r.size)) * (r[1] - r[0])
    mid, dr, w2g, alpha, theta = 0.5 * (r[1:] + r[:-1]), r[1] - r[0], 25.0, 45.0, 34.0
    phases = np.arange(0.0, 360.0, 7.5)
    lo, hi = np.empty((phases.size, mid.size)), np.empty((phases.size, mid.size))
    a, t = np.radians(alpha), math.tan(math.radians(theta))
    for k, phase in enumerate(np.radians(phases)):
        band_steps(mid, w2g, dr, phase, math.sin(a), math.cos(a), t, 0, lo[k], hi[k])
    angle = np.arctan(np.diff(h) / dr)
    below = np.degrees(angle - np.arctan(lo / dr)).min(axis=0)
    above = np.degrees(np.arctan(hi / dr) - angle).min(axis=0)
    slack = measurements.slope_slack(r, h, w2g, alpha, theta, phases)
    assert slack == pytest.approx(np.minimum(below, above), abs=1e-9)
    assert (slack < 0).any() and (slack > 0).any()  # the profile has bonds of both kinds


def test_settling_counts_the_segments_that_wait_for_a_steady_kink():
    """`settling` reads each run's segments against its schedule: spin-then-tilt's upright rotation and its ramp
    turn fixed numbers of rotations and are left out; a cap too short for the steady test (fewer rotations than
    it compares) leaves every waiting segment unsettled."""
    steps = sandspin.run(BEAKER, protocols.omega_steps([150.0, 250.0], 45.0))
    ramp = sandspin.run(BEAKER, protocols.spin_then_tilt(45.0, 230.0, tilt_rotations=3))
    out = measurements.settling(steps, ramp)
    turned = [*steps.segment_rotations.values, ramp.segment_rotations.values[-1]]
    assert len(ramp.segment) == 3
    assert out == {"segments": 3, "rotations": [min(turned), max(turned)], "cap": 60.0, "not_steady": 0}
    short = BEAKER.steady_rotations - 1
    capped = sandspin.run(BEAKER, protocols.omega_steps([150.0, 250.0], 45.0, rotations=short))
    assert list(capped.segment_rotations.values) == [short, short]
    assert measurements.settling(capped) == {"segments": 2, "rotations": [short, short], "cap": short, "not_steady": 2}
