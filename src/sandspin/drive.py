"""The one driver: step any surface model through a schedule, rotation by rotation, with checkpoints.

:func:`drive` turns the bucket through every segment of a schedule and keeps
what the analysis needs: the model's kink after every full rotation, and the
model's window (:mod:`sandspin.models.base`) at each segment's end. It knows
a model only through that interface, so the diameter (1D) and the whole
surface (2D) run through the same code: schedules, physical units, steady
state, checkpoints and progress bars. Every ``every`` rotations it can write its whole
state to a checkpoint file (NumPy ``.npz``, written atomically); started again
with that file it carries on from there, and the result is the same to the
bit as a run that was never interrupted.

Examples
--------
>>> import os, tempfile
>>> from sandspin.params import RunParams
>>> p = RunParams(alpha=50, R_max=2.0, dR=0.05, dphi_deg=6.0)
>>> whole = drive(p, schedule_for(p))
>>> with tempfile.TemporaryDirectory() as d:
...     path = os.path.join(d, "run.npz")
...     part = drive(p, schedule_for(p), checkpoint=path, every=1, stop_after=2)  # as if killed after 2
...     rest = drive(p, schedule_for(p), checkpoint=path, every=1)
...     again = drive(p, schedule_for(p), checkpoint=path)  # a finished checkpoint: nothing left to turn
...     os.path.exists(path), len(again.history) == len(rest.history)
(True, True)
>>> bool((rest.window.h == whole.window.h).all()), np.array_equal(rest.history, whole.history, equal_nan=True)
(True, True)
"""

import json
import logging
import math
import os
import zipfile
from dataclasses import dataclass, field, replace

import numpy as np

from . import protocols
from ._io import atomic_path
from ._validate import ParameterError
from ._version import __version__
from .models.base import model_class, model_for
from .params.units import CM, omega_squared_over_g

log = logging.getLogger(__name__)


@dataclass
class DriveState:
    """Everything a drive has done so far: enough to report on it, or to carry on.

    ``history`` holds the model's kink radius after every full rotation
    (run's length unit), with its segment (1-based), rate, ``ω²/g`` and the
    model's extras (``history_extra``); ``ends`` the model's window at the
    end of every finished segment. ``segment`` (0-based), ``done`` (its steps
    so far), ``seg_history``, ``seg_alpha`` and ``seg_rpm`` (the values it
    started from) say where the drive is.
    """

    h: np.ndarray
    h_initial: np.ndarray
    window: object
    step: int = 1
    segment: int = 0
    done: int = 0
    seg_alpha: float = 0.0
    seg_rpm: float | None = None
    seg_history: list = field(default_factory=list)
    history: list = field(default_factory=list)
    history_segment: list = field(default_factory=list)
    history_rpm: list = field(default_factory=list)
    history_to_R: list = field(default_factory=list)
    history_extra: list = field(default_factory=list)
    ends: list = field(default_factory=list)
    segment_rotations: list = field(default_factory=list)
    segment_steady: list = field(default_factory=list)


def is_steady(history, n, tol):
    """True when the last ``n`` kink radii agree within ``tol`` (``nan`` matches only ``nan``)."""
    if len(history) < n:
        return False
    last = np.asarray(history[-n:], dtype=float)
    missing = np.isnan(last)
    if missing.all():
        return True
    return not missing.any() and float(np.ptp(last)) <= tol


def schedule_for(params):
    """The dimensionless schedule of a run: its preparation (``init``), then ``max_rotations`` at the tilt.

    The run ends as soon as its kink is steady (:func:`is_steady`, both models), unless its model cannot tell
    (``until_steady`` false), which then turns all ``max_rotations``.
    """
    schedule = protocols.for_params(params)
    if model_class(params).until_steady:
        return schedule
    *prep, last = schedule.segments
    return protocols.Schedule(
        [*prep, replace(last, until_steady=False)],
        alpha=schedule.alpha,
        rpm=schedule.rpm,
        surface=schedule.surface,
        name=schedule.name,
    )


def _w2g(params, schedule):
    """``ω²/g`` of each step's rate (1 for a dimensionless run) and the fill level in the run's unit."""
    if schedule.physical:
        return (lambda rpm: omega_squared_over_g(rpm, params.g)), params.fill_cm * CM
    return (lambda rpm: np.ones(np.shape(rpm))), params.fill


def start(model, schedule):
    """The initial surface, relaxed once at the starting phase, tilt and rate."""
    params = model.params
    w2g, fill = _w2g(params, schedule)
    h = model.initial(schedule.surface, schedule.alpha, fill)
    state = DriveState(h.copy(), h.copy(), model.new_window(), seg_alpha=schedule.alpha)
    state.seg_rpm = schedule.rpm
    phase0 = math.radians(params.phase0_deg)
    model.advance(state.h, [phase0], [math.radians(schedule.alpha)], w2g(schedule.rpm or 1.0), record=False)
    return state


