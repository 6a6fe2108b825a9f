"""Figure 2: the kink radius r_k against the rotation rate ω in the paper's beaker.

The paper: ``r_k ∝ ω^(-2+x)`` with ``-0.2 <= x <= 0.1``, so ``R_k = r_k ω²/g``
is roughly constant. The model runs the beaker in physical units at each ω
(tilt, then spin until the kink is steady) and fits the exponent.
"""

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.ticker import FuncFormatter
from scipy import stats

from ..params import ExperimentParams
from ..protocols import STEADY_ROTATIONS_MAX, tilt_then_spin
from ..simulate import RUN_ONLY_ATTRS, run

#: Tilts and rates of Figure 2 (the paper's 0–300 rpm motor; ≥ 100 rpm as in its figure).
FIGURE2_ALPHAS = (45.0, 60.0)
FIGURE2_RPMS = np.arange(100.0, 301.0, 10.0)

#: The whole surface's rates for Figure 2, fewer than the diameter's as each of its runs costs hundreds of the
#: diameter's (the six runs on the 1 mm grid took 87 s on 2 cores, the diameter's 42 took 3.4 s): from the
#: slowest at which both tilts' kinks lie well inside the beaker (4.3 cm at 60°) to near the fastest, 50 rpm apart.
FIGURE2_SURFACE_RPMS = np.array([175.0, 225.0, 275.0])


def fit_exponent(rpm, r_k):
    """Least-squares fit of ``log r_k = c + (-2 + x) log ω``: returns ``(x, standard error of x, c)``.

    Examples
    --------
    >>> w = np.array([100.0, 200.0, 300.0])
    >>> x, err, _ = fit_exponent(w, 3.0 * w ** -1.9)
    >>> round(x, 6), err < 1e-9
    (0.1, True)
    """
    rpm, r_k = np.asarray(rpm, dtype=float), np.asarray(r_k, dtype=float)
    if rpm.size < 3:
        raise ValueError(f"points = {rpm.size} is out of range: the fit needs at least 3 kinks inside the container")
    fit = stats.linregress(np.log(rpm), np.log(r_k))
    return float(fit.slope + 2.0), float(fit.stderr), float(fit.intercept)


def figure2_data(experiment=None, alphas=FIGURE2_ALPHAS, rpms=FIGURE2_RPMS, progress=False, rotations=None):
    """``r_k(ω)`` and ``R_k(ω)`` at each tilt, the exponent fit, and where the kink left the container.

    Each point is a tilt-then-spin run held until the kink is steady (at most
    ``rotations``, default :data:`~sandspin.protocols.STEADY_ROTATIONS_MAX`).

    Examples
    --------
    >>> e = ExperimentParams(dr_mm=1.0, dphi_deg=3.0)
    >>> ds = figure2_data(e, alphas=[45], rpms=[180, 240, 300])
    >>> bool(abs(ds.x.sel(alpha=45)) < 0.1)
    True
    """
    from tqdm.auto import tqdm

    experiment = experiment or ExperimentParams()
    alphas, rpms = np.asarray(alphas, dtype=float), np.asarray(rpms, dtype=float)
    shape = (alphas.size, rpms.size)
    r_k, R_k, steady = np.full(shape, np.nan), np.full(shape, np.nan), np.zeros(shape, dtype=int)
    bar = tqdm(total=r_k.size, desc="Figure 2", unit="run", disable=not progress, leave=False)
    for i, alpha in enumerate(alphas):
        for j, rpm in enumerate(rpms):
            ds = run(experiment, tilt_then_spin(float(alpha), float(rpm), rotations or STEADY_ROTATIONS_MAX))
            r_k[i, j], R_k[i, j], steady[i, j] = float(ds.r_k), float(ds.R_k), ds.attrs["steady"]
            bar.update(1)
    bar.close()
    inside = np.isfinite(r_k) & (r_k > 0)
    fits = [fit_exponent(rpms[inside[i]], r_k[i, inside[i]]) for i in range(alphas.size)]
    out = xr.Dataset(
        {
            "r_k": (("alpha", "rpm"), r_k, {"long_name": "kink radius", "units": "m"}),
            "R_k": (("alpha", "rpm"), R_k, {"long_name": "r_k omega^2/g", "units": "1"}),
            "inside": (("alpha", "rpm"), inside, {"long_name": "kink inside the container"}),
            "steady": (("alpha", "rpm"), steady, {"long_name": "kink steady at the end"}),
            "x": ("alpha", [f[0] for f in fits], {"long_name": "exponent x of r_k ~ omega^(-2+x)", "units": "1"}),
            "x_err": ("alpha", [f[1] for f in fits], {"long_name": "standard error of x", "units": "1"}),
            "log_prefactor": ("alpha", [f[2] for f in fits], {"long_name": "c of log r_k = c + (x-2) log rpm"}),
        },
        coords={
            "alpha": ("alpha", alphas, {"units": "degree", "long_name": "tilt"}),
            "rpm": ("rpm", rpms, {"units": "rpm", "long_name": "rotation rate"}),
        },
        attrs={k: v for k, v in ds.attrs.items() if k not in RUN_ONLY_ATTRS},
    )
    out["R_k_mean"] = ("alpha", [float(np.nanmean(np.where(inside[i], R_k[i], np.nan))) for i in range(alphas.size)])
    out["R_k_spread"] = (
        "alpha",
        [float(np.nanmax(np.abs(R_k[i, inside[i]] / out.R_k_mean.values[i] - 1.0))) for i in range(alphas.size)],
        {"long_name": "largest relative deviation of R_k from its mean", "units": "1"},
    )
    return out


