"""A DEM run from end to end: simulate, analyse, set beside the automaton and R_c, draw, summarise."""

import json
import os

import numpy as np
import pandas as pd

from .. import theory
from .._io import atomic_path, read_json, remove_after
from .._validate import ParameterError, check_int, check_number
from ..drive import checkpoint_history
from ..materials import Material
from ..params import ExperimentParams, SurfaceExperimentParams
from ..params.units import STANDARD_GRAVITY as G
from ..protocols import tilt_then_spin
from ..simulate import json_number
from ..simulate import run as run_automaton
from . import paths
from .analysis import analyse, border_history, free_flight, steady
from .bucket import cost, run_bucket
from .params import DEMRun


def _automaton_setup(run, theta_f, dr_mm=0.3, theta_start=None, surface=False):
    """The automaton's parameters and schedule for :func:`automaton_at` (validated, nothing run).

    ``theta_start`` above ``theta_f`` gives the rule two angles (toppling past it, stopping at ``theta_f``);
    ``surface`` the whole surface (2D) instead of the diameter.
    """
    material = Material("DEM material", theta_f, theta_start=theta_start, theta_stop=theta_f)
    kind = SurfaceExperimentParams if surface else ExperimentParams
    params = kind(radius_cm=run.radius_cm, dr_mm=dr_mm, material=material)
    return params, tilt_then_spin(run.alpha, run.rpm)


def kink_of(run, theta_f, theta_start=None):
    """``R_k`` of the diameter's automaton (0.3 mm grid) in the same bucket at the same α and ω, with one angle or
    two (None when the kink is outside the bucket)."""
    return json_number(run_automaton(*_automaton_setup(run, theta_f, 0.3, theta_start)).R_k)


def angle_key(theta_f, theta_start=None):
    """The key ``"θ_start/θ_f"`` under which a summary keeps an automaton's result (``θ_start = θ_f`` with one angle).

    Examples
    --------
    >>> angle_key(34.5), angle_key(34.5, 42.6)
    ('34.5/34.5', '42.6/34.5')
    """
    return f"{theta_f if theta_start is None else theta_start:g}/{theta_f:g}"


#: Where :func:`surface_kink` keeps the whole-surface automata of a run folder.
SURFACE_AUTOMATA = "surface_automata.json"


def surface_kink(run, folder, theta_f, theta_start=None, progress=False):
    """The whole-surface automaton in the bucket of ``run`` (1 mm grid): ``{"R_k", "steady", "rotations", "bucket",
    "R_k_by_rotation"}``, the last its kink after every rotation.

    The slow part of a run's analysis (tens of minutes at 60° and above), so it keeps what it finishes: the drive
    checkpoints into ``folder`` every rotation, so a killed one carries on, and its result is added to
    ``folder/surface_automata.json``, where a later call in the same bucket (α, ω, radius) finds it without running.
    """
    key = angle_key(theta_f, theta_start)
    bucket = _bucket(run)
    path = os.path.join(folder, SURFACE_AUTOMATA)
    done = read_json(path)
    if done.get(key, {}).get("bucket") != bucket:
        params, schedule = _automaton_setup(run, theta_f, 1.0, theta_start, surface=True)
        checkpoint = _surface_checkpoint(folder, key)
        ds = run_automaton(params, schedule, progress=progress, checkpoint=checkpoint, checkpoint_every=1)
        done = read_json(path) | {
            key: {
                "R_k": json_number(ds.R_k),
                "steady": bool(ds.attrs["steady"]),
                "rotations": int(ds.attrs["rotations"]),
                "bucket": bucket,
                "R_k_by_rotation": _by_rotation(ds.R_k_history.values),
            }
        }
        with atomic_path(path) as tmp, open(tmp, "w") as f:
            json.dump(done, f, indent=1)
        remove_after(checkpoint, path)  # the drive's finished state, kept until its result was written
    return done[key]


def _bucket(run):
    """What makes a whole-surface result belong to a run: its bucket (α, ω, radius), not its grains."""
    return [run.alpha, run.rpm, run.radius_cm]


def _surface_checkpoint(folder, key):
    return os.path.join(folder, f"surface_automaton_{key.replace('/', '_')}.ckpt")


