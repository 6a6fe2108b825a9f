"""The paper's claims, one by one, judged from the numbers of a reproduction: the one source of the claim table.

Each :class:`Claim` quotes the paper and holds its value, the source of the tolerance its rule allows, and a
judge that reads a reproduction's numbers (``summary.json`` and ``claims.json`` of ``sandspin reproduce``, as
:class:`Numbers`) and returns what we measured, a verdict and why. Two models judge: the paper's automaton along a
diameter and the whole surface, each with its own numbers and the same judge (``Claim.models``; a claim of the
beaker is run on both, :meth:`Numbers.on_surface`). :func:`rows` gives the table that both the report page
(:mod:`sandspin.report`) and docs/reproduction.md are written from, so that the two cannot disagree.

A verdict is ``"agrees"`` (the measured value meets the paper's, by the rule the row states), ``"finding"`` (the
model disagrees with the paper: written down with the numbers, not tuned away), ``"by construction"`` (it holds
in any model built as this one is, so it says nothing about the model and is not counted as agreement) or
``"open"`` (the run does not measure it). Every rule is fixed before its run, and its tolerance comes from a
stated uncertainty: a grid spacing, the paper's own errors (θ_f = 34 ± 1°, radii ± 1 mm, a value read to its
last digit) or the model's settling. A row that can be measured at the ends of the paper's θ_f ± 1° is judged
again there (``Row.theta_range``).

Examples
--------
>>> [c.number for c in CLAIMS][:3], len(CLAIMS)
([1, 2, 3], 33)
>>> COUNTED
('agrees', 'finding')
"""

import functools
import math
from collections import ChainMap
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

from . import theory

#: The verdicts a row can have.
VERDICTS = ("agrees", "finding", "by construction", "open")

#: The verdicts that count as a test of the model against the paper.
COUNTED = ("agrees", "finding")

#: The paper's errors on its radii (cm): "errors of measurements are about 1 mm".
PAPER_RADIUS_ERROR_CM = 0.1


class Numbers(NamedTuple):
    """A reproduction's numbers: ``summary`` (``summary.json``) and ``claims`` (``claims.json``): the diameter's
    claims, as ``claims.json`` has them at its top, or the whole surface's (:meth:`on_surface`)."""

    summary: dict
    claims: dict

    def on_surface(self):
        """The numbers the whole surface measured in the paper's beaker (``claims.json``'s ``"surface"``, and
        its ``"surface_theta_f_range"`` as the θ_f shifts; its Figure 2, ``figure2_surface``, as Figure 2), for
        the claims both models judge."""
        claims = ChainMap({"theta_f_range": self.claims["surface_theta_f_range"]}, self.claims["surface"])
        figures = self.summary["figures"]
        summary = ChainMap({"figures": ChainMap({"figure2": figures["figure2_surface"]}, figures)}, self.summary)
        return Numbers(summary, claims)

    def figure(self, name):
        """The numbers of figure ``name`` (``"figure3"``, …)."""
        return self.summary["figures"][name]["numbers"]

    def parameter(self, group, name):
        """Parameter ``name`` of ``group`` (``"params"``, ``"experiment"``, ``"surface"``, ``"shapes"``)."""
        return self.summary["provenance"]["parameters"][group][name]

    @property
    def theta_f(self):
        return float(self.parameter("params", "theta_f"))

    @property
    def dR(self):
        """The dimensionless model's grid spacing."""
        return float(self.parameter("params", "dR"))

    def shifts(self):
        """The θ_f shifts (as their keys, ``"-1"``, ``"+1"``) at which this reproduction measured the diameter."""
        return list(self.claims["theta_f_range"])

    def shifted(self, key):
        """The numbers at θ_f shifted by ``key`` (one of :meth:`shifts`), of the same model.

        The beaker's claims are replaced by those measured at that θ_f, and the dimensionless model's θ_f with
        them; for the diameter Figures 3 and 5 and the low tilt too. The runs of the whole surface in
        dimensionless units (Figure 1, the container shapes) are not run again.
        """
        at = self.claims["theta_f_range"][key]
        # Layered over the originals, not copied: a key missing below is still refused by the report's tables.
        provenance = self.summary["provenance"]
        params = ChainMap({"theta_f": at["theta_f"]}, provenance["parameters"]["params"])
        parameters = ChainMap({"params": params}, provenance["parameters"])
        figures = {name: {"numbers": at[name]} for name in ("figure3", "figure5") if name in at}
        summary = ChainMap(
            {
                "provenance": ChainMap({"parameters": parameters}, provenance),
                "figures": ChainMap(figures, self.summary["figures"]),
            },
            self.summary,
        )
        low_tilt = {"low_tilt": at["low_tilt"]} if "low_tilt" in at else {}
        return Numbers(summary, ChainMap(low_tilt, at["claims"]))


class Judged(NamedTuple):
    """One model's judgement of a claim: what it measured, the verdict and why, and ``theta_range``, the verdict
    again at the ends of θ_f ± 1° (empty where the claim is not judged again there)."""

    ours: str
    verdict: str
    why: str
    theta_range: str


