"""The DEM snapshots in the bucket's frame: surface, mobile region, kink, free flight.

Definitions (docs/validation.md):

* **bucket frame**: positions turned back by the bucket angle θ about +z;
  velocity relative to the bucket ``v − ω ẑ × r``;
* **surface grains**: in every polar bin (one grain diameter in r, ``n_az``
  sectors), the grain whose top (z + radius) is highest;
* **fluid-like**: a surface grain that has moved more than half a diameter
  relative to the bucket over the last rotation;
* **flowing** (the second criterion): a polar bin whose top layer shears at an
  inertial number ``I = γ̇ d / sqrt(P / ρ_s)`` above :data:`QUASI_STATIC_I`,
  the bound of the quasi-static regime (:func:`inertial_numbers`); its kink is
  the same border walk over the flowing share. Half a diameter a rotation is
  3.5 mm/s in the 141 rpm bucket, about 0.02 sqrt(g d): that rule counts slow
  creep as flow, this one does not;
* **kink (border)**: walking out from the axis, the first radius where the
  share of fluid-like surface grains (over sectors and snapshots of the last
  rotation) falls below one half, the centre being fluid-like when one of
  the three innermost rings is;
* **kink (slope break)**: the largest change of the outward surface angle of
  the azimuthally averaged profile (:func:`sandspin.kinks.angle_jumps`);
* **free flight**: grains touching nothing at all; **separated**: surface
  grains touching nothing with a gap of more than a set clearance to every
  other grain (the flowing layer's grains lose contact between collisions
  without leaving the surface).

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
from scipy.spatial import cKDTree

from .. import kinks
from ..params.units import STANDARD_GRAVITY as G

#: The inertial number below which a dense granular flow is quasi-static: friction at its static value,
#: no rate dependence (GDR MiDi, Eur. Phys. J. E 14, 341 (2004); Forterre and Pouliquen, Annu. Rev. Fluid Mech.
#: 40, 1 (2008): quasi-static for I below about 1e-3, dense flow from 1e-3 to 1e-1).
QUASI_STATIC_I = 1e-3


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
    cell = _bins(r, az, d, nr, n_az)
    order = np.lexsort((top, cell))  # by cell, highest last
    last = np.r_[cell[order][1:] != cell[order][:-1], True]
    grains = order[last]
    return {
        "grain": grains,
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


def _bins(r, az, d, nr, n_az):
    """The polar bin of each point: one diameter ``d`` in r (the outermost ring takes what lies beyond), ``n_az``
    sectors."""
    ir = np.minimum((r / d).astype(int), nr - 1)
    ia = ((az + math.pi) / (2 * math.pi) * n_az).astype(int) % n_az
    return ir * n_az + ia


def inertial_numbers(ds, snapshot, n_az=24, layer=2.0, over=None):
    """The inertial number ``I = γ̇ d / sqrt(P / ρ_s)`` of the top of the bed in every polar bin of one snapshot.

    In each bin (as :func:`surface` cuts them) the grains whose tops lie within ``layer`` diameters below the
    bin's highest top are its upper layer, the next ``layer`` diameters its lower one. The shear rate is the
    difference of their mean velocities relative to the bucket over the distance between their mean heights;
    the pressure between them is the weight of the upper layer's grains along the bucket's axis (``g cos α``,
    the only part of gravity the spin does not balance along it) over the bin's area. Returns
    ``(ring, I)`` for the bins where both layers hold grains.

    The velocities are those of the instant, or with ``over`` (an earlier snapshot) each grain's displacement
    relative to the bucket since then over the time between: the mean flow, without the contacts' vibration
    (their speeds of millimetres a second at micrometre amplitudes count as flow at the instant). The layers and
    bins are then those of ``over``. A bed at rest has ``I = 0`` everywhere (tests/test_dem.py pins ``I`` on a
    sheared lattice to its analytic value).
    """
    snap = ds.isel(snapshot=snapshot if over is None else over)
    omega = 2 * math.pi * float(ds.attrs["rpm"]) / 60.0
    if over is None:
        xb, yb, vxb, vyb = bucket_frame(
            snap.x.values, snap.y.values, snap.vx.values, snap.vy.values, float(snap.theta), omega
        )
        velocity = (vxb, vyb, snap.vz.values)
    else:
        start, end = _positions(ds, over), _positions(ds, snapshot)
        elapsed = float(ds.time[snapshot] - ds.time[over])
        xb, yb = start[:, 0], start[:, 1]
        velocity = tuple((end[:, k] - start[:, k]) / elapsed for k in range(3))
    radius = ds.radius.values
    d = 2.0 * float(radius.mean())
    nr = int(math.ceil(float(ds.attrs["radius_cm"]) * 1e-2 / d))
    n_bins = nr * n_az
    cell = _bins(np.hypot(xb, yb), np.arctan2(yb, xb), d, nr, n_az)
    top = snap.z.values + radius
    highest = np.full(n_bins, -np.inf)
    np.maximum.at(highest, cell, top)
    depth = (highest[cell] - top) / d
    upper, lower = depth < layer, (depth >= layer) & (depth < 2 * layer)
    sums = {}
    for name, where in (("upper", upper), ("lower", lower)):
        count = np.bincount(cell[where], minlength=n_bins).astype(float)
        with np.errstate(invalid="ignore", divide="ignore"):
            sums[name] = [
                np.bincount(cell[where], weights=q[where], minlength=n_bins) / count for q in (*velocity, snap.z.values)
            ]
    u, w = sums["upper"], sums["lower"]
    shear = np.sqrt(sum((a - b) ** 2 for a, b in zip(u[:3], w[:3], strict=True))) / (u[3] - w[3])
    mass = float(ds.attrs["material_density"]) * 4.0 / 3.0 * math.pi * radius**3
    area = math.pi * d**2 * (2 * (np.arange(n_bins) // n_az) + 1) / n_az  # ring k spans k d to (k + 1) d
    g_axis = G * math.cos(math.radians(float(ds.attrs["alpha"])))
    pressure = np.bincount(cell[upper], weights=mass[upper], minlength=n_bins) * g_axis / area
    inertial = shear * d / np.sqrt(pressure / float(ds.attrs["material_density"]))
    ok = np.isfinite(inertial)
    return np.flatnonzero(ok) // n_az, inertial[ok]


def _positions(ds, snapshot):
    """Bucket-frame positions of every grain at ``snapshot``, shape ``(grains, 3)``."""
    snap = ds.isel(snapshot=snapshot)
    omega = 2 * math.pi * float(ds.attrs["rpm"]) / 60.0
    xb, yb, _, _ = bucket_frame(snap.x.values, snap.y.values, snap.vx.values, snap.vy.values, float(snap.theta), omega)
    return np.stack([xb, yb, snap.z.values], axis=1)


def _rotation_shares(ds, snaps, thresholds, n_az):
    """Per snapshot of ``snaps`` and ring: the share of surface grains that moved more than each threshold (in
    diameters) since one rotation before, and the surfaces themselves. Rings no grain reaches, and snapshots
    without a rotation before, are nan."""
    per = int(ds.attrs["snapshots_per_rotation"])
    d = 2.0 * float(ds.radius.mean())
    surfaces = [surface(ds, s, n_az) for s in snaps]
    nr = surfaces[0]["n_r"]
    shares = {t: np.full((len(snaps), nr), np.nan) for t in thresholds}
    for k, (s, surf) in enumerate(zip(snaps, surfaces, strict=True)):
        if s - per < 0:
            continue
        ring = surf["cell"] // n_az
        counts = np.bincount(ring, minlength=nr).astype(float)
        counts[counts == 0] = np.nan
        step = np.linalg.norm(_positions(ds, s)[surf["grain"]] - _positions(ds, s - per)[surf["grain"]], axis=1)
        for t, share in shares.items():
            share[k] = np.bincount(ring, weights=(step > t * d).astype(float), minlength=nr) / counts
    return shares, surfaces


def border_history(ds, step_threshold=0.5, n_az=24):
    """The kink (border) after every whole rotation that has one before it, and the per-ring fluid-like share.

    Returns a Dataset over ``rotation`` (1-based: the rotation at full speed that ends there) and ``r``:
    ``mobile_fraction`` (the share of surface grains that moved more than ``step_threshold`` diameters over that
    rotation, averaged over its snapshots) and ``r_k``/``R_k`` (:func:`_border` of it).
    """
    per = int(ds.attrs["snapshots_per_rotation"])
    d = 2.0 * float(ds.radius.mean())
    w2g = (2 * math.pi * float(ds.attrs["rpm"]) / 60.0) ** 2 / G
    rotations = ds.sizes["snapshot"] // per
    if rotations < 2:
        raise ValueError(f"snapshots = {ds.sizes['snapshot']} is too few: a rotation's border needs two rotations")
    rows, r_k = [], []
    for k in range(1, rotations):
        snaps = list(range(k * per, (k + 1) * per))
        shares, surfaces = _rotation_shares(ds, snaps, (step_threshold,), n_az)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            rows.append(np.nanmean(shares[step_threshold], axis=0))
        r_mid = (np.arange(surfaces[0]["n_r"]) + 0.5) * d
        r_k.append(_border(r_mid, rows[-1]))
    r_k = np.asarray(r_k)
    return xr.Dataset(
        {
            "mobile_fraction": (("rotation", "r"), np.asarray(rows), {"long_name": "fluid-like surface share"}),
            "r_k": ("rotation", r_k, {"long_name": "kink radius after the rotation", "units": "m"}),
            "R_k": ("rotation", r_k * w2g, {"units": "1"}),
        },
        coords={"rotation": np.arange(1, rotations) + 1, "r": ("r", r_mid, {"units": "m"})},
    )


def steady(history, last=4, tolerance=None):
    """Whether the kink stayed put over the ``last`` rotations of ``history`` (:func:`border_history`).

    Steady: every one of them has a border, and they lie within ``tolerance`` (default one grain diameter, the
    ring width) of each other. Returns ``(steady, spread in m)``.
    """
    r_k = history.r_k.values[-last:]
    if r_k.size < last or not np.all(np.isfinite(r_k)):
        return False, float("nan")
    width = float(history.r[1] - history.r[0])
    spread = float(r_k.max() - r_k.min())
    return spread <= (width if tolerance is None else tolerance), spread


def clearance(positions, radii, grains):
    """The gap, surface to surface, between each of ``grains`` and the nearest other grain (m).

    ``positions`` is ``(n, 3)`` and ``radii`` ``(n,)``, for every grain; ``grains`` indexes those to measure. The
    nearest centres come from a k-d tree, and their number doubles until the gap found is exact: a grain beyond the
    k-th centre lies at least that far minus the largest radius. An only grain has an infinite gap.

    Examples
    --------
    >>> import numpy as np
    >>> clearance(np.array([[0.0, 0, 0], [3.0, 0, 0], [0, 5.0, 0]]), np.ones(3), [0, 2])
    array([1., 3.])
    """
    grains = np.asarray(grains, dtype=int)
    n = len(positions)
    gap = np.full(grains.size, np.inf)
    if n < 2:
        return gap
    r_max = float(np.max(radii))
    todo, k = np.arange(grains.size), 8
    while todo.size:
        k = min(k, n)
        mine = grains[todo]
        dist, idx = cKDTree(positions).query(positions[mine], k=k)
        gaps = dist - radii[mine, None] - radii[idx]
        gaps[idx == mine[:, None]] = np.inf
        gap[todo] = gaps.min(axis=1)
        exact = (gap[todo] <= dist[:, -1] - radii[mine] - r_max) | (k == n)
        todo, k = todo[~exact], 2 * k
    return gap


def airborne(ds, snaps, n_az=24, wall_band=2.0, clearance_diameters=0.0):
    """Surface grains touching nothing, per snapshot: ``(interior share, wall-band share)``.

    Grains within ``wall_band`` diameters of the wall bounce off it at every tilt; they are counted apart, as the
    floor, and the free flight the paper sees above 70° is the share of the other surface grains in the air. With
    ``clearance_diameters`` above 0 a grain counts only when it is also that many diameters clear of every other
    grain (:func:`clearance`): separated from the surface, not only between two collisions.
    """
    d = 2.0 * float(ds.radius.mean())
    wall = float(ds.attrs["radius_cm"]) * 1e-2 - wall_band * d
    radii = ds.radius.values
    inner, outer = [], []
    for s in snaps:
        surf = surface(ds, s, n_az)
        free = ds.contacts.isel(snapshot=s).values[surf["grain"]] == 0
        if clearance_diameters > 0 and free.any():
            snap = ds.isel(snapshot=s)
            positions = np.stack([snap.x.values, snap.y.values, snap.z.values], axis=1)
            free[free] = clearance(positions, radii, surf["grain"][free]) > clearance_diameters * d
        near = surf["r"] > wall
        inner.append(float(free[~near].mean()) if (~near).any() else float("nan"))
        outer.append(float(free[near].mean()) if near.any() else float("nan"))
    return np.asarray(inner), np.asarray(outer)


def free_flight(ds, last=4, n_az=24, wall_band=2.0, clearance_diameters=0.0):
    """Free flight over the ``last`` whole rotations of ``ds`` (every snapshot of them): :func:`airborne`'s shares.

    Returns a dict: the interior share's mean over the snapshots, its standard error (the snapshots taken as
    independent: one is an eighth of a rotation, some 50 ms at 141 rpm, after the one before, longer than a hop of
    a few grain diameters lasts), its largest value, the wall band's mean share, and how many snapshots it used;
    and ``by_rotation``, the interior share's mean over each whole rotation of ``ds`` from the first, to tell
    whether the share has settled.
    """
    per = int(ds.attrs["snapshots_per_rotation"])
    n = ds.sizes["snapshot"]
    every, wall_every = airborne(ds, range(n), n_az, wall_band, clearance_diameters)
    first = max(0, n - last * per)
    inner, wall = every[first:], wall_every[first:]
    good = inner[np.isfinite(inner)]
    sem = float(good.std(ddof=1) / math.sqrt(good.size)) if good.size > 1 else float("nan")
    return {
        "share": float(good.mean()) if good.size else float("nan"),
        "share_err": sem,
        "share_max": float(good.max()) if good.size else float("nan"),
        "wall_band_share": float(np.nanmean(wall)),
        "snapshots": n - first,
        "by_rotation": [float(np.nanmean(every[k * per : (k + 1) * per])) for k in range(n // per)],
    }


def analyse(ds, step_threshold=0.5, speed_threshold=0.1, n_az=24, inertial_threshold=QUASI_STATIC_I):
    """Kink, profile and free flight over the last rotation of ``ds``, as a Dataset.

    A surface grain is fluid-like when it has moved more than
    ``step_threshold`` grain diameters relative to the bucket since one
    rotation before (the paper: grains outside the kink are "stationary with
    respect to the bucket"); ``moving_now`` counts those faster than
    ``speed_threshold · sqrt(g d)`` at the instant. The kink's uncertainty
    is half a ring, plus the spread of the border over the snapshots, plus
    half the change of the border between thresholds of 1/4 and 1 diameter.

    The second criterion: a bin flows when its top layer's inertial number of
    the mean flow over the rotation before each snapshot
    (:func:`inertial_numbers` with ``over``) exceeds ``inertial_threshold``;
    ``r_k_flow`` is the border of the flowing share by the same walk,
    ``inertial_median`` the median of those inertial numbers in each ring,
    ``inertial_median_instant`` that of the instant's (the contacts' jitter
    in them) and ``surface_speed`` the mean speed of its surface grains
    relative to the bucket at the instant, in ``sqrt(g d)``.
    """
    per = int(ds.attrs["snapshots_per_rotation"])
    n = ds.sizes["snapshot"]
    snaps = list(range(max(0, n - per), n))
    d = 2.0 * float(ds.radius.mean())
    omega = 2 * math.pi * float(ds.attrs["rpm"]) / 60.0
    w2g = omega**2 / G
    shares, surfaces = _rotation_shares(ds, snaps, (0.25, step_threshold, 1.0), n_az)
    nr = surfaces[0]["n_r"]
    r_mid = (np.arange(nr) + 0.5) * d
    moving_now = np.full((len(snaps), nr), np.nan)
    height = np.full((len(snaps), nr), np.nan)
    speed = np.full((len(snaps), nr), np.nan)
    flowing = np.full((len(snaps), nr), np.nan)
    mean_flow_pairs, instant_pairs = [], []
    for k, (s, surf) in enumerate(zip(snaps, surfaces, strict=True)):
        ring = surf["cell"] // n_az
        counts = np.bincount(ring, minlength=nr).astype(float)
        counts[counts == 0] = np.nan
        moving_now[k] = (
            np.bincount(ring, weights=(surf["speed"] > speed_threshold * math.sqrt(G * d)), minlength=nr) / counts
        )
        height[k] = np.bincount(ring, weights=surf["top"], minlength=nr) / counts
        speed[k] = np.bincount(ring, weights=surf["speed"], minlength=nr) / counts / math.sqrt(G * d)
        instant_pairs.append(inertial_numbers(ds, s, n_az))
        if s - per < 0:
            continue
        bin_ring, bin_i = inertial_numbers(ds, s, n_az, over=s - per)  # the mean flow over the rotation
        with np.errstate(invalid="ignore", divide="ignore"):
            flowing[k] = np.bincount(bin_ring, weights=bin_i > inertial_threshold, minlength=nr) / np.bincount(
                bin_ring, minlength=nr
            )
        mean_flow_pairs.append((bin_ring, bin_i))
    with warnings.catch_warnings():  # rings that no grain reaches, and snapshots without a rotation before, stay nan
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = {t: np.nanmean(share, axis=0) for t, share in shares.items()}
        profile = np.nanmean(height, axis=0)
        now = np.nanmean(moving_now, axis=0)
        surface_speed = np.nanmean(speed, axis=0)
        flow = np.nanmean(flowing, axis=0)
    inertial_median, instant_median = (_ring_medians(pairs, nr) for pairs in (mean_flow_pairs, instant_pairs))
    r_k_flow = _border(r_mid, flow)
    fluid = mean[step_threshold]
    r_k = _border(r_mid, fluid)
    per_snapshot = np.array([_border(r_mid, m) for m in shares[step_threshold] if np.isfinite(m).any()])
    finite = per_snapshot[np.isfinite(per_snapshot)]
    threshold_change = abs(_border(r_mid, mean[0.25]) - _border(r_mid, mean[1.0]))
    r_k_err = 0.5 * d + (float(finite.std()) if finite.size > 1 else 0.0)
    r_k_err += 0.5 * threshold_change if math.isfinite(threshold_change) else 0.0
    brk_r, brk_jump = _slope_break(r_mid, profile)
    free = (ds.contacts.isel(snapshot=snaps).values == 0).sum(axis=1)
    return xr.Dataset(
        {
            "mobile_fraction": ("r", fluid, {"long_name": "share of surface grains that moved over a rotation"}),
            "moving_now": ("r", now, {"long_name": "share of surface grains moving at the instant"}),
            "profile": ("r", profile, {"long_name": "azimuthally averaged surface height", "units": "m"}),
            "flowing_fraction": ("r", flow, {"long_name": "share of bins whose top layer flows (inertial number)"}),
            "inertial_median": (
                "r",
                inertial_median,
                {"long_name": "median inertial number of the top layer, of its mean flow over a rotation"},
            ),
            "inertial_median_instant": (
                "r",
                instant_median,
                {"long_name": "median inertial number of the top layer at the instant (with the contacts' jitter)"},
            ),
            "surface_speed": (
                "r",
                surface_speed,
                {"long_name": "mean speed of surface grains relative to the bucket", "units": "sqrt(g d)"},
            ),
            "r_k_flow": ((), r_k_flow, {"long_name": "kink radius: border of the flowing region", "units": "m"}),
            "R_k_flow": ((), r_k_flow * w2g, {"units": "1"}),
            "r_k": ((), r_k, {"long_name": "kink radius: border of the fluid-like region", "units": "m"}),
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
        attrs={
            **ds.attrs,
            "step_threshold_diameters": step_threshold,
            "speed_threshold_sqrt_gd": speed_threshold,
            "inertial_threshold": inertial_threshold,
            "grain_diameter": d,
            "n_az": n_az,
        },
    )


def _ring_medians(pairs, nr):
    """The median per ring of ``(ring, value)`` pairs gathered over snapshots; nan where a ring has none."""
    if not pairs:
        return np.full(nr, np.nan)
    rings, values = (np.concatenate(parts) for parts in zip(*pairs, strict=True))
    return np.array([np.median(values[rings == i]) if (rings == i).any() else np.nan for i in range(nr)])


def _border(r, mobile, near_axis=3):
    """Walking out from the axis, the first radius where the fluid-like share falls below 1/2.

    The rings next to the axis hold a handful of grains, and a grain on the
    axis cannot move far in a rotation: the centre counts as fluid-like when
    any of the ``near_axis`` innermost rings is. Returns 0 when none is (no
    kink), nan when the share never falls below 1/2 (the kink is outside the
    bucket).
    """
    m = np.nan_to_num(mobile, nan=0.0)
    fluid = np.nonzero(m[:near_axis] >= 0.5)[0]
    if fluid.size == 0:
        return 0.0
    start = fluid[0]
    below = np.nonzero(m[start:] < 0.5)[0]
    if below.size == 0:
        return float("nan")
    i = start + below[0]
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
