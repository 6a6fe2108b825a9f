"""Run any surface model through a schedule into an xarray Dataset, and read its numbers back.

One entry point for every kind of run: the paper's diameter or the whole
surface (:mod:`sandspin.models`), dimensionless (lengths in ``g/ω²``) or in
physical units (metres, ω in rpm from the schedule). The driver
(:mod:`sandspin.drive`) turns the bucket; :mod:`sandspin.dataset` lays the
result out in one schema.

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
>>> from sandspin.params import SurfaceParams
>>> ds = run(SurfaceParams(alpha=20, dR=0.1, R_max=1.0, max_rotations=2, dphi_deg=6.0))
>>> sorted(ds.h.dims), float(ds.R_k), ds.attrs["kink"]
(['step', 'x', 'y'], 0.0, 'none')
"""

import math
import os

import numpy as np

from . import budget, kinks
from ._io import atomic_path, check_output, free_space, remove_after, remove_stale_parts
from ._validate import ParameterError
from .dataset import build_dataset
from .drive import drive, is_steady, schedule_for
from .models.base import model_class, model_for
from .models.outputs import json_number
from .params import ExperimentParams, RunParams
from .params.units import omega_squared_over_g

#: Attributes that describe one run, not the model: figures that combine runs drop them.
RUN_ONLY_ATTRS = ("alpha", "protocol", "schedule", "rotations", "total_rotations", "steady")


def run(
    params=None,
    schedule=None,
    progress=False,
    checkpoint=None,
    checkpoint_every=10,
    frames=0,
    out=None,
    max_memory=None,
    **changes,
):
    """Run a surface model through a schedule.

    Parameters
    ----------
    params : RunParams, ExperimentParams, SurfaceParams or SurfaceExperimentParams, optional
        The model, its bucket and its options (:mod:`sandspin.params`): 1D
        or 2D, dimensionless or physical. Keyword ``changes`` are applied on
        top (``run(alpha=60)``). Default: ``RunParams()``.
    schedule : Schedule, optional
        What the bucket does (:mod:`sandspin.protocols`). Required for a
        physical run (and must set ``rpm``); for a dimensionless run it
        defaults to the preparation ``init`` followed by ``max_rotations`` at
        the tilt (:func:`sandspin.drive.schedule_for`), and must be dimensionless.
    progress : bool
        Show a progress bar over rotations.
    checkpoint : str or path, optional
        Write the run's state to this file every ``checkpoint_every``
        rotations; a run that finds the file carries on from it, to the same
        result as an uninterrupted run (:mod:`sandspin.drive`). It is removed
        only once the result is safe on disk: after ``out`` is written whole
        and flushed. Without ``out`` it is kept, holding the finished state
        (the same call again returns at once): remove it once the result is
        stored.
    frames : int
        2D only: surfaces to keep from the last rotation, evenly spaced (for
        animations); the last step's is always kept.
    out : str or path, optional
        Also write the result to this NetCDF file (:func:`save`). Its folder
        is checked before any work.
    max_memory : int, optional
        Refuse the run, before anything is allocated, if its estimated memory
        (:func:`sandspin.budget.estimate`) is over this many bytes (default:
        :func:`sandspin.budget.default_max_memory`, half the machine's).

    Returns
    -------
    xarray.Dataset
        The schema of :mod:`sandspin.dataset`: the last rotation ``h``, the
        fluid/solid map, the kink (``R_k``; every kink at the end of each
        segment), ``R_c`` and ``R_c_phi`` at the final tilt, the kink after
        each rotation; every parameter and the schedule in ``attrs``.
    """
    params = params or RunParams()
    if changes:
        params = params.replace(**changes)
    physical = isinstance(params, ExperimentParams)
    if schedule is None:
        if physical:
            raise ValueError("schedule is missing: a physical run needs a schedule with an rpm")
        schedule = schedule_for(params)
    if physical != schedule.physical:
        need = "a schedule that sets rpm" if physical else "a schedule without rpm (lengths in g/omega^2)"
        raise ValueError(
            f"schedule rpm = {schedule.rpm!r} is not allowed: a run of {type(params).__name__} needs {need}"
        )
    angles = {k: getattr(schedule, k) for k in ("theta_start", "theta_stop") if getattr(schedule, k) is not None}
    if angles:  # the schedule's sand
        params = params.replace(**angles)
    if isinstance(checkpoint_every, bool) or not isinstance(checkpoint_every, int) or checkpoint_every < 1:
        raise ValueError(f"checkpoint_every = {checkpoint_every!r} is out of range: allowed integer >= 1")
    check_output("checkpoint", checkpoint)
    check_output("out", out)
    if physical:
        _check_resolution(params, schedule)
    budget.check(params, schedule, frames, max_memory)
    model = model_for(params, frames=frames)
    trace = drive(params, schedule, progress, checkpoint, checkpoint_every, model=model)
    ds = build_dataset(model, schedule, trace)
    if out is not None:
        save(ds, out)
        remove_after(checkpoint, out)
    return ds


#: The coarsest grid, in R = r ω²/g, on which a kink (R_k ≈ 1) is still a radius: four cells from the axis.
MAX_SPACING_R = 0.25


