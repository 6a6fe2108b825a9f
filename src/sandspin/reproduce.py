"""Every figure and claim this package reproduces, written into one folder.

Examples
--------
>>> import tempfile
>>> from sandspin.params import ExperimentParams, RunParams, SurfaceExperimentParams, SurfaceParams
>>> quick = RunParams(R_max=1.5, dR=0.05, dphi_deg=6.0)
>>> bucket = ExperimentParams(dr_mm=1.5, dphi_deg=6.0)
>>> surface = SurfaceParams(dR=0.25, R_max=2.0, max_rotations=2, dphi_deg=6.0)
>>> beaker = SurfaceExperimentParams(dr_mm=3.5, dphi_deg=12.0, steady_rotations=2)
>>> with tempfile.TemporaryDirectory() as d:
...     result = reproduce(
...         d, quick, bucket, [0, 45], [200, 250, 300], surface=surface, shapes=surface, surface_experiment=beaker,
...         surface_rpms=[200, 225, 250],
...     )
...     names = sorted(result["figures"])
...     page = os.path.basename(result["report"]["path"])
>>> names[:5], len(names), page
(['figure1', 'figure2', 'figure2_surface', 'figure3', 'figure5'], 10, 'index.html')
"""

import json
import logging
import os
import re
import shutil
import time

import numpy as np

from . import figures, measurements, protocols, theory
from ._io import atomic_path, read_json, remove_stale_parts
from ._version import __version__
from .figures import FIGURE2_RPMS, FIGURE2_SURFACE_RPMS, FIGURE3_ALPHAS
from .figures.fig3 import PAIR_GAP_DEG
from .figures.fig5 import INTERIOR
from .params import ExperimentParams, RunParams, SurfaceExperimentParams, SurfaceParams
from .report import build, provenance
from .simulate import kink_list, run, summary

log = logging.getLogger(__name__)

#: Figure 5's numbers given for each preparation.
_FIGURE5_NUMBERS = ("R_k", "range_inside", "range_outside")

#: The hysteresis protocols ``reproduce`` runs, with their defaults.
HYSTERESIS_PROTOCOLS = ("alpha-jump", "omega-up", "omega-down", "omega-random")


def make_figure(
    number,
    folder,
    params=None,
    alphas=FIGURE3_ALPHAS,
    progress=False,
    experiment=None,
    rpms=FIGURE2_RPMS,
    rotations=None,
    surface=None,
    pair=None,
):
    """Compute and write Figure ``number`` (1, 2, 3 or 5); returns its paths and numbers.

    Figure 1 runs the 2D automaton with ``surface`` (default ``SurfaceParams()``); Figure 3 adds the whole
    surface's kink radius at 35…85° as its own series when ``surface`` is given (11 runs of it), the
    closed-form law, and the automaton with the two angles ``pair = (θ_start, θ_stop)`` (default: θ_f + 4°
    and θ_f, unless ``params`` has two angles already).

    Figure 2 runs ``experiment`` (a bucket in physical units, the diameter's or the whole surface's) at ``rpms``,
    each for at most ``rotations``, and is written as ``figure2`` or, for the whole surface, ``figure2_surface``;
    Figures 3 and 5 run the dimensionless ``params`` (Figure 3 at ``alphas``).
    """
    if number == 1:
        from .figures.fig1 import figure1

        surface = surface or SurfaceParams()
        ds = run(surface, frames=24, progress=progress)
        paths = figure1(ds, folder)
        numbers = summary(ds) | {"dR": surface.dR}
    elif number == 2:
        ds = figures.figure2_data(experiment, rpms=rpms, progress=progress, rotations=rotations)
        name = "figure2_surface" if ds.attrs["dimensions"] == 2 else "figure2"
        paths = figures.write_figure(figures.plot_figure2(ds), ds, folder, name, figures.figure2_table(ds))
        numbers = {
            f"{a:g}": {k: float(ds[k].sel(alpha=a)) for k in ("x", "x_err", "R_k_mean", "R_k_spread")}
            for a in ds.alpha.values
        }
    elif number == 3:
        params = params or RunParams()
        if pair is None and not params.two_angles and params.theta_f + PAIR_GAP_DEG < 90.0:
            pair = (params.theta_f + PAIR_GAP_DEG, params.theta_f)
        ds = figures.figure3_data(alphas, params, progress=progress, surface=surface, pair=pair)
        paths = figures.write_figure(figures.plot_figure3(ds), ds, folder, "figure3", figures.figure3_table(ds))
        numbers = {"alpha": ds.alpha.values.tolist(), "R_k": ds.R_k.values.tolist(), "R_c": ds.R_c.values.tolist()}
        numbers["R_k_law"] = ds.R_k_law.values.tolist()
        if "R_k_pair" in ds:
            numbers["pair"] = [ds.attrs["pair_theta_start"], ds.attrs["pair_theta_stop"]]
            numbers["R_k_pair"] = ds.R_k_pair.values.tolist()
        if surface is not None:
            numbers["alpha_surface"] = ds.alpha_surface.values.tolist()
            numbers["R_k_surface"] = ds.R_k_surface.values.tolist()
    elif number == 5:
        ds = figures.figure5_data(params=params)
        paths = figures.write_figure(figures.plot_figure5(ds), ds, folder, "figure5", figures.figure5_table(ds))
        numbers = figure5_numbers(ds)
    else:
        raise ValueError(f"figure = {number!r} is not allowed: choose one of 1, 2, 3, 5")
    return {"paths": paths, "numbers": numbers}


