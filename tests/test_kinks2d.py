"""The 2D kink analysis on surfaces whose answer is known."""

import numpy as np
import pytest

from sandspin import kinks
from sandspin.kinks import fluid_between
from sandspin.kinks2d import border_points, find_kink, fit_circle, frozen_circles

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


def _revolved(profile, x, y, mask):
    """A surface whose height at distance r from the axis is ``profile(r)``, 0 outside ``mask``."""
    return np.where(mask, profile(np.hypot(*np.meshgrid(x, y))), 0.0)


def _steepening(r, at=1.2):
    """A cone that steepens at ``at`` by some 30° of surface angle: a frozen kink's shape on the diameter."""
    return 0.2 * r + 0.8 * np.maximum(r - at, 0.0)


def test_a_revolved_frozen_kink_is_where_the_diameters_detector_puts_it():
    # the slow twin: the diameter's detector (kinks.find_kinks) on the same profile through the axis
    x, y, X, Y = _grid()
    mask = np.hypot(X, Y) <= 1.98
    h = _revolved(_steepening, x, y, mask)
    r = x[np.abs(x) <= 1.95]
    (frozen,) = [k for k in kinks.find_kinks(r, np.stack([_steepening(np.abs(r))] * 2)) if k.side > 0]
    (circle,) = frozen_circles(h, mask, x, y, border=0.4)
    assert frozen.kind == "frozen" and circle.radius == pytest.approx(frozen.radius, abs=DX)
    assert circle.jump_deg == pytest.approx(frozen.jump_deg, abs=1.0) and circle.share == 1.0


def test_frozen_circles_on_a_tilted_surface_outermost_first():
    # the bucket's solid region is no cone: a tilt under two circles of break at 1.0 and 1.45
    x, y, X, Y = _grid()
    mask = np.hypot(X, Y) <= 1.98
    h = 0.3 * X + _revolved(lambda r: _steepening(r, 1.0) + 0.8 * np.maximum(r - 1.45, 0.0), x, y, mask)
    circles = frozen_circles(h, mask, x, y, border=0.3)
    assert [c.radius for c in circles] == pytest.approx([1.45, 1.0], abs=DX)


def test_no_circle_without_a_break_all_round():
    x, y, X, Y = _grid()
    mask = np.hypot(X, Y) <= 1.98
    assert frozen_circles(0.05 * np.hypot(X, Y) ** 2, mask, x, y, border=0.3) == []  # smooth: no break
    crease = 0.2 * np.hypot(X, Y) + 0.8 * np.maximum(X - 1.0, 0.0)  # a straight crease: some rays only
    assert frozen_circles(crease, mask, x, y, border=0.3) == []
    h = _revolved(_steepening, x, y, mask)
    assert frozen_circles(h, mask, x, y, border=1.15) == []  # within 2 reach of the border: its own slope
    assert frozen_circles(h, mask, x, y, border=float("nan")) == []  # fluid to the wall: nothing is solid


def test_a_frozen_half_circle_about_an_axis_on_a_wall():
    # only the rays into the box reach the break: the share counts those
    x = np.arange(0, 2.0, DX) + DX / 2
    y = np.arange(-2.0, 2.0, DX) + DX / 2
    mask = np.ones((y.size, x.size), dtype=bool)
    mask[[0, -1], :] = mask[:, [0, -1]] = False
    h = _revolved(_steepening, x, y, mask)
    (circle,) = frozen_circles(h, mask, x, y, border=0.4)
    assert circle.radius == pytest.approx(1.2, abs=DX) and circle.share >= 0.9


def test_a_break_cut_off_by_the_wall_is_no_circle():
    # the break's run of strong jumps reaches the wall's unmeasured sites: it cannot be placed
    x, y, X, Y = _grid()
    mask = np.hypot(X, Y) <= 1.98
    assert frozen_circles(_revolved(lambda r: _steepening(r, 1.65), x, y, mask), mask, x, y, border=0.4) == []


def test_the_whole_surface_reports_the_frozen_circles_of_its_last_surface():
    # a segment's end: the border of the region that flowed in every rotation, then the breaks outside it
    from sandspin.models.surface.model import RasterModel
    from sandspin.params import SurfaceParams

    model = RasterModel(SurfaceParams(dR=DX, R_max=2.0))
    g = model.grid
    r = np.hypot(*np.meshgrid(g.x, g.y))
    window = model.new_window()
    window.frames = np.where(g.mask, _steepening(r), 0.0)[None]
    window.regions.append(g.mask & (r < 0.5))
    border, frozen = model.kinks_at_end(window)
    assert (border.kind, border.side, frozen.kind, frozen.side) == ("border", 0, "frozen", 0)
    assert border.radius == pytest.approx(0.5, abs=DX) and frozen.radius == pytest.approx(1.2, abs=DX)


def test_a_break_that_runs_on_from_the_borders_own_slope_change_is_no_circle():
    # a steepening that begins inside the excluded sites beyond the border: the run is cut off at its inner end
    x, y, X, Y = _grid()
    mask = np.hypot(X, Y) <= 1.98
    h = _revolved(lambda r: 0.2 * r + 0.8 * np.maximum(r - 1.0, 0.0), x, y, mask)
    start = kinks.solid_start(0.4, DX, kinks.ANGLE_REACH) * DX  # 0.95: the break's run spans it
    assert start == pytest.approx(0.95) and frozen_circles(h, mask, x, y, border=0.4) == []
    assert [round(c.radius, 2) for c in frozen_circles(h, mask, x, y, border=0.2)] == [1.0]
