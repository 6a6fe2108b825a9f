"""Coulomb stability of the surface in a tilted spinning bucket (Eqs. 1–7).

Pure, vectorised NumPy. Public functions take angles in degrees (``alpha``,
``theta_f``, ``phi``) and dimensionless radii ``R = r ω²/g``; they broadcast
over array arguments. The derivations and sign conventions are in
docs/physics.md.

Examples
--------
>>> round(float(critical_radius(45, 34)), 4)
0.6356
>>> float(critical_radius(30, 34))
0.0
>>> bool(azimuthal_critical_radius(45, 34) > critical_radius(45, 34))
True
"""

import numpy as np

#: The choices of the angle β that the stability band is centred on.
BETA_CHOICES = ("radial", "eq6")


def _rad(deg):
    return np.deg2rad(np.asarray(deg, dtype=float))


def n_h(R, phi, alpha):
    """The frictionless surface normal of Eq. 5 in cylindrical components.

    Parameters
    ----------
    R : array_like
        Dimensionless radius ``r ω²/g`` (≥ 0 for a point at azimuth ``phi``).
    phi : array_like
        Phase ``ωt`` in degrees; 90° puts the point at its highest position.
    alpha : array_like
        Tilt of the rotation axis from the vertical, degrees.

    Returns
    -------
    numpy.ndarray
        Shape ``broadcast(R, phi, alpha).shape + (3,)``: the components
        ``(n_ρ, n_φ, n_z)``.

    Examples
    --------
    >>> n_h(0.0, 90.0, 0.0).round(12).tolist()
    [0.0, 0.0, 1.0]
    """
    R, p, a = np.broadcast_arrays(np.asarray(R, dtype=float), _rad(phi), _rad(alpha))
    return np.stack([np.sin(a) * np.sin(p) - R, np.sin(a) * np.cos(p), np.cos(a)], axis=-1)


def beta_eq6(R, phi, alpha):
    """The angle β(t) between ``n_h`` and the rotation axis, Eq. 6 as printed (degrees, ≥ 0).

    Examples
    --------
    >>> round(float(beta_eq6(0.5, 270.0, 45.0)), 6) == round(float(beta_radial(0.5, 270.0, 45.0)), 6)
    True
    """
    R, p, a = np.broadcast_arrays(np.asarray(R, dtype=float), _rad(phi), _rad(alpha))
    cos_beta = np.cos(a) / np.sqrt(R**2 + 1.0 - 2.0 * R * np.sin(a) * np.sin(p))
    return np.rad2deg(np.arccos(np.clip(cos_beta, -1.0, 1.0)))


def beta_radial(R, phi, alpha):
    """The signed angle of ``n_h`` within the radial plane, degrees.

    This is the angle of the frictionless surface along a radius: a surface
    with radial slope ``tan β`` (height rising outwards) is normal to the
    projection of ``n_h`` on the plane spanned by ``ρ̂`` and ``ẑ``. Negative
    ``R`` is the opposite half of the diameter (azimuth ``phi + 180°``) with
    slopes taken along the diameter, so the same formula serves the whole
    diameter: ``tan β = (R - sin α sin φ)/cos α``.

    Examples
    --------
    >>> round(float(beta_radial(0.0, 0.0, 45.0)), 12)
    0.0
    >>> round(float(beta_radial(1.0, 0.0, 0.0)), 12)
    45.0
    """
    R, p, a = np.broadcast_arrays(np.asarray(R, dtype=float), _rad(phi), _rad(alpha))
    return np.rad2deg(np.arctan2(R - np.sin(a) * np.sin(p), np.cos(a)))


def beta_signed(R, phi, alpha, beta="radial"):
    """β for the stability band: ``"radial"`` (default) or ``"eq6"``.

    ``"eq6"`` is Eq. 6 as printed, given the sign of the radial component of
    the frictionless surface slope, ``R - sin α sin φ``.
    """
    if beta == "radial":
        return beta_radial(R, phi, alpha)
    if beta == "eq6":
        sign = np.where(np.asarray(beta_radial(R, phi, alpha)) < 0.0, -1.0, 1.0)
        return sign * beta_eq6(R, phi, alpha)
    raise ValueError(f"beta = {beta!r} is not allowed: choose one of {', '.join(BETA_CHOICES)}")


def stability_band(R, phi, alpha, theta_f, beta="radial"):
    """The stable surface angles of Eq. 3, ``β - θ_f ≤ θ ≤ β + θ_f`` (degrees).

    The angles are clipped to ±90°: a bound past the vertical is no bound.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The lower and upper stable angle.

    Examples
    --------
    >>> [round(float(x), 9) for x in stability_band(0.0, 0.0, 0.0, 34.0)]
    [-34.0, 34.0]
    """
    b = beta_signed(R, phi, alpha, beta)
    return np.maximum(b - theta_f, -90.0), np.minimum(b + theta_f, 90.0)


