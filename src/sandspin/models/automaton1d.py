"""Deprecated (one release): use :mod:`sandspin.models.diameter`.

Importing it warns; its names are those of the new modules.
"""

import warnings

from .base import SURFACE_OF_INIT  # noqa: F401
from .diameter.automaton import advance, bond_radii, height_tolerance, initial_profile, site_radii  # noqa: F401

warnings.warn(
    "sandspin.models.automaton1d is deprecated: use sandspin.models.diameter", DeprecationWarning, stacklevel=2
)
