"""What a run will need, estimated from its parameters and checked before anything is allocated.

A run's memory has three parts that its parameters set: the grid (cells × steps a rotation for the
diameter, whose last rotation is kept step by step; cells alone for the whole surface, with its kept
frames), the rotations (one entry of the kink's history each) and the segments of its schedule (one
surface each, kept for the result). :func:`estimate` adds them up from the parameters alone, with
per-item costs measured on this package's own runs (docs/performance.md, "Memory"); :func:`check`
refuses a run whose estimate is over a limit, naming the parameter that asks for most, before the
first array exists. The limit is half the machine's memory unless given (``--max-memory``).

Examples
--------
>>> from sandspin.params import RunParams
>>> need = estimate(RunParams())
>>> need.parameter, need.total < 100 * 2**20
('dR', True)
>>> try:
...     check(RunParams(dR=1e-6), max_memory=2**30)
... except ParameterError as err:
...     print(err.parameter, "|", str(err).split(", or")[0])
dR | dR = 1e-06 asks for about 108 GiB (8000001 cells × 600 steps a rotation), over the limit of 1 GiB: give a larger dR
>>> parse_size("max_memory", "1.5G")
1610612736
"""

import math
import os
import re
from dataclasses import dataclass

from ._validate import ParameterError

#: Bytes per cell and step of a rotation along the diameter: its two record buffers, the last
#: rotation's window and the result's copy (measured: 16 B from 1 601 to 8 001 cells, 600 steps).
DIAMETER_CELL_STEP = 24
#: Bytes per cell of the whole surface, bonds and kernel state included (measured: 0.7–0.9 kB a cell
#: from dR = 0.05 to 0.025 on the default disk).
SURFACE_CELL = 1024
#: Bytes per rotation of the kink's history (five numbers and the model's extras, in lists and the result).
ROTATION = 512
#: Bytes per segment besides its surface: the parsed schedule and the end's record.
SEGMENT = 4096
#: Bytes per cell of a segment's end: its surface (8) and fluid-like map (1), and the result's copy.
SEGMENT_CELL = 20


@dataclass(frozen=True)
class Need:
    """A run's estimated memory (bytes) by part, and the parameter that asks for the largest part."""

    grid: float
    rotations: float
    segments: float
    parameter: str
    value: object
    detail: str

    @property
    def total(self):
        return self.grid + self.rotations + self.segments


def machine_memory():
    """The machine's physical memory in bytes."""
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


#: The environment variable that holds the limit (bytes), so that a sweep's worker processes share it.
ENVIRONMENT = "SANDSPIN_MAX_MEMORY"


def default_max_memory():
    """The limit a run is held to unless told otherwise: ``$SANDSPIN_MAX_MEMORY`` (bytes, what
    ``--max-memory`` sets), else half the machine's memory."""
    given = os.environ.get(ENVIRONMENT)
    return parse_size(ENVIRONMENT, given) if given else machine_memory() // 2


#: The units of :func:`parse_size`, powers of 1024.
_UNITS = {"": 1, "K": 1024, "M": 1024**2, "G": 1024**3, "T": 1024**4}


def parse_size(name, text):
    """Bytes from ``text``: a number with an optional unit K, M, G or T (powers of 1024; ``B``, ``iB`` allowed)."""
    allowed = "a size such as 512M, 8G or 1.5T (bytes in powers of 1024)"
    found = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:e[+-]?[0-9]+)?)\s*([KMGT]?)(?:i?B)?\s*", str(text), re.IGNORECASE)
    value = float(found.group(1)) * _UNITS[found.group(2).upper()] if found else math.nan
    if not (math.isfinite(value) and 1 <= value < 2**63):
        raise ParameterError(f"{name} = {text!r} is not allowed: give {allowed}", name, text, allowed)
    return int(value)


def human(size):
    """``size`` bytes in words: ``'1.5 GiB'``."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if size < 1024:
            return f"{size:.3g} {unit}"
        size /= 1024
    return f"{size:.3g} PiB"


def _cells(params):
    """``(cells, size parameter, spacing parameter, how far each is from its default)``, all as floats,
    so that an absurd grid is an estimate too and not an overflow."""
    physical = hasattr(params, "radius_cm")
    spacing_name = "dr_mm" if physical else "dR"
    default = type(params)()
    cells = params.geometry.cell_estimate(params.spacing)
    size_name = "box" if getattr(params, "box", None) is not None else ("radius_cm" if physical else "R_max")
    finer = default.spacing / params.spacing
    larger = params.geometry.size / default.geometry.size
    return cells, size_name, spacing_name, larger, finer


def estimate(params, schedule=None, frames=0):
    """The :class:`Need` of a run of ``params`` through ``schedule`` (default: ``params``' own rotations)."""
    cells, size_name, spacing_name, larger, finer = _cells(params)
    if schedule is None:
        rotations = float(getattr(params, "max_rotations", 0)) + float(getattr(params, "tilt_rotations", 0))
        segments = 2
        rotations_name, rotations_value = "max_rotations", getattr(params, "max_rotations", None)
    else:
        rotations = math.fsum(float(s.rotations) for s in schedule.segments)
        segments = len(schedule.segments)
        longest = max(schedule.segments, key=lambda s: s.rotations)
        rotations_name, rotations_value = "rotations", longest.rotations
    from .models.base import model_class

    grid, detail, steps_ratio = model_class(params).grid_memory(params, cells, frames)
    parts = {
        "grid": grid,
        "rotations": ROTATION * rotations,
        "segments": (SEGMENT + SEGMENT_CELL * cells) * segments,
    }
    largest = max(parts, key=parts.get)
    if largest == "grid":
        if steps_ratio > max(larger, finer):
            name = "dphi_deg"
        else:
            name = size_name if larger > finer else spacing_name
        value = params.box if name == "box" else getattr(params, name)
    elif largest == "rotations":
        name, value = rotations_name, rotations_value
        detail = f"{rotations:.3g} rotations"
    else:
        name, value = "segment", segments
        detail = f"{segments} segments of {cells:.0f} cells"
    return Need(parts["grid"], parts["rotations"], parts["segments"], name, value, detail)


#: What to change for each parameter that may ask for too much.
_ADVICE = {
    "dR": "a larger dR",
    "dr_mm": "a larger dr_mm",
    "R_max": "a smaller R_max",
    "radius_cm": "a smaller radius_cm",
    "box": "a smaller box",
    "dphi_deg": "a larger dphi_deg",
    "max_rotations": "fewer rotations",
    "rotations": "fewer rotations",
    "segment": "fewer segments",
}


def check(params, schedule=None, frames=0, max_memory=None):
    """Refuse a run whose :func:`estimate` is over ``max_memory`` bytes (default :func:`default_max_memory`).

    Raises :class:`~sandspin._validate.ParameterError` naming the parameter that asks for most, the
    estimate, the limit and how to raise it. Returns the :class:`Need`.
    """
    limit = default_max_memory() if max_memory is None else max_memory
    need = estimate(params, schedule, frames)
    if not need.total <= limit:  # nan and inf are over every limit
        name = need.parameter
        allowed = f"an estimate within {human(limit)} (max_memory)"
        size = f"about {human(need.total)}" if math.isfinite(need.total) else "more than any machine has"
        shown = f"{need.value:g}" if isinstance(need.value, float) else repr(need.value)
        raise ParameterError(
            f"{name} = {shown} asks for {size} ({need.detail}), over the limit of "
            f"{human(limit)}: give {_ADVICE[name]}, or raise the limit with --max-memory (max_memory=)",
            name,
            need.value,
            allowed,
        )
    return need