def surface_kink_so_far(run, folder, theta_f, theta_start=None):
    """What an unfinished :func:`surface_kink` drive in ``folder`` has found, from its checkpoint (None if none).

    The keys of :func:`surface_kink`, at the last rotation checkpointed (``steady`` False: the drive has not met
    its rule; ``R_k_by_rotation``: every rotation so far), and ``"finished": False``: the result of a drive that
    has to be stopped before its end (docs/validation.md: the two-angle drive at 75°).
    """
    checkpoint = _surface_checkpoint(folder, angle_key(theta_f, theta_start))
    if not os.path.exists(checkpoint):
        return None
    params, schedule = _automaton_setup(run, theta_f, 1.0, theta_start, surface=True)
    history = checkpoint_history(checkpoint, params, schedule)
    return {
        "R_k": json_number(history[-1]),
        "steady": False,
        "rotations": int(history.size),
        "bucket": _bucket(run),
        "finished": False,
        "R_k_by_rotation": _by_rotation(history),
    }


def _by_rotation(history):
    """A drive's kink after each rotation for JSON: to 4 decimals (well below a grid cell), None where it has none."""
    return [json_number(round(v, 4)) for v in np.asarray(history, dtype=float).tolist()]


def automaton_at(run, theta_f, dr_mm=0.3):
    """The automaton in the same bucket, at the same α and ω, with the DEM material's θ_f."""
    ds = run_automaton(*_automaton_setup(run, theta_f, dr_mm))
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


def dem_experiment(
    run, folder, theta_f, theta_f_err=0.0, ranks=1, checkpoint_every=1, progress=False, also=(), surface=True
):
    """Run (or finish) ``run`` in ``folder``, then write the two figures (with their data) and ``summary.json``.

    ``theta_f`` (± ``theta_f_err``) is the DEM material's angle of repose
    (:func:`sandspin.dem.repose.measure_repose`), at which the automaton and
    R_c are evaluated; ``also`` lists more angles to run the automaton at
    (e.g. the bed's failure angle, :func:`sandspin.dem.repose.measure_failure`).
    ``surface=False`` leaves out the whole-surface automata (:func:`surface_kink`,
    the slow part); a later call with it adds them, and those already run are
    not run again.

    Every argument is checked (:func:`check_experiment`) before LAMMPS
    starts: angles are degrees, ``0 < theta_f < 90``, ``theta_f ± theta_f_err``
    too, and every angle of ``also``.
    """
    from ..figures import write_figure
    from ..figures.dem import plot_dem_profile, plot_dem_topview

    theta_f, theta_f_err, also = check_experiment(run, folder, theta_f, theta_f_err, ranks, checkpoint_every, also)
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
        "R_c_phi": float(theory.azimuthal_critical_radius(run.alpha, theta_f)),
        # the two-angle rule with each angle of ``also`` above theta_f as where avalanches start (docs/model.md)
        "R_k_automaton_two_angles": {angle_key(theta_f, t): kink_of(run, theta_f, t) for t in also if t > theta_f},
        **(_surface_automata(run, folder, theta_f, also, progress) if surface else {}),
        "free_flight_mean": float(result.free_flight_mean),
        "free_flight_max": int(result.free_flight.max()),
        **resolution(run, snapshots, result),
        **_history(snapshots),
        **_free_flight(snapshots),
        "profile_r_cm": [round(100 * v, 4) for v in result.r.values.tolist()],
        "profile_cm": [json_number(round(100 * v, 4)) for v in result.profile.values.tolist()],
        "mobile_fraction_last": [json_number(round(v, 4)) for v in result.mobile_fraction.values.tolist()],
        # the second fluid-like criterion: the top layer's inertial number (analysis.inertial_numbers)
        "inertial_threshold": float(result.attrs["inertial_threshold"]),
        "R_k_dem_flow": json_number(result.R_k_flow),
        "r_k_dem_flow_cm": json_number(100 * result.r_k_flow),
        "flowing_fraction_last": [json_number(round(v, 4)) for v in result.flowing_fraction.values.tolist()],
        "inertial_median_last": [json_number(float(f"{v:.3g}")) for v in result.inertial_median.values.tolist()],
        "inertial_median_instant_last": [
            json_number(float(f"{v:.3g}")) for v in result.inertial_median_instant.values.tolist()
        ],
        "surface_speed_sqrt_gd_last": [json_number(round(v, 5)) for v in result.surface_speed.values.tolist()],
        **_paths(snapshots, result, folder),
        **{f"cost_{k}": v for k, v in cost(folder, run.grains).items()},
        "parameters": run.as_attrs(),
        "folder": os.path.abspath(folder),
    }
    with atomic_path(os.path.join(folder, "summary.json")) as tmp, open(tmp, "w") as f:
        json.dump(summary, f, indent=2)
    return summary


