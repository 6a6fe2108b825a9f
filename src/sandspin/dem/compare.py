"""A DEM run from end to end: simulate, analyse, set beside the automaton and R_c, draw, summarise."""

import json
import os

from .. import theory
from .._io import atomic_path
from ..materials import Material
from ..params import ExperimentParams
from ..protocols import tilt_then_spin
from ..simulate import json_number
from ..simulate import run as run_automaton
from .analysis import analyse
from .bucket import cost, run_bucket


def automaton_at(run, theta_f, dr_mm=0.3):
    """The automaton in the same bucket, at the same α and ω, with the DEM material's θ_f."""
    params = ExperimentParams(radius_cm=run.radius_cm, dr_mm=dr_mm, material=Material("DEM material", theta_f))
    ds = run_automaton(params, tilt_then_spin(run.alpha, run.rpm))
    r = ds.r.values
    mean = ds.h_end.values[-1]
    half = r >= 0
    # both halves of the diameter folded onto r >= 0, as the DEM profile averages over the azimuth
    h = 0.5 * (mean[half] + mean[::-1][half])
    return {
        "r": r[half],
        "h": h,
        "r_k": float(ds.r_k),
        "R_k": float(ds.R_k),
        "label": f"automaton, θ_f = {theta_f:.1f}°",
    }


def dem_experiment(run, folder, theta_f, theta_f_err=0.0, ranks=1, checkpoint_every=1, progress=False, also=()):
    """Run (or finish) ``run`` in ``folder``, then write the two figures (with their data) and ``summary.json``.

    ``theta_f`` (± ``theta_f_err``) is the DEM material's angle of repose
    (:func:`sandspin.dem.repose.measure_repose`), at which the automaton and
    R_c are evaluated; ``also`` lists more angles to run the automaton at
    (e.g. the bed's failure angle, :func:`sandspin.dem.repose.measure_failure`).
    """
    from ..figures import write_figure
    from ..figures.dem import plot_dem_profile, plot_dem_topview

    snapshots = run_bucket(run, folder, ranks, checkpoint_every, progress)
    result = analyse(snapshots)
    auto = automaton_at(run, theta_f)
    R_c = float(theory.critical_radius(run.alpha, theta_f))
    spread = [float(theory.critical_radius(run.alpha, theta_f + s)) for s in (-theta_f_err, theta_f_err)]
    write_figure(plot_dem_topview(snapshots, result), result, folder, "dem_topview", _table(result))
    write_figure(plot_dem_profile(result, auto), result, folder, "dem_profile", _table(result))
    summary = {
        "alpha": run.alpha,
        "rpm": run.rpm,
        "grains": run.grains,
        "grains_simulated": int(snapshots.sizes["grain"]),
        "theta_f_dem": theta_f,
        "theta_f_dem_err": theta_f_err,
        "R_k_dem": json_number(result.R_k),
        "R_k_dem_err": json_number(result.R_k_err),
        "r_k_dem_cm": json_number(100 * result.r_k),
        "break_R_dem": json_number(result.break_R),
        "R_k_automaton": json_number(auto["R_k"]),
        "R_c": R_c,
        "automaton_at": {
            f"{t:g}": {
                "R_k": json_number(automaton_at(run, t)["R_k"]),
                "R_c": float(theory.critical_radius(run.alpha, t)),
            }
            for t in also
        },
        "R_c_range": [min(spread), max(spread)],
        "free_flight_mean": float(result.free_flight_mean),
        "free_flight_max": int(result.free_flight.max()),
        **{f"cost_{k}": v for k, v in cost(folder, run.grains).items()},
        "folder": os.path.abspath(folder),
    }
    with atomic_path(os.path.join(folder, "summary.json")) as tmp, open(tmp, "w") as f:
        json.dump(summary, f, indent=2)
    return summary


def _table(result):
    return result[["mobile_fraction", "profile"]].to_dataframe().reset_index()
