"""Compiled per-tick kernels of the plant (numba): MuJoCo's state in pinocchio's convention,
its contact list and contact wrenches read in one call each instead of a Python loop over
contacts and bodies, and the recorder's copy of a tick.

They do exactly the comparisons, copies and IEEE operations of the Python they replace, in
the same order (tests/sim/test_kernels.py checks them bit for bit against it and against
MuJoCo's own per-contact forces), so a run's log does not change.
"""

from __future__ import annotations

import numpy as np
from numba import njit, types


@njit(cache=True)
def contact_code(contact_geoms: np.ndarray, ncon: int, geom_body: np.ndarray,
                 body_bits: np.ndarray, is_ground_geom: np.ndarray,
                 is_foot_geom: np.ndarray) -> int:
    """MuJoCo's contact list (its first ``ncon`` rows of ``contact_geoms``, (>= ncon, 2):
    ``data.contact.geom`` or a persistent view of it) as one integer: bit 0 set when a body
    other than a foot touches the ground (a geom of ``is_ground_geom``), and the
    ``body_bits`` (nbody,) of every body with a geom in the list OR-ed in (a contact
    group's bit, 2 << group index, on the body carrying it)."""
    code = 0
    for i in range(ncon):
        g1 = contact_geoms[i, 0]
        g2 = contact_geoms[i, 1]
        code |= body_bits[geom_body[g1]] | body_bits[geom_body[g2]]
        if (is_ground_geom[g1] or is_ground_geom[g2]) \
                and not is_foot_geom[g2 if is_ground_geom[g1] else g1]:
            code |= 1
    return code


@njit(cache=True)
def feet_measurements_into(cfrc_ext: np.ndarray, group_bodies: np.ndarray,
                           foot_bodies: np.ndarray, root_com: np.ndarray,
                           group_forces_out: np.ndarray, zmp_out: np.ndarray) -> float:
    """From MuJoCo's external contact wrenches ``cfrc_ext`` (nbody, 6: torque, force about
    the root's subtree CoM ``root_com``): each group's force into ``group_forces_out``
    (ngroups, 3) [N, world], and the ZMP (x, y) on the floor z = 0 of the feet's summed
    wrench into ``zmp_out`` [m] (NaN when their normal force is <= 1e-6 N); returns that
    normal force [N]. The ZMP is :func:`~qpforce.solvers.problem.zmp_of_wrench`'s:
    p_x = c_x - (h F_x + M_y) / F_z, p_y = c_y - (h F_y - M_x) / F_z, h = c_z - 0."""
    for i in range(group_bodies.shape[0]):
        for a in range(3):
            group_forces_out[i, a] = cfrc_ext[group_bodies[i], 3 + a]
    wrench = cfrc_ext[foot_bodies[0]].copy()
    for j in range(1, foot_bodies.shape[0]):
        for a in range(6):
            wrench[a] += cfrc_ext[foot_bodies[j], a]
    fz = wrench[5]
    if fz <= 1e-6:
        zmp_out[0] = np.nan
        zmp_out[1] = np.nan
        return fz
    h = root_com[2] - 0.0
    zmp_out[0] = root_com[0] - (h * wrench[3] + wrench[1]) / fz
    zmp_out[1] = root_com[1] - (h * wrench[4] - wrench[0]) / fz
    return fz


@njit(cache=True)
def sense_feet_into(contact_geoms: np.ndarray, ncon: int, geom_body: np.ndarray,
                    body_bits: np.ndarray, is_ground_geom: np.ndarray, is_foot_geom: np.ndarray,
                    cfrc_ext: np.ndarray, group_bodies: np.ndarray, foot_bodies: np.ndarray,
                    subtree_com: np.ndarray, root_body: int, group_forces_out: np.ndarray,
                    zmp_out: np.ndarray) -> tuple[int, float]:
    """:func:`contact_code` and :func:`feet_measurements_into` in one call (the root's
    subtree CoM read as ``subtree_com[root_body]``): (the contact list's code, the feet's
    normal force [N])."""
    code = contact_code(contact_geoms, ncon, geom_body, body_bits, is_ground_geom,
                        is_foot_geom)
    fz = feet_measurements_into(cfrc_ext, group_bodies, foot_bodies, subtree_com[root_body],
                                group_forces_out, zmp_out)
    return code, fz


