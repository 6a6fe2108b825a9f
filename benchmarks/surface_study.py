"""The whole-surface projection rule against the grid, the time step, the container and the tilt (issue 12).

Runs, one after another (the kernel is parallel: one process at a time), every case of :data:`CASES` and
appends its summary to ``docs/data/surface_study.json``; a case already there is not run again, so a killed
study carries on where it stopped. ``--table`` prints the tables of docs/model.md from that file.

    python benchmarks/surface_study.py [--only KIND ...] [--rotations N] [--out FILE] [--reverse]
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
    # The tilts, containers and the stencil on ΔR = 0.07: the convergence study puts it within 0.2 % of the finer grids.
    for alpha in range(35, 90, 5):
        cases.append(("alpha", dict(alpha=float(alpha), dR=0.07)))
    for radius in (3.0, 4.0, 5.0):
        cases.append(("container", dict(alpha=45.0, dR=0.07, R_max=radius)))
    cases.append(("container", dict(alpha=45.0, dR=0.07, box=(7.0, 7.0))))
    cases.append(("container", dict(alpha=45.0, dR=0.07, box=(3.5, 7.0), axis=(-1.75, 0.0))))
    for alpha in (20.0, 30.0):
        cases.append(("static", dict(alpha=alpha, dR=0.07)))
    for alpha in (45.0, 60.0):
        cases.append(("stencil", dict(alpha=alpha, dR=0.07, neighbours=4)))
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


def _load_all():
    """Every case run so far, from the study's files (a second process may have written its own)."""
    done = {}
    for path in sorted(OUT.parent.glob(OUT.stem + "*.json")):
        done.update(json.loads(path.read_text()))
    return done


def study(only, rotations, out=OUT, reverse=False):
    done = json.loads(out.read_text()) if out.exists() else {}
    finished = _load_all()
    for kind, kw in reversed(CASES) if reverse else CASES:
        if only and kind not in only:
            continue
        if key(kind, kw) in finished:
            continue
        k = key(kind, kw)
        if k in done:
            continue
        print(f"{k} ...", flush=True)
        done[k] = one(kind, kw, rotations)
        print(
            f"  R_k = {done[k]['R_k']:.4f}, residual {done[k]['residual']:.3f}, {done[k]['wall_s']:.0f} s", flush=True
        )
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_suffix(".tmp")
        tmp.write_text(json.dumps(done, indent=1))
        tmp.replace(out)
        finished = _load_all()


def figure():
    """Figure 3 with the whole surface's R_k(α) of the study (ΔR = 0.07) as its own series."""
    from sandspin import figures

    done = _load_all()
    runs = sorted((r for r in done.values() if r["kind"] == "alpha"), key=lambda r: r["params"]["alpha"])
    ds = figures.fig3.with_surface_series(
        figures.figure3_data(),
        [r["params"]["alpha"] for r in runs],
        [r["R_k"] for r in runs],
        SurfaceParams(dR=runs[0]["params"]["dR"], max_rotations=runs[0]["rotations"]),
    )
    path = OUT.parents[1] / "images" / "figure3_surface.png"
    figures.plot_figure3(ds).savefig(path, dpi=150)
    print(path)


def _row(r):
    history = r["R_k_history"]
    return (
        f"{r['R_k']:.4f} | {r['centre_cells']:.1f} | {100 * r['residual']:.1f} % | "
        f"{history[-11]:.3f}, {history[-6]:.3f}, {history[-1]:.3f} | {r['wall_s']:.0f} s"
    )


def tables():
    """The study's tables in Markdown, as docs/model.md has them."""
    done = _load_all()
    rows = list(done.values())
    head = "| R_k | centre, cells | residual | R_k after 40, 45, 50 rotations | wall |"
    conv = sorted(
        (r for r in rows if r["kind"] == "convergence"), key=lambda r: (r["params"]["alpha"], -r["params"]["dR"])
    )
    print("| α | ΔR " + head + "\n|---|---|---|---|---|---|---|")
    for r in conv:
        print(f"| {r['params']['alpha']:g}° | {r['params']['dR']:g} | " + _row(r) + " |")
    for alpha in sorted({r["params"]["alpha"] for r in conv}):
        by_dr = {r["params"]["dR"]: r["R_k"] for r in conv if r["params"]["alpha"] == alpha}
        fine = [by_dr.get(d) for d in (0.05, 0.035, 0.025)]
        if None in fine:
            continue
        a, b, c = fine
        spread = (max(fine) - min(fine)) / np.mean(fine)
        # Richardson on the three finest (each ΔR 1/√2 of the last): the ratio of successive changes.
        ratio = (c - b) / (b - a) if b != a else float("nan")
        limit = c + (c - b) * ratio / (1 - ratio) if abs(ratio) < 1 else float("nan")
        print(
            f"\nα = {alpha:g}°: spread over ΔR = 0.05, 0.035, 0.025: {100 * spread:.2f} %; "
            f"ratio of successive changes {ratio:.2f}, Richardson limit {limit:.4f}"
        )
    print("\n| α | δφ " + head + "\n|---|---|---|---|---|---|---|")
    for r in sorted(
        (r for r in rows if r["kind"] in ("dphi", "convergence") and r["params"]["dR"] == 0.05),
        key=lambda r: (r["params"]["alpha"], r["params"].get("dphi_deg", 0.6)),
    ):
        print(f"| {r['params']['alpha']:g}° | {r['params'].get('dphi_deg', 0.6):g}° | " + _row(r) + " |")
    print("\n| α | 2D " + head[2:] + " 1D R_k | R_c | R_c^φ |\n|---|---|---|---|---|---|---|---|---|")
    from sandspin.params import RunParams
    from sandspin.simulate import run as run_1d

    for r in sorted((r for r in rows if r["kind"] == "alpha"), key=lambda r: r["params"]["alpha"]):
        a = r["params"]["alpha"]
        one_d = float(run_1d(RunParams(alpha=a)).R_k)
        print(f"| {a:g}° | " + _row(r) + f" | {one_d:.3f} | {r['R_c']:.3f} | {r['R_c_phi']:.3f} |")
    print("\n| case " + head + "\n|---|---|---|---|---|---|")
    for r in rows:
        if r["kind"] in ("container", "static", "stencil"):
            print(f"| {r['kind']}: {r['params']} | " + _row(r) + f" | max height range {r['height_range_max']:.2e} |")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--only", nargs="+", choices=KINDS)
    parser.add_argument("--out", type=Path, default=OUT, help="file to add to (surface_study*.json are all read)")
    parser.add_argument("--reverse", action="store_true", help="take the cases last to first")
    parser.add_argument("--rotations", type=int, default=ROTATIONS)
    parser.add_argument("--table", action="store_true")
    parser.add_argument("--figure", action="store_true", help="write docs/images/figure3_surface.png")
    args = parser.parse_args()
    if args.table:
        tables()
    elif args.figure:
        figure()
    else:
        study(args.only, args.rotations, args.out, args.reverse)
