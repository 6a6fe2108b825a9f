"""Where a model lives: the geometry of the surface, apart from the dynamics.

A :class:`Diameter` is the paper's one line of sites across the bucket; a
:class:`Container` is the whole surface seen from above, a disk or a
rectangle with the rotation axis anywhere inside it or on its wall. Lengths
are in the run's unit (``g/ω²`` for a dimensionless run, metres for a
physical one); the parameter classes build the geometry of a run
(:attr:`sandspin.params.ModelOptions.geometry`).

Examples
--------
>>> Diameter(4.0).radii(0.5).tolist()
[-4.0, -3.5, -3.0, -2.5, -2.0, -1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0]
>>> Container.rectangle(4, 2, axis_x=-2).axis_on_wall
True
>>> Container.disk(1.0, axis_x=1.5)
Traceback (most recent call last):
...
ValueError: axis_x, axis_y = (1.5, 0) is out of range: allowed a point inside or on the wall of the disk of radius 1
"""

import math
from dataclasses import dataclass, replace

import numpy as np

from .._validate import check_choice, check_number


@dataclass(frozen=True)
class Diameter:
    """The sites ``r_i = i Δr`` for ``i = -n … n`` along a diameter, ``n Δr <= half_width``.

    Parameters
    ----------
    half_width : float
        Distance from the axis to the wall.
    """

    half_width: float

    def n(self, spacing):
        """Sites on each side of the axis."""
        return int(math.floor(self.half_width / spacing + 1e-9))

    def radii(self, spacing):
        """Signed positions of the sites."""
        return np.arange(-self.n(spacing), self.n(spacing) + 1) * spacing

    @property
    def size(self):
        """The distance across: the diameter."""
        return 2 * self.half_width

    def scaled(self, factor):
        """The same geometry with lengths multiplied by ``factor`` (e.g. cm to m)."""
        return Diameter(self.half_width * factor)

    def cell_estimate(self, spacing):
        """About how many sites a grid of ``spacing`` has, as a float (an absurd grid gives no overflow)."""
        return self.size / spacing + 1.0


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

    def scaled(self, factor):
        """The same container with every length multiplied by ``factor`` (e.g. cm to m)."""
        return replace(
            self,
            radius=self.radius * factor,
            width=self.width * factor,
            height=self.height * factor,
            axis_x=self.axis_x * factor,
            axis_y=self.axis_y * factor,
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

    def cell_estimate(self, dR):
        """About how many cells (the frame included) a grid of spacing ``dR`` has, as a float: an absurd grid
        is an estimate too, not an overflow."""
        if self.shape == "disk":
            across = self.size / dR
            return (across + 3.0) * (across + 3.0)  # not **, which raises on overflow
        return (self.width / dR + 2.0) * (self.height / dR + 2.0)

    def cells(self, dR):
        """``(mask, x_off, y_off)`` of a grid of spacing ``dR`` (see :class:`~sandspin.models.surface.grid.Grid`).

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

    def check_whole_cells(self, dR):
        """Refuse a rectangle whose sides are not whole numbers of cells of ``dR``, without making its grid
        (a huge box is refused for its memory later, not allocated here)."""
        if self.shape == "rectangle":
            for name in ("width", "height"):
                self._whole_cells(name, dR)

    def _whole_cells(self, name, dR):
        cells = getattr(self, name) / dR
        if abs(cells - round(cells)) > 1e-6 or round(cells) < 1:
            raise ValueError(
                f"{name} = {getattr(self, name):g} is not allowed: it must be a whole number of cells of dR = {dR:g}"
            )
        return round(cells)
