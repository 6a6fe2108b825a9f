"""The parameters of a run: dimensionless or in physical units, on a diameter or on the whole surface.

Every default lives here, once: the CLI, the figures and the docs read them
from these classes. Angles are degrees.

==========================  ===========================  ==============================
                            diameter (1D, the paper's)   whole surface (2D)
==========================  ===========================  ==============================
lengths in ``g/ω²``         :class:`RunParams`            :class:`SurfaceParams`
cm, mm, rpm (a schedule)    :class:`ExperimentParams`     :class:`SurfaceExperimentParams`
==========================  ===========================  ==============================

All four share :class:`~sandspin.params.options.ModelOptions`; the 2D ones
add :class:`~sandspin.params.options.SurfaceOptions`.

Examples
--------
>>> p = RunParams(alpha=45)
>>> p.n_sites, p.steps_per_rotation
(801, 600)
>>> RunParams(alpha=95)
Traceback (most recent call last):
...
sandspin._validate.ParameterError: alpha = 95 is out of range: allowed 0 <= alpha < 90 (degrees)
>>> e = ExperimentParams()
>>> e.material.name, e.theta_f, e.n_sites
('sand', 34.0, 351)
>>> s = SurfaceParams()
>>> s.geometry.shape, s.geometry.radius, s.dR, s.max_rotations
('disk', 3.5, 0.05, 200)
"""

import math
from dataclasses import dataclass, field, fields

from .._validate import ParameterError, check_choice, check_int, check_number
from ..materials import MATERIALS, Material, material
from .options import INIT_CHOICES, ModelOptions, SurfaceOptions, _replaced
from .units import CM, MM, STANDARD_GRAVITY

#: The metadata of ``theta_f``, which both the dimensionless and the physical classes declare.
_THETA_F = {
    "help": "angle of internal friction",
    "unit": "degrees",
    "default_help": "default: {default}, or the material's",
}


@dataclass(frozen=True)
class RunParams(ModelOptions):
    """One run of the paper's automaton along a diameter of the bucket, in units of ``g/ω²``.

    Parameters
    ----------
    alpha : float
        Tilt of the rotation axis from the vertical, degrees, ``0 <= alpha < 90``.
    theta_f : float
        Angle of internal friction, degrees, ``0 < theta_f < 90`` (sand: 34).
    init : {"tilt", "spin-then-tilt"}
        Preparation (Fig. 5): (a) tilt the bucket, then spin; (b) spin upright
        with a conical heap, then tilt slowly to ``alpha``.
    dR : float
        Grid spacing of ``R = r ω²/g`` (paper: 0.01).
    R_max : float
        Half width of the container; sites run over ``|R| <= R_max`` (paper: 4).
    max_rotations : int
        Most rotations at the final tilt (at least 1); the run stops earlier
        once the kink radius has stopped moving (:class:`ModelOptions`), but
        never before ``min_rotations``.
    tilt_rotations : int
        Rotations spent tilting from 0 to ``alpha`` in preparation (b).
    fill : float
        Mean height of the surface above the bucket's bottom plane.
    **options
        The :class:`ModelOptions`.
    """

    alpha: float = field(default=45.0, metadata={"help": "tilt", "unit": "degrees", "schedule": True})
    theta_f: float = field(default=34.0, metadata=_THETA_F)
    init: str = field(
        default="tilt", metadata={"help": "preparation of Fig. 5", "choices": INIT_CHOICES, "schedule": True}
    )
    dR: float = field(default=0.01, metadata={"help": "dimensionless runs: grid spacing of R = r omega^2/g"})
    R_max: float = field(default=4.0, metadata={"help": "dimensionless runs: container radius"})
    max_rotations: int = field(
        default=60,
        metadata={
            "help": "most rotations until steady",
            "flag": ("--rotations", "--max-rotations"),  # --max-rotations: the parameter's name, as a sweep gives it
            "min": 1,
            "schedule": True,
        },
    )
    tilt_rotations: int = field(
        default=10,
        metadata={
            "help": "rotations spent tilting from 0 to alpha in preparation spin-then-tilt",
            "schedule": True,
            "sweep_only": True,
        },
    )
    fill: float = field(
        default=4.0, metadata={"help": "mean height of the surface above the bucket's bottom", "sweep_only": True}
    )

    def __post_init__(self):
        self._set("alpha", check_number("alpha", self.alpha, 0.0, 90.0, high_open=True, unit="degrees"))
        self._set("theta_f", check_number("theta_f", self.theta_f, 0.0, 90.0, True, True, "degrees"))
        check_choice("init", self.init, INIT_CHOICES)
        self._set("dR", check_number("dR", self.dR, 0.0, math.inf, low_open=True))
        self._set("R_max", check_number("R_max", self.R_max, self.dR, math.inf))
        super().__post_init__()
        # Fewer than min_rotations is a run that turns them all (it cannot be called steady sooner), as on the
        # command line: both take one rotation and more.
        self._set("max_rotations", check_int("max_rotations", self.max_rotations, 1))
        self._set("tilt_rotations", check_int("tilt_rotations", self.tilt_rotations, 0))
        self._set("fill", check_number("fill", self.fill, -math.inf, math.inf))

    @property
    def spacing(self):
        return self.dR

    @property
    def half_width(self):
        return self.R_max


