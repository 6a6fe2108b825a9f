"""Benchmark ``startup``: how long the command line takes to start, against ``python -c "import numpy"``.

Each command runs as a fresh process, best of ``--repeat`` runs (after one
untimed run, so that every command finds the bytecode and the OS's file cache
warm):

* ``python -c "import numpy"`` (the yardstick: any command of the package needs NumPy);
* ``python -m sandspin --help``;
* ``python -m sandspin critical-radius --alpha 45``.

The target is under 3x the yardstick for both commands. Also reported: where
the time of ``critical-radius`` goes, as the self time of ``-X importtime``
summed over each top-level package (it sums to the whole import time).

    python benchmarks/startup.py [--repeat 7] [--write]     # --write: update docs/performance.md
"""

import argparse
import os
import subprocess
import sys
import time
from collections import defaultdict

from _common import ROOT, machine, write_section

COMMANDS = {
    'python -c "import numpy"': ["-c", "import numpy"],
    "sandspin --help": ["-m", "sandspin", "--help"],
    "sandspin critical-radius --alpha 45": ["-m", "sandspin", "critical-radius", "--alpha", "45"],
}
#: The commands that must start in under this many times the yardstick.
TARGET = 3.0
#: Packages that no start-up should import (each costs about as much as NumPy or more).
HEAVY = ("numba", "xarray", "pandas", "dask", "distributed", "scipy", "matplotlib", "zarr")


def wall_seconds(args, repeat):
    """Best wall time of ``repeat`` fresh runs of ``python args`` (after one untimed run)."""
    best = float("inf")
    for i in range(repeat + 1):
        start = time.perf_counter()
        subprocess.run([sys.executable, *args], check=True, stdout=subprocess.DEVNULL, cwd=ROOT)
        elapsed = time.perf_counter() - start
        if i:
            best = min(best, elapsed)
    return best


def import_profile(args, top=6):
    """Self import time per top-level package: ``([(package, seconds), ...] largest first, total, names)``."""
    out = subprocess.run(
        [sys.executable, "-X", "importtime", *args], capture_output=True, text=True, check=True, cwd=ROOT
    )
    per_package = defaultdict(float)
    for line in out.stderr.splitlines():
        if not line.startswith("import time:") or "self [us]" in line:
            continue
        self_us, _, name = line[len("import time:") :].split("|")
        per_package[name.strip().split(".")[0]] += int(self_us) * 1e-6
    ranked = sorted(per_package.items(), key=lambda kv: -kv[1])
    return ranked[:top], sum(per_package.values()), set(per_package)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="best of this many runs of each command")
    parser.add_argument("--write", action="store_true", help="write the results into docs/performance.md")
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error(f"repeat = {args.repeat} is out of range: allowed integer repeat >= 1")

    times = {name: wall_seconds(argv, args.repeat) for name, argv in COMMANDS.items()}
    yardstick = times['python -c "import numpy"']
    profile, total, imported = import_profile(COMMANDS["sandspin critical-radius --alpha 45"])
    heavy = [name for name in HEAVY if name in imported]

    rows = [f"| command | wall time (best of {args.repeat}) | × `import numpy` |", "|---|---|---|"]
    for name, seconds in times.items():
        ratio = seconds / yardstick
        mark = f"**{ratio:.2f}×**" if name.startswith("sandspin") else f"{ratio:.2f}×"
        rows.append(f"| `{name}` | {1e3 * seconds:.0f} ms | {mark} |")
    where = ", ".join(f"{name} {1e3 * s:.0f} ms" for name, s in profile)
    verdict = all(times[n] / yardstick < TARGET for n in times if n.startswith("sandspin"))
    text = (
        f"Machine: {machine()}.\n\n"
        + "\n".join(rows)
        + f"\n\nTarget: under {TARGET:g}× `import numpy` for both commands: "
        + ("met." if verdict else "**not met**.")
        + f"\n\nImports of `critical-radius` ({1e3 * total:.0f} ms in all, self time per top-level "
        + f"package, `python -X importtime`): {where}. "
        + (f"It imports {', '.join(heavy)}." if heavy else f"None of {', '.join(HEAVY)} is imported.")
    )
    print(text)
    if args.write:
        write_section("startup", text)


if __name__ == "__main__":
    os.chdir(ROOT)
    main()
