"""The paper's model, one diameter ``h(R)``: the model (:mod:`sandspin.models.diameter.model`), its grid, initial
profiles and ``advance`` (:mod:`sandspin.models.diameter.automaton`), and its kernel."""

from .automaton import advance, bond_radii, height_tolerance, initial_profile, site_radii
from .model import DiameterModel, LineWindow

__all__ = ["DiameterModel", "LineWindow", "advance", "bond_radii", "height_tolerance", "initial_profile", "site_radii"]
