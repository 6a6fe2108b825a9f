"""The experiment in LAMMPS: fill the bucket, settle, tilt, spin up, rotate; snapshots as xarray.

Frame: the bucket's axis is LAMMPS's z (regions must be axis-aligned), so
gravity is tilted instead of the bucket: after the grains settle upright,
gravity turns from ``-z`` to ``(-sin α, 0, -cos α)`` with the bucket at rest
(the paper's "first tilt, then rotate": the surface levels in the lab). The
bucket then spins up about +z; its side and bottom walls move with it, and
wall friction drags the grains along. The lab's high side is +x.

The run goes in chunks, each a LAMMPS process that starts from the previous
chunk's restart file: preparation, spin-up, then ``checkpoint_every``
rotations at a time. A chunk's restart is renamed into place only once the
chunk has finished, so a run started again carries on after its last whole
chunk.
"""

import contextlib
import glob
import json
import math
import os
import time

import numpy as np
import xarray as xr

from .._io import atomic_path, read_json
from .._validate import ParameterError
from .._version import __version__
from ..params.units import STANDARD_GRAVITY as G
from .engine import run_script
from .params import DEMRun

DUMP_COLUMNS = ("id", "radius", "x", "y", "z", "vx", "vy", "vz", "c_contacts")


def header(material, dt, boundary="f f f"):
    """The start of every input: SI units, spheres, neighbour lists sized to the grains, the time step."""
    m = material
    return f"""units si
atom_style sphere
boundary {boundary}
newton off
comm_modify vel yes
processors * * 1
neighbor {0.3 * m.grain_m:g} bin
neigh_modify delay 0 every 1 check yes
timestep {dt:.9g}
"""


def pour(material, grains, seed):
    """Grains at random places in the region ``fill``, diameters uniform in ``d (1 ± polydispersity)``."""
    m = material
    spacing = 1.05 * m.grain_m * (1 + m.polydispersity)  # no two grains overlap when poured
    return f"""create_atoms 1 random {grains} {seed} fill overlap {spacing:g} maxtry 500
variable diameter atom {m.grain_m:g}*(1.0+{m.polydispersity:g}*(2.0*random(0,1,{seed + 1})-1.0))
set type 1 diameter {m.grain_m:g}
set group all diameter v_diameter
set type 1 density {m.density:g}
"""


def _physics(run, theta):
    """Pair style, bucket walls (turned by the angle ``theta``, an expression in ``time``), integration, contacts."""
    model = run.material.contact_model()
    cylinder = f"cylinder z 0 0 {run.radius_m:g} 0.0 {_height(run):g} side in"
    turning = "units box rotate v_theta 0 0 0 0 0 1"
    if run.frictionless_side_wall:  # the floor (the lower cap alone) and the curved side (it alone), apart
        side = run.material.contact_model(frictionless=True)
        walls = f"""region floor {cylinder} open 2 open 3 {turning}
fix floor all wall/gran/region granular {model} region floor
region side {cylinder} open 1 open 2 {turning}
fix side all wall/gran/region granular {side} region side"""
    else:
        walls = f"""region bucket {cylinder} open 2 {turning}
fix walls all wall/gran/region granular {model} region bucket"""
    return f"""pair_style granular
pair_coeff * * {model}
variable theta equal {theta}
{walls}
fix integrate all nve/sphere
compute contacts all contact/atom
compute ke all ke
thermo_style custom step time c_ke
thermo_modify norm no flush yes
"""


def _height(run):
    """Bucket height: room for the grains poured at a quarter packing, and then some."""
    volume = run.grains * math.pi / 6.0 * run.material.grain_m**3
    return 1.5 * volume / 0.25 / (math.pi * run.radius_m**2) + 4 * run.material.grain_m


def timestep(run):
    """A time step that divides one rotation into ``snapshots_per_rotation`` equal snapshot intervals."""
    per_snapshot = math.ceil(run.period / run.snapshots_per_rotation / run.material.timestep())
    return run.period / (run.snapshots_per_rotation * per_snapshot), per_snapshot


def prepare_script(run, dt):
    m = run.material
    lo, hi = 0.5 * m.grain_m, _height(run) - m.grain_m
    a = math.radians(run.alpha)
    t_settle, t_tilt = run.settle_s, run.tilt_s
    steps = math.ceil((t_settle + t_tilt + 0.5 * t_settle) / dt)
    # the tilt of gravity goes from 0 to alpha between t_settle and t_settle + t_tilt
    t1, t2 = t_settle, t_settle + max(t_tilt, 1e-12)
    tilt = f"{a:.12g}*ternary(time<{t1:g},0.0,ternary(time>{t2:g},1.0,(time-{t1:g})/{t2 - t1:g}))"
    return (
        header(run.material, dt)
        + f"""region domain block {-1.05 * run.radius_m:g} {1.05 * run.radius_m:g} {-1.05 * run.radius_m:g} \
{1.05 * run.radius_m:g} {-m.grain_m:g} {_height(run) + m.grain_m:g} units box
create_box 1 domain
region fill cylinder z 0 0 {run.radius_m - 0.6 * m.grain_m:g} {lo:g} {hi:g} units box
"""
        + pour(m, run.grains, run.seed)
        + _physics(run, 0.0)
        + f"""variable tilt equal {tilt}
variable gx equal -sin(v_tilt)
variable gz equal -cos(v_tilt)
fix gravity all gravity {G} vector v_gx 0.0 v_gz
thermo {max(1, steps // 50)}
run {steps}
"""
    )


