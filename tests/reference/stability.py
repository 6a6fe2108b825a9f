"""Brute-force stability thresholds, built from the forces of Eq. 1 by rotation matrices.

Nothing here uses Eqs. 5–7: gravity is rotated into the bucket's frame, the
centrifugal force is added, and the extreme angles over a rotation are found
by sampling the phase densely and polishing each extreme with a bounded
scalar minimiser; the threshold radius is then found by bisection.
"""

import math

import numpy as np
from scipy.optimize import minimize_scalar


def effective_up(R, phase, alpha):
    """``-(g + centrifugal)/g`` in the rotating frame, at radius ``R`` and ``phase``.

    The lab's vertical is ``z``; the bucket axis is tilted by ``alpha`` about
    the lab ``x`` axis, which lifts the bucket's ``y`` axis; the point has
    been turned by ``phase`` from the bucket's ``x`` axis about the bucket
    axis. Components are returned along the point's own radial, azimuthal
    and axial directions.
    """
    tilt = np.array([[1, 0, 0], [0, math.cos(alpha), -math.sin(alpha)], [0, math.sin(alpha), math.cos(alpha)]])
    # tilting about x lifts the bucket's y axis: phase 90° turns the point onto it
    spin = np.array([[math.cos(phase), -math.sin(phase), 0], [math.sin(phase), math.cos(phase), 0], [0, 0, 1]])
    frame = tilt @ spin  # co-rotating (rho, phi, z) of the point -> lab
    gravity_lab = np.array([0.0, 0.0, -1.0])
    gravity = frame.T @ gravity_lab
    centrifugal = np.array([R, 0.0, 0.0])
    return -(gravity + centrifugal)


def height_of_point(R, phase, alpha):
    """Lab height of the point at radius ``R`` and ``phase`` (for checking the phase convention)."""
    tilt = np.array([[1, 0, 0], [0, math.cos(alpha), -math.sin(alpha)], [0, math.sin(alpha), math.cos(alpha)]])
    spin = np.array([[math.cos(phase), -math.sin(phase), 0], [math.sin(phase), math.cos(phase), 0], [0, 0, 1]])
    frame = tilt @ spin
    return float((frame @ np.array([R, 0.0, 0.0]))[2])


def radial_angle(R, phase, alpha):
    """Angle of the frictionless surface along the radius: ``n`` projected on the (rho, z) plane."""
    n = effective_up(R, phase, alpha)
    return math.atan2(-n[0], n[2])


def out_of_radial_plane_angle(R, phase, alpha):
    """Angle between ``n`` and the radial (rho, z) plane."""
    n = effective_up(R, phase, alpha)
    return math.asin(n[1] / np.linalg.norm(n))


def _extreme(f, sign, samples=721):
    phases = np.linspace(0.0, 2 * math.pi, samples)
    values = np.array([sign * f(p) for p in phases])
    i = int(np.argmin(values))
    step = phases[1] - phases[0]
    best = minimize_scalar(
        lambda p: sign * f(p), bounds=(phases[i] - step, phases[i] + step), method="bounded", options={"xatol": 1e-12}
    )
    return sign * min(best.fun, values[i])


def spread(angle, R, alpha):
    """``max - min`` over the phase of ``angle(R, phase, alpha)``."""
    f = lambda p: angle(R, p, alpha)  # noqa: E731
    return _extreme(f, -1) - _extreme(f, +1)


def threshold_radius(unstable, low=0.0, high=4.0, tol=1e-10):
    """Bisection for the radius where ``unstable(R)`` turns false (true at ``low``)."""
    if not unstable(low):
        return 0.0
    while high - low > tol:
        mid = 0.5 * (low + high)
        low, high = (mid, high) if unstable(mid) else (low, mid)
    return 0.5 * (low + high)


def brute_critical_radius(alpha_deg, theta_f_deg):
    a, f = math.radians(alpha_deg), math.radians(theta_f_deg)
    return threshold_radius(lambda R: spread(radial_angle, R, a) > 2 * f)


def brute_azimuthal_critical_radius(alpha_deg, theta_f_deg):
    a, f = math.radians(alpha_deg), math.radians(theta_f_deg)
    return threshold_radius(lambda R: spread(out_of_radial_plane_angle, R, a) > 2 * f)
