"""Non-coplanar contacts with their own normals: feet on the floor, hands on a wall/table."""

import numpy as np
import pytest

from qpforce import ContactProblem, DistributionStatus, solvers
from qpforce.solvers.backends import available_backends
from qpforce.solvers.pinv import minimum_norm_forces

from ..helpers import double_support

QP_BACKENDS = [name for name, ok in available_backends().items() if ok]
COM = np.array([0.05, 0.0, 0.78])


def _wall_problem(mu=0.6, force=(60.0, 0.0, 736.0)):
    """Both feet on the floor and two 4-point hands on a wall at x = 0.45 (normal -x)."""
    hands = np.array([[0.45, y + dy, 1.0 + dz] for y in (0.25, -0.25)
                      for dy, dz in ((0.03, 0.03), (-0.03, 0.03), (-0.03, -0.03), (0.03, -0.03))])
    points = np.vstack([double_support(), hands])
    normals = np.vstack([np.tile([0.0, 0.0, 1.0], (8, 1)), np.tile([-1.0, 0.0, 0.0], (8, 1))])
    return ContactProblem(points, COM, force, np.array([0.0, 0.0, 0.0]), mu=mu,
                          normals_in_world=normals)


def _independent_wrench(points, forces, com):
    moment = sum(np.cross(p - com, f) for p, f in zip(points, forces, strict=True))
    return np.concatenate([forces.sum(axis=0), moment])


def _cone_residual(forces, normals, mu):
    """max over points of |f_t| - mu f_n (<= 0 inside every cone), and min f_n."""
    fn = np.einsum("ij,ij->i", forces, normals)
    ft = np.linalg.norm(forces - fn[:, None] * normals, axis=1)
    return float(np.max(ft - mu * fn)), float(fn.min())


def test_minimum_norm_forces_match_an_independent_pseudo_inverse(rng):
    points = rng.uniform(-0.3, 0.3, (10, 3))
    com = np.array([0.0, 0.0, 0.8])
    force, moment = rng.normal(size=3) * 100, rng.normal(size=3) * 10
    rows = []
    for p in points:  # build G column block by column block: f -> (f, (p - c) x f)
        block = np.zeros((6, 3))
        for k in range(3):
            e = np.eye(3)[k]
            block[:3, k], block[3:, k] = e, np.cross(p - com, e)
        rows.append(block)
    g = np.hstack(rows)
    expected = (np.linalg.pinv(g) @ np.concatenate([force, moment])).reshape(-1, 3)
    got = minimum_norm_forces(points, com, force, moment)
    np.testing.assert_allclose(got, expected, atol=1e-9)
    np.testing.assert_allclose(_independent_wrench(points, got, com),
                               np.concatenate([force, moment]), atol=1e-8)


def test_pinv_generalizes_to_a_wall_and_fits_the_wrench():
    problem = _wall_problem()
    d = solvers.make("pinv").distribute(problem)
    assert d.info.get("general_contacts")
    np.testing.assert_allclose(
        _independent_wrench(problem.points_in_world, d.forces_in_world, COM),
        np.concatenate([problem.force_in_world, problem.moment]), atol=1e-8)


@pytest.mark.parametrize("name", ["qp-unilateral", "qp-pyramid", "socp-cone"])
def test_constrained_distributors_respect_each_contacts_own_cone(name):
    # more horizontal force than the floor's friction (0.3 x 736 N) can give: the wall has to
    # carry the rest through its normals
    problem = _wall_problem(mu=0.3, force=(-300.0, 40.0, 736.0))
    d = solvers.make(name, min_normal_force_N=1.0).distribute(problem)
    assert d.status in (DistributionStatus.OPTIMAL, DistributionStatus.INACCURATE)
    normals = problem.normals_in_world
    fn = np.einsum("ij,ij->i", d.forces_in_world, normals)
    assert fn.min() >= 1.0 - 1e-6, fn
    if name != "qp-unilateral":
        worst, _ = _cone_residual(d.forces_in_world, normals, 0.3)
        assert worst <= 1e-6 * np.linalg.norm(d.forces_in_world)
    if name != "qp-unilateral":  # (without friction bounds the floor may carry it all)
        assert d.forces_in_world[8:, 0].sum() < -300.0 + 0.3 * 736.0
    np.testing.assert_allclose(
        _independent_wrench(problem.points_in_world, d.forces_in_world, COM)[:3],
        problem.force_in_world, atol=0.05 * 736)


