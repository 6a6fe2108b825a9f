"""The DEM material's angles with their errors: the tilted bed's creep, failure and full flow over several seeds.

Each seed is one `sandspin.dem.repose.measure_failure` run (1500 grains, 3 cm periodic bed, tilted at 20°/s), its
angles read off its kinetic-energy curve by `repose.BED_ANGLES`; one more run at 10°/s tells how much the tilt
rate moves them. The angle of repose (34.5 ± 1.1°, the lifted cylinder's four quadrants) is issue 11's.
Writes ``docs/data/dem_angles.json``, which `dem_validation_table.py` reads for the R_k(α) table.

    python benchmarks/dem_angles.py --run out/angles       # run the beds that are missing there, then collect
    python benchmarks/dem_angles.py out/angles             # collect what is there
"""

import argparse
import os

import numpy as np
import xarray as xr
from _common import ROOT, machine, save_json

from sandspin.dem.repose import BED_ANGLES, bed_angles, measure_failure

DATA = os.path.join(ROOT, "docs", "data", "dem_angles.json")
SEEDS = (999, 1001, 1003, 1005)
RATE, SLOW_RATE = 20.0, 10.0
#: The lifted cylinder at H/R ≈ 1 (docs/validation.md, "Calibration"): mean and standard error over 4 quadrants.
REPOSE = {"theta": 34.5, "err": 1.1, "test": "lifted cylinder, H/R = 1, 2000 grains"}


def folder_of(root, seed, rate):
    return os.path.join(root, f"bed_{seed}_{rate:g}")


def angles_of(folder):
    ds = xr.load_dataset(os.path.join(folder, "failure.nc"))
    return bed_angles(ds.tilt.values, ds.kinetic_energy.values)


def collect(root):
    """Each seed's angles, their mean and standard error, and the slower tilt's angles."""
    runs = {seed: angles_of(folder_of(root, seed, RATE)) for seed in SEEDS}
    out = {"machine": machine(), "repose": REPOSE, "levels": BED_ANGLES}
    for name in BED_ANGLES:
        values = np.array([r[name] for r in runs.values()])
        out[name] = {
            "theta": round(float(values.mean()), 2),
            "err": round(float(values.std(ddof=1) / np.sqrt(values.size)), 2),
            "seeds": {str(s): round(r[name], 2) for s, r in runs.items()},
            "test": f"tilted bed, 1500 grains, {RATE:g}°/s, {len(SEEDS)} seeds",
        }
    slow = folder_of(root, SEEDS[0], SLOW_RATE)
    if os.path.exists(os.path.join(slow, "failure.nc")):
        out["slower_tilt"] = {"rate_deg_s": SLOW_RATE, "seed": SEEDS[0]} | {
            k: round(v, 2) for k, v in angles_of(slow).items()
        }
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", help="folder of the tilted beds (one sub-folder a seed)")
    parser.add_argument("--run", action="store_true", help="run the beds missing under ROOT first")
    args = parser.parse_args()
    if args.run:
        for seed, rate in [(s, RATE) for s in SEEDS] + [(SEEDS[0], SLOW_RATE)]:
            if not os.path.exists(os.path.join(folder_of(args.root, seed, rate), "failure.nc")):
                measure_failure(folder_of(args.root, seed, rate), seed=seed, rate_deg_s=rate)
    found = collect(args.root)
    save_json(DATA, found)
    for name in ("repose", *BED_ANGLES):
        print(f"{name}: {found[name]['theta']} ± {found[name]['err']}°")


if __name__ == "__main__":
    main()
