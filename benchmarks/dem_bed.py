"""How many grains a resolved DEM bed needs at a tilt, from the kept resolved runs (docs/validation.md, "The beds").

    python benchmarks/dem_bed.py 70 80

The hollow of a run is how far its averaged profile's second ring lies below the area-weighted mean level, in g/ω²
(the first ring, a grain wide, holds too few grains per sector to find the top). Between the tilts of the kept
runs it is interpolated linearly in α, beyond them extrapolated from the two outermost. The bed's mean level is that
hollow plus 6 grains, at 2 489 grains a layer (the 45° bed: 58 500 grains for a mean level of 23.5 grains), rounded
to 500 grains.
"""

import argparse
import glob
import json
import os

import numpy as np
from _common import ROOT

DATA = os.path.join(ROOT, "docs", "data", "dem")
MARGIN_GRAINS = 6
GRAINS_PER_LAYER = 2489
SIZED_FROM = (60.0, 75.0)  # the tilts the beds above 60° were sized from


def hollow(summary):
    """How far the second ring lies below the area-weighted mean level, g/ω²."""
    r = np.asarray(summary["profile_r_cm"])
    h = np.asarray(summary["profile_cm"], dtype=float)
    good = np.isfinite(h)
    mean = np.sum(r[good] * h[good]) / r[good].sum()
    return (mean - h[1]) / summary["g_over_omega2_cm"]


def bed(alpha, hollows, grain_mm, g_over_omega2_cm):
    """``(hollow, grains)`` at ``alpha`` from ``{α: hollow}``."""
    a = sorted(hollows)
    h = [hollows[k] for k in a]
    if a[0] <= alpha <= a[-1]:
        H = float(np.interp(alpha, a, h))
    else:
        i, j = (0, 1) if alpha < a[0] else (-2, -1)
        H = h[j] + (alpha - a[j]) * (h[j] - h[i]) / (a[j] - a[i])
    layers = H * 10 * g_over_omega2_cm / grain_mm + MARGIN_GRAINS
    return H, int(round(layers * GRAINS_PER_LAYER / 500) * 500)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("alpha", type=float, nargs="+", help="tilts, degrees")
    args = parser.parse_args()
    kept = {}
    for path in glob.glob(os.path.join(DATA, "*.json")):
        with open(path) as f:
            s = json.load(f)
        if s["alpha"] in SIZED_FROM:
            kept[s["alpha"]] = s
    hollows = {a: hollow(s) for a, s in kept.items()}
    ref = next(iter(kept.values()))
    out = {"hollows_g_over_omega2": hollows}
    for alpha in args.alpha:
        H, grains = bed(alpha, hollows, ref["grain_mm"], ref["g_over_omega2_cm"])
        out[f"{alpha:g}"] = {"hollow_g_over_omega2": round(H, 3), "grains": grains}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
