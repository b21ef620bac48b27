"""The paper's closed-form distributor (eqs. 9-11, 16-18) and its misprints (docs/design.md)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qpforce import ContactProblem, ZMPOutsideSupportError, solvers
from qpforce.solvers import distribution_matrix, moment_distribution_matrix, right_pseudo_inverse

from ..helpers import double_support

PINV = solvers.make("pinv")




def single_support():
    return double_support()[:4]


COM = np.array([0.01, 0.005, 0.8])


@pytest.mark.parametrize("points", [single_support(), double_support()], ids=["alpha4", "alpha8"])
def test_sum_zmp_and_min_norm(points):
    zmp = points[:, :2].mean(axis=0) + np.array([0.012, -0.008])
    force = np.array([20.0, -15.0, 700.0])
    # CoM above the ZMP: the parallel forces then have no yaw moment to correct
    com = np.array([zmp[0], zmp[1], 0.8]) - force * 0.8 / force[2]
    com[2] = 0.8
    problem = ContactProblem(points, com, force, desired_zmp_in_world=zmp)
    f = PINV.distribute(problem).forces_in_world
    np.testing.assert_allclose(f.sum(axis=0), force, atol=1e-9)
    measured_zmp = (points[:, :2] * f[:, 2:3]).sum(axis=0) / f[:, 2].sum()  # eq. 8
    np.testing.assert_allclose(measured_zmp, zmp, atol=1e-12)
    # independent minimum-norm solve of eq. 9 per axis (eq. 11: A repeated per axis)
    a = distribution_matrix(points)
    for axis in range(3):
        rhs = force[axis] * np.array([zmp[0], zmp[1], 1.0])
        ref, *_ = np.linalg.lstsq(a, rhs, rcond=None)
        np.testing.assert_allclose(f[:, axis], ref, atol=1e-9)


def test_eq10_misprint_right_pseudo_inverse():
    """A_z^T (A_z^T A_z)^-1 as printed is singular for alpha > 3; the right one is exact."""
    a = distribution_matrix(double_support())
    assert np.linalg.matrix_rank(a.T @ a) == 3 < a.shape[1]  # printed form: not invertible
    pinv = right_pseudo_inverse(a)
    np.testing.assert_allclose(a @ pinv, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(pinv, np.linalg.pinv(a), atol=1e-10)


def test_eq17_misprint_moment_matrix():
    """B = [-y_1, x_1, ..., -y_a, x_a] over (f_x1, f_y1, ..., f_xa, f_ya) reproduces eq. 16."""
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(-0.2, 0.2, (8, 2)), np.zeros(8)])
    com = np.array([0.02, -0.01, 0.8])
    fxy = rng.normal(size=(8, 2))
    b = moment_distribution_matrix(pts, com)
    r = pts[:, :2] - com[:2]
    tau_16 = float(np.sum(r[:, 0] * fxy[:, 1] - r[:, 1] * fxy[:, 0]))  # eq. 16
    assert (b @ fxy.reshape(-1))[0] == pytest.approx(tau_16, abs=1e-12)
    # the printed row (x_S2 in the first pair) gives a different moment
    printed = b.copy()
    printed[0, 1] = r[1, 0]
    assert abs((printed @ fxy.reshape(-1))[0] - tau_16) > 1e-3


def test_yaw_moment_eq18_21_keeps_net_force():
    """Eq. 21 (f_S <- f_S + B^# tau_z): the yaw moment is produced and the net force kept."""
    pts = double_support()
    force = np.array([5.0, 3.0, 720.0])
    zmp = np.array([0.02, 0.0])
    base = PINV.distribute(ContactProblem(pts, COM, force, desired_zmp_in_world=zmp))
    tau_z = 12.5
    with_yaw = PINV.distribute(ContactProblem(pts, COM, force, np.array([0, 0, tau_z]), zmp))
    np.testing.assert_allclose(with_yaw.net_force, force, atol=1e-9)
    m0 = base.moment_about(pts, COM)
    m1 = with_yaw.moment_about(pts, COM)
    assert m1[2] - m0[2] == pytest.approx(tau_z, abs=1e-9)
    np.testing.assert_allclose(m1[:2], m0[:2], atol=1e-9)  # roll/pitch (the ZMP) untouched
    extra = with_yaw.forces_in_world - base.forces_in_world
    np.testing.assert_allclose(extra[:, 2], 0.0, atol=1e-12)  # horizontal forces only
    # minimum norm among {B f = tau, sum f = 0}: compare with lstsq on the stacked system
    b = moment_distribution_matrix(pts, COM)
    sums = np.zeros((2, 16))
    sums[0, 0::2] = 1
    sums[1, 1::2] = 1
    ref, *_ = np.linalg.lstsq(np.vstack([b, sums]), [tau_z, 0, 0], rcond=None)
    np.testing.assert_allclose(extra[:, :2].reshape(-1), ref, atol=1e-9)


def test_moment_request_equals_zmp_request():
    pts = double_support()
    force = np.array([10.0, -4.0, 700.0])
    zmp = np.array([0.03, -0.02])
    via_zmp = ContactProblem(pts, COM, force, desired_zmp_in_world=zmp)
    via_moment = ContactProblem(pts, COM, force, via_zmp.moment)
    np.testing.assert_allclose(via_moment.zmp, zmp, atol=1e-12)
    np.testing.assert_allclose(PINV.distribute(via_moment).forces_in_world,
                               PINV.distribute(via_zmp).forces_in_world, atol=1e-9)
    res = PINV.distribute(via_moment).wrench_residual(via_moment)
    np.testing.assert_allclose(res, 0.0, atol=1e-9)


def test_collinear_points_documented_behaviour():
    """A sole edge (rank-deficient A_z): exact on the segment, typed error off it."""
    pts = np.array([[0.1, 0.05, 0.0], [0.1, 0.0, 0.0], [0.1, -0.05, 0.0]])
    force = np.array([0.0, 0.0, 500.0])
    on = ContactProblem(pts, COM, force, desired_zmp_in_world=[0.1, 0.02])
    f = PINV.distribute(on).forces_in_world
    np.testing.assert_allclose(f.sum(axis=0), force, atol=1e-9)
    assert (pts[:, 1] * f[:, 2]).sum() / f[:, 2].sum() == pytest.approx(0.02)
    ref, *_ = np.linalg.lstsq(distribution_matrix(pts), 500 * np.array([0.1, 0.02, 1]), rcond=None)
    np.testing.assert_allclose(f[:, 2], ref, atol=1e-9)
    with pytest.raises(ZMPOutsideSupportError) as err:
        PINV.distribute(ContactProblem(pts, COM, force, desired_zmp_in_world=[0.12, 0.0]))
    assert err.value.distance_m == pytest.approx(0.02)


def test_zmp_outside_raises_with_evidence():
    pts = double_support()
    with pytest.raises(ZMPOutsideSupportError, match="outside the support polygon") as err:
        PINV.distribute(ContactProblem(pts, COM, [0, 0, 700.0], desired_zmp_in_world=[0.3, 0]))
    assert err.value.distance_m == pytest.approx(0.2)
    assert err.value.vertices.shape[1] == 2


def test_only_the_loops_truncated_zmp_skips_the_check():
    """A problem built by ``unchecked`` is checked too unless its builder says the ZMP was
    truncated into the support; the balance controller says so only when it is (checked
    against the hull on every problem of a pushed walk, blending included)."""
    pts = double_support()
    outside = ContactProblem.unchecked(pts, COM, np.array([0.0, 0.0, 700.0]), np.zeros(3),
                                       np.array([0.3, 0.0]), 1.0, 0.0)
    assert not outside.zmp_inside_support
    with pytest.raises(ZMPOutsideSupportError):
        PINV.distribute(outside)
    assert not ContactProblem(pts, COM, [0, 0, 700.0], desired_zmp_in_world=[0, 0]) \
        .zmp_inside_support

    import qpforce
    from qpforce import robots, scenarios
    from qpforce.comparisons.bench import _Recorder
    from qpforce.sim.plant import Push

    recorder = _Recorder(solvers.make("pinv"))
    qpforce.simulate(robots.load("model1"), scenarios.make_scenario("driven-walk"), recorder,
                     4.0, pushes=[Push(3.0, (0.0, 300.0, 0.0), 0.1)])
    flagged = [p for p in recorder.problems if p.zmp_inside_support]
    assert len(flagged) > 0.9 * len(recorder.problems)
    worst = max(p.support_polygon.signed_distance(p.zmp) for p in flagged)
    assert worst <= 1e-12


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(3, 10),
    seed=st.integers(0, 10_000),
    fz=st.floats(50, 2000),
    fx=st.floats(-200, 200),
    fy=st.floats(-200, 200),
    tau=st.floats(-50, 50),
)
def test_random_contact_sets_reproduce_wrench(n, seed, fz, fx, fy, tau):
    rng = np.random.default_rng(seed)
    pts = np.column_stack([rng.uniform(-0.3, 0.3, (n, 2)), np.zeros(n)])
    poly_center = pts[:, :2].mean(axis=0)
    problem = ContactProblem(pts, np.array([0, 0, 0.8]), [fx, fy, fz],
                             np.array([0, 0, tau]), desired_zmp_in_world=poly_center)
    d = PINV.distribute(problem)
    assert np.all(np.isfinite(d.forces_in_world))
    np.testing.assert_allclose(d.wrench_residual(problem), 0.0, atol=1e-7 * max(1.0, fz))


