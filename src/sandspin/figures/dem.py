"""Pictures of a DEM run: the surface seen from above, and its profile beside the automaton's."""

import math

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.patches import Circle, FancyArrowPatch

from ..dem.analysis import surface


def plot_dem_topview(snapshots, analysis, snapshot=-1):
    """Surface grains of one snapshot in the bucket's frame, coloured by speed relative to the bucket."""
    index = snapshots.sizes["snapshot"] + snapshot if snapshot < 0 else snapshot
    surf = surface(snapshots, index, int(analysis.attrs["n_az"]))
    fig, ax = plt.subplots(figsize=(6.2, 5.4), constrained_layout=True)
    speed = np.clip(surf["speed"], 1e-4, None)
    dots = ax.scatter(
        100 * surf["x"], 100 * surf["y"], c=speed, s=9, cmap="viridis", norm=LogNorm(1e-3, max(1.0, speed.max()))
    )
    fig.colorbar(dots, ax=ax, label="speed relative to the bucket (m/s)")
    radius_cm = float(snapshots.attrs["radius_cm"])
    ax.add_patch(Circle((0, 0), radius_cm, fill=False, color="0.3", lw=1.2))
    r_k = float(analysis.r_k)
    if math.isfinite(r_k) and r_k > 0:
        ax.add_patch(Circle((0, 0), 100 * r_k, fill=False, color="tab:red", ls=":", lw=2.0))
        ax.text(
            0, -100 * r_k - 0.3, f"kink r_k = {100 * r_k:.2f} cm", color="tab:red", ha="center", va="top", fontsize=8
        )
    arrow = FancyArrowPatch(
        (0.85 * radius_cm, 0.55 * radius_cm),
        (0.55 * radius_cm, 0.85 * radius_cm),
        connectionstyle="arc3,rad=0.25",
        arrowstyle="->",
        mutation_scale=15,
        color="k",
    )
    ax.add_patch(arrow)
    ax.text(0.9 * radius_cm, 0.9 * radius_cm, "rotation", fontsize=8, ha="center")
    ax.set(aspect="equal", xlabel="x in the bucket (cm)", ylabel="y in the bucket (cm)")
    ax.set_xlim(-1.1 * radius_cm, 1.1 * radius_cm)
    ax.set_ylim(-1.1 * radius_cm, 1.1 * radius_cm)
    ax.set_title(
        f"DEM top view: α = {float(snapshots.attrs['alpha']):g}°, {float(snapshots.attrs['rpm']):g} rpm, "
        f"{snapshots.sizes['grain']} grains (surface grains shown)",
        fontsize=9,
    )
    return fig


def plot_dem_profile(analysis, automaton=None):
    """The azimuthally averaged DEM surface and, when given, the automaton's at the DEM's θ_f."""
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(6.5, 6.5), sharex=True, constrained_layout=True)
    r = 100 * analysis.r.values
    profile = 100 * analysis.profile.values
    ok = np.isfinite(profile)
    dem = profile[ok] - np.nanmean(profile)
    ax.plot(r[ok], dem, "o-", color="k", ms=3, label="DEM (grains)")
    if automaton is not None:
        ax.plot(
            100 * automaton["r"],
            100 * (automaton["h"] - automaton["h"].mean()),
            "-",
            color="tab:blue",
            label=automaton["label"],
        )
        if math.isfinite(automaton["r_k"]):
            ax.axvline(100 * automaton["r_k"], color="tab:blue", ls="--", lw=1)
        # the automaton's column at the wall can rise tens of times higher than the grains: keep the grains readable
        h = 100 * (automaton["h"] - automaton["h"].mean())
        span = dem.max() - dem.min()
        top = dem.max() + span
        if h.max() > top:
            ax.set_ylim(min(dem.min(), h.min()) - 0.1 * span, top)
            ax.annotate(
                f"automaton off scale at the wall: {h.max():.0f} cm",
                (0.3, 0.93),
                xycoords="axes fraction",
                fontsize=8,
                color="tab:blue",
            )
    for a in (ax, bx):
        if math.isfinite(float(analysis.r_k)):
            a.axvspan(
                100 * (float(analysis.r_k) - float(analysis.r_k_err)),
                100 * (float(analysis.r_k) + float(analysis.r_k_err)),
                color="tab:red",
                alpha=0.15,
            )
            a.axvline(100 * float(analysis.r_k), color="tab:red", ls=":", lw=1.5)
    ax.set_ylabel("height − its mean (cm)")
    ax.legend(fontsize=8)
    R_k = float(analysis.R_k)
    if math.isnan(R_k):
        kink = "no kink: fluid-like to the wall"
    elif R_k == 0:
        kink = "no fluid-like centre"
    else:
        kink = f"kink R_k = {R_k:.2f} ± {float(analysis.R_k_err):.2f} (red)"
    ax.set_title(
        f"Profiles: DEM {kink}" + (f", automaton {automaton['R_k']:.2f} (blue)" if automaton is not None else ""),
        fontsize=9,
    )
    bx.plot(r, analysis.mobile_fraction.values, "o-", color="tab:orange", ms=3)
    bx.axhline(0.5, color="0.6", lw=0.8)
    bx.set(xlabel="distance from the axis (cm)", ylabel="mobile share of surface grains", ylim=(-0.02, 1.02))
    return fig
