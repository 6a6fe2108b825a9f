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

import importlib
import importlib.util
from typing import TYPE_CHECKING

from ._version import __version__

#: Where each public name lives; a name's module is imported the first time the name is used (PEP 562), so
#: that ``import sandspin`` (and the command line's start) costs no Numba, xarray, Dask or SciPy.
_LAZY = {
    "RunParams": "params",
    "ExperimentParams": "params",
    "SurfaceParams": "params",
    "SurfaceExperimentParams": "params",
    "Material": "materials",
    "MATERIALS": "materials",
    "Schedule": "protocols",
    "Segment": "protocols",
    "PROTOCOLS": "protocols",
    "kink_list": "simulate",
    "run": "simulate",
    "save": "simulate",
    "summary": "simulate",
    "sweep": "sweeps",
    "azimuthal_critical_radius": "theory",
    "band_critical_radius": "theory",
    "beta_eq6": "theory",
    "beta_radial": "theory",
    "critical_radius": "theory",
    "kink_radius": "theory",
    "n_h": "theory",
    "stability_band": "theory",
}

if TYPE_CHECKING:  # what the names are, for type checkers and editors
    from .materials import MATERIALS, Material
    from .params import ExperimentParams, RunParams, SurfaceExperimentParams, SurfaceParams
    from .protocols import PROTOCOLS, Schedule, Segment
    from .simulate import kink_list, run, save, summary
    from .sweeps import sweep
    from .theory import (
        azimuthal_critical_radius,
        band_critical_radius,
        beta_eq6,
        beta_radial,
        critical_radius,
        kink_radius,
        n_h,
        stability_band,
    )

__all__ = [
    "__version__",
    "RunParams",
    "ExperimentParams",
    "SurfaceParams",
    "SurfaceExperimentParams",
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
    "kink_radius",
    "n_h",
    "stability_band",
]


def __getattr__(name):
    """Import the module of public name ``name`` on first use and keep the name here.

    A submodule (``sandspin.theory``, ``sandspin.sweeps``, ...) is imported too, as ``import sandspin`` used to.
    """
    module = _LAZY.get(name)
    if module is not None:
        value = getattr(importlib.import_module(f".{module}", __name__), name)
    elif not name.startswith("_") and importlib.util.find_spec(f"{__name__}.{name}") is not None:
        value = importlib.import_module(f".{name}", __name__)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
