"""Grains' paths in the bucket's frame, whichever model made them: bands against the kink, drift, the swirl.

The paper says that inside the kink the surface grains swirl "like a whirlpool" (its claim 20), and that grains
just inside the kink "show nearly circular trajectories without relative movement in the azimuthal direction"
(the assumption behind its 1D automaton). Both the particle bucket (:mod:`sandspin.dem.paths`, its grains) and the
whole surface (:mod:`sandspin.models.surface.tracers`, tracers carried by its flux) give paths; this module
measures them alike:

* **bands**: the grains at the start of a window of whole rotations, by where they start: *inside* (more than
  ``2 d`` inside the kink), *just inside* (within ``2 d`` inside it) and *outside* (more than ``d`` outside it),
  ``d`` the resolution (a grain diameter, a grid spacing);
* **azimuthal drift**: the arc ``r Δφ`` a grain turns through relative to the bucket over the window, per
  rotation (Δφ unwrapped, ``r`` its mean radius); **radial motion**: the span of its radius over the window;
  **travel**: the length of its path in the bucket's frame, per rotation (a lower bound, from the samples);
* **circulation**: ``Γ(r) = 2π r ⟨v_φ⟩`` round each ring, from velocities relative to the bucket averaged over
  the ring. A whirlpool has ``Γ ≠ 0`` inside; a bed that rests in the bucket has ``Γ = 0``.

Examples
--------
>>> bands(np.array([0.001, 0.011, 0.02]), r_k=0.012, d=0.003)
array(['inside', 'just inside', 'outside'], dtype='<U11')
>>> turn = np.linspace(0.0, 1.0, 5)[:, None]   # one grain at r = 2 turning a radian, over one rotation
>>> p = path_dataset(2 * np.cos(turn), 2 * np.sin(turn), r_k=3.0, d=0.25, rotations=1)
>>> float(p.drift[0]), float(p.radial_span[0]), round(float(p.travel[0]), 3), str(p.band.values[0])
(2.0, 0.0, 1.995, 'inside')
"""

import math

import numpy as np
import xarray as xr

BANDS = ("inside", "just inside", "outside")


def bands(r, r_k, d):
    """The band of each starting radius ``r`` against the kink ``r_k`` (resolution ``d``); '' between them."""
    out = np.full(np.shape(r), "", dtype="<U11")
    out[r < r_k - 2 * d] = "inside"
    out[(r >= r_k - 2 * d) & (r < r_k)] = "just inside"
    out[r >= r_k + d] = "outside"
    return out


def path_dataset(x, y, r_k, d, rotations, z=None, time="snapshot", times=None, grains=None, units="m"):
    """The paths ``x``, ``y`` (and ``z``), shape ``(time, grain)`` over ``rotations`` whole rotations, with each
    grain's band (:func:`bands`), ``drift`` (its azimuthal drift per rotation), ``radial_span`` (the span of its
    radius), ``radial_net`` (its change of radius per rotation) and ``travel`` (its path's length per rotation),
    as a Dataset; attributes ``r_k``,
    ``rotations`` and ``grain_diameter`` (the resolution ``d``)."""
    r = np.hypot(x, y)
    turn = np.unwrap(np.arctan2(y, x), axis=0)
    length = {"units": units}
    data = {"x": ((time, "grain"), x, length), "y": ((time, "grain"), y, length)}
    if z is not None:
        data["z"] = ((time, "grain"), z, length)
    data |= {
        "band": ("grain", bands(r[0], r_k, d)),
        "drift": (
            "grain",
            (turn[-1] - turn[0]) * r.mean(axis=0) / rotations,
            {"long_name": "azimuthal drift relative to the bucket, per rotation", **length},
        ),
        "radial_span": ("grain", r.max(axis=0) - r.min(axis=0), {"long_name": "span of the radius", **length}),
        "radial_net": ("grain", (r[-1] - r[0]) / rotations, {"long_name": "radial change per rotation", **length}),
        "travel": (
            "grain",
            np.hypot(np.diff(x, axis=0), np.diff(y, axis=0)).sum(axis=0) / rotations,
            {"long_name": "length of the path in the bucket's frame, per rotation", **length},
        ),
    }
    coords = {
        time: np.arange(x.shape[0]) if times is None else np.asarray(times),
        "grain": np.arange(x.shape[1]) if grains is None else np.asarray(grains),
    }
    return xr.Dataset(data, coords=coords, attrs={"r_k": r_k, "rotations": rotations, "grain_diameter": d})


def ring_circulation(r, v_phi, width, n_rings):
    """``(r_mid, Γ)``: ``Γ = 2π r ⟨v_φ⟩`` round each of ``n_rings`` rings of ``width`` from the axis, ``⟨v_φ⟩`` the
    mean of the samples ``v_phi`` at radii ``r`` in the ring (nan where it has none)."""
    ring = np.minimum((np.asarray(r) / width).astype(int), n_rings - 1)
    total = np.bincount(ring, weights=v_phi, minlength=n_rings)
    count = np.bincount(ring, minlength=n_rings)
    r_mid = (np.arange(n_rings) + 0.5) * width
    with np.errstate(invalid="ignore", divide="ignore"):
        return r_mid, 2 * math.pi * r_mid * total / count


def summary(path_ds):
    """Per band: grains, and the median absolute drift per rotation, radial span and absolute radial change per
    rotation, in units of the resolution; the drift over the radial span (the paper's 'no relative azimuthal
    movement' is a small one); and the share of grains whose path is longer than the resolution per rotation
    (those that move)."""
    d = float(path_ds.attrs["grain_diameter"])
    out = {}
    for band in BANDS:
        pick = path_ds.band.values == band
        if not pick.any():
            out[band] = {"grains": 0}
            continue
        drift = float(np.median(np.abs(path_ds.drift.values[pick]))) / d
        span = float(np.median(path_ds.radial_span.values[pick])) / d
        out[band] = {
            "grains": int(pick.sum()),
            "drift_d_per_rotation": drift,
            "radial_span_d": span,
            "radial_net_d_per_rotation": float(np.median(np.abs(path_ds.radial_net.values[pick]))) / d,
            "drift_over_span": drift / span if span > 0 else (0.0 if drift == 0 else math.inf),
            "moving_share": float(np.mean(path_ds.travel.values[pick] > d)) if "travel" in path_ds else math.nan,
        }
    return out


def swirl_rates(r, gamma, r_k, how="mean"):
    """The angular rate of the swirl, ``Γ / (2π r²)`` (rad per unit time relative to the bucket), over the rings
    inside the kink ``r_k`` and over those outside it (more than one ring out); nan where there are none.

    ``how``: ``"mean"`` (its sign says which way the sand turns on the whole) or ``"rms"`` (how fast it turns,
    either way: a swirl whose sense changes with the radius has a small mean).
    """
    rate = gamma / (2 * math.pi * r**2)
    width = r[1] - r[0] if r.size > 1 else r[0] * 2
    average = {"mean": np.mean, "rms": lambda v: np.sqrt(np.mean(v**2))}[how]
    rings = (np.isfinite(rate) & (r < r_k), np.isfinite(rate) & (r > r_k + width))
    return tuple(float(average(rate[pick])) if pick.any() else math.nan for pick in rings)
