"""The 1D kernel (``sandspin.models.diameter._kernel``) against the slow reference, mass conservation and
stability after relaxation."""

import math

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reference import automaton1d as ref
from sandspin import run, theory
from sandspin.models.diameter import _kernel as _kernel1d
from sandspin.models.diameter import advance, bond_radii, initial_profile, site_radii
from sandspin.params import ExperimentParams, RunParams
from sandspin.protocols import omega_squared_over_g


def _tol(p):
    return p.slope_tol * p.spacing


@pytest.mark.parametrize("angles", [(34.0, 34.0), (40.0, 32.0)])
@pytest.mark.parametrize("beta", ["radial", "eq6"])
@pytest.mark.parametrize("backward", ["front", "next-but-one"])
@pytest.mark.parametrize("alpha", [20.0, 45.0, 70.0])
def test_kernel_matches_reference_trajectory(alpha, beta, backward, angles):
    """120 steps from a rough surface, both sides computing the band by the addition theorem; with one angle
    (34°) and with two (topple past 40°, stop at 32°)."""
    start, stop = angles
    p = RunParams(alpha=alpha, R_max=1.5, dR=0.1, beta=beta, backward=backward, theta_start=start, theta_stop=stop)
    rng = np.random.default_rng(7)
    h0 = initial_profile(p) + rng.normal(0, 0.3, p.n_sites)
    phases = np.radians(90.0 + 7.3 * np.arange(120))
    alphas = np.full(phases.size, math.radians(alpha))
    fast = advance(h0.copy(), p, phases, alphas)
    slow = ref.run(
        list(h0),
        p.n,
        p.dR,
        phases,
        alphas,
        math.radians(start),
        beta,
        backward,
        _tol(p),
        band=ref.band_by_addition,
        theta_stop=math.radians(stop),
    )
    np.testing.assert_allclose(fast, np.array(slow), rtol=0, atol=1e-12)


@pytest.mark.parametrize("beta", ["radial", "eq6"])
@pytest.mark.parametrize("backward", ["front", "next-but-one"])
@pytest.mark.parametrize("alpha", [20.0, 45.0, 70.0])
def test_kernel_matches_reference_step_by_step(alpha, beta, backward):
    """Each step from the same profile, the reference computing the band with trig calls.

    ``tan(β + θ_f)`` by trig carries a relative error of ~1e-16/cos²: near a
    vertical bound (always met somewhere on the diameter) that is ~1e-13, and
    a chain of marginal bonds adds such errors up. The addition theorem is the
    better conditioned of the two, so the trig twin is held to 1e-9 per step;
    the trajectory test above holds the rules themselves to 1e-12.
    """
    p = RunParams(alpha=alpha, R_max=1.5, dR=0.1, beta=beta, backward=backward, slope_tol=1e-13)
    rng = np.random.default_rng(11)
    h = initial_profile(p) + rng.normal(0, 0.3, p.n_sites)
    R_bonds = [(k - p.n + 0.5) * p.dR for k in range(2 * p.n)]
    a = math.radians(alpha)
    for phase in np.radians(90.0 + 7.3 * np.arange(60)):
        slow = ref.relax(list(h), R_bonds, p.dR, phase, a, math.radians(p.theta_f), beta, backward, _tol(p))
        advance(h, p, np.array([phase]), np.array([a]), record=False)
        np.testing.assert_allclose(h, slow, rtol=0, atol=1e-9)


