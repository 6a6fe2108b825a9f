"""The Figure 3 sweep (α = 0…89°, θ_f = 34°, paper's defaults) through ``sandspin sweep``, timed cold.

Cold means a fresh process (imports, a LocalCluster over the local cores, the
store made from nothing) with a warm Numba cache. The same 90 runs in one
process, one after the other, are the reference; both are timed in this run.

    python benchmarks/sweep_figure3.py [--write]
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from _common import machine, write_section

import sandspin


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="write the result into docs/performance.md")
    args = parser.parse_args()
    sandspin.run(alpha=45.0)  # the Numba cache is warm from here on
    t = time.perf_counter()
    for alpha in np.arange(0.0, 90.0):
        sandspin.run(alpha=float(alpha))
    serial = time.perf_counter() - t
    with tempfile.TemporaryDirectory() as tmp:
        command = [
            sys.executable,
            "-m",
            "sandspin",
            "sweep",
            "--alpha",
            "0:90:1",
            "--store",
            os.path.join(tmp, "f3.zarr"),
        ]
        t = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True)
        cold = time.perf_counter() - t
        t = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True)
        rerun = time.perf_counter() - t
    text = "\n".join(
        [
            f"Machine: {machine()}.",
            "",
            "| what | wall time |",
            "|---|---|",
            "| `sandspin sweep --alpha 0:90:1 --store S`, fresh process, warm JIT cache (90 points) "
            f"| **{cold:.2f} s** |",
            f"| the same command again (every point already in the store) | {rerun:.2f} s |",
            f"| the 90 runs one after the other in one warm process (no Dask, no store) | {serial:.2f} s |",
        ]
    )
    print(text)
    if args.write:
        write_section("sweep-figure3", text)


if __name__ == "__main__":
    main()
