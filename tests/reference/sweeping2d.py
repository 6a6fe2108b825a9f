"""The whole-surface projection rule written out plainly: bands by search, the projection by a QP solver.

Three references for ``sandspin.models.surface.projection`` (``_kernel_sweep`` and ``_kernel_dual``):

- :func:`direction_band_by_search` finds the slopes along a bond that some tangent plane inside
  Coulomb's cone has, by minimising the angle to ``n_h`` over the slope across and bisecting on the
  slope along, with no formula of the kernel.
- :func:`project_by_qp` projects a surface onto the bands with cvxpy and the Clarabel interior-point
  solver (a general convex solver, nothing of the kernel's forest).
- :func:`run` steps a surface with both: plain Python bands (the closed form, written out) and the QP.
"""

import math

import numpy as np


def _angle(normal, n):
    dot = sum(a * b for a, b in zip(normal, n, strict=True))
    return math.acos(max(-1.0, min(1.0, dot / math.hypot(*normal) / math.hypot(*n))))


def _best_angle(s, e, n, q_max=1e4):
    """The smallest angle to ``n`` of the normals ``(-s e - q p, 1)`` over the cross slope ``q``."""
    p = (-e[1], e[0])

    def angle(q):
        return _angle((-s * e[0] - q * p[0], -s * e[1] - q * p[1], 1.0), n)

    a, b = -q_max, q_max
    for _ in range(300):  # golden section: the angle is unimodal in q
        m1, m2 = a + 0.381966 * (b - a), a + 0.618034 * (b - a)
        if angle(m1) < angle(m2):
            b = m2
        else:
            a = m1
    return angle(0.5 * (a + b))


def direction_band_by_search(n, e, theta_f, s_max=1e3):
    """``(lo, hi)``: the slopes ``s`` along the unit direction ``e`` that a stable tangent plane can have.

    ``n`` is ``n_h`` (3 components), ``theta_f`` in radians. A bound beyond ``s_max`` is ±inf.
    """
    n = tuple(float(v) for v in n)
    s0 = -(n[0] * e[0] + n[1] * e[1]) / n[2]  # the frictionless surface's own slope: inside

    def stable(s):
        return _best_angle(s, e, n) <= theta_f

    def edge(outside):
        if stable(outside):
            return math.copysign(math.inf, outside)
        inside = s0
        for _ in range(100):
            mid = 0.5 * (inside + outside)
            inside, outside = (mid, outside) if stable(mid) else (inside, mid)
        return 0.5 * (inside + outside)

    return edge(-s_max), edge(s_max)


def bands(grid, neighbours, phase, alpha, theta_f, sideways=True, w2g=1.0):
    """Every bond of ``grid`` as ``(near, far, lo, hi)`` lists of flat cells and allowed steps, in plain Python.

    The band of a bond along the unit direction ``e`` at the midpoint ``(X, Y)``: with ``n_h = (sin α sin Φ -
    X, sin α cos Φ - Y, cos α)``, ``n_e = n_h·e``, ``n_p = n_h·(ẑ × e)``, the slopes ``tan(β ± θ'')`` with
    ``tan β = -n_e/n_z`` and ``sin θ'' = sin θ_f |n_h| / sqrt(n_e² + n_z²)`` (θ'' = θ_f without sideways
    motion); an angle past ±90° is no bound; the steps are the slopes times the bond's length.
    """
    mask = grid.mask
    ny, nx = mask.shape
    directions = [(0, 1), (1, 0)] + ([(1, 1), (1, -1)] if neighbours == 8 else [])
    out = []
    for dj, di in directions:
        length = math.hypot(di, dj) * grid.spacing
        ex, ey = di * grid.spacing / length, dj * grid.spacing / length
        for j in range(ny):
            for i in range(nx):
                if not (mask[j, i] and 0 <= j + dj < ny and 0 <= i + di < nx and mask[j + dj, i + di]):
                    continue
                X = (i + grid.x_off + 0.5 * di) * grid.spacing * w2g
                Y = (j + grid.y_off + 0.5 * dj) * grid.spacing * w2g
                nxx = math.sin(alpha) * math.sin(phase) - X
                nyy = math.sin(alpha) * math.cos(phase) - Y
                nz = math.cos(alpha)
                n_e = nxx * ex + nyy * ey
                n_p = -nxx * ey + nyy * ex
                sin_t = math.sin(theta_f)
                if sideways:
                    sin_t *= math.sqrt((n_e**2 + n_p**2 + nz**2) / (n_e**2 + nz**2))
                if sin_t >= 1.0:
                    lo, hi = -math.inf, math.inf
                else:
                    beta = math.atan2(-n_e, nz)
                    theta = math.asin(sin_t)
                    lo = math.tan(beta - theta) * length if beta - theta > -math.pi / 2 else -math.inf
                    hi = math.tan(beta + theta) * length if beta + theta < math.pi / 2 else math.inf
                out.append((j * nx + i, (j + dj) * nx + i + di, lo, hi))
    return out


