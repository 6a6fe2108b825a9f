"""What a reproduction measures for the paper's experimental claims, on the model in physical units.

Each function runs the experiment a claim is about and returns plain numbers
(JSON-ready: ``claims.json`` of ``sandspin reproduce``), with the grid spacing
they are to be judged against; :mod:`sandspin.verdicts` judges them, claim by
claim, for the report page and docs/reproduction.md. Radii are in cm.

Examples
--------
>>> from sandspin.params import ExperimentParams
>>> out = materials_ratio(ExperimentParams(dr_mm=1.0, dphi_deg=3.0), alpha=45, rpm=230)
>>> out["ratio"] > 1.0    # the model's silica gel (θ_f = 30°) has the larger kink
True
"""

import json
import math

import numpy as np

from . import grainpaths, protocols, theory
from .kinks import frozen_margin
from .models.outputs import json_number
from .params import ExperimentParams, RunParams, SurfaceExperimentParams, SurfaceParams, omega_squared_over_g
from .simulate import kink_list, kink_outside_container, run

#: The hysteresis experiments at α = 45°: rates in rpm.
OMEGA_LOW, OMEGA_HIGH, OMEGA_FINAL = 150.0, 250.0, 200.0


def border_cm(ds, segment=None):
    """The live border's radius at the end of ``segment``, cm (``None`` if there is none)."""
    borders = [k for k in kink_list(ds, segment) if k["kind"] == "border"]  # one at most
    return borders[0]["r_cm"] if borders else None


def settling(*runs):
    """How long the segments of ``runs`` that wait for a steady kink turned (``Segment.until_steady``): how many
    there are, the fewest and the most rotations one turned, their cap, and how many reached the cap without
    settling (the driver's steady test, :func:`sandspin.drive.is_steady`).

    Examples
    --------
    >>> ds = run(ExperimentParams(), protocols.omega_steps([150, 250], 45))
    >>> out = settling(ds)
    >>> out["segments"], out["not_steady"], out["cap"]
    (2, 0, 60.0)
    """
    turned, caps, unsettled = [], [], 0
    for ds in runs:
        segments = protocols.from_dict(json.loads(ds.attrs["schedule"])).segments
        ends = zip(segments, ds.segment_rotations.values, ds.segment_steady.values, strict=True)
        for segment, rotations, steady in ends:
            if segment.until_steady:
                turned.append(int(rotations))
                caps.append(float(segment.rotations))
                unsettled += not steady
    return {
        "segments": len(turned),
        "rotations": [min(turned), max(turned)] if turned else None,
        "cap": max(caps) if caps else None,
        "not_steady": unsettled,
    }


def single_rate_run(experiment, alpha, rpm):
    """A tilt-then-spin run at one rate, to its steady state."""
    return run(experiment, protocols.tilt_then_spin(alpha, rpm))


def kinks_near(kinks, radius, tol):
    """The kinks of ``kinks`` (:func:`~sandspin.simulate.kink_list`) with a side within ``tol`` of ``radius`` (cm)."""
    return [k for k in kinks if any(abs(r - radius) <= tol for r in (k["r_left_cm"], k["r_right_cm"]) if r)]


def old_kink_tolerance(experiment):
    """How near (cm) a kink after a change must lie to the old border to be the old kink: two grid spacings,
    one for each border's placement on the grid."""
    return 2.0 * experiment.dr_mm / 10.0


def old_kink(experiment, kinks_after, old, new):
    """What became of the kink at the old border ``old`` (cm) once the live border is at ``new`` (cm).

    Returns ``old_kink_survives``: whether a kink of ``kinks_after`` lies within :func:`old_kink_tolerance` of
    the old radius, or ``None`` where the grid cannot tell: a frozen kink is placed only
    :func:`~sandspin.kinks.frozen_margin` from the live border and from the beaker's wall
    (``frozen_range_cm``), and an old border inside the new fluid region is gone whatever the grid. Also the
    kinks found there and the tolerance.
    """
    tol = old_kink_tolerance(experiment)
    margin = frozen_margin(experiment.dr_mm / 10.0)
    near = kinks_near(kinks_after, old, tol) if old is not None else []
    lo = None if new is None else new + margin
    hi = experiment.radius_cm - margin
    if old is None:
        measurable = False
    elif new is None or old < new:  # the fluid region reaches the old border: nothing can be frozen there
        measurable = True
    else:
        measurable = lo <= old <= hi
    return {
        "old_kink_survives": bool(near) if measurable else None,
        "kinks_at_old_radius": near,
        "tolerance_cm": tol,
        "frozen_range_cm": [lo, hi],
    }