class Row(NamedTuple):
    """One line of the claim table: the claim, and the judgement of each model that measures it.

    ``diameter`` is the paper's automaton's (:class:`Judged`, ``None`` where it cannot measure the claim),
    ``surface`` the whole surface's; ``tolerance`` names the uncertainty the rule allows.
    """

    number: int
    paper_says: str
    paper_value: str
    diameter: Judged | None
    surface: Judged | None
    tolerance: str
    figure: str | None
    command: str

    @property
    def judged(self):
        """The judgements this row has, the diameter's first."""
        return [j for j in (self.diameter, self.surface) if j is not None]

    @property
    def by_construction(self):
        """Whether every judgement of the row holds by construction (the row is then not counted)."""
        return all(j.verdict == "by construction" for j in self.judged)


@dataclass(frozen=True)
class Claim:
    """A claim of the paper and how a reproduction's numbers judge it.

    ``judge(numbers)`` returns ``(ours, verdict, why)``; ``tolerance`` names the source of the tolerance of its
    rule; ``models`` the models that judge it (:data:`DIAMETER`, :data:`SURFACE` or :data:`BOTH`: the whole
    surface judges a claim of both with the numbers of :meth:`Numbers.on_surface`); ``shifts`` says whether it is
    judged again at θ_f ± 1°; ``figure`` names the figure (file stem) that shows it, if any; ``command``
    rebuilds what it rests on.
    """

    number: int
    paper_says: str
    paper_value: str
    judge: Callable[[Numbers], tuple[str, str, str]]
    figure: str | None
    command: str
    tolerance: str
    models: tuple[str, ...] = ("diameter",)
    shifts: bool = False


#: Who judges a claim: the paper's automaton of the diameter, the whole surface, or both.
DIAMETER, SURFACE, BOTH = ("diameter",), ("surface",), ("diameter", "surface")


def _verdict(ok):
    return "agrees" if ok else "finding"


def _kinked(fig3):
    return [(a, rk, rc) for a, rk, rc in zip(fig3["alpha"], fig3["R_k"], fig3["R_c"], strict=True) if rk and rk > 0]


def _rc_from_eq7(n):
    fig3, theta = n.figure("figure3"), n.theta_f
    worst = max(abs(rc - theory.critical_radius(a, theta)) for a, _, rc in _kinked(fig3))
    ours = f"R_c(45°) = {theory.critical_radius(45.0, theta):.4f}; Figure 3's R_c meets Eq. 7 to {worst:.1e}"
    why = "Figure 3's line is Eq. 7 itself; tests/test_theory.py checks Eq. 7 against a brute force over the phase"
    return ours, "by construction", why


def _critical_rises(n):
    theta = n.theta_f
    alphas = [a for a in range(int(math.floor(theta)) + 1, 90)]
    rc = theory.critical_radius(alphas, theta)
    top = alphas[int(rc.argmax())]
    ours = f"R_c rises from {rc[0]:.3f} ({alphas[0]}°) to {rc.max():.3f} at {top}°, then falls to {rc[-1]:.3f} (89°)"
    return ours, "by construction", "Eq. 7 has no ω in units of g/ω², and rises up to α = θ_f + 45°"


def _stable_below_threshold(n):
    fig3 = n.figure("figure3")
    below = [(a, rk) for a, rk in zip(fig3["alpha"], fig3["R_k"], strict=True) if a <= n.theta_f]
    kinked = [a for a, rk in below if rk and rk > 0]
    ours = f"no kink at any of the {len(below)} tilts α ≤ {n.theta_f:g}°" if not kinked else f"kinks at α = {kinked}"
    return ours, _verdict(not kinked), "rule: no kink at any tilt up to θ_f; the surface ends static"


def _threshold(n):
    kinked = _kinked(n.figure("figure3"))
    first, rk, _ = kinked[0]
    ours = f"first kink at α = {first:g}° (R_k = {rk:.3f}), kinks at every tilt from there to {kinked[-1][0]:g}°"
    return ours, _verdict(n.theta_f < first <= n.theta_f + 1.0), "rule: the first kink within 1° above θ_f"


def _beyond_critical(n):
    kinked = _kinked(n.figure("figure3"))
    short = [a for a, rk, rc in kinked if rk - rc <= n.dR]
    at45 = next(((rk, rc) for a, rk, rc in kinked if a == 45.0), None)
    example = f" (e.g. {at45[0]:.3f} against {at45[1]:.3f} at 45°)" if at45 else ""
    ours = f"R_k > R_c + ΔR at every kinked α{example}" if not short else f"R_k ≤ R_c + ΔR at α = {short}"
    return ours, _verdict(not short), "rule: R_k beyond R_c by more than a grid spacing at every kinked α"


def _figure5_border(n):
    rk = n.figure("figure5")["R_k"]["tilt"]
    tol = 0.05 + n.dR
    ours = f"R_k = {rk:.3f} (preparation (a)), {100 * (rk / 1.2 - 1):+.0f} % from 1.2"
    return ours, _verdict(abs(rk - 1.2) <= tol), f"rule: within 1.2 ± {tol:.2f}"


