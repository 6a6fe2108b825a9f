"""Models of the surface; one module per model, kernels beside the model they serve."""

from .automaton1d import advance, bond_radii, initial_profile, site_radii

__all__ = ["advance", "bond_radii", "initial_profile", "site_radii"]
