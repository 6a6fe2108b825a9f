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


def _kink_radius_by_quadrature(alpha, theta_f):
    """The kink radius from its definition, by quadrature and root finding: the smallest R where the largest
    (over the phase) integral of the band's lower bound from -R to R is 0."""
    from scipy.integrate import quad
    from scipy.optimize import brentq

    a, f = math.radians(alpha), math.radians(theta_f)

    def lower_integral(R, phase):
        angle = lambda r: math.atan2(r - math.sin(a) * math.sin(phase), math.cos(a)) - f  # noqa: E731
        if angle(-R) <= -math.pi / 2:
            return -math.inf  # past the vertical the lower bound is no bound: any rise is allowed
        return quad(lambda r: math.tan(angle(r)), -R, R, epsabs=1e-13, epsrel=1e-13, limit=500)[0]

    # the largest integral is at phase 270° (checked against a scan of phases below)
    top = lambda R: lower_integral(R, math.radians(270.0))  # noqa: E731
    upper = (math.sin(a) * math.sin(f) + math.cos(a) * math.cos(f)) / math.sin(f)  # where the bound reaches -90°
    return brentq(top, 1e-9, upper * (1 - 1e-9), xtol=1e-14), lower_integral


# At phases where the lower bound nears -90° inside the segment the integral is large and negative, and quad warns
# that it cannot reach 1e-13 there; the check needs only its sign.
@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
@pytest.mark.parametrize("alpha, theta_f", [(35, 34), (45, 34), (60, 34), (85, 34), (30, 20), (70, 40), (80, 25)])
def test_the_kink_law_solves_its_definition(alpha, theta_f):
    want, lower_integral = _kink_radius_by_quadrature(alpha, theta_f)
    assert float(theory.kink_radius(alpha, theta_f)) == pytest.approx(want, rel=1e-9)
    phases = np.radians(np.arange(0.0, 360.0, 5.0))
    assert max(lower_integral(want, p) for p in phases) <= 1e-9  # 270° is the largest


def test_the_kink_law_has_the_papers_threshold_and_its_small_tilt_limit():
    assert theory.kink_radius([10.0, 33.9, 34.0], 34.0).tolist() == [0.0, 0.0, 0.0]
    # just above threshold artanh x = k x gives x ≈ sqrt(3 (k - 1))
    alpha, f = 34.01, math.radians(34.0)
    k = math.cos(f) ** 2 * (1 + math.tan(math.radians(alpha)) * math.tan(f))
    near = math.sqrt(3 * (k - 1)) * math.cos(math.radians(alpha) - f) / math.sin(f)
    assert float(theory.kink_radius(alpha, 34.0)) == pytest.approx(near, rel=1e-3)


@pytest.mark.parametrize("alpha, theta_f", [(40, 34), (45, 34), (60, 34), (80, 34), (45, 25), (60, 40)])
def test_the_kink_law_is_the_automatons_kink_to_a_grid_spacing(alpha, theta_f):
    """The automaton's kink sits on a site of its grid (ΔR = 0.01), the law between them: one spacing apart at most.

    All 296 tilts of θ_f = 20…40° are in docs/data/kink_law.json (``benchmarks/kink_law.py``)."""
    from sandspin import run
    from sandspin.params import RunParams

    p = RunParams(alpha=alpha, theta_f=theta_f)
    assert abs(float(run(p).R_k) - float(theory.kink_radius(alpha, theta_f))) <= p.dR
