"""Numba kernels of the 2D surface automaton: the cone band of a bond and the relaxation.

The slow, obvious twin lives in ``tests/reference/automaton2d.py``; the tests
hold the two to 1e-12. Rules and choices: docs/model.md, "The 2D surface".

Grid (docs/physics.md conventions): ``h[j, i]`` is the height of the cell
centred at ``x = (i + x_off) Δ``, ``y = (j + y_off) Δ`` relative to the axis.
Lengths are in any unit; ``w2g = ω²/g`` in the inverse unit turns a position
into the dimensionless ``X = x ω²/g`` that the load depends on (as in
``diameter._kernel``): dimensionless runs measure lengths in ``g/ω²`` and pass
``w2g = 1``, physical runs hold metres and pass the current ``ω²/g``. Slopes
and so the steps' bands in units of a bond's length need no conversion.
Cells outside the container's ``mask`` are ignored, and the grid has a
frame of such cells, so every cell in the mask has all its neighbours in the
array. Bonds join a cell to the next along one of the *directions*
``(dj, di)``: ``(0, 1)`` (x), ``(1, 0)`` (y) and, with 8 neighbours,
``(1, 1)`` and ``(1, -1)``. A *segment* is a run of consecutive cells in the
mask along one direction, held as flat indices ``j * nx + i``; the kernel
relaxes segments one at a time with the 1D rules. A bond's step is
``h[far end] - h[near end]`` and its band ``[lo, hi]`` the allowed steps.

At phase Φ the frictionless normal (Eq. 5) in the bucket's Cartesian frame is
``n_h = (sin α sin Φ - X, sin α cos Φ - Y, cos α)``; along the +x axis this is
the 1D model's diameter at phase Φ.

The kernels take their state as typed records (``NamedTuple``, which Numba
compiles to plain structs): :class:`Lattice` (the container and its
segments), :class:`Rule` (the relaxation rule), :class:`Field` (the load of
one step), :class:`Marks` (what was looked at, kept from step to step and
from call to call), ``rules.StepRecord`` (what :func:`advance` reports) and
:class:`SegmentLine` (one segment, as ``diameter._kernel.line_band`` reads it).
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange, types
from numba.extending import overload

from .... import _numba_cache  # noqa: F401  (before any cached function: where their caches live)
from ...diameter._kernel import LineBands, Relaxation, _relax_range, band_one, line_band


class Lattice(NamedTuple):
    """The container's cells and their segments, as the kernel reads them (``bondclip.rule.KernelState`` builds it).

    Attributes
    ----------
    mask : ndarray of bool
        Which cells are in the container, flat (cell ``j * nx + i``).
    nx : int
        Cells per row.
    x_off, y_off : float
        Position of cell ``(0, 0)``'s centre, in cells (``surface.grid.Grid``).
    spacing : float
        The grid spacing, in the run's length unit.
    directions : ndarray of int64, shape (n_directions, 2)
        ``(dj, di)`` of each direction.
    offs : ndarray of int64, shape (n_directions,)
        The flat offset of one cell across each direction (along ``ẑ × e``).
    seg_ptr, seg_cells : ndarray of int64
        Segment ``s`` holds the flat cells ``seg_cells[seg_ptr[s]:seg_ptr[s+1]]``; an index into
        ``seg_cells`` is a *slot*, and bond ``k`` of a segment has the slot of its cell ``k``.
    groups, group_ptr : ndarray of int64
        ``groups[group_ptr[g]:group_ptr[g+1]]`` are the segments of group ``g``: direction ``g // 2``,
        colour ``g % 2``.
    slot_of : ndarray of int64, shape (n_directions, n_cells)
        The slot of each cell in its segment of each direction, -1 where it has none.
    chunk_of, chunk_ptr : ndarray of int64
        The chunk of :data:`_CHUNK` bonds of each slot; segment ``s`` has chunks
        ``chunk_ptr[s] … chunk_ptr[s+1]-1``.
    """

    mask: np.ndarray
    nx: int
    x_off: float
    y_off: float
    spacing: float
    directions: np.ndarray
    offs: np.ndarray
    seg_ptr: np.ndarray
    seg_cells: np.ndarray
    groups: np.ndarray
    group_ptr: np.ndarray
    slot_of: np.ndarray
    chunk_of: np.ndarray
    chunk_ptr: np.ndarray


class Rule(NamedTuple):
    """The relaxation rule.

    Attributes
    ----------
    tan_f : float
        ``tan θ_f``: a bond outside its band of θ_f is unstable.
    tan_r : float
        ``tan(θ_stop - stop_margin_deg)``: an unstable bond's avalanche stops at this band (``tan_r = tan_f``:
        exactly marginal, the 1D rule). The same name as in the 1D and projection kernels' ``Rule``.
    sideways : bool
        Whether a bond feels the part of ``n_h`` across it and the cross slope (:func:`cone_band`).
    tol : float
        Slack of the stability test, in height.
    backward_code : int
        Backward propagation, a value of ``diameter._kernel.BACKWARD_CODES``.
    max_sweeps : int
        Most sweeps of one segment's relaxation.
    """

    tan_f: float
    tan_r: float
    sideways: bool
    tol: float
    backward_code: int
    max_sweeps: int


class Field(NamedTuple):
    """The load of one step: ``n_h = (up_x - X, up_y - Y, n_z)`` at the dimensionless position ``(X, Y)``.

    Attributes
    ----------
    up_x, up_y : float
        ``sin α sin Φ`` and ``sin α cos Φ``.
    sin_a, n_z : float
        ``sin α`` and ``cos α``.
    w2g : float
        ``ω²/g`` of the step: ``X = x w2g`` for a position ``x`` in the run's length unit.
    """

    up_x: float
    up_y: float
    sin_a: float
    n_z: float
    w2g: float


class Marks(NamedTuple):
    """What :func:`relax` looked at, kept from step to step and from one call of :func:`advance` to the next.

    Times are values of ``clock``, which only grows. :func:`new_marks` makes
    the record of a lattice with every bond and segment unseen.

    Attributes
    ----------
    bond_time : ndarray of int64, one per slot
        When a cell that the bond's band reads last moved.
    chunk_time : ndarray of int64, one per chunk
        When a cell that a bond of the chunk reads last moved.
    checked : ndarray of int64, one per slot
        When the bond was last found stable.
    safe : ndarray of int64, one per slot
        When the bond was last found stable at every phase (:func:`stable_at_every_phase`).
    chunk_safe : ndarray of int64, one per chunk
        When all the chunk's bonds were last found stable at every phase.
    done : ndarray of int64, one per segment
        When the segment was last looked at.
    seg_safe : ndarray of int64, one per segment
        When all the segment's bonds were last found stable at every phase.
    clock : ndarray of int64, shape (1,)
        The current time.
    tilt : ndarray of float, shape (2,)
        ``(alpha, w2g)`` for which ``safe``, ``chunk_safe`` and ``seg_safe`` hold (NaN: none yet).
    seen : ndarray of float, one per cell
        The flat surface these marks describe: :func:`advance` marks as moved every cell of the mask
        that differs from it (NaN at first: all), so a surface changed between calls is looked at anew.
    no_counts : ndarray of int64, shape (0,)
        An empty work counter for ``diameter._kernel._relax_range``.
    """

    bond_time: np.ndarray
    chunk_time: np.ndarray
    checked: np.ndarray
    safe: np.ndarray
    chunk_safe: np.ndarray
    done: np.ndarray
    seg_safe: np.ndarray
    clock: np.ndarray
    tilt: np.ndarray
    seen: np.ndarray
    no_counts: np.ndarray


class SegmentLine(NamedTuple):
    """One segment at one step, as ``diameter._kernel.line_band`` reads it (the 2D overload, :func:`_line_band_2d`).

    The flat surface ``h`` and ``mask``, the segment's flat ``cells`` and
    geometry (:func:`_segment_geometry`: ``off``, ``j0``, ``i0``, ``e_x``,
    ``e_y``, ``length``), its direction ``(dj, di)``, the lattice's
    ``x_off``, ``y_off`` and ``spacing``, the step's ``w2g`` and load (``up_x``,
    ``up_y``, ``n_z``) and the rule's ``tan_f``, ``cos_f2 = cos² θ_f`` and
    ``sideways``: the arguments of :func:`_midpoint` and :func:`_bond_band`.
    """

    h: np.ndarray
    mask: np.ndarray
    cells: np.ndarray
    off: int
    j0: int
    i0: int
    dj: int
    di: int
    x_off: float
    y_off: float
    spacing: float
    w2g: float
    e_x: float
    e_y: float
    length: float
    up_x: float
    up_y: float
    n_z: float
    tan_f: float
    cos_f2: float
    sideways: bool


@njit(cache=True, inline="always")
def _plane(q, b, n_cross, n_z, k2):
    """``(C, u, gap)`` of the plane of normals with cross slope ``q``: it meets the cone where ``u > 0 < gap``."""
    c = math.sqrt(1.0 + q * q)
    u = (n_z - q * n_cross) / c
    return c, u, u * u + b * b - k2


@njit(cache=True, inline="always")
def cone_band(b, n_cross, n_z, q, tan_f, cos_f2, dr, sideways):
    """``(lo, hi)``: the allowed steps of a bond by Coulomb's cone, given the cross slope ``q``.

    ``b = -n_e`` is minus the component of ``n_h`` along the bond, ``n_cross``
    its component across (``ẑ × e``), ``n_z = cos α``. The normals of slope
    ``s`` along the bond and ``q`` across lie in one plane; the cone of
    half-angle θ_f about ``n_h`` cuts it in an interval of in-plane angles
    centred on the projection of ``n_h`` (``tan β' = b C / A``) with
    half-width θ' (``cos θ' = cos θ_f / cos γ'``, γ' the angle between
    ``n_h`` and the plane). The slopes are ``C tan(β' ± θ')``, with
    ``C = sqrt(1 + q²)``, from the cosines and sines of those angles (no
    trigonometric call); an angle past ±90° is no bound (a face steeper than
    vertical does not exist). Where the plane misses the cone
    (``cos γ' < cos θ_f``) or faces away from ``n_h`` (``u <= 0``), the cross
    slope alone is unstable and no slope along the bond can help. The band is
    then that of a cross slope the cone allows: 9/10 of the way from the cross
    slope of ``n_h`` itself to the edge of the allowed ones (found by
    bisection). Without a bound there, the surface ran away where ``n_h`` is
    steep (docs/model.md).

    ``sideways=False`` lets the bond feel only the part of ``n_h`` in its own
    vertical plane (the cross part carried by constraints, as in the 1D
    model): ``n_cross`` and ``q`` are then 0 and θ' = θ_f, which is Eq. 3 with
    the radial β, computed with the same arithmetic as ``diameter._kernel.band_one``.
    """
    if not sideways:
        # Eq. 3 with the radial β: the 1D kernel's own band, x = b, t = b / cos α.
        return band_one(b, 1.0, dr, 0.0, 0.0, n_z, tan_f, 0)
    # In the plane's own axes: u along its up direction, v along -e; K = |n_h| cos θ_f, S = sqrt(ρ² - K²).
    k2 = cos_f2 * (b * b + n_cross * n_cross + n_z * n_z)
    c, u, gap = _plane(q, b, n_cross, n_z, k2)
    if u <= 0.0 or gap <= 0.0:
        # The cross slope alone is unstable: take the band at a cross slope the cone allows, between
        # n_h's own (q*) and q, 9/10 of the way to the edge found by bisection.
        q_star = -n_cross / n_z
        good, bad = q_star, q
        for _ in range(40):
            mid = 0.5 * (good + bad)
            _, um, gm = _plane(mid, b, n_cross, n_z, k2)
            if um > 0.0 and gm > 0.0:
                good = mid
            else:
                bad = mid
        c, u, gap = _plane(q_star + 0.9 * (good - q_star), b, n_cross, n_z, k2)
        if u <= 0.0 or gap <= 0.0:
            return -np.inf, np.inf
    k = math.sqrt(k2)
    sq = math.sqrt(gap)
    # cos and sin (times ρ²) of the upper and lower in-plane angles β' ± θ'.
    cos_up, sin_up = u * k - b * sq, b * k + u * sq
    cos_lo, sin_lo = u * k + b * sq, b * k - u * sq
    hi = c * sin_up / cos_up * dr if cos_up > 0.0 else np.inf
    lo = c * sin_lo / cos_lo * dr if cos_lo > 0.0 else -np.inf
    return lo, hi


@njit(cache=True, inline="always")
def _slope_across(h, mask, c, off, length):
    """The slope of the flat ``h`` at cell ``c`` towards ``c + off``: minmod of the one-sided differences.

    The smaller one-sided difference, 0 at a crest or trough; next to a wall
    the one side there counts alone, and between two walls the slope is 0.
    A cliff or a one-cell spike on one side thus does not make a steep cross
    slope for its neighbours.
    """
    up = mask[c + off]
    down = mask[c - off]
    if up and down:
        a = h[c + off] - h[c]
        b = h[c] - h[c - off]
        if a * b <= 0.0:
            return 0.0
        return (a if abs(a) < abs(b) else b) / length
    if up:
        return (h[c + off] - h[c]) / length
    if down:
        return (h[c] - h[c - off]) / length
    return 0.0


@njit(cache=True, inline="always")
def _bond_frame(line, k, x_mid, y_mid):
    """``(b, n_cross, q)`` of bond ``k`` of the segment ``line`` (a :class:`SegmentLine`): ``n_h`` and the
    surface in the bond's frame.

    The bond joins the flat cells ``line.cells[k]`` and ``line.cells[k + 1]``;
    its midpoint is ``(x_mid, y_mid)`` (:func:`_midpoint`), its direction ``e``
    and its cross direction ``p = ẑ × e``, one cell along which is
    ``line.off`` in the flat array. ``b = -n_e`` and ``n_cross`` are the
    components of ``n_h`` (less ``n_z``) along and across the bond; the cross
    slope ``q`` is the mean of the two ends' slopes along ``p``
    (:func:`_slope_across`). Without sideways motion, ``n_cross`` and ``q`` are 0.
    """
    e_x, e_y, up_x, up_y = line.e_x, line.e_y, line.up_x, line.up_y
    b = (x_mid * e_x + y_mid * e_y) - (up_x * e_x + up_y * e_y)
    if not line.sideways:
        return b, 0.0, 0.0
    n_cross = (up_y * e_x - up_x * e_y) - (y_mid * e_x - x_mid * e_y)
    h, mask, off, length = line.h, line.mask, line.off, line.length
    c, far = line.cells[k], line.cells[k + 1]
    q = 0.5 * (_slope_across(h, mask, c, off, length) + _slope_across(h, mask, far, off, length))
    return b, n_cross, q


@njit(cache=True, inline="always")
def _bond_band(line, k):
    """``(lo, hi)``: the band of bond ``k`` of the segment ``line`` (:func:`_midpoint`, :func:`_bond_frame`,
    :func:`cone_band`).

    Its steps are slopes times the bond's ``length``.
    """
    x_mid, y_mid = _midpoint(line, k)
    b, n_cross, q = _bond_frame(line, k, x_mid, y_mid)
    return cone_band(b, n_cross, line.n_z, q, line.tan_f, line.cos_f2, line.length, line.sideways)


@njit(cache=True, inline="always")
def inside_cone(s, q, b, n_cross, n_z, cos_f2):
    """True when the normal of slopes ``s`` along a bond and ``q`` across lies well inside Coulomb's cone.

    ``N = ẑ - s e - q p`` against ``n_h = (-b, n_cross, n_z)`` in the bond's
    frame: ``N · n_h > 0`` and ``(N · n_h)² > cos² θ_f |N|² |n_h|²`` by a
    relative 1e-9, so that the bond's band (:func:`cone_band`, which has no
    cheaper way to say it) surely holds ``s``. Multiplications only: most
    bonds pass it, and then no band is computed.
    """
    dot = n_z + s * b - q * n_cross
    return dot > 0.0 and dot * dot > cos_f2 * (1.0 + s * s + q * q) * (b * b + n_cross * n_cross + n_z * n_z) * (
        1.0 + 1e-9
    )


@njit(cache=True, inline="always")
def _segment_geometry(cells, nx, dj, di, dr):
    """``(e_x, e_y, length, off, j0, i0)`` of a segment along ``(dj, di)``: its bonds' direction and
    length, the flat offset of one cell across, and the row and column of its first cell."""
    norm = math.sqrt(di * di + dj * dj)
    return di / norm, dj / norm, norm * dr, di * nx - dj, cells[0] // nx, cells[0] % nx


@njit(cache=True, inline="always")
def _midpoint(line, k):
    """The dimensionless midpoint ``(X, Y)`` of bond ``k`` of the segment ``line`` (a :class:`SegmentLine`,
    which starts at cell ``(j0, i0)``).

    Its position in the run's length unit times ``w2g = ω²/g`` (``w2g = 1``
    leaves it as it is, to the bit).
    """
    i0, j0, di, dj, dr, w2g = line.i0, line.j0, line.di, line.dj, line.spacing, line.w2g
    return (i0 + k * di + line.x_off + 0.5 * di) * dr * w2g, (j0 + k * dj + line.y_off + 0.5 * dj) * dr * w2g


#: Phases at which :func:`stable_at_every_phase` samples its test, and the step between them.
_N_SAMPLES = 16
_SAMPLE_STEP = 2.0 * math.pi / _N_SAMPLES


@njit(cache=True)
def stable_at_every_phase(s, q, m_x, m_y, e_x, e_y, sin_a, n_z, cos_f2):
    """True when the normal of slopes ``s`` along ``e`` and ``q`` across lies in Coulomb's cone at every phase.

    The bond's midpoint is ``m``; at phase Φ, ``n_h = (up - m, n_z)`` with
    ``up = sin α (sin Φ, cos Φ)``. With ``N = ẑ - s e - q p`` and
    ``w = s e + q p``, ``N · n_h = a - up · w`` and ``|n_h|² = 1 + |m|² - 2 up · m``,
    so the condition ``N · n_h >= cos θ_f |N| |n_h|`` at every phase is
    ``N · n_h > 0`` and ``g(Φ) = (N · n_h)² - cos² θ_f |N|² |n_h|² >= 0``,
    where ``g`` is a trigonometric polynomial of degree 2. Its minimum is
    bounded below by its samples at 16 phases less ``|g''|_max δ²/8``
    (``δ`` the spacing). The test is sufficient, not necessary; a small
    guard keeps rounding from ever passing a marginal bond. A bond it passes
    needs no look until its cells or their neighbours move.
    """
    a = n_z + s * (m_x * e_x + m_y * e_y) + q * (m_y * e_x - m_x * e_y)
    p = sin_a * (s * e_x - q * e_y)  # sin α w
    r = sin_a * (s * e_y + q * e_x)
    w2 = p * p + r * r
    if a <= 0.0 or a * a <= w2:
        return False  # N · n_h <= 0 at some phase
    k2 = cos_f2 * (1.0 + s * s + q * q)
    # g(Φ) = g0 + b1 sin Φ + c1 cos Φ + b2 sin 2Φ + c2 cos 2Φ
    g0 = a * a + 0.5 * w2 - k2 * (1.0 + m_x * m_x + m_y * m_y)
    b1 = 2.0 * (k2 * sin_a * m_x - a * p)
    c1 = 2.0 * (k2 * sin_a * m_y - a * r)
    b2, c2 = p * r, 0.5 * (r * r - p * p)
    amp1, amp2 = math.sqrt(b1 * b1 + c1 * c1), 0.5 * w2
    guard = 1e-9 * (a * a + k2 * (1.0 + m_x * m_x + m_y * m_y))
    if g0 - amp1 - amp2 >= guard:
        return True
    if amp1 > 0.0:
        # At the minimum of the first harmonic g is at most g0 - amp1 + amp2: a cheap refusal.
        sn, cs = -b1 / amp1, -c1 / amp1
        if g0 - amp1 + b2 * 2.0 * sn * cs + c2 * (cs * cs - sn * sn) < guard:
            return False
    lowest = np.inf
    step_s, step_c = math.sin(_SAMPLE_STEP), math.cos(_SAMPLE_STEP)
    sn, cs = 0.0, 1.0
    for _ in range(_N_SAMPLES):
        lowest = min(lowest, g0 + b1 * sn + c1 * cs + b2 * 2.0 * sn * cs + c2 * (cs * cs - sn * sn))
        sn, cs = sn * step_c + cs * step_s, cs * step_c - sn * step_s
    return lowest - (amp1 + 4.0 * amp2) * _SAMPLE_STEP * _SAMPLE_STEP / 8.0 >= guard


@overload(line_band)
def _line_band_2d(ctx, k):
    """:func:`diameter._kernel.line_band` of bond ``k`` of a segment: the record ``ctx`` is a :class:`SegmentLine`.

    The band of :func:`_bond_band` at the bond's dimensionless midpoint (:func:`_midpoint`).
    """
    if isinstance(ctx, types.BaseNamedTuple) and ctx.instance_class is SegmentLine:

        def band(ctx, k):
            return _bond_band(ctx, k)

        return band
    return None


#: Bonds per chunk. A chunk belongs to one segment; its time is the last time a cell that one of its bonds reads
#: moved, so a look can pass over a chunk where nothing moved.
_CHUNK = 16


@njit(cache=True, inline="always")
def _mark_moved(c, lattice, marks, now):
    """Record that cell ``c`` moved at ``now``: every bond whose band reads it may have changed.

    In each direction those are the two bonds of ``c``'s own segment that
    end at ``c``, and the two of each neighbouring line (one cell aside)
    whose ends' cross slopes read ``c``. A slot with no bond (the last cell
    of a segment) may be marked too; nothing reads it. Threads relaxing one
    group all store the same ``now``, so the order of their stores does not
    matter. ``c`` must be in the mask (its neighbours are then in the array).
    """
    slot_of, offs, chunk_of = lattice.slot_of, lattice.offs, lattice.chunk_of
    bond_time, chunk_time = marks.bond_time, marks.chunk_time
    for d in range(offs.shape[0]):
        for x in (c, c + offs[d], c - offs[d]):
            slot = slot_of[d, x]
            if slot >= 0:
                before = max(slot - 1, 0)
                bond_time[slot] = now
                bond_time[before] = now
                chunk_time[chunk_of[slot]] = now
                chunk_time[chunk_of[before]] = now


@njit(cache=True)
def _relax_segment(h, lattice, cells, slot0, chunk0, dj, di, field, rule, row, marks, now, step_start, since):
    """Check the bonds of one segment and relax it if one is unstable.

    A bond is looked at only if it may have changed: not while it is stable
    at every phase (``marks.safe``, :func:`stable_at_every_phase`) or was
    found stable in this step (``marks.checked``), until a cell its band
    reads moves (``marks.bond_time``, :func:`_mark_moved`). A chunk of bonds
    (from ``chunk0``) is passed over whole while nothing it reads moved since
    all its bonds were found safe, or since the segment's last look in this
    step (``since``; -1 in a new step). A bond outside the band of ``tan_f``
    is unstable, and its violated bound moves to the stopping band's
    (``tan_r``) where that lies inside. Then the 1D relaxation
    (``diameter._kernel._relax_range``, from the first to the last unstable bond,
    growing as grains move: the same topples and backward propagation, in
    the order of a sweep over the whole segment) brings every bond into its
    band, computed from the neighbours as they were. Bond midpoints enter
    the load as ``(X, Y)`` (:func:`_midpoint` with ``field.w2g``). Returns 1
    if a cell moved, 0 if none did, 2 if none did and every bond is safe, -1
    if the relaxation did not converge.
    """
    mask, nx, x_off, y_off, dr = lattice.mask, lattice.nx, lattice.x_off, lattice.y_off, lattice.spacing
    up_x, up_y, sin_a, n_z, w2g = field.up_x, field.up_y, field.sin_a, field.n_z, field.w2g
    tan_f, tan_r, sideways, tol = rule.tan_f, rule.tan_r, rule.sideways, rule.tol
    bond_time, chunk_time, checked, safe, chunk_safe = (
        marks.bond_time,
        marks.chunk_time,
        marks.checked,
        marks.safe,
        marks.chunk_safe,
    )
    n = cells.shape[0]
    nb = n - 1
    buf, lo, hi, before = row[:n], row[n : 2 * n], row[2 * n : 3 * n], row[3 * n : 4 * n]
    cos_f2 = 1.0 / (1.0 + tan_f * tan_f)
    cos_r2 = 1.0 / (1.0 + tan_r * tan_r)
    e_x, e_y, length, off, j0, i0 = _segment_geometry(cells, nx, dj, di, dr)
    ctx = SegmentLine(
        h,
        mask,
        cells,
        off,
        j0,
        i0,
        dj,
        di,
        x_off,
        y_off,
        dr,
        w2g,
        e_x,
        e_y,
        length,
        up_x,
        up_y,
        n_z,
        tan_f,
        cos_f2,
        sideways,
    )
    first, last = nb, -1
    all_safe = True
    for start in range(0, nb, _CHUNK):
        chunk = chunk0 + start // _CHUNK
        stop = min(nb, start + _CHUNK)
        lo[start:stop] = np.nan  # no band yet
        latest = chunk_time[chunk]
        if latest < chunk_safe[chunk]:
            continue
        all_safe = False
        if since >= 0 and latest < since:
            continue  # nothing it reads moved since the last look
        chunk_is_safe = True
        for k in range(start, stop):
            slot = slot0 + k
            t = bond_time[slot]
            if safe[slot] > t:
                continue
            so_far, chunk_is_safe = chunk_is_safe, False  # unless found safe below
            if checked[slot] > t and checked[slot] >= step_start:
                continue
            c, far = cells[k], cells[k + 1]
            x_mid, y_mid = _midpoint(ctx, k)
            b, n_cross, q = _bond_frame(ctx, k, x_mid, y_mid)
            d = h[far] - h[c]
            if not inside_cone(d / length, q, b, n_cross, n_z, cos_f2):
                lo_k, hi_k = cone_band(b, n_cross, n_z, q, tan_f, cos_f2, length, sideways)
                below, above = d < lo_k - tol, d > hi_k + tol
                if below or above:
                    if tan_r < tan_f:
                        # An avalanche stops at θ_stop < θ_f: the violated bound moves to the stopping cone's.
                        lo_r, hi_r = cone_band(b, n_cross, n_z, q, tan_r, cos_r2, length, sideways)
                        if below and lo_k < lo_r <= hi_k:
                            lo_k = lo_r
                        if above and lo_k <= hi_r < hi_k:
                            hi_k = hi_r
                    first, last = min(first, k), k
                    lo[k], hi[k] = lo_k, hi_k
                    continue
                lo[k], hi[k] = lo_k, hi_k
            checked[slot] = now
            # A bond changing in this step is rarely stable at every phase: test only the others.
            if (
                sideways
                and t < step_start
                and stable_at_every_phase(d / length, q, x_mid, y_mid, e_x, e_y, sin_a, n_z, cos_f2)
            ):
                safe[slot] = now
                chunk_is_safe = so_far
        if chunk_is_safe:
            chunk_safe[chunk] = now
        else:
            all_safe = False
    if first > last:
        return 2 if all_safe else 0
    for k in range(first, last + 1):
        if np.isnan(lo[k]):
            lo[k], hi[k] = line_band(ctx, k)
    for k in range(n):
        buf[k] = h[cells[k]]
        before[k] = buf[k]
    bounds = np.empty(2, dtype=np.int64)
    bounds[0], bounds[1] = first, last
    # h itself changes only below, so the bands computed on the way read the neighbours as they were.
    # One band for toppling and stopping: an unstable bond's stopping band was set above, where it topples first.
    lo, hi = lo[:nb], hi[:nb]
    band = LineBands(lo, hi, ctx)
    how = Relaxation(tol, rule.backward_code, rule.max_sweeps)
    if _relax_range(buf, bounds, band, band, how, marks.no_counts) < 0:
        return -1
    moved = 0
    for k in range(n):
        if buf[k] != before[k]:
            h[cells[k]] = buf[k]
            _mark_moved(cells[k], lattice, marks, now)
            moved = 1
    return moved


@njit(cache=True, parallel=True)
def _relax_group(h, lattice, group, dj, di, field, rule, marks, now, step_start, scratch):
    """Relax, in parallel, the segments ``group`` of one direction that may have become unstable.

    The segments of a group never read each other's cells (a bond's cross
    slope looks only one cell to either side), so they relax independently
    and the result does not depend on the number of threads. A segment is
    skipped if nothing any of its bonds reads moved since it was looked at
    in this step (``marks.done``) or since all its bonds were found stable at
    every phase (``marks.seg_safe``). Returns the number of segments that
    moved, or -1 if one did not converge.
    """
    seg_ptr, seg_cells, chunk_ptr = lattice.seg_ptr, lattice.seg_cells, lattice.chunk_ptr
    chunk_time, done, seg_safe = marks.chunk_time, marks.done, marks.seg_safe
    moved = np.zeros(group.shape[0], dtype=np.int64)
    for g in prange(group.shape[0]):
        s = group[g]
        latest = 0
        for chunk in range(chunk_ptr[s], chunk_ptr[s + 1]):
            latest = max(latest, chunk_time[chunk])
        looked = done[s] >= step_start
        if latest < seg_safe[s] or (looked and latest < done[s]):
            continue
        since = done[s] if looked else -1
        done[s] = now
        a, b = seg_ptr[s], seg_ptr[s + 1]
        m = _relax_segment(
            h, lattice, seg_cells[a:b], a, chunk_ptr[s], dj, di, field, rule, scratch[g], marks, now, step_start, since
        )
        if m == 2:
            seg_safe[s] = now
            m = 0
        moved[g] = m
    total = 0
    for g in range(group.shape[0]):
        if moved[g] < 0:
            return -1
        total += moved[g]
    return total


@njit(cache=True)
def relax(h, lattice, phase, alpha, w2g, rule, max_rounds, marks, scratch):
    """Relax the flat ``h`` at one phase until no bond in the mask moves.

    A bond is unstable outside the band of ``rule.tan_f``; an unstable
    bond's avalanche stops at the band of ``rule.tan_r``. One round relaxes,
    direction by direction, the two groups (colours) of segments of each
    direction of the :class:`Lattice`; a round that moves nothing ends the
    step. ``w2g`` (``ω²/g`` of the step) turns positions into the
    dimensionless ones of the load. ``marks`` (:class:`Marks`) carries the
    clock and the record of what was looked at; its marks of bonds stable
    at every phase must be for this ``alpha`` and ``w2g`` (:func:`advance`
    sees to it). ``scratch`` holds 4 floats per cell of the longest segment
    for each segment of the widest group. Returns the number of rounds, or
    -1 if ``max_rounds`` passed or a segment did not converge.
    """
    clock = marks.clock
    sin_a = math.sin(alpha)
    field = Field(sin_a * math.sin(phase), sin_a * math.cos(phase), sin_a, math.cos(alpha), w2g)
    directions, groups, group_ptr = lattice.directions, lattice.groups, lattice.group_ptr
    step_start = clock[0]
    now = step_start
    result = -1
    for rnd in range(max_rounds):
        moved = 0
        for g in range(group_ptr.shape[0] - 1):
            dj, di = directions[g // 2, 0], directions[g // 2, 1]
            group = groups[group_ptr[g] : group_ptr[g + 1]]
            m = _relax_group(h, lattice, group, dj, di, field, rule, marks, now, step_start, scratch)
            now += 1
            if m < 0:
                clock[0] = now
                return -1
            moved += m
        if moved == 0:
            result = rnd + 1
            break
    clock[0] = now
    return result


def new_marks(lattice):
    """The :class:`Marks` of ``lattice`` with every bond and segment unseen (clock at 1, no tilt, no surface)."""
    n_slots = int(lattice.seg_ptr[-1])
    n_chunks = int(lattice.chunk_ptr[-1])
    n_segments = lattice.seg_ptr.shape[0] - 1
    return Marks(
        bond_time=np.zeros(n_slots, dtype=np.int64),
        chunk_time=np.zeros(n_chunks, dtype=np.int64),
        checked=np.zeros(n_slots, dtype=np.int64),
        safe=np.zeros(n_slots, dtype=np.int64),
        chunk_safe=np.zeros(n_chunks, dtype=np.int64),
        done=np.zeros(n_segments, dtype=np.int64),
        seg_safe=np.zeros(n_segments, dtype=np.int64),
        clock=np.ones(1, dtype=np.int64),
        tilt=np.full(2, np.nan),
        seen=np.full(lattice.mask.shape[0], np.nan),
        no_counts=np.empty(0, dtype=np.int64),
    )


@njit(cache=True)
def advance(h, lattice, steps, rule, max_rounds, marks, record):
    """Relax the flat ``h`` at each ``(phase, alpha, w2g)`` in turn, tracking each cell's extremes and saving frames.

    ``steps`` is the steps' record (``diameter._kernel.Steps``: phases, tilts,
    ω²/g). ``record`` (:class:`~sandspin.models.surface.rules.StepRecord`)
    receives the extremes, the surfaces after steps ``record.frame_steps``
    (increasing) and the rounds of every step.
    ``marks`` (:class:`Marks`, from :func:`new_marks` or an earlier call on
    this lattice and rule) is carried on: the bonds it found stable at every
    phase stay so while ``(alpha, w2g)`` stays what it was at the last step
    (an earlier call's included), and are forgotten when either changes; the
    cells of ``h`` that differ from the surface it last saw are marked as
    moved first. The marks only spare work: the surfaces are those of fresh
    marks, to the bit. Returns 0, or -1 as soon as a step did not converge
    (then ``marks.seen`` is left as it was, so the next call looks anew at
    every cell that moved).

    Call it with one signature only (``bondclip.rule.advance`` passes writable
    C-contiguous arrays of fixed dtypes): Numba 0.68 writes a cache entry
    that crashes when loaded if a cached function is compiled for a second
    signature in a process that loaded its parallel callee
    (:func:`_relax_group`) from the cache. (Nor is Numba's cache of a
    function refreshed when a function it calls in another file changes:
    ``sandspin._numba_cache`` keys the cache directory by both kernel files'
    sources.)
    """
    longest = 1
    for s in range(lattice.seg_ptr.shape[0] - 1):
        longest = max(longest, lattice.seg_ptr[s + 1] - lattice.seg_ptr[s])
    widest = 1
    for g in range(lattice.group_ptr.shape[0] - 1):
        widest = max(widest, lattice.group_ptr[g + 1] - lattice.group_ptr[g])
    scratch = np.empty((widest, 4 * longest))
    # Cells changed since the marks last saw the surface (all of them, the first time) count as moved.
    now = marks.clock[0]
    changed = False
    for c in range(h.shape[0]):
        if lattice.mask[c] and not h[c] == marks.seen[c]:
            _mark_moved(c, lattice, marks, now)
            changed = True
    if changed:
        marks.clock[0] = now + 1
    tilt = marks.tilt
    phases, alphas, w2gs, frame_steps = steps.phases, steps.alphas, steps.w2gs, record.frame_steps
    f = 0
    for step in range(phases.shape[0]):
        if not (alphas[step] == tilt[0] and w2gs[step] == tilt[1]):
            # "Stable at every phase" holds for one tilt and one ω²/g.
            tilt[0], tilt[1] = alphas[step], w2gs[step]
            marks.safe[:] = 0
            marks.chunk_safe[:] = 0
            marks.seg_safe[:] = 0
        r = relax(h, lattice, phases[step], alphas[step], w2gs[step], rule, max_rounds, marks, scratch)
        record.rounds[step] = r
        if r < 0:
            return -1
        np.minimum(record.h_min, h, record.h_min)
        np.maximum(record.h_max, h, record.h_max)
        if f < frame_steps.shape[0] and frame_steps[f] == step:
            record.frames[f] = h
            f += 1
    marks.seen[:] = h
    return 0
