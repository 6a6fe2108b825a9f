"""The particle bucket's grains' paths in the bucket's frame, and the swirl's circulation.

What is measured, and how (bands against the kink, azimuthal drift, radial motion, circulation), is shared with
the whole surface's tracers: :mod:`sandspin.grainpaths`. Here the paths are those of the DEM's surface grains,
sampled at its snapshots.

Examples
--------
>>> bands(np.array([0.001, 0.011, 0.02]), r_k=0.012, d=0.003)
array(['inside', 'just inside', 'outside'], dtype='<U11')
"""

import math

import numpy as np

from ..grainpaths import BANDS, bands, path_dataset, ring_circulation, summary, swirl_rates  # noqa: F401
from .analysis import _positions, bucket_frame, surface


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
    d = 2.0 * float(ds.radius.mean())
    return path_dataset(xyz[..., 0], xyz[..., 1], r_k, d, rotations, z=xyz[..., 2], times=snaps, grains=grains)


def circulation(ds, rotations=1, n_az=24):
    """``Γ(r) = 2π r ⟨v_φ⟩`` round each ring (m²/s), from the surface grains' azimuthal velocities relative to the
    bucket over the snapshots of the last ``rotations`` rotations; positive in the sense of the bucket's spin.

    Returns ``(r, Γ)``, ``r`` the rings' middles (one grain diameter wide).
    """
    snaps = window(ds, rotations)[1:]
    omega = 2 * math.pi * float(ds.attrs["rpm"]) / 60.0
    d = 2.0 * float(ds.radius.mean())
    nr = int(math.ceil(float(ds.attrs["radius_cm"]) * 1e-2 / d))
    r, v_phi = [], []
    for s in snaps:
        snap = ds.isel(snapshot=s)
        xb, yb, vxb, vyb = bucket_frame(
            snap.x.values, snap.y.values, snap.vx.values, snap.vy.values, float(snap.theta), omega
        )
        top = surface(ds, s, n_az)["grain"]
        r.append(np.hypot(xb[top], yb[top]))
        v_phi.append((xb[top] * vyb[top] - yb[top] * vxb[top]) / np.maximum(r[-1], 1e-12))
    return ring_circulation(np.concatenate(r), np.concatenate(v_phi), d, nr)