_MARKERS = {45.0: ("o", "k", "k"), 60.0: ("D", "white", "tab:blue")}


def plot_figure2(ds):
    """(a) ``r_k`` against ω on log axes with ``ω⁻²`` lines; (b) ``R_k`` against ω."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10.0, 4.3), constrained_layout=True)
    rpm = ds.rpm.values
    fine = np.linspace(rpm.min(), rpm.max(), 100)
    radius_cm = float(ds.attrs["radius_cm"])
    for i, alpha in enumerate(ds.alpha.values):
        marker, face, edge = _MARKERS.get(float(alpha), ("s", "white", f"C{i}"))
        inside = ds.inside.values[i]
        r_cm = 100.0 * ds.r_k.values[i]
        x, err = float(ds.x.values[i]), float(ds.x_err.values[i])
        label = rf"$\alpha={alpha:g}^\circ$: $x = {x:+.3f} \pm {err:.3f}$"
        ax.plot(rpm[inside], r_cm[inside], marker, mfc=face, mec=edge, color=edge, ls="none", ms=5, label=label)
        mean_R = float(ds.R_k_mean.values[i])
        g = float(ds.attrs["g"])
        ax.plot(fine, 100.0 * mean_R * g / (2 * np.pi * fine / 60.0) ** 2, "-", color=edge, lw=0.8)
        spread = 100.0 * float(ds.R_k_spread.values[i])
        R_label = rf"$\alpha={alpha:g}^\circ$: mean {mean_R:.3f}, all within {spread:.1f} %"
        bx.plot(rpm[inside], ds.R_k.values[i][inside], marker, mfc=face, mec=edge, ls="none", ms=5, label=R_label)
        bx.axhspan(0.9 * mean_R, 1.1 * mean_R, color=edge, alpha=0.08, lw=0)
        outside = ~inside
        if outside.any():  # drawn just below the wall, one row per tilt
            row = radius_cm * (0.97 - 0.05 * i)
            ax.plot(rpm[outside], np.full(outside.sum(), row), "^", mfc="none", mec=edge, ms=5)
    ax.axhline(radius_cm, color="0.5", ls="--", lw=0.8)
    ax.text(
        rpm.max(), radius_cm * 1.03, "container wall; triangles: kink outside it", fontsize=7, color="0.4", ha="right"
    )
    ax.set(xscale="log", yscale="log", xlabel=r"$\omega$ (rpm)", ylabel=r"$r_k$ (cm)")
    ticks = [t for t in (100, 150, 200, 250, 300) if rpm.min() <= t <= rpm.max()] if rpm.size > 6 else rpm
    ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
    ax.set_xticks([], minor=True)
    plain = FuncFormatter(lambda v, _: f"{v:g}")  # a range under a decade gets minor labels such as 4×10⁰
    ax.yaxis.set_major_formatter(plain)
    ax.yaxis.set_minor_formatter(plain)
    ax.set_title(r"(a) $r_k$ with $r_k \propto \omega^{-2}$ lines", fontsize=10)
    ax.legend(fontsize=8, loc="lower left")
    bx.set(
        xlabel=r"$\omega$ (rpm)", ylabel=r"$R_k = r_k\omega^2/g$", ylim=(0, None), xlim=(rpm.min() - 5, rpm.max() + 5)
    )
    bx.set_title(r"(b) $R_k$; shaded: mean $\pm$ 10 %", fontsize=10)
    bx.legend(fontsize=8, loc="lower right")
    model = "the whole surface" if int(ds.attrs["dimensions"]) == 2 else "the diameter"
    fig.suptitle(
        f"Fig. 2 on {model}: {ds.attrs['material']} ($\\theta_f={float(ds.attrs['theta_f']):g}^\\circ$) "
        f"in a beaker of radius {radius_cm:g} cm, grid {float(ds.attrs['dr_mm']):g} mm"
    )
    return fig


def figure2_table(ds):
    return ds[["r_k", "R_k", "inside", "steady"]].to_dataframe().reset_index()