@njit(cache=True)
def free_flyer_state_into(qpos: np.ndarray, qvel: np.ndarray, q: np.ndarray,
                          v: np.ndarray) -> None:
    """MuJoCo's (qpos, qvel) of a free-floating robot as pinocchio's (q, v), written into
    ``q`` (nq,) and ``v`` (nv,): :func:`~qpforce.control.state.mujoco_to_pinocchio`
    compiled, with its products and sums in its order: q = [p, (x, y, z, w), joints],
    v[0:3] = R^T qvel[0:3] (R of the quaternion (w, x, y, z) = qpos[3:7]), v[3:] = qvel[3:].
    The caller allocates the outputs (a compiled function's new arrays cost more to hand
    back than to fill)."""
    nq = qpos.shape[0]
    for i in range(3):
        q[i] = qpos[i]
    q[3] = qpos[4]
    q[4] = qpos[5]
    q[5] = qpos[6]
    q[6] = qpos[3]
    for i in range(7, nq):
        q[i] = qpos[i]
    for i in range(3, qvel.shape[0]):
        v[i] = qvel[i]
    w, x, y, z = qpos[3], qpos[4], qpos[5], qpos[6]
    a, b, c = qvel[0], qvel[1], qvel[2]
    v[0] = (1 - 2 * (y * y + z * z)) * a + (2 * (x * y + w * z)) * b \
        + (2 * (x * z - w * y)) * c
    v[1] = (2 * (x * y - w * z)) * a + (1 - 2 * (x * x + z * z)) * b \
        + (2 * (y * z + w * x)) * c
    v[2] = (2 * (x * z + w * y)) * a + (2 * (y * z - w * x)) * b \
        + (1 - 2 * (x * x + y * y)) * c


