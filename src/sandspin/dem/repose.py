"""The angle of repose of the DEM material: the lifted-cylinder test, in the same engine.

Grains fill a cylinder standing on a floor (both with the grains' own
contact law); the cylinder is removed and the grains slump into a heap. The
heap's flank angle, fitted sector by sector on the surface grains, is the
material's angle of repose; the automaton is then run at that θ_f.

Examples
--------
>>> import numpy as np
>>> r = np.linspace(0, 0.05, 400)
>>> round(fit_flank(r, np.clip(0.02 - np.tan(np.radians(30)) * r, 0, None), 0.001), 1)
30.1
"""

import math
import os

import numpy as np
import xarray as xr

from .._io import atomic_path
from .._validate import check_int, check_number
from .bucket import G, header, pour, read_dump
from .engine import run_script
from .params import DEMMaterial


def repose_script(material, grains, radius_m, seed, settle_s, slump_s):
    m = material
    height = 1.6 * grains * math.pi / 6 * m.grain_m**3 / 0.3 / (math.pi * radius_m**2) + 4 * m.grain_m
    dt = m.timestep()
    model = m.contact_model()
    floor_size = 6 * radius_m + height
    settle, slump = math.ceil(settle_s / dt), math.ceil(slump_s / dt)
    return (
        header(m, dt, "f f f")
        + f"""region domain block {-floor_size:g} {floor_size:g} {-floor_size:g} {floor_size:g} \
{-m.grain_m:g} {height + m.grain_m:g} units box
create_box 1 domain
region fill cylinder z 0 0 {radius_m - 0.6 * m.grain_m:g} {0.5 * m.grain_m:g} {height - m.grain_m:g} units box
"""
        + pour(m, grains, seed)
        + f"""pair_style granular
pair_coeff * * {model}
region tube cylinder z 0 0 {radius_m:g} 0.0 {height:g} side in open 1 open 2 units box
fix floor all wall/gran granular {model} zplane 0.0 NULL
fix tube all wall/gran/region granular {model} region tube
fix gravity all gravity {G} vector 0.0 0.0 -1.0
fix integrate all nve/sphere
compute ke all ke
thermo_style custom step time c_ke
thermo {max(1, settle // 20)}
run {settle}
unfix tube
thermo {max(1, slump // 20)}
run {slump}
write_dump all custom heap.dump id radius x y z vx vy vz modify sort id
"""
    )


def fit_flank(r, top, d, low=0.2, high=0.8):
    """Angle (degrees) of a heap's flank: a line fitted to the surface where it is 20–80 % of its peak.

    The surface is the highest grain top in each ring one diameter wide.
    """
    r, top = np.asarray(r, dtype=float), np.asarray(top, dtype=float)
    bins = np.floor(r / d).astype(int)
    n = bins.max() + 1
    peak = np.full(n, -np.inf)
    np.maximum.at(peak, bins, top)
    centres = (np.arange(n) + 0.5) * d
    have = np.isfinite(peak)
    rows = have & (peak > low * peak[have].max()) & (peak < high * peak[have].max())
    if rows.sum() < 3:
        return float("nan")
    slope = np.polyfit(centres[rows], peak[rows], 1)[0]
    return round(float(np.degrees(np.arctan(-slope))), 6)


def heap_angle(x, y, top, d, sectors=4):
    """The heap's angle of repose over all azimuths, and its standard error from ``sectors`` separate fits.

    Heights count from the top of one grain lying on the floor: the grains
    that run out over the floor make a single layer that is not the heap's.
    """
    cx, cy = np.average(x, weights=top), np.average(y, weights=top)
    r = np.hypot(x - cx, y - cy)
    az = np.arctan2(y - cy, x - cx)
    above = np.clip(top - d, 0.0, None)
    whole = fit_flank(r, above, d)
    sector = ((az + math.pi) / (2 * math.pi) * sectors).astype(int) % sectors
    angles = np.array([fit_flank(r[sector == k], above[sector == k], d) for k in range(sectors)])
    good = angles[np.isfinite(angles)]
    return whole, float(good.std(ddof=1) / math.sqrt(good.size)), angles


