"""The paper's claims, one by one, judged from the numbers of a reproduction: the one source of the claim table.

Each :class:`Claim` holds what the paper says and its value, and a judge that reads a reproduction's
numbers (``summary.json`` and ``claims.json`` of ``sandspin reproduce``, as :class:`Numbers`) and returns
what we measured, a verdict and why. :func:`rows` gives the table that both the report page
(:mod:`sandspin.report`) and docs/reproduction.md are written from, so that the two cannot disagree.

A verdict is ``"agrees"`` (the measured value meets the paper's, by the rule the row states),
``"finding"`` (the model disagrees with the paper: written down with the numbers, not tuned away) or
``"open"`` (the run does not measure it).

Examples
--------
>>> [c.number for c in CLAIMS][:3], len(CLAIMS)
([1, 2, 3], 22)
"""

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

from . import theory
from .params import omega_squared_over_g

#: The verdicts a row can have.
VERDICTS = ("agrees", "finding", "open")


class Numbers(NamedTuple):
    """A reproduction's numbers: ``summary`` (``summary.json``) and ``claims`` (``claims.json``)."""

    summary: dict
    claims: dict

    def figure(self, name):
        """The numbers of figure ``name`` (``"figure3"``, …)."""
        return self.summary["figures"][name]["numbers"]

    @property
    def theta_f(self):
        return float(self.summary["provenance"]["parameters"]["params"]["theta_f"])


class Row(NamedTuple):
    """One line of the claim table."""

    number: int
    paper_says: str
    paper_value: str
    ours: str
    verdict: str
    why: str
    figure: str | None
    command: str
    whole_surface: bool


@dataclass(frozen=True)
class Claim:
    """A claim of the paper and how a reproduction's numbers judge it.

    ``judge(numbers)`` returns ``(ours, verdict, why)``; ``figure`` names the figure (file stem) that shows
    it, if any; ``command`` rebuilds what it rests on.
    """

    number: int
    paper_says: str
    paper_value: str
    judge: Callable[[Numbers], tuple[str, str, str]]
    figure: str | None
    command: str
    whole_surface: bool = False


def _kinked(fig3):
    return [(a, rk, rc) for a, rk, rc in zip(fig3["alpha"], fig3["R_k"], fig3["R_c"], strict=True) if rk and rk > 0]


def _rc_from_eq7(n):
    fig3, theta = n.figure("figure3"), n.theta_f
    worst = max(abs(rc - theory.critical_radius(a, theta)) for a, _, rc in _kinked(fig3))
    ours = f"R_c(45°) = {theory.critical_radius(45.0, theta):.4f}; Figure 3's R_c meets Eq. 7 to {worst:.1e}"
    return ours, "agrees" if worst < 1e-9 else "finding", "a brute force over the phase agrees (tests/test_theory.py)"


def _stable_below_threshold(n):
    fig3 = n.figure("figure3")
    below = [(a, rk) for a, rk in zip(fig3["alpha"], fig3["R_k"], strict=True) if a <= n.theta_f]
    kinked = [a for a, rk in below if rk and rk > 0]
    ours = f"no kink at any of the {len(below)} tilts α ≤ {n.theta_f:g}°" if not kinked else f"kinks at α = {kinked}"
    return ours, "agrees" if not kinked else "finding", "the surface ends static (tests/test_simulate.py)"


def _threshold(n):
    kinked = _kinked(n.figure("figure3"))
    first, rk, _ = kinked[0]
    ours = f"first kink at α = {first:g}° (R_k = {rk:.3f}), kinks at every tilt from there to {kinked[-1][0]:g}°"
    return ours, "agrees" if n.theta_f < first <= n.theta_f + 1.0 else "finding", "Figure 3 steps α by 1°"


