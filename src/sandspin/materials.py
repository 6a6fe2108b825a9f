"""Granular materials: the paper's three and any a user defines.

Only the angles enter the model (Coulomb's criterion is independent of the
grains' mass, so the density cancels): the angle of internal friction
``theta_f`` and, where they are known apart, the angle at which an avalanche
starts (``theta_start``, of maximum stability) and the one at which it stops
(``theta_stop``, of repose). The density and grain size are kept so that
results say what was modelled.

Examples
--------
>>> material("sand").theta_f
34.0
>>> material("sugar").theta_f is None
True
>>> material("glass beads")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
ValueError: material = 'glass beads' is not allowed: choose one of sand, silica-gel, sugar, ..., or define a Material
>>> Material("glass beads", theta_f=24.0).theta_f
24.0
>>> material("dem-spheres").angles
(42.6, 34.5)
"""

import math
from dataclasses import asdict, dataclass
from types import MappingProxyType

from ._validate import check_optional_number


@dataclass(frozen=True)
class Material:
    """A granular material.

    Parameters
    ----------
    name : str
        Name, as results record it.
    theta_f : float or None
        Angle of internal friction (angle of repose), degrees, ``0 < theta_f < 90``;
        ``None`` when unknown — a run then needs one supplied.
    theta_f_error : float or None
        Its measurement uncertainty, degrees.
    density : float or None
        Apparent (bulk) density, g/cm³.
    grain_mm : float or None
        Typical grain diameter, mm.
    source : str
        Where the numbers come from.
    theta_start, theta_stop : float or None
        The angle at which a resting slope fails and the one at which an
        avalanche stops, degrees, ``theta_stop <= theta_start``; ``None``
        where not measured apart from ``theta_f`` (then ``theta_f``).
    """

    name: str
    theta_f: float | None = None
    theta_f_error: float | None = None
    density: float | None = None
    grain_mm: float | None = None
    source: str = "user defined"
    theta_start: float | None = None
    theta_stop: float | None = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"material name = {self.name!r} is not allowed: give a non-empty name")
        checks = {
            "theta_f": (0.0, 90.0, True, True, "degrees"),
            "theta_f_error": (0.0, 90.0, False, True, "degrees"),
            "density": (0.0, math.inf, True, False, "g/cm^3"),
            "grain_mm": (0.0, math.inf, True, False, "mm"),
            "theta_start": (0.0, 90.0, True, True, "degrees"),
            "theta_stop": (0.0, 90.0, True, True, "degrees"),
        }
        for field, (low, high, low_open, high_open, unit) in checks.items():
            value = check_optional_number(
                f"{self.name} {field}", getattr(self, field), low, high, low_open, high_open, unit
            )
            object.__setattr__(self, field, value)
        start, stop = self.angles
        if start is not None and stop is not None and stop > start:
            raise ValueError(
                f"{self.name} theta_stop = {stop:g} is out of range: allowed theta_stop <= theta_start = {start:g} "
                "(degrees)"
            )

    @property
    def angles(self):
        """``(θ_start, θ_stop)``: each as measured, else ``theta_f`` (``None`` when that is unknown too)."""
        start = self.theta_f if self.theta_start is None else self.theta_start
        stop = self.theta_f if self.theta_stop is None else self.theta_stop
        return start, stop

    def as_dict(self):
        return asdict(self)


_PAPER = "Yoon, Eom, Lee and Yu, PRL 82, 4639 (1999)"

#: The paper's materials, by name (read-only).
MATERIALS = MappingProxyType(
    {
        "sand": Material(
            "sand", 34.0, 1.0, 1.52, 0.3, f"{_PAPER}: natural sand sieved to 0.25-0.35 mm; one angle, 34 ± 1°"
        ),
        "silica-gel": Material("silica-gel", 30.0, 1.0, 0.35, 0.2, f"{_PAPER}: Matrex Silica, Amicon Corp."),
        "sugar": Material(
            "sugar", None, None, None, 0.2, f"{_PAPER}: sucrose powder, dried; the paper gives no angle of friction"
        ),
        "dem-spheres": Material(
            "dem-spheres",
            34.5,
            1.1,
            None,
            3.0,
            "sandspin.dem.DEMMaterial() in LAMMPS (docs/validation.md): a lifted-cylinder heap at H/R = 1 rests "
            "at 34.5 ± 1.1° (theta_stop), a packed bed tilted at 20°/s fails at 42.6° (theta_start)",
            theta_start=42.6,
            theta_stop=34.5,
        ),
    }
)


def material(name):
    """The registered material called ``name`` (a :class:`Material` is returned as it is)."""
    if isinstance(name, Material):
        return name
    if name not in MATERIALS:
        raise ValueError(
            f"material = {name!r} is not allowed: choose one of {', '.join(MATERIALS)}, or define a Material"
        )
    return MATERIALS[name]
