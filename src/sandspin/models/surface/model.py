"""The whole surface: ``h(x, y)`` on a square grid of a container, relaxed by the 2D automaton.

The kink is the border of the sand that was fluid-like in each of the last
``kink_rotations`` rotations of the segment, fitted with a circle
(:mod:`sandspin.kinks2d`, docs/model.md).

Examples
--------
>>> import numpy as np
>>> from sandspin.params import SurfaceParams
>>> model = RasterModel(SurfaceParams(alpha=45, dR=0.25, R_max=1.0))
>>> h = model.initial("level", 45.0, 2.0)
>>> int(model.grid.mask.sum()), h.shape
(49, (11, 11))
>>> stats, kept = model.advance(h, np.radians(90 + 0.6 * np.arange(1, 11)), np.full(10, np.radians(45)), 1.0)
>>> stats.frames.shape, kept.tolist()   # the last step's surface is always kept
((1, 11, 11), [9])
"""

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from ... import kinks, kinks2d
from ...budget import SURFACE_CELL
from ..base import end_record
from ..outputs import AREA, LENGTH, Output, json_number, kink_size_text, unit, variables
from .grid import Grid, initial_surface
from .rules import rule_named


@dataclass
class SurfaceWindow:
    """What the 2D model keeps: extremes over the last rotation, its frames, and this segment's fluid regions.

    ``h_min``/``h_max`` span the last full rotation (and any shorter batch
    after it); ``frames`` are the surfaces kept from the last rotation, at
    ``phase``, ``alpha`` and ``rpm``, the last of them the current surface;
    ``regions`` the fluid-like region around the axis of each of the last
    ``depth`` full rotations of the current segment; ``rounds`` the most
    relaxation rounds one step of the last rotation took; ``flux`` the sand
    carried over the same steps as the extremes (``StepStats.flux``), or
    ``None`` when the rule does not say.
    """

    size: int
    depth: int
    h_min: np.ndarray = None
    h_max: np.ndarray = None
    frames: np.ndarray = None
    phase: np.ndarray = None
    alpha: np.ndarray = None
    rpm: np.ndarray = None
    rounds: int = 0
    regions: deque = field(default_factory=deque)
    flux: np.ndarray | None = None

    def __post_init__(self):
        self.regions = deque(self.regions, maxlen=self.depth)

    def push(self, observed, phase, alpha, rpm):
        """Take the newest steps (:class:`~sandspin.models.surface.rules.StepStats` and where its frames were)."""
        stats, kept = observed
        if self.h_min is None or phase.shape[0] >= self.size:
            self.h_min, self.h_max = stats.h_min, stats.h_max
            self.flux = stats.flux
            self.frames = stats.frames
            self.phase, self.alpha, self.rpm = phase[kept], alpha[kept], rpm[kept]
        else:  # a shorter batch: the extremes grow, the newest surface replaces the last frame
            self.h_min = np.minimum(self.h_min, stats.h_min)
            self.h_max = np.maximum(self.h_max, stats.h_max)
            if self.flux is not None and stats.flux is not None:
                self.flux = self.flux + stats.flux
            self.frames = np.concatenate([self.frames[:-1], stats.frames[-1:]])
            for name, new in (("phase", phase), ("alpha", alpha), ("rpm", rpm)):
                setattr(self, name, np.concatenate([getattr(self, name)[:-1], new[-1:]]))
        self.rounds = int(stats.rounds.max(initial=0))

    def new_segment(self):
        """The kink's window starts again: the fluid region of another tilt or rate is another region."""
        self.regions.clear()

    def arrays(self):
        out = {k: getattr(self, k) for k in ("h_min", "h_max", "frames", "phase", "alpha", "rpm")}
        out["rounds"] = np.array(self.rounds)
        out["regions"] = np.array(list(self.regions), dtype=bool).reshape(-1, *self.h_min.shape)
        if self.flux is not None:
            out["flux"] = self.flux
        return out

    @property
    def h_last(self):
        """The surface after the last step."""
        return self.frames[-1]