def test_nonnegative_region_bounds_corner_forces():
    """Inside the admissible region every closed-form normal force is >= 0; outside some are
    negative (the corners would pull)."""
    from qpforce.solvers.support import SupportPolygon

    pts = double_support()
    hull = SupportPolygon.from_points(pts)
    region = solvers.make("pinv", nonnegative_region=True).admissible_zmp_region(pts, hull)
    assert len(region.vertices) >= 3
    assert solvers.make("pinv").admissible_zmp_region(pts, hull) is hull  # off by default
    rng = np.random.default_rng(5)
    inside = outside = 0
    for _ in range(400):
        zmp = rng.uniform([-0.05, -0.105], [0.10, 0.105])
        f = PINV.distribute(ContactProblem(pts, COM, [0, 0, 700.0],
                                           desired_zmp_in_world=zmp)).forces_in_world
        if region.contains(zmp, tol=-1e-9):
            inside += 1
            assert f[:, 2].min() >= -1e-9
        elif not region.contains(zmp, tol=1e-6):
            outside += 1
            assert f[:, 2].min() < 0
    assert inside > 50 and outside > 50


def test_forces_beyond_floating_point_are_a_failed_solve_not_nan():
    """Points 1e200 m away: the closed form's products overflow; pinv says FAILED and hands
    back finite forces instead of NaN marked OPTIMAL."""
    from qpforce import ContactProblem, DistributionStatus, solvers

    pts = np.array([[0.1, 0.05, 0], [0.1, -0.05, 0], [-0.05, -0.05, 0], [-0.05, 0.05, 0.0]])
    problem = ContactProblem(pts * 1e200, np.array([0.0, 0.0, 0.8]), np.array([0, 0, 700.0]))
    result = solvers.make("pinv").distribute(problem)
    assert result.status == DistributionStatus.FAILED and result.info["nonfinite_solution"]
    assert np.all(np.isfinite(result.forces_in_world))
    normal = solvers.make("pinv").distribute(
        ContactProblem(pts, np.array([0.0, 0.0, 0.8]), np.array([0, 0, 700.0])))
    assert normal.status == DistributionStatus.OPTIMAL and "nonfinite_solution" not in normal.info


