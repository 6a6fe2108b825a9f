"""Figure 1: the whole surface seen from above (as the paper's photograph), a side view, and one rotation animated."""

import os

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LightSource
from matplotlib.patches import FancyArrowPatch, Patch
from PIL import Image

from .._io import atomic_path
from ._write import write_figure


def _relief(ax, ds, h):
    """The surface as shaded relief, the fluid-like region tinted, the container outside grey.

    Blue: fluid-like in every rotation of the kink's window; pale blue: in some of them.
    """
    x, y = ds.x.values, ds.y.values
    extent = (x[0], x[-1], y[0], y[-1])
    filled = np.where(np.isnan(h), np.nanmean(h), h)
    shade = LightSource(azdeg=315, altdeg=35).hillshade(filled, vert_exag=2.0, dx=x[1] - x[0], dy=y[1] - y[0])
    ax.imshow(np.where(np.isnan(h), np.nan, shade), origin="lower", extent=extent, cmap="copper", vmin=0, vmax=1)
    tint = np.where(ds.fluid.values == 1, 1.0, np.nan)
    if "fluid_rotations" in ds:
        # Reached by avalanches in some rotations of the kink's window, not in all: paler.
        tint = np.where((ds.fluid_rotations.values > 0) & np.isnan(tint), 0.35, tint)
    ax.imshow(tint, origin="lower", extent=extent, cmap="Blues", vmin=0, vmax=1.6, alpha=0.45)
    ax.set_facecolor("0.85")
    ax.set_aspect("equal")
    ax.set_xlabel("x  (g/ω²)")
    ax.set_ylabel("y  (g/ω²)")


def _circle(ax, x0, y0, r, **style):
    t = np.linspace(0, 2 * np.pi, 361)
    ax.plot(x0 + r * np.cos(t), y0 + r * np.sin(t), **style)


def top_view(ds, ax=None):
    """The final surface from above: relief, fluid-like region tinted, fitted kink circle, rotation arrow."""
    ax = ax or plt.subplots(figsize=(6.2, 5.6))[1]
    _relief(ax, ds, ds.h.isel(step=-1).values)
    a = ds.attrs
    xlim, ylim = ax.get_xlim(), ax.get_ylim()
    if a["kink"] != "none":
        R_k, residual = float(ds.R_k), float(ds.kink_residual)
        _circle(
            ax,
            float(ds.kink_x0),
            float(ds.kink_y0),
            R_k,
            color="w",
            ls=":",
            lw=2,
            label=f"fitted kink, R_k = {R_k:.2f} (residual {100 * residual:.1f} %)",
        )
    R_c_phi = float(ds.R_c_phi)
    _circle(ax, 0, 0, R_c_phi, color="tab:orange", ls="--", lw=1, label=f"R_c^φ = {R_c_phi:.2f}")
    handles = ax.get_legend_handles_labels()[0]
    if "kink_window" in a:
        blue = plt.get_cmap("Blues")
        handles += [
            Patch(color=blue(1 / 1.6), alpha=0.45, label=f"fluid-like in all of the last {a['kink_window']} rotations"),
            Patch(color=blue(0.35 / 1.6), alpha=0.45, label="… in some of them"),
        ]
    ax.plot(0, 0, "w+", ms=10, mew=2)
    span = min(xlim[1] - xlim[0], ylim[1] - ylim[0])
    cx, cy = xlim[1] - 0.12 * span, ylim[1] - 0.12 * span
    ax.add_patch(
        FancyArrowPatch(
            (cx + 0.07 * span, cy),
            (cx, cy + 0.07 * span),
            connectionstyle="arc3,rad=0.5",
            arrowstyle="-|>",
            mutation_scale=14,
            color="k",
        )
    )
    ax.text(cx + 0.02 * span, cy - 0.04 * span, "ω", ha="center")
    ax.set_xlim(xlim)
    ax.set_ylim(ylim)
    ax.legend(handles=handles, loc="lower left", fontsize=8, framealpha=0.8)
    ax.set_title(f"top view, α = {a['alpha']:g}°, θ_f = {a['theta_f']:g}°, {a['rotations']} rotations")
    return ax


