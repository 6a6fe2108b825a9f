"""Parameter sweeps on Dask, from this machine's cores to a cluster, into a resumable Zarr store.

A sweep is a grid over run parameters; every point is a full run with its
kink analysis. Points run on a Dask ``distributed`` cluster: a
``LocalCluster`` over the local cores by default, or any scheduler given by
address or :class:`distributed.Client` — one code path. Results go into the
Zarr store as they finish, each chunk written atomically, the point's
``status`` last. A point whose run fails (a relaxation that does not converge,
parameters that do not fit together) does not stop the sweep: it is stored with
``status = 2`` and its ``message``. Run the same sweep again after an
interruption (Ctrl-C, kill -9) and only the missing points are computed (with
``retry_failed=True`` the failed ones too); the finished store is the same as
that of an uninterrupted run. A lock held for the whole sweep refuses a second
sweep on the same store. Every chunk carries a CRC-32, and a rerun trusts a
point only once the chunks it needs are there and whole: a point whose values
were deleted, cut short or garbled on disk is run again. A grid of more than
:data:`MAX_POINTS` points is refused before anything is made.

Every point has ``status`` (0 missing, 1 done, 2 failed), ``done`` (1 when it
finished successfully) and ``message`` (why it failed, else empty).

Examples
--------
>>> import tempfile, os
>>> from sandspin.params import RunParams
>>> grid = {"alpha": [30.0, 45.0]}
>>> base = RunParams(R_max=1.5, dR=0.05, dphi_deg=6.0)
>>> with tempfile.TemporaryDirectory() as d:
...     ds = sweep(os.path.join(d, "s.zarr"), grid, base, workers=1, processes=False)
...     ds.R_k.values.round(3).tolist(), ds.status.values.tolist()
([0.0, 1.1], [1, 1])
"""

import contextlib
import json
import logging
import math
import os
import shutil
import signal
import sys
import tempfile
import threading
import typing
from dataclasses import fields

import numpy as np
import xarray as xr

from . import protocols
from ._signals import in_finalizer
from ._validate import ParameterError, check_bool, check_int, check_string
from ._version import __version__
from .models.surface.rules import option_fields
from .params import ExperimentParams, RunParams, SurfaceOptions, params_class
from .params.metadata import parameters

#: The parameter class of a point, by (physical units?, dimensions of the model): an alias of
#: :func:`sandspin.params.params_class`'s table, kept for earlier callers.
PARAMS = {key: params_class(*key) for key in ((False, 1), (True, 1), (False, 2), (True, 2))}

#: The model of a spec without a ``dimensions`` key (every spec before the whole surface could be swept).
SPEC_DIMENSIONS = 1

#: Parameters of a physical sweep that belong to the schedule, not to the bucket.
SCHEDULE_KEYS = ("alpha", "rpm", "init", "max_rotations", "tilt_rotations")

#: What each point stores: name -> (dtype, fill value, attributes).
RESULTS = {
    "R_k": ("f8", np.nan, {"long_name": "kink radius r_k omega^2/g (1D: mean of both sides)", "units": "1"}),
    "R_c": ("f8", np.nan, {"long_name": "critical radius, Eq. 7", "units": "1"}),
    "R_c_phi": ("f8", np.nan, {"long_name": "azimuthal critical radius", "units": "1"}),
    "rotations": ("i4", -1, {"long_name": "rotations of the last segment"}),
    "steady": ("i1", -1, {"long_name": "kink steady at the end (1) or not (0)"}),
}
PHYSICAL_RESULTS = {
    "r_k": ("f8", np.nan, {"long_name": "kink radius (1D: mean of both sides)", "units": "m"}),
    "kink_outside_container": ("i1", -1, {"long_name": "the fluid region reaches the wall (1)"}),
}
DONE = ("i1", 0, {"long_name": "point finished successfully (1) or not (0: missing or failed, see status)"})
#: ``status`` of a point: not run yet, finished successfully, failed (its ``message`` says why).
MISSING, FINISHED, FAILED = 0, 1, 2
STATUS = (
    "i1",
    MISSING,
    {
        "long_name": "point missing (0), finished (1) or failed (2)",
        "flag_values": [MISSING, FINISHED, FAILED],
        "flag_meanings": "missing finished failed",
    },
)
#: Longest message of a failed point kept in the store (characters; longer ones are cut).
MESSAGE_MAX = 500
#: Messages are variable-length UTF-8 strings in one chunk, written only when a message changes (a store
#: without failures has no chunk at all); :func:`open_store` gives them as fixed-width unicode.
MESSAGE = (object, "", {"long_name": "why the point failed (empty unless status = 2)"})
#: How long to wait for a scheduler given by address.
CONNECT_TIMEOUT = "5s"
#: Most points a sweep may have (all axes together; ``max_points`` of :func:`sweep` raises it). A point's
#: bookkeeping takes about 0.4 kB before it runs, so the limit keeps that under half a gigabyte.
MAX_POINTS = 1_000_000


