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

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

#: Default slope jump (in slope units, per site) that counts as a break.
SLOPE_JUMP_THRESHOLD = 0.1


def height_range(record):
    """How far each site's height moved during the record: ``max - min`` over steps."""
    low, high = _column_extremes(np.ascontiguousarray(record, dtype=float))
    return high - low


@njit(cache=True)
def _column_extremes(record):
    # lowest and highest height of every site, in one pass row by row (NumPy's min and max make two)
    low = record[0].copy()
    high = record[0].copy()
    for step in range(1, record.shape[0]):
        row = record[step]
        for i in range(row.shape[0]):
            low[i] = min(low[i], row[i])
            high[i] = max(high[i], row[i])
    return low, high


def fluid_map(record, threshold=0.01):
    """Fluid-like sites of a record of shape ``(steps, sites)`` (:func:`fluid_between` its extremes)."""
    if not 0.0 < threshold < 1.0:
        raise ValueError(f"threshold = {threshold!r} is out of range: allowed 0 < threshold < 1")
    low, high = _column_extremes(np.ascontiguousarray(record, dtype=float))
    return fluid_between(low, high, threshold)


def fluid_between(low, high, threshold=0.01, mask=None, floor=0.0):
    """Fluid-like sites or cells, from each one's lowest and highest height over a rotation.

    The one fluid map of every model: a site is fluid-like when its height
    range exceeds ``threshold`` times the largest range on the surface
    (within ``mask``, if given) and ``floor``. A surface on which no height
    moved by more than rounding (1e-12 of the heights' scale) is solid
    everywhere. The whole surface passes ``floor = threshold · ΔR``: a
    surface that only creeps (by less than 1 % of a cell a rotation) has no
    fluid-like region (docs/model.md).

    Examples
    --------
    >>> fluid_between(np.zeros(4), np.array([0.0, 0.5, 1.0, 0.001])).tolist()
    [False, True, True, False]
    >>> fluid_between(np.zeros(3), np.array([0.0, 1e-5, 2e-5]), floor=5e-4).tolist()
    [False, False, False]
    """
    span = high - low
    inside = (lambda a: a) if mask is None else (lambda a: a[mask])
    scale = 1e-12 * max(1.0, float(max(np.abs(inside(low)).max(initial=0.0), np.abs(inside(high)).max(initial=0.0))))
    top = float(inside(span).max(initial=0.0))
    if top <= scale:
        return np.zeros(span.shape, dtype=bool)
    fluid = span > max(threshold * top, floor)
    return fluid if mask is None else fluid & mask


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


#: Smallest change of the radial surface angle, degrees, that :func:`find_kinks` counts as a kink.
KINK_ANGLE_THRESHOLD = 5.0

KINK_KINDS = ("border", "frozen")

#: Sites on each side of a site over which :func:`angle_jumps` takes its median slopes (both models' detectors).
ANGLE_REACH = 5


def frozen_margin(spacing, reach=ANGLE_REACH):
    """How near (run's length unit) to the live border or to the wall a frozen kink can still be placed:
    ``2 reach + 1`` grid spacings. Nearer the border the break is the border's own change of slope
    (:func:`solid_start`); nearer the wall its run of strong jumps reaches the wall's unmeasured ``reach`` sites
    before it ends (a sharp break is some ``reach`` sites wide). The same margin serves both models.

    Examples
    --------
    >>> round(frozen_margin(0.1), 6)
    1.1
    """
    return (2 * reach + 1) * spacing


@dataclass(frozen=True)
class Kink:
    """A kink on one side of the axis.

    ``radius`` is its distance from the axis (run's length unit); ``side`` is
    -1 (``R < 0``) or +1; ``kind`` is ``"border"`` for the live fluid/solid
    border, ``"frozen"`` for a slope break inside the solid-like region;
    ``jump_deg`` the change of the outward surface angle across it.
    """

    radius: float
    side: int
    kind: str
    jump_deg: float


