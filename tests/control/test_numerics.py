"""Per-tick arithmetic rewritten for speed gives numpy's results to the last bit.

The closed loop is chaotic in walking (a last-bit change in one tick's torque shows up as a
different step seconds later), so the fast paths must reproduce numpy's operations exactly,
not within a tolerance: each is checked with exact equality against the numpy expression it
replaces where numpy's result does not depend on the CPU, and against an independent
computation within rounding. numpy's small products and 2-norms go through SIMD kernels
chosen at run time (with fused multiply-adds on AVX-512 machines), so there its last bit
varies between CPUs; those are compared with numpy to within a few units in the last place.
"""

import math
import zlib

import numpy as np
import pinocchio as pin
import pytest

from qpforce.control.state import mujoco_to_pinocchio, quat_wxyz_to_rotation
from qpforce.control.torque import TorqueLayer
from qpforce.errors import InvalidProblemError
from qpforce.solvers.kernels import all_finite
from qpforce.solvers.problem import (
    COPLANAR_TOLERANCE_M,
    contact_plane,
    mean_height_m,
    numpy_sum,
    zmp_of_wrench,
)
from qpforce.solvers.support import SupportPolygon


@pytest.fixture
def rng(request: pytest.FixtureRequest) -> np.random.Generator:
    """A generator of its own for each test, seeded by the test's id: its draws do not
    depend on which tests ran before it in the same process (pytest-xdist distributes
    them), and each parametrized case draws its own values."""
    return np.random.default_rng([2026, zlib.crc32(request.node.nodeid.encode())])


@pytest.mark.parametrize("n", [1, 2, 7, 8, 9, 16, 23, 128, 129, 300])
def test_numpy_sum_is_numpys_pairwise_sum(n, rng):
    for _ in range(200):
        values = rng.normal(size=n) * 10.0 ** rng.uniform(-6, 6, size=n)
        assert numpy_sum(values) == float(np.add.reduce(values))
        assert numpy_sum(values[::3]) == float(np.add.reduce(values[::3]))
        points = rng.normal(size=(n, 3))
        assert mean_height_m(points) == float(points[:, 2].sum()) / n
        z = points[:, 2].tolist()
        assert contact_plane(points) == (float(points[:, 2].sum()) / n,
                                         max(z) - min(z) <= COPLANAR_TOLERANCE_M)
    assert numpy_sum(np.zeros(0)) == 0.0
    for z in ([np.nan, 0.0, 0.01], [0.0, np.nan, 0.05], [0.0, 0.05, np.nan]):
        points = np.zeros((3, 3))
        points[:, 2] = z
        assert contact_plane(points)[1] == (max(z) - min(z) <= COPLANAR_TOLERANCE_M)


def test_base_velocity_conversion_is_numpys_product(rng):
    """v[0:3] = R^T qvel[0:3]: numpy's product with the rotation matrix to a few ulp (its
    kernel's last bit varies by CPU), and pinocchio's quaternion rotation within rounding."""
    for _ in range(2000):
        qpos = rng.normal(size=19)
        qpos[3:7] /= np.linalg.norm(qpos[3:7])
        qvel = rng.normal(size=18) * 10.0 ** rng.uniform(-4, 4)
        q, v = mujoco_to_pinocchio(qpos, qvel)
        rotation = quat_wxyz_to_rotation(qpos[3:7])
        scale = np.abs(rotation).T @ np.abs(qvel[0:3])  # the sum of |products|
        assert np.all(np.abs(v[0:3] - rotation.T @ qvel[0:3]) <= 4 * np.spacing(scale))
        assert np.array_equal(v[3:], qvel[3:])
        assert np.array_equal(q, np.r_[qpos[0:3], qpos[4:7], qpos[3], qpos[7:]])
        w, x, y, z = qpos[3:7]
        expected = pin.Quaternion(w, x, y, z).toRotationMatrix().T @ qvel[0:3]
        np.testing.assert_allclose(v[0:3], expected, rtol=1e-12, atol=1e-12 * abs(qvel).max())
        out_q, out_v = np.empty(19), np.empty(18)
        q2, v2 = mujoco_to_pinocchio(qpos, qvel, out_q, out_v)
        assert q2 is out_q and v2 is out_v
        assert np.array_equal(q2, q) and np.array_equal(v2, v)


