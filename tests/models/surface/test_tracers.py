"""Tracers carried by the whole surface's flux (``sandspin.models.surface.tracers``).

References: a uniform flux moves every tracer by ``q / layer`` (exact); a vortex with a given azimuthal speed
has the circulation ``2π r v`` (exact) and a solid-body rotation ``2π r² Ω`` (to the ring's width); the sand the
followed rotations carried moves the surface's first moment as far as the heights say (conservation).
"""

import math

import numpy as np
import pytest

from sandspin import grainpaths
from sandspin._validate import ParameterError
from sandspin.models.surface import tracers
from sandspin.models.surface.grid import Grid
from sandspin.models.surface.projection.options import ProjectionOptions
from sandspin.params import SurfaceParams


@pytest.fixture(scope="module")
def grid():
    return Grid.of(SurfaceParams(alpha=45, dR=0.1, R_max=1.0))


def test_a_uniform_flux_moves_every_tracer_by_the_flux_over_the_layer(grid):
    x, y = tracers.seeds(grid, every=3)
    near_axis = np.hypot(x, y) < 0.5
    x, y = x[near_axis], y[near_axis]
    q = np.zeros((2, *grid.mask.shape))
    q[0], q[1] = 0.006, -0.002
    x0, y0 = x.copy(), y.copy()
    tracers.carry(x, y, q, grid, layer=0.02)
    assert np.allclose(x - x0, 0.3, atol=1e-12) and np.allclose(y - y0, -0.1, atol=1e-12)


def test_a_tracer_is_not_carried_out_of_the_container(grid):
    x, y = np.array([0.95, 0.0]), np.array([0.0, 0.0])
    q = np.zeros((2, *grid.mask.shape))
    q[0] = 0.01
    tracers.carry(x, y, q, grid, layer=0.02)  # a move of half the radius
    assert x.tolist() == [0.95, 0.5]


def _swirl_flux(grid, speed, layer, duration):
    """The flux of surface grains moving round the axis at ``speed(r)`` (anticlockwise) for ``duration``."""
    X, Y = np.meshgrid(grid.x, grid.y)
    r = np.maximum(np.hypot(X, Y), 1e-300)
    v = speed(r)
    return np.stack([-Y / r * v, X / r * v]) * layer * duration * grid.mask


def test_the_circulation_of_a_vortex_is_its_speed_round_each_ring(grid):
    flux = _swirl_flux(grid, lambda r: np.full_like(r, 0.3), layer=0.05, duration=2.0)
    r, gamma = tracers.flux_circulation(flux, grid, layer=0.05, duration=2.0)
    filled = np.isfinite(gamma) & (r > 0.1)  # the first ring holds only the axis's cell, where v_phi is undefined
    assert filled.sum() >= 9
    assert np.allclose(gamma[filled], 2 * math.pi * r[filled] * 0.3, rtol=1e-12)


def test_a_solid_body_rotation_inside_the_kink_is_its_rate_and_nothing_outside(grid):
    """Ω = 0.7 out to r = 0.6, at rest beyond: the swirl rate inside is Ω to the ring's width (a ring's mean
    radius is within half a width of its middle), and 0 outside."""
    flux = _swirl_flux(grid, lambda r: np.where(r < 0.6, 0.7 * r, 0.0), layer=0.01, duration=1.0)
    r, gamma = tracers.flux_circulation(flux, grid, layer=0.01, duration=1.0)
    rings = np.isfinite(gamma) & (r > 0.2) & (r < 0.55)
    assert np.allclose(gamma[rings] / (2 * math.pi * r[rings] ** 2), 0.7, rtol=0.05 / 0.25)
    inside, outside = grainpaths.swirl_rates(r, gamma, r_k=0.6)
    assert inside == pytest.approx(0.7, rel=0.5)  # the innermost ring's mean radius may be twice its middle
    assert outside == 0.0


def test_a_swirl_that_turns_both_ways_has_a_small_mean_and_a_large_rms():
    """Rings turning at +1 and -1 in turn: the mean rate is 0 (to rounding), the rms 1; nothing outside."""
    r = (np.arange(8) + 0.5) * 0.1
    rate = np.where(np.arange(8) % 2 == 0, 1.0, -1.0)
    rate[6:] = 0.0
    gamma = 2 * math.pi * r**2 * rate
    assert grainpaths.swirl_rates(r, gamma, r_k=0.6) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert grainpaths.swirl_rates(r, gamma, r_k=0.6, how="rms") == pytest.approx((1.0, 0.0))