def omega_change(experiment=None, rpm_from=OMEGA_LOW, rpm_to=OMEGA_HIGH, alpha=45.0):
    """ω stepped from ``rpm_from`` to ``rpm_to``: the kinks before and after, each rate on its own, and the old
    kink's fate (:func:`old_kink`)."""
    experiment = experiment or ExperimentParams()
    ds = run(experiment, protocols.omega_steps([rpm_from, rpm_to], alpha))
    alone = {"from": single_rate_run(experiment, alpha, rpm_from), "to": single_rate_run(experiment, alpha, rpm_to)}
    before, after = kink_list(ds, 1), kink_list(ds, 2)
    old = border_cm(alone["from"])
    border = border_cm(ds, 2)
    return {
        "rpm_from": rpm_from,
        "rpm_to": rpm_to,
        "alpha": alpha,
        "single_rate_border_cm": {k: border_cm(v) for k, v in alone.items()},
        "kinks_before": before,
        "kinks_after": after,
        "new_border_cm": border,
        "settling": settling(ds, *alone.values()),
    } | old_kink(experiment, after, old, border)


def slope_slack(r, h, w2g, alpha, theta, phases, beta="radial"):
    """How far (degrees) each bond of the profile ``h`` along the diameter ``r`` sits inside the stability band at
    each of ``phases`` (degrees; Eq. 3, :func:`sandspin.theory.stability_band` at ``R = r ω²/g``): the least of
    its angle above the highest lower bound and below the lowest upper bound. Negative: it breaks its band at
    one of the phases, and avalanches.

    Examples
    --------
    >>> r = np.array([1.0, 1.1])   # one bond at R = 1.05, upright: the band is β ± θ_f, tan β = R, at every phase
    >>> h = np.array([0.0, 0.1 * np.tan(np.radians(20.0))])   # a 20° slope, 7.6° above the lower bound
    >>> slack = slope_slack(r, h, 1.0, 0.0, 34.0, np.arange(0.0, 360.0, 6.0))[0]
    >>> bool(np.isclose(slack, 20.0 - (np.degrees(np.arctan(1.05)) - 34.0)))
    True
    """
    r, h = np.asarray(r, dtype=float), np.asarray(h, dtype=float)
    mid = 0.5 * (r[1:] + r[:-1])
    angle = np.degrees(np.arctan(np.diff(h) / np.diff(r)))
    lower, upper = theory.stability_band((mid * w2g)[:, None], np.asarray(phases)[None, :], alpha, theta, beta)
    return np.minimum(angle - lower.max(axis=1), upper.min(axis=1) - angle)


def band_slack(experiment=None, rpm_from=OMEGA_LOW, rpm_to=OMEGA_HIGH, alpha=45.0):
    """The mechanism of an ω change on the diameter: how far the solid region outside the old border sits inside
    the band (:func:`slope_slack` against θ_start's band, at the phases the automaton steps through), before the
    change, at the change (the same surface under the new ω) and once the new rate is steady.

    The solid region is the bonds beyond the old border on both sides, out to Figure 5's interior
    (``fig5.INTERIOR`` of the radius: the grains piled on the wall left out). Returns, for each moment, the least
    and the median slack (degrees) and the share of those bonds that break their band by more than ``1e-9``°
    (rounding).
    """
    from .figures.fig5 import INTERIOR

    experiment = experiment or ExperimentParams()
    first = run(experiment, protocols.tilt_then_spin(alpha, rpm_from))
    changed = run(experiment, protocols.omega_steps([rpm_from, rpm_to], alpha))
    r, phases, old = first.r.values, first.phase.values, border_cm(first)
    start, _ = experiment.angles
    w2g = {rpm: omega_squared_over_g(rpm, experiment.g) for rpm in (rpm_from, rpm_to)}
    moments = {
        "before": (first.h.values[-1], rpm_from),
        "at_change": (first.h.values[-1], rpm_to),
        "after": (changed.h.values[-1], rpm_to),
    }
    mid = np.abs(0.5 * (r[1:] + r[:-1])) * 100.0
    solid = (mid > old) & (mid <= INTERIOR * experiment.radius_cm)
    out = {"rpm_from": rpm_from, "rpm_to": rpm_to, "alpha": alpha, "theta": start, "old_border_cm": old}
    for moment, (h, rpm) in moments.items():
        slack = slope_slack(r, h, w2g[rpm], alpha, start, phases, experiment.beta)[solid]
        out[moment] = {
            "least_deg": float(slack.min()),
            "median_deg": float(np.median(slack)),
            "breaking_share": float(np.mean(slack < -1e-9)),
        }
    return out


