"""Pictures of a DEM run: the surface seen from above, and its profile beside the automaton's."""

import math

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.patches import Circle, FancyArrowPatch

from ..dem.analysis import G, surface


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
    """The azimuthally averaged DEM surface and, when given, the automaton's at the DEM's θ_f; below, the shares of
    the surface that are fluid-like (half a diameter a rotation) and that flow (inertial number), and the surface
    grains' speed and the top layer's inertial number against the radius."""
    speeds = "surface_speed" in analysis
    fig, axes = plt.subplots(
        3 if speeds else 2, 1, figsize=(6.5, 9.0 if speeds else 6.5), sharex=True, constrained_layout=True
    )
    ax, bx = axes[:2]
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
    for a in axes:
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
    title = f"Profiles: DEM {kink}" + (f", automaton {automaton['R_k']:.2f} (blue)" if automaton is not None else "")
    if speeds:
        flow = float(analysis.R_k_flow)
        title += "\nflowing by the inertial number: " + (
            "to the wall" if math.isnan(flow) else "no flowing centre" if flow == 0 else f"R = {flow:.2f}"
        )
    ax.set_title(title, fontsize=9)
    bx.plot(r, analysis.mobile_fraction.values, "o-", color="tab:orange", ms=3, label="moved ½ d in a rotation")
    bx.axhline(0.5, color="0.6", lw=0.8)
    bx.set(ylabel="share of the surface", ylim=(-0.02, 1.02))
    if speeds:
        _plot_speeds(axes[2], r, analysis)
        bx.plot(r, analysis.flowing_fraction.values, "s-", color="tab:green", ms=3, label="flowing: I > I_q")
        bx.legend(fontsize=8)
    axes[-1].set_xlabel("distance from the axis (cm)")
    return fig


def _plot_speeds(ax, r, analysis):
    """The surface grains' mean speed relative to the bucket and the top layer's median inertial numbers (of the
    mean flow over a rotation, and at the instant), by ring.

    Zeros (a bed at rest) are left off the logarithmic axis. The dotted line is the speed of half a diameter a
    rotation, the fluid-like rule's; the dashed one the inertial number that ends the quasi-static regime.
    """
    speed = analysis.surface_speed.values
    inertial = analysis.inertial_median.values
    ax.semilogy(r, np.where(speed > 0, speed, np.nan), "o-", color="k", ms=3, label="surface speed / √(g d)")
    ax.semilogy(r, np.where(inertial > 0, inertial, np.nan), "s-", color="tab:green", ms=3, label="I of the mean flow")
    if "inertial_median_instant" in analysis:
        instant = analysis.inertial_median_instant.values
        ax.semilogy(r, np.where(instant > 0, instant, np.nan), "s:", color="tab:green", ms=2, label="I at the instant")
    threshold = float(analysis.attrs.get("inertial_threshold", math.nan))
    if math.isfinite(threshold):
        ax.axhline(threshold, color="tab:green", ls="--", lw=0.8)
    if "rpm" in analysis.attrs and "grain_diameter" in analysis.attrs:
        d = float(analysis.attrs["grain_diameter"])
        half = 0.5 * d * float(analysis.attrs["rpm"]) / 60.0 / math.sqrt(G * d)
        ax.axhline(half, color="k", ls=":", lw=0.8)
    ax.set_ylabel("speed, inertial number")
    ax.legend(fontsize=8)