def _numpy_torques(site_jacobians, com_jacobian, forces, qd, damping, tau_a, limits):
    """Eq. 12 as numpy expressions: the torque layer's definition."""
    g = com_jacobian.T @ np.add.reduce(forces, axis=0)
    g -= site_jacobians.reshape(3 * len(forces), com_jacobian.shape[1]).T @ forces.reshape(-1)
    tau = g[6:] - damping * qd
    if tau_a is not None:
        tau += tau_a
    return np.clip(tau, -limits, limits), bool((np.abs(tau) > limits).any())


@pytest.mark.parametrize("alpha", [0, 1, 4, 8, 12])
def test_torque_kernel_is_the_numpy_expression(alpha, rng):
    """The compiled torque layer against numpy's expressions: its BLAS products to a few
    ulp (the last bit is the BLAS kernel's), the clip exactly, NaN and inf passed on."""
    nv = 18
    for trial in range(300):
        jac = rng.normal(size=(alpha, 3, nv))
        com_jac = rng.normal(size=(3, nv))
        forces = rng.normal(size=(alpha, 3)) * 300.0
        qd = rng.normal(size=nv - 6) * 3.0
        damping = np.abs(rng.normal(size=nv - 6))
        tau_a = None if trial % 3 == 0 else rng.normal(size=nv - 6) * 50.0
        limits = np.abs(rng.normal(size=nv - 6)) * 200.0
        limits[rng.integers(nv - 6)] = np.inf
        if trial % 5 == 1:
            qd[rng.integers(nv - 6)] = rng.choice([np.nan, np.inf, -np.inf])
        layer = TorqueLayer(damping, limits, nv)
        tau = layer.torques(jac, com_jac, forces, qd, tau_a)
        expected, saturated = _numpy_torques(jac, com_jac, forces, qd, damping, tau_a, limits)
        scale = np.abs(com_jac[:, 6:]).T @ np.abs(forces).sum(axis=0) + np.abs(
            jac.reshape(3 * alpha, nv)[:, 6:]).T @ np.abs(forces.reshape(-1)) \
            + damping * np.abs(qd) + (0 if tau_a is None else np.abs(tau_a))
        finite = np.isfinite(expected) & np.isfinite(scale)  # else clipped to a limit, or NaN
        assert np.array_equal(tau[~finite], expected[~finite], equal_nan=True)
        assert np.all(np.abs(tau[finite] - expected[finite]) <= 8 * np.spacing(scale[finite]))
        assert layer.saturated == int(saturated)
        unclipped = layer.torques(jac, com_jac, forces, qd, tau_a, clip=False)
        assert layer.saturated == int(saturated)
        assert np.all(np.abs(np.clip(unclipped, -limits, limits)[finite] - tau[finite])
                      <= 8 * np.spacing(scale[finite]))


def test_all_finite_is_isfinite_all(rng):
    for _ in range(3000):
        x = rng.normal(size=(rng.integers(1, 9), 3))
        if rng.random() < 0.5:
            x[rng.integers(len(x)), rng.integers(3)] = rng.choice([np.nan, np.inf, -np.inf])
        assert all_finite(x) == bool(np.isfinite(x).all())
        assert all_finite(x[:, ::2]) == bool(np.isfinite(x[:, ::2]).all())