def measure_repose(
    folder, material=None, grains=2000, radius_cm=2.5, seed=4321, settle_s=0.4, slump_s=1.0, ranks=1, progress=False
):
    """Run the lifted-cylinder test in ``folder`` and return its result (also written to ``repose.nc``)."""
    from tqdm.auto import tqdm

    material = material or DEMMaterial()
    if not isinstance(material, DEMMaterial):
        raise ValueError(f"material = {material!r} is not allowed: give a DEMMaterial")
    # Checked here, not by LAMMPS after the folder is made: a refused run leaves no empty folder behind.
    check_number("radius_cm", radius_cm, 0.0, math.inf, low_open=True, unit="cm")
    check_int("grains", grains, 50)
    os.makedirs(folder, exist_ok=True)
    bar = tqdm(total=settle_s + slump_s, desc="simulated time (s)", disable=not progress)
    text = repose_script(material, grains, radius_cm * 1e-2, seed, settle_s, slump_s)
    run_script(text, folder, "repose", ranks, settle_s + slump_s, bar if progress else None)
    bar.close()
    return analyse_heap(folder, material, {"cylinder_radius_cm": radius_cm, "settle_s": settle_s, "slump_s": slump_s})


def analyse_heap(folder, material=None, protocol=None):
    """Fit the heap in ``folder/heap.dump``; write ``repose.nc`` there and return it."""
    material = material or DEMMaterial()
    ((_, data),) = read_dump(os.path.join(folder, "heap.dump"))
    radius, x, y, z = data[:, 1], data[:, 2], data[:, 3], data[:, 4]
    mean, err, sectors = heap_angle(x, y, z + radius, 2 * radius.mean())
    ds = xr.Dataset(
        {
            "theta_f": ((), mean, {"long_name": "angle of repose of the heap", "units": "degree"}),
            "theta_f_err": ((), err, {"long_name": "standard error over the sectors", "units": "degree"}),
            "sector_angle": ("sector", sectors, {"units": "degree"}),
            "x": ("grain", x, {"units": "m"}),
            "y": ("grain", y, {"units": "m"}),
            "z": ("grain", z, {"units": "m"}),
            "radius": ("grain", radius, {"units": "m"}),
        },
        attrs={
            "test": "lifted cylinder on a floor, both with the grains' contact law",
            "grains": int(x.size),
            **(protocol or {}),
            **{f"material_{k}": v for k, v in vars(material).items()},
        },
    )
    with atomic_path(os.path.join(folder, "repose.nc")) as tmp:
        ds.to_netcdf(tmp)
    return ds


def tilted_bed_script(material, grains, width_m, seed, settle_s, tilt_rate_deg_s, start_deg, stop_deg):
    """A periodic bed of grains on a rough base, gravity tilted steadily from ``start_deg`` to ``stop_deg``.

    The base is the bottom layer of the settled bed itself, frozen. Every
    thermo line carries the tilt and the kinetic energy of the free grains.
    """
    m = material
    height = 1.4 * grains * math.pi / 6 * m.grain_m**3 / 0.3 / width_m**2 + 4 * m.grain_m
    dt = m.timestep()
    model = m.contact_model()
    settle = math.ceil(settle_s / dt)
    tilt_s = (stop_deg - start_deg) / tilt_rate_deg_s
    tilt = math.ceil(tilt_s / dt)
    a0, rate = math.radians(start_deg), math.radians(tilt_rate_deg_s)
    return (
        header(m, dt, "p p f")
        + f"""region domain block 0 {width_m:g} 0 {width_m:g} {-m.grain_m:g} {height + m.grain_m:g} units box
create_box 1 domain
region fill block 0 {width_m:g} 0 {width_m:g} {0.5 * m.grain_m:g} {height - m.grain_m:g} units box
"""
        + pour(m, grains, seed)
        + f"""pair_style granular
pair_coeff * * {model}
fix floor all wall/gran granular {model} zplane 0.0 NULL
fix gravity all gravity {G} vector 0.0 0.0 -1.0
fix integrate all nve/sphere
run {settle}
region base block INF INF INF INF INF {1.1 * m.grain_m:g} units box
group base region base
group free subtract all base
unfix integrate
fix integrate free nve/sphere
velocity base set 0.0 0.0 0.0
fix hold base setforce 0.0 0.0 0.0
variable t0 equal {settle * dt:.12g}
variable tilt equal {a0:.12g}+{rate:.12g}*(time-v_t0)
variable gx equal sin(v_tilt)
variable gz equal -cos(v_tilt)
unfix gravity
fix gravity free gravity {G} vector v_gx 0.0 v_gz
compute ke free ke
variable tilt_deg equal v_tilt*180.0/PI
thermo_style custom step time v_tilt_deg c_ke
thermo_modify norm no flush yes
thermo {max(1, tilt // 400)}
run {tilt}
"""
    )


