"""The grains' paths in the bucket's frame: azimuthal drift against radial motion, and the swirl's circulation.

The paper says that inside the kink the surface grains swirl "like a whirlpool" (its claim 20), and that grains
just inside the kink "show nearly circular trajectories without relative movement in the azimuthal direction"
(the assumption behind its 1D automaton). The DEM has every grain's path, sampled at its snapshots:

* **bands**: the surface grains at the start of a window of whole rotations, by where they start: *inside*
  (more than ``2 d`` inside the kink), *just inside* (within ``2 d`` inside it) and *outside* (more than one
  diameter outside it);
* **azimuthal drift**: the arc ``r Δφ`` a grain turns through relative to the bucket over the window, per
  rotation (Δφ unwrapped, ``r`` its mean radius); **radial motion**: the span of its radius over the window;
* **circulation**: ``Γ(r) = 2π r ⟨v_φ⟩`` round each ring, from the surface grains' velocities relative to the
  bucket averaged over the ring and the window's snapshots. A whirlpool has ``Γ ≠ 0`` inside; a bed that rests in
  the bucket has ``Γ = 0``.

Examples
--------
>>> bands(np.array([0.001, 0.011, 0.02]), r_k=0.012, d=0.003)
array(['inside', 'just inside', 'outside'], dtype='<U11')
"""

import math

import numpy as np
import xarray as xr

from .analysis import _positions, bucket_frame, surface

BANDS = ("inside", "just inside", "outside")


def bands(r, r_k, d):
    """The band of each starting radius ``r`` against the kink ``r_k`` (grain diameter ``d``); '' between them."""
    out = np.full(np.shape(r), "", dtype="<U11")
    out[r < r_k - 2 * d] = "inside"
    out[(r >= r_k - 2 * d) & (r < r_k)] = "just inside"
    out[r >= r_k + d] = "outside"
    return out


def window(ds, rotations=1):
    """The snapshots of the last ``rotations`` whole rotations of ``ds``, both ends included."""
    per = int(ds.attrs["snapshots_per_rotation"])
    n = ds.sizes["snapshot"]
    if n < per * rotations + 1:
        raise ValueError(
            f"rotations = {rotations} is out of range: the run holds {n} snapshots, {per} a rotation; "
            f"allowed at most {(n - 1) // per}"
        )
    return list(range(n - per * rotations - 1, n))


def paths(ds, r_k, rotations=1, n_az=24):
    """The paths of the surface grains over the last ``rotations`` rotations, in the bucket's frame, as a Dataset.

    The grains are the surface grains of the window's first snapshot (:func:`sandspin.dem.analysis.surface`);
    ``x``, ``y``, ``z`` their positions at each of its snapshots, ``band`` where they start against the kink
    ``r_k`` (:func:`bands`), ``drift`` their azimuthal drift per rotation (m), ``radial_span`` the span of their
    radius over the window (m) and ``radial_net`` its change per rotation (m).
    """
    snaps = window(ds, rotations)
    grains = surface(ds, snaps[0], n_az)["grain"]
    xyz = np.stack([_positions(ds, s)[grains] for s in snaps])  # (snapshot, grain, 3)
    r = np.hypot(xyz[..., 0], xyz[..., 1])
    turn = np.unwrap(np.arctan2(xyz[..., 1], xyz[..., 0]), axis=0)
    d = 2.0 * float(ds.radius.mean())
    return xr.Dataset(
        {
            "x": (("snapshot", "grain"), xyz[..., 0], {"units": "m"}),
            "y": (("snapshot", "grain"), xyz[..., 1], {"units": "m"}),
            "z": (("snapshot", "grain"), xyz[..., 2], {"units": "m"}),
            "band": ("grain", bands(r[0], r_k, d)),
            "drift": (
                "grain",
                (turn[-1] - turn[0]) * r.mean(axis=0) / rotations,
                {"long_name": "azimuthal drift relative to the bucket, per rotation", "units": "m"},
            ),
            "radial_span": ("grain", r.max(axis=0) - r.min(axis=0), {"long_name": "span of the radius", "units": "m"}),
            "radial_net": (
                "grain",
                (r[-1] - r[0]) / rotations,
                {"long_name": "radial change per rotation", "units": "m"},
            ),
        },
        coords={"snapshot": np.asarray(snaps), "grain": grains},
        attrs={"r_k": r_k, "rotations": rotations, "grain_diameter": d},
    )


def circulation(ds, rotations=1, n_az=24):
    """``Γ(r) = 2π r ⟨v_φ⟩`` round each ring (m²/s), from the surface grains' azimuthal velocities relative to the
    bucket over the snapshots of the last ``rotations`` rotations; positive in the sense of the bucket's spin.

    Returns ``(r, Γ)``, ``r`` the rings' middles (one grain diameter wide).
    """
    snaps = window(ds, rotations)[1:]
    omega = 2 * math.pi * float(ds.attrs["rpm"]) / 60.0
    d = 2.0 * float(ds.radius.mean())
    nr = int(math.ceil(float(ds.attrs["radius_cm"]) * 1e-2 / d))
    total, count = np.zeros(nr), np.zeros(nr)
    for s in snaps:
        snap = ds.isel(snapshot=s)
        xb, yb, vxb, vyb = bucket_frame(
            snap.x.values, snap.y.values, snap.vx.values, snap.vy.values, float(snap.theta), omega
        )
        top = surface(ds, s, n_az)["grain"]
        r = np.hypot(xb[top], yb[top])
        v_phi = (xb[top] * vyb[top] - yb[top] * vxb[top]) / np.maximum(r, 1e-12)
        ring = np.minimum((r / d).astype(int), nr - 1)
        total += np.bincount(ring, weights=v_phi, minlength=nr)
        count += np.bincount(ring, minlength=nr)
    r_mid = (np.arange(nr) + 0.5) * d
    with np.errstate(invalid="ignore", divide="ignore"):
        return r_mid, 2 * math.pi * r_mid * total / count


def summary(path_ds):
    """Per band: grains, and the median |drift| per rotation, radial span and |radial change| per rotation, in
    grain diameters; and the drift over the radial span (the paper's 'no relative azimuthal movement' is a
    small one)."""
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
        }
    return out


def swirl_rates(r, gamma, r_k):
    """The mean angular rate of the swirl, ``Γ / (2π r²)`` (rad/s relative to the bucket), over the rings inside the
    kink ``r_k`` and over those outside it (more than one ring out); nan where there are none."""
    rate = gamma / (2 * math.pi * r**2)
    width = r[1] - r[0] if r.size > 1 else r[0] * 2
    inside = np.isfinite(rate) & (r < r_k)
    outside = np.isfinite(rate) & (r > r_k + width)
    with np.errstate(invalid="ignore"):
        return float(np.mean(rate[inside])) if inside.any() else math.nan, (
            float(np.mean(rate[outside])) if outside.any() else math.nan
        )
