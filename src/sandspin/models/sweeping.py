"""Deprecated (one release): use :mod:`sandspin.models.surface.projection.rule`.

Importing it warns; its names are those of the new modules.
"""

import warnings

from .surface.projection.rule import SweepState, advance, graph_of, lines_of, rule_of, stable, violation  # noqa: F401

warnings.warn(
    "sandspin.models.sweeping is deprecated: use sandspin.models.surface.projection.rule",
    DeprecationWarning,
    stacklevel=2,
)
