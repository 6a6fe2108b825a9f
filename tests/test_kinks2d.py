"""The 2D kink analysis on surfaces whose answer is known."""

import numpy as np
import pytest

from sandspin.kinks import fluid_between
from sandspin.kinks2d import border_points, find_kink, fit_circle

DX = 0.05


def _grid(half=2.0, x0=0.0):
    x = np.arange(-half, half + DX / 2, DX) + x0
    y = np.arange(-half, half + DX / 2, DX)
    return x, y, *np.meshgrid(x, y)


def test_fit_circle_recovers_a_circle_from_noisy_points():
    rng = np.random.default_rng(1)
    t = rng.uniform(0, 2 * np.pi, 400)
    r = 1.3 + rng.normal(0, 0.01, t.size)
    k = fit_circle(np.column_stack((0.2 + r * np.cos(t), -0.1 + r * np.sin(t))))
    assert (k.x0, k.y0, k.radius) == pytest.approx((0.2, -0.1, 1.3), abs=3e-3)
    assert k.residual == pytest.approx(0.01 / 1.3, rel=0.15)


def test_a_fluid_disc_about_the_axis_gives_its_circle():
    x, y, X, Y = _grid()
    mask = np.hypot(X, Y) <= 1.98
    rng = np.where(np.hypot(X, Y) < 1.2, 0.5, 1e-5)  # solid cells move a little, below the 1 % threshold
    k = find_kink(rng, mask, x, y)
    assert k.radius == pytest.approx(1.2, abs=DX)
    assert k.centre_offset < DX and k.residual < 0.02


def test_a_fluid_half_disc_against_a_side_wall_is_a_semicircle_centred_on_the_wall():
    x = np.arange(0, 2.0, DX) + DX / 2  # the wall is at x = 0, the axis on it
    y = np.arange(-2.0, 2.0, DX) + DX / 2
    X, Y = np.meshgrid(x, y)
    mask = np.ones_like(X, dtype=bool)
    rng = np.where(np.hypot(X, Y) < 1.0, 0.4, 0.0)
    k = find_kink(rng, mask, x, y)
    assert k.radius == pytest.approx(1.0, abs=DX)
    assert abs(k.x0) < DX and abs(k.y0) < DX
    points = border_points(fluid_between(np.zeros_like(rng), rng, mask=mask), mask, x, y)
    assert points[:, 0].min() > 0  # no border point on the wall itself


def test_no_kink_when_the_axis_is_solid_or_the_fluid_fills_the_container():
    x, y, X, Y = _grid()
    mask = np.hypot(X, Y) <= 1.98
    assert find_kink(np.zeros_like(X), mask, x, y) is None
    ring = np.where((np.hypot(X, Y) > 1.0) & (np.hypot(X, Y) < 1.5), 0.3, 0.0)
    assert find_kink(ring, mask, x, y) is None  # the moving ring does not hold the axis
    assert find_kink(np.where(mask, 0.3, 0.0), mask, x, y) is None


def test_the_kink_of_a_window_borders_the_sand_fluid_in_every_rotation():
    """Intermittent avalanches beyond a steady fluid disc do not move the kink of the window."""
    from sandspin.kinks2d import axis_region, persistent_region, region_kink

    x, y, X, Y = _grid()
    mask = np.hypot(X, Y) <= 1.98
    rng = np.random.default_rng(5)
    r = np.hypot(X, Y)
    regions = [(r < 1.0) | ((r < 1.6) & (rng.random(r.shape) < 0.5)) for _ in range(10)]
    k = region_kink(persistent_region(regions, x, y, mask), mask, x, y)
    assert k.radius == pytest.approx(1.0, abs=DX) and k.centre_offset < DX and k.residual < 0.03
    single = region_kink(axis_region(regions[0], x, y, mask), mask, x, y)
    assert single.radius > 1.1  # one rotation alone sees the avalanches too