def path_independence(experiment=None, rpm_final=OMEGA_FINAL, alpha=45.0, seed=0):
    """The final border after ω raised, lowered and changed at random to ``rpm_final``, and directly."""
    experiment = experiment or ExperimentParams()
    paths = {
        "direct": protocols.tilt_then_spin(alpha, rpm_final),
        "up": protocols.omega_up(OMEGA_LOW, rpm_final, alpha),
        "down": protocols.omega_down(OMEGA_HIGH, rpm_final, alpha),
        "random": protocols.omega_random(seed, rpm_final, alpha),
    }
    runs = {name: run(experiment, schedule) for name, schedule in paths.items()}
    borders = {name: border_cm(ds) for name, ds in runs.items()}
    rates = {name: [p.rpm] + [s.rpm for s in p.segments if s.rpm is not None] for name, p in paths.items()}
    values = [b for b in borders.values() if b is not None]
    return {
        "rpm_final": rpm_final,
        "alpha": alpha,
        "border_cm": borders,
        "rates": rates,
        "spread_cm": max(values) - min(values) if len(values) == len(borders) else None,
        "grid_spacing_cm": experiment.dr_mm / 10.0,
        "settling": settling(*runs.values()),
    }


def alpha_jump(experiment=None, alpha_from=40.0, alpha_to=65.0, rpm=230.0):
    """A steady kink at ``alpha_from``, then α jumps to ``alpha_to`` at fixed ω: the kinks before and after, and
    whether a kink stays at the old border (:func:`old_kink`)."""
    experiment = experiment or ExperimentParams()
    ds = run(experiment, protocols.alpha_jump(alpha_from, alpha_to, rpm))
    alone = single_rate_run(experiment, alpha_to, rpm)
    before, after, border = border_cm(ds, 1), kink_list(ds, 2), border_cm(ds, 2)
    return {
        "alpha_from": alpha_from,
        "alpha_to": alpha_to,
        "rpm": rpm,
        "kinks_before": kink_list(ds, 1),
        "kinks_after": after,
        "border_before_cm": before,
        "border_after_cm": border,
        "single_tilt_border_cm": border_cm(alone),
        "settling": settling(ds, alone),
    } | old_kink(experiment, after, before, border)


def materials_ratio(experiment=None, alpha=45.0, rpm=230.0, material="silica-gel", reference="sand", theta_shift=0.0):
    """``R_k`` of ``material`` over that of ``reference`` at the same α and ω (paper: about 0.8).

    Either may be a name or a :class:`~sandspin.materials.Material`; results are keyed by its name, the
    material first. ``theta_shift`` (degrees) is added to each material's own θ_f (the paper's ± 1°).
    """
    experiment = experiment or ExperimentParams()
    buckets = [experiment.replace(material=m) for m in (material, reference)]
    if theta_shift:
        buckets = [b.replace(theta_f=b.theta_f + theta_shift) for b in buckets]
    runs = {b.material.name: single_rate_run(b, alpha, rpm) for b in buckets}
    radii = {name: border_cm(ds) for name, ds in runs.items()}
    thetas = {b.material.name: b.theta_f for b in buckets}
    material, reference = (b.material.name for b in buckets)
    return {
        "alpha": alpha,
        "rpm": rpm,
        "r_k_cm": radii,
        "theta_f": thetas,
        "ratio": radii[material] / radii[reference],
        "paper_ratio": 0.8,
        "settling": settling(*runs.values()),
    }


