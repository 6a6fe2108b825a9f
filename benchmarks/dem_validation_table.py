"""The DEM validation tables from the kept run summaries (``docs/data/dem/*.json``, each a run's ``summary.json``).

    python benchmarks/dem_validation_table.py            # print the tables
    python benchmarks/dem_validation_table.py --write    # and write them into docs/validation.md
    python benchmarks/dem_validation_table.py --keep DIR # copy DIR/summary.json into docs/data/dem/ first

A kept summary takes the whole-surface automata finished since it was written from ``DIR/surface_automata.json``
(``compare.surface_kink`` adds each drive there as it ends; the summary has them only once all have ended).

The first table sets each run's kink beside the automata and the critical radii; the second says how well the run
resolves it; the third sets it beside the coarse run at the same α (``docs/data/dem_coarse_14k.json``); the fourth is
the free flight of surface grains against α (touching nothing, and separated from the surface), above the
floor of the 45° run in the same bucket.
"""

import argparse
import glob
import json
import os
import shutil

from _common import ROOT, write_section

from sandspin import theory
from sandspin._io import read_json
from sandspin.dem.compare import SURFACE_AUTOMATA, angle_key, surface_kink_so_far, surface_starts, surface_summary
from sandspin.dem.params import DEMRun

DATA = os.path.join(ROOT, "docs", "data", "dem")
COARSE = os.path.join(ROOT, "docs", "data", "dem_coarse_14k.json")
ANGLES = os.path.join(ROOT, "docs", "data", "dem_angles.json")  # benchmarks/dem_angles.py
ANGLE_NAMES = {"repose": "repose", "creep": "creep", "failure": "failure", "full_flow": "full flow"}
FLOOR_ALPHA = 45.0  # no grain leaves the surface there, in the paper or in the coarse runs


def fmt(x, digits=2):
    return "—" if x is None else f"{x:.{digits}f}"


def _pairs(d):
    return ", ".join(f"{fmt(v)} ({k})" for k, v in d.items()) or "—"


def _dem_kink(s):
    """The DEM border ± its uncertainty; None means the fluid-like share never falls below ½: no kink inside."""
    if s["R_k_dem"] is None:
        return f"none inside the bucket: fluid-like to the wall (R > {s['R_wall']:.2f})"
    return f"{fmt(s['R_k_dem'])} ± {fmt(s['R_k_dem_err'])}"


def _dem_flow(s):
    """The border of the flowing region (the top layer's inertial number above its threshold), for the runs
    analysed since that criterion was fixed (issue 31)."""
    if "R_k_dem_flow" not in s:
        return "not measured (snapshots not kept)"
    if s["R_k_dem_flow"] is None:
        return f"flowing to the wall (R > {s['R_wall']:.2f})"
    return "no flowing centre" if s["R_k_dem_flow"] == 0 else fmt(s["R_k_dem_flow"])


def _surface(s, one):
    """The whole-surface automaton's kink at θ_f (``one``) or with two angles; "not run" when the run left it out,
    and flagged when its drive ended unsteady (summaries kept before ``surface_automata`` do not say) or was
    stopped before its end."""
    if "R_k_surface" not in s:
        return "not run"
    runs = s.get("surface_automata")
    if runs is None:
        return fmt(s["R_k_surface"]) if one else _pairs(s["R_k_surface_two_angles"])
    items = list(runs.items())
    cells = []
    for key, a in items[:1] if one else items[1:]:
        if not a.get("finished", True):
            state = f"unfinished: stopped after {a['rotations']} rotations"
        elif not a["steady"]:
            state = f"not steady after {a['rotations']} rotations"
        else:
            state = None
        notes = ([] if one else [key]) + ([state] if state else [])
        cells.append(fmt(a["R_k"]) + (f" ({', '.join(notes)})" if notes else ""))
    return ", ".join(cells) or "not run"


def _variant(s):
    """What sets a run apart from issue 15's bucket at the same α and grains: a frictionless side wall, or more
    snapshots a rotation (each changes the time step)."""
    p = s.get("parameters", {})
    parts = ["frictionless side wall"] if p.get("frictionless_side_wall") else []
    if p.get("snapshots_per_rotation", 8) != 8:
        parts.append(f"{p['snapshots_per_rotation']} snapshots a rotation")
    return parts


