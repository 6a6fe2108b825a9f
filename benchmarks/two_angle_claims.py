"""The paper's claims that rest on the automaton, under several pairs of angles (θ_start, θ_stop): one table.

Each pair runs what ``sandspin reproduce`` runs for these claims, with the pair in the rule: Figure 3's
R_k(α) at every 1°, Figure 2's exponents, the ω steps (and a scan of how far ω may rise with the old kink
kept), the paths to one final ω, the α jump, the containers, silica gel against sand, and the whole
surface's kink at 45°. The verdicts are those of ``sandspin.verdicts`` (the claim table of
docs/reproduction.md), applied to each pair's numbers. Silica gel keeps the pair's gap: it stops at its
θ_f = 30° and starts at 30° plus the gap. Writes ``docs/data/two_angle_claims.json`` and the
``two-angle-claims`` section of docs/model.md; ``--table`` prints the table from the JSON alone.

    python benchmarks/two_angle_claims.py            # about 15 minutes on this 2-core machine
    python benchmarks/two_angle_claims.py --table
"""

import os
import sys
import time

from _common import ROOT, machine, study

from sandspin import claims, figures, measurements, theory, verdicts
from sandspin.materials import MATERIALS, Material
from sandspin.params import ExperimentParams, RunParams, SurfaceParams
from sandspin.simulate import run

#: (label, θ_start, θ_stop): the paper's one angle, two small gaps, and the DEM material's two angles.
PAIRS = (("34/34", 34.0, 34.0), ("36/34", 36.0, 34.0), ("38/34", 38.0, 34.0), ("42.6/34.5", 42.6, 34.5))
#: Rates ω is raised to from 150 rpm at 45°, to find how far it may rise with the old kink kept.
RPMS_UP = (155.0, 160.0, 170.0, 180.0, 200.0, 225.0, 250.0)
DATA = os.path.join(ROOT, "docs", "data", "two_angle_claims.json")
SURFACE_DR = 0.07


def _material(name, start, stop, gap_from):
    """The registered material ``name`` with the pair's angles (silica gel: the same gap above its θ_f)."""
    base = MATERIALS[name]
    stop_angle = stop if name == gap_from else base.theta_f
    start_angle = stop_angle + (start - stop)
    label = f"{name} {start_angle:g}/{stop_angle:g}"
    return Material(
        label, stop_angle, base.theta_f_error, base.density, base.grain_mm, base.source, start_angle, stop_angle
    )


def measure_pair(label, start, stop):
    """Every number the judges read, for one pair, in the shapes ``sandspin reproduce`` writes them."""
    wall = {}
    sand = _material("sand", start, stop, "sand")
    gel = _material("silica-gel", start, stop, "sand")
    params = RunParams(theta_f=stop, theta_start=start, theta_stop=stop)
    bucket = ExperimentParams(material=sand)

    t = time.perf_counter()
    fig3 = figures.figure3_data(figures.FIGURE3_ALPHAS, params)
    f2 = figures.figure2_data(bucket)
    wall["figures"] = time.perf_counter() - t
    t = time.perf_counter()
    measured = {
        "omega_up": claims.omega_change(bucket, claims.OMEGA_LOW, claims.OMEGA_HIGH),
        "omega_down": claims.omega_change(bucket, claims.OMEGA_HIGH, claims.OMEGA_LOW),
        "path_independence": claims.path_independence(bucket),
        "alpha_jump": claims.alpha_jump(bucket),
        "silica_gel_vs_sand": claims.materials_ratio(bucket, material=gel, reference=sand),
        "container_independence": claims.container_independence(bucket),
    }
    up = {f"{rpm:g}": claims.omega_change(bucket, claims.OMEGA_LOW, rpm)["old_kink_survives"] for rpm in RPMS_UP}
    wall["claims"] = time.perf_counter() - t
    t = time.perf_counter()
    surface = run(SurfaceParams(dR=SURFACE_DR, theta_f=stop, theta_start=start, theta_stop=stop))
    wall["surface"] = time.perf_counter() - t
    summary = {
        "provenance": {"parameters": {"params": {"theta_f": stop, "dR": params.dR}}},
        "figures": {
            "figure3": {
                "numbers": {
                    "alpha": fig3.alpha.values.tolist(),
                    "R_k": fig3.R_k.values.tolist(),
                    "R_c": fig3.R_c.values.tolist(),
                }
            },
            "figure2": {
                "numbers": {
                    f"{a:g}": {k: float(f2[k].sel(alpha=a)) for k in ("x", "x_err", "R_k_mean", "R_k_spread")}
                    for a in f2.alpha.values
                }
            },
        },
    }
    return {
        "label": label,
        "theta_start": start,
        "theta_stop": stop,
        "summary": summary,
        "claims": measured,
        "omega_up_scan": up,
        "surface_R_k_45": float(surface.R_k),
        "surface_residual_45": float(surface.kink_residual),
        "law_R_k_45": {
            "theta_start": float(theory.kink_radius(45.0, start)),
            "theta_stop": float(theory.kink_radius(45.0, stop)),
        },
        "wall_s": wall,
    }


#: The claims of the table, by the judge of ``sandspin.verdicts`` that decides them, with a short cell.
def _cm(value):
    return "none" if value is None else f"{value:.3f}"


def _verdict(judge, numbers):
    """The judge's verdict, or a finding where the pair gives no kink for it to judge (a number is None)."""
    try:
        return judge(numbers)[1]
    except TypeError:
        return "finding (no kink)"