def drive(params, schedule, progress=False, checkpoint=None, every=10, stop_after=None, model=None):
    """Run ``schedule`` with the surface model of ``params`` to its end and return the final :class:`DriveState`.

    ``model`` (default :func:`~sandspin.models.base.model_for` ``params``)
    may be given to keep what it holds, e.g. the 2D model's frames. With
    ``checkpoint`` (a path), the state is written there every ``every`` full
    rotations, and a drive that finds the file carries on from it (it must
    be a checkpoint of the same parameters and schedule), to the same result
    to the bit. The finished state is checkpointed too, and the file is kept:
    whoever writes the result removes it once the result is safe on disk
    (:func:`sandspin.simulate.run`), so no crash between the two loses the
    work. ``stop_after`` stops after that many full rotations (for tests of
    resuming).
    """
    model = model or model_for(params)
    spr = params.steps_per_rotation
    dphi = 2.0 * math.pi / spr
    phase0 = math.radians(params.phase0_deg)
    w2g, _ = _w2g(params, schedule)
    tolerance = params.kink_tolerance
    if checkpoint is not None and os.path.exists(checkpoint):
        state = load_checkpoint(checkpoint, params, schedule, model)
    else:
        state = start(model, schedule)
    chunks = [math.ceil(s.steps(spr) / spr) for s in schedule.segments]
    bar = _progress(sum(chunks), sum(chunks[: state.segment]) + math.ceil(state.done / spr), progress)
    while state.segment < len(schedule.segments):
        seg = schedule.segments[state.segment]
        n = seg.steps(spr)
        if state.done == 0:
            state.window.new_segment()
        while state.done < n:
            m = min(spr, n - state.done)
            alphas, rpms = seg.values(state.seg_alpha, state.seg_rpm, n, state.done, m)  # this rotation's only
            phases = phase0 + dphi * np.arange(state.step, state.step + m)
            w2gs = w2g(rpms)
            observed = model.advance(state.h, phases, np.radians(alphas), w2gs)
            model.push(state.window, observed, phases, alphas, rpms)
            state.step, state.done = state.step + m, state.done + m
            bar.update(1)
            if m < spr:
                continue
            kink = model.rotation_kink(state.window)
            radius = kink.pop("radius")
            state.seg_history.append(radius)
            state.history.append(radius)
            state.history_segment.append(state.segment + 1)
            state.history_rpm.append(float(rpms[-1]))
            state.history_to_R.append(float(w2gs[-1]))
            state.history_extra.append(kink)
            if (
                seg.until_steady
                and len(state.seg_history) >= model.min_rotations
                and is_steady(state.seg_history, params.steady_rotations, tolerance)
            ):
                bar.update(math.ceil((n - state.done) / spr))
                break
            if checkpoint is not None and len(state.history) % every == 0:
                save_checkpoint(checkpoint, state, params, schedule, model)
            if stop_after is not None and len(state.history) >= stop_after:
                bar.close()
                return state
        state.ends.append(model.segment_end(state.window))
        state.segment_rotations.append(len(state.seg_history))
        state.segment_steady.append(is_steady(state.seg_history, params.steady_rotations, tolerance))
        log.info(
            "segment %d of %d: %d rotations, %s, kink at %s",
            state.segment + 1,
            len(schedule.segments),
            state.segment_rotations[-1],
            "steady" if state.segment_steady[-1] else "not steady",
            f"{state.seg_history[-1]:.4g}" if state.seg_history else "none",
        )
        last_alpha, last_rpm = seg.values(state.seg_alpha, state.seg_rpm, n, state.done - 1, 1)  # the last step run
        state.seg_alpha = float(last_alpha[0])
        state.seg_rpm = float(last_rpm[0]) if schedule.physical else None
        state.segment, state.done, state.seg_history = state.segment + 1, 0, []
    bar.close()
    if checkpoint is not None:  # the finished state: a crash while its result is written loses nothing
        save_checkpoint(checkpoint, state, params, schedule, model)
    return state


def steps_after(params, schedule, state, n):
    """``(phases, alphas, w2gs)`` of ``n`` more steps after a finished drive's ``state``, at its last tilt and rate:
    the phases go on from its last step, the tilts in radians, ``ω²/g`` in the run's unit."""
    dphi = 2.0 * math.pi / params.steps_per_rotation
    phases = math.radians(params.phase0_deg) + dphi * np.arange(state.step, state.step + n)
    w2g, _ = _w2g(params, schedule)
    rate = w2g(np.full(n, state.seg_rpm if schedule.physical else 1.0))
    return phases, np.full(n, math.radians(state.seg_alpha)), rate


