"""Deprecated (one release): use :mod:`sandspin.measurements`, what a reproduction measures for each claim.

Importing it warns; its names are those of the new module.
"""

import warnings

from .measurements import *  # noqa: F403

warnings.warn("sandspin.claims is deprecated: use sandspin.measurements", DeprecationWarning, stacklevel=2)
