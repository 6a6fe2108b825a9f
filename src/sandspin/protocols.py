"""Schedules of the bucket's phase and tilt, step by step (radians).

A run is a preparation followed by rotations at the final tilt. Global step
``k`` has phase ``φ0 + k δφ``; step 0 relaxes the initial surface before the
bucket turns.

Examples
--------
>>> from sandspin.params import RunParams
>>> phases, alphas = preparation(RunParams(alpha=45, init="tilt"))
>>> len(phases), round(float(np.degrees(phases[0])), 6)
(1, 90.0)
>>> phases, alphas = preparation(RunParams(alpha=45, init="spin-then-tilt", tilt_rotations=2))
>>> len(phases), round(float(np.degrees(alphas[-1])), 6)
(1801, 45.0)
"""

import math

import numpy as np


def phases(params, first_step, count):
    """Phases of ``count`` steps starting at global step ``first_step``."""
    dphi = 2.0 * math.pi / params.steps_per_rotation
    return math.radians(params.phase0_deg) + dphi * np.arange(first_step, first_step + count)


def preparation(params):
    """Phases and tilts of the steps that prepare the surface (Fig. 5a or 5b).

    ``"tilt"``: one step, the tilted bucket at rest (its surface is relaxed
    once at ``phase0_deg``). ``"spin-then-tilt"``: one rotation upright, then
    ``tilt_rotations`` rotations while the tilt rises linearly to ``alpha``.
    """
    alpha = math.radians(params.alpha)
    if params.init == "tilt":
        return phases(params, 0, 1), np.array([alpha])
    spr = params.steps_per_rotation
    upright = spr + 1
    ramp = params.tilt_rotations * spr
    tilt = np.concatenate([np.zeros(upright), alpha * np.arange(1, ramp + 1) / max(ramp, 1)])
    if ramp == 0:
        tilt[-1] = alpha
    return phases(params, 0, upright + ramp), tilt


def rotation(params, first_step):
    """Phases and tilts of one full rotation at the final tilt."""
    spr = params.steps_per_rotation
    return phases(params, first_step, spr), np.full(spr, math.radians(params.alpha))
