"""Validated, frozen parameters: what every model shares, where it lives, and the units.

=================  ==========================================================
module             holds
=================  ==========================================================
:mod:`.options`    :class:`ModelOptions` (every model), :class:`SurfaceOptions` (2D)
:mod:`.runs`       the four run classes: 1D or 2D, dimensionless or physical
:mod:`.geometry`   :class:`Diameter` and :class:`Container` (disk, rectangle, axis)
:mod:`.units`      g, cm, mm, ``ω²/g`` of a rate in rpm
=================  ==========================================================
"""

from .geometry import Container, Diameter
from .options import BACKWARD_CHOICES, INIT_CHOICES, LINE_MAPS, NEIGHBOURS, RULES, ModelOptions, SurfaceOptions
from .runs import ExperimentParams, RunParams, SurfaceExperimentParams, SurfaceParams
from .units import STANDARD_GRAVITY, omega_squared_over_g

__all__ = [
    "BACKWARD_CHOICES",
    "INIT_CHOICES",
    "NEIGHBOURS",
    "RULES",
    "LINE_MAPS",
    "STANDARD_GRAVITY",
    "Container",
    "Diameter",
    "ExperimentParams",
    "ModelOptions",
    "RunParams",
    "SurfaceExperimentParams",
    "SurfaceOptions",
    "SurfaceParams",
    "omega_squared_over_g",
]