def _beyond_critical(n):
    kinked = _kinked(n.figure("figure3"))
    short = [a for a, rk, rc in kinked if rk <= rc]
    at45 = next(((rk, rc) for a, rk, rc in kinked if a == 45.0), None)
    example = f" (e.g. {at45[0]:.3f} against {at45[1]:.3f} at 45°)" if at45 else ""
    ours = f"R_k > R_c at every kinked α{example}" if not short else f"R_k ≤ R_c at α = {short}"
    return ours, "agrees" if not short else "finding", "backward propagation carries the kink past R_c"


def _figure5_border(n):
    rk = n.figure("figure5")["R_k"]["tilt"]
    ours = f"R_k = {rk:.3f} (preparation (a)), {100 * (rk / 1.2 - 1):+.0f} % from 1.2"
    return ours, "agrees" if abs(rk - 1.2) <= 0.2 else "finding", "rule: within 1.2 ± 0.2 (read off the figure)"


def _preparations(n):
    f5 = n.figure("figure5")
    a, b = f5["R_k"]["tilt"], f5["R_k"]["spin-then-tilt"]
    step = float(n.summary["provenance"]["parameters"]["params"]["dR"])
    differ = f5["solid_profiles_differ"]
    ours = f"R_k = {a:.3f} (a) and {b:.3f} (b); the solid-region profiles differ by up to {differ:.2f} g/ω²"
    ok = abs(a - b) <= step and differ > step
    return ours, "agrees" if ok else "finding", "rule: the radii within one site, the profiles apart by more"


def _solid_and_fluid(n):
    f5 = n.figure("figure5")
    inside, outside = f5["range_inside"]["tilt"], f5["range_outside"]["tilt"]
    ours = f"over the last rotation, heights move by up to {inside:.3g} inside the kink and {outside:.2g} outside"
    ok = outside < 0.01 * inside
    return ours, "agrees" if ok else "finding", "rule: the outside moves by under 1 % of the inside"


def _rises_with_alpha(n):
    kinked = _kinked(n.figure("figure3"))
    (a0, r0, _), (a1, r1, _) = kinked[0], kinked[-1]
    top_alpha, top, _ = max(kinked, key=lambda k: k[1])
    ours = f"R_k rises from {r0:.3f} ({a0:g}°) to {top:.3f} at {top_alpha:g}°, and is {r1:.3f} at {a1:g}°"
    if top_alpha >= a1:
        return ours, "agrees", "it rises at every tilt"
    return ours, "finding", f"it rises up to {top_alpha:g}° as measured, then falls, following R_c"


def _azimuthal(n):
    theta = n.theta_f
    gap = {a: theory.azimuthal_critical_radius(a, theta) - theory.critical_radius(a, theta) for a in (35.0, 70.0)}
    ours = f"R_c^φ − R_c = {gap[35.0]:.2f} (35°) … {gap[70.0]:.2f} (70°), growing"
    if gap[70.0] <= 0.1 * theory.critical_radius(70.0, theta):
        return ours, "agrees", "larger, growing and under 10 % of R_c at 70°"
    return ours, "finding", "larger and growing, as said; not small (over 10 % of R_c at 70°)"


def _scale_free(n):
    f2 = n.figure("figure2")
    spreads = {a: v["R_k_spread"] / v["R_k_mean"] for a, v in f2.items()}
    ours = "; ".join(f"{a}°: R_k = {v['R_k_mean']:.3f}, spread {100 * spreads[a]:.1f} %" for a, v in f2.items())
    ok = max(spreads.values()) < 0.02
    return ours, "agrees" if ok else "finding", "exact in the equations; rule on a grid in cm: spread under 2 %"


def _exponent(n):
    f2 = n.figure("figure2")
    ours = "; ".join(f"x = {v['x']:+.3f} ± {v['x_err']:.3f} at {a}°" for a, v in f2.items())
    ok = all(-0.2 <= v["x"] <= 0.1 for v in f2.values())
    return ours, "agrees" if ok else "finding", "rule: −0.2 ≤ x ≤ 0.1 at every tilt"


