"""Speed of the whole surface's projection rule at every tilt, with one angle and two, in two buckets (issue 29).

For each case (the default disk, radius 3.5 and ΔR = 0.05, and the DEM's bucket, R = 1.90 at the wall and
ΔR = 0.022; α = 45°, 60°, 75°, 85°; θ_f = 34° alone, and 38°/34° as θ_start/θ_stop) the surface is first
turned ``--warm`` rotations from the level start with this checkout's kernel. From that state the kernel of
this checkout ("after") and that of ``--before REV`` (a ``git worktree``, "before") each turn the next
``--steps`` steps, at 1 and at 2 threads, each in a fresh process (``_sweep_case.py``), one after the other:
ms a step, bond-steps a second (bonds / seconds a step) and the cost per bond against the reference case (one
angle, default disk, 45°) measured in the same run. Then this checkout's steps are certified: the
Karush–Kuhn–Tucker conditions of the last step (from its multipliers) and, with ``--qp``, that step against
the plain reference (tests/reference/sweeping2d.py: bands in pure Python, then Clarabel's QP). The surfaces of
before and after are compared to the bit. Writes ``docs/data/kernel_sweep.json`` and the ``kernel-sweep``
section of docs/performance.md; ``--table`` prints the table from the JSON alone.

    python benchmarks/kernel_sweep.py --before 5e9b642 [--warm 3] [--steps 120] [--qp]
    python benchmarks/kernel_sweep.py --table
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from _common import ROOT, machine, save_json, table_asked, write_section

from sandspin.models.surface.grid import Grid, initial_surface
from sandspin.models.surface.projection import _kernel_sweep
from sandspin.models.surface.projection import rule as projection
from sandspin.params import SurfaceParams

sys.path.insert(0, os.path.join(ROOT, "benchmarks"))
from _sweep_case import load, steps  # noqa: E402

DATA = os.path.join(ROOT, "docs", "data", "kernel_sweep.json")
GRIDS = {"default disk": {}, "DEM bucket": {"R_max": 1.90, "dR": 0.022}}
ALPHAS = (45.0, 60.0, 75.0, 85.0)
ANGLES = {"34°": {}, "38°/34°": {"theta_start": 38.0, "theta_stop": 34.0}}
THREADS = (1, 2)


def warm_state(folder, grid, alpha, angles, rotations):
    """Turn the case ``rotations`` rotations from the level start; write its state file and return its path."""
    kwargs = {"alpha": alpha, **GRIDS[grid], **ANGLES[angles]}
    params = SurfaceParams(**kwargs)
    g = Grid.of(params)
    h = initial_surface(params, g)
    state = projection.SweepState.of(params, g)
    n = 600 * rotations
    projection.advance(h, params, g, *steps(alpha, 1, n), state=state)
    path = os.path.join(folder, f"{grid.replace(' ', '_')}_{alpha:g}_{angles.replace('/', '_')}.npz")
    np.savez(path, params=json.dumps(kwargs), h=h, first_step=n + 1, **state.arrays())
    return path, int(state.graph.bonds.size), int(g.mask.sum())


def timed(src, threads, state_path, n):
    """Run ``_sweep_case.py`` with ``src`` first on the path; returns ``(seconds a step, rounds a step, out)``."""
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads), PYTHONPATH=os.path.join(src, "src"))
    out = state_path.replace(".npz", f"_{os.path.basename(src)}_{threads}.out.npz")
    script = os.path.join(ROOT, "benchmarks", "_sweep_case.py")
    subprocess.run([sys.executable, script, state_path, out, str(n)], env=env, check=True)
    saved = np.load(out)
    return float(saved["wall"]) / n, float(saved["rounds"].mean()), saved


def certify(state_path, n, qp):
    """The KKT residuals of the last of ``n`` steps from the state, and (``qp``) its distance to Clarabel's QP."""
    params, grid, h, state, first = load(state_path)
    phases, alphas = steps(params.alpha, first, n)
    projection.advance(h, params, grid, phases[:-1], alphas[:-1], state=state)
    h0 = h.copy()
    projection.advance(h, params, grid, phases[-1:], alphas[-1:], state=state)
    f, g = state.forest, state.graph
    lam, side = f.lam[g.bonds], f.side[g.bonds]
    change = np.zeros(h.size)
    np.add.at(change, g.near[g.bonds], lam)
    np.add.at(change, g.far[g.bonds], -lam)
    bands = {}
    for name, stop in (("start", False), ("stop", True)):
        lo, hi = np.empty(f.side.size), np.empty(f.side.size)
        _kernel_sweep.all_bands(state.lines, 1.0, phases[-1], alphas[-1], state.rule, lo, hi, stop)
        bands[name] = (lo[g.bonds], hi[g.bonds])
    flat = h.reshape(-1)
    step = flat[g.far[g.bonds]] - flat[g.near[g.bonds]]
    held = side != 0
    off_bound = np.min(
        [np.abs(step - np.where(side > 0, hi, lo)) for lo, hi in bands.values()], axis=0
    )  # a toppled bond is held at θ_stop's bound, another at θ_start's
    result = {
        "held": int(held.sum()),
        "stationarity": float(np.abs(change - (h - h0).reshape(-1)).max()),
        "sign": float(max(0.0, -np.min(lam * side, initial=0.0))),
        "free_lam": float(np.abs(lam[~held]).max(initial=0.0)),
        "at_bound": float(off_bound[held].max(initial=0.0)),
        "in_band": max(0.0, projection.violation(h, params, grid, phases[-1], alphas[-1])),
    }
    if qp:
        from reference import sweeping2d as ref

        start, stop = (math.radians(a) for a in params.angles)
        band = ref.bands(grid, params.neighbours, phases[-1], alphas[-1], start)
        if params.angles[0] == params.angles[1]:
            want = ref.project_by_qp(h0, grid.mask, band)
        else:
            stop_band = ref.bands(grid, params.neighbours, phases[-1], alphas[-1], stop)
            want, by_reference = ref.project_two_angles_by_qp(h0, grid.mask, band, stop_band, with_toppled=True)
            # The reference topples a bond past any break and above a multiplier of 1e-6 (what Clarabel resolves),
            # the kernel past slope_tol·ΔR: the bonds only one of them topples, and the QP's projection with the
            # kernel's own toppled bonds.
            _, toppled, _ = ref.two_angle_step_from_start(
                h0, projection.SweepState.of(params, grid), phases[-1], alphas[-1]
            )
            pairs = {(int(g.near[s]), int(g.far[s])) for s in toppled}
            reference_pairs = {band[k][:2] for k in by_reference}
            result["toppled"] = len(pairs)
            result["toppled_differ"] = len(pairs ^ reference_pairs)
            mixed = [stop_band[k] if b[:2] in pairs else b for k, b in enumerate(band)]
            result["qp_kernel_toppled"] = float(np.abs(h - ref.project_by_qp(h0, grid.mask, mixed))[grid.mask].max())
        result["qp"] = float(np.abs(h - want)[grid.mask].max())
    return result