def critical_radius(alpha, theta_f):
    """The radial critical radius ``R_c`` of Eq. 7; 0 where ``alpha <= theta_f``.

    Inside ``R_c`` no radial slope is stable at every phase of the rotation.

    Examples
    --------
    >>> critical_radius([30, 45, 60], 34).round(4).tolist()
    [0.0, 0.6356, 0.9219]
    """
    a, f = _rad(alpha), _rad(theta_f)
    value = np.sin(2.0 * (a - f)) / np.sin(2.0 * f)
    return np.where(a > f, np.sqrt(np.maximum(value, 0.0)), 0.0)


def azimuthal_critical_radius(alpha, theta_f):
    """The azimuthal critical radius ``R_c^φ``; 0 where ``alpha <= theta_f``.

    ``R_c^φ = sqrt(sin(α+θ_f) sin(α-θ_f)) / (sin θ_f cos θ_f)``: outside it
    the angle between ``n_h`` and the radial plane stays within ``θ_f`` at
    every phase (derivation in docs/physics.md).

    Examples
    --------
    >>> round(float(azimuthal_critical_radius(45, 34)), 4)
    0.9335
    >>> bool(abs(azimuthal_critical_radius(89.999999, 34) - 1 / np.sin(np.radians(34))) < 1e-6)
    True
    """
    a, f = _rad(alpha), _rad(theta_f)
    value = np.sin(a + f) * np.sin(a - f)
    return np.where(a > f, np.sqrt(np.maximum(value, 0.0)) / (np.sin(f) * np.cos(f)), 0.0)


def kink_radius(alpha, theta_f):
    """The kink radius ``R_k`` of the paper's automaton, in closed form; 0 where ``alpha <= theta_f``.

    The sand between the two kinks of a diameter must hold their heights at every phase: its slopes lie in
    the band of Eq. 3, so the rise from ``-R`` to ``R`` lies between the integrals of the band's bounds, and
    both ends stay put only if the lower bound's integral is at most 0 at its largest (φ = 270°). The kink is
    the smallest ``R`` where it is 0 (docs/physics.md, "The kink radius in closed form"):
    ``R_k = x cos(α - θ_f) / sin θ_f`` with ``artanh x = k x`` and ``k = cos²θ_f (1 + tan α tan θ_f)``.
    Radial β only; with two angles it bounds the kink from below at θ_start (docs/model.md).

    Examples
    --------
    >>> round(float(kink_radius(45, 34)), 4)
    1.0419
    >>> kink_radius([30, 60], 34).round(4).tolist()
    [0.0, 1.374]
    """
    a, f = np.broadcast_arrays(_rad(alpha), _rad(theta_f))
    k = np.cos(f) ** 2 * (1.0 + np.tan(a) * np.tan(f))
    kinked = a > f
    k = np.where(kinked, k, 2.0)  # a harmless value where there is no kink
    # x = tanh y with y = k tanh y: Newton from y = k, where y - k tanh y > 0, falls to the root (convex).
    y = k.copy()
    for _ in range(100):
        t = np.tanh(y)
        step = (y - k * t) / (1.0 - k * (1.0 - t * t))
        y = y - step
        if np.all(np.abs(step) <= 1e-15 * np.abs(y)):
            break
    return np.where(kinked, np.tanh(y) * np.cos(a - f) / np.sin(f), 0.0)


def band_spread(R, alpha, beta="radial"):
    """``β_max - β_min`` over one rotation at radius ``R >= 0`` (degrees).

    Closed forms (docs/physics.md): for ``"radial"`` the extremes sit at
    φ = 270° and 90°; for ``"eq6"`` inside ``R < sin α`` the signed β jumps
    where the radial component changes sign, and its minimum is the limit
    there, ``-atan(sqrt(sin²α - R²)/cos α)``.
    """
    R = np.asarray(R, dtype=float)
    a = _rad(alpha)
    s, c = np.sin(a), np.cos(a)
    top = np.arctan((R + s) / c)
    if beta == "radial":
        bottom = np.arctan((R - s) / c)
    elif beta == "eq6":
        bottom = np.where(R < s, -np.arctan(np.sqrt(np.maximum(s**2 - R**2, 0.0)) / c), np.arctan((R - s) / c))
    else:
        raise ValueError(f"beta = {beta!r} is not allowed: choose one of {', '.join(BETA_CHOICES)}")
    return np.rad2deg(top - bottom)


def band_critical_radius(alpha, theta_f, beta="radial"):
    """Smallest ``R`` outside which some slope is stable at every phase (Eq. 4).

    For ``beta="radial"`` this equals Eq. 7; for ``"eq6"`` it is found by root
    finding on :func:`band_spread`, and it is positive even for some
    ``alpha <= theta_f``. Scalar arguments.

    Examples
    --------
    >>> round(band_critical_radius(45, 34), 6) == round(float(critical_radius(45, 34)), 6)
    True
    """
    from scipy.optimize import brentq  # here, not at the top: importing SciPy takes longer than NumPy

    spread = lambda R: float(band_spread(R, alpha, beta)) - 2.0 * theta_f  # noqa: E731
    grid = np.linspace(0.0, 2.0, 2001)
    unstable = np.nonzero(np.asarray(band_spread(grid, alpha, beta)) > 2.0 * theta_f)[0]
    if unstable.size == 0:
        return 0.0
    last = unstable[-1]
    return float(brentq(spread, grid[last], grid[last + 1], xtol=1e-14))
