"""Validated, frozen parameters: what every model shares, where it lives, and the units.

=================  ==========================================================
module             holds
=================  ==========================================================
:mod:`.options`    :class:`ModelOptions` (every model), :class:`SurfaceOptions` (2D)
:mod:`.runs`       the four run classes: 1D or 2D, dimensionless or physical (:func:`params_class`)
:mod:`.metadata`   what each parameter says of itself (help, unit, flag, ...), for the command line
:mod:`.geometry`   :class:`Diameter` and :class:`Container` (disk, rectangle, axis)
:mod:`.units`      g, cm, mm, ``ω²/g`` of a rate in rpm
=================  ==========================================================
"""

from .geometry import Container, Diameter
from .options import BACKWARD_CHOICES, INIT_CHOICES, NEIGHBOURS, ModelOptions, SurfaceOptions
from .runs import (
    RUN_CLASSES,
    ExperimentParams,
    RunParams,
    SurfaceExperimentParams,
    SurfaceParams,
    material_angles,
    params_class,
)
from .units import STANDARD_GRAVITY, omega_squared_over_g

__all__ = [
    "BACKWARD_CHOICES",
    "INIT_CHOICES",
    "NEIGHBOURS",
    "RUN_CLASSES",
    "STANDARD_GRAVITY",
    "Container",
    "Diameter",
    "ExperimentParams",
    "ModelOptions",
    "RunParams",
    "SurfaceExperimentParams",
    "SurfaceOptions",
    "SurfaceParams",
    "material_angles",
    "omega_squared_over_g",
    "params_class",
]


def __getattr__(name):
    """``RULES`` and ``LINE_MAPS`` of earlier versions: the rules' registry now holds them."""
    if name in ("RULES", "LINE_MAPS"):
        import warnings

        from ..models.surface import rules
        from ..models.surface.projection.options import LINE_MAPS

        where = "sandspin.models.surface.rules.RULES" if name == "RULES" else "ProjectionOptions"
        warnings.warn(f"sandspin.params.{name} is deprecated: see {where}", DeprecationWarning, stacklevel=2)
        return tuple(rules.RULES) if name == "RULES" else LINE_MAPS
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
