"""Hysteresis figures: the profile at the end of each segment of a protocol, with every kink marked."""

import matplotlib.pyplot as plt
import numpy as np

from ..simulate import concentric, is_physical

_KIND_STYLE = {"border": {"color": "tab:red", "ls": "--"}, "frozen": {"color": "tab:blue", "ls": ":"}}


def plot_hysteresis(ds):
    """One panel per segment end (before and after each change), then the kink radius per rotation.

    Works for physical runs (centimetres) and dimensionless ones (``g/ω²``),
    along the diameter (1D) or along the cut y = 0 of the whole surface (2D).
    """
    physical = is_physical(ds)
    scale, unit = (100.0, "cm") if physical else (1.0, r"$g/\omega^2$")
    x, h_end, fluid_end = _profiles(ds)
    x = x * scale
    segments = ds.sizes["segment"]
    fig, axes = plt.subplots(
        segments + 1,
        1,
        figsize=(7.0, 2.2 * segments + 2.4),
        constrained_layout=True,
        height_ratios=[1] * segments + [1.1],
    )
    for index, ax in enumerate(axes[:-1], start=1):
        h = h_end[index - 1] * scale
        fluid = fluid_end[index - 1]
        ax.plot(x, h, color="k", lw=1.0)
        ax.plot(x[fluid], h[fluid], ".", color="tab:orange", ms=1.5, label="fluid-like")
        if index > 1:  # where the border was before this segment's change
            for c in concentric(ds, index - 1):
                if c["kind"] == "border":
                    for side in (-1, 1):
                        ax.axvline(side * c["radius"] * scale, color="0.6", lw=2.5, alpha=0.4)
        for c in concentric(ds, index):
            style = _KIND_STYLE[c["kind"]]
            for side, radius in ((-1, c["radius_left"]), (1, c["radius_right"])):
                if radius is not None:
                    ax.axvline(side * radius * scale, lw=1.0, **style)
            ax.text(
                (c["radius_right"] if c["radius_right"] is not None else -c["radius_left"]) * scale,
                1.0,
                f" {c['kind']} {c['radius'] * scale:.2f}",
                transform=ax.get_xaxis_transform(),
                fontsize=6,
                va="top",
                color=style["color"],
                rotation=90,
            )
        ax.set_ylabel(f"h ({unit})")
        ax.set_title(_segment_title(ds, index), fontsize=8, loc="left")
        inner = (np.abs(x) <= 0.9 * np.nanmax(np.abs(x))) & np.isfinite(h)
        low, high = h[inner].min(), h[inner].max()
        ax.set_ylim(low - 0.08 * (high - low), high + 0.15 * (high - low))
    axes[0].legend(fontsize=6, loc="lower left")
    axes[-2].set_xlabel(f"signed distance from the axis ({unit})")
    ax = axes[-1]
    history = ds.kink_history.values * scale
    rotation = ds.rotation.values
    ax.plot(rotation, history, "o-", ms=3, color="tab:red", lw=0.8)
    for boundary in np.nonzero(np.diff(ds.rotation_segment.values))[0]:
        ax.axvline(rotation[boundary] + 0.5, color="0.6", lw=0.8)
    ax.set(xlabel="rotation", ylabel=f"border radius ({unit})")
    if physical:
        twin = ax.twinx()
        twin.step(rotation, ds.rotation_rpm.values, where="mid", color="0.4", lw=0.8)
        twin.set_ylabel("rpm", color="0.4")
    fig.suptitle(
        f"{ds.attrs['protocol']}: kinks after each segment (red dashed: live border, blue dotted: frozen break,\n"
        "grey band: the border before the segment's change)",
        fontsize=9,
    )
    return fig


def _profiles(ds):
    """``(x, h_end, fluid_end)`` along the diameter, or along the row y = 0 of the whole surface (inside only)."""
    from ..models.base import model_class

    return model_class(ds).end_profiles(ds)


def _segment_title(ds, index):
    text = f"end of segment {index}: α = {float(ds.segment_alpha.values[index - 1]):g}°"
    if "segment_rpm" in ds:
        text += f", ω = {float(ds.segment_rpm.values[index - 1]):g} rpm"
    return text + f", {int(ds.segment_rotations.values[index - 1])} rotations"


def hysteresis_table(ds):
    """One row per kink: the segment it was seen after, its radius, side, kind and angle change."""
    names = ["kink_segment", "kink_radius", "kink_R", "kink_side", "kink_kind", "kink_jump"]
    return ds[names].to_dataframe().reset_index(drop=True)
