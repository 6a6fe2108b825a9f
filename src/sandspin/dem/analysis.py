"""The DEM snapshots in the bucket's frame: surface, mobile region, kink, free flight.

Definitions (docs/validation.md):

* **bucket frame**: positions turned back by the bucket angle θ about +z;
  velocity relative to the bucket ``v − ω ẑ × r``;
* **surface grains**: in every polar bin (one grain diameter in r, ``n_az``
  sectors), the grain whose top (z + radius) is highest;
* **mobile**: a surface grain moving faster than ``speed_threshold ·
  sqrt(g d)`` relative to the bucket;
* **kink (border)**: walking out from the axis, the first radius where the
  fraction of mobile surface grains (over sectors and snapshots) falls below
  one half; its uncertainty is half a bin plus the spread of that radius over
  the snapshots;
* **kink (slope break)**: the largest change of the outward surface angle of
  the azimuthally averaged profile (:func:`sandspin.kinks.angle_jumps`);
* **free flight**: grains touching nothing at all.

Examples
--------
>>> import numpy as np
>>> bucket_frame(np.array([1.0]), np.array([0.0]), np.array([0.0]), np.array([1.0]), np.pi / 2, 1.0)
(array([6.123234e-17]), array([-1.]), array([0.]), array([0.]))
"""

import math
import warnings

import numpy as np
import xarray as xr

from .. import kinks

G = 9.81


def bucket_frame(x, y, vx, vy, theta, omega):
    """Positions and velocities relative to the bucket, turned back by its angle ``theta`` about +z.

    Returns ``(xb, yb, vxb, vyb)``: the velocity is ``v - ω ẑ × r`` seen in the bucket's axes.
    """
    c, s = math.cos(theta), math.sin(theta)
    ux, uy = vx + omega * y, vy - omega * x
    return c * x + s * y, -s * x + c * y, c * ux + s * uy, -s * ux + c * uy


def surface(ds, snapshot, n_az=24):
    """The surface grains of one snapshot: ``(r, azimuth, top height, speed relative to the bucket)`` per bin."""
    snap = ds.isel(snapshot=snapshot)
    omega = 2 * math.pi * float(ds.attrs["rpm"]) / 60.0
    xb, yb, vxb, vyb = bucket_frame(
        snap.x.values, snap.y.values, snap.vx.values, snap.vy.values, float(snap.theta), omega
    )
    r = np.hypot(xb, yb)
    az = np.arctan2(yb, xb)
    top = snap.z.values + ds.radius.values
    speed = np.sqrt(vxb**2 + vyb**2 + snap.vz.values**2)
    d = 2.0 * float(ds.radius.mean())
    nr = int(math.ceil(float(ds.attrs["radius_cm"]) * 1e-2 / d))
    ir = np.minimum((r / d).astype(int), nr - 1)
    ia = ((az + math.pi) / (2 * math.pi) * n_az).astype(int) % n_az
    cell = ir * n_az + ia
    order = np.lexsort((top, cell))  # by cell, highest last
    last = np.r_[cell[order][1:] != cell[order][:-1], True]
    grains = order[last]
    return {
        "cell": cell[grains],
        "r": r[grains],
        "azimuth": az[grains],
        "x": xb[grains],
        "y": yb[grains],
        "top": top[grains],
        "speed": speed[grains],
        "bin_width": d,
        "n_r": nr,
        "n_az": n_az,
    }


