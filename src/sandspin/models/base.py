"""The one interface of a model (:class:`Model`), and the factory that picks the model of a run's parameters.

A model has a geometry, an initial surface per preparation, and an
``advance`` over a batch of phases that keeps its own state between calls.
It also says what it sees of a rotation (a :class:`Window`), the kink it
finds there, and how its results are laid out in a Dataset. The driver
(:mod:`sandspin.drive`) knows nothing else of it, so one driver runs both;
what it produces it declares once (:mod:`sandspin.models.outputs`), and the
summary, the sweeps, the command line and the figures read that declaration:

=======================  ===========================================  ======================
implementation           surface                                      parameters
=======================  ===========================================  ======================
:class:`DiameterModel`   ``h(R)`` along a diameter (the paper's)      ``RunParams``, ``ExperimentParams``
:class:`RasterModel`     ``h(x, y)`` on a square grid of a container   ``SurfaceParams``, ``Surface…``
=======================  ===========================================  ======================

Examples
--------
>>> from sandspin.params import RunParams, SurfaceParams
>>> type(model_for(RunParams())).__name__, type(model_for(SurfaceParams(dR=0.5))).__name__
('DiameterModel', 'RasterModel')
"""

from typing import Protocol, runtime_checkable

import numpy as np


class Window(Protocol):
    """What a model keeps of the last rotation (and of the current segment), enough for its kink.

    ``push`` takes the observation of the newest steps with their phases
    (radians), tilts (degrees) and rates; ``new_segment`` is called when a
    segment starts; ``arrays`` and the model's ``window_from_arrays`` carry
    it through a checkpoint. What a result keeps of a segment's end is the
    model's ``segment_end``, not the window. The driver and the dataset read
    the attributes below; anything else a window holds is its model's own.
    """

    #: Steps of a full rotation.
    size: int
    #: Phase (radians), tilt (degrees) and rate (rpm, nan in a dimensionless run) of each step kept, oldest
    #: first: every step of the last rotation (1D) or the kept frames (2D), the last one the newest step.
    phase: np.ndarray
    alpha: np.ndarray
    rpm: np.ndarray

    @property
    def h_last(self) -> np.ndarray:
        """The surface after the newest step."""

    def push(self, observed, phase, alpha, rpm): ...

    def new_segment(self): ...

    def arrays(self) -> dict: ...


@runtime_checkable
class Model(Protocol):
    """A model of the bucket's surface, on a diameter or whole: geometry, initial surface, ``advance``, and what it
    sees of a rotation. (Earlier versions called it ``SurfaceModel``, a name that now means nothing 2D-only.)

    Lengths are in the run's unit (``g/ω²`` or metres); ``w2g`` is ``ω²/g``
    in the inverse unit, so that the model sees ``R = r ω²/g``.
    """

    params: object
    geometry: object
    min_rotations: int  # fewest rotations of a segment before its kink may be called steady
    #: 1 (a diameter) or 2 (the whole surface): the ``dimensions`` of its parameters and its datasets.
    dimensions: int
    #: What a summary calls the model (``"1d"``, ``"2d"``).
    key: str
    #: The ``model`` attribute of a run's dataset.
    description: str
    #: Whether a segment of the schedule may end once the kink is steady (else it turns all its rotations).
    until_steady: bool
    #: Whether a sweep may store each point's final surface.
    sweep_profiles: bool
    #: The variables of the model's part of a dataset, and who reads them (:mod:`sandspin.models.outputs`).
    OUTPUTS: tuple

    def initial(self, surface: str, alpha: float, fill: float) -> np.ndarray:
        """The surface before spinning: ``"level"`` (tilted at rest by ``alpha``) or ``"cone"``."""

    def advance(self, h: np.ndarray, phases, alphas, w2g, record: bool = True):
        """Turn through ``phases`` at ``alphas`` (radians) with ``w2g`` (one or one per step), relaxing ``h``."""

    def new_window(self) -> Window:
        """An empty window of one rotation."""

    def push(self, window: Window, observed, phase, alpha, rpm):
        """Push what :meth:`advance` observed into ``window`` (the 2D model also records a full rotation's region)."""

    def window_from_arrays(self, arrays: dict) -> Window:
        """The window a checkpoint held."""

    def kernel_arrays(self) -> dict:
        """What the kernel carries from step to step and the surfaces depend on (a checkpoint keeps it)."""

    def restore_kernel(self, arrays: dict):
        """Take back what :meth:`kernel_arrays` gave."""

    def rotation_kink(self, window: Window) -> dict:
        """After a full rotation: ``{"radius": …}`` (the run's length unit) and any extras, JSON-ready."""

    def kinks_at_end(self, window: Window) -> list:
        """The kinks at a segment's end, as :class:`sandspin.kinks.Kink` (side 0: a whole circle)."""

    def segment_end(self, window: Window) -> dict:
        """What the result keeps of a segment's end (:func:`end_record`): a few numbers and arrays of the
        surface's size, never the window itself, so that a schedule's memory does not grow by a rotation's
        record per segment."""

    def dataset_variables(self, trace, schedule, to_R: float) -> tuple:
        """``(data, coords, attrs)`` of the model's own part of the result (:mod:`sandspin.dataset`)."""


