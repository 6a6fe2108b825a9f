"""The paper's cellular automaton of one diameter of the surface.

The grid, the two initial surfaces of Fig. 5, and :func:`advance`, which
turns the bucket step by step and relaxes the profile at each step with the
compiled kernel (``_kernel1d``). Rules and choices: docs/model.md.

Examples
--------
>>> import numpy as np
>>> from sandspin.params import RunParams
>>> p = RunParams(alpha=45, R_max=0.5, dR=0.1)
>>> h = initial_profile(p)
>>> phases = np.radians(90 + 0.6 * np.arange(1, 11))
>>> record = advance(h, p, phases, np.full(10, np.radians(45)))
>>> record.shape
(10, 11)
>>> bool(abs(record[-1].sum() - h.sum()) < 1e-12)
True
"""

import math

import numpy as np

from . import _kernel1d


def site_radii(params):
    """Signed radii of the sites, ``R_i = i ΔR`` for ``i = -n … n``."""
    return np.arange(-params.n, params.n + 1) * params.dR


def bond_radii(params):
    """Signed radii of the bonds, midway between neighbouring sites."""
    return (np.arange(-params.n, params.n) + 0.5) * params.dR


def initial_profile(params):
    """The surface before spinning, with mean height ``params.fill``.

    ``"tilt"``: the level surface of the bucket tilted by ``alpha``, seen along
    the diameter at ``phase0_deg``: ``h = fill - tan α sin φ0 R``.
    ``"spin-then-tilt"``: a conical heap at the angle of repose, apex on the axis.
    """
    R = site_radii(params)
    if params.init == "tilt":
        a = math.radians(params.alpha)
        return params.fill - math.tan(a) * math.sin(math.radians(params.phase0_deg)) * R
    cone = -math.tan(math.radians(params.theta_f)) * np.abs(R)
    return params.fill + cone - cone.mean()


def advance(h, params, phases, alphas, record=True):
    """Turn the bucket through ``phases`` (radians) at tilts ``alphas`` (radians).

    ``h`` is relaxed in place at every step. Returns the profile after each
    step, shape ``(len(phases), n_sites)``, or ``None`` when ``record`` is false.

    Raises
    ------
    RuntimeError
        If a step needs more than ``params.max_sweeps`` relaxation sweeps.
    """
    phases = np.ascontiguousarray(phases, dtype=float)
    alphas = np.ascontiguousarray(alphas, dtype=float)
    out = np.empty((phases.size if record else 0, h.size))
    worst = _kernel1d.advance(
        h,
        bond_radii(params),
        params.dR,
        phases,
        alphas,
        math.tan(math.radians(params.theta_f)),
        _kernel1d.BETA_CODES[params.beta],
        _kernel1d.BACKWARD_CODES[params.backward],
        params.slope_tol * params.dR,
        params.max_sweeps,
        out,
    )
    if worst < 0:
        raise RuntimeError(f"relaxation did not converge within max_sweeps = {params.max_sweeps}")
    return out if record else None
