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
from ...budget import DIAMETER_CELL_STEP
from ..base import end_record
from ..outputs import LENGTH, SPACE, Output, kink_size_text, text_number, variables
from . import automaton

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


#: The variables of the diameter's part of a run's dataset (:mod:`sandspin.models.outputs`).
OUTPUTS = (
    Output("h", ("step", SPACE), "surface height during the last rotation", LENGTH),
    Output("h_initial", (SPACE,), "surface before spinning", LENGTH),
    Output("height_range", (SPACE,), "height range over the rotation", LENGTH),
    Output("fluid", (SPACE,), "fluid-like site (height keeps changing)"),
    Output("R_k", (), "kink radius r_k omega^2/g, mean of both sides", "1"),
    Output("R_k_left", (), "kink radius on the R < 0 side", "1", summary=True, sweep=True, kink=True),
    Output("R_k_right", (), "kink radius on the R > 0 side", "1", summary=True, sweep=True, kink=True),
    Output("break_R_left", (), "slope break radius, R < 0 side", "1", summary=True),
    Output("break_R_right", (), "slope break radius, R > 0 side", "1", summary=True),
    Output("break_jump_left", (), "change of surface angle at the break", "degree"),
    Output("break_jump_right", (), "change of surface angle at the break", "degree"),
    Output("h_end", ("segment", SPACE), "rotation-averaged profile at the end of each segment", LENGTH),
    Output("fluid_end", ("segment", SPACE), "fluid-like sites during the last rotation of each segment"),
    Output("r_k", (), "r k (kink radius)", "m", physical=True),
    Output("r_k_left", (), "r k left (kink radius)", "m", summary=True, physical=True),
    Output("r_k_right", (), "r k right (kink radius)", "m", summary=True, physical=True),
)


class DiameterModel:
    """The 1D automaton along the diameter of ``params`` (:class:`~sandspin.models.base.Model`).

    Its observation of a batch of steps is the profile after each step; two
    record buffers are used in turn, since a window may still show the last
    rotation while the next is recorded.
    """

    dimensions = 1
    #: The variables of its part of a dataset (the module's :data:`OUTPUTS`).
    OUTPUTS = OUTPUTS
    #: What a summary calls it (``"model"``).
    key = "1d"
    #: The ``model`` attribute of a run's dataset.
    description = "1D cellular automaton of Yoon, Eom, Lee and Yu, PRL 82, 4639 (1999)"
    #: A segment of the schedule may end once the kink is steady.
    until_steady = True
    #: A sweep may store each point's final surface.
    sweep_profiles = True

    def __init__(self, params, frames=0):
        if frames:
            raise ValueError(f"frames = {frames!r} is not allowed for the 1D model: it keeps every step")
        self.params = params
        self.geometry = params.geometry
        #: Fewest rotations of a segment before its kink may be called steady.
        self.min_rotations = params.min_rotations
        self.radii = automaton.site_radii(params)
        spr = params.steps_per_rotation
        self._buffers = [np.empty((spr, self.radii.size)), np.empty((spr, self.radii.size))]

    def initial(self, surface, alpha, fill):
        return automaton.initial_profile(self.params, surface, alpha, fill)

    def advance(self, h, phases, alphas, w2g, record=True):
        if not record:
            return automaton.advance(h, self.params, phases, alphas, w2g, record=False)
        self._buffers.reverse()
        out = self._buffers[0][: len(phases)] if len(phases) <= self._buffers[0].shape[0] else None
        return automaton.advance(h, self.params, phases, alphas, w2g, out=out)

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

    @staticmethod
    def grid_memory(params, cells, frames):
        """``(bytes, what, steps ratio)`` of the grid (:func:`sandspin.budget.estimate`): the last rotation is
        kept step by step, so the steps a rotation count as much as the cells."""
        spr = params.steps_per_rotation
        detail = f"{cells:.0f} cells × {spr} steps a rotation"
        return DIAMETER_CELL_STEP * cells * spr, detail, spr / type(params)().steps_per_rotation

    @staticmethod
    def summary(ds):
        """Nothing beyond :data:`OUTPUTS` in :func:`sandspin.simulate.summary`."""
        return {}

    def dataset_variables(self, trace, schedule, to_R):
        """The profile's variables (:data:`OUTPUTS`): the last rotation, its fluid map, both sides' kink and
        slope break."""
        params, last, r = self.params, trace.window, self.radii
        physical = schedule.physical
        fluid = kinks.fluid_map(last.h, params.fluid_threshold)
        left, right = kinks.border_radii(r, fluid)
        brk_left, brk_right = kinks.slope_breaks(r, last.h.mean(axis=0))
        values = {
            "h": last.h,
            "h_initial": trace.h_initial,
            "height_range": kinks.height_range(last.h),
            "fluid": fluid,
            "R_k": 0.5 * (left + right) * to_R,
            "R_k_left": left * to_R,
            "R_k_right": right * to_R,
            "break_R_left": brk_left.radius * to_R,
            "break_R_right": brk_right.radius * to_R,
            "break_jump_left": brk_left.jump_deg,
            "break_jump_right": brk_right.jump_deg,
            "h_end": np.stack([e["h_mean"] for e in trace.ends]),
            "fluid_end": np.stack([e["fluid"] for e in trace.ends]),
        }
        if physical:
            values.update(r_k=0.5 * (left + right), r_k_left=left, r_k_right=right)
            coords = {
                "r": ("r", r, {"long_name": "signed distance from the axis along the diameter", "units": "m"}),
                "R": ("r", r * to_R, {"long_name": "r omega^2/g at the final omega", "units": "1"}),
            }
        else:
            coords = {
                "R": (
                    "R",
                    r,
                    {"long_name": "signed dimensionless radius r omega^2/g along the diameter", "units": "1"},
                )
            }
        return variables(OUTPUTS, values, physical, space=("r",) if physical else ("R",)), coords, {}

    @staticmethod
    def describe(summary):
        """The first line of ``sandspin run``'s text: the kink on both sides (its :func:`simulate.summary`)."""
        if "r_k_cm" in summary:
            return kink_size_text(summary)
        left, right = text_number(summary["R_k_left"]), text_number(summary["R_k_right"])
        return f"{kink_size_text(summary)} (left {left}, right {right})"

    @staticmethod
    def end_profiles(ds):
        """``(x, h_end, fluid_end)`` along the diameter at the end of each segment."""
        x = ds.r if "r" in ds.coords else ds.R
        return x.values, ds.h_end.values, ds.fluid_end.values.astype(bool)