def make_surface_paths(folder, experiment=None, progress=False, **follow):
    """Follow the whole surface's tracers in the beaker (:func:`sandspin.measurements.follow_tracers` with
    ``follow``: ``alpha``, ``rpm``, ``rotations``, ``layer``, ``every``) and write ``surface_paths`` (PNG, PDF,
    NetCDF of the paths and the flux, CSV of each band's paths); returns its paths and numbers
    (:func:`sandspin.measurements.grain_paths`)."""
    import pandas as pd

    from .figures.paths import plot_paths

    experiment = experiment or SurfaceExperimentParams()
    ds = measurements.follow_tracers(experiment, progress=progress, **follow)
    numbers = measurements.grain_paths(ds)
    table = pd.DataFrame([{"band": band, **values} for band, values in numbers["bands"].items()])
    fig = plot_paths(ds, ds.ring.values, ds.circulation.values, experiment.radius_cm / 100, what="surface's tracers")
    paths = figures.write_figure(fig, ds, folder, "surface_paths", table)
    return {"paths": paths, "numbers": numbers}


def make_hysteresis(schedule, folder, experiment=None, progress=False):
    """Run ``schedule`` in ``experiment`` and write ``hysteresis_<name>`` (PNG, PDF, NetCDF, CSV of kinks).

    Returns the paths and, for each segment, its final tilt, rate and kinks.
    """
    ds = run(experiment or ExperimentParams(), schedule, progress=progress)
    name = "hysteresis_" + re.sub(r"[^A-Za-z0-9_-]", "_", schedule.name)
    paths = figures.write_figure(figures.plot_hysteresis(ds), ds, folder, name, figures.hysteresis_table(ds))
    segments = [
        {
            "segment": int(i),
            "alpha": float(ds.segment_alpha.sel(segment=i)),
            "rpm": float(ds.segment_rpm.sel(segment=i)),
            "rotations": int(ds.segment_rotations.sel(segment=i)),
            "steady": bool(ds.segment_steady.sel(segment=i)),
            "kinks": kink_list(ds, int(i)),
        }
        for i in ds.segment.values
    ]
    return {"name": name, "protocol": schedule.as_dict(), "paths": paths, "segments": segments}


