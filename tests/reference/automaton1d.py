"""The paper's automaton written out plainly, in pure Python with trig calls.

Same rules as ``sandspin.models.diameter._kernel`` (docs/model.md), none of its
shortcuts: the band comes from ``math.tan(beta ± theta_f)`` of the angle
itself, and the profile is a Python list.
"""

import math


def band(R, phase, alpha, theta_f, beta="radial"):
    """Allowed slopes ``(lo, hi)`` of ``dh/dR`` at signed radius ``R`` (radians in)."""
    x = R - math.sin(alpha) * math.sin(phase)
    if beta == "radial":
        b = math.atan2(x, math.cos(alpha))
    else:
        cos_b = math.cos(alpha) / math.sqrt(R * R + 1 - 2 * R * math.sin(alpha) * math.sin(phase))
        b = math.acos(min(1.0, cos_b)) * (1.0 if x >= 0 else -1.0)
    lo = -math.inf if b - theta_f <= -math.pi / 2 else math.tan(b - theta_f)
    hi = math.inf if b + theta_f >= math.pi / 2 else math.tan(b + theta_f)
    return lo, hi


def band_by_addition(R, phase, alpha, theta_f, beta="radial"):
    """The same band as :func:`band`, by the addition theorem as the kernel computes it.

    A threshold automaton turns one-ulp differences in its band into
    different avalanches some steps later, so whole trajectories can only be
    compared when both sides compute the band with the same arithmetic.
    """
    x = R - math.sin(alpha) * math.sin(phase)
    if beta == "radial":
        t = x / math.cos(alpha)
    else:
        t = math.copysign(math.sqrt(x * x + (math.sin(alpha) * math.cos(phase)) ** 2), x) / math.cos(alpha)
    T = math.tan(theta_f)
    hi = (t + T) / (1 - t * T) if 1 - t * T > 0 else math.inf
    lo = (t - T) / (1 + t * T) if 1 + t * T > 0 else -math.inf
    return lo, hi


def relax(
    h, R_bonds, dR, phase, alpha, theta_f, beta="radial", backward="front", tol=1e-12, band=band, theta_stop=None
):
    """Relax the list ``h`` in place at one phase; returns it.

    ``theta_f`` is the angle at which a bond topples, ``theta_stop`` (default the same) the one it stops at.
    """
    theta_stop = theta_f if theta_stop is None else theta_stop
    bands = [band(R, phase, alpha, theta_f, beta) for R in R_bonds]
    stops = [band(R, phase, alpha, theta_stop, beta) for R in R_bonds]
    lo, hi = [b[0] * dR for b in bands], [b[1] * dR for b in bands]
    return relax_with_bands(h, lo, hi, backward, tol, [b[0] * dR for b in stops], [b[1] * dR for b in stops])


def relax_with_bands(h, lo, hi, backward="front", tol=1e-12, lo_stop=None, hi_stop=None):
    """Relax ``h`` (any mutable sequence) in place given each bond's allowed steps ``lo``/``hi``; returns it.

    A bond outside ``lo``/``hi`` is made marginal in ``lo_stop``/``hi_stop`` (default: the same band), in a
    sweep and in the backward propagation alike.
    """
    lo_stop = lo if lo_stop is None else lo_stop
    hi_stop = hi if hi_stop is None else hi_stop
    nb = len(lo)
    while True:
        moved = False
        # uphill is -R for grains flowing towards +R
        for k in range(nb):
            if h[k + 1] - h[k] < lo[k] - tol:
                half = (lo_stop[k] - (h[k + 1] - h[k])) / 2
                h[k] -= half
                h[k + 1] += half
                moved = True
                j = k - 1
                while j >= 0 and lo[j] - (h[j + 1] - h[j]) > tol:
                    excess = lo_stop[j] - (h[j + 1] - h[j])
                    h[j] -= excess
                    h[k + 1 if backward == "front" else j + 2] += excess
                    j -= 1
        # uphill is +R for grains flowing towards -R
        for k in reversed(range(nb)):
            if h[k + 1] - h[k] > hi[k] + tol:
                half = ((h[k + 1] - h[k]) - hi_stop[k]) / 2
                h[k + 1] -= half
                h[k] += half
                moved = True
                j = k + 1
                while j < nb and (h[j + 1] - h[j]) - hi[j] > tol:
                    excess = (h[j + 1] - h[j]) - hi_stop[j]
                    h[j + 1] -= excess
                    h[k if backward == "front" else j - 1] += excess
                    j += 1
        if not moved:
            return h


def run(
    h, n, dr, phases, alphas, theta_f, beta="radial", backward="front", tol=1e-12, band=band, w2gs=None, theta_stop=None
):
    """Relax ``h`` (a list over sites ``-n … n``, spacing ``dr``) at each phase; returns every profile.

    ``theta_stop``: the angle toppled bonds stop at (default ``theta_f``, the paper's one angle).

    ``w2gs`` gives ``ω²/g`` at each step (default 1: lengths in ``g/ω²``); the
    bond at position ``r`` then feels the band of ``R = r ω²/g``.
    """
    w2gs = [1.0] * len(phases) if w2gs is None else w2gs
    r_bonds = [(k - n + 0.5) * dr for k in range(2 * n)]
    out = []
    for phase, alpha, w2g in zip(phases, alphas, w2gs, strict=True):
        relax(h, [r * w2g for r in r_bonds], dr, phase, alpha, theta_f, beta, backward, tol, band, theta_stop)
        out.append(list(h))
    return out
