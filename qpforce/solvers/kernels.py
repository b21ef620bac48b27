"""Compiled per-tick kernels (numba): the closed form and the QP's wrench fit, in place.

A 1 kHz loop in Python spends most of a distribution on numpy's per-call overhead (about
0.5-1.5 us per call on 24-element arrays), not on arithmetic. These kernels do the same
arithmetic in one compiled call each; they are the only implementation (pinv and every QP
formulation call them), checked in the tests against independent numpy constructions
(the right pseudo-inverse of eq. 10, the dense wrench matrix G^T G).

Compiled on first use and cached on disk (``cache=True``); ``NUMBA_DISABLE_JIT=1`` runs
them as plain Python.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def closed_form_into(points_in_world: np.ndarray, com_in_world: np.ndarray,
                     force_in_world: np.ndarray, zmp_x: float, zmp_y: float,
                     yaw_moment_Nm: float, out: np.ndarray) -> int:
    """Eqs. 10, 11, 18, 21 into ``out`` (alpha, 3) [N]; returns a status: bit 0 set when the
    yaw moment was not achievable (only a single point asked for a yaw moment), bit 1 when
    a force is not finite (inputs so large that the products overflow).

    With the centroid p0 and offsets d_j = p_j - p0 (x, y), S = sum_j d_j d_j^T (2 x 2):
    w_j = 1/alpha + d_j . S^+ (p_zmp - p0) (S^+ = S / tr(S)^2 when S has rank one), then
    f_j = w_j F + k (-d_jy, d_jx, 0) with k = (tau_z - ((p_zmp - c) x F)_z) / tr(S).
    """
    alpha = points_in_world.shape[0]
    cx = 0.0
    cy = 0.0
    for j in range(alpha):
        cx += points_in_world[j, 0]
        cy += points_in_world[j, 1]
    cx /= alpha
    cy /= alpha
    sxx = 0.0
    sxy = 0.0
    syy = 0.0
    for j in range(alpha):
        dx = points_in_world[j, 0] - cx
        dy = points_in_world[j, 1] - cy
        sxx += dx * dx
        sxy += dx * dy
        syy += dy * dy
    tr = sxx + syy
    det = sxx * syy - sxy * sxy
    ex = zmp_x - cx
    ey = zmp_y - cy
    if tr <= 1e-18:  # one point (all within 1 nm): no moment arm
        vx = 0.0
        vy = 0.0
    elif det > 1e-10 * tr * tr:
        vx = (syy * ex - sxy * ey) / det
        vy = (sxx * ey - sxy * ex) / det
    else:
        vx = (sxx * ex + sxy * ey) / (tr * tr)
        vy = (sxy * ex + syy * ey) / (tr * tr)
    fx = force_in_world[0]
    fy = force_in_world[1]
    fz = force_in_world[2]
    # yaw moment left after the parallel forces (whose moment z is (p - c) x F at the ZMP)
    residual = yaw_moment_Nm - ((zmp_x - com_in_world[0]) * fy - (zmp_y - com_in_world[1]) * fx)
    k = residual / tr if tr > 1e-18 else 0.0
    total = 0.0  # finite iff every force is
    for j in range(alpha):
        dx = points_in_world[j, 0] - cx
        dy = points_in_world[j, 1] - cy
        w = 1.0 / alpha + dx * vx + dy * vy
        out[j, 0] = w * fx - k * dy
        out[j, 1] = w * fy + k * dx
        out[j, 2] = w * fz
        total += abs(out[j, 0]) + abs(out[j, 1]) + abs(out[j, 2])
    status = 0
    if tr <= 1e-18 and not abs(residual) <= 1e-9:
        status |= 1
    if not np.isfinite(total):
        status |= 2
    return status


@njit(cache=True)
def wrench_fit_into(points_in_world: np.ndarray, com_in_world: np.ndarray,
                    force_in_world: np.ndarray, moment_about_com: np.ndarray,
                    reference_forces: np.ndarray, wrench_weight: float, moment_scale_m: float,
                    scale_N: float, hessian: np.ndarray, gradient: np.ndarray,
                    x_ref: np.ndarray) -> None:
    """The scaled QP objective 1/2 w |W_r (A x - b)|^2 + 1/2 |x - x_ref|^2 into ``hessian``
    (3 alpha, 3 alpha), ``gradient`` and ``x_ref`` (3 alpha), x = f / s (formulation module).

    With r_j = p_j - c and A's blocks (I; [r_j]x / l): H = w A^T A + I has 3 x 3 blocks
    H_ij = w ((1 + r_i . r_j / l^2) I - r_j r_i^T / l^2) + delta_ij I (from
    [r_i]x^T [r_j]x = (r_i . r_j) I - r_j r_i^T), and g_j = -(w / s) (F + (M x r_j) / l^2)
    - x_ref_j, b = (F, M / l) / s.
    """
    alpha = points_in_world.shape[0]
    inv_l2 = 1.0 / (moment_scale_m * moment_scale_m)
    inv_s = 1.0 / scale_N
    w = wrench_weight
    r = np.empty((alpha, 3))
    for j in range(alpha):
        for p in range(3):
            r[j, p] = points_in_world[j, p] - com_in_world[p]
    for i in range(alpha):
        for j in range(i, alpha):
            dot = r[i, 0] * r[j, 0] + r[i, 1] * r[j, 1] + r[i, 2] * r[j, 2]
            diag = w * (1.0 + dot * inv_l2) + (1.0 if i == j else 0.0)
            for p in range(3):
                for q in range(3):
                    value = -w * inv_l2 * r[j, p] * r[i, q]
                    if p == q:
                        value += diag
                    hessian[3 * i + p, 3 * j + q] = value
                    hessian[3 * j + q, 3 * i + p] = value
    mx = moment_about_com[0]
    my = moment_about_com[1]
    mz = moment_about_com[2]
    ws = w * inv_s
    for j in range(alpha):
        rx = r[j, 0]
        ry = r[j, 1]
        rz = r[j, 2]
        cross = (my * rz - mz * ry, mz * rx - mx * rz, mx * ry - my * rx)  # M x r_j
        for p in range(3):
            ref = reference_forces[j, p] * inv_s
            x_ref[3 * j + p] = ref
            gradient[3 * j + p] = -ws * (force_in_world[p] + cross[p] * inv_l2) - ref


@njit(cache=True)
def max_violation(rows: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                  x: np.ndarray) -> float:
    """max(0, max_i(l_i - C_i x, C_i x - u_i)): the largest bound violation of C x."""
    worst = 0.0
    for i in range(rows.shape[0]):
        value = 0.0
        for k in range(rows.shape[1]):
            value += rows[i, k] * x[k]
        if value - upper[i] > worst:
            worst = value - upper[i]
        if lower[i] - value > worst:
            worst = lower[i] - value
        if value != value:  # NaN
            return np.inf
    return worst


@njit(cache=True)
def wrench_errors(points_in_world: np.ndarray, com_in_world: np.ndarray,
                  forces_in_world: np.ndarray, force_desired: np.ndarray,
                  moment_desired: np.ndarray) -> tuple[float, float]:
    """(|sum f_j - F_d| [N], |sum (p_j - c) x f_j - M_d| [N m]): how far the forces' net
    wrench about the CoM is from the requested one."""
    fx = fy = fz = mx = my = mz = 0.0
    for j in range(points_in_world.shape[0]):
        rx = points_in_world[j, 0] - com_in_world[0]
        ry = points_in_world[j, 1] - com_in_world[1]
        rz = points_in_world[j, 2] - com_in_world[2]
        f0, f1, f2 = forces_in_world[j, 0], forces_in_world[j, 1], forces_in_world[j, 2]
        fx += f0
        fy += f1
        fz += f2
        mx += ry * f2 - rz * f1
        my += rz * f0 - rx * f2
        mz += rx * f1 - ry * f0
    df = np.sqrt((fx - force_desired[0]) ** 2 + (fy - force_desired[1]) ** 2
                 + (fz - force_desired[2]) ** 2)
    dm = np.sqrt((mx - moment_desired[0]) ** 2 + (my - moment_desired[1]) ** 2
                 + (mz - moment_desired[2]) ** 2)
    return df, dm


@njit(cache=True)
def all_finite(values: np.ndarray) -> bool:
    """Every entry finite (``np.isfinite(values).all()`` in one compiled call)."""
    for x in values.flat:  # noqa: SIM110 - a generator is not compiled by numba
        if not np.isfinite(x):
            return False
    return True


def warm_up() -> None:
    """Compile (or load from the disk cache) every kernel now, on tiny inputs, so that a
    control loop's first tick does not pay for it (about 1 s cold, 0.1-0.3 s cached)."""
    points = np.array([[0.1, 0.05, 0.0], [0.1, -0.05, 0.0], [-0.05, 0.0, 0.0]])
    com, force, moment = np.array([0.0, 0.0, 0.8]), np.array([0.0, 0.0, 100.0]), np.zeros(3)
    forces = np.empty((3, 3))
    closed_form_into(points, com, force, 0.0, 0.0, 0.0, forces)
    h, g, x_ref = np.empty((9, 9)), np.empty(9), np.empty(9)
    wrench_fit_into(points, com, force, moment, forces, 1.0, 0.1, 100.0, h, g, x_ref)
    max_violation(h, g, g, x_ref)
    wrench_errors(points, com, forces, force, moment)
    all_finite(forces)
    all_finite(force)
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    hull_indices_into(square, 1e-12, np.empty(8, dtype=np.int64))
    polygon_planes_into(square, np.empty((4, 2)), np.empty((4, 2)), np.empty(4))
    polygon_planes_batch_into(square[None], np.empty((1, 4, 2)), np.empty((1, 4, 2)),
                              np.empty((1, 4)), np.empty(1, dtype=np.bool_))
    from .problem import contact_plane, zmp_of_wrench  # (they import this module)

    contact_plane(points)
    zmp_of_wrench(com, force, moment, 0.0)


