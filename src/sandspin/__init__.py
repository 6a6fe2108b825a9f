"""sandspin: circular kinks on sand in a tilted spinning bucket.

Yoon, Eom, Lee and Yu, Phys. Rev. Lett. 82, 4639 (1999), as software: the
Coulomb stability theory, the paper's cellular automaton, kink detection and
the paper's figures.

Examples
--------
>>> import sandspin
>>> round(float(sandspin.critical_radius(45, 34)), 4)
0.6356
"""

from ._version import __version__
from .params import RunParams
from .simulate import run, save, summary
from .theory import (
    azimuthal_critical_radius,
    band_critical_radius,
    beta_eq6,
    beta_radial,
    critical_radius,
    n_h,
    stability_band,
)

__all__ = [
    "__version__",
    "RunParams",
    "run",
    "save",
    "summary",
    "azimuthal_critical_radius",
    "band_critical_radius",
    "beta_eq6",
    "beta_radial",
    "critical_radius",
    "n_h",
    "stability_band",
]