def _preparations(n):
    f5 = n.figure("figure5")
    a, b = f5["R_k"]["tilt"], f5["R_k"]["spin-then-tilt"]
    differ = f5["solid_profiles_differ"]
    ours = f"R_k = {a:.3f} (a) and {b:.3f} (b); the solid-region profiles differ by up to {differ:.2f} g/ω²"
    ok = abs(a - b) <= n.dR and differ > f5["height_step"]
    return ours, _verdict(ok), "rule: the radii within one site, the profiles apart by more than a site's step"


def _solid_and_fluid(n):
    f5 = n.figure("figure5")
    inside, outside = f5["range_inside"]["tilt"], f5["range_outside"]["tilt"]
    ours = f"over the last rotation, heights move by up to {inside:.3g} inside the kink and {outside:.2g} outside"
    why = "the kink is placed where the heights stop moving (under 1 % of the inside, kinks.py): still outside it"
    return ours, "by construction", why


#: The tilts the paper measured (35° ≤ α ≤ 70°).
PAPER_ALPHAS = (35.0, 70.0)


def _rises_with_alpha(n):
    lo, hi = PAPER_ALPHAS
    kinked = [(a, rk) for a, rk, _ in _kinked(n.figure("figure3")) if lo <= a <= hi]
    alphas, radii = [a for a, _ in kinked], [rk for _, rk in kinked]
    if len(kinked) < 2:
        return (
            f"kinks at {len(kinked)} of Figure 3's tilts in {lo:g}–{hi:g}°",
            "open",
            "a trend needs two tilts or more",
        )
    mean_a, mean_r = sum(alphas) / len(alphas), sum(radii) / len(radii)
    slope = sum((a - mean_a) * (r - mean_r) for a, r in kinked) / sum((a - mean_a) ** 2 for a in alphas)
    top_alpha, top = max(kinked, key=lambda k: k[1])
    rise = radii[-1] - radii[0]
    ours = (
        f"over {alphas[0]:g}–{alphas[-1]:g}°: R_k from {radii[0]:.3f} to {radii[-1]:.3f} (highest {top:.3f} at "
        f"{top_alpha:g}°), least-squares slope {slope:+.4f} per degree"
    )
    return ours, _verdict(slope > 0 and rise > n.dR), "rule: “tends to increase”: a rising fit, and a rise over ΔR"


def _azimuthal(n):
    theta = n.theta_f
    gap = {a: theory.azimuthal_critical_radius(a, theta) - theory.critical_radius(a, theta) for a in PAPER_ALPHAS}
    diameter = n.figure("figure5")["R_k"]["tilt"]
    surface = n.figure("figure1")["R_k"]
    law = [float(theory.kink_radius(45.0, theta + d)) for d in (-1.0, 1.0)]
    tol = abs(law[0] - law[1]) / 2.0 + float(n.parameter("surface", "dR"))
    ours = (
        f"R_c^φ − R_c = {gap[35.0]:.2f} (35°) … {gap[70.0]:.2f} (70°), growing; at 45° the whole surface, which has "
        f"the azimuthal condition, R_k = {surface:.3f}, the diameter {diameter:.3f}"
    )
    ok = abs(surface - diameter) <= tol
    why = (
        f"rule: “little effect on the formation of kinks”: the two within {tol:.3f}; the whole surface also moves "
        "grains sideways, so the difference bounds the azimuthal effect from above"
    )
    return ours, _verdict(ok), why


def _scale_free(n):
    f2 = n.figure("figure2")
    # R_k_spread is already relative: the largest deviation from the mean over the mean (figures.figure2_data)
    ours = "; ".join(f"{a}°: R_k = {v['R_k_mean']:.3f}, spread {100 * v['R_k_spread']:.1f} %" for a, v in f2.items())
    return ours, "by construction", "the model's only length is g/ω²: R_k is exactly constant but for the grid in cm"


def _exponent(n):
    f2 = n.figure("figure2")
    ours = "; ".join(f"x = {v['x']:+.3f} ± {v['x_err']:.3f} at {a}°" for a, v in f2.items())
    return ours, "by construction", "x = 0 in a model whose only length is g/ω²: the fit measures the grid in cm"


def _survives(c):
    """``c["old_kink_survives"]``: true, false or None (the grid cannot tell); any other value is refused."""
    value = c["old_kink_survives"]
    if value is not None and not isinstance(value, bool):
        raise TypeError(f"old_kink_survives = {value!r} is not true, false or null")
    return value


def _fate(c, what):
    """The old kink's fate in words: kept, gone, or where this grid cannot tell (``old_kink_survives`` None)."""
    if _survives(c) is None:
        lo, hi = c["frozen_range_cm"]
        where = f"only at {lo:.2f}–{hi:.2f} cm" if lo is not None and lo <= hi else "nowhere"
        return f"the old {what} lies where this grid cannot place a frozen kink (it can place one {where})"
    return "the old kink survives" if _survives(c) else f"nothing within 2Δr of the old {what}"


#: Why an old kink's fate is open: the grid's reach (sandspin.kinks.frozen_margin).
_UNMEASURED = "a frozen kink is placed only 2·5 + 1 grid spacings from the live border and from the wall"


def _turned(s):
    """How long the runs of ``s`` (:func:`sandspin.measurements.settling`) turned, in words."""
    lo, hi = s["rotations"]
    span = f"{lo:d}" if lo == hi else f"{lo:d}–{hi:d}"  # numeric formats: the report refuses a string here
    state = "all steady" if s["not_steady"] <= 0 else f"{s['not_steady']:d} not steady at the cap of {s['cap']:g}"
    return f" [{s['segments']:d} segments to steady, {span} rotations each, {state}]"


