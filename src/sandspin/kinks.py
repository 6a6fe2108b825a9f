"""Kink detection on a recorded rotation of the profile.

Two independent definitions of the kink (docs/model.md):

* the **border** of the fluid-like region: sites whose height keeps changing
  during a rotation are fluid-like, the others solid-like; the kink on each
  side is the edge of the fluid run that contains the axis;
* the **slope break**: the first abrupt change of slope met when walking out
  from the axis along the rotation-averaged profile.

Examples
--------
>>> import numpy as np
>>> R = np.arange(-5, 6) * 0.1
>>> record = np.zeros((4, 11)); record[:, 3:8] = np.arange(4)[:, None]
>>> fluid = fluid_map(record)
>>> fluid.astype(int).tolist()
[0, 0, 0, 1, 1, 1, 1, 1, 0, 0, 0]
>>> [round(x, 3) for x in border_radii(R, fluid)]
[0.25, 0.25]
"""

from dataclasses import dataclass

import numpy as np

#: Default slope jump (in slope units, per site) that counts as a break.
SLOPE_JUMP_THRESHOLD = 0.1


def height_range(record):
    """How far each site's height moved during the record: ``max - min`` over steps."""
    record = np.asarray(record, dtype=float)
    return record.max(axis=0) - record.min(axis=0)


def fluid_map(record, threshold=0.01):
    """Fluid-like sites of a record of shape ``(steps, sites)``.

    A site is fluid-like when its height range exceeds ``threshold`` times
    the largest range on the profile. A record in which no height moved by
    more than rounding (1e-12 of the heights' scale) is solid everywhere.
    """
    if not 0.0 < threshold < 1.0:
        raise ValueError(f"threshold = {threshold!r} is out of range: allowed 0 < threshold < 1")
    span = height_range(record)
    scale = 1e-12 * max(1.0, float(np.abs(record).max()))
    top = float(span.max())
    if top <= scale:
        return np.zeros(span.shape, dtype=bool)
    return span > threshold * top


def border_radii(R, fluid):
    """Radii ``(left, right)`` of the border of the fluid run that contains the axis.

    The border lies midway between the last fluid and the first solid site.
    ``(0, 0)`` when the axis is solid-like; ``nan`` on a side where the fluid
    run reaches the wall (the kink, if any, is outside the container).
    """
    R = np.asarray(R, dtype=float)
    fluid = np.asarray(fluid, dtype=bool)
    centre = int(np.argmin(np.abs(R)))
    if not fluid[centre]:
        return 0.0, 0.0
    half = 0.5 * abs(R[1] - R[0])
    solid = np.nonzero(~fluid)[0]
    outer = solid[solid > centre]
    inner = solid[solid < centre]
    right = R[outer[0]] - half if outer.size else np.nan
    left = -(R[inner[-1]] + half) if inner.size else np.nan
    return float(left), float(right)


@dataclass(frozen=True)
class SlopeBreak:
    """A slope break on one side: its radius and the change of surface angle there."""

    radius: float
    jump_deg: float


def slope_jumps(R, h):
    """Change of slope ``dh/dR`` at each interior site, shape ``(sites - 2,)``."""
    dR = abs(R[1] - R[0])
    return np.diff(np.asarray(h, dtype=float), 2) / dR


def slope_breaks(R, h, threshold=SLOPE_JUMP_THRESHOLD, reach=2):
    """The first slope break on each side of the axis, walking outwards.

    The walk stops at the first interior site whose slope jump exceeds
    ``threshold``, then climbs to the local peak of the jump. The break's
    size is the change of the radial surface angle across the peak, between
    the bonds ``reach`` sites inside and outside it. Returns
    ``(left, right)`` :class:`SlopeBreak`; ``radius`` is ``nan`` on a side
    with no break.
    """
    R = np.asarray(R, dtype=float)
    h = np.asarray(h, dtype=float)
    jump = np.abs(slope_jumps(R, h))
    slope = np.diff(h) / abs(R[1] - R[0])
    centre = int(np.argmin(np.abs(R)))

    def walk(direction):
        # interior site i (1 … sites-2) has jump index i-1
        site = centre
        last = len(R) - 2 if direction > 0 else 1
        while site != last + direction and jump[site - 1] <= threshold:
            site += direction
        if site == last + direction:
            return SlopeBreak(np.nan, np.nan)
        while site != last and jump[site + direction - 1] >= jump[site - 1]:
            site += direction
        # bond k joins sites k and k+1; outward radial slope is direction * dh/dR
        inner_bond = site - 1 - reach if direction > 0 else site + reach
        outer_bond = site + reach if direction > 0 else site - 1 - reach
        inner_bond = min(max(inner_bond, 0), len(slope) - 1)
        outer_bond = min(max(outer_bond, 0), len(slope) - 1)
        change = np.degrees(np.arctan(direction * slope[outer_bond]) - np.arctan(direction * slope[inner_bond]))
        return SlopeBreak(float(abs(R[site])), float(change))

    return walk(-1), walk(+1)