def _check_resolution(params, schedule):
    """Refuse a physical run whose fastest rate makes the grid too coarse to place a kink (``R_k`` would come
    out 0 with exit 0, as it did at 10⁶ rpm)."""
    rates = [schedule.rpm, *(s.rpm for s in schedule.segments)]
    fastest = max(r for r in rates if r is not None)
    spacing_R = params.spacing * float(omega_squared_over_g(fastest, params.g))
    if spacing_R > MAX_SPACING_R:
        limit = 60.0 / (2.0 * math.pi) * math.sqrt(MAX_SPACING_R * params.g / params.spacing)
        allowed = f"0 < rpm <= {limit:.4g} (rev/min) on this grid"
        raise ParameterError(
            f"rpm = {fastest:g} is out of range: its grid spacing is {spacing_R:.3g} in R = r omega^2/g, coarser "
            f"than {MAX_SPACING_R:g} (the kink sits near R = 1); allowed {allowed}, or give a finer grid",
            "rpm",
            fastest,
            allowed,
        )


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
    spacing = float(ds.attrs["spacing"])
    if "segment_rpm" in ds:  # lengths to R with the rate at the segment's end
        to_R = float(omega_squared_over_g(ds.segment_rpm.sel(segment=segment), ds.attrs["g"]))
    else:
        to_R = 1.0

    def pair_tolerance(radius):
        return max(3 * spacing, 0.05 * radius) if tolerance is None else tolerance

    return [{**c, "R": c["radius"] * to_R} for c in kinks.pair_sides(found, pair_tolerance)]


def is_physical(ds):
    """True for a run in physical units (lengths in metres)."""
    return ds.attrs.get("length_unit") == "m"


def summary(ds):
    """The numbers of a run as a plain dict (what ``sandspin run --json`` prints), 1D or 2D.

    Every run gives ``R_k``, ``R_c``, ``R_c_phi``, the rotations, whether the
    kink was steady, and ``kinks``: one entry per circle or one-sided kink
    at the end of the run, outermost first. Each model adds what its
    ``OUTPUTS`` mark for the summary and its own ``summary(ds)``
    (:mod:`sandspin.models.outputs`): the 1D model each side's kink and slope
    break, the 2D model the kink circle's centre and residual, the kink's
    window and the mass drift. Physical runs add ``r_k_cm``, ``rpm``, the
    bucket and material, and ``kink_outside_container`` (the fluid region
    reaches the wall, so no kink radius can be given there).
    """
    model = model_class(ds)
    outputs = [o for o in model.OUTPUTS if o.summary and o.in_run(is_physical(ds))]
    out = {"model": model.key}
    out.update({k: json_number(ds[k]) for k in ("R_k", "R_c", "R_c_phi")})
    out.update({o.name: json_number(ds[o.name]) for o in outputs if o.units != "m"})
    out.update(model.summary(ds))
    out.update(
        rotations=int(ds.attrs["rotations"]),
        total_rotations=int(ds.attrs["total_rotations"]),
        steady=bool(ds.attrs["steady"]),
        alpha=float(ds.alpha.values[-1]),
        theta_f=float(ds.attrs["theta_f"]),
        theta_start=float(ds.attrs.get("start_angle", ds.attrs["theta_f"])),
        theta_stop=float(ds.attrs.get("stop_angle", ds.attrs["theta_f"])),
        protocol=str(ds.attrs["protocol"]),
    )
    if "init" in ds.attrs:
        out["init"] = str(ds.attrs["init"])
    if is_physical(ds):
        cm = lambda x: None if x is None else 100.0 * x  # noqa: E731
        out.update({f"{o.name}_cm": cm(json_number(ds[o.name])) for o in outputs if o.units == "m"})
        out.update(
            r_k_cm=cm(json_number(ds.r_k)),
            rpm=float(ds.rpm.values[-1]),
            radius_cm=float(ds.attrs["radius_cm"]),
            dr_mm=float(ds.attrs["dr_mm"]),
            material=str(ds.attrs["material"]),
            kink_outside_container=kink_outside_container(ds),
        )
    out["kinks"] = kink_list(ds)
    return out


def kink_outside_container(ds):
    """Whether the fluid-like region of run ``ds`` reaches the wall: a kink radius its model declares is missing."""
    return any(bool(np.isnan(float(ds[o.name]))) for o in model_class(ds).OUTPUTS if o.kink)


def kink_list(ds, segment=None):
    """The kinks at the end of ``segment`` (default: the last) as JSON-ready dicts, outermost first.

    Physical runs give radii in cm (``r_cm``, ``r_left_cm``, ``r_right_cm``),
    dimensionless ones in ``g/ω²`` (``radius``, ``radius_left``,
    ``radius_right``); both give ``R``, ``kind``, ``sides`` and ``jump_deg``.
    """
    physical = is_physical(ds)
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


def save(ds, path):
    """Write ``ds`` to NetCDF atomically and flushed to disk: a failed write leaves no file behind.

    The folder must exist: a typo in it is an error, not a new folder.
    """
    check_output("path", path)
    remove_stale_parts(os.path.dirname(os.path.abspath(path)), os.path.basename(path))  # a killed writer's
    try:
        with atomic_path(path) as tmp:
            ds.to_netcdf(tmp)
    except (OSError, RuntimeError) as err:  # netCDF says only "HDF error" when the disk is full
        raise OSError(f"cannot write {os.fspath(path)!r}: {err} ({free_space(path)} free on its disk)") from err


__all__ = [
    "run",
    "save",
    "summary",
    "concentric",
    "kink_list",
    "kink_outside_container",
    "is_steady",
    "is_physical",
    "json_number",
    "schedule_for",
]