def test_polygon_distance_outside_is_numpys_norm(rng):
    square = SupportPolygon(np.array([[0.0, 0.0], [0.2, 0.0], [0.2, 0.1], [0.0, 0.1]]))
    for _ in range(3000):
        p = rng.normal(size=2) * 0.3
        d = square.signed_distance(p)
        if d > 0.0:
            assert abs(d - float(np.linalg.norm(square.project(p) - p))) <= 2 * np.spacing(d)
            nearest = np.clip(p, [0.0, 0.0], [0.2, 0.1])  # an axis-aligned box's
            assert d == pytest.approx(float(np.hypot(*(nearest - p))), abs=1e-15)


def test_polygon_containment_fast_path_is_the_signed_distance_test():
    """``contains`` answers from the half-planes when the point is inside all of them, and
    from the signed distance otherwise: the same answer on random polygons, their vertices,
    boundary points and NaN."""
    rng = np.random.default_rng(11)
    for _ in range(5000):
        polygon = SupportPolygon.from_points(rng.normal(size=(rng.integers(3, 9), 2)) * 0.1)
        points = [*rng.normal(size=(4, 2)) * 0.1, polygon.vertices[0],
                  polygon.project(rng.normal(size=2)), np.array([np.nan, 0.0])]
        for point in points:
            for tol in (0.0, 1e-9):
                assert polygon.contains(point, tol) == (polygon.signed_distance(point) <= tol)


def test_contact_plane_is_the_problems_own_height_and_flatness():
    """The controller's one read of the heights gives the problem's ``ground_height_m`` and
    ``is_flat_ground`` exactly (heights spread around the coplanar tolerance)."""
    from qpforce.solvers.problem import COPLANAR_TOLERANCE_M, ContactProblem, contact_plane

    rng = np.random.default_rng(12)
    for _ in range(2000):
        points = rng.normal(size=(rng.integers(1, 12), 3)) * 0.1
        points[:, 2] = rng.uniform(0.0, 2.0 * COPLANAR_TOLERANCE_M, len(points))
        problem = ContactProblem(points, np.array([0.0, 0.0, 0.8]), np.array([0, 0, 700.0]))
        height, coplanar = contact_plane(points)
        assert height == mean_height_m(points) == problem.ground_height_m
        assert coplanar == problem.is_flat_ground


def _python_planes(vertices):
    """Edges, inward unit normals and offsets of a CCW polygon in Python floats."""
    verts = vertices.tolist()
    k = len(verts)
    edges = [(verts[(i + 1) % k][0] - x, verts[(i + 1) % k][1] - y)
             for i, (x, y) in enumerate(verts)]
    normals = []
    for ex, ey in edges:
        length = math.sqrt(ex * ex + ey * ey)
        normals.append((-ey / length, ex / length) if length else (math.nan, math.nan))
    planes = [(nx, ny, nx * x + ny * y) for (nx, ny), (x, y) in zip(normals, verts, strict=True)]
    return edges, planes


def test_compiled_hull_and_planes_are_the_python_ones():
    """The support polygon's hull (sort, chain, tolerance) and its half-planes are the
    Python-float computation's to the bit, on random, collinear, duplicated and grid points."""
    from qpforce.solvers.support import convex_hull_indices, python_hull_indices

    rng = np.random.default_rng(13)
    sets = [rng.normal(size=(rng.integers(2, 12), 2)) * 0.1 for _ in range(3000)]
    sets += [np.round(rng.normal(size=(rng.integers(2, 12), 2)), 1) for _ in range(1000)]  # ties
    sets += [np.array([[0.0, 0.0], [0.1, 0.0], [0.2, 0.0]]), np.zeros((3, 2)),
             np.array([[0.1, 0.2], [0.1, 0.2]])]  # a NaN: refused (tests/solvers/test_support)
    for points in sets:
        hull = convex_hull_indices(points)
        assert hull == python_hull_indices(points), points
        if len(hull) >= 3:
            polygon = SupportPolygon(points[hull])
            edges, planes = _python_planes(points[hull])
            assert polygon._edges.tolist() == [list(e) for e in edges]
            assert np.array_equal(np.array(polygon._halfplanes), np.array(planes),
                                  equal_nan=True)