def measure(before, rotations, n, qp, grids=tuple(GRIDS), alphas=ALPHAS):
    worktree = os.path.join(tempfile.gettempdir(), f"sandspin-before-{before}")
    if not os.path.exists(worktree):
        subprocess.run(["git", "-C", ROOT, "worktree", "add", "--detach", worktree, before], check=True)
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for grid in grids:
            for alpha in alphas:
                for angles in ANGLES:
                    t0 = time.perf_counter()
                    path, bonds, cells = warm_state(folder, grid, alpha, angles, rotations)
                    row = {"grid": grid, "alpha": alpha, "angles": angles, "bonds": bonds, "cells": cells}
                    row["warm_s"] = time.perf_counter() - t0
                    finals = {}
                    for threads in THREADS:
                        for name, src in (("before", worktree), ("after", ROOT)):
                            per_step, rounds, out = timed(src, threads, path, n)
                            row[f"{name}_{threads}_ms"] = 1e3 * per_step
                            row[f"{name}_rounds"] = rounds
                            finals[name, threads] = out
                    a, b = finals["after", 1], finals["before", 1]
                    row["identical"] = bool(np.array_equal(a["h"], b["h"]))
                    row["same_forest"] = bool(np.array_equal(a["forest_side"], b["forest_side"]))
                    row["max_diff"] = float(np.abs(a["h"] - b["h"]).max())
                    row["threads_identical"] = bool(np.array_equal(a["h"], finals["after", 2]["h"]))
                    row |= certify(path, n, qp)
                    rows.append(row)
                    print(json.dumps(row), flush=True)
    return {"machine": machine(), "before": before, "warm_rotations": rotations, "steps": n, "rows": rows}


