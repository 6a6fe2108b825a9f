"""Every figure this package makes, written into one folder.

Examples
--------
>>> import tempfile
>>> from sandspin.params import RunParams
>>> quick = RunParams(R_max=1.5, dR=0.05, dphi_deg=6.0)
>>> with tempfile.TemporaryDirectory() as d:
...     result = reproduce(d, params=quick, alphas=[0, 45])
...     sorted(result["figures"])
['figure3', 'figure5']
"""

import json
import os

from . import figures
from ._io import atomic_path
from ._version import __version__
from .figures import FIGURE3_ALPHAS


def make_figure(number, folder, params=None, alphas=FIGURE3_ALPHAS, progress=False):
    """Compute and write Figure ``number`` (3 or 5); returns its paths and numbers."""
    if number == 3:
        ds = figures.figure3_data(alphas, params, progress=progress)
        paths = figures.write_figure(figures.plot_figure3(ds), ds, folder, "figure3", figures.figure3_table(ds))
        numbers = {"alpha": ds.alpha.values.tolist(), "R_k": ds.R_k.values.tolist(), "R_c": ds.R_c.values.tolist()}
    elif number == 5:
        ds = figures.figure5_data(params=params)
        paths = figures.write_figure(figures.plot_figure5(ds), ds, folder, "figure5", figures.figure5_table(ds))
        numbers = {str(i): float(ds.R_k.sel(init=i)) for i in ds.init.values}
        numbers = {"R_k": numbers, "R_c": float(ds.R_c)}
    else:
        raise ValueError(f"figure = {number!r} is not allowed: choose one of 3, 5")
    return {"paths": paths, "numbers": numbers}


def reproduce(folder, params=None, alphas=FIGURE3_ALPHAS, progress=False):
    """Write Figures 3 and 5 (PNG, PDF, CSV, NetCDF) and ``summary.json`` into ``folder``."""
    result = {"sandspin_version": __version__, "folder": os.path.abspath(folder), "figures": {}}
    for number in (3, 5):
        result["figures"][f"figure{number}"] = make_figure(number, folder, params, alphas, progress)
    with atomic_path(os.path.join(folder, "summary.json")) as tmp, open(tmp, "w") as f:
        json.dump(result, f, indent=2)
    return result