@pytest.mark.parametrize("idx", [[6, 7, 8], [9], [7, 12], [6, 10, 11, 14]])
@pytest.mark.parametrize("terms", range(32))
def test_desired_wrench_kernel_is_the_numpy_expression(terms, idx, rng):
    """The compiled desired wrench (GAF, attitude PDs, torso torques, floating terms) against
    numpy's expressions of eqs. 13, 15, 19, 23, 24: elementwise exactly, the torso's
    Jacobian product to a few ulp (BLAS)."""
    from qpforce.control import gaf

    desired_wrench_into = gaf.desired_wrench_into

    nv, n = 18, 12
    idx = np.array(idx, dtype=np.int64)  # torso joints: three, one (numpy's dot), scattered
    for trial in range(25):
        gains = np.abs(rng.normal(size=(6, 3))) * 300.0
        gains[[0, 4]] *= -1.0
        vec = [rng.normal(size=3) * 10.0 ** rng.uniform(-18, 1) for _ in range(10)]
        com, vcom, w_base, w_torso, c_ref, v_ref, a_ref, w_ref, e_base, e_torso = vec
        jac = rng.normal(size=(3, nv))
        f_int = rng.normal(size=3) * 20.0 if trial % 2 else np.zeros(0)
        f_float, m_float = rng.normal(size=3) * 50.0, rng.normal(size=3) * 5.0
        t_float = rng.normal(size=n) * 10.0
        mass, fmin = 60.0, 117.0 if trial % 3 else 1e4
        force, moment, tau_a = np.empty(3), np.empty(3), np.empty(n)
        desired_wrench_into(terms, gains, com, vcom, w_base, w_torso, c_ref, v_ref, a_ref, w_ref,
                            e_base, e_torso, jac, idx, f_int, f_float, m_float, t_float, mass,
                            fmin, force, moment, tau_a)
        m_ref = gains[0] * e_base - gains[1] * w_base if terms & gaf.WRENCH_BASE else np.zeros(3)
        f_u = -gains[2] * (com - c_ref) - gains[3] * (vcom - v_ref) if terms & gaf.WRENCH_COM_PD \
            else np.zeros(3)
        if len(f_int):
            f_u = f_u + f_int
        ta = np.zeros(n)
        if terms & gaf.WRENCH_TORSO:
            m_t = gains[4] * e_torso - gains[5] * (w_torso - w_ref)
            ta[idx - 6] = m_t @ jac[:, idx]
        f_ref = f_u.copy()
        f_ref[2] += mass * 9.81
        if terms & gaf.WRENCH_FLOATING:
            m_ref = m_ref + m_float
            ta += t_float
        if terms & gaf.WRENCH_FEEDFORWARD:
            f_ref += mass * a_ref
        if terms & gaf.WRENCH_FLOATING:
            f_ref += f_float
        f_ref[2] = max(f_ref[2], fmin)
        assert np.array_equal(moment, m_ref)
        assert np.array_equal(force, f_ref)
        scale = np.abs(t_float) + (np.abs(gains[4] * e_torso) + np.abs(gains[5] * (
            w_torso - w_ref))) @ np.abs(jac)[:, 6:]
        assert np.all(np.abs(tau_a - ta) <= 8 * np.spacing(scale))


