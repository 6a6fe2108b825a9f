"""
Reading a result back with xarray
=================================

:func:`sandspin.simulate.save` writes a run to NetCDF atomically (a failed write
leaves no file). Any NetCDF reader opens it; with :func:`xarray.open_dataset` the
variables keep their ``long_name`` and ``units``, and ``attrs`` hold every
parameter and the schedule, so a file says how it was made.
"""

import json
import os
import tempfile

import matplotlib.pyplot as plt
import xarray as xr

from sandspin.params import ExperimentParams
from sandspin.protocols import tilt_then_spin
from sandspin.simulate import run, save

ds = run(ExperimentParams(dr_mm=1.0, dphi_deg=3.0), tilt_then_spin(alpha=45, rpm=230))

with tempfile.TemporaryDirectory() as folder:
    path = os.path.join(folder, "run.nc")
    save(ds, path)
    with xr.open_dataset(path) as back:
        back = back.load()
print(back)

# %%
# Units of a few variables, and some of the parameters kept in ``attrs``:
for name in ("h", "r", "R", "kink_history", "R_k_history", "r_k", "R_k", "rpm"):
    var = back[name]
    print(f"{name:13s} units = {var.attrs.get('units', '-'):10s} {var.attrs.get('long_name', '')}")
for key in ("length_unit", "radius_cm", "dr_mm", "material", "theta_f", "protocol", "rotations", "sandspin_version"):
    print(f"attrs[{key!r}] = {back.attrs[key]!r}")
print(json.loads(back.attrs["schedule"]))

# %%
# The parameters come back as an :class:`~sandspin.params.ExperimentParams`, the
# same as those of the run (a dimensionless run's with
# :meth:`RunParams.from_attrs <sandspin.params.runs.RunParams.from_attrs>`):
print(ExperimentParams.from_attrs(back.attrs) == ExperimentParams(dr_mm=1.0, dphi_deg=3.0))

# %%
# Plotting from the file: the last profile in cm.
fig, ax = plt.subplots(figsize=(6.4, 3.6))
(back.h.isel(step=-1) * 100).assign_coords(r=back.r * 100).plot(ax=ax, color="saddlebrown")
for side in (-1, 1):
    ax.axvline(side * float(back.r_k) * 100, color="k", ls=":")
ax.set_xlabel("r (cm)")
ax.set_ylabel("h (cm)")
ax.set_title(f"{back.attrs['material']}, {float(back.rpm[-1]):g} rpm, r_k = {100 * float(back.r_k):.2f} cm")
fig.tight_layout()