def container_independence(experiment=None, radii_cm=(4.0, 5.25, 8.0), small_cm=1.5, alpha=45.0, rpm=200.0):
    """The steady kink in containers of several radii, and in one smaller than the kink."""
    experiment = experiment or ExperimentParams()
    borders, runs = {}, []
    for radius in (*radii_cm, small_cm):
        ds = single_rate_run(experiment.replace(radius_cm=radius), alpha, rpm)
        runs.append(ds)
        borders[radius] = {
            "r_k_cm": None if ds.r_k.isnull() else 100.0 * float(ds.r_k),
            "kink_outside_container": kink_outside_container(ds),
        }
    values = [borders[r]["r_k_cm"] for r in radii_cm]
    return {
        "alpha": alpha,
        "rpm": rpm,
        "by_radius_cm": {str(r): v for r, v in borders.items()},
        "spread_cm": max(values) - min(values) if None not in values else None,
        "grid_spacing_cm": experiment.dr_mm / 10.0,
        "small_radius_cm": small_cm,
        "settling": settling(*runs),
    }


def low_tilt(params=None, alpha=30.0):
    """Both preparations at a tilt below θ_f (paper: α ≤ 30°, a surface that depends on the initial condition and
    does not change with time), in the dimensionless model of ``params`` (default ``RunParams()``).

    Returns, for each preparation, how far any height moved over the last rotation, the rotations, whether the run
    was steady and its live borders (a static surface may keep frozen slope breaks from its preparation); and how
    far apart the two final profiles are (the most, over the diameter, after removing each profile's mean), beside
    one grid spacing's height step ``ΔR·tan θ_f`` and the automaton's own tolerance for a height that holds
    (``slope_tol·ΔR``).
    """
    params = (params or RunParams()).replace(alpha=float(alpha))
    runs = {init: run(params.replace(init=init)) for init in ("tilt", "spin-then-tilt")}
    last = {init: ds.h.values[-1] - ds.h.values[-1].mean() for init, ds in runs.items()}
    return {
        "alpha": float(alpha),
        "theta_f": params.theta_f,
        "height_range": {init: float(ds.height_range.max()) for init, ds in runs.items()},
        "rotations": {init: int(ds.attrs["rotations"]) for init, ds in runs.items()},
        "steady": {init: bool(ds.attrs["steady"]) for init, ds in runs.items()},
        "borders": {init: sum(k["kind"] == "border" for k in kink_list(ds)) for init, ds in runs.items()},
        "profiles_differ": float(np.max(np.abs(last["tilt"] - last["spin-then-tilt"]))),
        "height_step": params.dR * math.tan(math.radians(params.theta_f)),
        "static_tol": params.slope_tol * params.dR,
    }


def _circle(ds, dR):
    return {
        "R_k": float(ds.R_k),
        "centre_cells": math.hypot(float(ds.kink_x0), float(ds.kink_y0)) / dR,
        "residual": float(ds.kink_residual),
        "steady": bool(ds.attrs["steady"]),
        "rotations": int(ds.attrs["rotations"]),
    }


def surface_shapes(
    surface=None, disk_radii=(3.0, 3.5, 4.0, 5.0), square=7.0, box=(3.5, 7.0), off_centre=(4.0, (1.5, 0.0))
):
    """The whole surface's kink in a box spun about a side wall, in a disk spun about a point off its centre, and
    in disks and a square of several sizes.

    The box (``box`` = width along x, length along y) turns about the middle of its wall at ``x = -width/2``
    (paper: a semicircular kink on that wall); the disk of ``off_centre = (radius, (x, y))`` about the point
    ``(x, y)`` from its centre (paper: the axis need not be the container's); the disks of ``disk_radii`` and the
    square of side ``square`` about their centre (paper: the kink does not depend on the container). ``surface``
    sets the rest (default: ``SurfaceParams(dR=0.07)``, the grid of docs/model.md's container study). Radii in
    ``g/ω²``; the kink's centre is measured from the axis. Each run says whether it ended steady.
    """
    surface = surface or SurfaceParams(dR=0.07)
    half = run(surface.replace(box=tuple(box), axis=(-box[0] / 2.0, 0.0)))
    radius, axis = off_centre
    shifted = run(surface.replace(R_max=radius, axis=tuple(axis)))
    containers = {f"disk {r:g}": run(surface.replace(R_max=r)) for r in disk_radii}
    containers[f"square {square:g}"] = run(surface.replace(box=(square, square)))
    radii = {name: float(ds.R_k) for name, ds in containers.items()}
    return {
        "alpha": surface.alpha,
        "dR": surface.dR,
        "half_disc": _circle(half, surface.dR) | {"box": list(box)},
        "off_centre": _circle(shifted, surface.dR) | {"radius": radius, "axis": list(axis)},
        "R_k_by_container": radii,
        "steady_by_container": {name: bool(ds.attrs["steady"]) for name, ds in containers.items()},
        "rotations_by_container": {name: int(ds.attrs["rotations"]) for name, ds in containers.items()},
        "spread_cells": (max(radii.values()) - min(radii.values())) / surface.dR,
    }


