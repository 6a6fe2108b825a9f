"""What every surface model shares: the rotation, the stopping rule, the checks; and the whole surface's own options.

:class:`ModelOptions` is the base of every run's parameters (1D and 2D,
dimensionless and physical); its subclasses in :mod:`sandspin.params.runs`
add the tilt, the material and the grid. :class:`SurfaceOptions` adds what
only the whole-surface (2D) automaton has: the container's shape, where the
axis is, the neighbours of a cell and the stopping margin.
"""

import math
from abc import ABC, abstractmethod
from dataclasses import InitVar, asdict, dataclass, field, fields
from typing import ClassVar

from .._validate import ParameterError, check_choice, check_int, check_number
from ..theory import BETA_CHOICES
from .geometry import Container, Diameter

INIT_CHOICES = ("tilt", "spin-then-tilt")
BACKWARD_CHOICES = ("front", "next-but-one")
NEIGHBOURS = (4, 8)


@dataclass(frozen=True)
class ModelOptions(ABC):
    """The automaton's choices, shared by every model, dimensionless or physical.

    Subclasses say where the model lives (:attr:`geometry`, :attr:`spacing`)
    and what it is (:attr:`dimensions`: 1 for the paper's diameter, 2 for the
    whole surface).

    Parameters
    ----------
    dphi_deg : float
        Rotation per step, degrees (paper: π/3·10⁻² rad = 0.6°).
    beta : {"radial", "eq6"}
        Which β centres the band of Eq. 3 (docs/model.md).
    backward : {"front", "next-but-one"}
        Where backward propagation puts the excess of an uphill site.
    min_rotations : int
        Fewest rotations of a segment that runs until the kink is steady.
    steady_rotations : int
        Consecutive rotations over which the kink radius must stay within ``steady_tol``.
    steady_tol : float or None
        Allowed drift of the kink radius, in the run's length unit; ``None``
        means one grid spacing.
    phase0_deg : float
        Phase at which the recorded diameter starts (90: its ``R > 0`` end is highest).
    fluid_threshold : float
        A site is fluid-like when its height range over a rotation exceeds this
        fraction of the largest range on the surface.
    slope_tol : float
        Slack on the band when checking stability (slope units).
    max_sweeps : int
        Bound on the relaxation sweeps of one step before the run fails.
    theta_start, theta_stop : float or None
        The two angles of the rule (docs/model.md, "Two angles"), degrees,
        ``0 < theta_stop <= theta_start < 90``: a bond topples when it
        leaves the band of ``theta_start`` and stops in that of
        ``theta_stop``. ``None`` takes the default: the material's own
        (physical runs), else ``theta_f``. Both equal to ``theta_f`` is the
        paper's rule. Read the angles in force from :attr:`angles` (results:
        the attributes ``start_angle`` and ``stop_angle``).
    """

    #: 1 for the diameter (the paper's automaton), 2 for the whole surface.
    dimensions: ClassVar[int] = 1

    # The metadata of each field (help, unit, flag, choices, ...) is what the command line shows and takes:
    # sandspin.params.metadata.
    dphi_deg: float = field(default=0.6, metadata={"help": "rotation per step", "unit": "degrees"})
    beta: str = field(default="radial", metadata={"help": "which beta centres the band", "choices": BETA_CHOICES})
    backward: str = field(default="front", metadata={"help": "backward propagation", "choices": BACKWARD_CHOICES})
    min_rotations: int = field(
        default=3, metadata={"help": "fewest rotations of a segment that runs until steady", "sweep_only": True}
    )
    steady_rotations: int = field(
        default=3,
        metadata={"help": "rotations over which the kink radius must stay within steady_tol", "sweep_only": True},
    )
    steady_tol: float | None = field(
        default=None,
        metadata={
            "help": "allowed drift of the kink radius, in the run's length unit (physical runs: m)",
            "default_help": "default: one grid spacing",
            "sweep_only": True,
        },
    )
    phase0_deg: float = field(
        default=90.0,
        metadata={"help": "phase at which the recorded diameter starts", "unit": "degrees", "sweep_only": True},
    )
    fluid_threshold: float = field(
        default=0.01,
        metadata={
            "help": "a site is fluid-like when its height range over a rotation exceeds this share of the largest",
            "sweep_only": True,
        },
    )
    slope_tol: float = field(
        default=1e-10, metadata={"help": "slack on the band when checking stability, slope units", "sweep_only": True}
    )
    max_sweeps: int = field(
        default=100_000,
        metadata={"help": "most relaxation sweeps of one step before the run fails", "sweep_only": True},
    )
    theta_start: float | None = field(
        default=None,
        metadata={
            "help": "two angles: a slope topples past this angle",
            "unit": "degrees",
            "default_help": "default theta_f",
        },
    )
    theta_stop: float | None = field(
        default=None,
        metadata={
            "help": "two angles: an avalanche stops at this angle",
            "unit": "degrees",
            "default_help": "default theta_f",
        },
    )

    def __post_init__(self):
        self._set("dphi_deg", check_number("dphi_deg", self.dphi_deg, 0.0, 90.0, low_open=True, unit="degrees"))
        check_choice("beta", self.beta, BETA_CHOICES)
        check_choice("backward", self.backward, BACKWARD_CHOICES)
        self._set("min_rotations", check_int("min_rotations", self.min_rotations, 1))
        self._set("steady_rotations", check_int("steady_rotations", self.steady_rotations, 2))
        if self.steady_tol is not None:
            self._set("steady_tol", check_number("steady_tol", self.steady_tol, 0.0, math.inf))
        self._set("phase0_deg", check_number("phase0_deg", self.phase0_deg, -math.inf, math.inf))
        self._set("fluid_threshold", check_number("fluid_threshold", self.fluid_threshold, 0.0, 1.0, True, True))
        self._set("slope_tol", check_number("slope_tol", self.slope_tol, 0.0, math.inf))
        self._set("max_sweeps", check_int("max_sweeps", self.max_sweeps, 1))
        self._check_angles()

    def _check_angles(self):
        """Validate ``theta_start`` and ``theta_stop`` against each other (``theta_f`` is already checked)."""
        for name in ("theta_start", "theta_stop"):
            if getattr(self, name) is not None:
                self._set(name, check_number(name, getattr(self, name), 0.0, 90.0, True, True, "degrees"))
        start, stop = self.angles
        if stop > start:
            given = "theta_stop" if self.theta_stop is not None else "theta_start"
            value = stop if given == "theta_stop" else start
            allowed = f"theta_stop <= theta_start (here {stop:g} > {start:g}, degrees)"
            raise ParameterError(f"{given} = {value:g} is out of range: allowed {allowed}", given, value, allowed)

    def _default_angles(self):
        """``(θ_start, θ_stop)`` where none is given: ``theta_f`` for both (physical runs: the material's)."""
        return self.theta_f, self.theta_f

    @property
    def angles(self):
        """``(θ_start, θ_stop)`` in force, degrees: those given, else :meth:`_default_angles`."""
        start, stop = self._default_angles()
        start = start if self.theta_start is None else self.theta_start
        stop = stop if self.theta_stop is None else self.theta_stop
        return start, stop

    @property
    def two_angles(self):
        """Whether the rule has two angles (``θ_stop < θ_start``)."""
        start, stop = self.angles
        return stop < start

    def _set(self, name, value):
        object.__setattr__(self, name, value)

    @property
    @abstractmethod
    def spacing(self):
        """Grid spacing in the run's length unit."""

    @property
    @abstractmethod
    def half_width(self):
        """Distance from the axis to the wall of the diameter, in the run's length unit."""

    @property
    def geometry(self):
        """Where the model lives (:mod:`sandspin.params.geometry`), lengths in the run's unit."""
        return Diameter(self.half_width)

    @property
    def n(self):
        """Sites on each side of the axis along the diameter: ``r_i = i Δr`` for ``i = -n … n``."""
        return Diameter(self.half_width).n(self.spacing)

    @property
    def n_sites(self):
        return 2 * self.n + 1

    @property
    def steps_per_rotation(self):
        """Steps of one rotation, ``round(360 / dphi_deg)``; δφ is then exactly ``360°/steps``."""
        return max(1, round(360.0 / self.dphi_deg))

    @property
    def kink_tolerance(self):
        """The drift of the kink radius between rotations that still counts as steady."""
        return self.spacing if self.steady_tol is None else self.steady_tol

    def replace(self, **changes):
        """A copy with ``changes`` applied (and validated)."""
        return _replaced(self, changes)

    def _repr_html_(self):
        """A table of the parameters for a notebook: each one's value, unit and what it is."""
        from .._html import table

        value = lambda v: getattr(v, "name", v)  # noqa: E731  (a material by its name)
        rows = [
            (f.name, value(getattr(self, f.name)), f.metadata.get("unit", ""), f.metadata.get("help", ""))
            for f in fields(self)
            if f.init
        ]
        return table(type(self).__name__, ("parameter", "value", "unit", "what"), rows)

    def as_attrs(self):
        """The parameters as NetCDF-safe attributes (``None`` becomes ``"none"``).

        ``start_angle`` and ``stop_angle`` add the two angles in force (:attr:`angles`), beside
        ``theta_start``/``theta_stop`` as given, which :meth:`from_attrs` reads back.
        """
        attrs = {k: ("none" if v is None else v) for k, v in asdict(self).items()}
        attrs["start_angle"], attrs["stop_angle"] = self.angles
        return attrs

    @classmethod
    def from_attrs(cls, attrs):
        """Rebuild the parameters stored by :meth:`as_attrs`."""
        return cls(**{f.name: _from_attr(attrs[f.name]) for f in fields(cls) if f.name in attrs})