@pytest.mark.parametrize("com_z, lever_arm", [(-0.02, "-0.0225"), (-0.5, "-0.5025")])
def test_a_com_under_flat_contacts_is_refused_by_pinv_only(com_z, lever_arm):
    """A CoM under the soles (a CoM in another frame than the points) was distributed as if
    the robot stood on them. pinv's ZMP formulation refuses it, naming the heights; within
    MIN_LEVER_ARM_M (1 cm) of the plane is the plane's case it keeps (a robot down on its
    supports). The QPs take it (hands on a bar above the CoM), as pinv takes non-flat
    contacts above the CoM (hands on a table: the general closed form)."""
    from qpforce.errors import InvalidProblemError

    points = single_support()
    points[3, 2] = 0.01  # within the 2 cm of one plane: its mean height 2.5 mm
    problem = ContactProblem(points, [0.02, 0.055, com_z], [30.0, 0.0, 700.0])
    with pytest.raises(InvalidProblemError, match=rf"needs the CoM above the contacts' plane: "
                                                  rf"the CoM is at z = {com_z:g} m, the "
                                                  rf"contacts at z = 0 to 0.01 m \(their plane "
                                                  rf"at 0.0025 m\), so the ZMP's lever arm "
                                                  rf"c_z - z_g = {lever_arm} m puts the CoM "
                                                  rf"under them .* a QP distributor"):
        PINV.distribute(problem)
    for name in ("qp-pyramid", "socp-cone"):
        qp = solvers.make(name).distribute(problem)
        assert qp.status.value == "optimal"
        np.testing.assert_allclose(qp.wrench_residual(problem), 0.0, atol=1e-3)  # of 700 N
    for on_plane_z in (0.0025, -0.005):  # on the plane, 7.5 mm below it
        on_plane = ContactProblem(points, [0.02, 0.055, on_plane_z], [30.0, 0.0, 700.0])
        assert PINV.distribute(on_plane).status.value == "optimal"
    above = ContactProblem(np.vstack([single_support(), single_support() + [0, 0, 1.2]]),
                           COM, [30.0, 0.0, 700.0])
    assert PINV.distribute(above).info["general_contacts"] == "parallel"