#: The tilted bed's angles, as decades of its kinetic energy over its early (resting) level, each the tilt from
#: which the energy stays above it: creep 10× (the grains' speeds 3× the resting jitter, for good), failure 100×
#: (issue 11's level), full flow 10⁴× (speeds 100× the jitter: about √(g d) / 2 in the standard bed, the speed
#: scale of a dense flow). "Stays" passes over the kick that the tilt's start gives the bed (one seed's energy
#: jumps 94× there and falls back by 18°). Fixed on 2026-12-24, before issue 31's 50°, 55° and 65° kinks were known.
BED_ANGLES = {"creep": 10.0, "failure": 100.0, "full_flow": 1.0e4}


def failure_angle(tilt_deg, kinetic, factor=100.0):
    """The first tilt from which the bed's kinetic energy stays above ``factor`` times its early level (nan if it
    never does). The default factor gives the angle at which the bed fails.

    Examples
    --------
    >>> t = np.linspace(20, 60, 81)
    >>> round(failure_angle(t, np.where(t < 41, 1e-9, 1e-5)), 1)
    41.0
    >>> kick = np.where((t > 30) & (t < 31), 1e-7, np.where(t < 38, 1e-9, 1e-6))  # a kick at 30.5°, passed over
    >>> failure_angle(t, kick, 10.0)
    38.0
    """
    tilt_deg, kinetic = np.asarray(tilt_deg, dtype=float), np.asarray(kinetic, dtype=float)
    early = np.median(kinetic[: max(3, kinetic.size // 10)])
    below = np.nonzero(kinetic <= factor * max(early, 1e-30))[0]
    first = 0 if below.size == 0 else below[-1] + 1
    return float(tilt_deg[first]) if first < kinetic.size else float("nan")


def bed_angles(tilt_deg, kinetic):
    """The tilted bed's creep, failure and full-flow angles (:data:`BED_ANGLES`), degrees."""
    return {name: failure_angle(tilt_deg, kinetic, factor) for name, factor in BED_ANGLES.items()}


def measure_failure(folder, material=None, grains=1500, width_cm=3.0, seed=999, settle_s=0.3, rate_deg_s=20.0, ranks=1):
    """Tilt a bed of the material until it flows: its angle of maximum stability (``failure.nc``)."""
    material = material or DEMMaterial()
    check_number("width_cm", width_cm, 0.0, math.inf, low_open=True, unit="cm")
    check_int("grains", grains, 50)
    os.makedirs(folder, exist_ok=True)
    start, stop = 15.0, 75.0
    text = tilted_bed_script(material, grains, width_cm * 1e-2, seed, settle_s, rate_deg_s, start, stop)
    run_script(text, folder, "tilted_bed", ranks)
    rows = []
    with open(os.path.join(folder, "tilted_bed.log")) as f:
        for line in f:
            parts = line.split()
            if len(parts) == 4 and parts[0].isdigit():
                try:
                    rows.append([float(p) for p in parts])
                except ValueError:
                    continue
    data = np.array(rows)
    data = data[data[:, 2] >= start - 1e-9]  # the tilting run only
    angles = bed_angles(data[:, 2], data[:, 3])
    ds = xr.Dataset(
        {
            "failure_angle": (
                (),
                angles["failure"],
                {"long_name": "tilt at which the bed starts to flow", "units": "degree"},
            ),
            "creep_angle": ((), angles["creep"], {"long_name": "tilt from which the bed creeps", "units": "degree"}),
            "flow_angle": (
                (),
                angles["full_flow"],
                {"long_name": "tilt at which the bed flows fully", "units": "degree"},
            ),
            "kinetic_energy": ("sample", data[:, 3], {"units": "J"}),
            "tilt": ("sample", data[:, 2], {"units": "degree"}),
        },
        attrs={
            "test": "periodic bed on a frozen layer of its own grains, gravity tilted steadily",
            "grains": grains,
            "width_cm": width_cm,
            "rate_deg_per_s": rate_deg_s,
            **{f"material_{k}": v for k, v in vars(material).items()},
        },
    )
    with atomic_path(os.path.join(folder, "failure.nc")) as tmp:
        ds.to_netcdf(tmp)
    return ds