def parse_values(name, text, max_points=None):
    """The values of ``--name``: ``a:b:step`` (``b`` excluded), ``x,y,z`` or one value.

    The number of values is worked out before any is made: more than
    ``max_points`` (default :data:`MAX_POINTS`) are refused, as are values that
    are not finite numbers.

    Examples
    --------
    >>> parse_values("alpha", "0:90:30"), parse_values("init", "tilt,spin-then-tilt")
    ([0.0, 30.0, 60.0], ['tilt', 'spin-then-tilt'])
    """
    kind = _kind_of(name)
    check_string(name, text, "text: start:stop:step, a,b,c or one value")
    max_points = MAX_POINTS if max_points is None else check_int("max_points", max_points, 1)
    if ":" in text and kind is not str:
        parts = text.split(":")
        if len(parts) != 3:
            raise ParameterError(
                f"{name} = {text!r} is not allowed: give start:stop:step, a,b,c or one value",
                name,
                text,
                "start:stop:step, a,b,c or one value",
            )
        start, stop, step = (_number(name, p, kind) for p in parts)
        if not step > 0 or not stop > start:
            raise ParameterError(
                f"{name} = {text!r} is out of range: allowed start < stop and step > 0",
                name,
                text,
                "start < stop and step > 0",
            )
        # Counted from the ends, never by making the values: 40:60:1e-9 would be 2e10 of them.
        if kind is int:
            count = -((start - stop) // step)
        else:
            ratio = (stop - start) / step  # inf when it overflows, never an error
            count = math.ceil(ratio - 1e-9) if math.isfinite(ratio) else ratio
        _check_count(name, text, count, max_points)
        if kind is int:
            return [start + i * step for i in range(count)]
        return [round(start + i * step, 12) for i in range(count)]
    _check_count(name, text, text.count(",") + 1, max_points)
    return [_number(name, v, kind) if kind is not str else v for v in text.split(",")]


def _check_count(name, text, count, max_points):
    """Refuse ``count`` values of ``name`` beyond ``max_points``, before any is made."""
    if count > max_points:
        shown = str(count) if math.isfinite(count) else f"more than {sys.float_info.max:.3g}"
        allowed = f"at most max_points = {max_points} values"
        raise ParameterError(
            f"{name} = {text!r} asks for {shown} values, more than max_points = {max_points}: give a coarser step "
            f"or a smaller range, or raise the limit with sweep(..., max_points=N)",
            name,
            text,
            allowed,
        )


def _number(name, text, kind):
    try:
        value = kind(text)
    except ValueError:
        what, allowed = ("an integer", "integers") if kind is int else ("a number", "numbers")
        allowed += ", as start:stop:step, a,b,c or one value"
        raise ParameterError(f"{name} = {text!r} is not {what}: allowed {allowed}", name, text, allowed) from None
    if not math.isfinite(value):  # float("nan") and float("inf") parse, but no run has them
        allowed = "finite numbers, as start:stop:step, a,b,c or one value"
        raise ParameterError(f"{name} = {text!r} is not a finite number: allowed {allowed}", name, text, allowed)
    return value


def _kind_of(name):
    """The Python type of parameter ``name`` (float, int or str)."""
    if name == "rpm":
        return float
    for f in _sweepable_fields():
        if f.name == name:
            if f.type is int:
                return int
            return float if f.type is float or "float" in str(f.type) else str
    allowed = sorted({f.name for f in _sweepable_fields()} | {"rpm"})
    raise ParameterError(f"{name} is not a run parameter: allowed {', '.join(allowed)}", name, None, allowed)


def _sweepable_fields():
    """The fields a sweep may set: those of the four run classes and of every registered rule's options."""
    run_fields = [f for cls in PARAMS.values() for f in fields(cls) if f.name != "rule_options"]
    return run_fields + [f for _, f in option_fields()]


def _check_rule_options(params, values):
    """Refuse a rule's option in ``values`` that the rule of ``params`` does not have (it would be ignored)."""
    own = {f.name for f in fields(params.rule_options)} if hasattr(params, "rule_options") else set()
    for rule, f in option_fields():
        if f.name in values and f.name not in own:
            name, why = f.name, f"an option of rule = {rule.name!r}"
            raise ParameterError(
                f"{name} = {values[name]!r} is not allowed with rule = {getattr(params, 'rule', None)!r}: it is {why}",
                name,
                values[name],
                why,
            )


def _spec(grid, base, fixed, profiles, max_points=MAX_POINTS):
    """The plain-data description of a sweep; a store answers only the sweep it was made for.

    A grid of more than ``max_points`` points is refused before any point is made.
    """
    if not isinstance(grid, dict) or not grid:
        raise ParameterError(
            f"grid = {grid!r} is not allowed: give at least one parameter with its values",
            "grid",
            grid,
            "a dict of parameter names and lists of values",
        )
    for name, values in grid.items():
        if isinstance(values, str | bytes | dict) or not hasattr(values, "__iter__"):
            raise ParameterError(
                f"{name} = {values!r} is not allowed: give a list of distinct values", name, values, "a list of values"
            )
    grid = {name: list(values) for name, values in grid.items()}
    if fixed is not None and not isinstance(fixed, dict):
        raise ParameterError(
            f"fixed = {fixed!r} is not allowed: give a dict of parameter names and values", "fixed", fixed, "a dict"
        )
    fixed = dict(fixed or {})
    points = math.prod(len(values) for values in grid.values())
    if points > max_points:
        shape = " x ".join(f"{name} ({len(values)})" for name, values in grid.items())
        raise ParameterError(
            f"grid = {shape} has {points} points, more than max_points = {max_points}: give fewer values, "
            "or raise the limit with sweep(..., max_points=N)",
            "grid",
            shape,
            f"at most max_points = {max_points} points",
        )
    for name, values in grid.items():
        _kind_of(name)
        if not values or len(set(map(str, values))) != len(values):
            shown = values if len(values) <= 10 else [*values[:10], "…"]  # a message stays one short line
            raise ParameterError(
                f"{name} = {shown!r} is not allowed: give distinct values", name, shown, "distinct values"
            )
    for name in fixed:
        _kind_of(name)
        if name in grid:
            raise ParameterError(f"{name} is both swept and fixed: give it once", name, fixed[name], "swept or fixed")
    physical = "rpm" in grid or "rpm" in fixed or isinstance(base, ExperimentParams)
    base = base or (ExperimentParams() if physical else RunParams())
    if not isinstance(base, RunParams | ExperimentParams):
        raise ParameterError(
            f"base = {base!r} is not allowed: give a RunParams or an ExperimentParams",
            "base",
            base,
            "RunParams or ExperimentParams",
        )
    if physical and not isinstance(base, ExperimentParams):
        raise ParameterError(
            "base is a RunParams but the sweep sets rpm: give an ExperimentParams base",
            "base",
            type(base).__name__,
            "ExperimentParams",
        )
    if physical and "rpm" not in grid and "rpm" not in fixed:
        raise ParameterError(
            "rpm is missing: a sweep in physical units needs rpm, swept or fixed", "rpm", None, "swept or fixed"
        )
    rule_options = {f.name for _, f in option_fields()}
    allowed = {f.name for f in fields(type(base)) if f.name != "rule_options"} | (
        set(SCHEDULE_KEYS) if physical else set()
    )
    if hasattr(base, "rule_options"):  # the whole surface: each rule's own options too (checked point by point)
        allowed |= rule_options
    for name in [*grid, *fixed]:
        if name not in allowed:
            surface = {f.name for f in fields(SurfaceOptions)} | rule_options
            if name in surface and not hasattr(base, "rule_options"):
                hint = "it belongs to the whole surface: give a 2D base (--model 2d)"
            else:
                hint = "it belongs to runs in physical units: give rpm" if not physical else "give dr_mm and radius_cm"
            raise ParameterError(
                f"{name} is not a parameter of this {'physical' if physical else 'dimensionless'} sweep: {hint}",
                name,
                grid.get(name, fixed.get(name)),
                sorted(allowed),
            )
    spec = {
        "kind": "physical" if physical else "dimensionless",
        "grid": grid,
        "fixed": fixed,
        "base": base.as_attrs(),
        "profiles": bool(profiles),
    }
    if base.dimensions != SPEC_DIMENSIONS:  # specs of the default model stay as they were, and so their stores
        spec["dimensions"] = base.dimensions
    model = _model_of(spec)
    if profiles and not model.sweep_profiles:
        name = model.key.upper()
        raise ParameterError(
            f"profiles = True is not allowed for the {name} model: store each run with sandspin run instead",
            "profiles",
            True,
            f"False for the {name} model",
        )
    if profiles and set(grid) & {"dR", "R_max", "dr_mm", "radius_cm"}:
        raise ParameterError(
            "profiles = True is not allowed when the grid changes the grid of sites (dR, R_max, dr_mm, radius_cm)",
            "profiles",
            True,
            "False when the grid sweeps dR, R_max, dr_mm or radius_cm",
        )
    shape = [len(values) for values in grid.values()]
    for idx in ((0,) * len(shape), tuple(n - 1 for n in shape)):
        _build(spec, _point(spec, idx))  # refuse bad values before anything is written
    return json.loads(json.dumps(spec))  # as it reads back from the store


def _points(spec):
    """Every point as ``(index tuple, {name: value})``, in C order of the grid."""
    shape = [len(values) for values in spec["grid"].values()]
    return [_point(spec, idx) for idx in np.ndindex(*shape)]


def _point(spec, idx):
    """The point at ``idx`` (a tuple of indices) as ``(idx, {name: value})``."""
    return idx, {n: spec["grid"][n][i] for n, i in zip(spec["grid"], idx, strict=True)}


def _build(spec, point):
    """The parameters (and schedule) of one point."""
    values = {**spec["fixed"], **point[1]}
    dimensions = spec.get("dimensions", SPEC_DIMENSIONS)
    if spec["kind"] == "dimensionless":
        params = params_class(False, dimensions).from_attrs({**spec["base"], **values})
        _check_rule_options(params, values)
        return params, None
    bucket = {k: v for k, v in values.items() if k not in SCHEDULE_KEYS}
    if "material" in bucket:  # each material brings its own angles, unless the grid gives them
        for angle in ("theta_f", "theta_start", "theta_stop"):
            bucket.setdefault(angle, None)
    params = params_class(True, dimensions).from_attrs({**spec["base"], **bucket})
    _check_rule_options(params, values)
    preparation = {k: values.get(k) for k in ("alpha", "tilt_rotations")}
    schedule = protocols.preparation(
        rpm=values["rpm"], init=values.get("init", "tilt"), rotations=values.get("max_rotations"), **preparation
    )
    return params, schedule


def run_points(spec, points):
    """Run a batch of points of ``spec`` (what a Dask task computes): ``[(index, results, error), …]``.

    A point whose run fails with a ``RuntimeError`` (the model: a relaxation
    that does not converge) or a ``ValueError`` (its parameters) gives
    ``(index, None, message)``; one that finishes ``(index, results, None)``.
    """
    import numba

    # A sweep runs its points in parallel, one per worker: each point's kernel takes one thread, since parallel
    # kernels in several processes on the same cores slow each other tenfold (the result does not depend on it).
    numba.set_num_threads(1)
    out = []
    for point in points:
        try:
            index, results = run_point(spec, point)
        except (RuntimeError, ValueError) as err:
            out.append((point[0], None, _one_line(err)))
        else:
            out.append((index, results, None))
    return out


def _one_line(err):
    """The message of ``err`` on one line, cut to :data:`MESSAGE_MAX` characters."""
    text = " ".join(str(err).split()) or type(err).__name__
    return text if len(text) <= MESSAGE_MAX else text[: MESSAGE_MAX - 1] + "…"


def run_point(spec, point):
    """Run one point of ``spec`` and return ``(index, results)``."""
    from .simulate import kink_outside_container, run

    params, schedule = _build(spec, point)
    ds = run(params, schedule)
    names = ("R_k", "R_c", "R_c_phi", *_model_results(spec))
    out = {name: float(ds[name]) for name in names}
    out["rotations"] = int(ds.attrs["rotations"])
    out["steady"] = int(ds.attrs["steady"])
    if spec["kind"] == "physical":
        out["r_k"] = float(ds.r_k)
        out["kink_outside_container"] = int(kink_outside_container(ds))
    if spec["profiles"]:
        out["h_final"] = ds.h.values[-1].copy()
    return point[0], out


def _model_results(spec):
    """What each point of ``spec`` adds for its model: the outputs the model marks for a sweep
    (:mod:`sandspin.models.outputs`; 1D: both sides' kinks, 2D: the kink circle's centre and residual)."""
    physical = spec["kind"] == "physical"
    outputs = _model_of(spec).OUTPUTS
    return {o.name: ("f8", np.nan, o.attrs(physical)) for o in outputs if o.sweep and o.in_run(physical)}


def _model_of(spec):
    """The model class of a sweep's points (:func:`sandspin.models.base.model_class`)."""
    from .models.base import model_class

    return model_class(spec.get("dimensions", SPEC_DIMENSIONS))


def _variables(spec):
    out = dict(RESULTS)
    out.update(_model_results(spec))
    if spec["kind"] == "physical":
        out.update(PHYSICAL_RESULTS)
    return out


def _site(spec):
    """The sites of a sweep with profiles: ``("r" or "R", their radii)`` (the grid is the same at every point)."""
    from .models.diameter import site_radii

    params, _ = _build(spec, _point(spec, (0,) * len(spec["grid"])))
    return ("r" if spec["kind"] == "physical" else "R"), np.asarray(site_radii(params))


#: The units a swept parameter's axis carries, by the unit its help names (UDUNITS and pint both read these).
_AXIS_UNITS = {"degrees": "degree", "cm": "cm", "mm": "mm", "m/s^2": "m/s^2"}


def axis_attrs(name):
    """The attributes of a swept parameter's axis: what it is and, for a number, its units (CF-1.11).

    >>> axis_attrs("alpha"), axis_attrs("rpm")["units"], axis_attrs("init")
    ({'long_name': 'tilt', 'units': 'degree'}, 'rpm', {'long_name': 'preparation of Fig. 5'})
    """
    if name == "rpm":  # a schedule's, not a parameter class's
        return {"long_name": "rotation rate", "units": "rpm"}
    param = parameters()[name]
    attrs = {"long_name": param.metadata["help"]}
    unit = param.metadata.get("unit")
    if unit is not None:
        attrs["units"] = _AXIS_UNITS[unit]
    elif name != "steady_tol" and {param.type, *typing.get_args(param.type)} & {int, float}:
        # a number without a unit is dimensionless; steady_tol is in the run's length unit, m or g/ω²
        attrs["units"] = "1"
    return attrs


def _empty_store(path, spec):
    """Create the store, every point missing, atomically: it is complete or absent.

    Every chunk carries a CRC-32 of its bytes (a ``crc32`` filter): a chunk cut short or changed on disk fails
    it when read, where Blosc alone may decode it into numbers that were never written.
    """
    from numcodecs import CRC32, VLenUTF8

    names = list(spec["grid"])
    shape = tuple(len(spec["grid"][n]) for n in names)
    data = {
        name: (names, np.full(shape, fill, dtype=dtype), attrs)
        for name, (dtype, fill, attrs) in _variables(spec).items()
    }
    data["done"] = (names, np.zeros(shape, dtype=DONE[0]), DONE[2])
    data["status"] = (names, np.full(shape, MISSING, dtype=STATUS[0]), STATUS[2])
    coords = {n: (n, np.asarray(spec["grid"][n]), axis_attrs(n)) for n in names}
    # scalars: one chunk, rewritten whole at each flush
    encoding = {name: {"chunks": shape, "filters": [CRC32()]} for name in data}
    for name, (dtype, _, _) in {**_variables(spec), "done": DONE, "status": STATUS}.items():
        # floats are missing as NaN; integers keep their dtype, their "missing" value is in the data
        encoding[name]["_FillValue"] = np.nan if dtype == "f8" else None
    # messages: variable-length UTF-8 in one chunk, no file until a point fails
    data["message"] = (names, np.full(shape, MESSAGE[1], dtype=MESSAGE[0]), MESSAGE[2])
    encoding["message"] = {"chunks": shape, "filters": [VLenUTF8(), CRC32()]}
    encoding.update({n: {"filters": [CRC32()]} for n in names})
    if spec["profiles"]:
        site, radii = _site(spec)
        coords[site] = (site, radii, {"long_name": "distance from the axis", "units": "m" if site == "r" else "1"})
        data["h_final"] = (
            [*names, site],
            np.full((*shape, radii.size), np.nan),
            {"long_name": "surface at the last step", "units": "m" if site == "r" else "1"},
        )
        encoding["h_final"] = {
            "chunks": (1,) * len(names) + (radii.size,),
            "_FillValue": np.nan,
            "filters": [CRC32()],
        }
        encoding[site] = {"filters": [CRC32()]}
    ds = xr.Dataset(data, coords=coords, attrs={"sweep": json.dumps(spec), "sandspin_version": __version__})
    parent = os.path.dirname(os.path.abspath(path))
    tmp = tempfile.mkdtemp(prefix=".sweep-", dir=parent)
    try:
        ds.to_zarr(tmp, mode="w", encoding=encoding, consolidated=True, zarr_format=2)
        try:
            os.rename(tmp, path)
        except OSError:
            if not os.path.isdir(path):  # another sweep made it first: use theirs
                raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


@contextlib.contextmanager
def _locked(path):
    """Hold the lock ``<store>.lock`` for the sweep, or refuse.

    The system releases it when the process dies, even by kill -9. The file is
    removed when the sweep ends; a sweep that locked a file removed meanwhile
    tries again on the new one.
    """
    import fcntl

    lock = f"{path}.lock"
    while True:
        handle = open(lock, "a+")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            raise ValueError(
                f"store = {str(path)!r} is being written by another sweep: wait for it, or choose another store"
            ) from None
        try:
            if os.stat(lock).st_ino == os.fstat(handle.fileno()).st_ino:
                break
        except FileNotFoundError:
            pass
        handle.close()
    try:
        yield
    finally:
        os.unlink(lock)
        fcntl.flock(handle, fcntl.LOCK_UN)
        handle.close()


@contextlib.contextmanager
def _client(client=None, scheduler=None, workers=None, processes=True):
    """A Dask client: the one given, one for ``scheduler``, or a LocalCluster over the local cores.

    A scheduler that cannot be reached within :data:`CONNECT_TIMEOUT` is refused
    with a ``ParameterError`` naming ``scheduler``. A client or cluster made here
    is shut down silently: once the sweep is over, finished or interrupted,
    what distributed logs while it closes (a heartbeat to a scheduler already
    gone, a task cancelled, a worker still busy) is no news to the user.
    """
    import dask
    from distributed import Client, LocalCluster

    if client is not None:
        yield client
        return
    quiet = logging.root.manager.disable
    try:
        if scheduler is not None:
            with _connect(scheduler) as made:
                try:
                    yield made
                finally:
                    logging.disable(logging.CRITICAL)
            return
        n = workers or os.cpu_count() or 1
        # Forked workers start in a tenth of the time spawned ones take and inherit the imported package.
        method = (
            "fork"
            if processes and sys.platform.startswith("linux")
            else dask.config.get("distributed.worker.multiprocessing-method")
        )
        with (
            dask.config.set({"distributed.worker.multiprocessing-method": method}),
            _forking_workers(),
            LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=processes,
                dashboard_address=None,
                silence_logs=logging.WARNING,
            ) as cluster,
            Client(cluster) as made,
        ):
            try:
                yield made
            finally:
                logging.disable(logging.CRITICAL)
    finally:
        logging.disable(quiet)