def test_zmp_kernel_is_the_python_float_formula(rng):
    """zmp_of_wrench (compiled) against its formula in Python floats, bit for bit, and the
    compiled inside test against SupportPolygon.contains (points on and near edges too)."""
    from qpforce.control.zmp import zmp_inside_into
    from qpforce.solvers.problem import zmp_of_wrench

    for _ in range(3000):
        c, f, m = rng.normal(size=3), rng.normal(size=3) * 100.0, rng.normal(size=3) * 10.0
        f[2] = abs(f[2]) + 1e-3
        ground = float(rng.normal() * 0.1)
        (cx, cy, cz), (fx, fy, fz), (mx, my, _) = c.tolist(), f.tolist(), m.tolist()
        h = cz - ground
        expected = [cx - (h * fx + my) / fz, cy - (h * fy - mx) / fz]
        zmp = zmp_of_wrench(c, f, m, ground)
        assert zmp.tolist() == expected
        assert zmp_of_wrench(c.tolist(), f.tolist(), m.tolist(), ground).tolist() == expected
        polygon = SupportPolygon.from_points(rng.normal(size=(6, 2)) * 0.1 + zmp)
        if polygon.halfplanes is None:
            continue
        vertex = polygon.vertices[rng.integers(len(polygon.vertices))]
        for shift in (np.zeros(3), np.r_[vertex - zmp, 0.0]):
            c2 = c + shift  # moves the ZMP by the shift: onto a vertex (within rounding)
            out = np.empty(2)
            inside = zmp_inside_into(c2, f, m, ground, *polygon.halfplanes, out)
            assert out.tolist() == zmp_of_wrench(c2, f, m, ground).tolist()
            assert inside == all(nx * out[0] + ny * out[1] - off >= 0.0 for (nx, ny), off in
                                 zip(*polygon.halfplanes, strict=True))
            if inside:
                assert polygon.contains(out, tol=0.0)
    with pytest.raises(InvalidProblemError, match="positive normal force"):
        zmp_of_wrench(np.zeros(3), np.zeros(3), np.zeros(3), 0.0)


def test_relative_rotation_is_numpys_product(rng):
    """R R_ref^T compiled against numpy's product (to a few ulp: BLAS's last bit) for C and
    Fortran-ordered rotations, and a rotation itself (orthonormal, det 1)."""
    from qpforce.control.attitude import orientation_error, relative_rotation

    for trial in range(3000):
        a = pin.rpy.rpyToMatrix(*rng.uniform(-3.0, 3.0, 3))
        b = pin.rpy.rpyToMatrix(*rng.uniform(-3.0, 3.0, 3))
        if trial % 3 == 0:
            b = np.asfortranarray(b)
        r = relative_rotation(a, b)
        assert np.all(np.abs(r - a @ b.T) <= 4 * np.spacing(1.0))
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
        assert abs(np.linalg.det(r) - 1.0) < 1e-12
        np.testing.assert_allclose(orientation_error(a, b), pin.log3(a @ b.T), atol=1e-12)
    assert np.allclose(orientation_error(np.eye(3).tolist(), np.eye(3).tolist()), 0.0)


def _numpy_floating_terms(kin, robot, targets, v):
    """Eqs. 14, 15, 20 as numpy expressions: the compiled floating terms' reference."""
    from qpforce.control.attitude import orientation_error
    from qpforce.control.floating import PAPER_FLOATING_GAINS

    force_sum, moment, tau = np.zeros(3), np.zeros(3), np.zeros(robot.n_joints)
    scale = np.zeros(robot.n_joints)
    for target in targets:
        sl = robot.group_slices[target.group]
        position = kin.site_positions[sl].mean(axis=0)
        jacobian = kin.site_jacobians[sl].mean(axis=0)
        gains = target.gains or PAPER_FLOATING_GAINS
        f = gains.neg_kp_per_axis * (position - np.asarray(target.position, float)) \
            - gains.kd_per_axis * (jacobian @ v - np.asarray(target.velocity, float))
        if target.feedforward_force is not None:
            f = f + np.asarray(target.feedforward_force, float)
        lever = jacobian[:, 6:] - kin.com_jacobian[:, 6:]
        tau += lever.T @ f
        scale += np.abs(lever).T @ np.abs(f)
        if target.compensate_force:
            force_sum += f
        if target.compensate_moment:
            moment += np.cross(position - kin.com, f)
        if target.rotation is not None:
            rotation, omega, ang_jac = kin.group_frame(target.group, v)
            o = target.orientation_gains
            m = o.neg_kp_per_axis * orientation_error(rotation, target.rotation) \
                - o.kd_per_axis * omega
            tau += ang_jac[:, 6:].T @ m
            scale += np.abs(ang_jac[:, 6:]).T @ np.abs(m)
            if target.compensate_moment:
                moment += m
    return force_sum, moment, tau, scale


