"""sandspin: circular kinks on sand in a tilted spinning bucket.

Yoon, Eom, Lee and Yu, Phys. Rev. Lett. 82, 4639 (1999), as software: the
Coulomb stability theory, the paper's cellular automaton, kink detection, the
paper's experiments in physical units (schedules of α and ω, materials,
containers) and the paper's figures.

Examples
--------
>>> import sandspin
>>> round(float(sandspin.critical_radius(45, 34)), 4)
0.6356
"""

from ._version import __version__
from .materials import MATERIALS, Material
from .params import ExperimentParams, RunParams
from .protocols import PROTOCOLS, Schedule, Segment
from .simulate import kink_list, run, save, summary
from .sweeps import sweep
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
    "ExperimentParams",
    "Material",
    "MATERIALS",
    "Schedule",
    "Segment",
    "PROTOCOLS",
    "kink_list",
    "run",
    "sweep",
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