@dataclass(frozen=True)
class ExperimentParams(ModelOptions):
    """A bucket of a granular material in physical units; tilt and ω come from a schedule.

    Parameters
    ----------
    radius_cm : float
        Inner radius of the container, cm (the paper's beaker: 10.5 cm across).
    dr_mm : float
        Grid spacing along the diameter, mm (default: about one grain of sand).
    material : str or Material
        A name from :data:`sandspin.materials.MATERIALS` or a :class:`Material`.
    theta_f : float or None
        Angle of internal friction, degrees; ``None`` takes the material's.
        Required for a material without one (sugar).
    fill_cm : float
        Mean height of the surface above the bottom, cm (only shifts the profile).
    g : float
        Gravitational acceleration, m/s².
    **options
        The :class:`ModelOptions`; ``steady_tol`` is in metres.

    After validation ``material`` is a :class:`Material` and ``theta_f`` a number.
    """

    radius_cm: float = field(default=5.25, metadata={"help": "physical runs: container radius", "unit": "cm"})
    dr_mm: float = field(default=0.3, metadata={"help": "physical runs: grid spacing", "unit": "mm"})
    material: str | Material = field(
        default="sand",
        metadata={
            "help": "sand, silica-gel or sugar (see: sandspin materials; default {default}; "
            "a dimensionless run takes its angles)"
        },
    )
    theta_f: float | None = field(default=None, metadata=_THETA_F)
    fill_cm: float = field(
        default=6.0,
        metadata={
            "help": "physical runs: mean height of the surface above the bottom",
            "unit": "cm",
            "sweep_only": True,
        },
    )
    g: float = field(
        default=STANDARD_GRAVITY,
        metadata={"help": "physical runs: gravitational acceleration", "unit": "m/s^2", "sweep_only": True},
    )

    def __post_init__(self):
        self._set("radius_cm", check_number("radius_cm", self.radius_cm, 0.0, math.inf, low_open=True, unit="cm"))
        self._set("dr_mm", check_number("dr_mm", self.dr_mm, 0.0, 10.0 * self.radius_cm, low_open=True, unit="mm"))
        mat = material(self.material)
        self._set("material", mat)
        if self.theta_f is None and mat.theta_f is None:
            raise ValueError(
                f"theta_f is required for material {mat.name!r}, which has none: "
                "give theta_f (degrees, 0 < theta_f < 90)"
            )
        theta_f = mat.theta_f if self.theta_f is None else self.theta_f
        self._set("theta_f", check_number("theta_f", theta_f, 0.0, 90.0, True, True, "degrees"))
        self._set("fill_cm", check_number("fill_cm", self.fill_cm, -math.inf, math.inf, unit="cm"))
        self._set("g", check_number("g", self.g, 0.0, math.inf, low_open=True, unit="m/s^2"))
        super().__post_init__()

    def replace(self, **changes):
        """A copy with ``changes`` applied; a new ``material`` brings its own angles unless they are given."""
        if "material" in changes and "theta_f" not in changes and self.theta_f == self.material.theta_f:
            changes["theta_f"] = None
        return _replaced(self, changes)

    def _default_angles(self):
        """The material's two angles when its ``theta_f`` is the run's, else ``theta_f`` for both."""
        if self.theta_f != self.material.theta_f:
            return self.theta_f, self.theta_f
        return self.material.angles

    @property
    def spacing(self):
        """Grid spacing, m."""
        return self.dr_mm * MM

    @property
    def half_width(self):
        """Container radius, m."""
        return self.radius_cm * CM

    def as_attrs(self):
        attrs = super().as_attrs()
        mat = attrs.pop("material")
        attrs["material"] = mat["name"]
        attrs.update({f"material_{k}": ("none" if v is None else v) for k, v in mat.items() if k != "name"})
        return attrs

    @classmethod
    def from_attrs(cls, attrs):
        name = str(attrs["material"])
        if name not in MATERIALS:
            keys = [f.name for f in fields(Material) if f.name != "name"]
            kw = {k: attrs.get(f"material_{k}", "none") for k in keys}
            kw = {
                k: (None if isinstance(v, str) and v == "none" else getattr(v, "item", lambda v=v: v)())
                for k, v in kw.items()
            }
            attrs = {**attrs, "material": Material(name, **kw)}
        return super().from_attrs(attrs)


