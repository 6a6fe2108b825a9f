"""Drive the 1D automaton through a schedule into an xarray Dataset.

One driver for both kinds of run: a dimensionless :class:`RunParams` run
(lengths in ``g/ω²``) and a physical :class:`ExperimentParams` run (metres,
ω in rpm from the schedule). The kernel sees lengths and the current ``ω²/g``
either way.

Examples
--------
>>> from sandspin.params import RunParams
>>> ds = run(RunParams(alpha=45, R_max=2.0, dR=0.02, dphi_deg=3.0))
>>> sorted(ds.h.dims)
['R', 'step']
>>> bool(ds.R_k > ds.R_c)
True
>>> from sandspin.params import ExperimentParams
>>> from sandspin.protocols import tilt_then_spin
>>> ds = run(ExperimentParams(dr_mm=1.0, dphi_deg=3.0), tilt_then_spin(alpha=45, rpm=230))
>>> round(float(ds.r_k) * 100, 2), round(float(ds.R_k), 2)
(1.75, 1.03)
"""

import json
import math

import numpy as np
import xarray as xr

from . import kinks, protocols, theory
from ._io import atomic_path
from ._version import __version__
from .drive import drive, is_steady
from .models import site_radii
from .params import ExperimentParams, RunParams

MODEL = "1D cellular automaton of Yoon, Eom, Lee and Yu, PRL 82, 4639 (1999)"
#: Attributes that describe one run, not the model: figures that combine runs drop them.
RUN_ONLY_ATTRS = ("alpha", "protocol", "schedule", "rotations", "total_rotations", "steady")
CONVENTIONS = "phase 90 deg puts the R > 0 end highest; R < 0 is azimuth phase + 180 deg"


def run(params=None, schedule=None, progress=False, checkpoint=None, checkpoint_every=10, **changes):
    """Run the automaton through a schedule.

    Parameters
    ----------
    params : RunParams or ExperimentParams, optional
        The bucket and the model; keyword ``changes`` are applied on top
        (``run(alpha=60)``). Default: ``RunParams()``.
    schedule : Schedule, optional
        What the bucket does (:mod:`sandspin.protocols`). Required for an
        :class:`ExperimentParams` run (and must set ``rpm``); for a
        :class:`RunParams` run it defaults to the preparation ``init`` followed
        by rotations until the kink stops moving, and must be dimensionless.
    progress : bool
        Show a progress bar over rotations.
    checkpoint : str or path, optional
        Write the run's state to this file every ``checkpoint_every``
        rotations; a run that finds the file carries on from it, to the same
        result as an uninterrupted run (:mod:`sandspin.drive`). Removed at the end.

    Returns
    -------
    xarray.Dataset
        The last rotation ``h(step, R)`` (physical: ``h(step, r)`` in metres with
        ``R = r ω²/g`` at the final ω as a coordinate); the fluid/solid map; the
        kink radii; every kink found at the end of each segment; ``R_c`` and
        ``R_c_phi`` at the final tilt; every parameter and the schedule in ``attrs``.
    """
    params = params or RunParams()
    if changes:
        params = params.replace(**changes)
    physical = isinstance(params, ExperimentParams)
    if schedule is None:
        if physical:
            raise ValueError("schedule is missing: a physical run needs a schedule with an rpm")
        schedule = protocols.for_params(params)
    if physical != schedule.physical:
        need = "a schedule that sets rpm" if physical else "a schedule without rpm (lengths in g/omega^2)"
        raise ValueError(
            f"schedule rpm = {schedule.rpm!r} is not allowed: a run of {type(params).__name__} needs {need}"
        )
    if isinstance(checkpoint_every, bool) or not isinstance(checkpoint_every, int) or checkpoint_every < 1:
        raise ValueError(f"checkpoint_every = {checkpoint_every!r} is out of range: allowed integer >= 1")
    trace = drive(params, schedule, progress, checkpoint, checkpoint_every)
    return _dataset(params, schedule, trace)