def _omega_change(c):
    """What an ω step did: the new border against the run at the new rate alone, and the old kink's fate."""
    new, single = c["new_border_cm"], c["single_rate_border_cm"]
    where = "inside" if new < single["from"] else "outside"
    return (
        f"{c['rpm_from']:g} → {c['rpm_to']:g} rpm: new border {new:.3f} cm (the {c['rpm_to']:g} rpm run alone: "
        f"{single['to']:.3f} cm), {where} the old {single['from']:.3f} cm; "
        + ("the old kink survives" if c["old_kink_survives"] else "nothing within 2Δr of the old radius")
    )


def _omega_up(n):
    c = n.claims["omega_up"]
    if c["old_kink_survives"]:
        return _omega_change(c), "agrees", "both: the new kink inside, the old one kept"
    why = "the new kink yes; the old one is washed out: the solid region sat at the lower bound of its band"
    return _omega_change(c), "finding", why


def _omega_down(n):
    c = n.claims["omega_down"]
    ok = c["new_border_cm"] > c["single_rate_border_cm"]["from"] and not c["old_kink_survives"]
    return _omega_change(c), "agrees" if ok else "finding", "one kink, outside the old one"


def _path_independence(n):
    c = n.claims["path_independence"]
    ours = (
        f"final border at {c['rpm_final']:g} rpm: "
        + ", ".join(f"{k} {v:.3f} cm" for k, v in c["border_cm"].items())
        + f"; spread {c['spread_cm']:.3f} cm"
    )
    ok = c["spread_cm"] is not None and c["spread_cm"] <= 2 * c["grid_spacing_cm"]
    return ours, "agrees" if ok else "finding", f"rule: spread ≤ 2Δr = {2 * c['grid_spacing_cm']:.3f} cm"


def _silica_gel(n):
    c = n.claims["silica_gel_vs_sand"]
    (gel, r_gel), (sand, r_sand) = c["r_k_cm"].items()  # the material, then the reference
    ours = f"{gel.replace('-', ' ')} {r_gel:.3f} cm, {sand} {r_sand:.3f} cm: ratio {c['ratio']:.2f}"
    if abs(c["ratio"] - c["paper_ratio"]) <= 0.1:
        return ours, "agrees", f"rule: within 0.1 of the paper's {c['paper_ratio']:g}"
    return ours, "finding", "in the model only θ_f differs, and a smaller θ_f gives a larger unstable region"


def _containers(n):
    c = n.claims["container_independence"]
    radii = {r: v["r_k_cm"] for r, v in c["by_radius_cm"].items()}
    small = c["by_radius_cm"][str(c["small_radius_cm"])]
    ours = (
        "r_k = "
        + ", ".join(f"{v:.3f} cm (radius {r})" for r, v in radii.items() if v is not None)
        + f"; spread {c['spread_cm']:.3f} cm; in {c['small_radius_cm']:g} cm the fluid region reaches the wall"
        * bool(small["kink_outside_container"])
    )
    ok = c["spread_cm"] is not None and c["spread_cm"] <= 2 * c["grid_spacing_cm"] and small["kink_outside_container"]
    return ours, "agrees" if ok else "finding", "rule: spread ≤ 2Δr, and no radius where the kink cannot fit"


def _alpha_jump(n):
    c = n.claims["alpha_jump"]
    before, after = c["border_before_cm"], c["border_after_cm"]
    ours = (
        f"border {before:.3f} cm at {c['alpha_from']:g}°, then {after:.3f} cm at {c['alpha_to']:g}° "
        f"(the {c['alpha_to']:g}° run alone: {c['single_tilt_border_cm']:.3f} cm)"
    )
    if after < before:
        return ours, "agrees", "the new kink is the smaller"
    return ours, "finding", "the model's R_k grows from 40° to 65° (Figure 3), so a jump to 65° gives a larger kink"