@njit(cache=True)
def _xy_less(xy: np.ndarray, i: int, j: int) -> bool:
    """(x_i, y_i) < (x_j, y_j) as Python compares tuples of floats."""
    if xy[i, 0] != xy[j, 0]:
        return xy[i, 0] < xy[j, 0]
    if xy[i, 1] != xy[j, 1]:
        return xy[i, 1] < xy[j, 1]
    return False


@njit(cache=True)
def _cross(xy: np.ndarray, o: int, a: int, b: int) -> float:
    return (xy[a, 0] - xy[o, 0]) * (xy[b, 1] - xy[o, 1]) \
        - (xy[a, 1] - xy[o, 1]) * (xy[b, 0] - xy[o, 0])


@njit(cache=True)
def hull_indices_into(xy: np.ndarray, tol: float, out: np.ndarray) -> int:
    """Andrew's monotone chain on points (n >= 2, 2): the hull's indices, counter-clockwise,
    into ``out`` (2 n,); returns their count (0: no vertex beyond the first point, -1: a NaN
    or an infinity, which the caller refuses). The points sorted by (x, y) stably (insertion
    sort: the order of Python's ``sorted``), then exactly :func:`~qpforce.solvers.support.
    convex_hull_indices`'s cross products and ``<= tol`` tests."""
    n = xy.shape[0]
    for i in range(n):
        if not (math.isfinite(xy[i, 0]) and math.isfinite(xy[i, 1])):
            return -1
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        j = i
        while j > 0 and _xy_less(xy, i, order[j - 1]):
            order[j] = order[j - 1]
            j -= 1
        order[j] = i
    chain = np.empty(n, dtype=np.int64)
    count = _half_hull_into(xy, order, tol, chain, out, 0)  # lower chain
    return _half_hull_into(xy, order[::-1], tol, chain, out, count)  # upper chain