def test_floating_terms_kernel_is_the_numpy_expression(model1, rng):
    """The compiled floating points (swing feet, hands) against numpy's expressions of
    eqs. 14, 15, 20 with and without orientation, feed-forward and compensation, targets as
    lists too: to a few ulp (the centroid's mean, BLAS products)."""
    from qpforce.control.floating import FloatingPointTarget, floating_terms
    from qpforce.control.gains import PDGains
    from qpforce.control.kinematics import Kinematics

    kin = Kinematics(model1)
    for trial in range(200):
        q = pin.randomConfiguration(model1.model, -np.ones(model1.nq), np.ones(model1.nq))
        v = rng.normal(size=model1.nv)
        kin.update(q, v)
        targets = []
        for group, flag in (("right_foot", trial % 2), ("left_foot", trial % 3 == 0)):
            rotation = pin.rpy.rpyToMatrix(*rng.uniform(-1, 1, 3)) if trial % 4 else None
            position = rng.normal(size=3) * 0.3
            targets.append(FloatingPointTarget(
                group, position.tolist() if trial % 5 == 0 else position,
                velocity=rng.normal(size=3), rotation=rotation,
                gains=PDGains(*np.abs(rng.normal(size=2)) * 1000) if flag else None,
                feedforward_force=rng.normal(size=3) * 10 if trial % 3 == 1 else None,
                compensate_force=bool(flag), compensate_moment=not flag))
        terms = floating_terms(kin, model1, tuple(targets), v)
        force_sum, moment, tau, scale = _numpy_floating_terms(kin, model1, targets, v)
        for got, want in ((terms.force_sum, force_sum), (terms.moment_about_com, moment)):
            np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-12)
        assert np.all(np.abs(terms.torques - tau) <= 16 * np.spacing(scale + 1e-300))
        for target in targets:
            sl = model1.group_slices[target.group]
            np.testing.assert_allclose(terms.positions[target.group],
                                       kin.site_positions[sl].mean(axis=0), rtol=0, atol=1e-15)


def test_swc_scalar_helpers_are_numpys(rng):
    """SWC's compiled centroid and stride speed, the torso rule's pelvis tilt: numpy's
    sum / n, np.hypot and the 3-vector norm, bit for bit (and the centroid within rounding of
    the mean)."""
    from qpforce.control.swc import _hypot, centroid
    from qpforce.control.torso_reference import _pelvis_tilt

    for _ in range(3000):
        points = rng.normal(size=(9, 3)) * 10.0 ** rng.uniform(-3, 1)
        start = int(rng.integers(0, 8))
        stop = int(rng.integers(start + 1, 10))
        assert np.array_equal(centroid(points, start, stop),
                              points[start:stop].sum(axis=0) / (stop - start))
        x, y = rng.normal(size=2) * 10.0 ** rng.uniform(-6, 2, 2)
        assert _hypot(float(x), float(y)) == float(np.hypot(x, y))
        rotation = pin.rpy.rpyToMatrix(*rng.uniform(-2, 2, 3))
        (ax, ay), sin_tilt, tilt = _pelvis_tilt(rotation)
        z = rotation[:, 2]
        axis = np.array([-z[1], z[0], 0.0])
        assert (ax, ay) == (axis[0], axis[1])
        assert sin_tilt == float(np.linalg.norm(axis))
        assert tilt == math.atan2(float(np.linalg.norm(axis)), float(z[2]))
        np.testing.assert_allclose(tilt, np.arccos(np.clip(z[2], -1, 1)), atol=1e-7)


