"""Kink detection on synthetic profiles with known answers."""

import numpy as np
import pytest

from reference import kinks as ref
from sandspin import kinks
from sandspin.simulate import is_steady


def test_fluid_map_relative_threshold():
    record = np.zeros((3, 7))
    record[:, 3] = [0.0, 1.0, 0.5]
    record[:, 2] = [0.0, 0.02, 0.0]
    record[:, 1] = [0.0, 0.005, 0.0]
    assert kinks.fluid_map(record, 0.01).tolist() == [False, False, True, True, False, False, False]
    assert kinks.fluid_map(record, 0.5).tolist() == [False, False, False, True, False, False, False]


def test_static_record_is_solid_everywhere():
    record = np.tile(np.linspace(0, 5, 9), (4, 1))
    assert not kinks.fluid_map(record).any()


@pytest.mark.parametrize("threshold", [0.0, 1.0, -1])
def test_fluid_threshold_range(threshold):
    with pytest.raises(ValueError, match="threshold"):
        kinks.fluid_map(np.zeros((2, 3)), threshold)


def test_border_radii_sides_and_walls():
    R = np.arange(-5, 6) * 0.1
    fluid = np.zeros(11, bool)
    assert kinks.border_radii(R, fluid) == (0.0, 0.0)
    fluid[2:8] = True  # R = -0.3 … 0.2
    left, right = kinks.border_radii(R, fluid)
    assert left == pytest.approx(0.35) and right == pytest.approx(0.25)
    fluid[:] = True
    assert all(np.isnan(kinks.border_radii(R, fluid)))
    fluid[:] = False
    fluid[8:10] = True  # fluid away from the axis is not the central region
    assert kinks.border_radii(R, fluid) == (0.0, 0.0)


def test_slope_break_of_a_bowl_in_a_cone():
    """|R| < 0.6: the paraboloid R²/2 (surface angle 31° at the edge); outside: a 60° cone."""
    R = np.round(np.arange(-200, 201) * 0.01, 10)
    edge = 0.6
    h = np.where(np.abs(R) < edge, 0.5 * R**2, 0.5 * edge**2 + np.tan(np.radians(60)) * (np.abs(R) - edge))
    for side in kinks.slope_breaks(R, h):
        assert side.radius == pytest.approx(edge)
        # measured between the bonds two sites either side: inside, the slope at R = 0.575
        assert side.jump_deg == pytest.approx(60.0 - np.degrees(np.arctan(edge - 0.025)), abs=1e-9)


def test_slope_break_absent_on_a_smooth_profile():
    R = np.arange(-100, 101) * 0.01
    left, right = kinks.slope_breaks(R, 0.5 * R**2)
    assert np.isnan(left.radius) and np.isnan(right.radius)


def test_steady_detection():
    assert not is_steady([1.0, 1.2], 3, 0.01)
    assert is_steady([0.5, 1.0, 1.005, 0.999], 3, 0.01)
    assert not is_steady([1.0, 1.05, 1.0], 3, 0.01)
    assert is_steady([np.nan] * 3, 3, 0.01)
    assert not is_steady([1.0, np.nan, 1.0], 3, 0.01)


def test_angle_jumps_match_the_site_by_site_reference():
    rng = np.random.default_rng(5)
    r = np.arange(-30, 31) * 0.05
    h = np.cumsum(rng.normal(0.0, 0.2, r.size))
    left, right = kinks.angle_jumps(r, h, reach=5)
    for i in range(r.size):
        for side, got in ((1, right[i]), (-1, left[i])):
            if 5 <= i < r.size - 5:
                assert got == pytest.approx(ref.outward_angle_jump(h, i, 5, 0.05, side), abs=1e-12)
            else:
                assert np.isnan(got)


def _bowl_with_rings(r, rings, fluid_edge):
    """A static surface whose outward angle steps up by ``rings[radius]`` degrees at each radius."""
    angle = np.full(r.size, 20.0)
    for radius, jump in rings.items():
        angle += np.where(np.abs(r) > radius, jump, 0.0)
    slope = np.tan(np.radians(angle)) * np.sign(r)
    h = np.concatenate([[0.0], np.cumsum(0.5 * (slope[1:] + slope[:-1]) * np.diff(r))])
    record = np.stack([h, h, h])
    record[1, np.abs(r) < fluid_edge] += 0.3  # the centre keeps moving
    return record


def test_find_kinks_reports_border_and_every_frozen_ring_outermost_first():
    r = np.round(np.arange(-300, 301) * 0.01, 10)
    record = _bowl_with_rings(r, {1.0: 15.0, 2.0: 10.0}, fluid_edge=0.5)
    found = kinks.find_kinks(r, record)
    summary = [(k.kind, k.side, round(k.radius, 3)) for k in found]
    assert summary == [
        ("frozen", -1, 2.0),
        ("frozen", 1, 2.0),
        ("frozen", -1, 1.0),
        ("frozen", 1, 1.0),
        ("border", -1, 0.495),
        ("border", 1, 0.495),
    ]
    jumps = [round(k.jump_deg, 6) for k in found if k.kind == "frozen"]
    assert jumps == [10.0, 10.0, 15.0, 15.0]
    circles = kinks.pair_sides(found, lambda radius: 0.03)
    assert [(c["kind"], c["sides"], round(c["radius"], 3)) for c in circles] == [
        ("frozen", "both", 2.0),
        ("frozen", "both", 1.0),
        ("border", "both", 0.495),
    ]


def test_find_kinks_ignores_cliffs_weak_breaks_and_the_fluid_region():
    r = np.round(np.arange(-300, 301) * 0.01, 10)
    record = _bowl_with_rings(r, {1.0: 3.0, 0.3: 30.0}, fluid_edge=0.5)  # 3° is below the 5° threshold
    record[:, r > 2.0] += 0.05  # a one-bond cliff: a step in height, not a change of slope
    found = kinks.find_kinks(r, record)
    assert [k.kind for k in found] == ["border", "border"]  # the 30° break lies inside the fluid region


def test_find_kinks_when_the_fluid_region_reaches_a_wall():
    r = np.round(np.arange(-100, 101) * 0.01, 10)
    record = _bowl_with_rings(r, {0.5: 15.0}, fluid_edge=0.0)
    record[1, r < 0.2] += 0.3  # fluid from the left wall to R = 0.2
    found = kinks.find_kinks(r, record)
    assert [(k.kind, k.side, round(k.radius, 3)) for k in found] == [("frozen", 1, 0.5), ("border", 1, 0.195)]


def test_pair_sides_keeps_one_sided_kinks_apart():
    found = [kinks.Kink(1.0, -1, "frozen", 10.0), kinks.Kink(1.5, 1, "frozen", -8.0), kinks.Kink(0.4, 1, "border", 5.0)]
    circles = kinks.pair_sides(found, lambda radius: 0.1)
    assert [(c["sides"], c["radius_left"], c["radius_right"]) for c in circles] == [
        ("right", None, 1.5),
        ("left", 1.0, None),
        ("right", None, 0.4),
    ]
