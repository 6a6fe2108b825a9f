"""Parameter sweeps on Dask, from this machine's cores to a cluster, into a resumable Zarr store.

A sweep is a grid over run parameters; every point is a full run with its
kink analysis. Points run on a Dask ``distributed`` cluster: a
``LocalCluster`` over the local cores by default, or any scheduler given by
address or :class:`distributed.Client` — one code path. Results go into the
Zarr store as they finish, one chunk per point and variable, each written
atomically, the point's ``done`` flag last. Run the same sweep again after an
interruption (Ctrl-C, kill -9) and only the missing points are computed; the
finished store is the same as that of an uninterrupted run. A lock held for
the whole sweep refuses a second sweep on the same store.

Examples
--------
>>> import tempfile, os
>>> from sandspin.params import RunParams
>>> grid = {"alpha": [30.0, 45.0]}
>>> base = RunParams(R_max=1.5, dR=0.05, dphi_deg=6.0)
>>> with tempfile.TemporaryDirectory() as d:
...     ds = sweep(os.path.join(d, "s.zarr"), grid, base, workers=1, processes=False)
...     ds.R_k.values.round(3).tolist(), int(ds.done.sum())
([0.0, 1.1], 2)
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
from ._validate import check_choice
from ._version import __version__
from .params import INIT_CHOICES, ExperimentParams, RunParams

#: Parameters of a physical sweep that belong to the schedule, not to the bucket.
SCHEDULE_KEYS = ("alpha", "rpm", "init", "max_rotations", "tilt_rotations")

#: What each point stores: name -> (dtype, fill value, attributes).
RESULTS = {
    "R_k": ("f8", np.nan, {"long_name": "kink radius r_k omega^2/g, mean of both sides", "units": "1"}),
    "R_k_left": ("f8", np.nan, {"long_name": "kink radius on the R < 0 side", "units": "1"}),
    "R_k_right": ("f8", np.nan, {"long_name": "kink radius on the R > 0 side", "units": "1"}),
    "R_c": ("f8", np.nan, {"long_name": "critical radius, Eq. 7", "units": "1"}),
    "R_c_phi": ("f8", np.nan, {"long_name": "azimuthal critical radius", "units": "1"}),
    "rotations": ("i4", -1, {"long_name": "rotations of the last segment"}),
    "steady": ("i1", -1, {"long_name": "kink steady at the end (1) or not (0)"}),
}
PHYSICAL_RESULTS = {
    "r_k": ("f8", np.nan, {"long_name": "kink radius, mean of both sides", "units": "m"}),
    "kink_outside_container": ("i1", -1, {"long_name": "the fluid region reaches the wall (1)"}),
}
DONE = ("i1", 0, {"long_name": "point computed (1) or still missing (0)"})


def parse_values(name, text):
    """The values of ``--name``: ``a:b:step`` (``b`` excluded), ``x,y,z`` or one value.

    Examples
    --------
    >>> parse_values("alpha", "0:90:30"), parse_values("init", "tilt,spin-then-tilt")
    ([0.0, 30.0, 60.0], ['tilt', 'spin-then-tilt'])
    """
    kind = _kind_of(name)
    if ":" in text and kind is not str:
        parts = text.split(":")
        if len(parts) != 3:
            raise ValueError(f"{name} = {text!r} is not allowed: give start:stop:step, a,b,c or one value")
        start, stop, step = (_number(name, p, float) for p in parts)
        if not step > 0 or not stop > start:
            raise ValueError(f"{name} = {text!r} is out of range: allowed start < stop and step > 0")
        count = int(math.ceil((stop - start) / step - 1e-9))
        values = [round(start + i * step, 12) for i in range(count)]
        return [kind(v) if kind is int else v for v in values]
    return [_number(name, v, kind) if kind is not str else v for v in text.split(",")]


def _number(name, text, kind):
    try:
        return kind(text)
    except ValueError:
        raise ValueError(f"{name} = {text!r} is not a number") from None


def _kind_of(name):
    """The Python type of parameter ``name`` (float, int or str)."""
    if name == "rpm":
        return float
    for cls in (RunParams, ExperimentParams):
        for f in fields(cls):
            if f.name == name:
                if f.type is int:
                    return int
                return float if f.type is float or "float" in str(f.type) else str
    allowed = sorted({f.name for cls in (RunParams, ExperimentParams) for f in fields(cls)} | {"rpm"})
    raise ValueError(f"{name} is not a run parameter: allowed {', '.join(allowed)}")


def _spec(grid, base, fixed, profiles):
    """The plain-data description of a sweep; a store answers only the sweep it was made for."""
    if not grid:
        raise ValueError("grid = {} is not allowed: give at least one parameter with its values")
    grid = {name: list(values) for name, values in grid.items()}
    fixed = dict(fixed or {})
    for name, values in grid.items():
        _kind_of(name)
        if not values or len(set(map(str, values))) != len(values):
            raise ValueError(f"{name} = {values!r} is not allowed: give distinct values")
    for name in fixed:
        _kind_of(name)
        if name in grid:
            raise ValueError(f"{name} is both swept and fixed: give it once")
    physical = "rpm" in grid or "rpm" in fixed or isinstance(base, ExperimentParams)
    base = base or (ExperimentParams() if physical else RunParams())
    if physical and not isinstance(base, ExperimentParams):
        raise ValueError("base is a RunParams but the sweep sets rpm: give an ExperimentParams base")
    if physical and "rpm" not in grid and "rpm" not in fixed:
        raise ValueError("rpm is missing: a sweep in physical units needs rpm, swept or fixed")
    allowed = (
        {f.name for f in fields(ExperimentParams)} | set(SCHEDULE_KEYS)
        if physical
        else {f.name for f in fields(RunParams)}
    )
    for name in [*grid, *fixed]:
        if name not in allowed:
            hint = "it belongs to runs in physical units: give rpm" if not physical else "give dr_mm and radius_cm"
            raise ValueError(
                f"{name} is not a parameter of this {'physical' if physical else 'dimensionless'} sweep: {hint}"
            )
    spec = {
        "kind": "physical" if physical else "dimensionless",
        "grid": grid,
        "fixed": fixed,
        "base": base.as_attrs(),
        "profiles": bool(profiles),
    }
    if profiles and set(grid) & {"dR", "R_max", "dr_mm", "radius_cm"}:
        raise ValueError(
            "profiles = True is not allowed when the grid changes the grid of sites (dR, R_max, dr_mm, radius_cm)"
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
    if spec["kind"] == "dimensionless":
        return RunParams.from_attrs({**spec["base"], **values}), None
    bucket = {k: v for k, v in values.items() if k not in SCHEDULE_KEYS}
    if "material" in bucket and "theta_f" not in bucket:
        bucket["theta_f"] = None  # each material brings its own angle
    params = ExperimentParams.from_attrs({**spec["base"], **bucket})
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
    """Run a batch of points of ``spec``: ``[(index, results), …]`` (what a Dask task computes)."""
    return [run_point(spec, point) for point in points]


def run_point(spec, point):
    """Run one point of ``spec`` and return ``(index, results)``."""
    from .simulate import run

    params, schedule = _build(spec, point)
    ds = run(params, schedule)
    out = {name: float(ds[name]) for name in ("R_k", "R_k_left", "R_k_right", "R_c", "R_c_phi")}
    out["rotations"] = int(ds.attrs["rotations"])
    out["steady"] = int(ds.attrs["steady"])
    if spec["kind"] == "physical":
        out["r_k"] = float(ds.r_k)
        out["kink_outside_container"] = int(bool(ds.r_k_left.isnull() or ds.r_k_right.isnull()))
    if spec["profiles"]:
        out["h_final"] = ds.h.values[-1].copy()
    return point[0], out


def _variables(spec):
    out = dict(RESULTS)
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
    coords = {n: (n, np.asarray(spec["grid"][n])) for n in names}
    encoding = {name: {"chunks": shape} for name in data}  # scalars: one chunk, rewritten whole at each flush
    for name, (dtype, _, _) in {**_variables(spec), "done": DONE}.items():
        # floats are missing as NaN; integers keep their dtype, their "missing" value is in the data
        encoding[name]["_FillValue"] = np.nan if dtype == "f8" else None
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
    """A Dask client: the one given, one for ``scheduler``, or a LocalCluster over the local cores."""
    import dask
    from distributed import Client, LocalCluster

    if client is not None:
        yield client
        return
    if scheduler is not None:
        with Client(scheduler) as made:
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
):
    """Run every missing point of ``grid`` and return the whole store as a Dataset.

    Parameters
    ----------
    store : str or path
        The Zarr store (a folder). Made if absent; if present it must hold the
        same sweep, and only its missing points are computed.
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
        ``tcp://127.0.0.1:8786``), else a LocalCluster of ``workers``
        processes (default: one per core; ``processes=False`` for threads).
    profiles : bool
        Also store every point's final surface.
    progress : bool
        Show a progress bar (points done, rate, time left).
    report : dict, optional
        Filled with ``{"points", "already_done", "computed"}``.
    """
    spec = _spec(grid, base, fixed, profiles)
    store = os.fspath(store)
    if not os.path.isdir(store):
        _empty_store(store, spec)
    points = _points(spec)
    missing = _missing(store, spec, points)
    if report is not None:
        report.update(points=len(points), already_done=len(points) - len(missing), computed=0)
    if missing:
        # The lock is taken once the workers exist: forked workers must not inherit it.
        with _client(client, scheduler, workers, processes) as dask, _locked(store):
            missing = _missing(store, spec, points)  # another sweep may have added points meanwhile
            if report is not None:
                report["already_done"] = len(points) - len(missing)
            _compute(store, spec, missing, len(points), dask, progress, report)
    return open_store(store)


def open_store(store):
    """The sweep's results as a Dataset (loaded), missing points as NaN, -1 and ``done = 0``."""
    return xr.open_zarr(store, consolidated=True).load()


