"""Kink measures written out plainly, site by site, for the tests."""

import math


def median(values):
    s = sorted(values)
    n = len(s)
    return s[n // 2] if n % 2 else 0.5 * (s[n // 2 - 1] + s[n // 2])


def outward_angle_jump(h, i, reach, dr, side):
    """Change of the outward surface angle at site ``i``: median slope of the ``reach`` bonds outside minus inside.

    ``side`` +1 walks towards higher indices, -1 towards lower ones (outward
    slope is then the negative of ``dh/dr``).
    """

    def slope(k):  # outward slope of the bond between sites k and k + side
        return (h[k + side] - h[k]) / dr

    inside = [slope(i - side * (j + 1)) for j in range(reach)]
    outside = [slope(i + side * j) for j in range(reach)]
    return math.degrees(math.atan(median(outside)) - math.atan(median(inside)))


def equivalent_radius(ds, part=1.0):
    """The radius of the circle (or of a ``part`` of one) with the area of a 2D run's fluid-like region."""
    import numpy as np

    dR = ds.attrs["spacing"]
    return float(np.sqrt(int(ds.fluid.sum()) * dR**2 / (part * np.pi)))