#: The pid of the process whose LocalCluster of :func:`sweep` forks its workers now, else 0 (read in the
#: child, see :func:`_in_worker`); and Linux's prctl, to have a worker killed when that process dies.
_FORKING = 0
_PRCTL = None
PR_SET_PDEATHSIG = 1


@contextlib.contextmanager
def _forking_workers():
    """Mark the processes forked meanwhile as the sweep's workers."""
    global _FORKING, _PRCTL
    if _PRCTL is None and sys.platform.startswith("linux"):
        import ctypes

        _PRCTL = ctypes.CDLL(None, use_errno=True).prctl
    _FORKING = os.getpid()
    try:
        yield
    finally:
        _FORKING = 0


class _Closing(logging.Filter):
    """Drop what distributed logs once this process's worker is closing: the races of its own shutdown."""

    def filter(self, record):
        from distributed import Worker
        from distributed.core import Status

        closing = (Status.closing, Status.closing_gracefully, Status.closed)
        return not any(worker.status in closing for worker in Worker._instances)


def _in_worker():
    """Set up a process forked by the sweep's LocalCluster: it leaves signals and shutdown to the sweep, and
    dies with it.

    Ctrl-C reaches the whole process group, SIGTERM often does: with the handlers they inherit, the workers
    would each stop mid-task with a traceback of their own, while the sweep stops them in order. And a worker
    logs the races of its orderly shutdown as errors (a heartbeat in flight when its connections close, a
    running task cancelled): those records are dropped. Everything else it logs is kept.
    """
    if not _FORKING:
        return
    if _PRCTL is not None:
        # A forked worker holds its siblings' ends of distributed's "parent alive" pipes: after a kill -9 of
        # the sweep alone, some lived on, idle, for good (holding the pipes of the shell that ran it).
        _PRCTL(PR_SET_PDEATHSIG, signal.SIGKILL)
        if os.getppid() != _FORKING:  # the sweep died before that: no signal will come
            os._exit(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    loggers = [logging.root, *(lg for lg in logging.root.manager.loggerDict.values() if isinstance(lg, logging.Logger))]
    handlers = {handler for lg in loggers for handler in lg.handlers}
    if logging.lastResort is not None:
        handlers.add(logging.lastResort)
    closing = _Closing()
    for handler in handlers:
        handler.addFilter(closing)


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_in_worker)