def figure5_numbers(ds):
    """The numbers the claim table reads from Figure 5's data (:func:`sandspin.figures.figure5_data`).

    Per preparation: the kink, how far heights move inside and outside it over the last rotation, and how far the
    half rotation's first profile is from its mirror image, ``max |h(R) - h(-R)|``, in the solid region (``|R|``
    beyond the larger kink, within the figure's interior: the grains piled on the wall left out) and inside the
    kink, and the solid region's relief (its highest less its lowest). Then how far the two preparations' solid
    profiles are apart (each about its mean), and one grid spacing's height step ``ΔR·tan θ_f``, which the
    symmetry is judged against.
    """
    per_init = {k: {str(i): float(ds[k].sel(init=i)) for i in ds.init.values} for k in _FIGURE5_NUMBERS}
    R = ds.R.values
    solid = (np.abs(R) > float(ds.R_k.max())) & (np.abs(R) <= INTERIOR * np.abs(R).max())
    first = ds.h.isel(step=0).values  # the half rotation's first profile of each preparation, about its mean
    mirror = np.abs(first - first[:, ::-1])  # R runs from -R_max to R_max in equal steps
    inits = [str(i) for i in ds.init.values]
    inner = [np.abs(R) < float(ds.R_k.sel(init=i)) for i in inits]
    asymmetry = {
        "solid_asymmetry": {i: float(mirror[k, solid].max(initial=0.0)) for k, i in enumerate(inits)},
        "inner_asymmetry": {i: float(mirror[k, inner[k]].max(initial=0.0)) for k, i in enumerate(inits)},
        "solid_relief": {i: float(np.ptp(first[k, solid])) for k, i in enumerate(inits)},
    }
    first = first - first.mean(axis=1, keepdims=True)
    return (
        per_init
        | asymmetry
        | {
            "R_c": float(ds.R_c),
            "solid_profiles_differ": float(np.ptp(first[:, solid], axis=0).max()),
            "height_step": float(ds.attrs["dR"]) * float(np.tan(np.radians(float(ds.attrs["theta_f"])))),
        }
    )


#: The ends of the paper's θ_f = 34 ± 1° at which the table judges its verdicts again, as shifts in degrees.
THETA_F_SHIFTS = (-1.0, 1.0)


def shifted_numbers(shift, params, experiment, alphas):
    """What the claim table reads at θ_f + ``shift`` for the diameter: Figure 3 from the closed-form law (which
    the automaton meets to a grid spacing, docs/physics.md), Figure 5 and the α below 30° run again, and every
    claim in the paper's beaker (:func:`sandspin.measurements.all_claims`)."""
    theta = params.theta_f + shift
    alphas = [float(a) for a in alphas]
    return {
        "theta_f": theta,
        "figure3": {
            "alpha": alphas,
            "R_k": theory.kink_radius(alphas, theta).tolist(),
            "R_c": theory.critical_radius(alphas, theta).tolist(),
            "source": "theory.kink_radius",
        },
        "figure5": figure5_numbers(figures.figure5_data(params=params.replace(theta_f=theta))),
        "low_tilt": measurements.low_tilt(params.replace(theta_f=theta)),
        "claims": measurements.all_claims(experiment, theta_shift=shift),
    }


#: The command that rebuilds each figure of a reproduction on its own.
FIGURE_COMMANDS = {
    "figure1": "sandspin run2d --out DIR",
    "figure2": "sandspin figure 2 --out DIR",
    "figure2_surface": "sandspin figure 2 --model 2d --out DIR",
    "figure3": "sandspin figure 3 --out DIR",
    "figure5": "sandspin figure 5 --out DIR",
    "surface_paths": "sandspin paths --out DIR",
}


