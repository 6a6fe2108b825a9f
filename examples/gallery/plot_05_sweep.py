"""
A sweep on a local Dask cluster
===============================

:func:`sandspin.sweeps.sweep` runs every point of a grid of parameters on a Dask
``distributed`` cluster and writes the results into a Zarr store as they finish;
run it again after an interruption and only the missing points are computed.
Here three tilts on a one-worker :class:`~distributed.LocalCluster` (threads,
``processes=False``), passed in as a :class:`~distributed.Client`, into a
temporary folder.
"""

import os
import tempfile

import matplotlib.pyplot as plt
import numpy as np
from distributed import Client, LocalCluster

from sandspin import theory
from sandspin.params import RunParams
from sandspin.sweeps import sweep

base = RunParams(dR=0.05, R_max=2, dphi_deg=3)
grid = {"alpha": [40.0, 50.0, 60.0]}
report = {}
with tempfile.TemporaryDirectory() as folder:
    store = os.path.join(folder, "sweep.zarr")
    with (
        LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        ds = sweep(store, grid, base, client=client, report=report)
    again = sweep(store, grid, base, workers=1, processes=False)  # nothing left to compute: read back
    print(report, "| again:", bool((again.R_k == ds.R_k).all()))

print(ds[["R_k", "R_c", "status"]].to_dataframe())

# %%
# The kink against the tilt, with Eq. 7 for comparison.
alpha = np.linspace(34, 65, 200)
fig, ax = plt.subplots(figsize=(6.4, 4.2))
ax.plot(alpha, theory.critical_radius(alpha, base.theta_f), "C3--", label="R_c (Eq. 7)")
ax.plot(ds.alpha, ds.R_k, "o", ms=8, label="R_k (sweep)")
ax.set_xlabel("tilt α (degrees)")
ax.set_ylabel("R = r ω²/g")
ax.legend()
fig.tight_layout()