def _connect(scheduler):
    """A client of the scheduler at ``scheduler``, or ``ParameterError`` within :data:`CONNECT_TIMEOUT`."""
    from distributed import Client
    from distributed.comm import registry

    allowed = "the address of a running Dask scheduler, e.g. tcp://127.0.0.1:8786"
    scheme = scheduler.split("://", 1)[0] if "://" in scheduler else "tcp"
    try:
        registry.get_backend(scheme)
    except ValueError:
        raise ParameterError(
            f"scheduler = {scheduler!r} is not allowed: unknown scheme {scheme!r}, give {allowed}",
            "scheduler",
            scheduler,
            allowed,
        ) from None
    try:
        return Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as err:
        why = " ".join(str(err).split()) or type(err).__name__
        if isinstance(err, OSError | TimeoutError) and "timed out" in why.lower():
            why = f"no answer within {CONNECT_TIMEOUT.removesuffix('s')} s"
        raise ParameterError(
            f"scheduler = {scheduler!r} cannot be reached ({why}): allowed {allowed}", "scheduler", scheduler, allowed
        ) from None


def _check_store(store):
    """The store's path, or ``ParameterError`` unless a folder or a new path in an existing, writable folder."""
    allowed = "a sweep store, or a new path in an existing, writable folder"
    try:
        path = os.fspath(store)
    except TypeError:
        path = None
    if not isinstance(path, str) or not path:
        raise ParameterError(f"store = {store!r} is not allowed: allowed {allowed}", "store", store, allowed)
    parent = os.path.dirname(os.path.abspath(path))
    if os.path.exists(path) and not os.path.isdir(path):
        why = "it is a file, not a folder"
    elif not os.path.isdir(parent):
        why = f"its folder {parent!r} does not exist"
    elif not os.access(parent, os.W_OK | os.X_OK):
        why = f"its folder {parent!r} cannot be written"
    else:
        return path
    raise ParameterError(f"store = {path!r} is not allowed ({why}): allowed {allowed}", "store", path, allowed)


