"""Surface models: one interface (:mod:`.base`), two implementations, kernels beside the model they serve.

=====================  ============================================================
module                 holds
=====================  ============================================================
:mod:`.base`           the :class:`~.base.SurfaceModel` protocol and :func:`~.base.model_for`
:mod:`.diameter`       :class:`~.diameter.DiameterModel`: ``h(R)``, the paper's automaton
:mod:`.raster`         :class:`~.raster.RasterModel`: ``h(x, y)``, the whole surface
:mod:`.automaton1d`    the diameter's grid, initial profiles and ``advance`` (``_kernel1d``)
:mod:`.automaton2d`    the container's grid, initial surfaces and ``advance`` (``_kernel2d``)
=====================  ============================================================
"""

from .automaton1d import advance, bond_radii, initial_profile, site_radii
from .base import SurfaceModel, model_for

__all__ = ["SurfaceModel", "model_for", "advance", "bond_radii", "initial_profile", "site_radii"]
