"""One dataset schema for every model: a drive's trace as an xarray Dataset.

The variables every run has, 1D or 2D, dimensionless or physical, are made
here; the model adds those of its own space (:meth:`dataset_variables` of
:mod:`sandspin.models.diameter` and :mod:`sandspin.models.surface.model`). The whole
schema is one table in docs/architecture.md ("The dataset").

Lengths are in ``g/ω²`` (dimensionless runs: units ``"1"``, the dataset's
``length_unit`` says in what) or metres (physical runs); every ``R…`` variable
is dimensionless, ``r ω²/g`` at the rate of its moment (units ``"1"``). Angles
are degrees, rates rpm. The metadata follow CF-1.11 (``Conventions``): units
that UDUNITS and pint both read, attributes on every coordinate.
"""

import json
import math

import numpy as np
import xarray as xr

from . import theory
from ._version import __version__
from .models import outputs
from .models.base import end_kinks
from .params.units import omega_squared_over_g

#: The metadata conventions a run's dataset follows (its global ``Conventions``).
CF_CONVENTIONS = "CF-1.11"

#: How the diameter's frame is laid out (the ``frame_convention`` attribute).
FRAME_CONVENTION = "phase 90 deg puts the R > 0 end highest; R < 0 is azimuth phase + 180 deg"

#: The units of a rotation rate: revolutions per minute, as both UDUNITS and pint spell it.
RPM = "rpm"


def _scalar(value, **attrs):
    return xr.DataArray(value, attrs=attrs)


def build_dataset(model, schedule, trace):
    """The Dataset of a drive of ``model`` through ``schedule`` (``trace``, a :class:`~sandspin.drive.DriveState`)."""
    params = model.params
    physical = schedule.physical
    last = trace.window
    to_R = float(omega_squared_over_g(last.rpm[-1], params.g)) if physical else 1.0
    unit = outputs.unit(outputs.LENGTH, physical)
    alpha_final = float(last.alpha[-1])
    data, coords, model_attrs = model.dataset_variables(trace, schedule, to_R)
    history = np.asarray(trace.history, dtype=float)
    history_to_R = omega_squared_over_g(trace.history_rpm, params.g) if physical else 1.0
    data.update(
        {
            "phase": ("step", np.degrees(last.phase) % 360.0, {"long_name": "phase omega t", "units": "degree"}),
            "alpha": ("step", last.alpha, {"long_name": "tilt of the rotation axis", "units": "degree"}),
            "R_c": _scalar(float(theory.critical_radius(alpha_final, params.theta_f)), long_name="Eq. 7", units="1"),
            "R_c_phi": _scalar(
                float(theory.azimuthal_critical_radius(alpha_final, params.theta_f)),
                long_name="azimuthal critical radius",
                units="1",
            ),
            "R_k_history": (
                "rotation",
                history * history_to_R,
                {"long_name": "kink radius r_k omega^2/g after each rotation", "units": "1"},
            ),
            "kink_history": (
                "rotation",
                history,
                {"long_name": "kink radius after each rotation", "units": unit},
            ),
            "rotation_segment": ("rotation", np.asarray(trace.history_segment, dtype=int), {"long_name": "segment"}),
            "segment_rotations": ("segment", np.asarray(trace.segment_rotations), {"long_name": "full rotations run"}),
            "segment_steady": (
                "segment",
                np.asarray(trace.segment_steady, dtype=int),
                {"long_name": "kink steady at end"},
            ),
            "segment_alpha": (
                "segment",
                [float(e["alpha"]) for e in trace.ends],
                {"long_name": "tilt at end", "units": "degree"},
            ),
        }
    )
    data.update(_kink_table(model, schedule, trace))
    if physical:
        data["rpm"] = ("step", last.rpm, {"long_name": "rotation rate", "units": RPM})
        data["rotation_rpm"] = ("rotation", np.asarray(trace.history_rpm), {"long_name": "rate", "units": RPM})
        data["segment_rpm"] = (
            "segment",
            [float(e["rpm"]) for e in trace.ends],
            {"long_name": "rate at end", "units": RPM},
        )
    coords.update(
        step=("step", np.arange(last.phase.shape[0]), {"long_name": "step of the last rotation kept", "units": "1"}),
        rotation=("rotation", np.arange(1, len(trace.history) + 1), {"long_name": "full rotation", "units": "1"}),
        segment=("segment", np.arange(1, len(schedule.segments) + 1), {"long_name": "schedule segment", "units": "1"}),
    )
    attrs = {
        **params.as_attrs(),
        "protocol": schedule.name,
        "schedule": json.dumps(schedule.as_dict()),
        "rotations": trace.segment_rotations[-1],
        "total_rotations": len(trace.history),
        "steady": int(trace.segment_steady[-1]),
        "length_unit": "m" if physical else "g/omega^2",
        "spacing": params.spacing,
        "dimensions": params.dimensions,
        "sandspin_version": __version__,
        "model": model.description,
        "dphi_rad": 2.0 * math.pi / params.steps_per_rotation,
        "Conventions": CF_CONVENTIONS,
        "frame_convention": FRAME_CONVENTION,
        **model_attrs,
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _kink_table(model, schedule, trace):
    """Every kink seen at the end of each segment: one row per side (1D) or per circle (2D, side 0)."""
    rows = []
    for index, end in enumerate(trace.ends, start=1):
        to_R = omega_squared_over_g(float(end["rpm"]), model.params.g) if schedule.physical else 1.0
        for k in end_kinks(end):
            rows.append((index, k.radius, k.radius * to_R, k.side, k.kind, k.jump_deg))
    columns = list(zip(*rows, strict=True)) if rows else [[]] * 6
    unit = outputs.unit(outputs.LENGTH, schedule.physical)
    return {
        "kink_segment": ("kink", np.asarray(columns[0], dtype=int), {"long_name": "segment at whose end it was seen"}),
        "kink_radius": ("kink", np.asarray(columns[1], dtype=float), {"long_name": "kink radius", "units": unit}),
        "kink_R": ("kink", np.asarray(columns[2], dtype=float), {"long_name": "kink radius r omega^2/g", "units": "1"}),
        "kink_side": (
            "kink",
            np.asarray(columns[3], dtype=int),
            {"long_name": "side: -1 is R < 0, +1 is R > 0, 0 a whole circle (2D)"},
        ),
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