def _on_settled_runs(key):
    """A judge of ``n.claims[key]`` that also says how long its runs turned before they settled, and is open where
    one of them reached its cap unsettled: its numbers are not the steady state the claim is about."""

    def wrap(judge):
        @functools.wraps(judge)
        def settled_judge(n):
            ours, verdict, why = judge(n)
            s = n.claims[key].get("settling")  # absent from reproductions made before it was recorded
            if not s or s["segments"] <= 0:
                return ours, verdict, why
            ours += _turned(s)
            if s["not_steady"] > 0 and verdict in COUNTED:
                return ours, "open", f"a run reached its cap of {s['cap']:g} rotations unsettled (else: {verdict})"
            return ours, verdict, why

        return settled_judge

    return wrap


def _omega_change(c):
    """What an ω step did: the new border against the run at the new rate alone, and the old kink's fate."""
    new, single = c["new_border_cm"], c["single_rate_border_cm"]
    where = "inside" if new < single["from"] else "outside"
    return (
        f"{c['rpm_from']:g} → {c['rpm_to']:g} rpm: new border {new:.3f} cm (the {c['rpm_to']:g} rpm run alone: "
        f"{single['to']:.3f} cm), {where} the old {single['from']:.3f} cm; " + _fate(c, "radius")
    )


@_on_settled_runs("omega_up")
def _omega_up(n):
    c = n.claims["omega_up"]
    if _survives(c) is None:
        return _omega_change(c), "open", _UNMEASURED
    if _survives(c):
        return _omega_change(c), "agrees", "both: the new kink inside, the old one kept"
    return _omega_change(c), "finding", "rule: the new kink inside and the old one kept; the old one is washed out"


@_on_settled_runs("omega_down")
def _omega_down(n):
    c = n.claims["omega_down"]
    if _survives(c) is None:
        return _omega_change(c), "open", _UNMEASURED
    ok = c["new_border_cm"] > c["single_rate_border_cm"]["from"] and not _survives(c)
    return _omega_change(c), _verdict(ok), "rule: one kink, outside the old one"


@_on_settled_runs("path_independence")
def _path_independence(n):
    c = n.claims["path_independence"]
    ours = (
        f"final border at {c['rpm_final']:g} rpm: "
        + ", ".join(f"{k} {v:.3f} cm" for k, v in c["border_cm"].items())
        + f"; spread {c['spread_cm']:.3f} cm"
    )
    ok = c["spread_cm"] is not None and c["spread_cm"] <= c["grid_spacing_cm"]
    return ours, _verdict(ok), f"rule: spread ≤ Δr = {c['grid_spacing_cm']:.3f} cm"


@_on_settled_runs("silica_gel_vs_sand")
def _silica_gel(n):
    c = n.claims["silica_gel_vs_sand"]
    (gel, r_gel), (sand, r_sand) = c["r_k_cm"].items()  # the material, then the reference
    thetas = ", ".join(f"{k.replace('-', ' ')} {v:g}°" for k, v in c["theta_f"].items())
    ours = f"{gel.replace('-', ' ')} {r_gel:.3f} cm, {sand} {r_sand:.3f} cm: ratio {c['ratio']:.2f} (θ_f: {thetas})"
    if abs(c["ratio"] - c["paper_ratio"]) <= 0.05:
        return ours, "agrees", f"rule: within 0.05 of the paper's {c['paper_ratio']:g}"
    return ours, "finding", "in the model only θ_f differs, and a smaller θ_f gives a larger unstable region"


@_on_settled_runs("container_independence")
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
    ok = c["spread_cm"] is not None and c["spread_cm"] <= c["grid_spacing_cm"] and small["kink_outside_container"]
    return ours, _verdict(ok), "rule: spread ≤ Δr, and no radius in the container too small for the kink"


def _jump(c):
    before, after = c["border_before_cm"], c["border_after_cm"]
    return (
        f"border {before:.3f} cm at {c['alpha_from']:g}°, then {after:.3f} cm at {c['alpha_to']:g}° "
        f"(the {c['alpha_to']:g}° run alone: {c['single_tilt_border_cm']:.3f} cm); " + _fate(c, "border")
    )


def _smaller_and_old_kept(c):
    """The paper's α jump, "a new kink with smaller radius, leaving the old one stable", as a verdict: open where
    the new kink is the smaller but the grid cannot tell the old one's fate."""
    if not c["border_after_cm"] < c["border_before_cm"]:
        return "finding"
    return "open" if _survives(c) is None else _verdict(_survives(c))


@_on_settled_runs("alpha_jump")
def _alpha_jump(n):
    c = n.claims["alpha_jump"]
    verdict = _smaller_and_old_kept(c)
    if verdict == "agrees":
        return _jump(c), verdict, "the new kink is the smaller, the old one kept"
    if verdict == "open":
        return _jump(c), verdict, _UNMEASURED
    return _jump(c), verdict, "rule: a smaller new kink and the old one kept; the model's R_k grows from 40° to 65°"


