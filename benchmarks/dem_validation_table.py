"""The DEM validation table from the ``summary.json`` of each ``sandspin dem run`` folder.

python benchmarks/dem_validation_table.py a20 a45 a60 a75 [--write]
"""

import argparse
import json
import os

from _common import write_section


def fmt(x, digits=2):
    return "—" if x is None else f"{x:.{digits}f}"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+")
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    rows = [
        "| α | DEM R_k (border) | DEM slope break R | automaton R_k at θ_f = 34.5° | R_c(α, 34.5° ± 1.1°) "
        "| automaton R_k at 42.6° | R_c(α, 42.6°) | free flight (mean / max grains) | wall time, ranks |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for folder in args.folders:
        with open(os.path.join(folder, "summary.json")) as f:
            s = json.load(f)
        at = s.get("automaton_at", {}).get("42.6", {})
        lo, hi = s["R_c_range"]
        rows.append(
            f"| {s['alpha']:g}° | {fmt(s['R_k_dem'])} ± {fmt(s['R_k_dem_err'])} | {fmt(s['break_R_dem'])} "
            f"| {fmt(s['R_k_automaton'])} | {s['R_c']:.2f} ({lo:.2f}–{hi:.2f}) | {fmt(at.get('R_k'))} "
            f"| {fmt(at.get('R_c'))} | {s['free_flight_mean']:.1f} / {s['free_flight_max']} "
            f"| {s['cost_wall_s'] / 60:.1f} min, {','.join(map(str, s['cost_ranks']))} |"
        )
    text = "\n".join(rows)
    print(text)
    if args.write:
        write_section("dem-results", text, "validation.md")


if __name__ == "__main__":
    main()
