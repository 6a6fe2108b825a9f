"""How long the whole surface takes to run the claim table's experiments (issue 29, item 3), measured.

Runs what ``sandspin reproduce`` runs for the claims judged on the diameter (``sandspin.measurements.all_claims``:
ω raised and lowered, the paths to one final ω, the α jump, silica gel against sand, the container sizes) with the
whole surface in the paper's beaker (``SurfaceExperimentParams``, in cm and rpm), one part after the other, and
writes each part's wall time, machine, commit and numbers to ``docs/data/claim_runs_2d_<dr>mm.json``, keeping
the parts of that file that are not run again. Each run ends by the driver's
rule for the whole surface (at least ``min_rotations``, then steady); how many rotations a claim needs is issue 30's.

    python benchmarks/claim_runs_2d.py [--dr-mm 1.0] [--parts omega_up alpha_jump ...]
"""

import argparse
import json
import os
import subprocess
import time

from _common import ROOT, machine, save_json

from sandspin import measurements
from sandspin.params import SurfaceExperimentParams

#: The parts of ``measurements.all_claims``, each a function of the bucket.
PARTS = {
    "omega_up": lambda b: measurements.omega_change(b, measurements.OMEGA_LOW, measurements.OMEGA_HIGH),
    "omega_down": lambda b: measurements.omega_change(b, measurements.OMEGA_HIGH, measurements.OMEGA_LOW),
    "path_independence": measurements.path_independence,
    "alpha_jump": measurements.alpha_jump,
    "alpha_jump_down": lambda b: measurements.alpha_jump(b, *measurements.ALPHA_JUMPS["alpha_jump_down"]),
    "silica_gel_vs_sand": measurements.materials_ratio,
    "container_independence": measurements.container_independence,
}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dr-mm", type=float, default=1.0, help="grid spacing, mm (default 1.0, the photo's grid)")
    parser.add_argument("--parts", nargs="+", choices=list(PARTS), default=list(PARTS), help="default: all")
    args = parser.parse_args()
    bucket = SurfaceExperimentParams(dr_mm=args.dr_mm)
    path = os.path.join(ROOT, "docs", "data", f"claim_runs_2d_{args.dr_mm:g}mm.json")
    result = {"dr_mm": args.dr_mm, "min_rotations": bucket.min_rotations, "parts": {}}
    if os.path.exists(path):  # the parts not run again are kept, each with its own machine and commit
        with open(path) as f:
            result["parts"] = json.load(f)["parts"]
    for name in args.parts:
        part = PARTS[name]
        start = time.perf_counter()
        numbers = part(bucket)
        wall = time.perf_counter() - start
        record = {"wall_s": round(wall, 1), "machine": machine(), "commit": _commit(), "numbers": numbers}
        result["parts"][name] = record
        print(f"{name:24s} {wall:8.1f} s", flush=True)
        save_json(path, result)  # after each part: a stopped run shows what it finished
    total = sum(p["wall_s"] for p in result["parts"].values())
    result["total_s"] = round(total, 1)
    save_json(path, result)
    print(f"{'total':24s} {total:8.1f} s (every part kept; this run on {machine()})")


def _commit():
    out = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    return out.stdout.strip() or None


if __name__ == "__main__":
    main()