def recertify(qp, grids, alphas):
    """The kept JSON, with the chosen cases certified again from a fresh warm-up (the same steps)."""
    with open(DATA) as f:
        data = json.load(f)
    with tempfile.TemporaryDirectory() as folder:
        for row in data["rows"]:
            if row["grid"] in grids and row["alpha"] in alphas:
                path, _, _ = warm_state(folder, row["grid"], row["alpha"], row["angles"], data["warm_rotations"])
                row |= certify(path, data["steps"], qp)
                print(json.dumps(row), flush=True)
    return data


def table(data):
    rows = data["rows"]
    ref = next(r for r in rows if r["grid"] == "default disk" and r["alpha"] == 45.0 and r["angles"] == "34°")
    # the reference case must be in the run: every ratio is to it
    lines = [
        f"Machine: {data['machine']}. Before: {data['before']}; {data['steps']} steps timed after "
        f"{data['warm_rotations']} rotations from the level start. Cost per bond = ms a step / bonds, against the "
        "one-angle default disk at 45° (after, same threads); speed-up = before / after.",
        "",
        "| bucket | α | angles | bonds | rounds a step | ms a step, 1 thread: before → after | 2 threads: before → "
        "after | bond-steps/s (after, 2 threads) | cost per bond × reference (1 / 2 threads) | speed-up (1 / 2) "
        "| surfaces | KKT: stationarity, sign, at bound, in band | QP |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        cost = [r[f"after_{t}_ms"] / r["bonds"] / (ref[f"after_{t}_ms"] / ref["bonds"]) for t in THREADS]
        speed = [r[f"before_{t}_ms"] / r[f"after_{t}_ms"] for t in THREADS]
        same = (
            "identical"
            if r["identical"]
            else f"differ by {r['max_diff']:.1e}" + (" (same forest)" if r["same_forest"] else "")
        )
        kkt = ", ".join(f"{r[k]:.0e}" for k in ("stationarity", "sign", "at_bound", "in_band"))
        qp = f"{r['qp']:.0e}" if "qp" in r else "–"
        if "qp_kernel_toppled" in r:
            qp = (
                f"{r['qp_kernel_toppled']:.0e} with the kernel's {r['toppled']} toppled bonds; the reference's rule "
                f"topples {r['toppled_differ']} otherwise: {qp}"
            )
        lines.append(
            f"| {r['grid']} | {r['alpha']:g}° | {r['angles']} | {r['bonds']} | {r['after_rounds']:.2f} | "
            f"{r['before_1_ms']:.2f} → {r['after_1_ms']:.2f} | {r['before_2_ms']:.2f} → {r['after_2_ms']:.2f} | "
            f"{1e3 * r['bonds'] / r['after_2_ms']:.3g} | {cost[0]:.2f} / {cost[1]:.2f} | "
            f"{speed[0]:.2f}× / {speed[1]:.2f}× | {same} | {kkt} | {qp} |"
        )
    return "\n".join(lines)


def main():
    if table_asked(DATA, table):
        return
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--before", help="the commit to compare with (a git worktree of it is made; needed to time)")
    parser.add_argument("--warm", type=int, default=3, help="rotations from the level start before timing")
    parser.add_argument("--steps", type=int, default=120, help="steps timed in each case")
    parser.add_argument("--qp", action="store_true", help="also check each case's last step against Clarabel")
    parser.add_argument("--grids", nargs="+", choices=list(GRIDS), default=list(GRIDS))
    parser.add_argument("--alphas", nargs="+", type=float, default=list(ALPHAS))
    parser.add_argument(
        "--recertify", action="store_true", help="certify the chosen cases of the kept JSON again, timing nothing"
    )
    args = parser.parse_args()
    if args.recertify:
        data = recertify(args.qp, args.grids, args.alphas)
    elif args.before:
        data = measure(args.before, args.warm, args.steps, args.qp, args.grids, args.alphas)
    else:
        parser.error("--before REV is needed to time (or --recertify, or --table)")
    save_json(DATA, data)
    text = table(data)
    write_section("kernel-sweep", text)
    print(text)


if __name__ == "__main__":
    main()
