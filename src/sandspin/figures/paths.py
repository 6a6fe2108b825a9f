"""Grains' paths seen from above in the bucket's frame, with the swirl's circulation: the particle bucket's surface
grains (:mod:`sandspin.dem.paths`) and the whole surface's tracers (:mod:`sandspin.models.surface.tracers`) alike."""

import math

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle

BAND_COLOURS = {"inside": "tab:blue", "just inside": "tab:red", "outside": "0.45"}


def plot_paths(path_ds, r, gamma, radius, most=60, what="surface grains", physical=True):
    """Top view of the paths ``x``, ``y`` (time, grain) of ``path_ds`` (:func:`sandspin.grainpaths.path_dataset`),
    by band, with the kink and the wall at ``radius``; beside it the circulation ``Γ(r)`` (rings ``r``). ``what``
    names the grains in the titles.

    At most ``most`` paths a band are drawn, spread over the radius. ``physical``: lengths in metres and ``Γ`` in
    m²/s, drawn in cm and cm²/s; else in ``g/ω²`` and ``(g/ω²)² ω`` as they are. ``radius`` is in the data's unit.
    """
    scale, length, rate = (100.0, "cm", "cm²/s") if physical else (1.0, "g/ω²", "(g/ω²)² ω")
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.0, 5.2), constrained_layout=True, width_ratios=(1.1, 1.0))
    x, y = scale * path_ds.x.values, scale * path_ds.y.values
    r0 = np.hypot(x[0], y[0])
    for band, colour in BAND_COLOURS.items():
        pick = np.flatnonzero(path_ds.band.values == band)
        pick = pick[np.argsort(r0[pick])][:: max(1, pick.size // most)]
        for i, g in enumerate(pick):
            label = f"{band} ({(path_ds.band.values == band).sum()} grains)" if i == 0 else None
            ax.plot(x[:, g], y[:, g], "-", color=colour, lw=0.9, label=label)
            ax.plot(x[-1, g], y[-1, g], ".", color=colour, ms=3)
    wall = scale * radius
    ax.add_patch(Circle((0, 0), wall, fill=False, color="0.3", lw=1.2))
    r_k = scale * float(path_ds.attrs["r_k"])
    kink = math.isfinite(r_k) and r_k > 0
    if kink:
        ax.add_patch(Circle((0, 0), r_k, fill=False, color="tab:red", ls=":", lw=1.5))
    ax.set(
        aspect="equal",
        xlabel=f"x in the bucket ({length})",
        ylabel=f"y in the bucket ({length})",
        xlim=(-1.05 * wall, 1.05 * wall),
        ylim=(-1.05 * wall, 1.05 * wall),
        title=f"paths of the {what} over {path_ds.attrs['rotations']} rotation(s) in the bucket's frame (dot: end)",
    )
    ax.title.set_fontsize(9)
    ax.legend(fontsize=8, loc="lower left")
    bx.axhline(0.0, color="0.6", lw=0.8)
    bx.plot(scale * np.asarray(r), scale**2 * np.asarray(gamma), "o-", color="k", ms=3)
    if kink:
        bx.axvline(r_k, color="tab:red", ls=":", lw=1.5)
    bx.set(
        xlabel=f"distance from the axis ({length})",
        ylabel=f"circulation Γ = 2π r ⟨v_φ⟩ ({rate}, + with the spin)",
        title=f"the swirl: circulation of the {what} relative to the bucket",
    )
    bx.title.set_fontsize(9)
    return fig