@njit(cache=True)
def _half_hull_into(xy: np.ndarray, order: np.ndarray, tol: float, chain: np.ndarray,
                    out: np.ndarray, count: int) -> int:
    """One chain of the monotone chain over ``order``, its points but the last appended to
    ``out`` from ``count``; returns the new count."""
    m = 0
    for k in range(order.shape[0]):
        i = order[k]
        while m >= 2 and _cross(xy, chain[m - 2], chain[m - 1], i) <= tol:
            m -= 1
        chain[m] = i
        m += 1
    for k in range(m - 1):
        out[count] = chain[k]
        count += 1
    return count


@njit(cache=True)
def polygon_planes_into(vertices: np.ndarray, edges_out: np.ndarray, normals_out: np.ndarray,
                        offsets_out: np.ndarray) -> None:
    """A counter-clockwise polygon's edges e_i = v_(i+1) - v_i, inward unit normals
    (-e_y, e_x) / |e| (NaN for a zero edge) and half-plane offsets n_i . v_i, as
    :class:`~qpforce.solvers.support.SupportPolygon` computes them in Python floats."""
    k = vertices.shape[0]
    for i in range(k):
        j = (i + 1) % k
        ex = vertices[j, 0] - vertices[i, 0]
        ey = vertices[j, 1] - vertices[i, 1]
        edges_out[i, 0] = ex
        edges_out[i, 1] = ey
        length = math.sqrt(ex * ex + ey * ey)
        if length:
            nx = -ey / length
            ny = ex / length
        else:
            nx = math.nan
            ny = math.nan
        normals_out[i, 0] = nx
        normals_out[i, 1] = ny
        offsets_out[i] = nx * vertices[i, 0] + ny * vertices[i, 1]