def project_by_qp(h, mask, bonds, multipliers=False):
    """The L² projection of the flat surface ``h`` onto ``lo ≤ h[far] - h[near] ≤ hi`` (cvxpy, Clarabel).

    With ``multipliers``, also each bond's multiplier: that of whichever of its two bounds holds it (≥ 0).
    """
    import cvxpy as cp

    cells = np.flatnonzero(mask.reshape(-1))
    index = {c: k for k, c in enumerate(cells)}
    near = np.array([index[b[0]] for b in bonds])
    far = np.array([index[b[1]] for b in bonds])
    lo = np.array([b[2] for b in bonds])
    hi = np.array([b[3] for b in bonds])
    x = cp.Variable(cells.size)
    y = np.asarray(h, dtype=float).reshape(-1)[cells]
    step = x[far] - x[near]
    constraints, which = [], []
    for bound, finite in ((lo, np.isfinite(lo)), (hi, np.isfinite(hi))):
        if finite.any():
            k = np.flatnonzero(finite)
            constraints.append(step[k] >= bound[k] if bound is lo else step[k] <= bound[k])
            which.append(k)
    problem = cp.Problem(cp.Minimize(cp.sum_squares(x - y)), constraints)
    problem.solve(solver="CLARABEL", tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10)
    out = np.array(h, dtype=float).reshape(-1)
    out[cells] = x.value
    out = out.reshape(np.shape(h))
    if not multipliers:
        return out
    lam = np.zeros(len(bonds))
    for c, k in zip(constraints, which, strict=True):
        lam[k] += np.asarray(c.dual_value)
    return out, lam


def project_two_angles_by_qp(h, mask, start, stop, threshold=1e-6, with_toppled=False):
    """The two-angle step, written out: bonds that break their band of θ_start (``start``, as :func:`bands`
    gives it) are held to their band of θ_stop (``stop``) and the surface is projected; a bond still at
    θ_start's band whose multiplier exceeds ``threshold`` topples too, and the step's surface is projected
    again, until no bond is added. With ``with_toppled``, also the set of the bonds that toppled (their
    indices in ``start``)."""
    flat = np.asarray(h, dtype=float).reshape(-1)
    toppled = {k for k, (near, far, lo, hi) in enumerate(start) if not lo <= flat[far] - flat[near] <= hi}
    out = np.array(h, dtype=float)
    while toppled:
        bonds = [stop[k] if k in toppled else start[k] for k in range(len(start))]
        out, lam = project_by_qp(h, mask, bonds, multipliers=True)
        pushed = {k for k in range(len(start)) if k not in toppled and lam[k] > threshold}
        if not pushed:
            break
        toppled |= pushed
    return (out, toppled) if with_toppled else out


def run(h, grid, neighbours, phases, alpha, theta_f, sideways=True):
    """The surfaces after each step: plain bands, then the QP's projection."""
    frames = []
    h = np.array(h, dtype=float)
    for phase in phases:
        h = project_by_qp(h, grid.mask, bands(grid, neighbours, phase, alpha, theta_f, sideways))
        frames.append(h.copy())
    return np.array(frames)


def two_angle_step_from_start(h, state, phase, alpha, w2g=1.0):
    """The kernel's two-angle step written as the rule reads: each time bonds topple while held, the step's
    surface is projected again from its start (by the kernel's one-angle ``_kernel_dual.project``, with
    ``state``'s forest and scratch). Returns the surface after the step (flat), the toppled slots and how many
    times it projected again."""
    from sandspin.models.surface.projection import _kernel_dual, _kernel_sweep

    lines, graph, rule, bonds = state.lines, state.graph, state.rule, state.graph.bonds
    lo, hi, lo_stop, hi_stop = (np.empty(lines.cells.size) for _ in range(4))
    _kernel_sweep.all_bands(lines, w2g, phase, alpha, rule, lo, hi)
    _kernel_sweep.all_bands(lines, w2g, phase, alpha, rule, lo_stop, hi_stop, True)
    start = np.asarray(h, dtype=float).reshape(-1).copy()
    out = start.copy()
    step = start[graph.far[bonds]] - start[graph.near[bonds]]
    toppled = bonds[(step > hi[bonds] + rule.tol) | (step < lo[bonds] - rule.tol)]
    marked = np.empty(4 * lines.n_cells, np.int64)
    again = 0
    while toppled.size:
        lo[toppled], hi[toppled] = lo_stop[toppled], hi_stop[toppled]
        out[:] = start
        rounds = _kernel_dual.project(
            out, lo, hi, rule.tol, state.forest, graph, state.dual_work, marked, rule.max_rounds
        )
        if rounds < 0:
            raise RuntimeError("projection did not converge")
        held = bonds[state.forest.side[bonds] * state.forest.lam[bonds] > rule.tol]
        new = np.setdiff1d(held, toppled)
        if new.size == 0:
            break
        toppled = np.union1d(toppled, new)
        again += 1
    return out, toppled, again