def _replaced(params, changes):
    """``params`` with ``changes``: its fields only (``dataclasses.replace`` also reads the deprecated keywords)."""
    return type(params)(**{f.name: getattr(params, f.name) for f in fields(params) if f.init} | changes)


class _DeprecatedOption:
    """``params.line_map`` and ``params.stop_margin_deg`` of earlier versions: the rule's option, with a warning.

    On the class it is the keyword's default, ``None`` (what the dataclass reads).
    """

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, params, owner=None):
        if params is None:
            return None
        import warnings

        name = self.name
        warnings.warn(f"params.{name} is deprecated: read params.rule_options.{name}", DeprecationWarning, stacklevel=2)
        try:
            return getattr(params.rule_options, name)
        except AttributeError:
            raise AttributeError(f"rule = {params.rule!r} has no option {name!r}") from None


def _from_attr(v):
    """An attribute's value as the parameter it was: ``"none"`` is ``None``, NumPy values plain, lists tuples."""
    v = None if isinstance(v, str) and v == "none" else v
    if hasattr(v, "tolist"):  # NumPy scalars and arrays read back from NetCDF
        v = v.tolist()
    return tuple(v) if isinstance(v, list) else v


@dataclass(frozen=True)
class SurfaceOptions:
    """The options of the whole-surface (2D) automaton, mixed into its parameter classes.

    Parameters
    ----------
    box : (float, float) or None
        A rectangle of these sides along x and y instead of the disk (whose
        radius is the run's container radius), in the run's length unit
        (physical runs: cm). Its sides must be whole numbers of cells.
    axis : (float, float)
        Where the rotation axis pierces the container, from its centre:
        anywhere inside or on the wall (same unit as ``box``).
    neighbours : {4, 8}
        Bonds to the 4 cells beside a cell, or to the 8 around it.
    rule : str
        A rule of :data:`sandspin.models.surface.rules.RULES`.
        ``"projection"`` (default): each step moves the surface to the
        nearest one whose every bond lies in the band its direction allows
        (a sweeping process, :mod:`sandspin.models.surface.projection`).
        ``"bond-clip"``: the earlier rule, the 1D rules along every line with
        a cross slope (:mod:`sandspin.models.surface.bondclip`), kept for
        comparison; its kink radius moves with the grid (docs/model.md).
    rule_options : object or None
        The rule's own options (:class:`~sandspin.models.surface.projection.options.ProjectionOptions`,
        :class:`~sandspin.models.surface.bondclip.options.BondClipOptions`); ``None`` takes the rule's
        defaults. The keywords ``line_map`` and ``stop_margin_deg`` of earlier versions still make them,
        with a ``DeprecationWarning``.
    sideways : bool
        ``False`` lets each bond feel only the part of ``n_h`` in its own
        vertical plane, with no cross slope: along one row that is the 1D
        model (docs/model.md).
    kink_rotations : int
        The window of the kink: a cell is fluid-like if it moved in each of
        the last ``kink_rotations`` rotations of a segment (all of them if
        there are fewer). Avalanches at the border reach out intermittently;
        sand that flows in every rotation is what the 1D model calls
        fluid-like (docs/model.md).
    max_rounds : int
        Bound on the rounds of row and column relaxation in one step.
    steady_rotations : int
        As in :class:`ModelOptions`, with its own default: a 2D segment is steady when its kink has moved by less
        than ``steady_tol`` (one cell) over the last 20 rotations. The kink shrinks slowly for tens of rotations,
        by less than a cell a rotation; over 20 rotations the test stops Figure 1's run at rotation 55, 0.07 cells
        from its radius after 200 (docs/model.md, "It takes long to settle").
    """

    dimensions: ClassVar[int] = 2
    #: The length of ``box`` and ``axis`` in the run's unit (physical runs give them in cm).
    box_unit: ClassVar[float] = 1.0

    box: tuple | None = field(
        default=None, metadata={"help": "2D: a rectangle instead of the disk", "metavar": ("WIDTH", "HEIGHT")}
    )
    axis: tuple = field(
        default=(0.0, 0.0), metadata={"help": "2D: the axis from the container's centre", "metavar": ("X", "Y")}
    )
    neighbours: int = field(default=8, metadata={"help": "2D: bonds per cell, 4 or 8", "choices": NEIGHBOURS})
    rule: str = field(
        default="projection",
        metadata={
            "help": "2D: projection (default): each step the nearest stable surface; bond-clip: the earlier rule",
            "choices": lambda: tuple(_rules()),
        },
    )
    rule_options: object = None  # no help: the command line gives the rule's options one by one (their metadata)
    #: Deprecated keywords (one release): the rule's options of earlier versions, now in ``rule_options``.
    line_map: InitVar[str | None] = None
    stop_margin_deg: InitVar[float | None] = None
    sideways: bool = field(
        default=True,
        metadata={"help": "2D: False: each bond feels only the slope in its own vertical plane", "sweep_only": True},
    )
    kink_rotations: int = field(
        default=10,
        metadata={"help": "2D: kink: border of sand fluid-like in each of the last N rotations", "min": 1},
    )
    max_rounds: int = field(
        default=10_000,
        metadata={"help": "2D: most rounds of row and column relaxation in one step", "sweep_only": True},
    )
    steady_rotations: int = field(
        default=20,
        metadata={"help": "rotations over which the kink radius must stay within steady_tol", "sweep_only": True},
    )

    def _check_surface(self, radius, line_map=None, stop_margin_deg=None):
        """Validate the options; ``radius`` is the disk's (in the unit of ``box``); ``line_map`` and
        ``stop_margin_deg`` are the deprecated keywords."""
        set_ = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        deprecated = {k: v for k, v in (("line_map", line_map), ("stop_margin_deg", stop_margin_deg)) if v is not None}
        if deprecated:
            set_("rule_options", _rule_options_of(self, deprecated))
        set_("axis", _pair("axis", self.axis))
        if self.box is not None:
            set_("box", _pair("box", self.box))
        if self.beta != "radial":
            raise ValueError(
                f"beta = {self.beta!r} is not allowed in the 2D model: its band is Coulomb's cone (choose radial)"
            )
        if isinstance(self.neighbours, bool) or self.neighbours not in NEIGHBOURS:
            raise ValueError(f"neighbours = {self.neighbours!r} is not allowed: choose 4 or 8")
        set_("neighbours", int(self.neighbours))
        set_("rule_options", _rule_options(self))
        if not isinstance(self.sideways, bool) and type(self.sideways).__name__ != "bool_":
            raise ValueError(f"sideways = {self.sideways!r} is not allowed: choose True or False")
        set_("sideways", bool(self.sideways))
        set_("kink_rotations", check_int("kink_rotations", self.kink_rotations, 1))
        set_("max_rounds", check_int("max_rounds", self.max_rounds, 1))
        box = self._container(radius)
        if box.size < self.spacing / self.box_unit:
            raise ValueError(
                f"spacing = {self.spacing:g} is out of range: allowed at most the container's size, "
                f"{box.size * self.box_unit:g}"
            )
        box.scaled(self.box_unit).check_whole_cells(self.spacing)  # a rectangle must be whole cells: refuse it now

    def _container(self, radius):
        if self.box is None:
            return Container.disk(radius, *self.axis)
        return Container.rectangle(*self.box, *self.axis)

    @property
    def geometry(self):
        """The :class:`~sandspin.params.geometry.Container`, lengths in the run's unit."""
        return self._container(self.half_width / self.box_unit).scaled(self.box_unit)

    def as_attrs(self):
        """As :meth:`ModelOptions.as_attrs`; the rule's options are attributes of their own names."""
        attrs = super().as_attrs()
        del attrs["rule_options"]
        attrs.update(asdict(self.rule_options))
        attrs["sideways"] = int(self.sideways)
        attrs["axis"] = list(self.axis)
        attrs["box"] = "none" if self.box is None else list(self.box)
        return attrs

    @classmethod
    def from_attrs(cls, attrs):
        from ..models.surface.rules import rule_named

        attrs = dict(attrs)
        if "sideways" in attrs:
            attrs["sideways"] = bool(attrs["sideways"])
        options = rule_named(str(attrs.get("rule", cls.rule))).options
        kw = {f.name: _from_attr(attrs[f.name]) for f in fields(options) if f.name in attrs}
        return super().from_attrs({**attrs, "rule_options": options(**kw)})


