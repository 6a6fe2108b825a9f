"""The gap between grains, pair by pair, in pure Python."""

import math


def clearance(positions, radii, grains):
    """For each of ``grains``: the smallest ``|x_i − x_j| − r_i − r_j`` over every other grain ``j``."""
    gaps = []
    for i in grains:
        best = math.inf
        for j, (p, r) in enumerate(zip(positions, radii, strict=True)):
            if j != i:
                best = min(best, math.dist(positions[i], p) - radii[i] - r)
        gaps.append(best)
    return gaps
