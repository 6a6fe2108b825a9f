"""One timing of ``benchmarks/kernel_sweep.py``, in a process of its own: whichever ``sandspin`` is importable.

    python benchmarks/_sweep_case.py STATE.npz OUT.npz STEPS

``STATE.npz`` (written by ``kernel_sweep.py``) holds a case's parameters, its surface and its forest after the
warm-up; this process goes on from there for ``STEPS`` steps (after one untimed step from a copy, which loads
the compiled kernels) and writes the surface and forest it ends with, the wall time and the rounds to
``OUT.npz``. The threads are the environment's ``NUMBA_NUM_THREADS``.
"""

import json
import sys
import time

import numpy as np

from sandspin.models.surface.grid import Grid
from sandspin.models.surface.projection import rule as projection
from sandspin.params import SurfaceParams


def steps(alpha, start, n):
    """The phases (0.6° apart from 90°) and tilts of steps ``start`` to ``start + n - 1``."""
    return np.radians(90 + 0.6 * np.arange(start, start + n)), np.full(n, np.radians(alpha))


def load(path):
    """``(params, grid, h, state, first_step)`` of a state file."""
    saved = np.load(path)
    params = SurfaceParams(**json.loads(str(saved["params"])))
    grid = Grid.of(params)
    state = projection.SweepState.of(params, grid)
    state.restore({k: saved[k].copy() for k in saved.files if k.startswith("forest_")})
    return params, grid, saved["h"].copy(), state, int(saved["first_step"])


if __name__ == "__main__":
    state_path, out_path, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
    params, grid, h, state, first = load(state_path)
    _, _, h_warm, state_warm, _ = load(state_path)
    projection.advance(h_warm, params, grid, *steps(params.alpha, first, 1), state=state_warm)  # load the kernels
    t0 = time.perf_counter()
    stats = projection.advance(h, params, grid, *steps(params.alpha, first, n), state=state)
    wall = time.perf_counter() - t0
    np.savez(out_path, h=h, wall=wall, rounds=stats.rounds, **state.arrays())
