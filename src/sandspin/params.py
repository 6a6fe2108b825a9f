"""Validated, frozen parameters of a run of the 1D automaton.

Every default lives here, once: the CLI, the figures and the docs read them
from these classes. Angles are degrees. :class:`RunParams` is the paper's
dimensionless run (lengths in units of ``g/ω²``); :class:`ExperimentParams`
is a bucket in physical units (cm, mm, rpm), whose tilt and rotation rate come
from a schedule (:mod:`sandspin.protocols`). Both share :class:`ModelOptions`.

Examples
--------
>>> p = RunParams(alpha=45)
>>> p.n_sites, p.steps_per_rotation
(801, 600)
>>> RunParams(alpha=95)
Traceback (most recent call last):
...
ValueError: alpha = 95 is out of range: allowed 0 <= alpha < 90 (degrees)
>>> e = ExperimentParams()
>>> e.material.name, e.theta_f, e.n_sites
('sand', 34.0, 351)
"""

import math
from dataclasses import asdict, dataclass, fields, replace

from ._validate import check_choice, check_int, check_number
from .materials import MATERIALS, Material, material
from .theory import BETA_CHOICES

INIT_CHOICES = ("tilt", "spin-then-tilt")
BACKWARD_CHOICES = ("front", "next-but-one")

#: Standard gravity, m/s² (the paper's g).
STANDARD_GRAVITY = 9.81


@dataclass(frozen=True)
class ModelOptions:
    """The automaton's choices, shared by dimensionless and physical runs.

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
    """

    dphi_deg: float = 0.6
    beta: str = "radial"
    backward: str = "front"
    min_rotations: int = 3
    steady_rotations: int = 3
    steady_tol: float | None = None
    phase0_deg: float = 90.0
    fluid_threshold: float = 0.01
    slope_tol: float = 1e-10
    max_sweeps: int = 100_000

    def __post_init__(self):
        self._set("dphi_deg", check_number("dphi_deg", self.dphi_deg, 0.0, 90.0, low_open=True, unit="degrees"))
        check_choice("beta", self.beta, BETA_CHOICES)
        check_choice("backward", self.backward, BACKWARD_CHOICES)
        check_int("min_rotations", self.min_rotations, 1)
        check_int("steady_rotations", self.steady_rotations, 2)
        if self.steady_tol is not None:
            self._set("steady_tol", check_number("steady_tol", self.steady_tol, 0.0, math.inf))
        self._set("phase0_deg", check_number("phase0_deg", self.phase0_deg, -math.inf, math.inf))
        self._set("fluid_threshold", check_number("fluid_threshold", self.fluid_threshold, 0.0, 1.0, True, True))
        self._set("slope_tol", check_number("slope_tol", self.slope_tol, 0.0, math.inf))
        check_int("max_sweeps", self.max_sweeps, 1)

    def _set(self, name, value):
        object.__setattr__(self, name, value)

    @property
    def spacing(self):
        """Grid spacing in the run's length unit."""
        raise NotImplementedError

    @property
    def half_width(self):
        """Distance from the axis to the wall in the run's length unit."""
        raise NotImplementedError

    @property
    def n(self):
        """Sites on each side of the axis: ``r_i = i Δr`` for ``i = -n … n``."""
        return int(math.floor(self.half_width / self.spacing + 1e-9))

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
        return replace(self, **changes)

    def as_attrs(self):
        """The parameters as NetCDF-safe attributes (``None`` becomes ``"none"``)."""
        return {k: ("none" if v is None else v) for k, v in asdict(self).items()}

    @classmethod
    def from_attrs(cls, attrs):
        """Rebuild the parameters stored by :meth:`as_attrs`."""
        kw = {}
        for f in fields(cls):
            if f.name in attrs:
                v = attrs[f.name]
                v = None if isinstance(v, str) and v == "none" else v
                if hasattr(v, "item"):
                    v = v.item()
                kw[f.name] = v
        return cls(**kw)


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
        Most rotations at the final tilt; the run stops earlier once the kink
        radius has stopped moving (:class:`ModelOptions`).
    tilt_rotations : int
        Rotations spent tilting from 0 to ``alpha`` in preparation (b).
    fill : float
        Mean height of the surface above the bucket's bottom plane.
    **options
        The :class:`ModelOptions`.
    """

    alpha: float = 45.0
    theta_f: float = 34.0
    init: str = "tilt"
    dR: float = 0.01
    R_max: float = 4.0
    max_rotations: int = 60
    tilt_rotations: int = 10
    fill: float = 4.0

    def __post_init__(self):
        self._set("alpha", check_number("alpha", self.alpha, 0.0, 90.0, high_open=True, unit="degrees"))
        self._set("theta_f", check_number("theta_f", self.theta_f, 0.0, 90.0, True, True, "degrees"))
        check_choice("init", self.init, INIT_CHOICES)
        self._set("dR", check_number("dR", self.dR, 0.0, math.inf, low_open=True))
        self._set("R_max", check_number("R_max", self.R_max, self.dR, math.inf))
        super().__post_init__()
        check_int("max_rotations", self.max_rotations, self.min_rotations)
        check_int("tilt_rotations", self.tilt_rotations, 0)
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

    radius_cm: float = 5.25
    dr_mm: float = 0.3
    material: str | Material = "sand"
    theta_f: float | None = None
    fill_cm: float = 6.0
    g: float = STANDARD_GRAVITY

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
        """A copy with ``changes`` applied; a new ``material`` brings its own ``theta_f`` unless one is given."""
        if "material" in changes and "theta_f" not in changes and self.theta_f == self.material.theta_f:
            changes["theta_f"] = None
        return replace(self, **changes)

    @property
    def spacing(self):
        """Grid spacing, m."""
        return self.dr_mm * 1e-3

    @property
    def half_width(self):
        """Container radius, m."""
        return self.radius_cm * 1e-2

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
