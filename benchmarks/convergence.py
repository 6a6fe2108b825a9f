"""Convergence of the kink radius in the grid spacing ΔR and the rotation step δφ.

R_k at α = 45° and 60° (θ_f = 34°, both preparations) for ΔR in {0.02, 0.01,
0.005} and δφ in {π/150, π/300, π/600} rad, run as one sweep
(``sandspin.sweep``, :mod:`sandspin.sweeps`) on the local cores. Prints the table and, with
``--write``, puts it into docs/model.md.

    python benchmarks/convergence.py [--write] [--store convergence.zarr]
"""

import argparse
import math
import os
import tempfile

from _common import machine, write_section

from sandspin import sweep

DRS = [0.02, 0.01, 0.005]
DPHIS = {"π/150": 180 / 150, "π/300": 180 / 300, "π/600": 180 / 600}  # degrees
ALPHAS = [45.0, 60.0]
INITS = ["tilt", "spin-then-tilt"]


def table(ds):
    head = "| α | preparation | ΔR | " + " | ".join(f"δφ = {k}" for k in DPHIS) + " |"
    lines = [head, "|" + "---|" * (3 + len(DPHIS))]
    for alpha in ALPHAS:
        for init in INITS:
            for dR in DRS:
                cells = [f"{float(ds.R_k.sel(alpha=alpha, init=init, dR=dR, dphi_deg=d)):.3f}" for d in DPHIS.values()]
                lines.append(f"| {alpha:g}° | {init} | {dR:g} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def verdict(ds):
    """How far the paper's defaults (ΔR = 0.01, δφ = π/300) are from the finest grid, in units of its ΔR."""
    words = []
    for alpha in ALPHAS:
        for init in INITS:
            at = ds.R_k.sel(alpha=alpha, init=init)
            paper = float(at.sel(dR=0.01, dphi_deg=DPHIS["π/300"]))
            finest = float(at.sel(dR=0.005, dphi_deg=DPHIS["π/600"]))
            spread = float(at.max() - at.min())
            words.append(
                f"α = {alpha:g}° ({init}): paper's defaults {paper:.3f}, finest {finest:.3f} "
                f"(difference {paper - finest:+.3f}, {abs(paper - finest) / 0.01:.1f} ΔR of the paper); "
                f"all nine within {spread:.3f}"
            )
    return "\n".join(f"- {w}" for w in words)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--store", help="Zarr store to keep (default: a temporary one)")
    parser.add_argument("--write", action="store_true", help="write the table into docs/model.md")
    args = parser.parse_args()
    grid = {"alpha": ALPHAS, "init": INITS, "dR": DRS, "dphi_deg": list(DPHIS.values())}
    with tempfile.TemporaryDirectory() as tmp:
        ds = sweep(args.store or os.path.join(tmp, "convergence.zarr"), grid, progress=True)
    text = f"{table(ds)}\n\n{verdict(ds)}\n\n(`python benchmarks/convergence.py --write`; {machine()}.)"
    print(text)
    if args.write:
        write_section("convergence", text, "model.md")
    assert math.isfinite(float(ds.R_k.sum()))


if __name__ == "__main__":
    main()