def _photo(n):
    surface = n.figure("figure1")
    g_over_w2_cm = 100.0 / omega_squared_over_g(230.0)
    r2d = surface["R_k"] * g_over_w2_cm
    r1d = n.claims["silica_gel_vs_sand"]["r_k_cm"]["sand"]
    ours = f"whole surface {r2d:.3f} cm (R_k = {surface['R_k']:.3f}); the diameter (1D) {r1d:.3f} cm"
    why = f"rule: within 0.2 cm; the 1D kink is {100 * (1 - r1d / 2.0):.0f} % below"
    return ours, "agrees" if abs(r2d - 2.0) <= 0.2 else "finding", why


def _circle(n):
    s = n.figure("figure1")
    off = math.hypot(*s["kink_centre"]) / s["dR"]
    ours = f"R_k = {s['R_k']:.3f}, centred {off:.1f} cells from the axis, residual {100 * s['kink_residual']:.1f} %"
    ok = off < 1.0 and s["kink_residual"] < 0.05
    return ours, "agrees" if ok else "finding", "rule: residual under 5 %, centre within one cell"


def _whirlpool(n):
    s = n.figure("figure1")
    ours = (
        f"the inner region moves at every step ({100 * s['fluid_fraction']:.0f} % of the surface); "
        f"the swirl is not measured"
    )
    return ours, "open", "the automaton moves heights, not grains"


def _half_disc(n):
    c = n.claims["surface_shapes"]["half_disc"]
    ours = (
        f"a fluid half disc on that wall: R_k = {c['R_k']:.3f}, centred {c['centre_cells']:.1f} "
        f"cells from the axis, residual {100 * c['residual']:.1f} %"
    )
    ok = c["centre_cells"] < 1.0 and c["residual"] < 0.05
    return ours, "agrees" if ok else "finding", "rule: residual under 5 %, centre within one cell"


def _shape_free(n):
    c = n.claims["surface_shapes"]
    ours = (
        ", ".join(f"{k}: {v:.3f}" for k, v in c["R_k_by_container"].items())
        + f" (spread {c['spread_cells']:.1f} cells)"
    )
    return ours, "agrees" if c["spread_cells"] <= 2.0 else "finding", "rule: within 2 cells"


