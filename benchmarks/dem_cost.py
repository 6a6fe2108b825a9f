"""Cost of a DEM step per grain on 1 and 2 MPI ranks, from a restart of a validation run.

Runs ``--steps`` steps of the spinning bucket from ``FOLDER/LAST.restart``
(a finished ``sandspin dem run``) on each rank count, in this one process
run, and prints µs per grain-step. With ``--write``, the table goes into
docs/validation.md.

    python benchmarks/dem_cost.py /path/to/a45 [--steps 3000] [--write]
"""

import argparse
import glob
import json
import os
import shutil
import tempfile
import time

from _common import machine, write_section

from sandspin.dem.bucket import spin_script, timestep
from sandspin.dem.engine import run_script
from sandspin.dem.params import DEMMaterial, DEMRun


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", help="a finished 'sandspin dem run' folder")
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    with open(os.path.join(args.folder, "summary.json")) as f:
        summary = json.load(f)
    restart = sorted(glob.glob(os.path.join(args.folder, "rotations*.restart")))[-1]
    run = DEMRun(alpha=summary["alpha"], rpm=summary["rpm"], grains=summary["grains"], material=DEMMaterial())
    dt, _ = timestep(run)
    rows = []
    for ranks in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            shutil.copy(restart, os.path.join(tmp, "start.restart"))
            text = spin_script(
                run, dt, "start.restart", "end.restart", "bench.dump", 0.0, 0.0, args.steps, False, 10**9
            )
            t = time.perf_counter()
            run_script(text, tmp, "bench", ranks)
            wall = time.perf_counter() - t
        rows.append((ranks, wall, 1e6 * wall / (summary["grains_simulated"] * args.steps)))
    text = "\n".join(
        [
            f"Cost of a step ({machine()}; {summary['grains_simulated']} grains, {args.steps} steps from "
            f"`{os.path.basename(restart)}`, `python benchmarks/dem_cost.py`):",
            "",
            "| MPI ranks | wall time | µs per grain-step |",
            "|---|---|---|",
            *[f"| {r} | {w:.1f} s | {c:.3f} |" for r, w, c in rows],
        ]
    )
    print(text)
    if args.write:
        write_section("dem-cost", text, "validation.md")


if __name__ == "__main__":
    main()