def __getattr__(name):
    if name == "SurfaceModel":  # one release: "Surface" names the whole surface (SurfaceParams, SurfaceWindow)
        import warnings

        warnings.warn("SurfaceModel is deprecated: use sandspin.models.Model", DeprecationWarning, stacklevel=2)
        return Model
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def end_record(window, found, **arrays):
    """A segment's end as plain arrays (a checkpoint keeps it as they are): the last step's tilt and rate,
    the kinks ``found`` there (:class:`sandspin.kinks.Kink`) and the model's own ``arrays``.

    Examples
    --------
    >>> from sandspin.kinks import Kink
    >>> class W:
    ...     alpha, rpm = np.array([40.0, 45.0]), np.array([np.nan, np.nan])
    >>> end = end_record(W(), [Kink(1.5, -1, "border", -12.0)], h=np.zeros(3))
    >>> float(end["alpha"]), end["kink_kind"].tolist(), end["h"].shape
    (45.0, ['border'], (3,))
    """
    columns = list(zip(*[(k.radius, k.side, k.kind, k.jump_deg) for k in found], strict=True)) or [[]] * 4
    return {
        "alpha": np.asarray(float(window.alpha[-1])),
        "rpm": np.asarray(float(window.rpm[-1])),
        "kink_radius": np.asarray(columns[0], dtype=float),
        "kink_side": np.asarray(columns[1], dtype=np.int64),
        "kink_kind": np.asarray(columns[2], dtype=str),
        "kink_jump": np.asarray(columns[3], dtype=float),
        **arrays,
    }


def end_kinks(end):
    """The kinks of a segment's end record (:func:`end_record`) as :class:`sandspin.kinks.Kink`."""
    from ..kinks import Kink

    return [
        Kink(float(r), int(s), str(k), float(j))
        for r, s, k, j in zip(end["kink_radius"], end["kink_side"], end["kink_kind"], end["kink_jump"], strict=True)
    ]


#: The surface before spinning of a dimensionless run, by its ``init`` (Fig. 5): both models read it here.
SURFACE_OF_INIT = {"tilt": "level", "spin-then-tilt": "cone"}


def surface_of_init(init):
    """``"level"`` (tilt, then spin) or ``"cone"`` (spin upright, then tilt) for the preparation ``init``."""
    return SURFACE_OF_INIT[init]


#: Where each model's class lives, by its dimensions (the ``dimensions`` of its parameters and its datasets).
_MODELS = {1: "sandspin.models.diameter.model:DiameterModel", 2: "sandspin.models.surface.model:RasterModel"}


def model_class(which):
    """The class of a model: ``which`` is its parameters, a run's Dataset (its ``dimensions`` attribute), the
    ``model`` a summary gives (``"1d"``, ``"2d"``) or the dimensions themselves.

    Examples
    --------
    >>> from sandspin.params import SurfaceParams
    >>> model_class(SurfaceParams()).__name__, model_class("1d").__name__
    ('RasterModel', 'DiameterModel')
    """
    import importlib

    if isinstance(which, str):
        dimensions = int(which.removesuffix("d"))
    elif hasattr(which, "attrs") and not hasattr(which, "dimensions"):  # a Dataset (datasets before 0.2: 1D)
        dimensions = int(which.attrs.get("dimensions", 1))
    else:
        dimensions = getattr(which, "dimensions", which)
    module, name = _MODELS[dimensions].split(":")
    return getattr(importlib.import_module(module), name)


def model_for(params, frames=0):
    """The surface model of ``params``: a :class:`DiameterModel` (1D) or a :class:`RasterModel` (2D).

    ``frames``: surfaces to keep from each rotation, evenly spaced (for animations); the last step's is always
    kept. The 1D model keeps every step, so it takes none.
    """
    return model_class(params)(params, frames=frames)