def test_torso_joint_load_is_the_numpy_expression(model1, rng):
    from qpforce import solvers
    from qpforce.control.balance import BalanceController, BalanceReference
    from qpforce.control.state import RobotState

    ctrl = BalanceController(model1, solvers.make("pinv"))
    assert ctrl.torso_joint_load() == 0.0
    state = RobotState(pin.neutral(model1.model), rng.normal(size=model1.nv), 0.0)
    for _ in range(50):
        state.v[:] = rng.normal(size=model1.nv) * 5
        tau = ctrl.compute(state, BalanceReference(com_position=np.array([0.0, 0.0, 0.7])))
        idx = ctrl._torso_joint_indices
        assert ctrl.torso_joint_load() == float(
            np.max(np.abs(tau[idx]) / model1.torque_limits_Nm[idx]))


def test_the_compiled_paths_refuse_bad_shapes(model1):
    """The kernels do not check their indices: their Python entry points do, with typed
    errors naming what was expected."""
    from qpforce.control.floating import FloatingPointTarget, floating_terms
    from qpforce.control.kinematics import Kinematics
    from qpforce.errors import ConfigError, InvalidProblemError
    from qpforce.solvers.problem import zmp_of_wrench

    nv, n = model1.nv, model1.n_joints
    layer = TorqueLayer(model1.damping_Nms, model1.torque_limits_Nm, nv)
    good = (np.zeros((2, 3, nv)), np.zeros((3, nv)), np.zeros((2, 3)))
    assert np.all(np.isfinite(layer.torques(*good, np.zeros(n))))
    for bad in ((np.zeros((3, 3, nv)),) + good[1:], (good[0], np.zeros((3, nv - 1)), good[2]),
                good[:2] + (np.zeros((2, 2)),), good[:2] + (np.zeros(6),)):
        with pytest.raises(ConfigError, match="torque layer"):
            layer.torques(*bad, np.zeros(n))
        with pytest.raises(ConfigError, match="torque layer"):
            layer.contact_torques(*bad)
    with pytest.raises(ConfigError, match="joint velocities"):
        layer.torques(*good, np.zeros(n - 1))
    with pytest.raises(ConfigError, match="nv - 6"):
        TorqueLayer(model1.damping_Nms[:-1], model1.torque_limits_Nm, nv)
    with pytest.raises(InvalidProblemError, match="force must be 3 numbers"):
        zmp_of_wrench(np.zeros(3), np.zeros(2), np.zeros(3), 0.0)
    with pytest.raises(InvalidProblemError, match=r"\(alpha >= 1, 3\)"):
        contact_plane(np.zeros((4, 2)))
    with pytest.raises(InvalidProblemError, match=r"\(alpha >= 1, 3\)"):
        contact_plane(np.zeros((0, 3)))
    kin = Kinematics(model1)
    kin.update(pin.neutral(model1.model), np.zeros(nv))
    for bad in (np.zeros(2), None, "x"):
        with pytest.raises(ConfigError, match="position of 'right_foot' must be 3 numbers"):
            floating_terms(kin, model1, (FloatingPointTarget("right_foot", bad),), np.zeros(nv))
    from qpforce.control.zmp import truncate_to_support
    square = SupportPolygon.from_points(np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]]))
    with pytest.raises(InvalidProblemError, match="the CoM must be 3 numbers"):
        truncate_to_support(np.array([0.5, 0.5]), np.array([0, 0, 10.0]), np.zeros(3), square,
                            0.0)
    terms = floating_terms(kin, model1, (FloatingPointTarget("right_foot", [0, 0, 0],
                                                             velocity=[0, 0, 1]),), np.zeros(nv))
    assert np.all(np.isfinite(terms.torques))


