"""Drive the 1D automaton through a preparation and rotations into an xarray Dataset.

Examples
--------
>>> from sandspin.params import RunParams
>>> ds = run(RunParams(alpha=45, R_max=2.0, dR=0.02, dphi_deg=3.0))
>>> sorted(ds.h.dims)
['R', 'step']
>>> bool(ds.R_k > ds.R_c)
True
"""

import math

import numpy as np
import xarray as xr

from . import kinks, protocols, theory
from ._io import atomic_path
from ._version import __version__
from .models import advance, initial_profile, site_radii
from .params import RunParams

LENGTH_UNIT = "g/omega^2"


def is_steady(history, n, tol):
    """True when the last ``n`` kink radii agree within ``tol`` (``nan`` matches only ``nan``)."""
    if len(history) < n:
        return False
    last = np.asarray(history[-n:], dtype=float)
    missing = np.isnan(last)
    if missing.all():
        return True
    return not missing.any() and float(np.ptp(last)) <= tol


def run(params=None, progress=False, **changes):
    """Run the automaton until the kink stops moving (or ``max_rotations``).

    Parameters
    ----------
    params : RunParams, optional
        The run; keyword ``changes`` are applied on top (``run(alpha=60)``).
    progress : bool
        Show a progress bar over rotations.

    Returns
    -------
    xarray.Dataset
        The last rotation ``h(step, R)`` with its ``phase``, ``alpha`` and
        ``omega_scale``; the fluid/solid map; the kink radii from both
        definitions; ``R_c`` and ``R_c_phi``; every parameter in ``attrs``.
    """
    params = params or RunParams()
    if changes:
        params = params.replace(**changes)
    R = site_radii(params)
    h = initial_profile(params)
    h_initial = h.copy()
    prep_phases, prep_alphas = protocols.preparation(params)
    advance(h, params, prep_phases, prep_alphas, record=False)
    step = prep_phases.size
    history = []
    bar = _progress(params.max_rotations, progress)
    for rotation in range(1, params.max_rotations + 1):
        phases, alphas = protocols.rotation(params, step)
        record = advance(h, params, phases, alphas)
        step += phases.size
        fluid = kinks.fluid_map(record, params.fluid_threshold)
        history.append(float(np.mean(kinks.border_radii(R, fluid))))
        bar.update(1)
        if rotation >= params.min_rotations and is_steady(history, params.steady_rotations, params.kink_tolerance):
            break
    bar.close()
    steady = is_steady(history, params.steady_rotations, params.kink_tolerance)
    return _dataset(params, R, h_initial, record, phases, alphas, fluid, history, steady)


def _progress(total, enabled):
    from tqdm.auto import tqdm

    return tqdm(total=total, desc="rotations", unit="rot", disable=not enabled, leave=False)


def _dataset(params, R, h_initial, record, phases, alphas, fluid, history, steady):
    left, right = kinks.border_radii(R, fluid)
    mean_profile = record.mean(axis=0)
    brk_left, brk_right = kinks.slope_breaks(R, mean_profile)
    length = {"units": LENGTH_UNIT}
    scalar = lambda value, **attrs: xr.DataArray(value, attrs=attrs)  # noqa: E731
    ds = xr.Dataset(
        {
            "h": (("step", "R"), record, {"long_name": "surface height", **length}),
            "phase": ("step", np.degrees(phases) % 360.0, {"long_name": "phase omega t", "units": "degree"}),
            "alpha": ("step", np.degrees(alphas), {"long_name": "tilt of the rotation axis", "units": "degree"}),
            "omega_scale": ("step", np.ones(phases.size), {"long_name": "omega / nominal omega", "units": "1"}),
            "h_initial": ("R", h_initial, {"long_name": "surface before spinning", **length}),
            "height_range": (
                "R",
                kinks.height_range(record),
                {"long_name": "height range over the rotation", **length},
            ),
            "fluid": ("R", fluid, {"long_name": "fluid-like site (height keeps changing)"}),
            "R_k_history": (
                "rotation",
                np.asarray(history),
                {"long_name": "kink radius after each rotation", **length},
            ),
            "R_k": scalar(0.5 * (left + right), long_name="kink radius, mean of both sides", **length),
            "R_k_left": scalar(left, long_name="kink radius on the R < 0 side", **length),
            "R_k_right": scalar(right, long_name="kink radius on the R > 0 side", **length),
            "break_R_left": scalar(brk_left.radius, long_name="slope break radius, R < 0 side", **length),
            "break_R_right": scalar(brk_right.radius, long_name="slope break radius, R > 0 side", **length),
            "break_jump_left": scalar(
                brk_left.jump_deg, long_name="change of surface angle at the break", units="degree"
            ),
            "break_jump_right": scalar(
                brk_right.jump_deg, long_name="change of surface angle at the break", units="degree"
            ),
            "R_c": scalar(float(theory.critical_radius(params.alpha, params.theta_f)), long_name="Eq. 7", **length),
            "R_c_phi": scalar(
                float(theory.azimuthal_critical_radius(params.alpha, params.theta_f)),
                long_name="azimuthal critical radius",
                **length,
            ),
        },
        coords={
            "step": np.arange(record.shape[0]),
            "R": ("R", R, {"long_name": "signed dimensionless radius r omega^2/g along the diameter", **length}),
            "rotation": np.arange(1, len(history) + 1),
        },
        attrs={
            **params.as_attrs(),
            "rotations": len(history),
            "steady": int(steady),
            "sandspin_version": __version__,
            "model": "1D cellular automaton of Yoon, Eom, Lee and Yu, PRL 82, 4639 (1999)",
            "dphi_rad": 2.0 * math.pi / params.steps_per_rotation,
            "conventions": "phase 90 deg puts the R > 0 end highest; R < 0 is azimuth phase + 180 deg",
        },
    )
    return ds


def summary(ds):
    """The numbers of a run as a plain dict (what ``sandspin run --json`` prints)."""
    out = {k: _num(ds[k]) for k in ("R_k", "R_k_left", "R_k_right", "R_c", "R_c_phi")}
    out.update(
        break_R_left=_num(ds.break_R_left),
        break_R_right=_num(ds.break_R_right),
        rotations=int(ds.attrs["rotations"]),
        steady=bool(ds.attrs["steady"]),
        alpha=float(ds.attrs["alpha"]),
        theta_f=float(ds.attrs["theta_f"]),
        init=str(ds.attrs["init"]),
    )
    return out


def _num(da):
    x = float(da)
    return None if math.isnan(x) else x


def save(ds, path):
    """Write ``ds`` to NetCDF atomically: a failed write leaves no file behind."""
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp)


__all__ = ["RunParams", "run", "save", "summary", "is_steady"]