def spin_script(run, dt, restart_in, restart_out, dump, t0, theta0, steps, ramp, every):
    """One chunk of spinning: ``steps`` steps from time ``t0``, bucket angle ``theta0`` (radians).

    ``ramp``: ω rises linearly from 0 to its final value over the chunk.
    """
    a = math.radians(run.alpha)
    w = run.omega
    if ramp:
        theta = f"{theta0:.15g}+0.5*{w:.15g}*(time-{t0:.15g})^2/{steps * dt:.15g}"
    else:
        theta = f"{theta0:.15g}+{w:.15g}*(time-{t0:.15g})"
    columns = " ".join(DUMP_COLUMNS)
    return (
        header(run.material, dt)
        + f"read_restart {restart_in}\n"
        + _physics(run, theta)
        + f"""fix gravity all gravity {G} vector {-math.sin(a):.15g} 0.0 {-math.cos(a):.15g}
dump snap all custom {every} {dump} {columns}
dump_modify snap sort id format float %.10g
thermo {max(1, steps // 20)}
run {steps}
write_restart {restart_out}
"""
    )


def _chunks(run, dt, per_snapshot, checkpoint_every):
    """``(name, start time, start angle, steps, ramp)`` of every chunk after the preparation."""
    steps_rotation = per_snapshot * run.snapshots_per_rotation
    t = math.ceil((run.settle_s + run.tilt_s + 0.5 * run.settle_s) / dt) * dt
    spin_steps = max(1, round(run.spinup_s / dt / per_snapshot)) * per_snapshot
    chunks = [("spinup", t, 0.0, spin_steps, True)]
    theta = 0.5 * run.omega * spin_steps * dt
    t += spin_steps * dt
    done = 0
    while done < run.rotations:
        n = min(checkpoint_every, run.rotations - done)
        chunks.append((f"rotations{done + 1:03d}-{done + n:03d}", t, theta, n * steps_rotation, False))
        t += n * steps_rotation * dt
        theta += run.omega * n * steps_rotation * dt
        done += n
    return chunks


def run_bucket(run, folder, ranks=1, checkpoint_every=1, progress=False):
    """Run (or carry on) the experiment in ``folder``; return the snapshots of the rotations at full speed.

    Writes ``snapshots.nc`` there too. ``ranks`` LAMMPS processes share the
    work (MPI); ``checkpoint_every`` rotations make one chunk.
    """
    from tqdm.auto import tqdm

    if not isinstance(run, DEMRun):
        raise ValueError(f"run = {run!r} is not allowed: give a DEMRun")
    os.makedirs(folder, exist_ok=True)
    _claim_folder(run, folder)
    dt, per_snapshot = timestep(run)
    chunks = _chunks(run, dt, per_snapshot, checkpoint_every)
    end_time = chunks[-1][1] + chunks[-1][3] * dt
    bar = tqdm(
        total=end_time,
        desc="simulated time (s)",
        disable=not progress,
        bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} [{elapsed}<{remaining}]",
    )
    timings = _Timings(os.path.join(folder, "timings.json"))
    previous = "prepared.restart"
    if not os.path.exists(os.path.join(folder, previous)):
        text = prepare_script(run, dt) + "write_restart prepared.part\n"
        with timings.chunk("prepare", math.ceil((run.settle_s + run.tilt_s + 0.5 * run.settle_s) / dt), ranks):
            run_script(text, folder, "prepare", ranks, end_time, bar if progress else None)
        os.replace(os.path.join(folder, "prepared.part"), os.path.join(folder, previous))
    for name, t0, theta0, steps, ramp in chunks:
        restart = f"{name}.restart"
        if not os.path.exists(os.path.join(folder, restart)):
            text = spin_script(run, dt, previous, f"{name}.part", f"{name}.dump", t0, theta0, steps, ramp, per_snapshot)
            with timings.chunk(name, steps, ranks):
                run_script(text, folder, name, ranks, end_time, bar if progress else None)
            os.replace(os.path.join(folder, f"{name}.part"), os.path.join(folder, restart))
        previous = restart
    bar.close()
    ds = read_snapshots(run, folder, dt, chunks)
    with atomic_path(os.path.join(folder, "snapshots.nc")) as tmp:
        ds.to_netcdf(tmp)
    return ds


#: The parameters of the run whose chunks a folder holds, written before the first chunk.
RUN_RECORD = "run.json"


