"""The closed-form kink radius (``sandspin.theory.kink_radius``) against the paper's automaton.

For θ_f in 20, 25, 30, 34, 40° and every α from θ_f + 1° to 89° in 1° steps: the automaton's R_k (the
paper's grid, ΔR = 0.01, δφ = 0.6°, tilt then spin, to its steady kink) beside the law's, their difference in
grid spacings, and the time of each, measured in this one run. Writes ``docs/data/kink_law.json`` and the
``kink-law`` section of docs/performance.md; ``--table`` prints the table from the JSON alone.

    python benchmarks/kink_law.py            # about 2 minutes on one core
    python benchmarks/kink_law.py --table
"""

import os
import sys
import time

import numpy as np
from _common import ROOT, machine, study

from sandspin import run, theory
from sandspin.params import RunParams

THETAS = (20.0, 25.0, 30.0, 34.0, 40.0)
DATA = os.path.join(ROOT, "docs", "data", "kink_law.json")


def measure():
    params = RunParams()
    run(params.replace(alpha=45.0, R_max=1.0, dR=0.1))  # compile before timing
    rows = []
    for theta in THETAS:
        for alpha in np.arange(theta + 1.0, 90.0, 1.0):
            start = time.perf_counter()
            ds = run(params.replace(alpha=float(alpha), theta_f=theta))
            automaton_s = time.perf_counter() - start
            repeats = 1000
            start = time.perf_counter()
            for _ in range(repeats):
                law = float(theory.kink_radius(alpha, theta))
            law_s = (time.perf_counter() - start) / repeats
            rows.append(
                {
                    "theta_f": theta,
                    "alpha": float(alpha),
                    "R_k_automaton": float(ds.R_k),
                    "R_k_law": law,
                    "steady": bool(ds.attrs["steady"]),
                    "automaton_s": automaton_s,
                    "law_s": law_s,
                }
            )
        print(f"theta_f = {theta:g}: done", file=sys.stderr)
    return {"machine": machine(), "dR": params.dR, "dphi_deg": params.dphi_deg, "rows": rows}


def table(data):
    dR = data["dR"]
    lines = [
        f"Measured on {data['machine']} (`python benchmarks/kink_law.py`; ΔR = {dR:g}, δφ = {data['dphi_deg']:g}°).",
        "",
        "| θ_f | α | largest \\|R_k(automaton) − R_k(law)\\| | at α | mean (signed) | within 1 spacing | "
        "automaton run | law | speed ratio |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for theta in THETAS:
        rows = [r for r in data["rows"] if r["theta_f"] == theta]
        diff = np.array([(r["R_k_automaton"] - r["R_k_law"]) / dR for r in rows])
        worst = int(np.argmax(np.abs(diff)))
        auto = np.median([r["automaton_s"] for r in rows])
        law = np.median([r["law_s"] for r in rows])
        within = int(np.sum(np.abs(diff) <= 1.0))
        lines.append(
            f"| {theta:g}° | {rows[0]['alpha']:g}–{rows[-1]['alpha']:g}° | {abs(diff[worst]):.2f} spacings | "
            f"{rows[worst]['alpha']:g}° | {diff.mean():+.2f} | {within}/{len(rows)} | {1e3 * auto:.0f} ms | "
            f"{1e6 * law:.0f} µs | {auto / law:,.0f}× |"
        )
    return "\n".join(lines)


def main():
    study(DATA, measure, table, "kink-law")


if __name__ == "__main__":
    main()