def reproduce(
    folder,
    params=None,
    experiment=None,
    alphas=FIGURE3_ALPHAS,
    rpms=FIGURE2_RPMS,
    progress=False,
    surface=None,
    shapes=None,
    report=True,
    surface_experiment=None,
    surface_rpms=FIGURE2_SURFACE_RPMS,
):
    """Write Figures 1, 2, 3, 5, Figure 2 on the whole surface (``figure2_surface``), the hysteresis figures, the
    whole surface's tracers (``surface_paths``), ``claims.json``, ``summary.json`` and ``index.html``.

    ``surface`` drives the 2D run of Figure 1 (default ``SurfaceParams()``) and ``shapes`` the whole
    surface's container claims (:func:`sandspin.measurements.surface_shapes`, default ``SurfaceParams(dR=0.07)``).
    ``surface_experiment`` is the whole surface in the paper's beaker (default ``SurfaceExperimentParams()``
    with ``experiment``'s material, θ_f, radius, δφ and backward rule): it runs the beaker's claims again, at θ_f
    and at θ_f ± 1°, for the table's whole-surface column (``claims.json``'s ``surface`` and
    ``surface_theta_f_range``), and its Figure 2 at ``surface_rpms``.

    ``params`` (dimensionless) drives Figures 3 and 5, ``experiment`` (physical
    units) Figure 2, the hysteresis protocols and the claims of
    :mod:`sandspin.measurements`. ``summary.json`` records every number, the parameters, the machine and the wall
    time of each part; ``index.html`` (:func:`sandspin.report.build`, unless ``report`` is false) shows them.
    A reproduction killed and run again into the same folder continues where it stopped: the parts it had
    finished (each figure, each group of claims) are taken as they are (``summary.json``'s ``resumed``).
    ``progress`` shows a bar over the parts, and each run's own.
    """
    experiment = experiment or ExperimentParams()
    params = params or RunParams()
    surface = surface or SurfaceParams()
    shapes = shapes or SurfaceParams(dR=0.07)
    surface_experiment = surface_experiment or surface_beaker(experiment)
    os.makedirs(folder, exist_ok=True)
    remove_stale_parts(folder)  # of a reproduction killed before in this folder
    result = {"sandspin_version": __version__, "folder": os.path.abspath(folder), "figures": {}}
    result["provenance"] = provenance(
        {
            "params": params,
            "experiment": experiment,
            "surface": surface,
            "shapes": shapes,
            "surface_experiment": surface_experiment,
        },
        alphas=[float(a) for a in alphas],
        rpms=[float(r) for r in rpms],
        surface_rpms=[float(r) for r in surface_rpms],
    )
    wall = result["provenance"]["wall_s"]
    done = _Finished(folder, result["provenance"])
    result["provenance"]["resumed"] = done.resumed
    parts = [(f"figure{n}", make_figure, (n, folder, params, alphas, progress, experiment, rpms)) for n in (1, 2, 3, 5)]
    on_surface = (2, folder, params, alphas, progress, surface_experiment, surface_rpms)
    parts.insert(2, ("figure2_surface", make_figure, on_surface))
    parts += [
        (f"hysteresis_{p}", make_hysteresis, (protocols.ready_made(p), folder, experiment, progress))
        for p in HYSTERESIS_PROTOCOLS
    ]
    parts.append(("surface_paths", make_surface_paths, (folder, surface_experiment, progress)))
    claims = [
        ("claims_beaker", measurements.all_claims, (experiment,)),
        ("claims_low_tilt", measurements.low_tilt, (params,)),
        ("claims_surface_shapes", measurements.surface_shapes, (shapes,)),
        ("claims_theta_f_range", _theta_f_range, (params, experiment, alphas)),
        ("claims_surface", measurements.all_claims, (surface_experiment,)),
        ("claims_surface_theta_f_range", _surface_theta_f_range, (surface_experiment,)),
    ]
    bar = _parts_bar(len(parts) + len(claims), progress)
    for name, make, args in parts:
        # Figure 3 without the whole surface's series: 11 runs of it belong to `sandspin figure 3 --surface-dR`.
        kwargs = {"surface": surface if name == "figure1" else None} if make is make_figure else {}
        made, wall[name] = done.get(name, make, *args, **kwargs)
        command = (
            FIGURE_COMMANDS.get(name) or f"sandspin hysteresis --protocol {name.removeprefix('hysteresis_')} --out DIR"
        )
        result["figures"][name] = made | {"command": command}
        bar.update(1)
    measured = {}
    for name, make, args in claims:
        made, wall[name] = done.get(name, make, *args)
        measured[name.removeprefix("claims_")] = made
        bar.update(1)
    bar.close()
    measured |= measured.pop("beaker")
    result["claims_path"] = _write_json(os.path.join(folder, "claims.json"), measured)
    _write_json(os.path.join(folder, "summary.json"), result)
    done.clear()
    if report:
        result["report"] = build(folder)
    return result