@pytest.fixture(scope="module")
def followed():
    p = SurfaceParams(alpha=60, dR=0.2, R_max=2.0, max_rotations=2, min_rotations=2, steady_rotations=2)
    return p, tracers.follow(p, layer=0.02)


def test_the_sand_the_tracers_follow_moves_the_surface_as_far_as_its_heights_do(followed):
    p, ds = followed
    X, Y = np.meshgrid(ds.x_cell.values, ds.y_cell.values)
    dh = (ds.h_end - ds.h_start).values
    inside = np.isfinite(dh)
    moment = np.array([(dh * X)[inside].sum(), (dh * Y)[inside].sum()])
    carried = np.array([float(ds[f].sum(dtype=float)) for f in ("flux_x", "flux_y")])
    assert np.abs(moment).max() > 0.1  # the rotation moves sand
    assert np.abs(carried - moment).max() <= 1e-6 * np.abs(moment).max()  # the flux is kept in float32


def test_the_tracers_are_carried_by_the_flux_they_keep(followed):
    """Replaying the kept flux step by step moves the tracers where they were found (float32 flux)."""
    p, ds = followed
    grid = Grid.of(p)
    x, y = ds.x.values[0].copy(), ds.y.values[0].copy()
    for k in range(ds.sizes["step"]):
        q = np.nan_to_num(np.stack([ds.flux_x.values[k], ds.flux_y.values[k]]).astype(float))
        tracers.carry(x, y, q, grid, ds.attrs["layer"])
    assert np.abs(x - ds.x.values[-1]).max() < 1e-4 * p.dR and np.abs(y - ds.y.values[-1]).max() < 1e-4 * p.dR
    assert np.abs(ds.x.values[-1] - ds.x.values[0]).max() > p.dR  # and they went somewhere


def test_the_tracers_start_in_every_band_and_their_dataset_has_units(followed):
    p, ds = followed
    assert set(grainpaths.BANDS) <= set(ds.band.values)
    assert ds.sizes["step"] == p.steps_per_rotation and ds.sizes["sample"] == p.steps_per_rotation + 1
    assert ds.x.attrs["units"] == "1" and ds.flux_x.attrs["units"] == "1"  # lengths in g/ω²
    assert ds.attrs["layer"] == 0.02 and ds.attrs["period"] == pytest.approx(2 * math.pi)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"rotations": 0}, "rotations"),
        ({"every": 1.5}, "every"),
        ({"layer": -0.1}, "layer"),
        ({"layer": None}, "layer"),  # a dimensionless run has no grain size
    ],
)
def test_bad_input_names_the_parameter(kwargs, name):
    p = SurfaceParams(alpha=60, dR=0.2, R_max=2.0)
    with pytest.raises(ParameterError) as err:
        tracers.follow(p, **({"layer": 0.02} | kwargs))
    assert err.value.parameter == name


@pytest.mark.parametrize("rule", [{"rule": "bond-clip"}, {"rule_options": ProjectionOptions(line_map="paper")}])
def test_a_rule_without_its_flux_is_refused(rule):
    p = SurfaceParams(alpha=60, dR=0.2, R_max=2.0, **rule)
    with pytest.raises(ParameterError, match="exact line map") as err:
        tracers.follow(p, layer=0.02)
    assert err.value.parameter == "params"


def _run(rotations, **kw):
    from sandspin import simulate

    n = rotations
    return simulate.run(
        SurfaceParams(alpha=60, dR=0.2, R_max=2.0, max_rotations=n, min_rotations=n, steady_rotations=2, **kw)
    )


def test_a_runs_dataset_keeps_the_sand_its_last_rotation_carried():
    """``flux_x``, ``flux_y`` of a 3-rotation run move the first moment by as much as the surface changed from
    the end of the same run stopped after 2 rotations; a rule that does not know its flux writes nan."""
    two, three = _run(2), _run(3)
    dh = (three.h.isel(step=-1) - two.h.isel(step=-1)).values
    X, Y = np.meshgrid(three.x.values, three.y.values)
    inside = np.isfinite(dh)
    moment = np.array([(dh * X)[inside].sum(), (dh * Y)[inside].sum()])
    carried = np.array([float(three.flux_x.sum()), float(three.flux_y.sum())])
    assert np.abs(moment).max() > 0.1
    assert np.abs(carried - moment).max() <= 1e-10 * np.abs(moment).max()
    assert np.isnan(three.flux_x.values[~inside]).all() and three.flux_x.attrs["units"] == "1"
    assert np.isnan(_run(2, rule="bond-clip").flux_x).all()