#: Every claim, in the order of docs/reproduction.md.
CLAIMS = (
    Claim(
        1,
        "R_c from Eq. 7 for sand",
        "(Fig. 3 line)",
        _rc_from_eq7,
        "figure3",
        "sandspin critical-radius --alpha 45 --json",
    ),
    Claim(
        2,
        "“If α ≤ θ_f, the steady state surface is stable for all R”",
        "no kink for α ≤ θ_f",
        _stable_below_threshold,
        "figure3",
        "sandspin figure 3 --out DIR",
    ),
    Claim(
        3, "kinks form when α exceeds θ_f", "threshold at α = θ_f", _threshold, "figure3", "sandspin figure 3 --out DIR"
    ),
    Claim(
        4,
        "“the measured R_k is larger than R_c”",
        "R_k > R_c",
        _beyond_critical,
        "figure3",
        "sandspin figure 3 --out DIR",
    ),
    Claim(
        5,
        "Fig. 5: the border at |R| ≈ 1.2 at α = 45°",
        "1.2",
        _figure5_border,
        "figure5",
        "sandspin figure 5 --out DIR",
    ),
    Claim(
        6,
        "“Different initial preparations give different surface profiles, which however result in the same "
        "radii of kinks”",
        "same R_k",
        _preparations,
        "figure5",
        "sandspin figure 5 --out DIR",
    ),
    Claim(
        7,
        "the outer region is solid-like, the inner fluid-like",
        "—",
        _solid_and_fluid,
        "figure5",
        "sandspin run --alpha 45 --json",
    ),
    Claim(
        8,
        "R_k increases with α, and the simulation agrees with the overall shape",
        "increasing over 35–70°",
        _rises_with_alpha,
        "figure3",
        "sandspin figure 3 --out DIR",
    ),
    Claim(
        9,
        "R_c^φ > R_c, the difference grows with α and is “small” for 35–70°",
        "—",
        _azimuthal,
        None,
        "sandspin critical-radius --alpha 60 --json",
    ),
    Claim(
        10,
        "the kink radius does not depend on ω in units of g/ω²",
        "R_k constant",
        _scale_free,
        "figure2",
        "sandspin figure 2 --out DIR",
    ),
    Claim(
        11,
        "Fig. 2: r_k ∝ ω^(−2+x), −0.2 ≤ x ≤ 0.1, at α = 45° and 60°",
        "−0.2 ≤ x ≤ 0.1",
        _exponent,
        "figure2",
        "sandspin figure 2 --out DIR",
    ),
    Claim(
        12,
        "ω raised: “a new kink appears inside the previous one. The previous kink … can be frozen in the "
        "solid-like outer region”",
        "two concentric kinks",
        _omega_up,
        "hysteresis_omega-up",
        "sandspin hysteresis --protocol omega-up --out DIR",
    ),
    Claim(
        13,
        "ω lowered: “a new kink appears outside the previous one and the previous kinks are always washed out”",
        "one kink, outside",
        _omega_down,
        "hysteresis_omega-down",
        "sandspin hysteresis --protocol omega-down --out DIR",
    ),
    Claim(
        14,
        "“the radius of kinks is determined only by ω and does not depend on the past history”",
        "path independent",
        _path_independence,
        "hysteresis_omega-random",
        "sandspin hysteresis --protocol omega-random --out DIR",
    ),
    Claim(
        15,
        "silica gel (θ_f = 30°): “the R_k's are smaller by about 20 % than with the sand”",
        "ratio ≈ 0.8",
        _silica_gel,
        None,
        "sandspin reproduce --out DIR (claims.json)",
    ),
    Claim(
        16,
        "“If the width of a container is larger than the diameter of a kink, the radius of the kink does not "
        "depend on the size … of the container”",
        "independent",
        _containers,
        None,
        "sandspin reproduce --out DIR (claims.json)",
    ),
    Claim(
        17,
        "the α jump: from a kink at 40°, “suddenly increase α to 65°. There indeed appears a new kink with "
        "smaller radius, leaving the old one stable”",
        "new kink smaller",
        _alpha_jump,
        "hysteresis_alpha-jump",
        "sandspin hysteresis --protocol alpha-jump --out DIR",
    ),
    Claim(
        18,
        "Fig. 1(b): a kink of radius 2.0 cm at 230 rpm, α = 45°",
        "r_k = 2.0 cm",
        _photo,
        "figure1",
        "sandspin run --model 2d --rpm 230 --alpha 45 --json",
    ),
    Claim(
        19,
        "Fig. 1(b): the kink is a circle centred on the axis",
        "a circle",
        _circle,
        "figure1",
        "sandspin run2d --out DIR",
        True,
    ),
    Claim(
        20,
        "inside the kink the grains swirl “like a whirlpool”",
        "—",
        _whirlpool,
        "figure1",
        "sandspin run2d --out DIR",
        True,
    ),
    Claim(
        21,
        "a rectangular box spun about an axis on a side wall gives a semicircular kink",
        "a half disc",
        _half_disc,
        None,
        "sandspin run2d --box 3.5 7 --axis -1.75 0 --out DIR",
        True,
    ),
    Claim(
        22,
        "the kink does not depend on the container's size or shape",
        "independent",
        _shape_free,
        None,
        "sandspin run2d --R-max R --out DIR",
        True,
    ),
)


def rows(numbers):
    """The claim table of ``numbers`` (:class:`Numbers`): one :class:`Row` per claim."""
    out = []
    for claim in CLAIMS:
        ours, verdict, why = claim.judge(numbers)
        out.append(
            Row(
                claim.number,
                claim.paper_says,
                claim.paper_value,
                ours,
                verdict,
                why,
                claim.figure,
                claim.command,
                claim.whole_surface,
            )
        )
    return out
