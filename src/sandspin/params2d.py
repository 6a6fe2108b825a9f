"""Validated, frozen parameters of the 2D surface automaton (lengths in units of ``g/ω²``).

Examples
--------
>>> p = SurfaceParams(alpha=45)
>>> p.container.shape, p.container.radius, p.steps_per_rotation
('disk', 3.5, 600)
>>> Container.rectangle(4, 2, axis_x=-2).axis_on_wall
True
>>> Container.disk(1.0, axis_x=1.5)
Traceback (most recent call last):
...
ValueError: axis_x, axis_y = (1.5, 0) is out of range: allowed a point inside or on the wall of the disk of radius 1
"""

import math
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from ._validate import check_choice, check_int, check_number
from .params import BACKWARD_CHOICES, INIT_CHOICES

SHAPES = ("disk", "rectangle")


@dataclass(frozen=True)
class Container:
    """A container seen from above, and where the rotation axis pierces it.

    Parameters
    ----------
    shape : {"disk", "rectangle"}
    radius : float
        The disk's radius.
    width, height : float
        The rectangle's sides along x and y.
    axis_x, axis_y : float
        The axis relative to the container's centre: anywhere inside it or on
        its wall.
    """

    shape: str = "disk"
    radius: float = 3.5
    width: float = 4.0
    height: float = 4.0
    axis_x: float = 0.0
    axis_y: float = 0.0

    def __post_init__(self):
        check_choice("shape", self.shape, SHAPES)
        for name in ("radius", "width", "height"):
            object.__setattr__(self, name, check_number(name, getattr(self, name), 0.0, math.inf, low_open=True))
        ax = check_number("axis_x", self.axis_x, -math.inf, math.inf)
        ay = check_number("axis_y", self.axis_y, -math.inf, math.inf)
        object.__setattr__(self, "axis_x", ax)
        object.__setattr__(self, "axis_y", ay)
        if self.shape == "disk":
            inside, what = math.hypot(ax, ay) <= self.radius * (1 + 1e-12), f"disk of radius {self.radius:g}"
        else:
            inside = abs(ax) <= self.width / 2 * (1 + 1e-12) and abs(ay) <= self.height / 2 * (1 + 1e-12)
            what = f"{self.width:g} x {self.height:g} rectangle"
        if not inside:
            raise ValueError(
                f"axis_x, axis_y = ({ax:g}, {ay:g}) is out of range: "
                f"allowed a point inside or on the wall of the {what}"
            )

    @classmethod
    def disk(cls, radius, axis_x=0.0, axis_y=0.0):
        return cls("disk", radius=radius, axis_x=axis_x, axis_y=axis_y)

    @classmethod
    def rectangle(cls, width, height, axis_x=0.0, axis_y=0.0):
        return cls("rectangle", width=width, height=height, axis_x=axis_x, axis_y=axis_y)

    @property
    def axis_on_wall(self):
        """True when the axis lies on the container's wall."""
        if self.shape == "disk":
            return math.isclose(math.hypot(self.axis_x, self.axis_y), self.radius)
        return math.isclose(abs(self.axis_x), self.width / 2) or math.isclose(abs(self.axis_y), self.height / 2)

    @property
    def size(self):
        """The smallest distance across: the disk's diameter or the rectangle's shorter side."""
        return 2 * self.radius if self.shape == "disk" else min(self.width, self.height)

    def cells(self, dR):
        """``(mask, x_off, y_off)`` of a grid of spacing ``dR`` (see :class:`~sandspin.models.automaton2d.Grid`).

        A disk's cells are centred on multiples of ``dR`` from the axis (the
        axis is a cell centre, as the 1D model's ``R = 0`` site). A rectangle's
        sides must be whole numbers of cells, its walls fall between cells,
        and the axis sits at a cell centre or on a cell edge, whichever is
        nearer.
        """
        if self.shape == "disk":
            cx, cy = -self.axis_x, -self.axis_y  # the disk's centre, seen from the axis
            lo_x = math.floor((cx - self.radius) / dR + 1e-9)
            lo_y = math.floor((cy - self.radius) / dR + 1e-9)
            nx = math.floor((cx + self.radius) / dR + 1e-9) - lo_x + 1
            ny = math.floor((cy + self.radius) / dR + 1e-9) - lo_y + 1
            x_off, y_off = float(lo_x - 1), float(lo_y - 1)
            x = (np.arange(nx + 2) + x_off) * dR
            y = (np.arange(ny + 2) + y_off) * dR
            mask = (x[None, :] - cx) ** 2 + (y[:, None] - cy) ** 2 <= self.radius**2 * (1 + 1e-9)
            mask[[0, -1], :] = mask[:, [0, -1]] = False
            return mask, x_off, y_off
        nx, ny = (self._whole_cells(name, dR) for name in ("width", "height"))
        # The axis in cells from the lower-left corner, rounded to a half cell.
        ax = round(2 * (self.axis_x + self.width / 2) / dR) / 2
        ay = round(2 * (self.axis_y + self.height / 2) / dR) / 2
        mask = np.zeros((ny + 2, nx + 2), dtype=bool)
        mask[1:-1, 1:-1] = True
        return mask, -0.5 - ax, -0.5 - ay

    def _whole_cells(self, name, dR):
        cells = getattr(self, name) / dR
        if abs(cells - round(cells)) > 1e-6 or round(cells) < 1:
            raise ValueError(
                f"{name} = {getattr(self, name):g} is not allowed: it must be a whole number of cells of dR = {dR:g}"
            )
        return round(cells)

    def contains(self, x, y):
        """Whether the points ``(x, y)`` (relative to the axis) lie inside the container."""
        px, py = np.asarray(x) + self.axis_x, np.asarray(y) + self.axis_y
        if self.shape == "disk":
            return px**2 + py**2 <= self.radius**2
        return (np.abs(px) <= self.width / 2) & (np.abs(py) <= self.height / 2)


