"""Validated, frozen parameters of a run of the 1D automaton.

Every default lives here, once: the CLI, the figures and the docs read them
from :class:`RunParams`. Angles are degrees (their names say so where the
paper uses radians); lengths are dimensionless, in units of ``g/ω²``.

Examples
--------
>>> p = RunParams(alpha=45)
>>> p.n_sites, p.steps_per_rotation
(801, 600)
>>> RunParams(alpha=95)
Traceback (most recent call last):
...
ValueError: alpha = 95 is out of range: allowed 0 <= alpha < 90 (degrees)
"""

import math
from dataclasses import asdict, dataclass, fields, replace

from .theory import BETA_CHOICES

INIT_CHOICES = ("tilt", "spin-then-tilt")
BACKWARD_CHOICES = ("front", "next-but-one")


def _check_number(name, value, low, high, low_open=False, high_open=False, unit=""):
    """Raise ``ValueError`` naming ``name`` unless ``low (<|<=) value (<|<=) high``."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is not a number") from None
    too_low = x <= low if low_open else x < low
    too_high = x >= high if high_open else x > high
    if not math.isfinite(x) or too_low or too_high:
        left = f"{low:g} {'<' if low_open else '<='} " if low != -math.inf else ""
        right = f" {'<' if high_open else '<='} {high:g}" if high != math.inf else ""
        suffix = f" ({unit})" if unit else ""
        raise ValueError(f"{name} = {value!r} is out of range: allowed {left}{name}{right}{suffix}")
    return x


def _check_int(name, value, low):
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ValueError(f"{name} = {value!r} is out of range: allowed integer {name} >= {low}")
    return value


def _check_choice(name, value, choices):
    if value not in choices:
        raise ValueError(f"{name} = {value!r} is not allowed: choose one of {', '.join(choices)}")
    return value


@dataclass(frozen=True)
class RunParams:
    """One run of the paper's automaton along a diameter of the bucket.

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
    dphi_deg : float
        Rotation per step, degrees (paper: π/3·10⁻² rad = 0.6°).
    beta : {"radial", "eq6"}
        Which β centres the band of Eq. 3 (docs/model.md).
    backward : {"front", "next-but-one"}
        Where backward propagation puts the excess of an uphill site.
    max_rotations, min_rotations : int
        Bounds on the rotations at the final tilt; the run stops earlier once
        the kink radius has stopped moving.
    steady_rotations : int
        Consecutive rotations over which ``R_k`` must stay within ``steady_tol``.
    steady_tol : float or None
        Allowed drift of ``R_k``; ``None`` means one grid spacing.
    tilt_rotations : int
        Rotations spent tilting from 0 to ``alpha`` in preparation (b).
    phase0_deg : float
        Phase at which the recorded diameter starts (90: its ``R > 0`` end is highest).
    fill : float
        Mean height of the surface above the bucket's bottom plane.
    fluid_threshold : float
        A site is fluid-like when its height range over a rotation exceeds this
        fraction of the largest range on the surface.
    slope_tol : float
        Slack on the band when checking stability (slope units).
    max_sweeps : int
        Bound on the relaxation sweeps of one step before the run fails.
    """

    alpha: float = 45.0
    theta_f: float = 34.0
    init: str = "tilt"
    dR: float = 0.01
    R_max: float = 4.0
    dphi_deg: float = 0.6
    beta: str = "radial"
    backward: str = "front"
    max_rotations: int = 60
    min_rotations: int = 3
    steady_rotations: int = 3
    steady_tol: float | None = None
    tilt_rotations: int = 10
    phase0_deg: float = 90.0
    fill: float = 4.0
    fluid_threshold: float = 0.01
    slope_tol: float = 1e-10
    max_sweeps: int = 100_000

    def __post_init__(self):
        set_ = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        set_("alpha", _check_number("alpha", self.alpha, 0.0, 90.0, high_open=True, unit="degrees"))
        set_("theta_f", _check_number("theta_f", self.theta_f, 0.0, 90.0, True, True, "degrees"))
        _check_choice("init", self.init, INIT_CHOICES)
        set_("dR", _check_number("dR", self.dR, 0.0, math.inf, low_open=True))
        set_("R_max", _check_number("R_max", self.R_max, self.dR, math.inf))
        set_("dphi_deg", _check_number("dphi_deg", self.dphi_deg, 0.0, 90.0, low_open=True, unit="degrees"))
        _check_choice("beta", self.beta, BETA_CHOICES)
        _check_choice("backward", self.backward, BACKWARD_CHOICES)
        _check_int("min_rotations", self.min_rotations, 1)
        _check_int("max_rotations", self.max_rotations, self.min_rotations)
        _check_int("steady_rotations", self.steady_rotations, 2)
        if self.steady_tol is not None:
            set_("steady_tol", _check_number("steady_tol", self.steady_tol, 0.0, math.inf))
        _check_int("tilt_rotations", self.tilt_rotations, 0)
        set_("phase0_deg", _check_number("phase0_deg", self.phase0_deg, -math.inf, math.inf))
        set_("fill", _check_number("fill", self.fill, -math.inf, math.inf))
        set_("fluid_threshold", _check_number("fluid_threshold", self.fluid_threshold, 0.0, 1.0, True, True))
        set_("slope_tol", _check_number("slope_tol", self.slope_tol, 0.0, math.inf))
        _check_int("max_sweeps", self.max_sweeps, 1)

    @property
    def n(self):
        """Sites on each side of the axis: ``R_i = i ΔR`` for ``i = -n … n``."""
        return int(math.floor(self.R_max / self.dR + 1e-9))

    @property
    def n_sites(self):
        return 2 * self.n + 1

    @property
    def steps_per_rotation(self):
        """Steps of one rotation, ``round(360 / dphi_deg)``; δφ is then exactly ``360°/steps``."""
        return max(1, round(360.0 / self.dphi_deg))

    @property
    def kink_tolerance(self):
        """The drift of ``R_k`` between rotations that still counts as steady."""
        return self.dR if self.steady_tol is None else self.steady_tol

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
