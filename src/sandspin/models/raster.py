"""Deprecated (one release): use :mod:`sandspin.models.surface.model`.

Importing it warns; its names are those of the new modules.
"""

import warnings

from .surface.model import RasterModel, SurfaceWindow  # noqa: F401

warnings.warn(
    "sandspin.models.raster is deprecated: use sandspin.models.surface.model", DeprecationWarning, stacklevel=2
)