def surface_starts(theta_f, also):
    """The θ_start of each whole-surface automaton of a run: None (θ_f alone), then each angle of ``also`` above θ_f.

    Examples
    --------
    >>> surface_starts(34.5, [30.0, 42.6])
    [None, 42.6]
    """
    return [None] + [t for t in also if t > theta_f]


def _surface_automata(run, folder, theta_f, also, progress):
    """The summary's whole-surface automata: at θ_f, and with each angle of ``also`` above it as θ_start."""
    runs = {
        angle_key(theta_f, t): surface_kink(run, folder, theta_f, t, progress) for t in surface_starts(theta_f, also)
    }
    return surface_summary(runs, theta_f)


def surface_summary(runs, theta_f):
    """A summary's keys for the whole-surface automata ``runs`` (:func:`surface_kink` results keyed
    ``"θ_start/θ_f"``, the one-angle drive ``"θ_f/θ_f"`` among them): that one first, then those with two angles.

    Examples
    --------
    >>> runs = {"42.6/34.5": {"R_k": 1.4}, "34.5/34.5": {"R_k": 1.47}}
    >>> s = surface_summary(runs, 34.5)
    >>> s["R_k_surface"], s["R_k_surface_two_angles"], list(s["surface_automata"])
    (1.47, {'42.6/34.5': 1.4}, ['34.5/34.5', '42.6/34.5'])
    """
    one = angle_key(theta_f)
    two = {k: v for k, v in runs.items() if k != one}
    return {
        "R_k_surface": runs[one]["R_k"],
        "R_k_surface_two_angles": {k: v["R_k"] for k, v in two.items()},
        "surface_automata": {one: runs[one]} | two,
    }


def resolution(run, snapshots, result):
    """How well the bucket resolves its kink: grains from the axis to it, the bucket against it, the bed's depth."""
    d = 2.0 * float(snapshots.radius.mean())
    g_over_w2 = G / run.omega**2
    r_k = float(result.r_k)
    last = snapshots.isel(snapshot=slice(-int(run.snapshots_per_rotation), None))
    # the lowest surface top near the axis over the last rotation, above the bottom (z = 0)
    near_axis = np.hypot(last.x, last.y) < 2.0 * d
    tops = (last.z + snapshots.radius).where(near_axis)
    highest_each = np.nan_to_num(tops.max("grain").values, nan=0.0)  # no grain over the axis: the bottom shows
    return {
        "grain_mm": 1e3 * d,
        "radius_cm": run.radius_cm,
        "g_over_omega2_cm": 100 * g_over_w2,
        "R_wall": run.radius_m / g_over_w2,
        "grains_axis_to_kink": json_number(r_k / d) if r_k > 0 else json_number(r_k),
        "bucket_over_kink": json_number(run.radius_m / r_k) if r_k > 0 else None,
        "bed_depth_at_axis_grains": float(highest_each.min()) / d,
    }


def _history(snapshots):
    """The kink after every rotation, and whether the last 4 agree (nothing to say after fewer than 2 rotations)."""
    if snapshots.sizes["snapshot"] < 2 * int(snapshots.attrs["snapshots_per_rotation"]):
        return {"rotation": [], "R_k_by_rotation": [], "mobile_fraction_by_rotation": [], "steady_last_4": False}
    history = border_history(snapshots)
    is_steady, spread = steady(history)
    return {
        "rotation": history.rotation.values.tolist(),
        "R_k_by_rotation": [json_number(round(v, 4)) for v in history.R_k.values.tolist()],
        "mobile_fraction_by_rotation": [
            [json_number(round(v, 4)) for v in row] for row in history.mobile_fraction.values.tolist()
        ],
        "steady_last_4": bool(is_steady),
        "spread_last_4_cm": json_number(100 * spread),
    }


#: A surface grain in the air counts as separated from the surface when it is this many diameters clear of every
#: other grain (docs/validation.md: fixed before the measure was computed above 45°).
SEPARATION_DIAMETERS = 0.5


def _free_flight(snapshots):
    """Free flight of surface grains over the last 4 rotations (those the steadiness test looks at), and rotation by
    rotation: touching nothing, and separated from the surface by :data:`SEPARATION_DIAMETERS`."""
    summary = {"separation_clearance_diameters": SEPARATION_DIAMETERS}
    for name, clear in (("airborne", 0.0), ("separated", SEPARATION_DIAMETERS)):
        flight = free_flight(snapshots, last=4, clearance_diameters=clear)
        summary |= {
            f"{name}_surface_share": json_number(flight["share"]),
            f"{name}_surface_share_err": json_number(flight["share_err"]),
            f"{name}_surface_share_max": json_number(flight["share_max"]),
            f"{name}_wall_band_share": json_number(flight["wall_band_share"]),
            f"{name}_surface_share_by_rotation": [json_number(round(v, 5)) for v in flight["by_rotation"]],
        }
    return summary | {"airborne_snapshots": flight["snapshots"]}


