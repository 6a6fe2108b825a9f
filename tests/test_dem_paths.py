"""The grains' paths in the bucket's frame (``sandspin.dem.paths``) on beds whose motion is known exactly."""

import math

import numpy as np
import pytest
import xarray as xr

from sandspin.dem import paths

D, RPM, PER = 0.003, 120.0, 8
PERIOD = 60.0 / RPM


def _moving_bed(turn, wobble, radius=0.03, rotations=3):
    """One layer of grains on a square lattice of spacing ``D``, turning with the bucket. Relative to the bucket a
    grain that starts at radius ``r0`` turns about the axis at ``turn(r0)`` rad/s and its radius swings as
    ``r0 + wobble(r0) sin(2π t / T)``, T a rotation."""
    omega = 2 * math.pi * RPM / 60.0
    g = np.arange(-radius, radius + 1e-12, D)
    X, Y = (a.ravel() for a in np.meshgrid(g, g))
    keep = np.hypot(X, Y) <= radius - D
    X, Y = X[keep], Y[keep]
    r0, phi0 = np.hypot(X, Y), np.arctan2(Y, X)
    spin, amp = turn(r0), wobble(r0)
    steps = rotations * PER
    fields = {k: np.empty((steps, X.size)) for k in ("x", "y", "vx", "vy")}
    time = np.arange(steps) * PERIOD / PER
    for k, t in enumerate(time):
        w = 2 * math.pi * t / PERIOD
        r, phi = r0 + amp * np.sin(w), phi0 + spin * t
        v_r, v_phi = amp * 2 * math.pi / PERIOD * np.cos(w), r * spin
        xb, yb = r * np.cos(phi), r * np.sin(phi)
        vxb, vyb = v_r * np.cos(phi) - v_phi * np.sin(phi), v_r * np.sin(phi) + v_phi * np.cos(phi)
        c, s = math.cos(omega * t), math.sin(omega * t)
        fields["x"][k], fields["y"][k] = c * xb - s * yb, s * xb + c * yb  # the lab frame
        ux, uy = c * vxb - s * vyb, s * vxb + c * vyb
        fields["vx"][k], fields["vy"][k] = ux - omega * fields["y"][k], uy + omega * fields["x"][k]
    zeros = np.zeros((steps, X.size))
    return xr.Dataset(
        {
            **{k: (("snapshot", "grain"), v) for k, v in fields.items()},
            "z": (("snapshot", "grain"), zeros + 0.01),
            "vz": (("snapshot", "grain"), zeros),
            "radius": ("grain", np.full(X.size, 0.5 * D)),
            "theta": ("snapshot", omega * time),
            "time": ("snapshot", time),
        },
        attrs={"rpm": RPM, "snapshots_per_rotation": PER, "radius_cm": 100 * radius},
    )


R_K = 0.015
SWIRL = 2.0  # rad/s relative to the bucket, inside


def _swirl_inside(r0):
    return np.where(r0 < R_K - 2 * D, SWIRL, 0.0)


def _swing_just_inside(r0):
    """Half a diameter, for grains that stay just inside the kink wherever the swing takes them."""
    return np.where((r0 >= R_K - 1.5 * D) & (r0 < R_K - 0.5 * D), 0.5 * D, 0.0)


def test_a_whirlpool_inside_has_the_circulation_of_its_turn_and_none_outside():
    """Analytic: grains turning at Ω about the axis give Γ = 2π r ⟨r⟩ Ω round a ring; ⟨r⟩ is within half a ring
    width of the ring's middle, so the tolerance is 2π r Ω D / 2."""
    ds = _moving_bed(_swirl_inside, lambda r0: 0 * r0)
    r, gamma = paths.circulation(ds)
    for i in range(1, 3):  # rings wholly inside the swirl (it ends 3 diameters out)
        assert gamma[i] == pytest.approx(2 * math.pi * r[i] ** 2 * SWIRL, abs=2 * math.pi * r[i] * SWIRL * D / 2)
    np.testing.assert_array_equal(gamma[4:9], 0.0)  # at rest in the bucket


def test_grains_just_inside_swing_radially_without_drifting_round_the_axis():
    ds = _moving_bed(_swirl_inside, _swing_just_inside)
    p = paths.paths(ds, R_K)
    table = paths.summary(p)
    assert set(np.unique(p.band.values)) <= {"", *paths.BANDS}
    just = table["just inside"]
    assert just["grains"] > 10
    assert just["drift_d_per_rotation"] == 0.0
    assert just["radial_span_d"] == pytest.approx(1.0)  # 2 × 0.5 D: the snapshots fall on the swing's ends
    assert just["radial_net_d_per_rotation"] == pytest.approx(0.0, abs=1e-12)
    assert just["drift_over_span"] == 0.0
    inside = table["inside"]
    want = np.median(np.hypot(p.x[0], p.y[0]).values[p.band.values == "inside"]) * SWIRL * PERIOD / D
    assert inside["drift_d_per_rotation"] == pytest.approx(want, rel=1e-9)  # r Ω T, an arc a rotation
    assert table["outside"]["drift_d_per_rotation"] == 0.0
    assert table["outside"]["radial_span_d"] == pytest.approx(0.0, abs=1e-12)  # at rest, to the rounding of a turn


def test_a_window_longer_than_the_run_is_refused():
    ds = _moving_bed(_swirl_inside, _swing_just_inside, rotations=2)
    assert len(paths.window(ds, 1)) == PER + 1
    with pytest.raises(ValueError, match="rotations = 2 is out of range: the run holds 16 snapshots, 8 a rotation"):
        paths.window(ds, 2)