def _missing(store, spec, points):
    """The points of ``spec`` the store has not got yet (refusing a store of another sweep)."""
    import zarr

    root = zarr.open_group(store, mode="r", zarr_format=2)
    if json.loads(root.attrs.get("sweep", "null")) != spec:
        raise ValueError(
            f"store = {store!r} holds a different sweep: give the same grid and settings, or another store"
        )
    done = root["done"][...]
    return [p for p in points if not done[p[0]]]


def _batches(points, workers):
    """Points in batches: about four per worker, so that the cores stay busy and results come often."""
    size = max(1, math.ceil(len(points) / (4 * max(1, workers))))
    return [points[i : i + size] for i in range(0, len(points), size)]


def _compute(store, spec, missing, total, dask, progress, report):
    import zarr
    from distributed import as_completed
    from tqdm.auto import tqdm

    root = zarr.open_group(store, mode="r+", zarr_format=2)
    scalars = list(_variables(spec))
    held = {name: root[name][...] for name in [*scalars, "done"]}
    bar = tqdm(total=total, initial=total - len(missing), unit="point", desc="sweep", disable=not progress)
    n_workers = max(1, len(dask.scheduler_info().get("workers", {})))
    futures = [dask.submit(run_points, spec, batch, pure=False) for batch in _batches(missing, n_workers)]
    try:
        for future in as_completed(futures):
            results = future.result()
            for idx, out in results:
                for name in scalars:
                    held[name][idx] = out[name]
                held["done"][idx] = 1
                if spec["profiles"]:
                    root["h_final"][idx] = out["h_final"]
            for name in scalars:  # each chunk is written atomically; the done flags go last
                root[name][...] = held[name]
            root["done"][...] = held["done"]
            bar.update(len(results))
            if report is not None:
                report["computed"] += len(results)
    finally:
        dask.cancel(futures)
        bar.close()