def _theta_f_range(params, experiment, alphas):
    """:func:`shifted_numbers` at each of :data:`THETA_F_SHIFTS`, keyed ``"-1"``, ``"+1"``."""
    return {f"{shift:+g}": shifted_numbers(shift, params, experiment, alphas) for shift in THETA_F_SHIFTS}


def _surface_theta_f_range(surface_experiment):
    """The whole surface's beaker claims at each of :data:`THETA_F_SHIFTS`, keyed as :func:`_theta_f_range`."""
    return {
        f"{shift:+g}": {
            "theta_f": surface_experiment.theta_f + shift,
            "claims": measurements.all_claims(surface_experiment, theta_shift=shift),
        }
        for shift in THETA_F_SHIFTS
    }


def surface_beaker(experiment):
    """The whole surface in ``experiment``'s beaker: its material, θ_f, radius, δφ and backward rule, on the
    whole surface's own grid (``SurfaceExperimentParams().dr_mm``)."""
    same = ("material", "theta_f", "radius_cm", "fill_cm", "dphi_deg", "backward", "theta_start", "theta_stop")
    return SurfaceExperimentParams(**{name: getattr(experiment, name) for name in same})


def _parts_bar(total, enabled):
    from tqdm.auto import tqdm

    return tqdm(total=total, desc="reproduce", unit="part", disable=not enabled, leave=False)


class _Finished:
    """The parts of a reproduction already made in ``folder`` by a run with the same ``provenance``'s inputs.

    Each part, once made, is written to ``folder/.parts/NAME.json`` with what it returned, its wall time and a
    fingerprint of the run (sandspin's version and commit, the parameters, the tilts and rates). A reproduction
    killed and run again into the same folder takes each part whose record matches and whose files are all
    there, and makes the others: it continues where it stopped. The records go once the reproduction is whole.
    """

    def __init__(self, folder, provenance):
        self.folder = os.path.join(folder, ".parts")
        keys = ("sandspin_version", "git_commit", "parameters")
        self.fingerprint = json.loads(json.dumps({k: provenance[k] for k in keys}))
        self.resumed = []
        os.makedirs(self.folder, exist_ok=True)
        remove_stale_parts(self.folder)

    def get(self, name, make, *args, **kwargs):
        """``(what make returned, its wall time)``: from the record of ``name``, or made now and recorded."""
        path = os.path.join(self.folder, f"{name}.json")
        try:
            record = read_json(path)
        except (OSError, ValueError):  # a record damaged from outside: make the part again
            record = {}
        if record.get("fingerprint") == self.fingerprint and _files_there(record["made"]):
            self.resumed.append(name)
            log.info("%s: taken as it was (made in %.1f s)", name, record["wall_s"])
            return record["made"], record["wall_s"]
        start = time.perf_counter()
        made = json.loads(json.dumps(make(*args, **kwargs)))  # as the record will give it back
        seconds = round(time.perf_counter() - start, 2)
        _write_json(path, {"fingerprint": self.fingerprint, "made": made, "wall_s": seconds})
        log.info("%s: made in %.1f s", name, seconds)
        return made, seconds

    def clear(self):
        shutil.rmtree(self.folder, ignore_errors=True)


def _files_there(made):
    """Whether every file a part wrote (its ``paths``, if any) is still there."""
    paths = made.get("paths", {}) if isinstance(made, dict) else {}
    return all(os.path.isfile(p) for p in paths.values())


def _write_json(path, data):
    with atomic_path(path) as tmp, open(tmp, "w") as f:
        json.dump(data, f, indent=2)
    return path