def _dataset(params, schedule, trace):
    physical = schedule.physical
    r = site_radii(params)
    last = trace.ends[-1]
    final_w2g = protocols.omega_squared_over_g(last.rpm[-1], params.g) if physical else 1.0
    space = "r" if physical else "R"
    unit = "m" if physical else "g/omega^2"
    length = {"units": unit}
    scalar = lambda value, **attrs: xr.DataArray(value, attrs=attrs)  # noqa: E731

    fluid = kinks.fluid_map(last.h, params.fluid_threshold)
    left, right = kinks.border_radii(r, fluid)
    mean_profile = last.h.mean(axis=0)
    brk_left, brk_right = kinks.slope_breaks(r, mean_profile)
    alpha_final = float(last.alpha[-1])
    to_R = final_w2g  # lengths of the final state to R = r ω²/g
    data = {
        "h": (("step", space), last.h, {"long_name": "surface height", **length}),
        "phase": ("step", np.degrees(last.phase) % 360.0, {"long_name": "phase omega t", "units": "degree"}),
        "alpha": ("step", last.alpha, {"long_name": "tilt of the rotation axis", "units": "degree"}),
        "h_initial": (space, trace.h_initial, {"long_name": "surface before spinning", **length}),
        "height_range": (space, kinks.height_range(last.h), {"long_name": "height range over the rotation", **length}),
        "fluid": (space, fluid, {"long_name": "fluid-like site (height keeps changing)"}),
        "R_k": scalar(
            0.5 * (left + right) * to_R, long_name="kink radius r_k omega^2/g, mean of both sides", units="1"
        ),
        "R_k_left": scalar(left * to_R, long_name="kink radius on the R < 0 side", units="1"),
        "R_k_right": scalar(right * to_R, long_name="kink radius on the R > 0 side", units="1"),
        "break_R_left": scalar(brk_left.radius * to_R, long_name="slope break radius, R < 0 side", units="1"),
        "break_R_right": scalar(brk_right.radius * to_R, long_name="slope break radius, R > 0 side", units="1"),
        "break_jump_left": scalar(brk_left.jump_deg, long_name="change of surface angle at the break", units="degree"),
        "break_jump_right": scalar(
            brk_right.jump_deg, long_name="change of surface angle at the break", units="degree"
        ),
        "R_c": scalar(float(theory.critical_radius(alpha_final, params.theta_f)), long_name="Eq. 7", units="1"),
        "R_c_phi": scalar(
            float(theory.azimuthal_critical_radius(alpha_final, params.theta_f)),
            long_name="azimuthal critical radius",
            units="1",
        ),
        "kink_history": (
            "rotation",
            np.asarray(trace.history),
            {"long_name": "kink radius after each rotation (mean of both sides)", **length},
        ),
        "rotation_segment": ("rotation", np.asarray(trace.history_segment, dtype=int), {"long_name": "segment"}),
    }
    data.update(_segment_variables(params, schedule, trace, space, length))
    data.update(_kink_variables(params, schedule, trace, r))
    coords = {
        "step": np.arange(last.h.shape[0]),
        "rotation": np.arange(1, len(trace.history) + 1),
        "segment": np.arange(1, len(schedule.segments) + 1),
    }
    if physical:
        coords["r"] = ("r", r, {"long_name": "signed distance from the axis along the diameter", "units": "m"})
        coords["R"] = ("r", r * final_w2g, {"long_name": "r omega^2/g at the final omega", "units": "1"})
        data["rpm"] = ("step", last.rpm, {"long_name": "rotation rate", "units": "rev/min"})
        for name, value in (("r_k", 0.5 * (left + right)), ("r_k_left", left), ("r_k_right", right)):
            data[name] = scalar(value, long_name=name.replace("_", " ") + " (kink radius)", units="m")
        data["rotation_rpm"] = ("rotation", np.asarray(trace.history_rpm), {"long_name": "rate", "units": "rev/min"})
        data["R_k_history"] = (
            "rotation",
            np.asarray(trace.history) * protocols.omega_squared_over_g(trace.history_rpm, params.g),
            {"long_name": "kink radius r_k omega^2/g after each rotation", "units": "1"},
        )
    else:
        coords["R"] = ("R", r, {"long_name": "signed dimensionless radius r omega^2/g along the diameter", **length})
        data["R_k_history"] = data.pop("kink_history")
    steady = trace.segment_steady[-1]
    attrs = {
        **params.as_attrs(),
        "protocol": schedule.name,
        "schedule": json.dumps(schedule.as_dict()),
        "rotations": trace.segment_rotations[-1],
        "total_rotations": len(trace.history),
        "steady": int(steady),
        "length_unit": unit,
        "sandspin_version": __version__,
        "model": MODEL,
        "dphi_rad": 2.0 * math.pi / params.steps_per_rotation,
        "conventions": CONVENTIONS,
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _segment_variables(params, schedule, trace, space, length):
    ends = trace.ends
    out = {
        "h_end": (
            ("segment", space),
            np.stack([e.h.mean(axis=0) for e in ends]),
            {"long_name": "rotation-averaged profile at the end of each segment", **length},
        ),
        "fluid_end": (
            ("segment", space),
            np.stack([kinks.fluid_map(e.h, params.fluid_threshold) for e in ends]),
            {"long_name": "fluid-like sites during the last rotation of each segment"},
        ),
        "segment_rotations": ("segment", np.asarray(trace.segment_rotations), {"long_name": "full rotations run"}),
        "segment_steady": ("segment", np.asarray(trace.segment_steady, dtype=int), {"long_name": "kink steady at end"}),
        "segment_alpha": (
            "segment",
            [float(e.alpha[-1]) for e in ends],
            {"long_name": "tilt at end", "units": "degree"},
        ),
    }
    if schedule.physical:
        out["segment_rpm"] = (
            "segment",
            [float(e.rpm[-1]) for e in ends],
            {"long_name": "rate at end", "units": "rev/min"},
        )
    return out


def _kink_variables(params, schedule, trace, r):
    rows = []
    for index, end in enumerate(trace.ends, start=1):
        to_R = protocols.omega_squared_over_g(end.rpm[-1], params.g) if schedule.physical else 1.0
        for k in kinks.find_kinks(r, end.h, params.fluid_threshold):
            rows.append((index, k.radius, k.radius * to_R, k.side, k.kind, k.jump_deg))
    columns = list(zip(*rows, strict=True)) if rows else [[]] * 6
    unit = "m" if schedule.physical else "g/omega^2"
    return {
        "kink_segment": ("kink", np.asarray(columns[0], dtype=int), {"long_name": "segment at whose end it was seen"}),
        "kink_radius": ("kink", np.asarray(columns[1], dtype=float), {"long_name": "kink radius", "units": unit}),
        "kink_R": ("kink", np.asarray(columns[2], dtype=float), {"long_name": "kink radius r omega^2/g", "units": "1"}),
        "kink_side": ("kink", np.asarray(columns[3], dtype=int), {"long_name": "side: -1 is R < 0, +1 is R > 0"}),
        "kink_kind": (
            "kink",
            np.asarray(columns[4], dtype=str),
            {"long_name": "border (live) or frozen (slope break)"},
        ),
        "kink_jump": (
            "kink",
            np.asarray(columns[5], dtype=float),
            {"long_name": "change of outward surface angle", "units": "degree"},
        ),
    }


def concentric(ds, segment=None, tolerance=None):
    """The kinks of ``ds`` at the end of ``segment`` (default: the last), as circles, outermost first.

    A kink seen on both sides of the axis at radii that differ by at most
    ``tolerance`` (default: 5 % of the radius, at least three grid spacings)
    is one circle (``sides = "both"``, radius the mean); any other is
    reported on its own side. Each entry is a dict with ``radius`` (run's
    length unit), ``R``, ``kind``, ``sides``, ``radius_left``, ``radius_right``
    and ``jump_deg`` (the larger change of surface angle).
    """
    segment = ds.sizes["segment"] if segment is None else segment
    sel = ds.kink_segment.values == segment
    found = [
        kinks.Kink(float(rad), int(side), str(kind), float(jump))
        for rad, side, kind, jump in zip(
            ds.kink_radius.values[sel],
            ds.kink_side.values[sel],
            ds.kink_kind.values[sel],
            ds.kink_jump.values[sel],
            strict=True,
        )
    ]
    spacing = float(abs(ds[_space(ds)].values[1] - ds[_space(ds)].values[0]))
    if "segment_rpm" in ds:  # lengths to R with the rate at the segment's end
        to_R = float(protocols.omega_squared_over_g(ds.segment_rpm.sel(segment=segment), ds.attrs["g"]))
    else:
        to_R = 1.0

    def pair_tolerance(radius):
        return max(3 * spacing, 0.05 * radius) if tolerance is None else tolerance

    return [{**c, "R": c["radius"] * to_R} for c in kinks.pair_sides(found, pair_tolerance)]


def _space(ds):
    return "r" if "r" in ds.dims else "R"


def summary(ds):
    """The numbers of a run as a plain dict (what ``sandspin run --json`` prints).

    Physical runs add ``r_k_cm``, ``rpm``, the bucket and material, and
    ``kink_outside_container`` (the fluid region reaches the wall on a side,
    so no kink radius can be given there). Every run lists ``kinks``: one entry
    per circle or one-sided kink at the end of the run, outermost first.
    """
    out = {k: json_number(ds[k]) for k in ("R_k", "R_k_left", "R_k_right", "R_c", "R_c_phi")}
    out.update(
        break_R_left=json_number(ds.break_R_left),
        break_R_right=json_number(ds.break_R_right),
        rotations=int(ds.attrs["rotations"]),
        total_rotations=int(ds.attrs["total_rotations"]),
        steady=bool(ds.attrs["steady"]),
        alpha=float(ds.alpha.values[-1]),
        theta_f=float(ds.attrs["theta_f"]),
        protocol=str(ds.attrs["protocol"]),
    )
    if "init" in ds.attrs:
        out["init"] = str(ds.attrs["init"])
    physical = "r" in ds.dims
    if physical:
        cm = lambda x: None if x is None else 100.0 * x  # noqa: E731
        out.update(
            r_k_cm=cm(json_number(ds.r_k)),
            r_k_left_cm=cm(json_number(ds.r_k_left)),
            r_k_right_cm=cm(json_number(ds.r_k_right)),
            rpm=float(ds.rpm.values[-1]),
            radius_cm=float(ds.attrs["radius_cm"]),
            dr_mm=float(ds.attrs["dr_mm"]),
            material=str(ds.attrs["material"]),
            kink_outside_container=bool(np.isnan(float(ds.R_k_left)) or np.isnan(float(ds.R_k_right))),
        )
    out["kinks"] = kink_list(ds)
    return out


def kink_list(ds, segment=None):
    """The kinks at the end of ``segment`` (default: the last) as JSON-ready dicts, outermost first.

    Physical runs give radii in cm (``r_cm``, ``r_left_cm``, ``r_right_cm``),
    dimensionless ones in ``g/ω²`` (``radius``, ``radius_left``,
    ``radius_right``); both give ``R``, ``kind``, ``sides`` and ``jump_deg``.
    """
    physical = "r" in ds.dims
    scale, names = (
        (100.0, ("r_cm", "r_left_cm", "r_right_cm")) if physical else (1.0, ("radius", "radius_left", "radius_right"))
    )
    return [
        {
            names[0]: c["radius"] * scale,
            "R": c["R"],
            "kind": c["kind"],
            "sides": c["sides"],
            names[1]: _scaled(c["radius_left"], scale),
            names[2]: _scaled(c["radius_right"], scale),
            "jump_deg": json_number(c["jump_deg"]),
        }
        for c in concentric(ds, segment)
    ]


def _scaled(x, scale):
    return None if x is None else x * scale


def json_number(x):
    """``x`` as a float for JSON, ``None`` where it is missing (``None``, nan or ±inf)."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def save(ds, path):
    """Write ``ds`` to NetCDF atomically: a failed write leaves no file behind."""
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp)


__all__ = ["RunParams", "ExperimentParams", "run", "save", "summary", "concentric", "kink_list", "is_steady"]
