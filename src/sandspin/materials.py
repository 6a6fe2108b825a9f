"""Granular materials: the paper's three and any a user defines.

Only the angle of internal friction ``theta_f`` enters the model (Coulomb's
criterion is independent of the grains' mass, so the density cancels); the
density and grain size are kept so that results say what was modelled.

Examples
--------
>>> material("sand").theta_f
34.0
>>> material("sugar").theta_f is None
True
>>> material("glass beads")
Traceback (most recent call last):
...
ValueError: material = 'glass beads' is not allowed: choose one of sand, silica-gel, sugar, or define a Material
>>> Material("glass beads", theta_f=24.0).theta_f
24.0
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
    """

    name: str
    theta_f: float | None = None
    theta_f_error: float | None = None
    density: float | None = None
    grain_mm: float | None = None
    source: str = "user defined"

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"material name = {self.name!r} is not allowed: give a non-empty name")
        checks = {
            "theta_f": (0.0, 90.0, True, True, "degrees"),
            "theta_f_error": (0.0, 90.0, False, True, "degrees"),
            "density": (0.0, math.inf, True, False, "g/cm^3"),
            "grain_mm": (0.0, math.inf, True, False, "mm"),
        }
        for field, (low, high, low_open, high_open, unit) in checks.items():
            value = check_optional_number(
                f"{self.name} {field}", getattr(self, field), low, high, low_open, high_open, unit
            )
            object.__setattr__(self, field, value)

    def as_dict(self):
        return asdict(self)


_PAPER = "Yoon, Eom, Lee and Yu, PRL 82, 4639 (1999)"

#: The paper's materials, by name (read-only).
MATERIALS = MappingProxyType(
    {
        "sand": Material("sand", 34.0, 1.0, 1.52, 0.3, f"{_PAPER}: natural sand sieved to 0.25-0.35 mm"),
        "silica-gel": Material("silica-gel", 30.0, 1.0, 0.35, 0.2, f"{_PAPER}: Matrex Silica, Amicon Corp."),
        "sugar": Material(
            "sugar", None, None, None, 0.2, f"{_PAPER}: sucrose powder, dried; the paper gives no angle of friction"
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
