"""Run the 2D surface automaton into an xarray Dataset, with its kink circle.

Examples
--------
>>> from sandspin.params2d import Container, SurfaceParams
>>> ds = run2d(SurfaceParams(alpha=20, dR=0.1, container=Container.disk(1.0), rotations=2, dphi_deg=6.0))
>>> sorted(ds.h.dims), ds.attrs["kink"]
(['x', 'y'], 'none')
"""

from collections import deque

import numpy as np
import xarray as xr
from tqdm.auto import tqdm

from . import kinks2d, theory
from ._version import __version__
from .models import automaton2d
from .params2d import SurfaceParams
from .simulate import json_number, save

MODEL = "2D surface automaton (Coulomb's cone per bond) after Yoon, Eom, Lee and Yu, PRL 82, 4639 (1999)"


def _schedule(params):
    """Phases and tilts (radians) of every step, and the rotation each belongs to (-1: preparation)."""
    n = params.steps_per_rotation
    dphi = 360.0 / n
    if params.init == "tilt":
        alphas = [np.full(n * params.rotations, params.alpha)]
        which = [np.repeat(np.arange(params.rotations), n)]
    else:
        upright = np.zeros(n)
        tilt = np.linspace(0, params.alpha, n * params.tilt_rotations + 1)[1:]
        alphas = [upright, tilt, np.full(n * params.rotations, params.alpha)]
        which = [np.full(upright.size + tilt.size, -1), np.repeat(np.arange(params.rotations), n)]
    alphas = np.concatenate(alphas)
    phases = params.phase0_deg + dphi * np.arange(1, alphas.size + 1)
    return np.radians(phases), np.radians(alphas), np.concatenate(which)