def free_flyer_state(qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`free_flyer_state_into` into new arrays: (q, v)."""
    q, v = np.empty(qpos.shape[0]), np.empty(qvel.shape[0])
    free_flyer_state_into(qpos, qvel, q, v)
    return q, v


def warm_up() -> None:
    """Compile (or load from the disk cache) the kernels now, before a run's first tick."""
    # MuJoCo's dtypes, the bindings' contact list and the plant's read-only view of it: one
    # specialisation each
    strided = np.zeros((2, 4), dtype=np.int32)[:, :2]
    view = np.zeros((2, 4), dtype=np.int32)[:, :2]
    view.flags.writeable = False
    flags = np.zeros(2, dtype=np.bool_)
    cfrc = np.zeros((2, 6))
    bodies = np.zeros(1, dtype=np.int64)
    feet_measurements_into(cfrc, bodies, bodies, np.zeros(3), np.zeros((1, 3)), np.zeros(2))
    for geoms in (strided, view):
        contact_code(geoms, 1, np.zeros(2, dtype=np.int32), np.zeros(2, dtype=np.int64), flags,
                     flags)
        sense_feet_into(geoms, 1, np.zeros(2, dtype=np.int32), np.zeros(2, dtype=np.int64),
                        flags, flags, cfrc, bodies, bodies, np.zeros((2, 3)), 0,
                        np.zeros((1, 3)), np.zeros(2))
    free_flyer_state(np.array([0.0, 0, 0, 1, 0, 0, 0]), np.zeros(6))


_RO1 = types.Array(types.float64, 1, "A", readonly=True)
_RO2 = types.Array(types.float64, 2, "A", readonly=True)
_F = types.float64


_I1 = types.Array(types.int64, 1, "A", readonly=True)


@njit(types.int64(types.Array(types.float64, 1, "A"), _F, _RO1, _RO1, _RO1, _RO1, _RO1, _RO1,
                  _RO1, _F, _F, _F, _F, _RO1, _RO2, _RO2, _RO2, _RO1, _F, _F, _F, _F, _RO1,
                  _RO1, _RO2, _I1, _RO2, _I1), cache=True)
def tick_row_into(row, t, com, com_ref, com_velocity, com_velocity_ref, zmp_desired,
                  force_desired, moment_desired, zmp_truncated, solve_time_us, tick_time_us,
                  kinematics_time_us, torques, torso_rotation, torso_rotation_ref,
                  base_rotation, zmp_measured, normal_force_measured, kinetic_energy_J,
                  push_power_W, non_foot_contact, joint_velocities, com_stiffness,
                  site_xpos, site_ids, forces_in_world, active_sites):
    """Copy one tick's values into ``row``, one after the other in the order of the
    arguments (matrices row by row), then the contact sites' positions
    (``site_xpos[site_ids]``, MuJoCo's) and the commanded forces of the ``active_sites``
    (the others left as they are: zero); returns how many values the fixed part holds. The
    recorder's layout (:func:`qpforce.sim.loop.tick_row_layout`) lists the same fields in
    the same order."""
    j = 0
    row[j] = t
    j += 1
    for v in (com, com_ref, com_velocity, com_velocity_ref, zmp_desired, force_desired,
              moment_desired):
        for i in range(v.shape[0]):
            row[j] = v[i]
            j += 1
    row[j] = zmp_truncated
    row[j + 1] = solve_time_us
    row[j + 2] = tick_time_us
    row[j + 3] = kinematics_time_us
    j += 4
    for i in range(torques.shape[0]):
        row[j] = torques[i]
        j += 1
    for m in (torso_rotation, torso_rotation_ref, base_rotation):
        for a in range(3):
            for b in range(3):
                row[j] = m[a, b]
                j += 1
    row[j] = zmp_measured[0]
    row[j + 1] = zmp_measured[1]
    row[j + 2] = normal_force_measured
    row[j + 3] = kinetic_energy_J
    row[j + 4] = push_power_W
    row[j + 5] = non_foot_contact
    j += 6
    for v in (joint_velocities, com_stiffness):
        for i in range(v.shape[0]):
            row[j] = v[i]
            j += 1
    fixed = j
    for i in range(site_ids.shape[0]):
        for a in range(3):
            row[j] = site_xpos[site_ids[i], a]
            j += 1
    for i in range(active_sites.shape[0]):
        for a in range(3):
            row[j + 3 * active_sites[i] + a] = forces_in_world[i, a]
    return fixed


@njit(cache=True)
def com_beyond_support_m(com: np.ndarray, site_xpos: np.ndarray, site_ids: np.ndarray,
                         group_in_contact: np.ndarray, group_start: np.ndarray,
                         group_stop: np.ndarray) -> float:
    """How far the CoM's ground projection lies outside the support [m]: the signed distance
    of ``com``'s (x, y) to the convex hull of the (x, y) of the contact sites of the groups
    in contact (``site_xpos[site_ids[group_start[g]:group_stop[g]]]`` for each ``g`` with
    ``group_in_contact[g]``); > 0 outside, <= 0 inside (minus the distance to the nearest
    edge), NaN with no group in contact or a CoM that is not finite. The hull is Andrew's
    monotone chain."""
    if not (np.isfinite(com[0]) and np.isfinite(com[1])):
        return np.nan
    n = 0
    for g in range(group_in_contact.shape[0]):
        if group_in_contact[g]:
            n += group_stop[g] - group_start[g]
    if n == 0:
        return np.nan
    pts = np.empty((n, 2))
    i = 0
    for g in range(group_in_contact.shape[0]):
        if group_in_contact[g]:
            for s in range(group_start[g], group_stop[g]):
                pts[i, 0] = site_xpos[site_ids[s], 0]
                pts[i, 1] = site_xpos[site_ids[s], 1]
                i += 1
    # sort by x then y (insertion sort: a few dozen points at most)
    for a in range(1, n):
        x, y = pts[a, 0], pts[a, 1]
        b = a - 1
        while b >= 0 and (pts[b, 0] > x or (pts[b, 0] == x and pts[b, 1] > y)):
            pts[b + 1, 0], pts[b + 1, 1] = pts[b, 0], pts[b, 1]
            b -= 1
        pts[b + 1, 0], pts[b + 1, 1] = x, y
    hull = np.empty((2 * n, 2))
    k = 0
    for rev in range(2):  # the lower chain, then the upper
        start = k
        for j in range(n):
            a = j if rev == 0 else n - 1 - j
            while k >= start + 2 and (
                    (hull[k - 1, 0] - hull[k - 2, 0]) * (pts[a, 1] - hull[k - 2, 1])
                    - (hull[k - 1, 1] - hull[k - 2, 1]) * (pts[a, 0] - hull[k - 2, 0])) <= 0.0:
                k -= 1
            hull[k, 0], hull[k, 1] = pts[a, 0], pts[a, 1]
            k += 1
        k -= 1  # each chain's last point is the other's first
    cx, cy = com[0], com[1]
    if k < 1:
        k = 1
    # the nearest point of the hull's boundary (a point or a segment when degenerate)
    best = np.inf
    outside = False
    for e in range(k):
        ax, ay = hull[e, 0], hull[e, 1]
        bx, by = hull[(e + 1) % k, 0], hull[(e + 1) % k, 1]
        ex, ey = bx - ax, by - ay
        length2 = ex * ex + ey * ey
        u = 0.0 if length2 == 0.0 else min(max(((cx - ax) * ex + (cy - ay) * ey) / length2,
                                               0.0), 1.0)
        dx, dy = cx - (ax + u * ex), cy - (ay + u * ey)
        best = min(best, np.sqrt(dx * dx + dy * dy))
        if ex * (cy - ay) - ey * (cx - ax) < 0.0:  # right of a counter-clockwise edge
            outside = True
    if k < 3:
        outside = True  # a point or a segment: nothing lies strictly inside
    return best if outside else -best