#: The variables of the whole surface's part of a run's dataset (:mod:`sandspin.models.outputs`).
OUTPUTS = (
    Output("h", ("step", "y", "x"), "surface height (kept steps)", LENGTH),
    Output("h_initial", ("y", "x"), "surface before spinning", LENGTH),
    Output("height_range", ("y", "x"), "height range over the last rotation", LENGTH),
    Output("fluid", ("y", "x"), "fluid-like in each of the last {window} rotations, around the axis"),
    Output("fluid_rotations", ("y", "x"), "rotations of the last {window} in which the cell was fluid-like"),
    Output("mask", ("y", "x"), "inside the container"),
    Output("R_k", (), "kink radius r_k omega^2/g: the circle fitted to its border", "1", kink=True),
    Output("kink_x0", (), "centre of the kink's circle, from the axis", LENGTH, sweep=True),
    Output("kink_y0", (), "centre of the kink's circle, from the axis", LENGTH, sweep=True),
    Output("kink_residual", (), "relative rms residual of the kink's circle", "1", summary=True, sweep=True),
    Output("kink_points", (), "border points the circle was fitted to"),
    Output("residual_history", ("rotation",), "relative rms residual of the kink's circle after each rotation", "1"),
    Output(
        "R_k_single", ("rotation",), "radius r omega^2/g of the circle of each rotation's fluid-like region alone", "1"
    ),
    Output("rounds_max", ("rotation",), "most relaxation rounds of one step"),
    Output(
        "flux_x",
        ("y", "x"),
        "sand carried along x over the last rotation, in the bucket's frame (height times distance; nan: the rule "
        "does not know which grains it moved)",
        AREA,
    ),
    Output("flux_y", ("y", "x"), "sand carried along y over the last rotation, in the bucket's frame", AREA),
    Output("h_end", ("segment", "y", "x"), "surface at the end of each segment", LENGTH),
    Output("fluid_end", ("segment", "y", "x"), "the kink's fluid-like region at the end of each segment"),
    Output("r_k", (), "r k (kink radius)", "m", physical=True),
)