@_on_settled_runs("alpha_jump_down")
def _alpha_jump_down(n):
    c = n.claims["alpha_jump_down"]
    verdict = _smaller_and_old_kept(c)
    why = _UNMEASURED if verdict == "open" else "rule: a smaller new kink, and a kink kept at the old border"
    return _jump(c), verdict, why


@_on_settled_runs("silica_gel_vs_sand")
def _photo(n):
    c = n.claims["silica_gel_vs_sand"]
    r_k = c["r_k_cm"]["sand"]
    tol = PAPER_RADIUS_ERROR_CM + n.claims["dr_cm"]
    ours = f"r_k = {r_k:.3f} cm in the beaker at {c['rpm']:g} rpm, α = {c['alpha']:g}° ({100 * (r_k / 2.0 - 1):+.0f} %)"
    return ours, _verdict(abs(r_k - 2.0) <= tol), f"rule: within 2.0 ± {tol:.2f} cm"


def _settled(c):
    """How long a 2D run turned, and whether its kink settled."""
    return f"{c['rotations']} rotations, " + ("steady" if c["steady"] else "not steady")


def _judge_circle(c, dR, what=""):
    """A fitted kink circle judged: one when centred within a cell of the axis, its points within a cell of it."""
    ours = (
        f"{what}R_k = {c['R_k']:.3f}, centred {c['centre_cells']:.1f} cells from the axis, residual "
        f"{100 * c['residual']:.1f} % of R_k ({_settled(c)})"
    )
    ok = c["centre_cells"] < 1.0 and c["residual"] * c["R_k"] <= dR
    return ours, _verdict(ok), "rule: centre and rms residual within one cell"


def _circle(n):
    s = n.figure("figure1")
    c = {
        "R_k": s["R_k"],
        "centre_cells": math.hypot(*s["kink_centre"]) / s["dR"],
        "residual": s["kink_residual"],
        "rotations": s["rotations"],
        "steady": s["steady"],
    }
    return _judge_circle(c, s["dR"])


#: Claim 20's rule: the swirl's rms rate inside the kink at least this many times that outside it.
WHIRLPOOL_CONTRAST = 10.0


def _paths_setting(s):
    return f"tracers over {s['rotations']} rotation(s) at α = {s['alpha']:g}°, {s['rpm']:g} rpm"


def _whirlpool(n):
    s = n.figure("surface_paths")
    rms, mean, inside = s["swirl_rms_rad_s"], s["swirl_rad_s"], s["bands"]["inside"]
    if rms["inside"] is None or rms["outside"] is None or not inside["grains"]:
        return f"{_paths_setting(s)}: no tracer inside a kink", "open", "the run has no kink with rings inside it"
    ours = (
        f"{_paths_setting(s)}: swirl {rms['inside']:.3g} rad/s rms inside the kink (mean {mean['inside']:+.3g}, "
        f"+ with the spin), {rms['outside']:.2g} outside; {100 * inside['moving_share']:.0f} % of the "
        f"{inside['grains']} tracers inside travel over a cell"
    )
    ok = rms["inside"] > WHIRLPOOL_CONTRAST * rms["outside"] and inside["moving_share"] > 0.5
    why = (
        f"rule: inside, the rms swirl over {WHIRLPOOL_CONTRAST:g}× that outside and most tracers travelling over a "
        f"cell ({10 * s['dr_cm']:g} mm) in a rotation, on a flowing layer {s['layer_mm']:.1f} mm thick (an "
        "assumption: the rates scale as 1/layer, their contrast does not)"
    )
    return ours, _verdict(ok), why


def _half_disc(n):
    shapes = n.claims["surface_shapes"]
    return _judge_circle(shapes["half_disc"], shapes["dR"], "a fluid half disc on that wall: ")


def _off_centre(n):
    shapes = n.claims["surface_shapes"]
    c = shapes["off_centre"]
    where = f"disk of radius {c['radius']:g} turned about ({c['axis'][0]:g}, {c['axis'][1]:g}) from its centre: "
    return _judge_circle(c, shapes["dR"], where)


def _shape_free(n):
    c = n.claims["surface_shapes"]
    turned = c["rotations_by_container"]
    ours = (
        ", ".join(f"{k}: {v:.3f} ({turned[k]} rotations)" for k, v in c["R_k_by_container"].items())
        + f"; spread {c['spread_cells']:.1f} cells"
    )
    unsettled = [k for k, steady in c["steady_by_container"].items() if not steady]
    if unsettled:
        return ours, "open", f"not settled when the run ended: {', '.join(unsettled)}"
    return ours, _verdict(c["spread_cells"] <= 1.0), "rule: within one cell, every run steady"


def _symmetric_when_spun_first(n):
    f5 = n.figure("figure5")
    b, a, step = f5["solid_asymmetry"]["spin-then-tilt"], f5["solid_asymmetry"]["tilt"], f5["height_step"]
    relief = f5["solid_relief"]
    ours = (
        f"solid region, max |h(R) − h(−R)|: {b:.3g} spun first (its relief {relief['spin-then-tilt']:.3g}), "
        f"{a:.3g} tilted first (relief {relief['tilt']:.3g}); a site's step {step:.3g}"
    )
    return ours, _verdict(b <= step), "rule: spun first, symmetric to within one site's height step"