def _exists(path):
    """Whether the store is there (an empty folder is not a store yet: the sweep makes it there)."""
    return os.path.isdir(path) and bool(os.listdir(path))


def sweep(
    store,
    grid,
    base=None,
    fixed=None,
    client=None,
    scheduler=None,
    workers=None,
    processes=True,
    profiles=False,
    progress=False,
    report=None,
    retry_failed=False,
    max_points=MAX_POINTS,
):
    """Run every missing point of ``grid`` and return the whole store as a Dataset.

    Parameters
    ----------
    store : str or path
        The Zarr store (a folder). Made if absent (its folder must exist); if
        present it must hold the same sweep, and only its missing points are
        computed.
    grid : dict
        Parameter name -> list of values, e.g. ``{"alpha": [30, 45], "init": ["tilt"]}``.
        Names are fields of :class:`RunParams`, or with ``rpm`` in the grid
        fields of :class:`ExperimentParams` plus ``alpha``, ``rpm``, ``init``,
        ``max_rotations``, ``tilt_rotations``.
    base : RunParams or ExperimentParams, optional
        Values of the parameters the grid leaves alone.
    fixed : dict, optional
        Single values of parameters, schedule ones (``alpha``, ``rpm``,
        ``init``, …) included, held for every point.
    client : distributed.Client, optional
        Run on this client's cluster. Else ``scheduler`` (an address such as
        ``tcp://127.0.0.1:8786``, refused if it cannot be reached within 5 s),
        else a LocalCluster of ``workers`` processes (default: one per core;
        ``processes=False`` for threads).
    profiles : bool
        Also store every point's final surface.
    progress : bool
        Show a progress bar (points done, rate, time left).
    report : dict, optional
        Filled with ``{"points", "already_done", "computed", "failed", "repaired"}``:
        all points, those finished before this call, those finished by it,
        those failed (``status = 2``) at its end, and those the store said were
        finished or failed but whose values were missing or unreadable (they
        are run again, and counted in ``computed`` or ``failed``).
    retry_failed : bool
        Also run again the points that failed before.
    max_points : int
        Most points of the grid (all axes together), :data:`MAX_POINTS` by
        default; a larger grid is refused before anything is made.

    Bad input raises :class:`~sandspin._validate.ParameterError` before
    anything is written; no store is made until the cluster is there.

    Every point the store says is finished is checked before it is trusted:
    its chunks must be there and pass their checksum. A point whose values
    were deleted, cut short or changed on disk is run again, and the chunk
    rewritten, rather than reported done.
    """
    max_points = check_int("max_points", max_points, 1)
    spec = _spec(grid, base, fixed, profiles, max_points)
    store = _check_store(store)
    if workers is not None:
        workers = check_int("workers", workers, 1)
    check_bool("retry_failed", retry_failed)
    if scheduler is not None:
        check_string("scheduler", scheduler, "the address of a Dask scheduler, e.g. tcp://127.0.0.1:8786")
        if client is not None:
            raise ParameterError(
                "client and scheduler are not allowed together: give one", "scheduler", scheduler, "client or scheduler"
            )
    points = _points(spec)
    state = _read_store(store, spec) if _exists(store) else None
    todo = points if state is None else _todo(state, points, retry_failed)
    _report(report, state, points, computed=0)
    if todo or (state is not None and state.needs_repair):
        # The store is made once the cluster is there (an unreachable scheduler leaves nothing behind);
        # the lock is taken once the workers exist: forked workers must not inherit it.
        with (
            _interruptible() as interrupted,
            _client(client, scheduler, workers, processes) if todo else contextlib.nullcontext() as dask,
        ):
            interrupted()
            if not _exists(store):
                _empty_store(store, spec)
            with _locked(store):
                state = _read_store(store, spec)  # another sweep may have added points meanwhile
                todo = _todo(state, points, retry_failed)
                _report(report, state, points, computed=0)
                _repair(store, spec, state)
                if todo and dask is not None:
                    _compute(store, spec, state, todo, len(points), dask, progress, report, interrupted)
                interrupted()
    return open_store(store)


