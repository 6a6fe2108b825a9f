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

import numpy as np
from numba import njit

#: Codes of the model choices, as the kernels see them.
BETA_CODES = {"radial": 0, "eq6": 1}
BACKWARD_CODES = {"front": 0, "next-but-one": 1}


@njit(cache=True)
def band_steps(r_bond, w2g, dr, phase, sin_a, cos_a, tan_f, beta_code, lo, hi):
    """Fill ``lo``/``hi`` with the allowed height steps of every bond at ``phase``.

    The bond at ``r_bond[k]`` sits at ``R = r_bond[k] * w2g``; its steps are
    slopes times ``dr``.

    ``tan(β ± θ_f)`` comes from ``tan β`` by the addition theorem, so no
    trigonometric call is made per bond; a bound whose angle passes ±90° is
    no bound at all (±inf).
    """
    radial_pull = sin_a * math.sin(phase)
    azimuthal = sin_a * math.cos(phase)
    for k in range(r_bond.shape[0]):
        x = r_bond[k] * w2g - radial_pull
        if beta_code == 0:
            t = x / cos_a
        else:
            t = math.copysign(math.sqrt(x * x + azimuthal * azimuthal), x) / cos_a
        den = 1.0 - t * tan_f
        hi[k] = (t + tan_f) / den * dr if den > 0.0 else np.inf
        den = 1.0 + t * tan_f
        lo[k] = (t - tan_f) / den * dr if den > 0.0 else -np.inf


@njit(cache=True)
def relax(h, lo, hi, tol, backward_code, max_sweeps):
    """Topple ``h`` in place until every bond's step lies in ``[lo - tol, hi + tol]``.

    Each sweep runs twice over the bonds, once for each way grains can flow,
    always from the uphill end of the flow towards its downhill end. An
    unstable bond is made exactly marginal by moving half its excess across
    it; a bond uphill of it that this makes unstable is made marginal by
    lowering its upper site alone and handing the excess downhill (backward
    propagation): to the site below the first toppled bond (``front``) or to
    the site two below the lowered one (``next-but-one``).

    Returns the number of sweeps that moved grains, or -1 when
    ``max_sweeps`` were not enough.
    """
    nb = lo.shape[0]
    for sweep in range(max_sweeps):
        moved = False
        # Grains flowing towards +R: the step falls below its lower bound.
        for k in range(nb):
            d = h[k + 1] - h[k]
            if d < lo[k] - tol:
                half = 0.5 * (lo[k] - d)
                h[k] -= half
                h[k + 1] += half
                moved = True
                j = k - 1
                while j >= 0:
                    excess = lo[j] - (h[j + 1] - h[j])
                    if excess <= tol:
                        break
                    h[j] -= excess
                    h[k + 1 if backward_code == 0 else j + 2] += excess
                    j -= 1
        # Grains flowing towards -R: the step rises above its upper bound.
        for k in range(nb - 1, -1, -1):
            d = h[k + 1] - h[k]
            if d > hi[k] + tol:
                half = 0.5 * (d - hi[k])
                h[k + 1] -= half
                h[k] += half
                moved = True
                j = k + 1
                while j < nb:
                    excess = (h[j + 1] - h[j]) - hi[j]
                    if excess <= tol:
                        break
                    h[j + 1] -= excess
                    h[k if backward_code == 0 else j - 1] += excess
                    j += 1
        if not moved:
            return sweep
    return -1


@njit(cache=True)
def advance(h, r_bond, dr, phases, alphas, w2gs, tan_f, beta_code, backward_code, tol, max_sweeps, record):
    """Relax ``h`` at each ``(phase, alpha, w2g)`` in turn, writing every profile to ``record``.

    ``record`` has shape ``(len(phases), len(h))`` (or ``(0, len(h))`` to record
    nothing). Returns the largest number of sweeps one step needed, or -1 as
    soon as a step did not converge.
    """
    nb = r_bond.shape[0]
    lo = np.empty(nb)
    hi = np.empty(nb)
    worst = 0
    for step in range(phases.shape[0]):
        a = alphas[step]
        band_steps(r_bond, w2gs[step], dr, phases[step], math.sin(a), math.cos(a), tan_f, beta_code, lo, hi)
        sweeps = relax(h, lo, hi, tol, backward_code, max_sweeps)
        if sweeps < 0:
            return -1
        worst = max(worst, sweeps)
        if record.shape[0] > 0:
            record[step, :] = h
    return worst
