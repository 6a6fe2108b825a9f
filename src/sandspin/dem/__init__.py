"""A discrete-element simulation of the tilted spinning bucket on LAMMPS, to check the automaton.

Needs the optional extra ``sandspin[dem]`` (LAMMPS with its GRANULAR package,
from the ``lammps[mpi]`` wheel). Python writes the LAMMPS input, runs the
``lmp`` program (under ``mpiexec`` for several ranks), reads its dumps into
xarray, and analyses them in the bucket's frame.

============  ================================================================
module        what it does
============  ================================================================
params        the DEM material and the experiment, validated
engine        finding and running LAMMPS, with progress
bucket        the experiment: fill, settle, tilt, spin up, rotate; snapshots
repose        the angle of repose of the DEM material (the lifted cylinder)
analysis      surface, mobile region, kink radius and free flight, bucket frame
============  ================================================================
"""

from .params import DEMMaterial, DEMRun

__all__ = ["DEMMaterial", "DEMRun"]
