"""The paper's model: one diameter of the surface, ``h(R)``, relaxed by the 1D automaton.

Examples
--------
>>> import numpy as np
>>> from sandspin.params import RunParams
>>> model = DiameterModel(RunParams(alpha=45, R_max=0.5, dR=0.1))
>>> h = model.initial("level", 45.0, 4.0)
>>> record = model.advance(h, np.radians(90 + 0.6 * np.arange(1, 11)), np.full(10, np.radians(45)), 1.0)
>>> record.shape
(10, 11)
"""

from dataclasses import dataclass

import numpy as np

from ... import kinks
from ..base import end_record
from . import automaton as automaton1d

_WINDOW_FIELDS = ("h", "phase", "alpha", "rpm")


@dataclass
class LineWindow:
    """The last ``size`` steps: profiles, phases (radians), tilts (degrees), rates."""

    size: int
    h: np.ndarray = None
    phase: np.ndarray = None
    alpha: np.ndarray = None
    rpm: np.ndarray = None

    def push(self, h, phase, alpha, rpm):
        """Take the newest steps; a full rotation is kept as it is, without a copy."""
        for name, new in zip(_WINDOW_FIELDS, (h, phase, alpha, rpm), strict=True):
            old = getattr(self, name)
            joined = new if old is None or new.shape[0] >= self.size else np.concatenate([old, new])[-self.size :]
            setattr(self, name, joined)

    def new_segment(self):
        """Nothing to forget: the last rotation may straddle two segments."""

    def arrays(self):
        return {k: getattr(self, k) for k in _WINDOW_FIELDS}

    @property
    def h_last(self):
        """The surface after the last step."""
        return self.h[-1]


class DiameterModel:
    """The 1D automaton along the diameter of ``params`` (:class:`~sandspin.models.base.SurfaceModel`).

    Its observation of a batch of steps is the profile after each step; two
    record buffers are used in turn, since a window may still show the last
    rotation while the next is recorded.
    """

    dimensions = 1

    def __init__(self, params):
        self.params = params
        self.geometry = params.geometry
        #: Fewest rotations of a segment before its kink may be called steady.
        self.min_rotations = params.min_rotations
        self.radii = automaton1d.site_radii(params)
        spr = params.steps_per_rotation
        self._buffers = [np.empty((spr, self.radii.size)), np.empty((spr, self.radii.size))]

    def initial(self, surface, alpha, fill):
        return automaton1d.initial_profile(self.params, surface, alpha, fill)

    def advance(self, h, phases, alphas, w2g, record=True):
        if not record:
            return automaton1d.advance(h, self.params, phases, alphas, w2g, record=False)
        self._buffers.reverse()
        out = self._buffers[0][: len(phases)] if len(phases) <= self._buffers[0].shape[0] else None
        return automaton1d.advance(h, self.params, phases, alphas, w2g, out=out)

    def push(self, window, observed, phase, alpha, rpm):
        window.push(observed, phase, alpha, rpm)

    def new_window(self):
        return LineWindow(self.params.steps_per_rotation)

    def window_from_arrays(self, arrays):
        return LineWindow(self.params.steps_per_rotation, *(arrays[k] for k in _WINDOW_FIELDS))

    def kernel_arrays(self):
        return {}  # the 1D kernel starts every call afresh

    def restore_kernel(self, arrays):
        pass

    def rotation_kink(self, window):
        """The mean radius of the two sides' border of the fluid-like run around the axis."""
        fluid = kinks.fluid_map(window.h, self.params.fluid_threshold)
        return {"radius": float(np.mean(kinks.border_radii(self.radii, fluid)))}

    def kinks_at_end(self, window):
        return kinks.find_kinks(self.radii, window.h, self.params.fluid_threshold)

    def segment_end(self, window):
        """The end of a segment: its kinks, rotation-averaged profile and fluid-like sites."""
        fluid = kinks.fluid_map(window.h, self.params.fluid_threshold)
        return end_record(window, self.kinks_at_end(window), h_mean=window.h.mean(axis=0), fluid=fluid)

    def dataset_variables(self, trace, schedule, to_R):
        """The profile's variables: the last rotation, its fluid map, both sides' kink and slope break."""
        params, last, r = self.params, trace.window, self.radii
        space = "r" if schedule.physical else "R"
        length = {"units": "m" if schedule.physical else "g/omega^2"}
        fluid = kinks.fluid_map(last.h, params.fluid_threshold)
        left, right = kinks.border_radii(r, fluid)
        brk_left, brk_right = kinks.slope_breaks(r, last.h.mean(axis=0))
        scalar = _scalar
        data = {
            "h": (("step", space), last.h, {"long_name": "surface height during the last rotation", **length}),
            "h_initial": (space, trace.h_initial, {"long_name": "surface before spinning", **length}),
            "height_range": (
                space,
                kinks.height_range(last.h),
                {"long_name": "height range over the rotation", **length},
            ),
            "fluid": (space, fluid, {"long_name": "fluid-like site (height keeps changing)"}),
            "R_k": scalar(
                0.5 * (left + right) * to_R, long_name="kink radius r_k omega^2/g, mean of both sides", units="1"
            ),
            "R_k_left": scalar(left * to_R, long_name="kink radius on the R < 0 side", units="1"),
            "R_k_right": scalar(right * to_R, long_name="kink radius on the R > 0 side", units="1"),
            "break_R_left": scalar(brk_left.radius * to_R, long_name="slope break radius, R < 0 side", units="1"),
            "break_R_right": scalar(brk_right.radius * to_R, long_name="slope break radius, R > 0 side", units="1"),
            "break_jump_left": scalar(
                brk_left.jump_deg, long_name="change of surface angle at the break", units="degree"
            ),
            "break_jump_right": scalar(
                brk_right.jump_deg, long_name="change of surface angle at the break", units="degree"
            ),
            "h_end": (
                ("segment", space),
                np.stack([e["h_mean"] for e in trace.ends]),
                {"long_name": "rotation-averaged profile at the end of each segment", **length},
            ),
            "fluid_end": (
                ("segment", space),
                np.stack([e["fluid"] for e in trace.ends]),
                {"long_name": "fluid-like sites during the last rotation of each segment"},
            ),
        }
        if schedule.physical:
            coords = {
                "r": ("r", r, {"long_name": "signed distance from the axis along the diameter", "units": "m"}),
                "R": ("r", r * to_R, {"long_name": "r omega^2/g at the final omega", "units": "1"}),
            }
            for name, value in (("r_k", 0.5 * (left + right)), ("r_k_left", left), ("r_k_right", right)):
                data[name] = scalar(value, long_name=name.replace("_", " ") + " (kink radius)", units="m")
        else:
            coords = {
                "R": ("R", r, {"long_name": "signed dimensionless radius r omega^2/g along the diameter", **length})
            }
        return data, coords, {}


def _scalar(value, **attrs):
    import xarray as xr

    return xr.DataArray(value, attrs=attrs)
