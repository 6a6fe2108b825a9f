"""Along one line: the paper's rule against the exact projection (issue 12, item 3).

A one-cell-wide strip along a diameter with sideways motion off is the 1D model's diameter. With the
paper's rule as the line map it gives the 1D automaton's profiles (tests/test_projection.py); with the exact
projection it is another map. This runs both on the paper's grid (ΔR = 0.01, R_max = 4, 600 steps a
rotation) from the same level start for ``--rotations`` rotations and prints the border of the sand that
moved in the last rotation (the 1D kink definition, ``kinks.border_radii``), left and right, and the
difference in grid spacings. Writes ``docs/data/line_maps.json``.

    python benchmarks/line_maps.py [--rotations 30]
"""

import argparse
import json
import time
from pathlib import Path

import numpy as np
from _common import machine

from sandspin import kinks
from sandspin.models import diameter
from sandspin.models.surface.grid import Grid, initial_surface
from sandspin.models.surface.projection import rule as projection
from sandspin.models.surface.projection.options import ProjectionOptions
from sandspin.params import RunParams, SurfaceParams

OUT = Path(__file__).resolve().parents[1] / "docs" / "data" / "line_maps.json"


def border(R, low, high):
    left, right = kinks.border_radii(R, kinks.fluid_between(low, high))
    return left, right


def one(alpha, rotations, dR=0.01, R_max=4.0):
    n = round(R_max / dR)
    p1 = RunParams(alpha=alpha, dR=dR, R_max=R_max)
    R = (np.arange(2 * n + 1) - n) * dR
    spr = p1.steps_per_rotation
    phases = np.radians(90 + 0.6 * np.arange(1, rotations * spr + 1))
    alphas = np.full(phases.size, np.radians(alpha))
    out = {"alpha": alpha, "dR": dR, "rotations": rotations}
    t0 = time.perf_counter()
    h1 = diameter.initial_profile(p1)
    diameter.advance(h1, p1, phases[:1], alphas[:1], record=False)  # at rest first, as the driver does
    diameter.advance(h1, p1, phases[:-spr], alphas[:-spr], record=False)
    last = diameter.advance(h1, p1, phases[-spr:], alphas[-spr:])
    out["1d"] = border(R, last.min(axis=0), last.max(axis=0))
    out["1d_wall_s"] = time.perf_counter() - t0
    for line_map in ("paper", "exact"):
        p2 = SurfaceParams(
            alpha=alpha, dR=dR, box=((2 * n + 1) * dR, dR), sideways=False, rule_options=ProjectionOptions(line_map)
        )
        grid = Grid.of(p2)
        h2 = initial_surface(p2, grid)
        state = projection.SweepState.of(p2, grid)
        t0 = time.perf_counter()
        projection.advance(h2, p2, grid, phases[:1], alphas[:1], state=state)
        projection.advance(h2, p2, grid, phases[:-spr], alphas[:-spr], state=state)
        stats = projection.advance(h2, p2, grid, phases[-spr:], alphas[-spr:], state=state)
        out[line_map] = border(R, stats.h_min[1, 1:-1], stats.h_max[1, 1:-1])
        out[f"{line_map}_wall_s"] = time.perf_counter() - t0
    out["exact_minus_1d_cells"] = [(e - d) / dR for e, d in zip(out["exact"], out["1d"], strict=True)]
    out["paper_minus_1d_cells"] = [(e - d) / dR for e, d in zip(out["paper"], out["1d"], strict=True)]
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rotations", type=int, default=30)
    args = parser.parse_args()
    rows = []
    for alpha in (40.0, 45.0, 60.0, 80.0):
        row = one(alpha, args.rotations)
        rows.append(row)
        print(
            f"α = {alpha:g}°: 1D kink (left, right) = ({row['1d'][0]:.3f}, {row['1d'][1]:.3f}); "
            f"paper's line map ({row['paper'][0]:.3f}, {row['paper'][1]:.3f}); "
            f"exact ({row['exact'][0]:.3f}, {row['exact'][1]:.3f}): "
            f"exact - 1D = ({row['exact_minus_1d_cells'][0]:+.1f}, {row['exact_minus_1d_cells'][1]:+.1f}) cells",
            flush=True,
        )
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps({"machine": machine(), "rows": rows}, indent=1))