def _rules():
    """The registered rules (:data:`sandspin.models.surface.rules.RULES`), imported when asked."""
    from ..models.surface.rules import RULES

    return RULES


def _rule_options_of(params, given):
    """The rule's options made from the deprecated keywords ``given``, with a ``DeprecationWarning``."""
    import warnings

    from ..models.surface.rules import rule_named

    kind = rule_named(params.rule).options
    names = ", ".join(f"{k}=" for k in given)
    warnings.warn(
        f"{names} is deprecated: give rule_options={kind.__name__}(...) (sandspin.models.surface)",
        DeprecationWarning,
        stacklevel=5,
    )
    if params.rule_options is not None:
        if all(getattr(params.rule_options, k, None) == v for k, v in given.items()):
            return params.rule_options  # dataclasses.replace passes both
        why = "give the rule's options once, in rule_options"
        name, value = next(iter(given.items()))
        raise ParameterError(f"{name} = {value!r} is not allowed with rule_options: {why}", name, value, why)
    own = {f.name for f in fields(kind)}
    for name, value in given.items():
        if name not in own and value != 0:  # the projection's stopping margin was 0, the only value it took
            allowed = f"0 with rule = {params.rule!r} (it is an option of another rule)"
            raise ParameterError(f"{name} = {value:g} is out of range: allowed {allowed}", name, value, allowed)
    return kind(**{k: v for k, v in given.items() if k in own})


def _rule_options(params):
    """The rule's options of ``params``: those given (checked to be the rule's), else the rule's defaults."""
    from ..models.surface.rules import rule_named

    kind = rule_named(params.rule).options
    given = params.rule_options
    if given is None:
        given = kind()
    elif type(given) is not kind:
        allowed = f"{kind.__name__} with rule = {params.rule!r}"
        raise ParameterError(
            f"rule_options = {given!r} is not allowed: give {allowed}", "rule_options", repr(given), allowed
        )
    return given.check(params)


# Read on an instance, the deprecated keywords give the rule's option (set after the dataclass read the defaults).
for _name in ("line_map", "stop_margin_deg"):
    setattr(SurfaceOptions, _name, _DeprecatedOption())
    SurfaceOptions.__dict__[_name].__set_name__(SurfaceOptions, _name)


def _pair(name, value):
    """``value`` as a pair of finite floats, or a message naming ``name``."""
    try:
        x, y = value
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is not allowed: give two numbers") from None
    return (check_number(name, x, -math.inf, math.inf), check_number(name, y, -math.inf, math.inf))