def _solid_asymmetric(n):
    f5 = n.figure("figure5")
    a, differ, step = f5["solid_asymmetry"]["tilt"], f5["solid_profiles_differ"], f5["height_step"]
    ours = (
        f"tilted first, the solid region's max |h(R) − h(−R)| = {a:.3g}; the two preparations' differ by {differ:.3g}"
    )
    return ours, _verdict(a > step and differ > step), "rule: both beyond one site's height step"


def _inner_asymmetric(n):
    f5 = n.figure("figure5")
    inner, step = f5["inner_asymmetry"], f5["height_step"]
    ours = "inside the kink, max |h(R) − h(−R)|: " + ", ".join(f"{v:.3g} ({k})" for k, v in inner.items())
    return ours, _verdict(min(inner.values()) > step), "rule: beyond one site's height step in both preparations"


def _low_tilt(n):
    c = n.claims["low_tilt"]
    moved = max(c["height_range"].values())
    kinks = sum(c["borders"].values())
    ours = (
        f"at {c['alpha']:g}°: heights move by at most {moved:.2g} over the last rotation, {kinks} live borders; "
        f"the two preparations' profiles differ by {c['profiles_differ']:.3g}"
    )
    ok = moved <= c["static_tol"] and c["profiles_differ"] > c["height_step"] and kinks == 0
    return (
        ours,
        _verdict(ok),
        "rule: static to the automaton's tolerance, no kink, profiles apart by over a site's step",
    )


def _free_flight(n):
    why = "no inertia in the automaton (the paper's second assumption); the particle bucket has it: docs/validation.md"
    return "not in the automaton", "open", why


def _circular_paths(n):
    s = n.figure("surface_paths")
    just = s["bands"]["just inside"]
    if not just["grains"]:
        return f"{_paths_setting(s)}: no tracer just inside a kink", "open", "the run has no kink"
    drift = just["drift_d_per_rotation"]
    ours = (
        f"{_paths_setting(s)}: the {just['grains']} tracers within 2 cells inside the kink drift "
        f"{drift:.2g} cells a rotation round the bucket (median), their radius spans {just['radial_span_d']:.2g} cells"
    )
    why = (
        f"rule: a drift under one cell a rotation, on the assumed flowing layer of {s['layer_mm']:.1f} mm (drifts "
        "grow about as 1/layer: docs/model.md, Tracers); the particle bucket's grains: docs/validation.md"
    )
    return ours, _verdict(drift < 1.0), why


def _sugar(n):
    return "not measured", "open", "the paper gives no angle of friction for sugar: the model needs one"


def _figure3_values(n):
    why = "the measured R_k are in the paper's Figure 3, which our copy does not have"
    return "not compared", "open", why


#: Where a tolerance comes from, as the rows name it.
_GRID = "the grid spacing"
_SITE_STEP = "one site's height step ΔR·tan θ_f"
_BORDERS = "each border placed to a grid spacing (2Δr)"
_EXACT = "none: it holds exactly"

