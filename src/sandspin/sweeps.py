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
sweep on the same store.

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
import sys
import tempfile
from dataclasses import fields

import numpy as np
import xarray as xr

from . import protocols
from ._validate import ParameterError, check_bool, check_choice, check_int, check_string
from ._version import __version__
from .params import INIT_CHOICES, ExperimentParams, RunParams, SurfaceExperimentParams, SurfaceParams

#: The parameter class of a point, by (physical units?, dimensions of the model).
PARAMS = {
    (False, 1): RunParams,
    (True, 1): ExperimentParams,
    (False, 2): SurfaceParams,
    (True, 2): SurfaceExperimentParams,
}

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
#: What each point of a 1D sweep adds: both sides' kinks.
LINE_RESULTS = {
    "R_k_left": ("f8", np.nan, {"long_name": "kink radius on the R < 0 side", "units": "1"}),
    "R_k_right": ("f8", np.nan, {"long_name": "kink radius on the R > 0 side", "units": "1"}),
}
#: What each point of a 2D sweep adds: the kink circle's centre and residual.
SURFACE_RESULTS = {
    "kink_x0": ("f8", np.nan, {"long_name": "centre of the kink's circle, from the axis (run's length unit)"}),
    "kink_y0": ("f8", np.nan, {"long_name": "centre of the kink's circle, from the axis (run's length unit)"}),
    "kink_residual": ("f8", np.nan, {"long_name": "relative rms residual of the kink's circle", "units": "1"}),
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


def parse_values(name, text):
    """The values of ``--name``: ``a:b:step`` (``b`` excluded), ``x,y,z`` or one value.

    Examples
    --------
    >>> parse_values("alpha", "0:90:30"), parse_values("init", "tilt,spin-then-tilt")
    ([0.0, 30.0, 60.0], ['tilt', 'spin-then-tilt'])
    """
    kind = _kind_of(name)
    check_string(name, text, "text: start:stop:step, a,b,c or one value")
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
        count = int(math.ceil((stop - start) / step - 1e-9))
        if kind is int:
            return [start + i * step for i in range(count)]
        return [round(start + i * step, 12) for i in range(count)]
    return [_number(name, v, kind) if kind is not str else v for v in text.split(",")]


def _number(name, text, kind):
    try:
        return kind(text)
    except ValueError:
        what, allowed = ("an integer", "integers") if kind is int else ("a number", "numbers")
        allowed += ", as start:stop:step, a,b,c or one value"
        raise ParameterError(f"{name} = {text!r} is not {what}: allowed {allowed}", name, text, allowed) from None


def _kind_of(name):
    """The Python type of parameter ``name`` (float, int or str)."""
    if name == "rpm":
        return float
    for cls in PARAMS.values():
        for f in fields(cls):
            if f.name == name:
                if f.type is int:
                    return int
                return float if f.type is float or "float" in str(f.type) else str
    allowed = sorted({f.name for cls in PARAMS.values() for f in fields(cls)} | {"rpm"})
    raise ParameterError(f"{name} is not a run parameter: allowed {', '.join(allowed)}", name, None, allowed)


def _spec(grid, base, fixed, profiles):
    """The plain-data description of a sweep; a store answers only the sweep it was made for."""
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
    for name, values in grid.items():
        _kind_of(name)
        if not values or len(set(map(str, values))) != len(values):
            raise ParameterError(
                f"{name} = {values!r} is not allowed: give distinct values", name, values, "distinct values"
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
    dimensions = base.dimensions
    allowed = {f.name for f in fields(PARAMS[physical, dimensions])} | (set(SCHEDULE_KEYS) if physical else set())
    for name in [*grid, *fixed]:
        if name not in allowed:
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
    if dimensions == 2:  # 1D specs stay as they were, so their stores stay theirs
        spec["dimensions"] = 2
        if profiles:
            raise ParameterError(
                "profiles = True is not allowed for the 2D model: store each run with sandspin run instead",
                "profiles",
                True,
                "False for the 2D model",
            )
    if profiles and set(grid) & {"dR", "R_max", "dr_mm", "radius_cm"}:
        raise ParameterError(
            "profiles = True is not allowed when the grid changes the grid of sites (dR, R_max, dr_mm, radius_cm)",
            "profiles",
            True,
            "False when the grid sweeps dR, R_max, dr_mm or radius_cm",
        )
    points = _points(spec)
    for point in (points[0], points[-1]):
        _build(spec, point)  # refuse bad values before anything is written
    return json.loads(json.dumps(spec))  # as it reads back from the store


def _points(spec):
    """Every point as ``(index tuple, {name: value})``, in C order of the grid."""
    names = list(spec["grid"])
    shape = [len(spec["grid"][n]) for n in names]
    return [(idx, {n: spec["grid"][n][i] for n, i in zip(names, idx, strict=True)}) for idx in np.ndindex(*shape)]


def _build(spec, point):
    """The parameters (and schedule) of one point."""
    values = {**spec["fixed"], **point[1]}
    dimensions = spec.get("dimensions", 1)
    if spec["kind"] == "dimensionless":
        return PARAMS[False, dimensions].from_attrs({**spec["base"], **values}), None
    bucket = {k: v for k, v in values.items() if k not in SCHEDULE_KEYS}
    if "material" in bucket:  # each material brings its own angles, unless the grid gives them
        for angle in ("theta_f", "theta_start", "theta_stop"):
            bucket.setdefault(angle, None)
    params = PARAMS[True, dimensions].from_attrs({**spec["base"], **bucket})
    check_choice("init", values.get("init", "tilt"), INIT_CHOICES)
    alpha = float(values.get("alpha", RunParams().alpha))
    rotations = int(values.get("max_rotations", RunParams().max_rotations))
    if values.get("init", "tilt") == "spin-then-tilt":
        tilt = int(values.get("tilt_rotations", RunParams().tilt_rotations))
        schedule = protocols.spin_then_tilt(alpha, values["rpm"], tilt, rotations)
    else:
        schedule = protocols.tilt_then_spin(alpha, values["rpm"], rotations)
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
    from .simulate import run

    params, schedule = _build(spec, point)
    ds = run(params, schedule)
    line = spec.get("dimensions", 1) == 1
    names = ("R_k", "R_c", "R_c_phi", *(LINE_RESULTS if line else SURFACE_RESULTS))
    out = {name: float(ds[name]) for name in names}
    out["rotations"] = int(ds.attrs["rotations"])
    out["steady"] = int(ds.attrs["steady"])
    if spec["kind"] == "physical":
        out["r_k"] = float(ds.r_k)
        outside = (ds.r_k_left.isnull() or ds.r_k_right.isnull()) if line else ds.r_k.isnull()
        out["kink_outside_container"] = int(bool(outside))
    if spec["profiles"]:
        out["h_final"] = ds.h.values[-1].copy()
    return point[0], out


def _variables(spec):
    out = dict(RESULTS)
    out.update(LINE_RESULTS if spec.get("dimensions", 1) == 1 else SURFACE_RESULTS)
    if spec["kind"] == "physical":
        out.update(PHYSICAL_RESULTS)
    return out


def _empty_store(path, spec):
    """Create the store, every point missing, atomically: it is complete or absent."""
    names = list(spec["grid"])
    shape = tuple(len(spec["grid"][n]) for n in names)
    data = {
        name: (names, np.full(shape, fill, dtype=dtype), attrs)
        for name, (dtype, fill, attrs) in _variables(spec).items()
    }
    data["done"] = (names, np.zeros(shape, dtype=DONE[0]), DONE[2])
    data["status"] = (names, np.full(shape, MISSING, dtype=STATUS[0]), STATUS[2])
    coords = {n: (n, np.asarray(spec["grid"][n])) for n in names}
    encoding = {name: {"chunks": shape} for name in data}  # scalars: one chunk, rewritten whole at each flush
    for name, (dtype, _, _) in {**_variables(spec), "done": DONE, "status": STATUS}.items():
        # floats are missing as NaN; integers keep their dtype, their "missing" value is in the data
        encoding[name]["_FillValue"] = np.nan if dtype == "f8" else None
    # messages: variable-length UTF-8 in one chunk, no file until a point fails
    data["message"] = (names, np.full(shape, MESSAGE[1], dtype=MESSAGE[0]), MESSAGE[2])
    encoding["message"] = {"chunks": shape}
    if spec["profiles"]:
        params, _ = _build(spec, _points(spec)[0])
        from .models import site_radii

        site = "r" if spec["kind"] == "physical" else "R"
        coords[site] = (site, site_radii(params), {"units": "m" if site == "r" else "g/omega^2"})
        data["h_final"] = (
            [*names, site],
            np.full((*shape, params.n_sites), np.nan),
            {"long_name": "surface at the last step", "units": "m" if site == "r" else "g/omega^2"},
        )
        encoding["h_final"] = {"chunks": (1,) * len(names) + (params.n_sites,), "_FillValue": np.nan}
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
    with a ``ParameterError`` naming ``scheduler``.
    """
    import dask
    from distributed import Client, LocalCluster

    if client is not None:
        yield client
        return
    if scheduler is not None:
        with _connect(scheduler) as made:
            yield made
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
        LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=processes,
            dashboard_address=None,
            silence_logs=logging.WARNING,
        ) as cluster,
        Client(cluster) as made,
    ):
        yield made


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
        Filled with ``{"points", "already_done", "computed", "failed"}``: all
        points, those finished before this call, those finished by it, and
        those failed (``status = 2``) at its end.
    retry_failed : bool
        Also run again the points that failed before.

    Bad input raises :class:`~sandspin._validate.ParameterError` before
    anything is written; no store is made until the cluster is there.
    """
    spec = _spec(grid, base, fixed, profiles)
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
    todo = _todo(store, spec, points, retry_failed) if _exists(store) else points
    _report(report, store, spec, points, computed=0)
    if todo:
        # The store is made once the cluster is there (an unreachable scheduler leaves nothing behind);
        # the lock is taken once the workers exist: forked workers must not inherit it.
        with _client(client, scheduler, workers, processes) as dask:
            if not _exists(store):
                _empty_store(store, spec)
            with _locked(store):
                todo = _todo(store, spec, points, retry_failed)  # another sweep may have added points meanwhile
                _report(report, store, spec, points, computed=0)
                _compute(store, spec, todo, len(points), dask, progress, report)
    return open_store(store)


def open_store(store):
    """The sweep's results as a Dataset (loaded): missing and failed points as NaN and -1, with their ``status``.

    ``message`` is fixed-width unicode, as wide as the longest message.
    """
    ds = xr.open_zarr(store, consolidated=True, chunks=None).load()
    if "message" in ds:
        text = ds.message.values
        width = int(np.strings.str_len(text).max()) if text.size else 0
        ds["message"] = ds.message.copy(data=text.astype(f"<U{max(1, width)}"))
        ds.message.encoding = {}
    return ds


def _status(store, spec):
    """The ``status`` of every point of the store (refusing a store of another sweep)."""
    import zarr

    try:
        root = zarr.open_group(store, mode="r", zarr_format=2)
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
    return root["status"][...]


def _todo(store, spec, points, retry_failed=False):
    """The points of ``spec`` to run: the missing ones, and the failed ones if ``retry_failed``."""
    status = _status(store, spec)
    run = (MISSING, FAILED) if retry_failed else (MISSING,)
    return [p for p in points if status[p[0]] in run]


def _report(report, store, spec, points, computed):
    if report is None:
        return
    status = _status(store, spec) if _exists(store) else np.zeros(1)
    report.update(
        points=len(points),
        already_done=int((status == FINISHED).sum()),
        computed=computed,
        failed=int((status == FAILED).sum()),
    )


def _batches(points, workers):
    """Points in batches: about four per worker, so that the cores stay busy and results come often."""
    size = max(1, math.ceil(len(points) / (4 * max(1, workers))))
    return [points[i : i + size] for i in range(0, len(points), size)]


def _compute(store, spec, todo, total, dask, progress, report):
    import zarr
    from distributed import as_completed
    from tqdm.auto import tqdm

    root = zarr.open_group(store, mode="r+", zarr_format=2)
    variables = _variables(spec)
    held = {name: root[name][...] for name in [*variables, "message", "done", "status"]}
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
                    if spec["profiles"]:
                        root["h_final"][idx] = out["h_final"]
                    held["done"][idx], held["status"][idx] = 1, FINISHED
                else:
                    for name, (_, fill, _) in variables.items():
                        held[name][idx] = fill
                    held["done"][idx], held["status"][idx] = 0, FAILED
            # Each chunk is written atomically; the status goes last: a rerun trusts it, so a point whose
            # done flag, message or results were written but not its status is simply computed again.
            for name in written:
                root[name][...] = held[name]
            bar.update(len(results))
            if report is not None:
                report["computed"] += sum(error is None for _, _, error in results)
                report["failed"] = int((held["status"] == FAILED).sum())
    finally:
        dask.cancel(futures)
        bar.close()
