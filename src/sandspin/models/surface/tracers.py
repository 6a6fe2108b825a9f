"""Tracer grains carried by the whole surface's flux: their paths and the swirl, over chosen rotations.

The projection knows the sand each step moves across each bond (its multipliers): a depth-integrated transport
``q`` at each cell, a height times a distance (``StepStats.flux``). The automaton has no depth, so a grain on the
surface is taken to move with a flowing layer of thickness ``layer``, by ``q / layer`` in a step, and not at all
where nothing flows. ``layer`` is an assumption, ten grain diameters by default: a dense surface flow on a heap
is 10 to 20 grains deep (GDR MiDi, Eur. Phys. J. E 14, 341 (2004)), and the sand's grains are 0.25–0.35 mm.
The distances the tracers travel scale as ``1 / layer``; which way they go, the ratio of their drift to their
radial motion and the sign of the circulation do not (docs/model.md, "Tracers").

The tracers start at the centres of every ``every``-th cell in x and y, and move in the bucket's frame (where the
grid is fixed) by the flux of each step, interpolated bilinearly between cell centres; a move that would leave
the container is not made. Their paths are measured as the particle bucket's grains' are (:mod:`sandspin.grainpaths`).

Examples
--------
>>> from sandspin.params import SurfaceParams
>>> p = SurfaceParams(alpha=60, dR=0.2, R_max=2.0, max_rotations=2, min_rotations=2, steady_rotations=2)
>>> ds = follow(p, layer=0.02)
>>> ds.sizes["sample"], ds.sizes["step"], sorted(set(ds.band.values.tolist()) - {""})
(601, 600, ['inside', 'just inside', 'outside'])
>>> bool(ds.swirl_rms_inside > 10 * ds.swirl_rms_outside)   # the sand inside the kink turns; outside it rests
True
"""

import math

import numpy as np
from scipy.ndimage import map_coordinates

from ... import budget, grainpaths
from ..._validate import ParameterError
from ...params.units import MM
from .. import outputs

#: Default thickness of the flowing layer, in grain diameters.
LAYER_GRAINS = 10


def default_layer(params, schedule):
    """Ten grain diameters of the run's material in metres, for a physical run; a dimensionless run has none."""
    grain = params.material.grain_mm if schedule.physical else None
    if grain is None:
        raise ParameterError(
            "layer = None is not allowed here: a dimensionless run (or a material without a grain size) needs "
            "the flowing layer's thickness, in g/omega^2",
            "layer",
            None,
            "0 < layer (the run's length unit)",
        )
    return LAYER_GRAINS * grain * MM


def seeds(grid, every):
    """``(x, y)`` of the tracers: the centres of every ``every``-th cell in x and y inside the container."""
    j, i = np.nonzero(grid.mask)
    pick = (j % every == 0) & (i % every == 0)
    return grid.x[i[pick]], grid.y[j[pick]]


def carry(x, y, q, grid, layer):
    """Move the tracers at ``(x, y)`` by one step's flux ``q`` (shape ``(2, ny, nx)``) over a layer of thickness
    ``layer``, in place; a tracer whose move would leave the container stays."""
    at = np.stack([y / grid.spacing - grid.y_off, x / grid.spacing - grid.x_off])
    dx = map_coordinates(q[0], at, order=1, mode="constant", cval=0.0) / layer
    dy = map_coordinates(q[1], at, order=1, mode="constant", cval=0.0) / layer
    i = np.rint((x + dx) / grid.spacing - grid.x_off).astype(int)
    j = np.rint((y + dy) / grid.spacing - grid.y_off).astype(int)
    ny, nx = grid.mask.shape
    inside = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
    inside[inside] = grid.mask[j[inside], i[inside]]
    x[inside] += dx[inside]
    y[inside] += dy[inside]


def flux_circulation(flux, grid, layer, duration):
    """``(r, Γ)`` of the sand carried over ``duration`` (``flux``, shape ``(2, ny, nx)``): the surface grains' mean
    velocity relative to the bucket is ``flux / (layer · duration)``, and ``Γ = 2π r ⟨v_φ⟩`` round rings one cell
    wide (:func:`sandspin.grainpaths.ring_circulation`); positive in the sense of the bucket's spin."""
    X, Y = np.meshgrid(grid.x, grid.y)
    inside = grid.mask
    r = np.hypot(X[inside], Y[inside])
    v_x, v_y = (flux[k][inside] / (layer * duration) for k in range(2))
    v_phi = (X[inside] * v_y - Y[inside] * v_x) / np.maximum(r, 1e-300)
    return grainpaths.ring_circulation(r, v_phi, grid.spacing, int(math.ceil(r.max() / grid.spacing)) + 1)


