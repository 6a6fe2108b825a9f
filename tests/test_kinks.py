"""Kink detection on synthetic profiles with known answers."""

import numpy as np
import pytest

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
