"""The paper's claims that the automaton must show, with the paper's defaults (the table's rules are
:mod:`sandspin.verdicts`; these hold the automaton to them on every change)."""

import math

import numpy as np
import pytest

from reference import automaton1d as ref
from sandspin import kinks, run


@pytest.fixture(scope="module")
def runs_at_45():
    return {init: run(alpha=45.0, init=init) for init in ("tilt", "spin-then-tilt")}


@pytest.mark.parametrize("alpha", [0.0, 10.0, 20.0, 25.0, 30.0, 31.0, 32.0, 33.0, 34.0])
def test_no_kink_up_to_the_threshold_and_surface_ends_static(alpha):
    """The paper: kinks form only once α exceeds θ_f (34°); at and below it the surface comes to rest."""
    ds = run(alpha=alpha)
    assert float(ds.R_k) == 0.0
    assert not ds.fluid.any()
    assert float(ds.height_range.max()) == 0.0  # the last rotation moved nothing at all


@pytest.mark.parametrize("alpha", np.arange(35.0, 90.0, 1.0))
def test_kink_beyond_critical_radius(alpha):
    """Just past the threshold (35°) and up to 89°: a kink outside R_c, and a steady one."""
    ds = run(alpha=alpha)
    assert float(ds.R_k) > float(ds.R_c) > 0
    assert bool(ds.attrs["steady"])


def _reference_kink(alpha, dR, R_max, dphi_deg, rotations):
    """R_k of the slow pure-Python automaton (trig band, no shortcuts), from its last rotation."""
    n = round(R_max / dR)
    R = np.arange(-n, n + 1) * dR
    h = list(4.0 - math.tan(math.radians(alpha)) * R)  # the level start at phase 90°
    steps = round(360 / dphi_deg)
    phases = np.radians(90.0 + dphi_deg * np.arange(0, rotations * steps + 1))
    a = math.radians(alpha)
    record = ref.run(h, n, dR, phases, [a] * phases.size, math.radians(34.0))
    return float(np.mean(kinks.border_radii(R, kinks.fluid_map(np.array(record[-steps:])))))


def test_kink_radius_at_45_is_the_slow_references_within_a_grid_spacing(runs_at_45):
    """The paper's defaults (ΔR = 0.01) against the plain reference on a grid five times coarser (ΔR = 0.05,
    δφ = 3°): R_k is converged in ΔR and δφ to 0.008 (docs/model.md), so one coarse spacing bounds the gap."""
    slow = _reference_kink(45.0, 0.05, 2.0, 3.0, 12)
    assert slow > 0.6356  # outside R_c: the reference kinks too
    assert float(runs_at_45["tilt"].R_k) == pytest.approx(slow, abs=0.05)


def test_preparations_same_kink_different_solid_profiles(runs_at_45):
    a, b = runs_at_45["tilt"], runs_at_45["spin-then-tilt"]
    assert abs(float(a.R_k) - float(b.R_k)) <= 0.05
    solid = ~(a.fluid | b.fluid).values
    gap = np.abs((a.h.isel(step=-1) - a.h.isel(step=-1).mean()) - (b.h.isel(step=-1) - b.h.isel(step=-1).mean()))
    assert float(gap.values[solid].max()) > 0.5


@pytest.mark.parametrize("init", ["tilt", "spin-then-tilt"])
def test_border_and_slope_break_agree_at_45(runs_at_45, init):
    ds = runs_at_45[init]
    dR = ds.attrs["dR"]
    assert abs(float(ds.R_k_left) - float(ds.break_R_left)) <= 2 * dR
    assert abs(float(ds.R_k_right) - float(ds.break_R_right)) <= 2 * dR