#: Every claim, in the order of docs/reproduction.md: claims 1–22 as numbered before, then the ones added.
CLAIMS = (
    Claim(
        1,
        "R_c from Eq. 7 for sand",
        "(Fig. 3 line)",
        _rc_from_eq7,
        "figure3",
        "sandspin critical-radius --alpha 45 --json",
        _EXACT,
    ),
    Claim(
        2,
        "“If α ≤ θ_f, the steady state surface is stable for all R”",
        "no kink for α ≤ θ_f",
        _stable_below_threshold,
        "figure3",
        "sandspin figure 3 --out DIR",
        _EXACT,
        shifts=True,
    ),
    Claim(
        3,
        "“circular kinks form … when the axis of rotation is tilted more than the angle of internal friction”",
        "threshold at α = θ_f",
        _threshold,
        "figure3",
        "sandspin figure 3 --out DIR",
        "Figure 3's step in α (1°)",
        shifts=True,
    ),
    Claim(
        4,
        "“the measured R_k is larger than R_c”",
        "R_k > R_c",
        _beyond_critical,
        "figure3",
        "sandspin figure 3 --out DIR",
        _GRID + " ΔR",
        shifts=True,
    ),
    Claim(
        5,
        "Fig. 5: “There is a discontinuity in the slope at the border of the two regions (|R| ≃ 1.2)”",
        "1.2",
        _figure5_border,
        "figure5",
        "sandspin figure 5 --out DIR",
        "the paper's value to its last digit (± 0.05) and the grid spacing ΔR",
        shifts=True,
    ),
    Claim(
        6,
        "“Different initial preparations give different surface profiles, which however result in the same "
        "radii of kinks”",
        "same R_k",
        _preparations,
        "figure5",
        "sandspin figure 5 --out DIR",
        _GRID + " ΔR; " + _SITE_STEP,
        shifts=True,
    ),
    Claim(
        7,
        "“the region with large |R| is solid-like; the profile does not change with time. On the other hand, the "
        "inner region is fluid-like”",
        "—",
        _solid_and_fluid,
        "figure5",
        "sandspin run --alpha 45 --json",
        "the kink's own definition (kinks.py)",
    ),
    Claim(
        8,
        "“As α increases, the R_k tends to increase” (measured for 35° ≤ α ≤ 70°)",
        "increasing over 35–70°",
        _rises_with_alpha,
        "figure3",
        "sandspin figure 3 --out DIR",
        "the paper's range of α; " + _GRID + " ΔR",
        shifts=True,
    ),
    Claim(
        9,
        "“R_c^φ … is always larger than R_c, and their difference increases … the difference is small and the "
        "angular instability is expected to have little effect on the formation of kinks”",
        "little effect",
        _azimuthal,
        "figure1",
        "sandspin critical-radius --alpha 60 --json",
        "θ_f ± 1° (half the change of the closed-form R_k over it) and the whole surface's grid spacing",
    ),
    Claim(
        10,
        "“a dimensionless radius R_k = r_k ω²/g, which is roughly constant”",
        "R_k constant",
        _scale_free,
        "figure2",
        "sandspin figure 2 --out DIR",
        _EXACT,
        BOTH,
    ),
    Claim(
        11,
        "Fig. 2: r_k ∝ ω^(−2+x), −0.2 ≤ x ≤ 0.1, at α = 45° and 60°",
        "−0.2 ≤ x ≤ 0.1",
        _exponent,
        "figure2",
        "sandspin figure 2 --out DIR",
        _EXACT,
        BOTH,
    ),
    Claim(
        12,
        "ω raised: “a new kink appears inside the previous one. The previous kink … can be frozen in the "
        "solid-like outer region”",
        "two concentric kinks",
        _omega_up,
        "hysteresis_omega-up",
        "sandspin hysteresis --protocol omega-up --out DIR",
        _BORDERS,
        models=BOTH,
        shifts=True,
    ),
    Claim(
        13,
        "ω lowered: “a new kink appears outside the previous one and the previous kinks are always washed out”",
        "one kink, outside",
        _omega_down,
        "hysteresis_omega-down",
        "sandspin hysteresis --protocol omega-down --out DIR",
        _BORDERS,
        models=BOTH,
        shifts=True,
    ),
    Claim(
        14,
        "“the radius of kinks is determined only by ω and does not depend on the past history”",
        "path independent",
        _path_independence,
        "hysteresis_omega-random",
        "sandspin hysteresis --protocol omega-random --out DIR",
        _GRID + " Δr",
        models=BOTH,
        shifts=True,
    ),
    Claim(
        15,
        "silica gel (θ_f = 30°): “the R_k's are smaller by about 20 % than with the sand”",
        "ratio ≈ 0.8",
        _silica_gel,
        None,
        "sandspin reproduce --out DIR (claims.json)",
        "the paper's “about 20 %” to its last digit (± 0.05); both θ_f ± 1° in the θ_f column",
        models=BOTH,
        shifts=True,
    ),
    Claim(
        16,
        "“If the width of a container is larger than the diameter of a kink, the radius of the kink does not "
        "depend on the size … of the container”",
        "independent",
        _containers,
        None,
        "sandspin reproduce --out DIR (claims.json)",
        _GRID + " Δr",
        models=BOTH,
        shifts=True,
    ),
    Claim(
        17,
        "the α jump: from a kink at 40°, “suddenly increase α to 65°. There indeed appears a new kink with "
        "smaller radius, leaving the old one stable”",
        "new kink smaller",
        _alpha_jump,
        "hysteresis_alpha-jump",
        "sandspin hysteresis --protocol alpha-jump --out DIR",
        _BORDERS,
        models=BOTH,
        shifts=True,
    ),
    Claim(
        18,
        "Fig. 1(b): a kink “of radius 2.0 cm” at 230 rpm, α = 45°",
        "r_k = 2.0 cm",
        _photo,
        "figure1",
        "sandspin run --model 2d --rpm 230 --alpha 45 --json",
        "the paper's ± 1 mm and the grid spacing Δr",
        models=BOTH,
        shifts=True,
    ),
    Claim(
        19,
        "Fig. 1(b): the kink is a circle centred on the axis",
        "a circle",
        _circle,
        "figure1",
        "sandspin run2d --out DIR",
        _GRID,
        SURFACE,
    ),
    Claim(
        20,
        "“Inside the kink, most of the grains on the surface avalanche during the rotation and we can see a complex "
        "motion like a whirlpool”",
        "—",
        _whirlpool,
        "surface_paths",
        "sandspin paths --out DIR",
        "a grid cell (a tracer travelling over it moves); the swirl outside (the contrast)",
        SURFACE,
    ),
    Claim(
        21,
        "“When we rotate a rectangular box around an axis which is fixed on one of the side-walls, there appears a "
        "semicircular kink”",
        "a half disc",
        _half_disc,
        None,
        "sandspin run2d --box 3.5 7 --axis -1.75 0 --out DIR",
        _GRID,
        SURFACE,
    ),
    Claim(
        22,
        "“the radius of the kink does not depend on the size or shape of the container”",
        "independent",
        _shape_free,
        None,
        "sandspin run2d --R-max R --out DIR",
        _GRID + "; each run settled",
        SURFACE,
    ),
    Claim(
        23,
        "the α jump read the way the rest of the paper allows (R_k rises with α): a jump down, 65° → 40°, “a new "
        "kink with smaller radius, leaving the old one stable”",
        "new kink smaller, old kept",
        _alpha_jump_down,
        None,
        "sandspin hysteresis --protocol alpha-jump --alpha-from 65 --alpha-to 40 --out DIR",
        _BORDERS,
        models=BOTH,
        shifts=True,
    ),
    Claim(
        24,
        "“when we first rotate the bucket vertically with an initially conical surface and then tilt slowly, the "
        "surface shape remains nearly symmetric”",
        "nearly symmetric",
        _symmetric_when_spun_first,
        "figure5",
        "sandspin figure 5 --out DIR",
        _SITE_STEP,
        shifts=True,
    ),
    Claim(
        25,
        "“The surface shape of the solid-like region is in general asymmetric and depends on the initial surface”",
        "asymmetric, history-dependent",
        _solid_asymmetric,
        "figure5",
        "sandspin figure 5 --out DIR",
        _SITE_STEP,
        shifts=True,
    ),
    Claim(
        26,
        "“The surface shape of the inner region is asymmetric about the rotation axis”",
        "asymmetric",
        _inner_asymmetric,
        "figure5",
        "sandspin figure 5 --out DIR",
        _SITE_STEP,
        shifts=True,
    ),
    Claim(
        27,
        "“When α ≤ 30°, there forms a paraboloid-like granular surface whose shape depends on the initial condition "
        "but does not change with time”",
        "static, history-dependent",
        _low_tilt,
        None,
        "sandspin run --alpha 30 --init spin-then-tilt --json",
        "the automaton's tolerance slope_tol·ΔR; " + _SITE_STEP,
        shifts=True,
    ),
    Claim(
        28,
        "“For α > 70°, a new type of instability appears; some sand grains are separated from the surface and fall "
        "freely during the rotation”",
        "free flight above 70°",
        _free_flight,
        None,
        "sandspin dem run --alpha 75 --out DIR",
        "—",
    ),
    Claim(
        29,
        "“grains just inside the kink show nearly circular trajectories without relative movement in the "
        "azimuthal direction”",
        "circular paths",
        _circular_paths,
        "surface_paths",
        "sandspin paths --out DIR",
        "a grid cell per rotation",
        SURFACE,
    ),
    Claim(
        30,
        "“it is not necessary for the rotational axis to coincide with the axis of symmetry of a container”",
        "a kink about the axis",
        _off_centre,
        None,
        "sandspin run2d --R-max 4 --axis 1.5 0 --out DIR",
        _GRID,
        SURFACE,
    ),
    Claim(
        31,
        "“We try sugar powder … and observe kinks too”",
        "kinks",
        _sugar,
        None,
        "sandspin run --material sugar --theta-f THETA --json",
        "—",
    ),
    Claim(
        32,
        "“The critical radii calculated by Eq. (7) … increase with the inclination angle and do not depend on the "
        "angular velocity”",
        "R_c rises, ω-free",
        _critical_rises,
        None,
        "sandspin critical-radius --alpha 60 --json",
        _EXACT,
    ),
    Claim(
        33,
        "“not only the qualitative features … but also their numerical values are in good agreement with the "
        "measured ones” (Fig. 3)",
        "R_k as measured",
        _figure3_values,
        "figure3",
        "sandspin figure 3 --out DIR",
        "—",
    ),
)


