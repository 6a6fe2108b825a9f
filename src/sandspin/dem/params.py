"""The DEM material and the DEM experiment: validated, frozen, defaults in one place.

Examples
--------
>>> run = DEMRun(alpha=45, rpm=210)
>>> round(run.radius_m / run.material.grain_m, 1)
15.0
>>> DEMRun(grains=10)
Traceback (most recent call last):
...
sandspin._validate.ParameterError: grains = 10 is out of range: allowed integer grains >= 50
"""

import math
from dataclasses import asdict, dataclass, field, replace

from .._validate import ParameterError, check_int, check_number

#: The largest seed: LAMMPS's Marsaglia generator takes seeds up to 900 000 000, and the diameters use seed + 1.
SEED_MAX = 899_999_999


@dataclass(frozen=True)
class DEMMaterial:
    """Grains and their contacts (``pair_style granular`` of LAMMPS, SI units).

    Parameters
    ----------
    grain_mm : float
        Mean grain diameter, mm.
    polydispersity : float
        Diameters are uniform in ``grain (1 ± polydispersity)``.
    density : float
        Grain material density, kg/m³.
    young_pa, poisson : float
        Young's modulus (softened for a longer time step, as is usual in DEM:
        overlaps stay below 1 % of a diameter) and Poisson's ratio.
    restitution : float
        Normal coefficient of restitution (Tsuji damping).
    friction : float
        Sliding friction coefficient, grain-grain and grain-wall (Mindlin).
    rolling_friction : float
        Rolling resistance coefficient (spring-dashpot-slider); without it
        spheres roll and their angle of repose is far below sand's.
    rolling_stiffness, rolling_damping : float
        The rolling spring (N/m) and dashpot (N·s/m) of the ``sds`` model.
    """

    grain_mm: float = 3.0
    polydispersity: float = 0.1
    density: float = 2500.0
    young_pa: float = 1.0e7
    poisson: float = 0.3
    restitution: float = 0.2
    friction: float = 1.0
    rolling_friction: float = 0.8
    rolling_stiffness: float = 1.0e3
    rolling_damping: float = 0.5

    def __post_init__(self):
        checks = {
            "grain_mm": (0.0, math.inf, True),
            "polydispersity": (0.0, 0.5, False),
            "density": (0.0, math.inf, True),
            "young_pa": (0.0, math.inf, True),
            "poisson": (0.0, 0.5, False),
            "restitution": (0.0, 1.0, True),
            "friction": (0.0, math.inf, False),
            "rolling_friction": (0.0, math.inf, False),
            "rolling_stiffness": (0.0, math.inf, False),
            "rolling_damping": (0.0, math.inf, False),
        }
        for name, (low, high, low_open) in checks.items():
            object.__setattr__(self, name, check_number(name, getattr(self, name), low, high, low_open=low_open))

    @property
    def grain_m(self):
        return self.grain_mm * 1e-3

    def contact_model(self, frictionless=False):
        """The LAMMPS granular contact model, for grain pairs and walls alike.

        ``frictionless``: the same contact with no sliding and no rolling friction (a frictionless wall).

        Examples
        --------
        >>> DEMMaterial().contact_model(frictionless=True).split("tangential")[1].split("damping")[0]
        ' mindlin NULL 1.0 0 '
        """
        friction, rolling = (0.0, 0.0) if frictionless else (self.friction, self.rolling_friction)
        return (
            f"hertz/material {self.young_pa:g} {self.restitution:g} {self.poisson:g} "
            f"tangential mindlin NULL 1.0 {friction:g} damping tsuji "
            f"rolling sds {self.rolling_stiffness:g} {self.rolling_damping:g} {rolling:g} "
            "twisting marshall"
        )

    def timestep(self):
        """A fifth of the Rayleigh time of the smallest grain, s."""
        shear = self.young_pa / (2.0 * (1.0 + self.poisson))
        radius = 0.5 * self.grain_m * (1.0 - self.polydispersity)
        rayleigh = math.pi * radius * math.sqrt(self.density / shear) / (0.1631 * self.poisson + 0.8766)
        return 0.2 * rayleigh