def test_the_general_closed_form_says_when_its_contacts_cannot_give_the_wrench():
    """pinv's general closed form answered OPTIMAL for tilted normals or points at different
    heights whatever its wrench error; now OPTIMAL only within the QPs' default tolerance,
    else RELAXED, its errors in info checked against the forces' own sums here."""
    pinv = solvers.make("pinv", general_contacts=True)

    def own_errors(problem, result):
        f = result.forces_in_world
        net = f.sum(axis=0) - problem.force_in_world
        moment = np.cross(problem.points_in_world - problem.com_in_world, f).sum(axis=0) \
            - problem.moment
        return np.linalg.norm(net), np.linalg.norm(moment)

    # two points on a slightly tilted face cannot make a pitch moment about their line
    tilted = ContactProblem([[0, 0.1, 0], [0, -0.1, 0]], [0, 0, 0.8], [0, 0, 700.0],
                            moment_about_com_in_world=[0, 10.0, 0],
                            normals_in_world=[[0.01, 0, 1]] * 2)
    result = pinv.distribute(tilted)
    force_error, moment_error = own_errors(tilted, result)
    assert result.status.value == "relaxed" and moment_error > 1.0
    assert result.info["general_contacts"] == "minimum-norm"
    np.testing.assert_allclose([result.info["force_error_N"], result.info["moment_error_Nm"]],
                               [force_error, moment_error], rtol=1e-9)
    # the same face asked for a wrench its four corners can give: met, OPTIMAL
    corners = [[0.1, 0.05, 0], [0.1, -0.05, 0], [-0.05, 0.05, 0], [-0.05, -0.05, 0]]
    feasible = ContactProblem(corners, [0.02, 0, 0.8], [0, 0, 700.0],
                              moment_about_com_in_world=[0, 5.0, 0],
                              normals_in_world=[[0.01, 0, 1]] * 4)
    result = pinv.distribute(feasible)
    assert result.status.value == "optimal"
    assert max(own_errors(feasible, result)) < 1e-6 * 700
    # a sole on a 5 cm step beside the other: the parallel forces, OPTIMAL when met
    step = np.vstack([single_support(), single_support() + [0, -0.2, 0.05]])
    result = pinv.distribute(ContactProblem(step, COM, [0.0, 0.0, 700.0]))
    assert result.info["general_contacts"] == "parallel"
    errors = own_errors(ContactProblem(step, COM, [0.0, 0.0, 700.0]), result)
    assert (result.status.value == "optimal") == (errors[0] <= 0.7 and errors[1] <= 0.07)