def open_store(store):
    """The sweep's results as a Dataset (loaded): missing and failed points as NaN and -1, with their ``status``.

    ``message`` is fixed-width unicode, as wide as the longest message. A chunk
    that cannot be read is a ``ParameterError`` naming ``store`` and the
    variable; :func:`sweep` on the same store finds it and repairs it.
    """
    try:
        ds = xr.open_zarr(store, consolidated=True, chunks=None).load()  # coordinates are read at opening
    except Exception:  # numcodecs raises RuntimeError, ValueError… for a chunk it cannot decode
        _refuse_unreadable(store)
        raise  # not a damaged chunk
    if "message" in ds:
        text = ds.message.values
        width = int(np.strings.str_len(text).max()) if text.size else 0
        ds["message"] = ds.message.copy(data=text.astype(f"<U{max(1, width)}"))
        ds.message.encoding = {}
    return ds


def _refuse_unreadable(store):
    """Raise a ``ParameterError`` naming ``store`` and the first variable with a chunk that cannot be read."""
    import zarr

    try:
        arrays = list(zarr.open_group(store, mode="r", zarr_format=2).arrays())
    except Exception:  # not even a group: the caller's error says more
        return
    for name, array in arrays:
        try:
            array[...]
        except Exception as err:
            raise ParameterError(
                f"store = {str(store)!r} is damaged: {name} cannot be read ({_one_line(err)}); run the same "
                "sweep again to repair it",
                "store",
                str(store),
                "a sweep store whose chunks can be read",
            ) from None


def _root(store, spec, mode="r"):
    """The store's Zarr group, refusing a store that is not one of this sweep."""
    import zarr

    try:
        root = zarr.open_group(store, mode=mode, zarr_format=2)
    except (OSError, ValueError):
        raise ParameterError(
            f"store = {store!r} is not a sweep store: give a store made by sweep, or a new path",
            "store",
            store,
            "a sweep store or a new path",
        ) from None
    if json.loads(root.attrs.get("sweep", "null")) != spec:
        raise ParameterError(
            f"store = {store!r} holds a different sweep: give the same grid and settings, or another store",
            "store",
            store,
            "a store of the same sweep, or a new path",
        )
    if "status" not in root:
        raise ParameterError(
            f"store = {store!r} was made by an older sandspin (no status of its points): give a new store",
            "store",
            store,
            "a store with the status of its points, or a new path",
        )
    return root


class _State:
    """A store as the sweep can trust it.

    Attributes
    ----------
    held : dict
        Name -> values over the grid of ``status``, ``done``, ``message`` and
        every result, as read; where a chunk is missing or unreadable, its fill
        value, and every point that needs it has ``status`` MISSING here.
    bad : dict
        Name -> why its chunk cannot be trusted ("missing", "unreadable: …",
        "cut short …"): rewritten from ``held`` before any point runs.
    damaged : numpy.ndarray of bool
        The points the store gives as finished or failed whose values are
        missing or unreadable (every point, where ``status`` itself is): they
        are run again.
    bad_profiles : list of tuple
        Points whose ``h_final`` chunk cannot be read: removed before any point runs.
    """

    def __init__(self, held, bad, damaged, bad_profiles):
        self.held, self.bad, self.damaged, self.bad_profiles = held, bad, damaged, bad_profiles

    @property
    def needs_repair(self):
        return bool(self.bad or self.bad_profiles or self.damaged.any())