def _claim_folder(run, folder):
    """Refuse ``folder`` when its chunks belong to another run; else record ``run`` there.

    A resumed run reuses every restart it finds, so they must come from the same bucket, grains and material:
    every parameter but the rotations (more rotations extend a run) must match the record. A folder with
    restarts and no record (made before records were kept) is taken as it is, and recorded.
    """
    path = os.path.join(folder, RUN_RECORD)
    mine = json.loads(json.dumps({k: v for k, v in run.as_attrs().items() if k != "rotations"}))
    kept = read_json(path)
    changed = [k for k in mine if k in kept and kept[k] != mine[k]]
    if changed:
        k = changed[0]
        allowed = f"an empty folder, or one holding the same run ({k} = {kept[k]!r}; only rotations may change)"
        raise ParameterError(
            f"folder = {os.fspath(folder)!r} is not allowed: it holds the chunks of a run with {k} = {kept[k]!r}, "
            f"not {mine[k]!r}; give {allowed}",
            "folder",
            os.fspath(folder),
            allowed,
        )
    if kept != mine:
        with atomic_path(path) as tmp, open(tmp, "w") as f:
            json.dump(mine, f, indent=1)


class _Timings:
    """Wall time and steps of every chunk, kept in ``timings.json`` across resumed runs."""

    def __init__(self, path):
        self.path = path
        self.data = read_json(path)

    @contextlib.contextmanager
    def chunk(self, name, steps, ranks):
        start = time.perf_counter()
        yield
        self.data[name] = {"wall_s": time.perf_counter() - start, "steps": steps, "ranks": ranks}
        with atomic_path(self.path) as tmp, open(tmp, "w") as f:
            json.dump(self.data, f, indent=1)


def cost(folder, grains):
    """Wall time (s), steps and µs per grain-step of the chunks run in ``folder``, from ``timings.json``."""
    path = os.path.join(folder, "timings.json")
    data = read_json(path)
    wall = sum(c["wall_s"] for c in data.values())
    steps = sum(c["steps"] for c in data.values())
    ranks = sorted({c["ranks"] for c in data.values()})
    return {
        "wall_s": wall,
        "steps": steps,
        "us_per_grain_step": 1e6 * wall / (grains * steps) if steps else None,
        "ranks": ranks,
    }


def read_dump(path):
    """Every snapshot of a LAMMPS text dump: ``[(timestep, array of DUMP_COLUMNS)], …]``."""
    out = []
    with open(path) as f:
        lines = f.read().split("ITEM: TIMESTEP\n")[1:]
    for block in lines:
        rows = block.splitlines()
        step = int(rows[0])
        n = int(rows[2])
        data = np.loadtxt(rows[-n:], ndmin=2) if n else np.empty((0, len(DUMP_COLUMNS)))
        out.append((step, data))
    return out


def read_snapshots(run, folder, dt, chunks=None):
    """The snapshots of the rotations at full speed as a Dataset over ``(snapshot, grain)``."""
    if chunks is None:
        chunks = _chunks(run, dt, timestep(run)[1], 1)
    t_full = chunks[1][1]
    theta_full = chunks[1][2]
    seen, rows = set(), []
    for path in sorted(glob.glob(os.path.join(folder, "rotations*.dump"))):
        for step, data in read_dump(path):
            if step not in seen:
                seen.add(step)
                rows.append((step, data))
    rows.sort(key=lambda item: item[0])
    if not rows:
        raise ValueError(f"folder = {folder!r} holds no snapshots of the rotations")
    steps = np.array([s for s, _ in rows])
    time = steps * dt
    data = np.stack([d[np.argsort(d[:, 0])] for _, d in rows])
    col = {name: i for i, name in enumerate(DUMP_COLUMNS)}
    theta = theta_full + run.omega * (time - t_full)
    length = {"units": "m"}
    speed = {"units": "m/s"}
    ds = xr.Dataset(
        {
            "x": (("snapshot", "grain"), data[:, :, col["x"]], {"long_name": "position, lab frame", **length}),
            "y": (("snapshot", "grain"), data[:, :, col["y"]], length),
            "z": (("snapshot", "grain"), data[:, :, col["z"]], {"long_name": "height along the bucket axis", **length}),
            "vx": (("snapshot", "grain"), data[:, :, col["vx"]], speed),
            "vy": (("snapshot", "grain"), data[:, :, col["vy"]], speed),
            "vz": (("snapshot", "grain"), data[:, :, col["vz"]], speed),
            "radius": ("grain", data[0, :, col["radius"]], length),
            "contacts": (("snapshot", "grain"), data[:, :, col["c_contacts"]].astype(int), {"long_name": "contacts"}),
            "theta": ("snapshot", theta, {"long_name": "bucket angle about +z since the spin-up", "units": "rad"}),
            "time": ("snapshot", time, {"units": "s"}),
        },
        coords={"snapshot": np.arange(len(rows)), "grain": data[0, :, col["id"]].astype(int)},
        attrs={
            **run.as_attrs(),
            "timestep_s": dt,
            "engine": "LAMMPS (pair_style granular), driven by sandspin",
            "frame": "lab: bucket axis +z, gravity (-sin alpha, 0, -cos alpha) g, bucket turning about +z",
            "sandspin_version": __version__,
        },
    )
    return ds