def _numbers(pair):
    """The pair's :class:`~sandspin.verdicts.Numbers`. Its kept α jump predates the jump's ``old_kink_survives``:
    that is found from its kinks as ``measurements.alpha_jump`` finds it, within the ω steps' tolerance (2Δr)."""
    claims_ = pair["claims"]
    jump = claims_["alpha_jump"]
    if "old_kink_survives" not in jump:
        tol = claims_["omega_up"]["tolerance_cm"]
        old = jump["border_before_cm"]
        near = [] if old is None else measurements.kinks_near(jump["kinks_after"], old, tol)
        jump = jump | {"old_kink_survives": bool(near), "kinks_at_old_radius": near, "tolerance_cm": tol}
        claims_ = claims_ | {"alpha_jump": jump}
    return verdicts.Numbers(pair["summary"], claims_)


def _cells(pair):
    """The claims of the table: the judge of ``sandspin.verdicts`` that decides each, and a short cell."""
    n = _numbers(pair)
    fig3 = n.figure("figure3")
    rk = dict(zip(fig3["alpha"], fig3["R_k"], strict=True))
    kinked = [a for a, r in rk.items() if r and r > 0]
    top = max(kinked, key=lambda a: rk[a])
    c = pair["claims"]
    up, down = c["omega_up"], c["omega_down"]
    kept = [f"+{float(r) - claims.OMEGA_LOW:g}" for r, ok in pair["omega_up_scan"].items() if ok]
    scanned = ", ".join(f"+{r - claims.OMEGA_LOW:g}" for r in RPMS_UP)
    jump = c["alpha_jump"]
    r = c["silica_gel_vs_sand"]["r_k_cm"]
    return [
        (verdicts._threshold, f"first kink at α = {kinked[0]:g}°"),
        (
            verdicts._rises_with_alpha,
            f"35°: {rk[35.0]:.3f}, 65°: {rk[65.0]:.3f}, 85°: {rk[85.0]:.3f}; largest at {top:g}°",
        ),
        (
            verdicts._exponent,
            ", ".join(f"x = {v['x']:+.3f} ({a}°)" for a, v in n.figure("figure2").items()),
        ),
        (
            verdicts._omega_up,
            f"new {_cm(up['new_border_cm'])} cm, old {_cm(up['single_rate_border_cm']['from'])} cm "
            + ("kept" if up["old_kink_survives"] else "washed out")
            + f"; of {scanned} rpm the old kink is kept at "
            + (", ".join(kept) if kept else "none"),
        ),
        (
            verdicts._omega_down,
            f"new {_cm(down['new_border_cm'])} cm, the old {_cm(down['single_rate_border_cm']['from'])} cm"
            + ("; old kept" if down["old_kink_survives"] else ", old gone"),
        ),
        (verdicts._path_independence, f"spread {_cm(c['path_independence']['spread_cm'])} cm"),
        (verdicts._alpha_jump, f"{_cm(jump['border_before_cm'])} → {_cm(jump['border_after_cm'])} cm"),
        (verdicts._containers, f"spread {_cm(c['container_independence']['spread_cm'])} cm"),
        (verdicts._silica_gel, f"ratio {c['silica_gel_vs_sand']['ratio']:.2f} ({' / '.join(r)})"),
    ]


def table(data):
    judged = {p["label"]: _cells(p) for p in data["pairs"]}
    by_judge = {c.judge: c for c in verdicts.CLAIMS}
    labels = [p["label"] for p in data["pairs"]]
    lines = [
        f"Measured on {data['machine']} (`python benchmarks/two_angle_claims.py`, {data['wall_s']:.0f} s). "
        "Each cell: what the pair gives, and the verdict of docs/reproduction.md's rule for that claim.",
        "",
        "| claim | paper | " + " | ".join(f"θ_start/θ_stop = {label}" for label in labels) + " |",
        "|---|---|" + "---|" * len(labels),
    ]
    first = judged[labels[0]]
    for row, (judge, _) in enumerate(first):
        claim = by_judge[judge]
        cells = []
        for label, pair in zip(labels, data["pairs"], strict=True):
            verdict = _verdict(judge, _numbers(pair))
            cells.append(f"{judged[label][row][1]} — **{verdict}**")
        lines.append(f"| {claim.number}. {claim.paper_says} | {claim.paper_value} | " + " | ".join(cells) + " |")
    lines.append(
        "| whole surface, R_k at 45° (ΔR = 0.07) | 2.0 cm at 230 rpm, R_k ≈ 1.17 | "
        + " | ".join(
            f"{p['surface_R_k_45']:.3f} (residual {100 * p['surface_residual_45']:.1f} %)" for p in data["pairs"]
        )
        + " |"
    )

    def at45(pair):
        fig3 = pair["summary"]["figures"]["figure3"]["numbers"]
        return dict(zip(fig3["alpha"], fig3["R_k"], strict=True))[45.0]

    lines.append(
        "| R_k at 45°: the automaton (ΔR = 0.01); the closed-form law at θ_start / at θ_stop | 1D model: 1.0 | "
        + " | ".join(
            f"{at45(p):.3f}; law {p['law_R_k_45']['theta_start']:.3f} / {p['law_R_k_45']['theta_stop']:.3f}"
            for p in data["pairs"]
        )
        + " |"
    )
    return "\n".join(lines)


def measure():
    start = time.perf_counter()
    pairs = []
    for label, a, b in PAIRS:
        pairs.append(measure_pair(label, a, b))
        print(f"{label}: {pairs[-1]['wall_s']}", file=sys.stderr)
    return {"machine": machine(), "wall_s": time.perf_counter() - start, "pairs": pairs}


def main():
    study(DATA, measure, table, "two-angle-claims", doc="model.md")


if __name__ == "__main__":
    main()