def _name(s):
    return ", ".join([f"{s['alpha']:g}°", f"{s['grains'] // 1000}k grains", *_variant(s)])


def kept_name(s):
    """The file a run's summary is kept in: ``a{α}_{grains}``, then ``_slip`` and ``_s{snapshots}`` for variants.

    Examples
    --------
    >>> kept_name({"alpha": 45.0, "grains": 58500, "parameters": {"frictionless_side_wall": 1}})
    'a45_58500_slip.json'
    """
    p = s.get("parameters", {})
    suffix = "_slip" if p.get("frictionless_side_wall") else ""
    if p.get("snapshots_per_rotation", 8) != 8:
        suffix += f"_s{p['snapshots_per_rotation']}"
    return f"a{s['alpha']:g}_{s['grains']}{suffix}.json"


def kept_summaries():
    """The run summaries kept in ``docs/data/dem/``, by grains then α."""
    summaries = []
    for path in sorted(glob.glob(os.path.join(DATA, "*.json"))):
        with open(path) as f:
            summaries.append(json.load(f))
    return sorted(summaries, key=lambda s: (s["grains"], s["alpha"]))


def tables(summaries):
    kink = [
        "| run | DEM R_k (border) | DEM, flowing (I > 10⁻³) | 1D automaton at θ_f | 1D at θ_start | 1D, two angles "
        "| 2D at θ_f | 2D, two angles | R_c | R_c^φ |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    grid = [
        "| run | grain | rpm, g/ω² | bucket radius (R at the wall) | grains | rotations at full speed "
        "| grains from the axis to the kink | bucket / kink | bed over the axis at its lowest "
        "| R_k over the last 4 rotations | steady | wall time |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in summaries:
        name = _name(s)
        also = {k: v["R_k"] for k, v in s.get("automaton_at", {}).items()}
        kink.append(
            f"| {name} | {_dem_kink(s)} | {_dem_flow(s)} | {fmt(s['R_k_automaton'])} "
            f"(θ_f = {s['theta_f_dem']:g}°) | {_pairs(also)} | {_pairs(s.get('R_k_automaton_two_angles', {}))} "
            f"| {_surface(s, one=True)} | {_surface(s, one=False)} | {s['R_c']:.2f} "
            f"| {fmt(s.get('R_c_phi'))} |"
        )
        if "R_k_by_rotation" in s:
            last4 = s["R_k_by_rotation"][-4:]
            last = ", ".join(fmt(v) for v in last4)
            if all(v is None for v in last4):  # no border inside the bucket: nothing to be steady
                steady = "— (border outside the bucket after each)"
            else:
                steady = f"{'yes' if s['steady_last_4'] else 'no'} (spread {fmt(s['spread_last_4_cm'])} cm)"
            grid.append(
                f"| {name} | {s['grain_mm']:.1f} mm | {s['rpm']:g}, {s['g_over_omega2_cm']:.2f} cm "
                f"| {s['radius_cm']:g} cm ({s['R_wall']:.2f}) | {s['grains_simulated']} | {s['rotation'][-1]} "
                f"| {fmt(s['grains_axis_to_kink'], 1)} | {fmt(s['bucket_over_kink'])} "
                f"| {s['bed_depth_at_axis_grains']:.1f} grains | {last} | {steady} "
                f"| {s['cost_wall_s'] / 60:.0f} min, "
                f"{','.join(map(str, s['cost_ranks']))} ranks |"
            )
    angles = angle_table(summaries)
    return {
        **({"dem-angles": angles} if angles else {}),
        "dem-resolved": "\n".join(kink),
        "dem-resolution": "\n".join(grid),
        "dem-convergence": convergence(summaries),
        "dem-free-flight": free_flight(summaries),
    }


def _closed_form(alpha, angle):
    """``theory.kink_radius`` at an angle of the material and over its error: ``(value, low, high)``."""
    values = [float(theory.kink_radius(alpha, angle["theta"] + e)) for e in (0.0, angle["err"], -angle["err"])]
    return values[0], min(values), max(values)


def _fits(low, high, ranges):
    """The material's angles whose closed-form range meets ``[low, high]``."""
    names = [ANGLE_NAMES[name] for name, (_, lo, hi) in ranges.items() if lo <= high and hi >= low]
    return ", ".join(names) or "none"


def _fits_of(value, err, wall, ranges):
    """The angles that fit a DEM border: ``value ± err``; beyond the wall (None) only what reaches past it."""
    if value is None:
        return _fits(wall, float("inf"), ranges)
    return _fits(value - err, value + err, ranges)


def angle_table(summaries):
    """R_k(α) of the DEM beside the closed form at each of the material's own angles (issue 31, item 3): which,
    if any, fits at every tilt with nothing fitted. Empty before ``docs/data/dem_angles.json`` exists."""
    if not os.path.exists(ANGLES):
        return ""
    with open(ANGLES) as f:
        angles = json.load(f)
    heads = " | ".join(
        f"closed form at {ANGLE_NAMES[n]} ({angles[n]['theta']:.1f} ± {angles[n]['err']:.1f}°)" for n in ANGLE_NAMES
    )
    rows = [
        f"| run | DEM R_k (border) | DEM, flowing | {heads} | 1D automaton at θ_f | 2D at θ_f "
        "| angles within the border's error | angles within the flowing border's half ring |",
        "|---" * (7 + len(ANGLE_NAMES)) + "|",
    ]
    for s in sorted(summaries, key=lambda s: (bool(_variant(s)), s["alpha"])):
        ranges = {n: _closed_form(s["alpha"], angles[n]) for n in ANGLE_NAMES}
        forms = " | ".join(f"{v:.2f} ({lo:.2f}–{hi:.2f})" for v, lo, hi in ranges.values())
        half_ring = 0.5 * s["grain_mm"] / (10 * s["g_over_omega2_cm"])  # half a ring, in R
        flow = "—"
        if "R_k_dem_flow" in s:
            flow = _fits_of(s["R_k_dem_flow"], half_ring, s["R_wall"], ranges)
        rows.append(
            f"| {_name(s)} | {_dem_kink(s)} | {_dem_flow(s)} | {forms} | {fmt(s['R_k_automaton'])} "
            f"| {_surface(s, one=True)} | {_fits_of(s['R_k_dem'], s['R_k_dem_err'], s['R_wall'], ranges)} "
            f"| {flow} |"
        )
    return "\n".join(rows)


def convergence(summaries):
    """Each resolved run beside the coarse run at the same α: does the kink move, does one appear?"""
    with open(COARSE) as f:
        coarse = {c["alpha"]: c for c in json.load(f)["runs"]}
    rows = [
        "| α | R_k, coarse: 14k grains, 6.8 grains to R = 1 | R_k, resolved | resolved: grains, grains to R = 1 "
        "| moved (in combined uncertainties) |",
        "|---|---|---|---|---|",
    ]
    for s in summaries:
        c = coarse.get(s["alpha"])
        if c is None or "R_k_by_rotation" not in s or _variant(s):  # the coarse runs are of the plain bucket
            continue
        err = (c["R_k_dem_err"] ** 2 + s["R_k_dem_err"] ** 2) ** 0.5
        if s["R_k_dem"] is None:
            moved_text = f"out of the bucket: at least {s['R_wall'] - c['R_k_dem']:+.2f}"
        else:
            moved = s["R_k_dem"] - c["R_k_dem"]
            moved_text = f"{moved:+.2f} ({moved / err:+.1f} σ)"
        rows.append(
            f"| {s['alpha']:g}° | {fmt(c['R_k_dem'])} ± {fmt(c['R_k_dem_err'])} "
            f"| {_dem_kink(s)} "
            f"| {s['grains_simulated']}, {10 * s['g_over_omega2_cm'] / s['grain_mm']:.1f} "
            f"| {moved_text} |"
        )
    return "\n".join(rows)


def free_flight(summaries):
    """The share of interior surface grains in the air against α: touching nothing, and separated from the surface
    (more than half a diameter clear of every other grain), the latter less its floor: the 45° run in the same bucket.

    Free flight *starts* at the lowest α whose separated share lies more than three combined standard errors above
    the floor (docs/validation.md: the rules were fixed before the measure was computed above 45°).
    """
    resolved = [s for s in summaries if "separated_surface_share_err" in s]
    floors = {_bucket(s): s for s in resolved if s["alpha"] == FLOOR_ALPHA and not _variant(s)}
    rows = [
        "| α | run | touching nothing: mean ± s.e. (max) | separated by > ½ d: mean ± s.e. (max) "
        "| separated, above the 45° floor | wall band: touching nothing, separated |",
        "|---|---|---|---|---|---|",
    ]
    starts = {}
    for s in sorted(resolved, key=lambda s: s["alpha"]):
        floor = floors.get(_bucket(s))
        above = "—"
        if floor is not None and floor is not s:
            excess = s["separated_surface_share"] - floor["separated_surface_share"]
            sigma = (s["separated_surface_share_err"] ** 2 + floor["separated_surface_share_err"] ** 2) ** 0.5
            above = f"{100 * excess:+.2f} % ({excess / sigma:+.1f} σ)"
            if excess > 3 * sigma:
                starts.setdefault(_bucket(s), s["alpha"])
        rows.append(
            f"| {s['alpha']:g}° | {_name(s)} | {_share(s, 'airborne')} | {_share(s, 'separated')} | {above} "
            f"| {100 * s['airborne_wall_band_share']:.1f} %, {100 * s['separated_wall_band_share']:.1f} % |"
        )
    for bucket, floor in floors.items():
        start = starts.get(bucket)
        where = f"at α = {start:g}°" if start is not None else "at none of these tilts"
        rows.append(
            f"\nSeparation above the floor ({100 * floor['separated_surface_share']:.3f} % at 45°) starts {where}."
        )
    settling = [
        f"- {_name(s)}: {', '.join(f'{100 * v:.1f}' for v in s['separated_surface_share_by_rotation'])} %"
        for s in resolved
        if "separated_surface_share_by_rotation" in s
    ]
    if settling:
        rows.append("\nThe separated share rotation by rotation, from the first (each over its snapshots):\n")
        rows.extend(settling)
    return "\n".join(rows)


def _share(s, name):
    """Mean ± s.e. (max) in per cent, with a third decimal for shares below 0.1 % (the 45° floor reads 0.00
    otherwise)."""
    share, err, top = (100 * s[f"{name}_surface_share{k}"] for k in ("", "_err", "_max"))
    n = 3 if share < 0.1 else 2
    return f"{share:.{n}f} ± {err:.{n}f} % ({top:.{n}f} %)"


def _bucket(s):
    return s["rpm"], s["radius_cm"], round(s["grain_mm"], 1)


def _add_surface_automata(s, folder):
    """Put the whole-surface automata of ``folder/surface_automata.json`` run in this bucket into summary ``s``, with
    the keys ``dem_experiment`` gives them (the one at θ_f first, then those with two angles).

    A drive that has not finished but left its checkpoint in ``folder`` goes in with what it has found so far
    (``compare.surface_kink_so_far``), flagged unfinished."""
    done = read_json(os.path.join(folder, SURFACE_AUTOMATA))
    bucket = [s["alpha"], s["rpm"], s["radius_cm"]]
    runs = s.get("surface_automata", {}) | {k: v for k, v in done.items() if v["bucket"] == bucket}
    run = DEMRun(alpha=s["alpha"], rpm=s["rpm"], radius_cm=s["radius_cm"], grains=s["grains"])
    theta_f = s["theta_f_dem"]
    for theta_start in surface_starts(theta_f, [float(t) for t in s.get("automaton_at", {})]):
        key = angle_key(theta_f, theta_start)
        if not (key in runs and runs[key].get("finished", True)):
            so_far = surface_kink_so_far(run, folder, theta_f, theta_start)
            if so_far is not None:
                runs[key] = so_far
    if angle_key(theta_f) in runs:
        s.update(surface_summary(runs, theta_f))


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
        _add_surface_automata(s, folder)
        name = kept_name(s)
        with open(os.path.join(DATA, name + ".part"), "w") as f:
            json.dump(s, f, indent=1)
        shutil.move(os.path.join(DATA, name + ".part"), os.path.join(DATA, name))
    for name, text in tables(kept_summaries()).items():
        print(text + "\n")
        if args.write:
            write_section(name, text, "validation.md")


if __name__ == "__main__":
    main()
