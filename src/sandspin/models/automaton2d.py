"""Deprecated (one release): use :mod:`sandspin.models.surface.bondclip.rule`.

Importing it warns; its names are those of the new modules.
"""

import warnings

from .surface.bondclip.rule import KernelState, Segments, advance  # noqa: F401
from .surface.grid import DIRECTIONS, Grid, initial_surface  # noqa: F401
from .surface.rules import StepStats, state_for, step_arguments  # noqa: F401

warnings.warn(
    "sandspin.models.automaton2d is deprecated: use sandspin.models.surface.bondclip.rule",
    DeprecationWarning,
    stacklevel=2,
)