def test_the_yaw_bounds_shortcut_is_exact(rng):
    """bound_yaw_moment's compiled lower bound of the torsional limit returns a demand within
    it unchanged: the same result (value, sign of zero, type) as clipping to the exact limit,
    and the limit itself an independent mean of distances."""
    from qpforce.control.zmp import bound_yaw_moment, torsional_friction_limit

    for trial in range(20000):
        pts = rng.normal(size=(int(rng.integers(1, 9)), 3)) * 0.1
        zmp = rng.normal(size=2) * 0.1
        if trial % 997 == 0:
            zmp[0] = np.nan
        fz, mu = float(rng.normal() * 500 + 300), float(abs(rng.normal()))
        fraction = float(rng.choice([1.0, 0.5, 0.0, np.inf]))
        m = np.float64(-0.0) if trial % 101 == 0 else np.float64(
            rng.normal() * 10.0 ** rng.uniform(-3, 2))
        got = bound_yaw_moment(m, pts, zmp, fz, mu, fraction)
        limit = fraction * torsional_friction_limit(pts, zmp, fz, mu) \
            if not math.isinf(fraction) else math.inf
        want = m if math.isinf(fraction) else min(max(m, -limit), limit)
        assert (got == want or (np.isnan(got) and np.isnan(want))) \
            and math.copysign(1, got) == math.copysign(1, want) and type(got) is type(want)
        if fz > 0 and mu > 0 and not np.isnan(zmp[0]):
            rho = np.mean(np.hypot(pts[:, 0] - zmp[0], pts[:, 1] - zmp[1]))
            np.testing.assert_allclose(torsional_friction_limit(pts, zmp, fz, mu),
                                       mu * fz * rho, rtol=1e-12)


def _truncation_reference(com, force, moment, polygon, ground):
    """Footnote 2 step by step with the public pieces: the ZMP of the wrench, inside the
    polygon (no tolerance) or projected onto it, F_xy through the projection."""
    from qpforce.control.zmp import horizontal_force_through

    zmp = zmp_of_wrench(com, force, moment, ground)
    projected = polygon.project(zmp)
    if np.hypot(*(projected - zmp)) <= 0.0:
        return zmp, force, False
    out = force.copy()
    out[:2] = horizontal_force_through(com, force[2], moment, projected, ground)
    return projected, out, True


def test_the_compiled_truncation_is_footnote_2_step_by_step(rng):
    """truncate_to_support (one compiled call for polygons) against the reference, bit for
    bit: random wrenches about random polygons, ZMPs inside, outside, on a vertex and on an
    edge; a CoM on the contact plane is refused (no F_xy moves the ZMP)."""
    from qpforce.control.zmp import truncate_to_support

    for trial in range(4000):
        n = int(rng.integers(3, 9))
        polygon = SupportPolygon.from_points(rng.normal(size=(n, 2)) * 0.1)
        if polygon.halfplanes is None:
            continue
        com = np.array([*(rng.normal(size=2) * 0.1), 0.8 + rng.normal() * 0.1])
        force = np.array([*(rng.normal(size=2) * 300), rng.uniform(100.0, 1300.0)])  # F_z > 0
        moment = rng.normal(size=3) * 30
        ground = float(rng.normal() * 0.01)
        if trial % 50 == 0:  # the wrench through a vertex: its ZMP on the boundary
            vertex = polygon.vertices[0]
            moment = np.zeros(3)
            force[:2] = (com[:2] - vertex) * force[2] / (com[2] - ground)
        got = truncate_to_support(com, force, moment, polygon, ground)
        want = _truncation_reference(com, force, moment, polygon, ground)
        assert got[2] == want[2]
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
    square = SupportPolygon.from_points(np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]]))
    with pytest.raises(InvalidProblemError, match="the CoM is on the contact plane"):
        truncate_to_support(np.array([2.0, 0.5, 0.0]), np.array([0.0, 0.0, 10.0]),
                            np.zeros(3), square, 0.0)