@dataclass(frozen=True)
class SurfaceParams:
    """One run of the 2D surface automaton.

    Parameters
    ----------
    alpha, theta_f : float
        Tilt and angle of internal friction, degrees, as in
        :class:`~sandspin.params.RunParams`.
    dR : float
        Grid spacing of the square grid (default 0.05: 141 cells across the
        default disk).
    container : Container
        The container and the axis (default: a disk of radius 3.5 about its
        centre, wide enough for the 2D kink at 45°, which lies near R = 1.8).
    init : {"tilt", "spin-then-tilt"}
        Preparation, as in 1D.
    rotations : int
        Rotations at the final tilt (default 30: at α = 45° the kink's radius
        settles within about 5, the shape of its border within 20;
        docs/model.md).
    kink_rotations : int
        The window of the kink: a cell is fluid-like if it moved (height range
        above ``fluid_threshold`` of the largest) in each of the last
        ``kink_rotations`` rotations (all of them if there are fewer). Avalanches
        at the border reach out intermittently; sand that flows in every
        rotation is what the 1D model calls fluid-like (docs/model.md).
    tilt_rotations : int
        Rotations spent tilting in preparation (b).
    fill : float
        Mean height above the bucket's bottom plane.
    dphi_deg, phase0_deg, backward, slope_tol, fluid_threshold
        As in :class:`~sandspin.params.ModelOptions`.
    stop_margin_deg : float
        An avalanche stops at ``theta_f - stop_margin_deg``: a bond is unstable
        outside the band of θ_f and is relaxed to the band of the stopping
        angle, the gap between a pile's angle of maximum stability and its
        angle of repose. ``0`` makes bonds exactly marginal, as in 1D; without
        a gap the 2D rule cycles (docs/model.md).
    neighbours : {4, 8}
        Bonds to the 4 cells beside a cell, or to the 8 around it (the
        diagonals too).
    sideways : bool
        ``False`` lets each bond feel only the part of ``n_h`` in its own
        vertical plane, with no cross slope: along one row that is the 1D
        model (docs/model.md).
    max_rounds : int
        Bound on the rounds of row and column relaxation in one step.
    max_sweeps : int
        Bound on the sweeps of one line's relaxation.
    """

    alpha: float = 45.0
    theta_f: float = 34.0
    dR: float = 0.05
    container: Container = field(default_factory=Container)
    init: str = "tilt"
    rotations: int = 30
    kink_rotations: int = 10
    tilt_rotations: int = 10
    fill: float = 2.0
    dphi_deg: float = 0.6
    phase0_deg: float = 90.0
    backward: str = "front"
    slope_tol: float = 1e-10
    fluid_threshold: float = 0.01
    stop_margin_deg: float = 2.0
    neighbours: int = 8
    sideways: bool = True
    max_rounds: int = 10_000
    max_sweeps: int = 100_000

    def __post_init__(self):
        s = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        s("alpha", check_number("alpha", self.alpha, 0.0, 90.0, high_open=True, unit="degrees"))
        s("theta_f", check_number("theta_f", self.theta_f, 0.0, 90.0, True, True, "degrees"))
        s("dR", check_number("dR", self.dR, 0.0, math.inf, low_open=True))
        if not isinstance(self.container, Container):
            raise ValueError(f"container = {self.container!r} is not allowed: give a sandspin.params2d.Container")
        if self.container.size < self.dR:
            raise ValueError(
                f"dR = {self.dR:g} is out of range: allowed dR <= {self.container.size:g} (the container's size)"
            )
        check_choice("init", self.init, INIT_CHOICES)
        check_int("rotations", self.rotations, 1)
        check_int("kink_rotations", self.kink_rotations, 1)
        check_int("tilt_rotations", self.tilt_rotations, 0)
        s("fill", check_number("fill", self.fill, -math.inf, math.inf))
        s("dphi_deg", check_number("dphi_deg", self.dphi_deg, 0.0, 90.0, low_open=True, unit="degrees"))
        s("phase0_deg", check_number("phase0_deg", self.phase0_deg, -math.inf, math.inf))
        check_choice("backward", self.backward, BACKWARD_CHOICES)
        s("slope_tol", check_number("slope_tol", self.slope_tol, 0.0, math.inf))
        s("fluid_threshold", check_number("fluid_threshold", self.fluid_threshold, 0.0, 1.0, True, True))
        s(
            "stop_margin_deg",
            check_number("stop_margin_deg", self.stop_margin_deg, 0.0, self.theta_f, high_open=True, unit="degrees"),
        )
        if self.neighbours not in (4, 8):
            raise ValueError(f"neighbours = {self.neighbours!r} is not allowed: choose 4 or 8")
        if not isinstance(self.sideways, bool | np.bool_):
            raise ValueError(f"sideways = {self.sideways!r} is not allowed: choose True or False")
        s("sideways", bool(self.sideways))
        check_int("max_rounds", self.max_rounds, 1)
        check_int("max_sweeps", self.max_sweeps, 1)

    @property
    def steps_per_rotation(self):
        return max(1, round(360.0 / self.dphi_deg))

    def replace(self, **changes):
        return replace(self, **changes)

    def as_attrs(self):
        """NetCDF-safe attributes: the container's fields prefixed ``container_``, booleans as 0/1."""
        attrs = {k: v for k, v in asdict(self).items() if k != "container"}
        attrs["sideways"] = int(self.sideways)
        attrs.update({f"container_{k}": v for k, v in asdict(self.container).items()})
        return attrs

    @classmethod
    def from_attrs(cls, attrs):
        """Rebuild the parameters stored by :meth:`as_attrs`."""
        names = {f for f in cls.__dataclass_fields__ if f != "container"}
        kw = {k: (v.item() if hasattr(v, "item") else v) for k, v in attrs.items() if k in names}
        kw["sideways"] = bool(kw.get("sideways", True))
        box = {
            k[len("container_") :]: (v.item() if hasattr(v, "item") else v)
            for k, v in attrs.items()
            if k.startswith("container_")
        }
        return cls(container=Container(**box), **kw)