def check_experiment(run, folder, theta_f, theta_f_err=0.0, ranks=1, checkpoint_every=1, also=()):
    """The arguments of :func:`dem_experiment`, checked: ``(theta_f, theta_f_err, also)`` as floats.

    Raises :class:`~sandspin._validate.ParameterError` naming the first bad one; nothing is written.

    Examples
    --------
    >>> check_experiment(DEMRun(), "out", 95)
    Traceback (most recent call last):
    ...
    sandspin._validate.ParameterError: theta_f = 95 is out of range: allowed 0 < theta_f < 90 (degrees)
    """
    if not isinstance(run, DEMRun):
        raise ParameterError(f"run = {run!r} is not allowed: give a DEMRun", "run", run, "a DEMRun")
    try:
        path = os.fspath(folder)
    except TypeError:
        path = None
    if not isinstance(path, str) or not path:
        raise ParameterError(f"folder = {folder!r} is not allowed: give a folder", "folder", folder, "a folder")
    if os.path.exists(path) and not os.path.isdir(path):
        raise ParameterError(
            f"folder = {path!r} is not a folder: give a folder (made if absent)", "folder", path, "a folder"
        )
    theta_f = check_number("theta_f", theta_f, 0.0, 90.0, True, True, "degrees")
    theta_f_err = check_number("theta_f_err", theta_f_err, 0.0, 90.0, high_open=True, unit="degrees")
    largest = min(theta_f, 90.0 - theta_f)
    if not theta_f_err < largest:
        allowed = f"0 <= theta_f_err < {largest:g} (degrees: theta_f ± theta_f_err between 0 and 90)"
        raise ParameterError(
            f"theta_f_err = {theta_f_err!r} is out of range: allowed {allowed}", "theta_f_err", theta_f_err, allowed
        )
    if isinstance(also, str | bytes) or not hasattr(also, "__iter__"):
        allowed = "a list of angles, degrees"
        raise ParameterError(f"also_theta_f = {also!r} is not allowed: give {allowed}", "also_theta_f", also, allowed)
    also = [check_number("also_theta_f", t, 0.0, 90.0, True, True, "degrees") for t in also]
    check_int("ranks", ranks, 1)
    check_int("checkpoint_every", checkpoint_every, 1)
    for t in (theta_f, *also):
        _automaton_setup(run, t)  # the automaton's bucket at each angle
    return theta_f, theta_f_err, also


def _paths(snapshots, result, folder):
    """The summary's keys for the surface grains' paths and the swirl over the last rotation, by band against the
    kink (:mod:`sandspin.dem.paths`), after writing their figure ``dem_paths`` and its data; None for each when the
    run has not one whole rotation of snapshots."""
    from ..figures import write_figure
    from ..figures.paths import plot_paths

    keys = ("paths_last_rotation", "circulation_cm2_s", "swirl_rate_inside_rad_s", "swirl_rate_outside_rad_s")
    if snapshots.sizes["snapshot"] < int(snapshots.attrs["snapshots_per_rotation"]) + 1:
        return dict.fromkeys(keys)
    path_ds = paths.paths(snapshots, float(result.r_k))
    ring_r, gamma = paths.circulation(snapshots)
    path_ds = path_ds.assign_coords(ring_r=("ring_r", ring_r, {"units": "m"})).assign(
        circulation=("ring_r", gamma, {"long_name": "2 pi r <v_phi> of the surface grains", "units": "m2 s-1"})
    )
    found = {band: {k: json_number(v) for k, v in values.items()} for band, values in paths.summary(path_ds).items()}
    table = pd.DataFrame([{"band": band, **values} for band, values in found.items()])
    radius_cm = float(snapshots.attrs["radius_cm"])
    write_figure(plot_paths(path_ds, ring_r, gamma, radius_cm / 100), path_ds, folder, "dem_paths", table)
    inside, outside = paths.swirl_rates(ring_r, gamma, float(result.r_k))
    circulation = [json_number(round(1e4 * v, 5)) for v in gamma.tolist()]
    return dict(zip(keys, (found, circulation, json_number(inside), json_number(outside)), strict=True))


def _table(result):
    fields = [
        "mobile_fraction",
        "flowing_fraction",
        "inertial_median",
        "inertial_median_instant",
        "surface_speed",
        "profile",
    ]
    return result[fields].to_dataframe().reset_index()
