"""How a model declares what it produces: each variable once, with its dims, units, long name and readers.

A model lists its :class:`Output` objects in ``OUTPUTS``. Its ``dataset_variables`` gives the values; the
dataset's attributes come from the declaration (:func:`variables`), and so do the model's part of
:func:`sandspin.simulate.summary` (``summary=True``), the variables of a sweep store (``sweep=True``) and
whether the kink lies outside the container (``kink=True``: a missing value there means the fluid-like
region reaches the wall). Nothing outside ``models/`` asks which model ran.

Examples
--------
>>> R_k = Output("R_k", (), "kink radius r_k omega^2/g", "1", summary=True)
>>> R_k.attrs(physical=False)
{'long_name': 'kink radius r_k omega^2/g', 'units': '1'}
>>> Output("h", ("step", SPACE), "surface height", LENGTH).attrs(physical=True)
{'long_name': 'surface height', 'units': 'm'}
"""

import math
from dataclasses import dataclass

#: ``units`` of a length: metres in a physical run, ``1`` in a dimensionless one (whose lengths are in g/ω²: the
#: dataset's ``length_unit``).
LENGTH = "length"
#: ``units`` of an area (a length times a length: sand carried, a height times a distance).
AREA = "area"
#: A dimension that stands for the model's space (``R`` or ``r`` along the diameter); ``y, x`` are written out.
SPACE = "space"


@dataclass(frozen=True)
class Output:
    """One variable of a run's dataset, as the model that makes it declares it.

    Attributes
    ----------
    name : str
        The variable's name in the dataset.
    dims : tuple of str
        Its dimensions (``()`` for a scalar; :data:`SPACE` for the model's space).
    long_name : str
        Its ``long_name`` attribute.
    units : str or None
        Its ``units`` attribute (:data:`LENGTH`: the run's length unit, :data:`AREA` its square); ``None``: none.
    summary : bool
        Carried by :func:`sandspin.simulate.summary` (``sandspin run --json``) as a number; a length in
        metres as ``<name>_cm``, in cm.
    sweep : bool
        Stored for each point of a sweep (a float, nan where missing).
    kink : bool
        A kink radius: missing (nan) when the fluid-like region reaches the wall.
    physical : bool or None
        Only in physical runs (``True``), only in dimensionless ones (``False``), or in both (``None``).
    """

    name: str
    dims: tuple
    long_name: str
    units: str | None = None
    summary: bool = False
    sweep: bool = False
    kink: bool = False
    physical: bool | None = None

    def attrs(self, physical):
        """The variable's attributes in a run that is ``physical`` or not."""
        units = unit(self.units, physical)
        return {"long_name": self.long_name} | ({} if units is None else {"units": units})

    def in_run(self, physical):
        """Whether a run that is ``physical`` or not has this variable."""
        return self.physical is None or self.physical == physical


def unit(units, physical):
    """The ``units`` attribute that :data:`LENGTH` or :data:`AREA` stands for in a run that is ``physical`` or
    not; any other ``units`` as it is.

    >>> unit(AREA, physical=True), unit(LENGTH, physical=False), unit("rad", physical=True)
    ('m^2', '1', 'rad')
    """
    return {LENGTH: "m" if physical else "1", AREA: "m^2" if physical else "1"}.get(units, units)


def variables(outputs, values, physical, space=(), **run):
    """The dataset's ``data`` of a model: ``values`` (name -> array) with the attributes ``outputs`` declare.

    ``space`` replaces :data:`SPACE` in the dims; ``run`` fills the fields of the long names that depend on the
    run (``{window}``). Every value must be declared and every declared variable of the run given, so that the
    declaration is the whole truth.
    """
    declared = {o.name: o for o in outputs if o.in_run(physical)}
    if set(declared) != set(values):
        missing, extra = sorted(set(declared) - set(values)), sorted(set(values) - set(declared))
        raise AssertionError(
            f"outputs and values differ: declared but not given {missing}, given but not declared {extra}"
        )
    data = {}
    for name, o in declared.items():
        dims = tuple(d for dim in o.dims for d in (space if dim == SPACE else (dim,)))
        attrs = o.attrs(physical)
        data[name] = (dims, values[name], attrs | {"long_name": attrs["long_name"].format(**run)})
    return data


def text_number(x):
    """``x`` with three decimals for a line of text, ``"nan"`` where it is missing (``None`` or nan)."""
    return "nan" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.3f}"


def kink_size_text(summary):
    """The kink's size for a line of text, from a run's summary: ``R_k`` and, in a physical run, ``r_k`` in cm
    and the rate."""
    size = f"R_k = {text_number(summary['R_k'])}"
    if "r_k_cm" in summary:
        return f"r_k = {text_number(summary['r_k_cm'])} cm, {size} at {summary['rpm']:g} rpm"
    return size


def json_number(x):
    """``x`` as a float for JSON, ``None`` where it is missing (``None``, nan or ±inf)."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None
