"""The whole-surface projection rule against the grid, the time step, the container and the tilt (issue 12).

Runs, one after another (the kernel is parallel: one process at a time), every case of :data:`CASES` and
appends its summary to ``docs/data/surface_study.json``; a case already there is not run again, so a killed
study carries on where it stopped. ``--table`` prints the tables of docs/model.md from that file.

    python benchmarks/surface_study.py [--only convergence|dphi|alpha|container|static|stencil] [--rotations N]
    python benchmarks/surface_study.py --table
"""

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
from _common import machine

from sandspin import theory
from sandspin.params import SurfaceParams
from sandspin.simulate import run

OUT = Path(__file__).resolve().parents[1] / "docs" / "data" / "surface_study.json"
ROTATIONS = 40


def _cases():
    cases = []
    for alpha in (45.0, 60.0):
        for dR in (0.1, 0.07, 0.05, 0.035, 0.025):
            cases.append(("convergence", dict(alpha=alpha, dR=dR)))
    for alpha in (45.0, 60.0):
        for dphi in (0.3, 1.2):
            cases.append(("dphi", dict(alpha=alpha, dR=0.05, dphi_deg=dphi)))
    for alpha in range(35, 90, 5):
        cases.append(("alpha", dict(alpha=float(alpha), dR=0.05)))
    for radius in (3.0, 4.0, 5.0):
        cases.append(("container", dict(alpha=45.0, dR=0.05, R_max=radius)))
    cases.append(("container", dict(alpha=45.0, dR=0.05, box=(7.0, 7.0))))
    cases.append(("container", dict(alpha=45.0, dR=0.05, box=(3.5, 7.0), axis=(-1.75, 0.0))))
    for alpha in (20.0, 30.0):
        cases.append(("static", dict(alpha=alpha, dR=0.05)))
    for alpha in (45.0, 60.0):
        cases.append(("stencil", dict(alpha=alpha, dR=0.05, neighbours=4)))
    return cases


CASES = _cases()
KINDS = ("convergence", "dphi", "alpha", "container", "static", "stencil")


def key(kind, kw):
    return kind + ":" + ",".join(f"{k}={kw[k]}" for k in sorted(kw))


def one(kind, kw, rotations):
    p = SurfaceParams(max_rotations=rotations, **kw)
    t0 = time.perf_counter()
    ds = run(p)
    wall = time.perf_counter() - t0
    history = np.asarray(ds.R_k_history, dtype=float)
    h = ds.h.isel(step=-1).values
    mask = ds.mask.values.astype(bool)
    h0 = ds.h_initial.values
    return {
        "kind": kind,
        "params": {k: (list(v) if isinstance(v, tuple) else v) for k, v in kw.items()},
        "rotations": rotations,
        "R_k": float(ds.R_k),
        "centre_cells": float(math.hypot(float(ds.kink_x0), float(ds.kink_y0)) / p.dR),
        "residual": float(ds.kink_residual),
        "R_k_history": [float(x) for x in history],
        "R_k_last5_spread": float(np.ptp(history[-5:])),
        "R_c": float(theory.critical_radius(p.alpha, p.theta_f)),
        "R_c_phi": float(theory.azimuthal_critical_radius(p.alpha, p.theta_f)),
        "mass_drift": float(abs(h[mask].sum() - h0[mask].sum()) / abs(h0[mask].sum())),
        "height_range_max": float(np.nanmax(ds.height_range.values)),
        "rounds_max": int(np.max(ds.rounds_max.values)),
        "wall_s": wall,
        "machine": machine(),
    }


def study(only, rotations):
    done = json.loads(OUT.read_text()) if OUT.exists() else {}
    for kind, kw in CASES:
        if only and kind != only:
            continue
        k = key(kind, kw)
        if k in done:
            continue
        print(f"{k} ...", flush=True)
        done[k] = one(kind, kw, rotations)
        print(
            f"  R_k = {done[k]['R_k']:.4f}, residual {done[k]['residual']:.3f}, {done[k]['wall_s']:.0f} s", flush=True
        )
        OUT.parent.mkdir(parents=True, exist_ok=True)
        tmp = OUT.with_suffix(".tmp")
        tmp.write_text(json.dumps(done, indent=1))
        tmp.replace(OUT)


def figure():
    """Figure 3 with the whole surface's R_k(α) of the study (ΔR = 0.05) as its own series."""
    from sandspin import figures

    done = json.loads(OUT.read_text())
    runs = sorted((r for r in done.values() if r["kind"] == "alpha"), key=lambda r: r["params"]["alpha"])
    ds = figures.fig3.with_surface_series(
        figures.figure3_data(),
        [r["params"]["alpha"] for r in runs],
        [r["R_k"] for r in runs],
        SurfaceParams(dR=0.05, max_rotations=runs[0]["rotations"]),
    )
    path = OUT.parents[1] / "images" / "figure3_surface.png"
    figures.plot_figure3(ds).savefig(path, dpi=150)
    print(path)


def tables():
    done = json.loads(OUT.read_text())
    rows = [v for v in done.values()]
    for kind in KINDS:
        print(f"\n{kind}")
        for r in rows:
            if r["kind"] == kind:
                print(
                    f"| {r['params']} | {r['R_k']:.3f} | {r['centre_cells']:.1f} | {100 * r['residual']:.1f} % "
                    f"| {r['R_k_last5_spread']:.3f} | {r['wall_s']:.0f} s |"
                )
    conv = {}
    for r in rows:
        if r["kind"] == "convergence":
            conv.setdefault(r["params"]["alpha"], {})[r["params"]["dR"]] = r["R_k"]
    for alpha, by_dr in conv.items():
        fine = [by_dr[d] for d in (0.05, 0.035, 0.025) if d in by_dr]
        if len(fine) == 3:
            spread = (max(fine) - min(fine)) / np.mean(fine)
            # Richardson with first order in ΔR on the three finest (ratio 1/√2 between them).
            a, b, c = fine
            r = (b - c) / (a - b) if a != b else float("nan")
            limit = c + (c - b) * r / (1 - r) if abs(r) < 1 else float("nan")
            print(f"α = {alpha}: spread over the three finest {100 * spread:.1f} %, Richardson limit {limit:.3f}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--only", choices=KINDS)
    parser.add_argument("--rotations", type=int, default=ROTATIONS)
    parser.add_argument("--table", action="store_true")
    parser.add_argument("--figure", action="store_true", help="write docs/images/figure3_surface.png")
    args = parser.parse_args()
    if args.table:
        tables()
    elif args.figure:
        figure()
    else:
        study(args.only, args.rotations)