@pytest.mark.parametrize("backend", QP_BACKENDS)
def test_backends_agree_on_tilted_normals(backend):
    problem = _wall_problem(mu=0.3, force=(-150.0, 40.0, 736.0))
    reference = solvers.make("qp-pyramid/proxqp").distribute(problem).forces_in_world
    # accuracy, not real time: without the 5 ms loop cap a loaded machine cannot cut OSQP short
    got = solvers.make(f"qp-pyramid/{backend}", time_limit_s=5.0, max_iter=100000) \
        .distribute(problem).forces_in_world
    np.testing.assert_allclose(got, reference, atol=1e-5 * np.abs(reference).max())


def test_many_faced_pyramid_converges_to_the_cone_on_tilted_normals():
    problem = _wall_problem(mu=0.3, force=(-150.0, 40.0, 736.0))
    cone = solvers.make("socp-cone").distribute(problem).forces_in_world
    gaps = [np.abs(solvers.make("qp-pyramid", faces=k, pyramid="outer").distribute(problem)
                   .forces_in_world - cone).max() for k in (4, 16, 64)]
    assert gaps[2] < gaps[0] and gaps[2] < 0.01 * np.abs(cone).max(), gaps


def test_flat_ground_with_explicit_up_normals_is_unchanged():
    base = _wall_problem()
    flat = ContactProblem(double_support(), COM, [20.0, 5.0, 736.0], np.zeros(3),
                          np.array([0.02, 0.0]))
    up = ContactProblem(double_support(), COM, [20.0, 5.0, 736.0], np.zeros(3),
                        np.array([0.02, 0.0]), normals_in_world=np.tile([0, 0, 2.0], (8, 1)))
    assert base.contact_frames is not None and up.contact_frames is None
    for name in ("pinv", "qp-pyramid/daqp", "socp-cone"):
        np.testing.assert_allclose(solvers.make(name).distribute(up).forces_in_world,
                                   solvers.make(name).distribute(flat).forces_in_world,
                                   atol=1e-9)


def _table_problem(force=(25.0, -10.0, 736.0), line_point=(0.06, 0.01, -0.4)):
    """Feet and hands on a table 0.92 m high; the wrench's line of action passes through
    CoM + line_point (a moment perpendicular to F, no yaw)."""
    moment = np.cross(line_point, force)
    hands = np.array([[0.36, y + dy, 0.92] for y in (0.22, -0.22) for dy in (0.03, -0.03)])
    points = np.vstack([double_support(), hands])
    return ContactProblem(points, COM, force, moment)


def test_parallel_forces_on_a_table_fit_the_wrench_without_internal_squeeze():
    problem = _table_problem()
    d = solvers.make("pinv").distribute(problem)
    assert d.info["general_contacts"] == "parallel"
    f = d.forces_in_world
    np.testing.assert_allclose(_independent_wrench(problem.points_in_world, f, COM),
                               np.concatenate([problem.force_in_world, problem.moment]),
                               atol=1e-8)
    # every force parallel to F: one friction ratio everywhere, no squeezing pair
    np.testing.assert_allclose(np.cross(f, problem.force_in_world), 0.0, atol=1e-9)
    assert np.all(f[:, 2] > 0)


def test_parallel_forces_reduce_to_the_paper_on_a_plane():
    from qpforce.solvers.pinv import closed_form_forces, parallel_forces

    pts = double_support()
    zmp = np.array([0.03, -0.02])
    r = np.array([zmp[0] - COM[0], zmp[1] - COM[1], -COM[2]])
    for force, yaw in (([0.0, 0.0, 736.0], 0.0), ([30.0, -20.0, 736.0], 6.0)):
        force = np.array(force)
        paper, _ = closed_form_forces(pts, COM, force, zmp, yaw)
        moment = np.cross(r, force)
        moment[2] = yaw  # the paper's request: ZMP (roll/pitch) and the total yaw moment
        np.testing.assert_allclose(parallel_forces(pts, COM, force, moment), paper, atol=1e-9)


@pytest.mark.parametrize("name", ["qp-pyramid/daqp", "socp-cone"])
def test_qps_on_a_table_equal_the_closed_form_when_nothing_is_active(name):
    problem = _table_problem()
    np.testing.assert_allclose(solvers.make(name).distribute(problem).forces_in_world,
                               solvers.make("pinv").distribute(problem).forces_in_world,
                               rtol=1e-6, atol=1e-5)
