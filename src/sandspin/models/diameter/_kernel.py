"""Numba kernels of the 1D automaton: the stability band and the relaxation.

The slow, obvious twin of every function here lives in
``tests/reference/automaton1d.py``; the tests hold the two to 1e-12.

Sign conventions (docs/physics.md): sites ``i = 0 … n_sites-1`` sit at
``r = (i - n) Δr``; bond ``k`` joins sites ``k`` and ``k+1`` at
``r = (k - n + 1/2) Δr``; a bond's height step is ``h[k+1] - h[k]``. The
band of a bond is an interval ``[lo, hi]`` of allowed height steps.

Lengths are in any unit; ``w2g = ω²/g`` in the inverse unit turns a position
into the dimensionless ``R = r ω²/g`` that the band depends on. Dimensionless
runs measure lengths in ``g/ω²`` and pass ``w2g = 1``; physical runs hold
metres and pass the current ``ω²/g``, so ω may change from step to step.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit, types
from numba.extending import overload

from ... import _numba_cache  # noqa: F401  (before any cached function: where their caches live)

#: Codes of the model choices, as the kernels see them.
BETA_CODES = {"radial": 0, "eq6": 1}
BACKWARD_CODES = {"front": 0, "next-but-one": 1}


@njit(cache=True, inline="always")
def band_one(r, w2g, dr, radial_pull, azimuthal, cos_a, tan_f, beta_code):
    """``(lo, hi)``: the allowed height steps of the bond at ``r`` (``radial_pull = sin α sin φ``)."""
    x = r * w2g - radial_pull
    if beta_code == 0:
        t = x / cos_a
    else:
        t = math.copysign(math.sqrt(x * x + azimuthal * azimuthal), x) / cos_a
    den = 1.0 - t * tan_f
    hi = (t + tan_f) / den * dr if den > 0.0 else np.inf
    den = 1.0 + t * tan_f
    lo = (t - tan_f) / den * dr if den > 0.0 else -np.inf
    return lo, hi


class DiameterLine(NamedTuple):
    """The 1D diameter at one step, as :func:`line_band` reads it.

    Attributes
    ----------
    r_bond : ndarray
        Positions of the bonds (:func:`advance`'s ``r_bond``), in the run's length unit.
    w2g : float
        ``ω²/g`` of the step, in the inverse unit.
    spacing : float
        Site spacing: a bond's steps are slopes times ``spacing``.
    radial_pull, azimuthal : float
        ``sin α sin φ`` and ``sin α cos φ`` of the step.
    cos_a, tan_f : float
        ``cos α`` and ``tan θ_f``.
    beta_code : int
        The β choice, a value of :data:`BETA_CODES`.
    """

    r_bond: np.ndarray
    w2g: float
    spacing: float
    radial_pull: float
    azimuthal: float
    cos_a: float
    tan_f: float
    beta_code: int


class Diameter(NamedTuple):
    """The sites and bonds of the 1D diameter, as :func:`advance` reads them.

    Attributes
    ----------
    r_bond : ndarray of float, one per bond
        Signed positions of the bonds (``automaton.bond_radii``), in the run's length unit.
    spacing : float
        Site spacing: a bond's steps are slopes times ``spacing``.
    """

    r_bond: np.ndarray
    spacing: float


class Steps(NamedTuple):
    """The steps of a call: the bucket's phase, tilt and ``ω²/g`` at each.

    Attributes
    ----------
    phases : ndarray of float
        The phase Φ of each step, in radians.
    alphas : ndarray of float
        The tilt α of each step, in radians.
    w2gs : ndarray of float
        ``ω²/g`` of each step, in the inverse length unit (1 for a dimensionless run).
    """

    phases: np.ndarray
    alphas: np.ndarray
    w2gs: np.ndarray


class Rule(NamedTuple):
    """The 1D rule: the two angles, the model's choices and the limits of the relaxation.

    Attributes
    ----------
    tan_f : float
        ``tan θ_start``: a bond outside the band of this angle topples.
    tan_r : float
        ``tan θ_stop``: the band a toppled bond is made marginal in (``tan_r = tan_f``: the paper's one angle).
    beta_code : int
        The β choice, a value of :data:`BETA_CODES`.
    backward_code : int
        Backward propagation, a value of :data:`BACKWARD_CODES`.
    tol : float
        Slack of the stability test, in height.
    max_sweeps : int
        Most sweeps of one step's relaxation.
    """

    tan_f: float
    tan_r: float
    beta_code: int
    backward_code: int
    tol: float
    max_sweeps: int


class Record(NamedTuple):
    """What :func:`advance` writes besides ``h``.

    Attributes
    ----------
    profiles : ndarray of float, shape (n_steps, n_sites) or (0, n_sites)
        ``profiles[step]`` receives the profile after each step (nothing when it has no rows).
    counts : ndarray of int64, 5 entries or none
        Adds up the work: checks, topples, cascade moves, sweeps, and bonds whose band was computed
        (for ``benchmarks/kernel_1d_counts.py``; empty: not counted).
    """

    profiles: np.ndarray
    counts: np.ndarray


class Relaxation(NamedTuple):
    """How :func:`_relax_range` relaxes a line: the slack of its test, its backward propagation, its limit.

    Attributes
    ----------
    tol : float
        Slack of the stability test, in height.
    backward_code : int
        Backward propagation, a value of :data:`BACKWARD_CODES`.
    max_sweeps : int
        Most sweeps before it gives up.
    """

    tol: float
    backward_code: int
    max_sweeps: int


class LineBands(NamedTuple):
    """The bands of a line's bonds as :func:`_relax_range` reads and grows them.

    Attributes
    ----------
    lo, hi : ndarray of float, one per bond
        The allowed height steps of each bond, valid on the range of bonds being relaxed.
    line : NamedTuple
        The record whose :func:`line_band` gives the band of a bond as the range grows to it (a
        :class:`DiameterLine`, a 2D segment's record or the projection's precomputed bands).
    """

    lo: np.ndarray
    hi: np.ndarray
    line: tuple


def line_band(ctx, k):
    """``(lo, hi)`` of bond ``k`` of the line that the record ``ctx`` describes, inside compiled code only.

    Each kind of line registers an overload for its own record type: here the
    1D diameter (:class:`DiameterLine`); ``bondclip._kernel`` a segment of the 2D
    grid (``bondclip._kernel.SegmentLine``). An overload answers only for a
    ``NamedTuple`` of its own class. (An overload, not a function passed as
    an argument: Numba caches neither the caller of the latter.)
    """
    raise NotImplementedError("line_band runs inside compiled code only")


@overload(line_band)
def _line_band_1d(ctx, k):
    if isinstance(ctx, types.BaseNamedTuple) and ctx.instance_class is DiameterLine:

        def band(ctx, k):
            return band_one(
                ctx.r_bond[k], ctx.w2g, ctx.spacing, ctx.radial_pull, ctx.azimuthal, ctx.cos_a, ctx.tan_f, ctx.beta_code
            )

        return band
    return None


@njit(cache=True)
def band_steps(r_bond, w2g, dr, phase, sin_a, cos_a, tan_f, beta_code, lo, hi):
    """Fill ``lo``/``hi`` with the allowed height steps of every bond at ``phase``.

    The bond at ``r_bond[k]`` sits at ``R = r_bond[k] * w2g``; its steps are
    slopes times ``dr``. ``tan(β ± θ_f)`` comes from ``tan β`` by the addition
    theorem, so no trigonometric call is made per bond; a bound whose angle
    passes ±90° is no bound at all (±inf).
    """
    radial_pull = sin_a * math.sin(phase)
    azimuthal = sin_a * math.cos(phase)
    for k in range(r_bond.shape[0]):
        lo[k], hi[k] = band_one(r_bond[k], w2g, dr, radial_pull, azimuthal, cos_a, tan_f, beta_code)


@njit(cache=True)
def band_all_phases(diameter, w2g, sin_a, cos_a, rule, lo_all, hi_all):
    """The steps allowed at *every* phase: ``lo_all = lo`` at the largest β, ``hi_all = hi`` at the smallest.

    Over a rotation ``tan β`` runs over ``[(R - sin α)/cos α, (R + sin α)/cos α]``
    for both β choices wherever ``|R| > sin α`` (the radial one everywhere), and
    both bounds grow with ``tan β``. The extremes are computed with the same
    arithmetic as :func:`band_one` at phases 90° and 270°. Where ``|R| <= sin α``
    the eq6 angle jumps with the sign of its radial part; no bond there is
    called safe (``lo_all = +inf``). The bands are those of ``rule.tan_f`` (a :class:`Rule`) on the
    bonds of ``diameter`` (a :class:`Diameter`).
    """
    r_bond, dr, tan_f = diameter.r_bond, diameter.spacing, rule.tan_f
    for k in range(r_bond.shape[0]):
        lo_all[k], _ = band_one(r_bond[k], w2g, dr, -sin_a, 0.0, cos_a, tan_f, 0)
        _, hi_all[k] = band_one(r_bond[k], w2g, dr, sin_a, 0.0, cos_a, tan_f, 0)
        if lo_all[k] > hi_all[k] or rule.beta_code == 1 and abs(r_bond[k] * w2g) <= sin_a:
            lo_all[k], hi_all[k] = np.inf, -np.inf  # no slope is stable at every phase here


@njit(cache=True, inline="always")
def _safe(h, k, lo_all, hi_all, tol):
    """True when bond ``k`` is stable at every phase, with room to spare for rounding."""
    d = h[k + 1] - h[k]
    guard = 0.5 * tol
    return d - lo_all[k] >= -guard + 1e-14 * abs(lo_all[k]) and hi_all[k] - d >= -guard + 1e-14 * abs(hi_all[k])


# Not cached itself: its callers' caches hold it, each compiled with the line_band of its own
# lines (and sandspin._numba_cache gives those caches a directory per source of both kernel files).
@njit
def _relax_range(h, bounds, band, stop, how, counts):
    """The relaxation rules on the bonds ``bounds[0] … bounds[1]``, growing the range as grains move.

    Each sweep runs twice over the bonds, once for each way grains can flow,
    always from the uphill end of the flow towards its downhill end. An
    unstable bond is made exactly marginal by moving half its excess across
    it; a bond uphill of it that this makes unstable is made marginal by
    lowering its upper site alone and handing the excess downhill (backward
    propagation): to the site below the first toppled bond (``front``) or to
    the site two below the lowered one (``next-but-one``).

    Bonds outside the range are stable and need no look until a site next to
    them moves; then the range grows to take them in, with their band
    (:func:`line_band` of ``band.line``, a :class:`DiameterLine` or a
    ``bondclip._kernel.SegmentLine``) computed on the spot. The order of every
    topple is that of a sweep over all bonds, so the result is the same to
    the bit.

    Two angles: a bond topples, in a sweep or in the cascade, when it leaves
    its band ``band`` (a :class:`LineBands`, of θ_start) and is made marginal
    in ``stop`` (the band of θ_stop); with one angle the caller passes the
    same record twice. ``how`` (a :class:`Relaxation`) gives the slack, the
    backward propagation and the most sweeps.
    Returns the sweeps that moved grains, or -1 after ``how.max_sweeps``.

    ``counts``, when it has 5 entries, accumulates the work done (for
    ``benchmarks/kernel_1d_counts.py``): checks, topples, cascade moves, sweeps.
    """
    lo, hi, ctx = band.lo, band.hi, band.line
    lo_r, hi_r, ctx_r = stop.lo, stop.hi, stop.line
    tol, backward_code = how.tol, how.backward_code
    nb = lo.shape[0]
    counting = counts.shape[0] == 5
    for sweep in range(how.max_sweeps):
        moved = False
        if counting:
            counts[3] += 1
            counts[0] += 2 * (bounds[1] - bounds[0] + 1)
        # Grains flowing towards +R: the step falls below its lower bound.
        k = bounds[0]
        while k <= bounds[1]:
            d = h[k + 1] - h[k]
            if d < lo[k] - tol:
                half = 0.5 * (lo_r[k] - d)
                h[k] -= half
                h[k + 1] += half
                moved = True
                if counting:
                    counts[1] += 1
                if k + 1 < nb and k + 1 > bounds[1]:
                    bounds[1] = k + 1
                    lo[k + 1], hi[k + 1] = line_band(ctx, k + 1)
                    lo_r[k + 1], hi_r[k + 1] = line_band(ctx_r, k + 1)
                # The cascade walks uphill; the site just lowered and the front's running
                # sum stay in registers (the same additions, in the same order, as in memory).
                upper = h[k]
                front = h[k + 1]
                j = k - 1
                while j >= 0:
                    if j < bounds[0]:
                        bounds[0] = j
                        lo[j], hi[j] = line_band(ctx, j)
                        lo_r[j], hi_r[j] = line_band(ctx_r, j)
                    lower = h[j]
                    if lo[j] - (upper - lower) <= tol:
                        break
                    excess = lo_r[j] - (upper - lower)
                    lower -= excess
                    h[j] = lower
                    if counting:
                        counts[2] += 1
                    if backward_code == 0:
                        front += excess
                    else:
                        h[j + 2] += excess
                    upper = lower
                    j -= 1
                if backward_code == 0:
                    h[k + 1] = front
            k += 1
        # Grains flowing towards -R: the step rises above its upper bound.
        k = bounds[1]
        while k >= bounds[0]:
            d = h[k + 1] - h[k]
            if d > hi[k] + tol:
                half = 0.5 * (d - hi_r[k])
                h[k + 1] -= half
                h[k] += half
                moved = True
                if counting:
                    counts[1] += 1
                if k - 1 >= 0 and k - 1 < bounds[0]:
                    bounds[0] = k - 1
                    lo[k - 1], hi[k - 1] = line_band(ctx, k - 1)
                    lo_r[k - 1], hi_r[k - 1] = line_band(ctx_r, k - 1)
                lower = h[k + 1]
                front = h[k]
                j = k + 1
                while j < nb:
                    if j > bounds[1]:
                        bounds[1] = j
                        lo[j], hi[j] = line_band(ctx, j)
                        lo_r[j], hi_r[j] = line_band(ctx_r, j)
                    upper = h[j + 1]
                    if (upper - lower) - hi[j] <= tol:
                        break
                    excess = (upper - lower) - hi_r[j]
                    upper -= excess
                    h[j + 1] = upper
                    if counting:
                        counts[2] += 1
                    if backward_code == 0:
                        front += excess
                    else:
                        h[j - 1] += excess
                    lower = upper
                    j += 1
                if backward_code == 0:
                    h[k] = front
            k -= 1
        if not moved:
            return sweep
    return -1


@njit(cache=True)
def advance(h, diameter, steps, rule, record):
    """Relax ``h`` at each step of ``steps`` (a :class:`Steps`) in turn, writing every profile to ``record``.

    A bond of ``diameter`` (a :class:`Diameter`) topples when it leaves the band of ``rule.tan_f = tan θ_start``
    and is made marginal in the band of ``rule.tan_r = tan θ_stop`` (:func:`_relax_range`; ``tan_r = tan_f``:
    the paper's one angle); ``rule`` is a :class:`Rule`.

    Only the bonds that can move are looked at: those outside the range of
    bonds that are not stable at every phase (:func:`band_all_phases`), until
    a neighbour moves. ``record`` (a :class:`Record`) receives the profiles,
    ``record.profiles`` of shape ``(len(steps.phases), len(h))`` (or
    ``(0, len(h))`` to record nothing), and adds up the work in
    ``record.counts`` (5 entries, or none): checks, topples, cascade moves,
    sweeps, and bonds whose band was computed. Returns the largest number of
    sweeps one step needed, or -1 as soon as a step did not converge.
    """
    r_bond, dr = diameter.r_bond, diameter.spacing
    phases, alphas, w2gs = steps.phases, steps.alphas, steps.w2gs
    tan_f, tan_r, beta_code, tol = rule.tan_f, rule.tan_r, rule.beta_code, rule.tol
    profiles, counts = record.profiles, record.counts
    how = Relaxation(tol, rule.backward_code, rule.max_sweeps)
    counting = counts.shape[0] == 5
    nb = r_bond.shape[0]
    lo = np.empty(nb)
    hi = np.empty(nb)
    two = tan_r != tan_f
    lo_r = np.empty(nb) if two else lo
    hi_r = np.empty(nb) if two else hi
    lo_all = np.empty(nb)
    hi_all = np.empty(nb)
    bounds = np.empty(2, dtype=np.int64)
    worst = 0
    last_alpha = np.nan
    last_w2g = np.nan
    for step in range(phases.shape[0]):
        a = alphas[step]
        sin_a, cos_a = math.sin(a), math.cos(a)
        if a != last_alpha or w2gs[step] != last_w2g:
            last_alpha, last_w2g = a, w2gs[step]
            band_all_phases(diameter, last_w2g, sin_a, cos_a, rule, lo_all, hi_all)
            bounds[0], bounds[1] = 0, nb - 1
        while bounds[0] <= bounds[1] and _safe(h, bounds[0], lo_all, hi_all, tol):
            bounds[0] += 1
        while bounds[1] >= bounds[0] and _safe(h, bounds[1], lo_all, hi_all, tol):
            bounds[1] -= 1
        radial_pull = sin_a * math.sin(phases[step])
        azimuthal = sin_a * math.cos(phases[step])
        unstable = False
        if counting:
            counts[4] += bounds[1] - bounds[0] + 1
        for k in range(bounds[0], bounds[1] + 1):
            lo[k], hi[k] = band_one(r_bond[k], last_w2g, dr, radial_pull, azimuthal, cos_a, tan_f, beta_code)
            if two:
                lo_r[k], hi_r[k] = band_one(r_bond[k], last_w2g, dr, radial_pull, azimuthal, cos_a, tan_r, beta_code)
            d = h[k + 1] - h[k]
            unstable |= (d < lo[k] - tol) | (d > hi[k] + tol)
        if not unstable:  # the common case: nothing to topple, no sweep needed
            if profiles.shape[0] > 0:
                profiles[step, :] = h
            continue
        sweeps = _relax_range(
            h,
            bounds,
            LineBands(lo, hi, DiameterLine(r_bond, last_w2g, dr, radial_pull, azimuthal, cos_a, tan_f, beta_code)),
            LineBands(lo_r, hi_r, DiameterLine(r_bond, last_w2g, dr, radial_pull, azimuthal, cos_a, tan_r, beta_code)),
            how,
            counts,
        )
        if sweeps < 0:
            return -1
        worst = max(worst, sweeps)
        if profiles.shape[0] > 0:
            profiles[step, :] = h
    return worst