class RasterModel:
    """The 2D automaton on the container of ``params`` (:class:`~sandspin.models.base.Model`).

    ``params.rule`` picks the step, a rule of :mod:`~sandspin.models.surface.rules`: the projection of a sweeping
    process (:mod:`~sandspin.models.surface.projection`, default) or the earlier bond clipping
    (:mod:`~sandspin.models.surface.bondclip`).

    ``frames`` surfaces of each rotation are kept, evenly spaced, and always
    the last step's. The kernel's record of which bonds are safe lives in
    the model and survives from one call of :meth:`advance` to the next.
    """

    dimensions = 2
    #: The variables of its part of a dataset (the module's :data:`OUTPUTS`).
    OUTPUTS = OUTPUTS
    #: What a summary calls it (``"model"``).
    key = "2d"
    #: A segment ends when its kink (that of the last ``kink_rotations`` rotations) has moved by less than a cell
    #: over ``steady_rotations`` (20) rotations, the one driver's test (docs/model.md).
    until_steady = True
    #: A sweep stores no surfaces (``sandspin run`` keeps them).
    sweep_profiles = False

    def __init__(self, params, frames=0):
        if isinstance(frames, bool) or not isinstance(frames, int | np.integer) or frames < 0:
            raise ValueError(f"frames = {frames!r} is out of range: allowed integer frames >= 0")
        self.params = params
        self.geometry = params.geometry
        # The kink is that of a window of rotations: it cannot be steady before the window is full.
        self.min_rotations = max(params.min_rotations, params.kink_rotations)
        self.grid = Grid.of(params)
        self.frames = int(frames)
        self._stepper = rule_named(params.rule).load()
        self._state = self._stepper.new_state(params, self.grid)

    def initial(self, surface, alpha, fill):
        return initial_surface(self.params, self.grid, surface, alpha, fill)

    def _kept(self, steps):
        """Which of ``steps`` steps to keep: ``frames`` spread over a full rotation, and the last."""
        spread = np.linspace(0, steps - 1, self.frames).round() if steps >= self.params.steps_per_rotation else ()
        return np.unique(np.concatenate([np.asarray(spread, dtype=np.int64), [steps - 1]]))

    def advance(self, h, phases, alphas, w2g, record=True):
        """Relax ``h`` through the steps; returns ``(StepStats, kept step indices)``."""
        kept = self._kept(len(phases)) if record else np.empty(0, dtype=np.int64)
        stats = self._stepper.advance(
            h, self.params, self.grid, phases, alphas, w2g=w2g, frame_steps=kept, state=self._state
        )
        return stats, kept

    def new_window(self):
        return SurfaceWindow(self.params.steps_per_rotation, self.params.kink_rotations)

    def window_from_arrays(self, arrays):
        names = ("h_min", "h_max", "frames", "phase", "alpha", "rpm")
        return SurfaceWindow(
            self.params.steps_per_rotation,
            self.params.kink_rotations,
            *(arrays[k] for k in names),
            rounds=int(arrays["rounds"]),
            regions=deque(arrays["regions"], maxlen=self.params.kink_rotations),
            flux=arrays.get("flux"),
        )

    def kernel_arrays(self):
        return self._state.arrays()

    def restore_kernel(self, arrays):
        self._state.restore(arrays)

    def region(self, window):
        """The fluid-like region around the axis in the window's last rotation."""
        g = self.grid
        # A cell that moved by less than the threshold's share of a cell in a rotation only creeps (the
        # projection rule leaves bonds at their bounds, which the turning band nudges: docs/model.md).
        threshold = self.params.fluid_threshold
        fluid = kinks.fluid_between(window.h_min, window.h_max, threshold, g.mask, floor=threshold * g.spacing)
        return kinks2d.axis_region(fluid, g.x, g.y, g.mask)

    def push(self, window, observed, phase, alpha, rpm):
        """Push a batch into ``window``; after a full rotation, record its fluid-like region too."""
        window.push(observed, phase, alpha, rpm)
        if phase.shape[0] >= window.size:
            window.regions.append(self.region(window))

    def persistent(self, window):
        """The sand fluid-like in each rotation of the window (the kink's region), around the axis."""
        g = self.grid
        if not window.regions:
            return np.zeros_like(g.mask)
        return kinks2d.persistent_region(window.regions, g.x, g.y, g.mask)

    def circle(self, region):
        """``(radius, circle)``: 0 when ``region`` is empty (no kink), nan when it fills the container (no border)."""
        if not region.any():
            return 0.0, None
        circle = kinks2d.region_kink(region, self.grid.mask, self.grid.x, self.grid.y)
        return (np.nan, None) if circle is None else (circle.radius, circle)

    def rotation_kink(self, window):
        """The kink's circle after a full rotation; also the circle of that rotation's region alone."""
        radius, circle = self.circle(self.persistent(window))
        single, one = self.circle(window.regions[-1])
        return {
            "radius": float(radius),
            "residual": float("nan") if circle is None else circle.residual,
            "radius_single": float(single),
            "residual_single": float("nan") if one is None else one.residual,
            "rounds_max": window.rounds,
        }

    def kinks_at_end(self, window):
        """The live border (the kink's circle) and the circles of slope break frozen in the solid-like region
        outside it (:func:`sandspin.kinks2d.frozen_circles` on the last surface: the solid region does not
        move), each a whole circle (side 0)."""
        g = self.grid
        radius, _ = self.circle(self.persistent(window))
        border = [kinks.Kink(float(radius), 0, "border", float("nan"))] if radius > 0 else []
        frozen = kinks2d.frozen_circles(window.h_last, g.mask, g.x, g.y, radius)
        return border + [kinks.Kink(c.radius, 0, "frozen", c.jump_deg) for c in frozen]

    def segment_end(self, window):
        """The end of a segment: its kink, surface and the kink's fluid-like region."""
        return end_record(
            window,
            self.kinks_at_end(window),
            h_last=window.h_last.copy(),
            persistent=self.persistent(window).astype(np.int8),
        )

    @property
    def description(self):
        """The ``model`` attribute of a run's dataset: the rule that stepped it."""
        return rule_named(self.params.rule).description

    def dataset_variables(self, trace, schedule, to_R):
        """The surface's variables (:data:`OUTPUTS`): the last rotation's frames, the fluid-like region, the
        kink's circle."""
        g, last = self.grid, trace.window
        physical = schedule.physical
        length = {"units": unit(LENGTH, physical)}
        fluid = self.persistent(last)
        radius, circle = self.circle(fluid)
        nan = float("nan")
        x0, y0, residual, points = (
            (circle.x0, circle.y0, circle.residual, circle.n_points) if circle else (nan, nan, nan, 0)
        )
        outside = ~g.mask
        masked = lambda a: np.where(outside, np.nan, a)  # noqa: E731
        window = len(last.regions)
        extra = trace.history_extra
        flux = np.full((2, *g.mask.shape), np.nan) if last.flux is None else last.flux
        values = {
            "h": masked(last.frames),
            "h_initial": masked(trace.h_initial),
            "height_range": masked(last.h_max - last.h_min),
            "fluid": fluid.astype(np.int8),
            "fluid_rotations": (
                np.sum(list(last.regions), axis=0, dtype=np.int16) if window else np.zeros(g.mask.shape, np.int16)
            ),
            "mask": g.mask.astype(np.int8),
            "R_k": radius * to_R,
            "kink_x0": x0,
            "kink_y0": y0,
            "kink_residual": residual,
            "kink_points": points,
            "residual_history": np.array([e["residual"] for e in extra]),
            "R_k_single": np.array([e["radius_single"] for e in extra]) * np.asarray(trace.history_to_R),
            "rounds_max": np.array([e["rounds_max"] for e in extra], dtype=np.int64),
            "flux_x": masked(flux[0]),
            "flux_y": masked(flux[1]),
            "h_end": np.stack([masked(e["h_last"]) for e in trace.ends]),
            "fluid_end": np.stack([e["persistent"] for e in trace.ends]),
        }
        if physical:
            values["r_k"] = radius
        data = variables(OUTPUTS, values, physical, window=window)
        coords = {
            "x": ("x", g.x, {"long_name": "x in the bucket's frame, from the axis", "axis": "X", **length}),
            "y": ("y", g.y, {"long_name": "y in the bucket's frame, from the axis", "axis": "Y", **length}),
        }
        mass0 = trace.h_initial[g.mask].sum()
        attrs = {
            "mass_drift": float((last.h_last[g.mask].sum() - mass0) / mass0) if mass0 else 0.0,
            "kink_window": window,
            "kink": "none" if circle is None else "circle",
            "frame_convention": "phase 90 deg puts +x highest; the bucket turns anticlockwise seen from above",
        }
        return data, coords, attrs

    @staticmethod
    def grid_memory(params, cells, frames):
        """``(bytes, what, steps ratio)`` of the grid (:func:`sandspin.budget.estimate`): cells and kept frames,
        not every step (ratio 0)."""
        detail = f"{cells:.0f} cells" + (f" and {frames} frames" if frames else "")
        return (SURFACE_CELL + 8.0 * (frames + 1)) * cells, detail, 0.0

    @staticmethod
    def summary(ds):
        """The whole surface's part of :func:`sandspin.simulate.summary` beyond :data:`OUTPUTS`: the circle, its
        window, the container, the mass drift, the fluid-like share and the history."""
        circle = ds.attrs["kink"] != "none"
        return {
            "kink": str(ds.attrs["kink"]),
            "kink_centre": [json_number(ds.kink_x0), json_number(ds.kink_y0)] if circle else None,
            "kink_window": int(ds.attrs["kink_window"]),
            "container": "disk" if ds.attrs["box"] == "none" else "rectangle",
            "mass_drift": json_number(ds.attrs["mass_drift"]),
            "fluid_fraction": json_number(ds.fluid.sum() / ds["mask"].sum()),
            "R_k_history": [json_number(v) for v in ds.R_k_history.values],
        }

    @staticmethod
    def describe(summary):
        """The first line of ``sandspin run``'s text: the kink's circle, or that there is none."""
        if summary["kink"] == "none":
            return "no kink: the axis is solid-like"
        x0, y0 = summary["kink_centre"]
        return (
            f"kink circle {kink_size_text(summary)} centred at ({x0:.3g}, {y0:.3g}), "
            f"residual {100 * summary['kink_residual']:.1f} % "
            f"(sand fluid-like in each of the last {summary['kink_window']} rotations)"
        )

    @staticmethod
    def end_profiles(ds):
        """``(x, h_end, fluid_end)`` along the row y = 0 at the end of each segment, inside the container only."""
        row = int(np.argmin(np.abs(ds.y.values)))
        inside = ds["mask"].values[row].astype(bool)
        return ds.x.values[inside], ds.h_end.values[:, row, inside], ds.fluid_end.values[:, row, inside].astype(bool)