#: The whole surface's tracers follow the photo's run (Fig. 1(b)): α = 45° at 230 rpm, for one rotation.
PATHS_ALPHA, PATHS_RPM = 45.0, 230.0


def follow_tracers(experiment=None, alpha=PATHS_ALPHA, rpm=PATHS_RPM, rotations=1, layer=None, every=2, progress=False):
    """The whole surface in the beaker (``experiment``, default ``SurfaceExperimentParams()``) tilted to ``alpha``
    and spun at ``rpm`` to its steady state, then tracers at every ``every``-th cell followed for ``rotations``
    more (:func:`sandspin.models.surface.tracers.follow`; ``layer`` in metres, default ten grain diameters)."""
    from .models.surface.tracers import follow

    experiment = experiment or SurfaceExperimentParams()
    schedule = protocols.tilt_then_spin(alpha, rpm)
    return follow(experiment, schedule, rotations=rotations, layer=layer, every=every, progress=progress)


def grain_paths(path_ds):
    """What the tracers of :func:`follow_tracers` say of the swirl inside the kink (claim 20) and of the paths
    just inside it (claim 29): the kink, the layer, the swirl's mean and rms rates (rad/s, + with the spin)
    inside and outside the kink, and each band's paths (:func:`sandspin.grainpaths.summary`, in grid cells)."""
    a = path_ds.attrs
    bands = {
        band: {k: json_number(v) if k != "grains" else v for k, v in values.items()}
        for band, values in grainpaths.summary(path_ds).items()
    }
    return {
        "alpha": a["alpha"],
        "rpm": a["rpm"],
        "rotations": int(a["rotations"]),
        "r_k_cm": json_number(100 * a["r_k"]),
        "dr_cm": 100 * a["grain_diameter"],
        "layer_mm": 1e3 * a["layer"],
        "swirl_rad_s": {k: json_number(a[f"swirl_{k}"]) for k in ("inside", "outside")},
        "swirl_rms_rad_s": {k: json_number(a[f"swirl_rms_{k}"]) for k in ("inside", "outside")},
        "bands": bands,
    }


#: The α jumps of the paper's hysteresis runs: as printed (up), and the reading consistent with its R_k(α) (down).
ALPHA_JUMPS = {"alpha_jump": (40.0, 65.0), "alpha_jump_down": (65.0, 40.0)}


def all_claims(experiment=None, theta_shift=0.0):
    """Every claim above in the paper's beaker with its default settings (what ``sandspin reproduce`` records),
    on the model of ``experiment`` (``ExperimentParams``: the diameter; ``SurfaceExperimentParams``: the whole
    surface).

    ``theta_shift`` (degrees) is added to every material's θ_f: the claims at the ends of the paper's θ_f ± 1°.
    """
    base = experiment or ExperimentParams()
    experiment = base.replace(theta_f=base.theta_f + theta_shift) if theta_shift else base
    jumps = {name: alpha_jump(experiment, a, b) for name, (a, b) in ALPHA_JUMPS.items()}
    return {
        "theta_f": experiment.theta_f,
        "dr_cm": experiment.dr_mm / 10.0,
        "omega_up": omega_change(experiment, OMEGA_LOW, OMEGA_HIGH),
        "omega_down": omega_change(experiment, OMEGA_HIGH, OMEGA_LOW),
        "path_independence": path_independence(experiment),
        **jumps,
        "silica_gel_vs_sand": materials_ratio(base, theta_shift=theta_shift),
        "container_independence": container_independence(experiment),
    }