def side_view(ds, ax=None):
    """A schematic side view (Fig. 1a): the tilted bucket, its axis, g, and the surface along y = 0."""
    ax = ax or plt.subplots(figsize=(6.2, 4.2))[1]
    a = ds.attrs
    alpha = np.radians(a["alpha"])
    row = ds.h.isel(step=-1).sel(y=0.0, method="nearest")
    x, h = row.x.values, row.values
    ok = ~np.isnan(h)
    x, h = x[ok], h[ok]
    depth = np.nanmax(h) - np.nanmin(h) + 1.0
    base = np.nanmin(h) - 0.6 * depth
    rot = np.array([[np.cos(alpha), -np.sin(alpha)], [np.sin(alpha), np.cos(alpha)]])  # bucket frame -> lab
    wall = np.array(
        [
            [x[0], base],
            [x[0], np.nanmax(h) + 0.3 * depth],
            [x[-1], np.nanmax(h) + 0.3 * depth],
            [x[-1], base],
            [x[0], base],
        ]
    )
    surface = np.column_stack((x, h))
    sand = np.vstack((surface, [[x[-1], base], [x[0], base]]))
    for pts, style in ((sand, {"color": "burlywood"}),):
        lab = pts @ rot.T
        ax.fill(lab[:, 0], lab[:, 1], **style)
    lab_wall = np.delete(wall, -1, 0) @ rot.T
    ax.plot(lab_wall[[1, 0, 3, 2], 0], lab_wall[[1, 0, 3, 2], 1], "k-", lw=2)
    lab_surface = surface @ rot.T
    ax.plot(lab_surface[:, 0], lab_surface[:, 1], color="saddlebrown", lw=1.5)
    axis = np.array([[0, base - 0.3 * depth], [0, np.nanmax(h) + 0.6 * depth]]) @ rot.T
    ax.plot(axis[:, 0], axis[:, 1], "k-.", lw=1)
    if a["kink"] != "none":
        for sign in (-1, 1):
            k = np.argmin(np.abs(x - sign * float(ds.R_k)))
            ax.plot(*lab_surface[k], "wo", mec="k", ms=6)
    top = axis[1]
    ax.annotate(
        "g",
        xy=(x[-1] * 1.1, base),
        xytext=(x[-1] * 1.1, base + 0.5 * depth),
        ha="center",
        va="bottom",
        arrowprops={"arrowstyle": "-|>", "color": "k"},
    )
    ax.text(top[0], top[1], f"axis (ω), tilted α = {a['alpha']:g}°", va="bottom", ha="right")
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title("side view: surface along y = 0, kink as white dots")
    return ax


def figure1(ds, folder):
    """Write figure1 (top and side views) with its data, and the animation of the last rotation if kept."""
    fig, (top, side) = plt.subplots(1, 2, figsize=(12.5, 5.6), gridspec_kw={"width_ratios": [1, 1.1]})
    top_view(ds, top)
    side_view(ds, side)
    fig.tight_layout()
    final = ds.assign(h=ds.h.isel(step=-1, drop=True))
    table = final[["h", "height_range", "fluid"]].to_dataframe().reset_index().dropna()
    paths = write_figure(fig, ds, folder, "figure1", table)
    if ds.sizes["step"] > 1:
        paths["gif"] = animate(ds, os.path.join(folder, "figure1_rotation.gif"))
    return paths


def animate(ds, path, fps=8):
    """A GIF of the steps ``ds.h`` kept of the last rotation: the surface from above, its profile along y = 0."""
    frames = ds.h.values
    fig, (top, prof) = plt.subplots(1, 2, figsize=(10, 4.4))
    x = ds.x.values
    j0 = int(np.argmin(np.abs(ds.y.values)))
    lo, hi = np.nanmin(frames[:, j0]), np.nanmax(frames[:, j0])

    def draw(f):
        top.clear()
        prof.clear()
        _relief(top, ds, frames[f])
        top.set_title(f"phase {ds.phase.values[f] % 360:.0f}°")
        prof.plot(x, frames[f, j0], color="saddlebrown")
        if ds.attrs["kink"] != "none":
            for sign in (-1, 1):
                prof.axvline(sign * float(ds.R_k), color="k", ls=":", lw=1)
        prof.set_ylim(lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
        prof.set_xlabel("x  (g/ω²)")
        prof.set_ylabel("h along y = 0")
        prof.set_title("profile along y = 0 (kink dotted)")

    images = []
    for f in range(frames.shape[0]):
        draw(f)
        fig.canvas.draw()
        images.append(Image.fromarray(np.asarray(fig.canvas.buffer_rgba())).convert("P", palette=Image.ADAPTIVE))
    plt.close(fig)
    with atomic_path(path) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], duration=1000 // fps, loop=0)
    return path