def _read_store(store, spec):
    """The :class:`_State` of ``store`` (refusing a store of another sweep).

    A chunk read back as its fill value cannot say whether it was written: each
    variable is one chunk, written whole at every flush even when it holds only
    fill values, so a finished point needs every result's chunk and ``done``'s,
    a failed one ``message``'s. Each chunk must also pass its CRC-32 (stores
    made before it had one: Blosc's own length). On top, a finished point must
    have ``done = 1``, a failed one ``done = 0`` and a message.
    """
    root = _root(store, spec)
    status, why = _chunk(root, store, "status", STATUS[0], MISSING)
    if why is None and not np.isin(status, (MISSING, FINISHED, FAILED)).all():
        why = "values that are no status"
    if why == "missing" and not ("done" in root and root["done"].nchunks_initialized):
        why = None  # nothing has run yet (every flush writes both)
    bad = {} if why is None else {"status": why}
    damaged = np.full(status.shape, why is not None)  # no status: no point can be trusted, run them all
    if why is not None:
        status = np.full(status.shape, MISSING, dtype=STATUS[0])
    held = {"status": status.copy()}
    finished, failed = status == FINISHED, status == FAILED
    for name, (dtype, fill, _) in {**_variables(spec), "done": DONE, "message": MESSAGE}.items():
        held[name], why = _chunk(root, store, name, dtype, fill)
        needed_by = failed if name == "message" else finished
        if why == "missing" and not needed_by.any():
            why = None  # never written, and no point needs it
        if why is not None:
            bad[name] = why
            damaged |= needed_by
    damaged |= finished & (held["done"] != 1)
    damaged |= failed & ((held["done"] != 0) | (held["message"] == MESSAGE[1]))
    for name, values in spec["grid"].items():  # the coordinates: known from the spec, rewritten if damaged
        read, why = _chunk(root, store, name, None, None)
        if why is None and not np.array_equal(read, np.asarray(values)):
            why = "other values than the sweep's"
        if why is not None:
            bad[name], held[name] = why, np.asarray(values)
    if spec["profiles"]:
        site, radii = _site(spec)
        read, why = _chunk(root, store, site, None, None)
        if why is None and not np.array_equal(read, radii):
            why = "other values than the sweep's"
        if why is not None:
            bad[site], held[site] = why, radii
    bad_profiles = _check_profiles(root, finished, damaged) if spec["profiles"] else []
    for name, (_, fill, _) in {**_variables(spec), "done": DONE, "message": MESSAGE, "status": STATUS}.items():
        held[name][damaged] = fill  # run again from nothing, as a missing point is
    return _State(held, bad, damaged, bad_profiles)


def _chunk(root, store, name, dtype, fill):
    """``(values, why)``: the values of variable ``name`` (one chunk), and ``None`` or why they cannot be trusted.

    Values that cannot be trusted come back as the fill value (``None`` when ``dtype`` is).
    """
    try:
        array = root[name]
    except KeyError:
        raise ParameterError(
            f"store = {store!r} is damaged: it has no variable {name}; give a new store",
            "store",
            store,
            "a sweep store with all its variables, or a new path",
        ) from None
    why = None
    if array.nchunks_initialized < array.nchunks:
        why = "missing"
    else:
        why = _cut_short(store, name, array)
    if why is None:
        try:
            return array[...], None
        except Exception as err:  # numcodecs raises RuntimeError, ValueError… for bytes it cannot decode
            why = f"unreadable: {_one_line(err)}"
    return (None if dtype is None else np.full(array.shape, fill, dtype=dtype)), why


def _cut_short(store, name, array):
    """Why the Blosc chunk of ``array`` is not whole, or ``None``: for chunks without a checksum.

    Blosc decodes a chunk cut short without a word, into whatever memory held;
    its 16-byte header gives the chunk's length (bytes 12 to 16, little-endian).
    """
    meta = array.metadata
    if any(f.codec_id == "crc32" for f in meta.filters or ()) or getattr(meta.compressor, "codec_id", "") != "blosc":
        return None  # the checksum sees it (or there is no Blosc header to ask)
    with open(os.path.join(store, name, meta.encode_chunk_key((0,) * array.ndim)), "rb") as f:
        raw = f.read()
    size = int.from_bytes(raw[12:16], "little") if len(raw) >= 16 else None
    return None if size == len(raw) else f"cut short ({len(raw)} bytes of {size or 'a Blosc header'})"


def _check_profiles(root, finished, damaged):
    """The points whose ``h_final`` chunk cannot be read; finished points without a whole surface are damaged."""
    array = root["h_final"]
    try:
        values = array[...]
    except Exception:  # some chunk is unreadable: find which
        values = np.full(array.shape, np.nan)
        unreadable = []
        for idx in np.ndindex(*finished.shape):
            try:
                values[idx] = array[idx]
            except Exception:
                unreadable.append(idx)
    else:
        unreadable = []
    damaged |= finished & np.isnan(values).all(axis=-1)  # a finished point's surface is never all NaN
    for idx in unreadable:
        damaged[idx] |= finished[idx]
    return unreadable


def _todo(state, points, retry_failed=False):
    """The points to run: the missing ones (damaged ones included), and the failed ones if ``retry_failed``."""
    run = (MISSING, FAILED) if retry_failed else (MISSING,)
    return [p for p in points if state.held["status"][p[0]] in run]


def _report(report, state, points, computed):
    if report is None:
        return
    status = np.zeros(1) if state is None else state.held["status"]
    report.update(
        points=len(points),
        already_done=int((status == FINISHED).sum()),
        computed=computed,
        failed=int((status == FAILED).sum()),
        repaired=0 if state is None else int(state.damaged.sum()),
    )