def follow(params, schedule=None, rotations=1, layer=None, every=2, progress=False):
    """Run ``params`` through ``schedule`` (:func:`sandspin.drive.drive`), then follow tracers for ``rotations``
    more rotations at its last tilt and rate; returns the paths and the swirl as a Dataset.

    Parameters
    ----------
    params : SurfaceParams or SurfaceExperimentParams
        A whole-surface run with the projection's exact line map (the rule that knows its flux).
    schedule : Schedule, optional
        Default: that of a dimensionless run (:func:`sandspin.drive.schedule_for`); a physical run needs one.
    rotations : int
        Rotations to follow (at least 1).
    layer : float, optional
        Thickness of the flowing layer in the run's length unit; default ten grain diameters of the material
        (physical runs only).
    every : int
        A tracer at every ``every``-th cell in x and y.
    progress : bool
        Show the drive's progress bar.

    Returns
    -------
    xarray.Dataset
        ``x``, ``y`` (sample, grain): the tracers after each step (sample 0 is the start), with ``band``,
        ``drift``, ``radial_span`` and ``radial_net`` (:func:`sandspin.grainpaths.path_dataset`); ``flux_x``,
        ``flux_y`` (step, y_cell, x_cell): the sand each step carried; ``h_start``, ``h_end`` (y_cell, x_cell): the
        surface before and after the followed rotations; ``circulation`` (ring): Γ(r) from the sand carried
        over the rotations; attributes ``r_k`` (the kink's radius after the drive), ``alpha`` (degrees),
        ``layer``, ``period`` (of one rotation), ``swirl_inside``, ``swirl_outside`` and ``swirl_rms_inside``,
        ``swirl_rms_outside`` (:func:`sandspin.grainpaths.swirl_rates`: the mean and the rms, rad per unit time).
    """
    from ... import drive

    for name, value, low in (("rotations", rotations, 1), ("every", every, 1)):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
            raise ParameterError(
                f"{name} = {value!r} is out of range: allowed integer {name} >= {low}", name, value, f"{name} >= {low}"
            )
    if getattr(params, "dimensions", 1) != 2 or params.rule != "projection" or params.rule_options.line_map != "exact":
        raise ParameterError(
            "params is not allowed here: the tracers need the whole surface's projection rule with its exact line "
            "map (the rule that knows which grains it moved)",
            "params",
            type(params).__name__,
            "SurfaceParams or SurfaceExperimentParams with rule = 'projection', line_map = 'exact'",
        )
    schedule = drive.schedule_for(params) if schedule is None else schedule
    if layer is None:
        layer = default_layer(params, schedule)
    if not (isinstance(layer, int | float) and math.isfinite(layer) and layer > 0):
        raise ParameterError(
            f"layer = {layer!r} is out of range: allowed 0 < layer", "layer", layer, "0 < layer (the run's unit)"
        )
    from ..base import model_for

    n = rotations * params.steps_per_rotation
    budget.check(params, schedule, frames=n)  # the kept flux weighs about one surface a step
    model = model_for(params)
    state = drive.drive(params, schedule, progress=progress, model=model)
    grid = model.grid
    r_k = float(model.circle(model.persistent(state.window))[0])
    phases, alphas, w2gs = drive.steps_after(params, schedule, state, n)
    h_start = np.where(grid.mask, state.h, np.nan)
    x, y = seeds(grid, every)
    xs, ys = np.empty((n + 1, x.size)), np.empty((n + 1, x.size))
    xs[0], ys[0] = x, y
    step_flux = np.empty((n, 2, *grid.mask.shape), dtype=np.float32)
    for k in range(n):
        stats, _ = model.advance(state.h, phases[k : k + 1], alphas[k : k + 1], w2gs[k : k + 1], record=False)
        step_flux[k] = stats.flux
        carry(x, y, stats.flux, grid, layer)
        xs[k + 1], ys[k + 1] = x, y
    period = 60.0 / state.seg_rpm if schedule.physical else 2 * math.pi
    ring_r, gamma = flux_circulation(step_flux.sum(axis=0, dtype=float), grid, layer, rotations * period)
    inside, outside = grainpaths.swirl_rates(ring_r, gamma, r_k)
    rms_inside, rms_outside = grainpaths.swirl_rates(ring_r, gamma, r_k, how="rms")
    unit = outputs.unit(outputs.LENGTH, schedule.physical)
    out = grainpaths.path_dataset(xs, ys, r_k, grid.spacing, rotations, time="sample", units=unit)
    step_flux[:, :, ~grid.mask] = np.nan
    area = outputs.unit(outputs.AREA, schedule.physical)
    for k, axis in enumerate("xy"):
        out[f"flux_{axis}"] = (
            ("step", "y_cell", "x_cell"),
            step_flux[:, k],
            {"long_name": f"sand carried along {axis} in the step", "units": area},
        )
    for name, h, when in (("h_start", h_start, "before"), ("h_end", np.where(grid.mask, state.h, np.nan), "after")):
        out[name] = (
            ("y_cell", "x_cell"),
            h,
            {"long_name": f"surface height {when} the followed rotations", "units": unit},
        )
    rate = f"{area}/s" if schedule.physical else f"{area} omega"
    out["circulation"] = (
        "ring",
        gamma,
        {"long_name": "circulation 2 pi r <v_phi> of the surface grains relative to the bucket", "units": rate},
    )
    out = out.assign_coords(
        step=np.arange(1, n + 1),
        ring=("ring", ring_r, {"long_name": "middle of the ring, from the axis", "units": unit}),
        x_cell=("x_cell", grid.x, {"long_name": "x of the cells' centres in the bucket's frame", "units": unit}),
        y_cell=("y_cell", grid.y, {"long_name": "y of the cells' centres in the bucket's frame", "units": unit}),
    )
    out.attrs |= {
        "alpha": float(state.seg_alpha),
        "layer": float(layer),
        "period": float(period),
        "rpm": float(state.seg_rpm) if schedule.physical else float("nan"),
        "swirl_inside": inside,
        "swirl_outside": outside,
        "swirl_rms_inside": rms_inside,
        "swirl_rms_outside": rms_outside,
        "time_unit": "s" if schedule.physical else "1/omega",
        "frame_convention": (
            "the bucket's frame; phase 90 deg puts +x highest; the bucket turns anticlockwise seen from above"
        ),
    }
    return out
