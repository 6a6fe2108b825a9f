"""Writing a figure with its data: PNG, PDF, NetCDF and CSV, each complete or absent."""

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .._io import atomic_path  # noqa: E402
from ..simulate import save  # noqa: E402


def write_figure(fig, ds, folder, name, table):
    """Write ``name``.png/.pdf (the figure), .nc (``ds``) and .csv (``table``).

    Returns the paths written. Each file is complete or absent; ``folder`` is made if missing.
    """
    os.makedirs(folder, exist_ok=True)
    paths = {ext: os.path.join(folder, f"{name}.{ext}") for ext in ("png", "pdf", "nc", "csv")}
    for ext in ("png", "pdf"):
        with atomic_path(paths[ext]) as tmp:
            fig.savefig(tmp, dpi=150, format=ext)
    plt.close(fig)
    save(ds, paths["nc"])
    with atomic_path(paths["csv"]) as tmp:
        table.to_csv(tmp, index=False)
    return paths