def angle_jumps(r, h, reach=ANGLE_REACH):
    """Change of the outward surface angle at each site, degrees, on each side.

    At site ``i`` on the ``R > 0`` side it is ``atan(s_out) - atan(s_in)``,
    ``s_in`` and ``s_out`` the median slopes of the ``reach`` bonds inside and
    outside the site (the ``R < 0`` side mirrored, so outward is always away
    from the axis). The median makes a one-bond cliff (a step in height, not a
    change of slope) invisible. Sites closer than ``reach`` to a wall get
    ``nan``. Returns an array the shape of ``h`` for each side: ``(left, right)``.
    """
    h = np.asarray(h, dtype=float)
    dr = abs(float(r[1] - r[0]))

    def outward(profile):
        slope = np.diff(profile) / dr
        windows = np.lib.stride_tricks.sliding_window_view(slope, reach)
        median = np.median(windows, axis=1)  # median[j]: bonds j … j+reach-1
        out = np.full(profile.shape, np.nan)
        # site i: inside bonds i-reach … i-1, outside bonds i … i+reach-1
        out[reach : profile.size - reach] = np.degrees(np.arctan(median[reach:]) - np.arctan(median[:-reach]))
        return out

    return outward(h[::-1])[::-1], outward(h)


def find_kinks(r, record, fluid_threshold=0.01, angle_threshold=KINK_ANGLE_THRESHOLD, reach=ANGLE_REACH):
    """Every kink of a recorded rotation, outermost first.

    The live border of the fluid-like region on each side (:func:`border_radii`),
    and every break in the solid-like region outside it where the
    rotation-averaged profile changes its outward surface angle by more than
    ``angle_threshold`` degrees (:func:`angle_jumps`). A break within
    ``2 * reach`` sites outside the border is the border's own slope change
    (its ``jump_deg``); one within ``reach`` sites of the axis or of the wall
    cannot be measured; two opposite breaks that cancel within ``2 * reach`` sites are a
    cliff, not a kink. No border is reported on a side where the fluid region
    reaches the wall, nor when the axis is solid-like.

    Examples
    --------
    >>> r = np.arange(-20, 21) * 0.1
    >>> h = np.where(np.abs(r) < 1.0, 0.0, np.abs(r) - 1.0)   # a flat floor, then 45°
    >>> [(k.kind, round(k.radius, 2), k.side, round(k.jump_deg)) for k in find_kinks(r, np.stack([h, h]))]
    [('frozen', 1.0, -1, 45), ('frozen', 1.0, 1, 45)]
    """
    r = np.asarray(r, dtype=float)
    record = np.atleast_2d(np.asarray(record, dtype=float))
    borders = border_radii(r, fluid_map(record, fluid_threshold))
    jumps = angle_jumps(r, record.mean(axis=0), reach)
    centre = int(np.argmin(np.abs(r)))
    dr = abs(float(r[1] - r[0]))
    found = []
    for side, border, jump in zip((-1, 1), borders, jumps, strict=True):
        if not np.isfinite(border):
            continue  # the fluid region reaches the wall: nothing here is solid
        outward = jump[centre:] if side > 0 else jump[centre::-1]
        start = solid_start(border, dr, reach)
        if border > 0:
            last_fluid = start - 1 - 2 * reach
            near = np.nan_to_num(outward[max(last_fluid - reach, 0) : start], nan=0.0)
            size = float(near[np.argmax(np.abs(near))]) if near.size else float("nan")
            found.append(Kink(float(border), side, "border", size))
        for site, size in angle_breaks(outward, angle_threshold, start, reach):
            found.append(Kink(float(site * dr), side, "frozen", size))
    return sorted(found, key=lambda k: (-k.radius, k.side))