def _write(root, name, values):
    """Write ``values`` as the whole chunk of ``name``; every chunk but ``message``'s is written even when it
    holds only fill values, so that a missing chunk always means a lost one."""
    array = root[name] if name == "message" else root[name].with_config({"write_empty_chunks": True})
    array[...] = values


def _repair(store, spec, state):
    """Make the store say what :func:`_read_store` found, before any point runs.

    The damaged points become missing first, so that a kill from then on
    leaves them missing; then every variable is written again from what the
    sweep holds, the unreadable surfaces are removed, and so are the temporary
    files of writes a kill cut short.
    """
    import zarr

    if state.needs_repair:
        root = zarr.open_group(store, mode="r+", zarr_format=2)
        with _signals_held():
            _write(root, "status", state.held["status"])
            coords = [*spec["grid"], *(_site(spec)[:1] if spec["profiles"] else ())]
            for name in [*_variables(spec), "done", "message", *(n for n in coords if n in state.bad)]:
                _write(root, name, state.held[name])
            for idx in state.bad_profiles:
                root["h_final"][idx] = np.nan  # all fill values: Zarr removes the chunk
    for path in _partial_files(store):
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)


def _partial_files(store):
    """Zarr's temporary files (``<chunk>.<uuid>.partial``) in ``store``: under the lock, left by a killed sweep."""
    return [
        os.path.join(folder, name) for folder, _, names in os.walk(store) for name in names if name.endswith(".partial")
    ]


@contextlib.contextmanager
def _interruptible():
    """Make sure SIGINT and SIGTERM stop the sweep: yields ``interrupted()``, to call where it may stop.

    The handler in place (Python's, raising ``KeyboardInterrupt``, or the
    command line's) raises where the main thread happens to be; where that is a
    garbage-collection callback or a ``__del__`` (distributed has both), Python
    prints "Exception ignored" and carries on, and the signal is lost. Here each
    signal is noted as it is handled; ``interrupted()`` handles it again if the
    sweep is still running, and the lost exception is not printed. A signal that
    lands in a finalizer is only noted: raised there, it might also leave a lock
    held (:mod:`sandspin._signals`).
    """
    if threading.current_thread() is not threading.main_thread():  # only there are Python's handlers run
        yield lambda: None
        return
    caught = []
    old = {}

    def note(signum, frame):
        caught.append(signum)
        handler = old[signum]
        if callable(handler):
            if not in_finalizer(frame):  # there, its exception would be dropped and might leave a lock held
                handler(signum, frame)  # (else interrupted() handles it)
        elif handler in (signal.SIG_DFL, None):  # the process ends, as it would have
            signal.signal(signum, signal.SIG_DFL)
            signal.raise_signal(signum)

    def interrupted():
        if caught:
            signum = caught.pop()
            old[signum](signum, None)  # a callable: where the handler was SIG_DFL, the process has ended

    def unraisable(info, hook=sys.unraisablehook):
        if caught and info.exc_value is not None and not isinstance(info.exc_value, Exception):
            return  # the handler's exception, dropped where it was raised: interrupted() raises it again
        hook(info)

    for sig in (signal.SIGINT, signal.SIGTERM):
        if signal.getsignal(sig) is not signal.SIG_IGN:
            old[sig] = signal.signal(sig, note)
    hook, sys.unraisablehook = sys.unraisablehook, unraisable
    try:
        yield interrupted
    finally:
        sys.unraisablehook = hook
        for sig, handler in old.items():
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)


@contextlib.contextmanager
def _signals_held():
    """Hold SIGINT and SIGTERM back while the block runs, then deliver them: a batch's chunks are written
    together, so that an interrupted sweep leaves no write of its own still going on once it has stopped."""
    if threading.current_thread() is not threading.main_thread():  # only there are Python's handlers run
        yield
        return
    caught = []

    def hold(signum, frame):
        caught.append(signum)

    old = {sig: signal.signal(sig, hold) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)
        for sig in dict.fromkeys(caught):
            signal.raise_signal(sig)


def _batches(points, workers):
    """Points in batches: about four per worker, so that the cores stay busy and results come often."""
    size = max(1, math.ceil(len(points) / (4 * max(1, workers))))
    return [points[i : i + size] for i in range(0, len(points), size)]


def _compute(store, spec, state, todo, total, dask, progress, report, interrupted):
    import zarr
    from distributed import as_completed
    from tqdm.auto import tqdm

    root = zarr.open_group(store, mode="r+", zarr_format=2)
    variables = _variables(spec)
    held = state.held
    bar = tqdm(total=total, initial=total - len(todo), unit="point", desc="sweep", disable=not progress)
    n_workers = max(1, len(dask.scheduler_info().get("workers", {})))
    futures = [dask.submit(run_points, spec, batch, pure=False) for batch in _batches(todo, n_workers)]
    try:
        for future in as_completed(futures):
            results = future.result()
            written = [*variables, "done", "status"]
            for idx, out, error in results:
                if (error or MESSAGE[1]) != held["message"][idx]:
                    held["message"][idx] = error or MESSAGE[1]
                    written = [*variables, "message", "done", "status"]
                if error is None:
                    for name in variables:
                        held[name][idx] = out[name]
                    held["done"][idx], held["status"][idx] = 1, FINISHED
                else:
                    for name, (_, fill, _) in variables.items():
                        held[name][idx] = fill
                    held["done"][idx], held["status"][idx] = 0, FAILED
            # Each chunk is written atomically; the status goes last: a rerun trusts it, so a point whose
            # done flag, message or results were written but not its status is simply computed again.
            with _signals_held():
                if spec["profiles"]:
                    for idx, out, error in results:
                        if error is None:
                            root["h_final"][idx] = out["h_final"]
                for name in written:
                    _write(root, name, held[name])
            bar.update(len(results))
            if report is not None:
                report["computed"] += sum(error is None for _, _, error in results)
                report["failed"] = int((held["status"] == FAILED).sum())
            interrupted()
    finally:
        dask.cancel(futures)
        bar.close()