def theta_range(claim, numbers, verdict):
    """The verdict of ``claim`` again at each θ_f shift ``numbers`` measured: ``"holds at 33° and 35°"`` where it
    is the same at both, else each shift's verdict; ``""`` where the row is not judged again."""
    if not claim.shifts or verdict not in COUNTED or not numbers.shifts():
        return ""
    at = {}
    for key in numbers.shifts():
        shifted = numbers.shifted(key)
        at[f"{shifted.theta_f:g}°"] = claim.judge(shifted)[1]
    if set(at.values()) == {verdict}:
        return "holds at " + " and ".join(at)
    return "; ".join(f"{v} at {k}" for k, v in at.items())


def judged(claim, numbers):
    """``claim`` judged by one model's ``numbers``, as a :class:`Judged`."""
    ours, verdict, why = claim.judge(numbers)
    return Judged(ours, verdict, why, theta_range(claim, numbers, verdict))


def row(claim, numbers):
    """The :class:`Row` of ``claim``: judged by each model that measures it, from ``numbers`` (:class:`Numbers`)."""
    diameter = judged(claim, numbers) if "diameter" in claim.models else None
    surface = None
    if "surface" in claim.models:
        surface = judged(claim, numbers.on_surface() if "diameter" in claim.models else numbers)
    return Row(
        claim.number,
        claim.paper_says,
        claim.paper_value,
        diameter,
        surface,
        claim.tolerance,
        claim.figure,
        claim.command,
    )


def rows(numbers):
    """The claim table of ``numbers`` (:class:`Numbers`): one :class:`Row` per claim."""
    return [row(claim, numbers) for claim in CLAIMS]


def counts(table):
    """How many judgements of each verdict each model gives in ``table`` (:func:`rows`)."""
    out = {}
    for model in BOTH:
        verdicts = [getattr(r, model).verdict for r in table if getattr(r, model) is not None]
        out[model] = {v: verdicts.count(v) for v in VERDICTS}
    return out