def run2d(params=None, frames=0, progress=False, **changes):
    """Run the 2D automaton: the preparation, then ``params.rotations`` rotations at the tilt.

    Parameters
    ----------
    params : SurfaceParams, optional
        Default ``SurfaceParams()``; keyword ``changes`` are applied on top.
    frames : int
        Surfaces to keep from the last rotation, evenly spaced (for animations).
    progress : bool
        Show a progress bar over rotations.

    Returns
    -------
    xarray.Dataset
        ``h`` (the final surface, NaN outside the container), ``height_range``
        over the last rotation, ``fluid`` (fluid-like in each of the last
        ``kink_rotations`` rotations, around the axis) and ``fluid_rotations``
        (in how many of them), ``R_k_rotation`` and ``residual_rotation`` (the
        circle of each rotation's fluid-like region alone), ``rounds_max``,
        optional ``h_frames``; attributes: the parameters, the kink circle
        fitted to the border of ``fluid`` (``R_k``, ``kink_x0``, ``kink_y0``,
        ``kink_residual``) or ``kink = "none"``, ``kink_window``, ``R_c``
        (Eq. 7) and ``R_c_phi``.
    """
    params = (params or SurfaceParams()).replace(**changes)
    grid = automaton2d.Grid.of(params)
    h = automaton2d.initial_surface(params, grid)
    mass0 = h[grid.mask].sum()
    phases, alphas, which = _schedule(params)
    n = params.steps_per_rotation
    prep = int(np.sum(which < 0))
    if prep:
        automaton2d.advance(h, params, grid, phases[:prep], alphas[:prep])
    x, y = grid.x, grid.y
    window = min(params.kink_rotations, params.rotations)
    radii, residuals, rounds = [], [], []
    regions = deque(maxlen=window)  # the fluid-like region of each rotation in the kink's window
    frame_steps = np.unique(np.linspace(0, n - 1, frames).round().astype(int)) if frames else ()
    bar = tqdm(range(params.rotations), desc="rotations", unit="rot", disable=not progress)
    for r in bar:
        sl = slice(prep + r * n, prep + (r + 1) * n)
        last = r == params.rotations - 1
        stats = automaton2d.advance(h, params, grid, phases[sl], alphas[sl], frame_steps if last else ())
        region = kinks2d.axis_region(
            kinks2d.fluid_map(stats.h_max - stats.h_min, grid.mask, params.fluid_threshold), x, y, grid.mask
        )
        regions.append(region)
        kink = kinks2d.region_kink(region, grid.mask, x, y)
        radii.append(np.nan if kink is None else kink.radius)
        residuals.append(np.nan if kink is None else kink.residual)
        rounds.append(int(stats.rounds.max()))
    height_range = stats.h_max - stats.h_min
    fluid = kinks2d.persistent_region(regions, x, y, grid.mask)
    kink = kinks2d.region_kink(fluid, grid.mask, x, y)
    outside = ~grid.mask
    ds = xr.Dataset(
        {
            "h": (("y", "x"), np.where(outside, np.nan, h), {"long_name": "surface height", "units": "g/omega^2"}),
            "height_range": (
                ("y", "x"),
                np.where(outside, np.nan, height_range),
                {"long_name": "height range over the last rotation", "units": "g/omega^2"},
            ),
            "fluid": (
                ("y", "x"),
                fluid.astype(np.int8),
                {"long_name": f"fluid-like in each of the last {window} rotations, around the axis"},
            ),
            "fluid_rotations": (
                ("y", "x"),
                np.sum(list(regions), axis=0).astype(np.int16),
                {"long_name": f"rotations of the last {window} in which the cell was fluid-like"},
            ),
            "mask": (("y", "x"), grid.mask.astype(np.int8), {"long_name": "inside the container"}),
            "R_k_rotation": (
                "rotation",
                np.array(radii),
                {"long_name": "radius of the circle fitted to the fluid-like region of each rotation alone"},
            ),
            "residual_rotation": (
                "rotation",
                np.array(residuals),
                {"long_name": "relative rms residual of that circle"},
            ),
            "rounds_max": ("rotation", np.array(rounds), {"long_name": "most relaxation rounds of one step"}),
        },
        coords={
            "x": ("x", x, {"units": "g/omega^2", "long_name": "x in the bucket's frame, from the axis"}),
            "y": ("y", y, {"units": "g/omega^2", "long_name": "y in the bucket's frame, from the axis"}),
            "rotation": np.arange(1, params.rotations + 1),
        },
    )
    if frames:
        ds["h_frames"] = (
            ("frame", "y", "x"),
            np.where(outside, np.nan, stats.frames),
            {"long_name": "surface during the last rotation", "units": "g/omega^2"},
        )
        ds = ds.assign_coords(
            frame_phase_deg=("frame", np.degrees(phases[prep + (params.rotations - 1) * n + frame_steps]))
        )
    attrs = dict(params.as_attrs())
    attrs.update(
        model=MODEL,
        sandspin_version=__version__,
        R_c=float(theory.critical_radius(params.alpha, params.theta_f)),
        R_c_phi=float(theory.azimuthal_critical_radius(params.alpha, params.theta_f)),
        mass_drift=float((h[grid.mask].sum() - mass0) / mass0) if mass0 else 0.0,
        kink_window=window,
        conventions="phase 90 deg puts +x highest; the bucket turns anticlockwise seen from above",
    )
    if kink is None:
        attrs["kink"] = "none"
    else:
        attrs.update(
            kink="circle",
            R_k=kink.radius,
            kink_x0=kink.x0,
            kink_y0=kink.y0,
            kink_residual=kink.residual,
            kink_points=kink.n_points,
        )
    ds.attrs = attrs
    return ds


def summary2d(ds):
    """The run's numbers as a JSON-ready dict."""
    a = ds.attrs
    return {
        "alpha": json_number(a["alpha"]),
        "theta_f": json_number(a["theta_f"]),
        "container": a["container_shape"],
        "kink": a["kink"],
        "R_k": json_number(a.get("R_k")),
        "kink_centre": [json_number(a.get("kink_x0")), json_number(a.get("kink_y0"))] if a["kink"] != "none" else None,
        "kink_residual": json_number(a.get("kink_residual")),
        "R_c": json_number(a["R_c"]),
        "R_c_phi": json_number(a["R_c_phi"]),
        "kink_window": int(a["kink_window"]),
        "R_k_rotation": [json_number(v) for v in ds.R_k_rotation.values],
        "mass_drift": json_number(a["mass_drift"]),
        "fluid_fraction": json_number(ds.fluid.sum() / ds["mask"].sum()),
    }


__all__ = ["run2d", "summary2d", "save"]