def test_run_matches_reference_on_a_full_spin_then_tilt_run():
    """The driver's whole schedule, written out step by step here: upright, a linear tilt, then rotations."""
    p = RunParams(alpha=50, R_max=1.0, dR=0.05, dphi_deg=6.0, init="spin-then-tilt", tilt_rotations=2)
    ds = run(p)
    spr, a = p.steps_per_rotation, math.radians(50)
    after = ds.attrs["total_rotations"] - 1 - p.tilt_rotations
    ramp = [math.radians(50 * (k / (2 * spr))) for k in range(1, 2 * spr + 1)]  # degrees first, as the schedule
    alphas = [0.0] * (1 + spr) + ramp + [a] * (after * spr)
    phases = [math.radians(90) + 2 * math.pi / spr * k for k in range(len(alphas))]
    cone = -math.tan(math.radians(p.theta_f)) * np.abs(site_radii(p))
    h0 = p.fill + cone - cone.mean()
    slow = ref.run(list(h0), p.n, p.dR, phases, alphas, math.radians(p.theta_f), tol=_tol(p), band=ref.band_by_addition)
    np.testing.assert_allclose(ds.h.values[-1], slow[-1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(ds.h_initial.values, h0, rtol=0, atol=1e-15)


def test_physical_run_matches_reference_with_omega_changing_every_step():
    """Metres and a rate that changes at every step: the band follows R = r ω²/g of the current ω."""
    e = ExperimentParams(radius_cm=2.0, dr_mm=1.0, dphi_deg=9.0)
    rng = np.random.default_rng(3)
    h0 = 0.05 + rng.normal(0, 2e-3, e.n_sites)
    phases = np.radians(90.0 + 9.0 * np.arange(200))
    alphas = np.full(phases.size, math.radians(45.0))
    w2gs = omega_squared_over_g(np.linspace(150, 300, phases.size), e.g)
    fast = advance(h0.copy(), e, phases, alphas, w2gs)
    slow = ref.run(
        list(h0), e.n, e.spacing, phases, alphas, math.radians(34.0), tol=_tol(e), band=ref.band_by_addition, w2gs=w2gs
    )
    np.testing.assert_allclose(fast, np.array(slow), rtol=0, atol=1e-12)
    assert np.ptp(fast[-1] - fast[0]) > 1e-3  # the surface did move


@pytest.mark.parametrize("beta", ["radial", "eq6"])
def test_band_without_trig_matches_theory(beta):
    p = RunParams()
    Rb = bond_radii(p)
    lo, hi = np.empty(Rb.size), np.empty(Rb.size)
    for phase in (0.0, 33.0, 90.0, 200.0, 270.0):
        _kernel1d.band_steps(
            Rb,
            1.0,
            p.dR,
            math.radians(phase),
            math.sin(math.radians(50)),
            math.cos(math.radians(50)),
            math.tan(math.radians(34)),
            _kernel1d.BETA_CODES[beta],
            lo,
            hi,
        )
        a_lo, a_hi = theory.stability_band(Rb, phase, 50.0, 34.0, beta)
        expect_lo = np.where(a_lo <= -90, -np.inf, np.tan(np.radians(a_lo)) * p.dR)
        expect_hi = np.where(a_hi >= 90, np.inf, np.tan(np.radians(a_hi)) * p.dR)
        finite = np.isfinite(expect_hi) & (np.abs(expect_hi) < 1e6 * p.dR)
        np.testing.assert_allclose(hi[finite], expect_hi[finite], rtol=1e-9)
        finite = np.isfinite(expect_lo) & (np.abs(expect_lo) < 1e6 * p.dR)
        np.testing.assert_allclose(lo[finite], expect_lo[finite], rtol=1e-9)
        assert np.array_equal(np.isinf(hi), a_hi >= 90.0) and np.array_equal(np.isinf(lo), a_lo <= -90.0)


@pytest.mark.parametrize("init", ["tilt", "spin-then-tilt"])
def test_mass_conserved_over_100_rotations(init):
    p = RunParams(alpha=45, init=init)
    h = initial_profile(p)
    mass0 = h.sum()
    spr = p.steps_per_rotation
    phases = math.radians(90) + 2 * math.pi / spr * np.arange(1, 100 * spr + 1)
    advance(h, p, phases, np.full(phases.size, math.radians(45)), record=False)
    assert abs(h.sum() - mass0) / np.abs(h).sum() < 1e-12
    assert not np.allclose(h, initial_profile(p))  # the surface did move


@settings(max_examples=60, deadline=None)
@given(
    alpha=st.floats(0.0, 89.0),
    theta_f=st.floats(5.0, 80.0),
    phase=st.floats(0.0, 360.0),
    beta=st.sampled_from(["radial", "eq6"]),
    backward=st.sampled_from(["front", "next-but-one"]),
    seed=st.integers(0, 2**32 - 1),
)
def test_every_slope_in_its_band_after_relaxation(alpha, theta_f, phase, beta, backward, seed):
    p = RunParams(alpha=alpha, theta_f=theta_f, R_max=2.0, dR=0.05, beta=beta, backward=backward)
    rng = np.random.default_rng(seed)
    h = initial_profile(p) + rng.normal(0, 1.0, p.n_sites)
    mass0 = h.sum()
    advance(h, p, np.radians([phase]), np.radians([alpha]), record=False)
    lo, hi = theory.stability_band(bond_radii(p), phase, alpha, theta_f, beta)
    slope = np.degrees(np.arctan(np.diff(h) / p.dR))
    tol = 1e-6  # degrees; the kernel's slack is 1e-10 in slope
    assert np.all(slope >= lo - tol) and np.all(slope <= hi + tol)
    assert abs(h.sum() - mass0) <= 1e-12 * np.abs(h).sum()


def test_stable_profile_is_left_alone():
    """The frictionless paraboloid h = R²/2 of an upright bucket is stable: nothing moves, to the bit."""
    p = RunParams(alpha=0.0)
    h = 1.0 + 0.5 * site_radii(p) ** 2
    before = h.copy()
    advance(h, p, np.radians([90.0, 180.0]), np.radians([0.0, 0.0]), record=False)
    np.testing.assert_array_equal(h, before)


@pytest.mark.parametrize("backward", ["front", "next-but-one"])
def test_kernel_skipping_stable_bonds_matches_reference_from_the_steady_state(backward):
    """The paper's grid from its steady state at 45°: the kernel looks only at the bonds that can move.

    The solid region is stable at every phase, so the kernel leaves it alone
    until a neighbour moves; the reference checks every bond at every step.
    Both must give the same profiles (the benchmark case of docs/performance.md).
    """
    p = RunParams(alpha=45.0, backward=backward)
    start = run(p).h.values[-1].copy()
    spr = p.steps_per_rotation
    phases = math.radians(90) + 2 * math.pi / spr * np.arange(1, 301)  # half a rotation
    alphas = np.full(phases.size, math.radians(45))
    counts = np.zeros(5, dtype=np.int64)
    fast = advance(start.copy(), p, phases, alphas, counts=counts)
    slow = ref.run(
        list(start),
        p.n,
        p.dR,
        phases,
        alphas,
        math.radians(34),
        backward=backward,
        tol=_tol(p),
        band=ref.band_by_addition,
    )
    np.testing.assert_allclose(fast, np.array(slow), rtol=0, atol=1e-12)
    bands_per_step = counts[4] / phases.size
    assert bands_per_step < 0.3 * (p.n_sites - 1)  # most of the 800 bonds were never looked at
    assert counts[1] > 0 and counts[2] > 0  # and the fluid region did topple, with backward propagation


def test_the_1d_kernel_has_one_signature_whatever_arrays_advance_is_given():
    """Scalar, per-step or read-only ω²/g and read-only phases: ``advance`` hands the kernel writable copies
    (see ``tests/test_surface2d.py`` for why one signature matters to Numba's cache)."""
    p = RunParams(alpha=45, R_max=0.5, dR=0.1)
    phases = np.radians(90 + 0.6 * np.arange(1, 9))
    alphas = np.full(8, math.radians(45))
    for ph, w2g in ((phases, 1.0), (phases, np.full(8, 2.0)), (np.broadcast_to(phases[:1], (8,)), [1.0] * 8)):
        advance(initial_profile(p), p, ph, alphas, np.broadcast_to(w2g, (8,)) if np.ndim(w2g) else w2g)
    assert len(_kernel1d.advance.signatures) == 1, _kernel1d.advance.signatures


def test_line_band_answers_for_a_diameter_record_and_not_for_a_plain_tuple():
    """The 1D overload of ``line_band`` is chosen by the record's type: the same eight fields in a plain tuple
    have no band (so a 2D segment's record, or any other tuple, can never be taken for a diameter)."""

    @numba.njit
    def second_band(ctx):
        return _kernel1d.line_band(ctx, 1)

    cos_a, tan_f = math.cos(math.radians(50)), math.tan(math.radians(34))
    line = _kernel1d.DiameterLine(np.array([-0.15, -0.05, 0.05]), 1.3, 0.1, 0.4, 0.2, cos_a, tan_f, 1)
    assert second_band(line) == _kernel1d.band_one(-0.05, 1.3, 0.1, 0.4, 0.2, cos_a, tan_f, 1)
    with pytest.raises(numba.core.errors.TypingError):
        second_band(tuple(line))
