"""Eqs. 1–7 and the azimuthal condition against brute force built from the forces."""

import math

import numpy as np
import pytest

from reference import stability as brute
from sandspin import theory

ALPHAS = np.arange(35.0, 90.0, 1.0)


def test_critical_radius_paper_value():
    assert round(float(theory.critical_radius(45, 34)), 4) == 0.6356


@pytest.mark.parametrize("alpha", ALPHAS)
def test_critical_radius_matches_brute_force_over_phase(alpha):
    assert abs(brute.brute_critical_radius(alpha, 34.0) - float(theory.critical_radius(alpha, 34.0))) < 1e-6


@pytest.mark.parametrize("alpha,theta_f", [(20, 10), (50, 45), (80, 60), (89, 1)])
def test_critical_radius_other_frictions(alpha, theta_f):
    assert abs(brute.brute_critical_radius(alpha, theta_f) - float(theory.critical_radius(alpha, theta_f))) < 1e-6


@pytest.mark.parametrize("alpha", [35.0, 45.0, 60.0, 75.0, 89.0])
def test_azimuthal_critical_radius_matches_brute_force(alpha):
    exact = float(theory.azimuthal_critical_radius(alpha, 34.0))
    assert abs(brute.brute_azimuthal_critical_radius(alpha, 34.0) - exact) < 1e-6


def test_azimuthal_radius_exceeds_radial_and_gap_grows_with_alpha():
    alphas = np.linspace(34.01, 89.99, 400)
    radial = theory.critical_radius(alphas, 34.0)
    azimuthal = theory.azimuthal_critical_radius(alphas, 34.0)
    assert np.all(azimuthal > radial)
    assert np.all(np.diff(azimuthal - radial) > 0)


@pytest.mark.parametrize("theta_f", [20.0, 34.0, 50.0])
def test_both_thresholds_sit_at_theta_f(theta_f):
    below = np.linspace(0.0, theta_f, 50)
    assert np.all(theory.critical_radius(below, theta_f) == 0.0)
    assert np.all(theory.azimuthal_critical_radius(below, theta_f) == 0.0)
    just_above = theta_f + 1e-3
    assert 0 < theory.critical_radius(just_above, theta_f) < 0.05
    assert 0 < theory.azimuthal_critical_radius(just_above, theta_f) < 0.05
    assert brute.brute_critical_radius(theta_f - 0.01, theta_f) == 0.0
    assert brute.brute_azimuthal_critical_radius(theta_f - 0.01, theta_f) == 0.0


def test_n_h_matches_the_forces_and_eq6():
    rng = np.random.default_rng(1)
    for R, phi, alpha in rng.uniform([0, 0, 0], [3, 360, 89], size=(50, 3)):
        n = theory.n_h(R, phi, alpha)
        ref = brute.effective_up(R, math.radians(phi), math.radians(alpha))
        np.testing.assert_allclose(n, ref, atol=1e-14)
        cos_beta = ref[2] / np.linalg.norm(ref)
        assert abs(theory.beta_eq6(R, phi, alpha) - math.degrees(math.acos(cos_beta))) < 1e-9
        assert (
            abs(
                theory.beta_radial(R, phi, alpha)
                - math.degrees(brute.radial_angle(R, math.radians(phi), math.radians(alpha)))
            )
            < 1e-9
        )


def test_phase_90_is_the_highest_position():
    heights = [brute.height_of_point(1.0, math.radians(p), math.radians(40)) for p in range(0, 360, 5)]
    assert int(np.argmax(heights)) * 5 == 90


def test_beta_choices_agree_at_the_extreme_phases_only():
    R = np.linspace(0, 3, 31)
    for phi in (90.0, 270.0):
        np.testing.assert_allclose(theory.beta_signed(R, phi, 45, "eq6"), theory.beta_signed(R, phi, 45), atol=1e-12)
    assert np.all(np.abs(theory.beta_signed(R, 0.0, 45, "eq6")) > np.abs(theory.beta_signed(R, 0.0, 45)))


def test_band_is_beta_plus_minus_theta_f():
    lo, hi = theory.stability_band(0.5, 30.0, 45.0, 34.0)
    b = theory.beta_radial(0.5, 30.0, 45.0)
    assert abs(hi - lo - 68.0) < 1e-12 and abs((hi + lo) / 2 - b) < 1e-12
    lo, hi = theory.stability_band(3.0, 270.0, 45.0, 34.0)
    assert hi == 90.0


@pytest.mark.parametrize("beta", theory.BETA_CHOICES)
@pytest.mark.parametrize("R", [0.0, 0.3, 0.7, 1.5])
def test_band_spread_matches_phase_sampling(beta, R):
    phases = np.linspace(0, 360, 200001)
    b = theory.beta_signed(R, phases, 45.0, beta)
    # the eq6 minimum is a limit at a jump, approached like a square root: sampling converges slowly
    tol = 1e-3 if beta == "radial" else 5e-3
    assert abs(float(theory.band_spread(R, 45.0, beta)) - (b.max() - b.min())) < tol


def test_band_critical_radius():
    assert abs(theory.band_critical_radius(45, 34) - float(theory.critical_radius(45, 34))) < 1e-9
    eq6 = theory.band_critical_radius(45, 34, "eq6")
    assert float(theory.critical_radius(45, 34)) < eq6 < math.sin(math.radians(45))
    assert theory.band_critical_radius(31, 34, "eq6") > 0  # Eq. 6 as printed moves the threshold below theta_f
    assert theory.band_critical_radius(31, 34) == 0


def test_bad_beta_choice():
    with pytest.raises(ValueError, match="beta = 'x'"):
        theory.beta_signed(1, 2, 3, "x")