def analyse(ds, speed_threshold=0.1, n_az=24, rotations=1):
    """Kink, profile and free flight over the last ``rotations`` rotations of ``ds``, as a Dataset.

    ``speed_threshold`` is in units of ``sqrt(g d)``.
    """
    per_rotation = int(ds.attrs["snapshots_per_rotation"])
    snaps = list(range(max(0, ds.sizes["snapshot"] - rotations * per_rotation), ds.sizes["snapshot"]))
    d = 2.0 * float(ds.radius.mean())
    threshold = speed_threshold * math.sqrt(G * d)
    omega = 2 * math.pi * float(ds.attrs["rpm"]) / 60.0
    w2g = omega**2 / G
    surfaces = [surface(ds, s, n_az) for s in snaps]
    nr = surfaces[0]["n_r"]
    mobile = np.zeros((len(snaps), nr))
    height = np.full((len(snaps), nr), np.nan)
    for k, surf in enumerate(surfaces):
        ir = surf["cell"] // n_az
        counts = np.bincount(ir, minlength=nr)
        moving = np.bincount(ir, weights=(surf["speed"] > threshold).astype(float), minlength=nr)
        tops = np.bincount(ir, weights=surf["top"], minlength=nr)
        with np.errstate(invalid="ignore", divide="ignore"):
            mobile[k] = moving / counts
            height[k] = tops / counts
    r_mid = (np.arange(nr) + 0.5) * d
    per_snapshot = np.array([_border(r_mid, m) for m in mobile])
    with warnings.catch_warnings():  # rings that no grain reaches stay nan
        warnings.simplefilter("ignore", RuntimeWarning)
        mean_mobile = np.nanmean(mobile, axis=0)
        profile = np.nanmean(height, axis=0)
    r_k = _border(r_mid, mean_mobile)
    spread = float(np.nanstd(per_snapshot)) if np.isfinite(per_snapshot).any() else float("nan")
    r_k_err = 0.5 * d + (spread if math.isfinite(spread) else 0.0)
    brk_r, brk_jump = _slope_break(r_mid, profile)
    free = (ds.contacts.isel(snapshot=snaps).values == 0).sum(axis=1)
    return xr.Dataset(
        {
            "mobile_fraction": ("r", mean_mobile, {"long_name": "mobile share of the surface grains"}),
            "profile": ("r", profile, {"long_name": "azimuthally averaged surface height", "units": "m"}),
            "r_k": ((), r_k, {"long_name": "kink radius: border of the mobile region", "units": "m"}),
            "r_k_err": ((), r_k_err, {"long_name": "its uncertainty", "units": "m"}),
            "R_k": ((), r_k * w2g, {"long_name": "r_k omega^2/g", "units": "1"}),
            "R_k_err": ((), r_k_err * w2g, {"units": "1"}),
            "break_r": ((), brk_r, {"long_name": "slope break of the averaged profile", "units": "m"}),
            "break_R": ((), brk_r * w2g, {"units": "1"}),
            "break_jump": ((), brk_jump, {"long_name": "change of the outward surface angle", "units": "degree"}),
            "free_flight": ("snapshot", free, {"long_name": "grains touching nothing"}),
            "free_flight_mean": ((), float(free.mean())),
        },
        coords={"r": ("r", r_mid, {"units": "m"}), "snapshot": np.asarray(snaps)},
        attrs={**ds.attrs, "speed_threshold_sqrt_gd": speed_threshold, "speed_threshold_m_s": threshold, "n_az": n_az},
    )


def _border(r, mobile):
    """The first radius, walking out, where the mobile share falls below 1/2 (0: the axis is still; nan: none)."""
    m = np.nan_to_num(mobile, nan=0.0)
    if m[0] < 0.5:
        return 0.0
    below = np.nonzero(m < 0.5)[0]
    if below.size == 0:
        return float("nan")
    i = below[0]
    return float(r[i - 1] + (m[i - 1] - 0.5) / (m[i - 1] - m[i]) * (r[i] - r[i - 1]))


def _slope_break(r, profile, reach=2):
    """Radius and size of the largest change of outward surface angle of ``profile(r)`` (away from axis and wall)."""
    good = np.isfinite(profile)
    if good.sum() < 4 * reach + 2:
        return float("nan"), float("nan")
    r, profile = r[good], profile[good]
    signed = np.concatenate([-r[::-1], r])
    mirrored = np.concatenate([profile[::-1], profile])
    _, right = kinks.angle_jumps(signed, mirrored, reach)
    right = right[r.size :]
    inner = slice(reach + 1, r.size - reach)
    if not np.isfinite(right[inner]).any():
        return float("nan"), float("nan")
    i = inner.start + int(np.nanargmax(np.abs(right[inner])))
    return float(r[i]), float(right[i])
