"""The paper's cellular automaton of one diameter of the surface.

The grid, the two initial surfaces of Fig. 5, and :func:`advance`, which
turns the bucket step by step and relaxes the profile at each step with the
compiled kernel (``diameter._kernel``). Rules and choices: docs/model.md.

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

from ..base import surface_of_init
from . import _kernel as _kernel1d


def site_radii(params):
    """Signed positions of the sites, ``r_i = i Δr`` for ``i = -n … n``, in the run's length unit."""
    return np.arange(-params.n, params.n + 1) * params.spacing


def bond_radii(params):
    """Signed positions of the bonds, midway between neighbouring sites."""
    return (np.arange(-params.n, params.n) + 0.5) * params.spacing


def initial_profile(params, surface=None, alpha=None, fill=None):
    """The surface before spinning, with mean height ``fill``.

    ``"level"``: the free surface left level by tilting the bucket at rest by
    ``alpha`` (degrees), seen along the diameter at ``phase0_deg``:
    ``h = fill - tan α sin φ0 r``. ``"cone"``: a conical heap at the angle of
    repose, apex on the axis. The defaults are those of a
    :class:`~sandspin.params.RunParams` (its ``init``, ``alpha`` and ``fill``);
    the heap's angle is the angle at which avalanches stop (``θ_stop``).
    """
    surface = surface_of_init(params.init) if surface is None else surface
    alpha = params.alpha if alpha is None else alpha
    fill = params.fill if fill is None else fill
    r = site_radii(params)
    if surface == "level":
        return fill - math.tan(math.radians(alpha)) * math.sin(math.radians(params.phase0_deg)) * r
    cone = -math.tan(math.radians(params.angles[1])) * np.abs(r)
    return fill + cone - cone.mean()


def height_tolerance(params, h):
    """How far a height step may stray past its bound and still count as stable: ``slope_tol`` of a
    spacing, or 16 units in the last place of the tallest height where that is coarser.

    Near α = 90° a level surface rises by ``tan α`` per unit of radius (2 300 g/ω² at 89.9°), where a
    height moved by half a bond's excess lands within an ulp of its bound, not within 1e-12: a fixed
    tolerance then never stops relaxing. Elsewhere the first term is the larger and nothing changes.

    Examples
    --------
    >>> from sandspin.params import RunParams
    >>> p = RunParams()
    >>> height_tolerance(p, np.zeros(3)) == p.slope_tol * p.spacing
    True
    >>> bool(height_tolerance(p, np.array([0.0, 2300.0])) > p.slope_tol * p.spacing)
    True
    """
    return max(params.slope_tol * params.spacing, 16.0 * float(np.spacing(np.abs(h).max())))


def advance(h, params, phases, alphas, w2g=1.0, record=True, counts=None, out=None):
    """Turn the bucket through ``phases`` (radians) at tilts ``alphas`` (radians).

    ``w2g`` is ``ω²/g`` in the inverse length unit of the run, one value or
    one per step: 1 for a dimensionless run, the current ``ω²/g`` (1/m) for a
    physical one. ``h`` is relaxed in place at every step. Returns the profile
    after each step, shape ``(len(phases), n_sites)``, or ``None`` when
    ``record`` is false; ``out`` (that shape, C-contiguous) is filled instead
    of a new array. ``counts``, an int64 array of 5, adds up the kernel's work
    (checks, topples, cascade moves, sweeps, bands computed).

    Raises
    ------
    RuntimeError
        If a step needs more than ``params.max_sweeps`` relaxation sweeps.
    """
    # Writable C-contiguous copies, so the kernel is only ever compiled for one signature (see _kernel2d.advance).
    phases = np.array(phases, dtype=float)
    alphas = np.array(alphas, dtype=float)
    w2gs = np.array(np.broadcast_to(np.asarray(w2g, dtype=float), phases.shape))
    start, stop = params.angles
    if out is None or not record:
        out = np.empty((phases.size if record else 0, h.size))
    worst = _kernel1d.advance(
        h,
        _kernel1d.Diameter(r_bond=bond_radii(params), spacing=params.spacing),
        _kernel1d.Steps(phases=phases, alphas=alphas, w2gs=w2gs),
        _kernel1d.Rule(
            tan_f=math.tan(math.radians(start)),
            tan_r=math.tan(math.radians(stop)),
            beta_code=_kernel1d.BETA_CODES[params.beta],
            backward_code=_kernel1d.BACKWARD_CODES[params.backward],
            tol=height_tolerance(params, h),
            max_sweeps=params.max_sweeps,
        ),
        _kernel1d.Record(profiles=out, counts=np.empty(0, dtype=np.int64) if counts is None else counts),
    )
    if worst < 0:
        raise RuntimeError(f"relaxation did not converge within max_sweeps = {params.max_sweeps}")
    return out if record else None