@njit(cache=True)
def polygon_planes_batch_into(vertices: np.ndarray, edges_out: np.ndarray,
                              normals_out: np.ndarray, offsets_out: np.ndarray,
                              convex_out: np.ndarray) -> None:
    """:func:`polygon_planes_into` for B polygons of k vertices each (``vertices`` (B, k, 2)
    into (B, k, 2), (B, k, 2), (B, k)), and ``convex_out`` (B,) whether each is still
    strictly convex counter-clockwise, e_i x e_(i+1) > 0 for every edge as
    :meth:`~qpforce.solvers.support.SupportPolygon.is_convex_ccw` tests it."""
    k = vertices.shape[1]
    for b in range(vertices.shape[0]):
        polygon_planes_into(vertices[b], edges_out[b], normals_out[b], offsets_out[b])
        convex = True
        for i in range(k):
            j = (i + 1) % k
            if not (edges_out[b, i, 0] * edges_out[b, j, 1]
                    - edges_out[b, i, 1] * edges_out[b, j, 0] > 0.0):
                convex = False
                break
        convex_out[b] = convex


@njit(cache=True)
def project_into(vertices: np.ndarray, edges: np.ndarray, normals: np.ndarray,
                 offsets: np.ndarray, px: float, py: float, out: np.ndarray) -> None:
    """The nearest point of a polygon (vertices (k, 2) counter-clockwise, edges e_i, and for
    k >= 3 the inward normals and offsets of its half-planes) to (px, py) into ``out`` (2,):
    the point itself when inside every half-plane, else the nearest point of the edges
    (the first of equally near ones), with the operations of the projection's Python-float
    reference (``t = min(max(t, 0), 1)`` in Python's order for a NaN parameter; the tests
    compare with it bit for bit)."""
    k = vertices.shape[0]
    if k == 0:
        raise ValueError("project_into: a polygon without vertices")
    if k == 1:
        out[0] = vertices[0, 0]
        out[1] = vertices[0, 1]
        return
    if k >= 3:
        inside = True
        for i in range(k):
            if normals[i, 0] * px + normals[i, 1] * py < offsets[i]:
                inside = False
                break
        if inside:
            out[0] = px
            out[1] = py
            return
    best_x, best_y, best_d = px, py, math.inf
    for i in range(k if k >= 3 else 1):
        ax, ay = vertices[i, 0], vertices[i, 1]
        ex, ey = edges[i, 0], edges[i, 1]
        ee = ex * ex + ey * ey
        t = ((px - ax) * ex + (py - ay) * ey) / ee if ee else math.nan
        t = 0.0 if t < 0.0 else t  # Python's max(t, 0.0)
        t = 1.0 if t > 1.0 else t  # Python's min(t, 1.0)
        cx, cy = ax + t * ex, ay + t * ey
        d = (px - cx) * (px - cx) + (py - cy) * (py - cy)
        if d < best_d:
            best_x, best_y, best_d = cx, cy, d
    out[0] = best_x
    out[1] = best_y
