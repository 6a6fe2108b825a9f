"""Where the old kink survives when ω is raised from 150 rpm, and why: the diameter's ω-step table (issue 30, item 5).

For each pair of angles (the paper's one angle, and θ_start − θ_stop = 2°, 4° and 8° above θ_stop = 34°) and each
step of ω from 150 rpm at 45° (+5, +10, +20, +30, +50 and +100 rpm) in the paper's beaker, runs
``measurements.omega_change`` (is a kink kept within 2Δr of the old border?) and ``measurements.band_slack`` (how
far the solid region outside the old border sits inside θ_start's band before the change, at it and after it).
Writes ``docs/data/omega_steps.json`` and the ``omega-steps`` section of docs/model.md; ``--table`` prints the
table from the JSON alone.

    python benchmarks/omega_steps.py            # a few minutes on this 2-core machine
    python benchmarks/omega_steps.py --table
"""

import os
import time

from _common import ROOT, machine, study

from sandspin import measurements
from sandspin.params import ExperimentParams

#: (label, θ_start, θ_stop).
PAIRS = (("34/34", 34.0, 34.0), ("36/34", 36.0, 34.0), ("38/34", 38.0, 34.0), ("42/34", 42.0, 34.0))
#: The steps of ω from 150 rpm, rpm.
STEPS = (5.0, 10.0, 20.0, 30.0, 50.0, 100.0)
DATA = os.path.join(ROOT, "docs", "data", "omega_steps.json")


def measure():
    start = time.perf_counter()
    rows = []
    for label, theta_start, theta_stop in PAIRS:
        bucket = ExperimentParams(theta_start=theta_start, theta_stop=theta_stop, theta_f=theta_stop)
        for step in STEPS:
            rpm = measurements.OMEGA_LOW + step
            change = measurements.omega_change(bucket, measurements.OMEGA_LOW, rpm)
            slack = measurements.band_slack(bucket, measurements.OMEGA_LOW, rpm)
            rows.append(
                {
                    "pair": label,
                    "step_rpm": step,
                    "old_border_cm": change["single_rate_border_cm"]["from"],
                    "new_border_cm": change["new_border_cm"],
                    "old_kink_survives": change["old_kink_survives"],
                    "kinks_at_old_radius": change["kinks_at_old_radius"],
                    "slack": {k: slack[k] for k in ("before", "at_change", "after")},
                }
            )
            print(f"{label} +{step:g} rpm: kept {change['old_kink_survives']}", flush=True)
    return {
        "machine": machine(),
        "dr_mm": ExperimentParams().dr_mm,
        "wall_s": round(time.perf_counter() - start, 1),
        "rows": rows,
    }


def _slack(s):
    return f"{s['least_deg']:+.2f} / {s['median_deg']:+.2f}, {100 * s['breaking_share']:.0f} %"


def table(data):
    lines = [
        f"Measured on {data['machine']} (`python benchmarks/omega_steps.py`, {data['wall_s']:.0f} s), the diameter "
        f"at Δr = {data['dr_mm']:g} mm, 45°, from 150 rpm. Slack of the solid region outside the old border against "
        "θ_start's band: least / median (degrees), and the share of its bonds that break the band.",
        "",
        "| θ_start/θ_stop | step | old → new border (cm) | old kink | slack before | at the change | after |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in data["rows"]:
        kept = {True: "**kept**", False: "washed out", None: "cannot tell"}[row["old_kink_survives"]]
        s = row["slack"]
        lines.append(
            f"| {row['pair']} | +{row['step_rpm']:g} rpm | {row['old_border_cm']:.3f} → {row['new_border_cm']:.3f} "
            f"| {kept} | {_slack(s['before'])} | {_slack(s['at_change'])} | {_slack(s['after'])} |"
        )
    return "\n".join(lines)


def main():
    study(DATA, measure, table, "omega-steps", doc="model.md")


if __name__ == "__main__":
    main()
