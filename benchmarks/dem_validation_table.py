"""The DEM validation tables from the kept run summaries (``docs/data/dem/*.json``, each a run's ``summary.json``).

    python benchmarks/dem_validation_table.py            # print the tables
    python benchmarks/dem_validation_table.py --write    # and write them into docs/validation.md
    python benchmarks/dem_validation_table.py --keep DIR # copy DIR/summary.json into docs/data/dem/ first

The first table sets each run's kink beside the automata and the critical radii; the second says how well the run
resolves it; the third is the free flight of surface grains.
"""

import argparse
import glob
import json
import os
import shutil

from _common import ROOT, write_section

DATA = os.path.join(ROOT, "docs", "data", "dem")


def fmt(x, digits=2):
    return "—" if x is None else f"{x:.{digits}f}"


def _pairs(d):
    return ", ".join(f"{fmt(v)} ({k})" for k, v in d.items()) or "—"


def _name(s):
    return f"{s['alpha']:g}°, {s['grains'] // 1000}k grains"


def tables(summaries):
    kink = [
        "| run | DEM R_k (border) | 1D automaton at θ_f | 1D at θ_start | 1D, two angles | 2D at θ_f | 2D, two angles "
        "| R_c | R_c^φ |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    grid = [
        "| run | grain | rpm, g/ω² | bucket radius (R at the wall) | grains | rotations at full speed "
        "| grains from the axis to the kink | bucket / kink | bed over the axis at its lowest "
        "| R_k over the last 4 rotations | steady | wall time |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    flight = [
        "| run | airborne surface grains, mean (max) | in the wall band | grains touching nothing (mean) |",
        "|---|---|---|---|",
    ]
    for s in summaries:
        name = _name(s)
        also = {k: v["R_k"] for k, v in s.get("automaton_at", {}).items()}
        kink.append(
            f"| {name} | {fmt(s['R_k_dem'])} ± {fmt(s['R_k_dem_err'])} | {fmt(s['R_k_automaton'])} "
            f"(θ_f = {s['theta_f_dem']:g}°) | {_pairs(also)} | {_pairs(s.get('R_k_automaton_two_angles', {}))} "
            f"| {fmt(s.get('R_k_surface'))} | {_pairs(s.get('R_k_surface_two_angles', {}))} | {s['R_c']:.2f} "
            f"| {fmt(s.get('R_c_phi'))} |"
        )
        if "R_k_by_rotation" in s:
            last = ", ".join(fmt(v) for v in s["R_k_by_rotation"][-4:])
            grid.append(
                f"| {name} | {s['grain_mm']:.1f} mm | {s['rpm']:g}, {s['g_over_omega2_cm']:.2f} cm "
                f"| {s['radius_cm']:g} cm ({s['R_wall']:.2f}) | {s['grains_simulated']} | {s['rotation'][-1]} "
                f"| {fmt(s['grains_axis_to_kink'], 1)} | {fmt(s['bucket_over_kink'])} "
                f"| {s['bed_depth_at_axis_grains']:.1f} grains | {last} | {'yes' if s['steady_last_4'] else 'no'} "
                f"(spread {fmt(s['spread_last_4_cm'])} cm) | {s['cost_wall_s'] / 60:.0f} min, "
                f"{','.join(map(str, s['cost_ranks']))} ranks |"
            )
            flight.append(
                f"| {name} | {100 * s['airborne_surface_share']:.2f} % ({100 * s['airborne_surface_share_max']:.2f} %)"
                f" | {100 * s['airborne_wall_band_share']:.1f} % | {s['free_flight_mean']:.1f} |"
            )
    return {"dem-resolved": "\n".join(kink), "dem-resolution": "\n".join(grid), "dem-free-flight": "\n".join(flight)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="write the tables into docs/validation.md")
    parser.add_argument("--keep", nargs="*", default=[], metavar="DIR", help="keep DIR/summary.json first")
    args = parser.parse_args()
    os.makedirs(DATA, exist_ok=True)
    for folder in args.keep:
        with open(os.path.join(folder, "summary.json")) as f:
            s = json.load(f)
        s.pop("folder", None)  # a path on the machine that ran it
        name = f"a{s['alpha']:g}_{s['grains']}.json"
        with open(os.path.join(DATA, name + ".part"), "w") as f:
            json.dump(s, f, indent=1)
        shutil.move(os.path.join(DATA, name + ".part"), os.path.join(DATA, name))
    summaries = []
    for path in sorted(glob.glob(os.path.join(DATA, "*.json"))):
        with open(path) as f:
            summaries.append(json.load(f))
    summaries.sort(key=lambda s: (s["grains"], s["alpha"]))
    for name, text in tables(summaries).items():
        print(text + "\n")
        if args.write:
            write_section(name, text, "validation.md")


if __name__ == "__main__":
    main()
