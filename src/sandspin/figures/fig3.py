"""Figure 3: the kink radius R_k against the tilt α, with the critical radius R_c."""

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from .. import theory
from ..params import RunParams
from ..simulate import RUN_ONLY_ATTRS as _RUN_ONLY
from ..simulate import run
from .palette import OKABE_ITO as C

#: Tilts of Figure 3: every degree the model accepts (0 <= alpha < 90).
FIGURE3_ALPHAS = np.arange(0.0, 90.0, 1.0)


#: Tilts of the whole surface's series (each a 2D run).
SURFACE_ALPHAS = np.arange(35.0, 90.0, 5.0)

#: The two-angle series of Figure 3 by default: avalanches start this much above θ_f and stop at θ_f.
PAIR_GAP_DEG = 4.0


def _automaton_series(alphas, params, progress, desc):
    """The automaton's kink radii at each tilt, and the attributes of the last run."""
    from tqdm.auto import tqdm

    keys = ("R_k", "R_k_left", "R_k_right", "break_R_left", "break_R_right")
    rows = {k: [] for k in (*keys, "rotations", "steady")}
    for alpha in tqdm(alphas, desc=desc, unit="tilt", disable=not progress, leave=False):
        ds = run(params.replace(alpha=float(alpha)))
        for k in keys:
            rows[k].append(float(ds[k]))
        rows["rotations"].append(int(ds.attrs["rotations"]))
        rows["steady"].append(int(ds.attrs["steady"]))
    return rows, ds.attrs


def figure3_data(
    alphas=FIGURE3_ALPHAS, params=None, progress=False, surface=None, surface_alphas=SURFACE_ALPHAS, pair=None
):
    """``R_k(α)`` from the automaton with ``R_c(α)``, ``R_c^φ(α)`` and the closed-form law ``R_k_law(α)``.

    With ``surface`` (:class:`~sandspin.params.SurfaceParams`), the whole surface's kink radius at
    ``surface_alphas`` too: ``R_k_surface`` along ``alpha_surface``. With ``pair = (θ_start, θ_stop)``, the
    automaton again with those two angles: ``R_k_pair``.

    Examples
    --------
    >>> ds = figure3_data([30, 45], RunParams(R_max=2.0, dR=0.02, dphi_deg=3.0))
    >>> ds.R_k.sel(alpha=30).item()
    0.0
    """
    from tqdm.auto import tqdm

    params = params or RunParams()
    alphas = np.asarray(alphas, dtype=float)
    rows, attrs = _automaton_series(alphas, params, progress, "Figure 3")
    out = xr.Dataset(
        {k: ("alpha", np.asarray(v)) for k, v in rows.items()},
        coords={"alpha": ("alpha", alphas, {"units": "degree", "long_name": "tilt"})},
        attrs={k: v for k, v in attrs.items() if k not in _RUN_ONLY},
    )
    out["R_c"] = ("alpha", theory.critical_radius(alphas, params.theta_f), {"long_name": "Eq. 7"})
    out["R_c_phi"] = ("alpha", theory.azimuthal_critical_radius(alphas, params.theta_f))
    law_angle = params.angles[0]
    out["R_k_law"] = (
        "alpha",
        theory.kink_radius(alphas, law_angle),
        {"long_name": f"closed-form kink radius (theory.kink_radius) at theta = {law_angle:g}"},
    )
    if pair is not None:
        start, stop = pair
        two, _ = _automaton_series(
            alphas, params.replace(theta_start=start, theta_stop=stop), progress, "Figure 3, pair"
        )
        out["R_k_pair"] = (
            "alpha",
            np.asarray(two["R_k"]),
            {"long_name": f"kink radius, two angles theta_start = {start:g}, theta_stop = {stop:g}"},
        )
        out.attrs["pair_theta_start"], out.attrs["pair_theta_stop"] = float(start), float(stop)
    for k in ("R_k", "R_k_left", "R_k_right", "R_c", "R_c_phi", "break_R_left", "break_R_right", "R_k_law", "R_k_pair"):
        if k in out:
            out[k].attrs["units"] = "1"  # r ω²/g
    if surface is not None:
        radii = [
            float(run(surface.replace(alpha=float(a))).R_k)
            for a in tqdm(surface_alphas, desc="Figure 3, 2D", unit="tilt", disable=not progress, leave=False)
        ]
        out = with_surface_series(out, surface_alphas, radii, surface)
    return out


def with_surface_series(ds, alphas, radii, surface):
    """``ds`` with the whole surface's kink radii ``radii`` at ``alphas`` (runs of ``surface``) as a series."""
    ds = ds.copy()
    ds.coords["alpha_surface"] = ("alpha_surface", np.asarray(alphas, dtype=float), {"units": "degree"})
    ds["R_k_surface"] = (
        "alpha_surface",
        np.asarray(radii, dtype=float),
        {
            "units": "1",
            "long_name": f"whole-surface kink radius ({surface.rule} rule, dR = {surface.dR:g}, "
            f"{surface.max_rotations} rotations)",
        },
    )
    return ds


def plot_figure3(ds):
    """R_k from the automaton (circles) against R_c of Eq. 7 (line)."""
    fig, ax = plt.subplots(figsize=(6.0, 4.5), constrained_layout=True)
    fine = np.linspace(0.0, 89.99, 1000)
    theta_f = float(ds.attrs["theta_f"])
    ax.plot(fine, theory.critical_radius(fine, theta_f), "k-", lw=1.5, label=r"$R_c$ (Eq. 7)")
    ax.plot(fine, theory.azimuthal_critical_radius(fine, theta_f), "k:", lw=1.0, label=r"$R_c^{\phi}$ (azimuthal)")
    ax.plot(ds.alpha, ds.R_k, "o-", ms=3.5, mfc="white", color=C["blue"], lw=0.8, label=r"$R_k$ automaton (diameter)")
    if "R_k_law" in ds:
        law = float(ds.attrs.get("start_angle", theta_f))
        ax.plot(fine, theory.kink_radius(fine, law), "--", color=C["bluish green"], lw=1.4, label=r"$R_k$ closed form")
    if "R_k_pair" in ds:
        start, stop = ds.attrs["pair_theta_start"], ds.attrs["pair_theta_stop"]
        ax.plot(
            ds.alpha,
            ds.R_k_pair,
            "^-.",
            ms=3.5,
            color=C["orange"],
            lw=0.8,
            label=rf"$R_k$ automaton, two angles ${start:g}^\circ/{stop:g}^\circ$",
        )
    if "R_k_surface" in ds:
        ax.plot(
            ds.alpha_surface,
            ds.R_k_surface,
            "s",
            ls=(0, (1, 1)),
            ms=4.5,
            color=C["vermillion"],
            lw=1.0,
            label=r"$R_k$ whole surface (2D)",
        )
    ax.axvline(theta_f, color="0.6", lw=0.8, ls="--")
    ax.text(theta_f + 0.8, 0.05, r"$\alpha=\theta_f$", color="0.4", fontsize=8)
    ax.set(xlim=(0, 90), ylim=(0, None), xlabel=r"tilt $\alpha$ (degrees)", ylabel=r"$R = r\omega^2/g$")
    ax.set_title(rf"Fig. 3: kink radius and critical radius, $\theta_f={theta_f:g}^\circ$", fontsize=10)
    ax.legend(loc="upper left", fontsize=8)
    return fig


def figure3_table(ds):
    """The 1D series as a table, one row per tilt (the whole surface's series is in the NetCDF file)."""
    return ds.drop_dims("alpha_surface", errors="ignore").to_dataframe().reset_index()