@dataclass(frozen=True)
class SurfaceParams(SurfaceOptions, RunParams):
    """A dimensionless run of the whole-surface (2D) automaton: h(x, y) in units of ``g/ω²``.

    Parameters
    ----------
    alpha, theta_f, init, tilt_rotations, fill
        As in :class:`RunParams`.
    dR : float
        Spacing of the square grid (default 0.05: 141 cells across the
        default disk).
    R_max : float
        Radius of the disk (default 3.5, wide enough for the 2D kink at 45°,
        which lies near R = 1.16); with ``box`` the rectangle replaces it.
    max_rotations : int
        Most rotations at the tilt (default 200). The run ends sooner once
        its kink has moved by less than a cell over ``steady_rotations`` (20)
        rotations: with the projection rule the kink's radius shrinks for a
        long time, from 1.25 after 30 rotations to 1.16 after 50 at α = 45°,
        and the test stops that run after 55 (docs/model.md).
    min_rotations : int
        Fewest rotations of a segment that waits for a steady kink (default 1;
        the 2D model waits at least ``kink_rotations`` anyway).
    **options
        :class:`~sandspin.params.options.SurfaceOptions` and
        :class:`~sandspin.params.options.ModelOptions`.
    """

    dR: float = 0.05
    R_max: float = 3.5
    max_rotations: int = 200
    min_rotations: int = 1
    fill: float = 2.0

    def __post_init__(self, line_map=None, stop_margin_deg=None):
        super().__post_init__()
        self._check_surface(self.R_max, line_map, stop_margin_deg)

    @property
    def container(self):
        """The container (an alias of :attr:`geometry`)."""
        return self.geometry


@dataclass(frozen=True)
class SurfaceExperimentParams(SurfaceOptions, ExperimentParams):
    """A bucket in physical units, its whole surface (2D); tilt and ω come from a schedule.

    ``box`` and ``axis`` are in cm, like ``radius_cm`` (the disk's radius).
    The default grid is 1 mm, about ``ΔR = 0.06`` at 230 rpm: the paper's
    beaker is then 105 cells across (the 1D default of 0.3 mm would make
    351² cells). A segment that waits for a steady kink ends when its kink
    has moved by less than a cell over ``steady_rotations`` (20) rotations:
    the kink shrinks for tens of rotations, by less than a cell a rotation,
    which a test over 3 rotations took for steady (at 45° and 230 rpm it
    stopped after 11 rotations at R_k = 1.48 against 1.16; docs/model.md).
    """

    box_unit = CM
    dr_mm: float = 1.0

    def __post_init__(self, line_map=None, stop_margin_deg=None):
        super().__post_init__()
        self._check_surface(self.radius_cm, line_map, stop_margin_deg)


#: The four run classes, in the order the command line lists their parameters.
RUN_CLASSES = (RunParams, ExperimentParams, SurfaceParams, SurfaceExperimentParams)
#: The same, by (in physical units?, dimensions of the model).
_CLASSES = {(issubclass(cls, ExperimentParams), cls.dimensions): cls for cls in RUN_CLASSES}


def params_class(physical, model):
    """The class of a run's parameters: in physical units or not, ``model`` ``"1d"``/``"2d"`` (or 1, 2).

    >>> params_class(True, "2d").__name__, params_class(False, 1).__name__
    ('SurfaceExperimentParams', 'RunParams')
    """
    dimensions = {"1d": 1, "2d": 2}.get(model, model)
    try:
        return _CLASSES[bool(physical), dimensions]
    except (KeyError, TypeError):
        raise ParameterError(
            f"model = {model!r} is not allowed: choose 1d or 2d", "model", model, ["1d", "2d"]
        ) from None


def material_angles(name):
    """The angles a material lends a dimensionless run: ``{"theta_f", "theta_start", "theta_stop"}``, degrees.

    A material with one measured angle lends it as all three. One without (sugar) is refused: the run needs
    ``--theta-f``.

    >>> material_angles("dem-spheres")
    {'theta_f': 34.5, 'theta_start': 42.6, 'theta_stop': 34.5}
    """
    mat = material(name)
    if mat.theta_f is None:
        raise ParameterError(
            f"theta_f is required for material {mat.name!r}, which has none: give --theta-f",
            "theta_f",
            None,
            "0 < theta_f < 90 (degrees)",
        )
    start, stop = mat.angles
    return {"theta_f": mat.theta_f, "theta_start": start, "theta_stop": stop}