def _progress(total, initial, enabled):
    from tqdm.auto import tqdm

    return tqdm(total=total, initial=initial, desc="rotations", unit="rot", disable=not enabled, leave=False)


def _identity(params, schedule):
    return json.loads(json.dumps({"params": params.as_attrs(), "schedule": schedule.as_dict()}))


#: The layout of a checkpoint; 2: a segment's end is its record (``model.segment_end``), not a window.
CHECKPOINT_FORMAT = 2

_SCALARS = ("step", "segment", "done", "seg_alpha", "seg_rpm")
_LISTS = (
    "seg_history",
    "history",
    "history_segment",
    "history_rpm",
    "history_to_R",
    "history_extra",
    "segment_rotations",
    "segment_steady",
)


def save_checkpoint(path, state, params, schedule, model):
    """Write ``state`` and ``model``'s kernel state to ``path`` (NumPy ``.npz``) atomically: the old checkpoint
    stays until the new is whole."""
    meta = {
        "format": CHECKPOINT_FORMAT,
        "identity": _identity(params, schedule),
        "sandspin_version": __version__,
        **{k: getattr(state, k) for k in (*_SCALARS, *_LISTS)},
        "ends": len(state.ends),
    }
    arrays = {"h": state.h, "h_initial": state.h_initial}
    arrays.update({f"window_{k}": v for k, v in state.window.arrays().items()})
    for i, end in enumerate(state.ends):
        arrays.update({f"end{i}_{k}": v for k, v in end.items()})
    arrays.update({f"kernel_{k}": v for k, v in model.kernel_arrays().items()})
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez(f, meta=np.array(json.dumps(meta)), **arrays)


def _read_checkpoint(path, params, schedule, arrays=True):
    """The metadata of the checkpoint at ``path`` and, with ``arrays``, its arrays; refused if it is no
    checkpoint, is damaged, was written by another format, or belongs to another run. The arrays of an
    ``.npz`` are read only when asked for."""
    name = f"checkpoint = {str(path)!r}"
    remove = "remove it to start the run again, or give another file"

    def refuse(why):
        raise ParameterError(f"{name} {why}: {remove}", "checkpoint", str(path), "a checkpoint of this run")

    if not zipfile.is_zipfile(path):  # np.load would take it for a pickle and advise allow_pickle
        refuse("is not a whole checkpoint (truncated, or no NumPy .npz file)")
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            stored = {k: data[k] for k in data.files if k != "meta"} if arrays else {}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as err:
        refuse(f"is damaged ({' '.join(str(err).split()) or type(err).__name__})")
    if meta.get("format") != CHECKPOINT_FORMAT:
        refuse(f"was written in another format ({meta.get('format', 1)}, this sandspin reads {CHECKPOINT_FORMAT})")
    if meta.get("identity") != _identity(params, schedule):
        refuse("belongs to another run (its parameters or schedule differ)")
    return meta, stored


def checkpoint_history(path, params, schedule):
    """The kink ``R_k`` after each full rotation that the drive checkpointed at ``path`` has turned (``nan``: none).

    What an unfinished drive has found so far, read from its checkpoint without loading its state: the radii of
    :attr:`DriveState.history` times each rotation's ``ω²/g`` (1 for a dimensionless run), as a finished run's
    ``R_k_history``. Refused, like :func:`load_checkpoint`, if the file belongs to another run.

    Examples
    --------
    >>> import os, tempfile
    >>> from sandspin.params import RunParams
    >>> p = RunParams(alpha=50, R_max=2.0, dR=0.05, dphi_deg=6.0)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = os.path.join(d, "run.npz")
    ...     part = drive(p, schedule_for(p), checkpoint=path, every=1, stop_after=2)
    ...     np.array_equal(checkpoint_history(path, p, schedule_for(p)), part.history, equal_nan=True)
    True
    """
    meta, _ = _read_checkpoint(path, params, schedule, arrays=False)
    return np.asarray(meta["history"], dtype=float) * np.asarray(meta["history_to_R"], dtype=float)


def load_checkpoint(path, params, schedule, model):
    """The :class:`DriveState` saved at ``path`` (and ``model``'s kernel state); refused if it belongs to another
    run."""
    meta, arrays = _read_checkpoint(path, params, schedule)

    def part(prefix):
        return {k[len(prefix) :]: v for k, v in arrays.items() if k.startswith(prefix)}

    window = model.window_from_arrays(part("window_"))
    state = DriveState(arrays["h"], arrays["h_initial"], window, ends=[part(f"end{i}_") for i in range(meta["ends"])])
    for k in (*_SCALARS, *_LISTS):
        setattr(state, k, meta[k])
    state.segment_steady = [bool(x) for x in state.segment_steady]
    model.restore_kernel({k[len("kernel_") :]: v for k, v in arrays.items() if k.startswith("kernel_")})
    return state
