"""Physical units: the one place for g and the conversions between the lab and the model's ``R = r ω²/g``.

Examples
--------
>>> round(float(omega_squared_over_g(230.0)), 3)   # the paper's beaker at 230 rpm, 1/m
59.135
"""

import math

import numpy as np

#: Standard gravity, m/s² (the paper's g).
STANDARD_GRAVITY = 9.81

#: Metres per centimetre and per millimetre.
CM = 1e-2
MM = 1e-3


def omega_squared_over_g(rpm, g=STANDARD_GRAVITY):
    """``ω²/g`` (1/m) of a rate in rev/min."""
    return (2.0 * math.pi * np.asarray(rpm, dtype=float) / 60.0) ** 2 / g