def _require_type(name, value, kind, allowed):
    """Refuse ``value`` for parameter ``name`` unless it is a ``kind``, naming what is ``allowed``."""
    if not isinstance(value, kind):
        raise ParameterError(f"{name} = {value!r} is not allowed: give {allowed}", name, value, allowed)


@dataclass(frozen=True)
class DEMRun:
    """The tilted spinning bucket, grain by grain.

    Parameters
    ----------
    alpha : float
        Tilt of the axis, degrees, ``0 <= alpha < 90``.
    rpm : float
        Rotation rate after the spin-up, rev/min.
    radius_cm : float
        Bucket radius, cm.
    grains : int
        Number of grains.
    rotations : int
        Rotations at full speed after the spin-up.
    snapshots_per_rotation : int
        Snapshots (positions, velocities, radii, contacts) per rotation.
    settle_s, tilt_s, spinup_s : float
        Time to settle after filling, to tilt gravity from 0 to α (the bucket
        at rest), and to ramp ω from 0 (seconds of simulated time).
    seed : int
        Seed of the random filling and of the diameters.
    material : DEMMaterial
        Grains and contacts.
    frictionless_side_wall : bool
        The bucket's curved wall without sliding or rolling friction (its floor keeps the material's): whether
        the wall holds the bed (issue 31).
    """

    alpha: float = 45.0
    rpm: float = 210.0
    radius_cm: float = 4.5
    grains: int = 14000
    rotations: int = 6
    snapshots_per_rotation: int = 8
    settle_s: float = 0.5
    tilt_s: float = 0.3
    spinup_s: float = 0.5
    seed: int = 12345
    material: DEMMaterial = field(default_factory=DEMMaterial)
    frictionless_side_wall: bool = False

    def __post_init__(self):
        set_ = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        _require_type("frictionless_side_wall", self.frictionless_side_wall, bool, "True or False")
        set_("alpha", check_number("alpha", self.alpha, 0.0, 90.0, high_open=True, unit="degrees"))
        set_("rpm", check_number("rpm", self.rpm, 0.0, math.inf, low_open=True, unit="rev/min"))
        set_("radius_cm", check_number("radius_cm", self.radius_cm, 0.0, math.inf, low_open=True, unit="cm"))
        set_("grains", check_int("grains", self.grains, 50))
        set_("rotations", check_int("rotations", self.rotations, 1))
        set_("snapshots_per_rotation", check_int("snapshots_per_rotation", self.snapshots_per_rotation, 1))
        for name in ("settle_s", "tilt_s", "spinup_s"):
            set_(name, check_number(name, getattr(self, name), 0.0, math.inf, unit="s"))
        set_("seed", check_int("seed", self.seed, 1, SEED_MAX))
        _require_type("material", self.material, DEMMaterial, "a DEMMaterial")
        if self.radius_m < 4 * self.material.grain_m:
            allowed = f"at least 4 grain diameters ({0.4 * self.material.grain_mm:g} cm)"
            raise ParameterError(
                f"radius_cm = {self.radius_cm!r} is out of range: allowed {allowed}",
                "radius_cm",
                self.radius_cm,
                allowed,
            )

    @property
    def radius_m(self):
        return self.radius_cm * 1e-2

    @property
    def omega(self):
        """Rotation rate, rad/s."""
        return 2.0 * math.pi * self.rpm / 60.0

    @property
    def period(self):
        return 2.0 * math.pi / self.omega

    def replace(self, **changes):
        return replace(self, **changes)

    def as_attrs(self):
        # netCDF has no booleans: a flag is kept as 0 or 1
        attrs = {k: int(v) if isinstance(v, bool) else v for k, v in asdict(self).items() if k != "material"}
        attrs.update({f"material_{k}": v for k, v in asdict(self.material).items()})
        return attrs