def solid_start(border, dr, reach):
    """The first site, counted outwards from the axis in steps of ``dr``, where a slope break is a frozen kink.

    ``2 * reach`` sites beyond the live ``border`` (nearer, the break is the border's own change of slope), or
    ``reach`` sites from the axis where there is no border (nearer, the inner slopes would be the other side's).

    Examples
    --------
    >>> solid_start(1.05, 0.1, 5), solid_start(0.0, 0.1, 5)   # the border after site 10
    (21, 5)
    """
    if border > 0:
        return int(round(border / dr - 0.5)) + 1 + 2 * reach
    return reach


def angle_breaks(jump, threshold, start, reach):
    """``(site, jump)`` of each run of sites ``>= start`` whose ``|jump|`` exceeds ``threshold`` with one sign.

    A sharp break shows as a plateau of the median jump ``reach`` sites wide;
    the break sits at the centre of the sites within 10 % of the run's peak.
    """
    jump = np.nan_to_num(np.asarray(jump, dtype=float), nan=0.0)
    strong = np.abs(jump) > threshold
    strong[:start] = False
    out = []
    i = 0
    while i < jump.size:
        if not strong[i]:
            i += 1
            continue
        j = i
        while j + 1 < jump.size and strong[j + 1] and np.sign(jump[j + 1]) == np.sign(jump[i]):
            j += 1
        run = np.abs(jump[i : j + 1])
        top = np.nonzero(run >= 0.9 * run.max())[0]
        site = i + int(round(0.5 * (top[0] + top[-1])))
        out.append((site, float(jump[i + int(np.argmax(run))])))
        i = j + 1
    return _without_cliffs(out, reach)


def _without_cliffs(breaks, reach):
    """Drop pairs of breaks closer than ``2 reach`` sites whose jumps cancel: a cliff, not a change of slope."""
    kept = []
    for site, size in breaks:
        if kept:
            prev_site, prev_size = kept[-1]
            cancel = abs(prev_size + size) < 0.5 * max(abs(prev_size), abs(size))
            if site - prev_site < 2 * reach and np.sign(size) != np.sign(prev_size) and cancel:
                kept.pop()
                continue
        kept.append((site, size))
    return kept


def pair_sides(found, tolerance):
    """Join kinks of the same kind seen on both sides into circles, outermost first.

    ``tolerance(radius)`` is the largest difference of the two sides' radii
    that still makes one circle; a kink of side 0 is a whole circle already
    (the 2D model's). Each entry is a dict with ``radius``,
    ``kind``, ``sides`` (``"both"``, ``"left"``, ``"right"`` or ``"circle"``),
    ``radius_left``, ``radius_right`` (``None`` on a side without it) and
    ``jump_deg`` (the larger change of angle of the two).
    """
    left = [k for k in found if k.side < 0]
    right = [k for k in found if k.side > 0]
    circles = [_circle(k.radius, k.kind, "circle", k.radius, k.radius, k.jump_deg) for k in found if k.side == 0]
    for k in left:
        match = [m for m in right if m.kind == k.kind and abs(m.radius - k.radius) <= tolerance(k.radius)]
        if match:
            m = min(match, key=lambda m: abs(m.radius - k.radius))
            right.remove(m)
            jump = max((k.jump_deg, m.jump_deg), key=lambda j: -1.0 if math.isnan(j) else abs(j))
            circles.append(_circle(0.5 * (k.radius + m.radius), k.kind, "both", k.radius, m.radius, jump))
        else:
            circles.append(_circle(k.radius, k.kind, "left", k.radius, None, k.jump_deg))
    circles += [_circle(m.radius, m.kind, "right", None, m.radius, m.jump_deg) for m in right]
    return sorted(circles, key=lambda c: -c["radius"])


def _circle(radius, kind, sides, left, right, jump):
    return {
        "radius": radius,
        "kind": kind,
        "sides": sides,
        "radius_left": left,
        "radius_right": right,
        "jump_deg": jump,
    }
