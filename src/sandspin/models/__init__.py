"""Surface models: one interface (:mod:`.base`), two models, each a folder that owns its space, state and kernels.

=======================  ==================================================================
package                  holds
=======================  ==================================================================
:mod:`.base`             the :class:`~.base.Model` and :class:`~.base.Window` protocols,
                         :func:`~.base.model_for`, the record of a segment's end
:mod:`.outputs`          :class:`~.outputs.Output`: how a model declares the variables it produces
:mod:`.diameter`         :class:`~.diameter.DiameterModel`: ``h(R)``, the paper's automaton, its kernel
:mod:`.surface`          :class:`~.surface.model.RasterModel`: ``h(x, y)``, the whole surface: its grid
                         and its rules (:mod:`.surface.rules`: projection, bond clipping)
=======================  ==================================================================

Importing this package imports no kernel (nor Numba): each is imported when a model is made.
"""

from .base import Model, Window, model_class, model_for

__all__ = ["Model", "Window", "model_class", "model_for"]

#: Names of earlier versions, kept for one release: ``sandspin.models.advance`` was the 1D advance.
_MOVED = {name: "sandspin.models.diameter" for name in ("advance", "bond_radii", "initial_profile", "site_radii")}


def __getattr__(name):
    if name == "SurfaceModel":
        from . import base

        return base.SurfaceModel
    if name in _MOVED:
        import importlib
        import warnings

        warnings.warn(
            f"sandspin.models.{name} is deprecated: use {_MOVED[name]}.{name}", DeprecationWarning, stacklevel=2
        )
        return getattr(importlib.import_module(_MOVED[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
