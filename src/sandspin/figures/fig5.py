"""Figure 5: half a rotation of the steady profile, for both preparations."""

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from ..params import RunParams
from ..simulate import RUN_ONLY_ATTRS as _RUN_ONLY
from ..simulate import run


def figure5_data(alpha=45.0, params=None):
    """Half a rotation of the steady profile for both preparations at ``alpha``.

    The half rotation starts when the ``R > 0`` end is highest (phase 90°)
    and ends at phase 270°.
    """
    params = (params or RunParams()).replace(alpha=float(alpha))
    parts, kinks = [], {}
    for init in ("tilt", "spin-then-tilt"):
        ds = run(params.replace(init=init))
        half = ds.h.sizes["step"] // 2
        h = np.concatenate([ds.h.values[-1:], ds.h.values[:half]])
        phase = np.concatenate([ds.phase.values[-1:], ds.phase.values[:half]])
        parts.append(
            xr.Dataset(
                {"h": (("step", "R"), h, ds.h.attrs), "phase": ("step", phase, ds.phase.attrs)},
                coords={"R": ds.R, "step": np.arange(h.shape[0])},
            )
        )
        kinks[init] = {k: float(ds[k]) for k in ("R_k", "R_k_left", "R_k_right", "R_c")}
        kinks[init]["rotations"] = int(ds.attrs["rotations"])
        inside = np.abs(ds.R.values) < kinks[init]["R_k"]  # the fluid-like region moves, the solid one not
        kinks[init]["range_inside"] = float(ds.height_range.values[inside].max(initial=0.0))
        kinks[init]["range_outside"] = float(ds.height_range.values[~inside].max(initial=0.0))
    out = xr.concat(parts, dim=xr.DataArray(["tilt", "spin-then-tilt"], dims="init", name="init"))
    for name in ("R_k", "R_k_left", "R_k_right", "rotations", "range_inside", "range_outside"):
        out[name] = ("init", [kinks[i][name] for i in out.init.values])
    out["R_c"] = kinks["tilt"]["R_c"]
    out.attrs = {k: v for k, v in ds.attrs.items() if k not in ("init", *_RUN_ONLY)} | {"alpha": float(alpha)}
    return out


def plot_figure5(ds, lines=6):
    """Profiles during half a rotation: open circles first, filled circles last."""
    fig, axes = plt.subplots(2, 1, figsize=(6.5, 7.5), sharex=True, constrained_layout=True)
    titles = {"tilt": "(a) first tilt, then rotate", "spin-then-tilt": "(b) first rotate vertically, then tilt slowly"}
    for ax, init in zip(axes, ds.init.values, strict=True):
        sub = ds.sel(init=init)
        R, h = sub.R.values, sub.h.values
        last = h.shape[0] - 1
        every = max(1, R.size // 60)
        for k in np.linspace(0, last, lines + 2).round().astype(int)[1:-1]:
            ax.plot(R, h[k], color="0.55", lw=0.7)
        ax.plot(R[::every], h[0, ::every], "o", mfc="white", mec="k", ms=4, label=f"phase {sub.phase.values[0]:.0f}°")
        ax.plot(R[::every], h[last, ::every], "o", color="k", ms=3.5, label=f"phase {sub.phase.values[last]:.0f}°")
        rk = float(sub.R_k)
        for x in (-float(sub.R_k_left), float(sub.R_k_right)):
            ax.axvline(x, color="tab:red", ls="--", lw=0.9)
        for x in (-float(ds.R_c), float(ds.R_c)):
            ax.axvline(x, color="tab:blue", ls=":", lw=0.9)
        _clip_to_interior(ax, R, h)
        _inset_fluid_region(ax, R, h, rk, lines)
        ax.set_title(f"{titles[init]}: kink at |R| = {rk:.2f} (red), $R_c$ = {float(ds.R_c):.2f} (blue)", fontsize=9)
        ax.set_ylabel(r"$h\,\omega^2/g$")
        ax.legend(loc="lower left", fontsize=8, title="half a rotation", title_fontsize=8)
    axes[-1].set_xlabel(r"$R = r\omega^2/g$ (R > 0: upper half at phase 90°)")
    fig.suptitle(
        rf"Fig. 5: $\alpha={float(ds.attrs['alpha']):g}^\circ$, $\theta_f={float(ds.attrs['theta_f']):g}^\circ$"
    )
    return fig


#: The share of the radius that Figure 5 calls the interior: beyond it the grains piled on the wall (the 1D model
#: holds its grains in at the wall, and they pile there) go off the plot's scale and out of its numbers.
INTERIOR = 0.9


def _clip_to_interior(ax, R, h, fraction=INTERIOR):
    """Scale the y axis to ``|R| <= fraction R_max``; grains piled on the walls go off scale."""
    inner = np.abs(R) <= fraction * np.abs(R).max()
    low, high = h[:, inner].min(), h[:, inner].max()
    ax.set_ylim(low - 0.05 * (high - low), high + 0.05 * (high - low))
    if h.max() > high + 0.05 * (high - low):
        ax.text(0.99, 0.02, "grains piled on the wall: off scale", transform=ax.transAxes, ha="right", fontsize=7)


def _inset_fluid_region(ax, R, h, rk, lines):
    """Zoom on the fluid-like region, with an arrow from the first profile to the last."""
    width = max(1.5 * rk, 0.3)
    inset = ax.inset_axes([0.31, 0.45, 0.38, 0.42])
    near = np.abs(R) <= width
    for k in np.linspace(0, h.shape[0] - 1, lines + 2).round().astype(int):
        inset.plot(R[near], h[k, near], color="0.55", lw=0.6)
    inset.plot(R[near], h[0, near], "k-", lw=1.0, label="start")
    inset.plot(R[near], h[-1, near], "k--", lw=1.0, label="after half a rotation")
    change = h[-1] - h[0]
    i = int(np.argmax(np.where(near, np.abs(change), 0.0)))
    inset.annotate("", xy=(R[i], h[-1, i]), xytext=(R[i], h[0, i]), arrowprops={"arrowstyle": "->", "color": "tab:red"})
    for x in (-rk, rk):
        inset.axvline(x, color="tab:red", ls="--", lw=0.8)
    inset.tick_params(labelsize=6)
    inset.legend(fontsize=5, loc="upper center", frameon=False)
    inset.set_title("fluid-like region", fontsize=7)


def figure5_table(ds):
    """Long table: one row per (preparation, step, R)."""
    return ds[["h", "phase"]].to_dataframe().reset_index()
