"""Solver equivalence: every formulation x backend against pinv and against each other."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qpforce import ContactProblem, DistributionStatus, InvalidOptionError, solvers
from qpforce.solvers.backends import available_backends
from qpforce.solvers.formulation import ConstraintCache, build, reference_forces

from ..helpers import double_support

QP_BACKENDS = [name for name, ok in available_backends().items() if ok]
FAST = [b for b in ("proxqp", "daqp", "osqp") if b in QP_BACKENDS]
FORMULATIONS = ["qp-unilateral", "qp-pyramid"]


feet = double_support


def make_qp(name: str, **options):
    """A convex distributor with a generous solve time limit: the 5 ms real-time default can
    be hit when a loaded test machine deschedules the process (a first solve, set-up
    included, failed so at 0 iterations), which is not what these tests are about."""
    return solvers.make(name, **{"time_limit_s": 1.0, **options})


COM = np.array([0.01, 0.0, 0.79])


def interior_problem(mu=1.0):
    """Closed form well inside every constraint: no inequality active."""
    return ContactProblem(feet(), COM, [10.0, -5.0, 736.0], np.array([0, 0, 1.5]),
                          np.array([0.02, 0.01]), mu=mu)


def edge_problem(mu=0.3):
    """ZMP near the outer edge, large horizontal force: pinv pulls and slides."""
    return ContactProblem(feet(), COM, [180.0, 120.0, 736.0], np.array([0, 0, 5.0]),
                          np.array([0.085, 0.09]), mu=mu)


@pytest.mark.parametrize("backend", QP_BACKENDS)
@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_unconstrained_equals_pinv(formulation, backend):
    problem = interior_problem()
    ref = solvers.make("pinv").distribute(problem).forces_in_world
    d = make_qp(f"{formulation}/{backend}").distribute(problem)
    assert d.status == DistributionStatus.OPTIMAL
    rel = np.abs(d.forces_in_world - ref).max() / np.abs(ref).max()
    tol = 1e-6 if backend not in ("clarabel", "qpsolvers:clarabel") else 5e-6
    assert rel <= tol, rel


def test_socp_unconstrained_equals_pinv():
    problem = interior_problem()
    ref = solvers.make("pinv").distribute(problem).forces_in_world
    d = make_qp("socp-cone").distribute(problem)
    assert np.abs(d.forces_in_world - ref).max() / np.abs(ref).max() <= 5e-6


def _check_constraints(problem, forces, kind, faces=4, inner=True):
    fmin = problem.min_normal_force_N
    assert forces[:, 2].min() >= fmin - 1e-7
    # relative to the solution, with a floor at rounding level of the problem's force: a
    # solution of ~1e-15 N (the wrench unreachable) may not violate by 1e-21 N, 1e-13 may
    norm = max(np.linalg.norm(forces), 1e-9 * np.linalg.norm(problem.force_in_world))
    mu = problem.mu
    if kind == "cone":
        assert np.max(np.linalg.norm(forces[:, :2], axis=1) - mu * forces[:, 2]) <= 1e-6 * norm
    elif kind == "pyramid":
        mu_k = mu * np.cos(np.pi / faces) if inner else mu
        t = 2 * np.pi * np.arange(faces) / faces
        faces_val = forces[:, :1] * np.cos(t) + forces[:, 1:2] * np.sin(t) - mu_k * forces[:, 2:]
        assert faces_val.max() <= 1e-6 * norm
        if inner:  # inner pyramid lies inside the true cone
            assert np.max(np.linalg.norm(forces[:, :2], axis=1) - mu * forces[:, 2]) <= 1e-6 * norm


@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_backends_agree_on_constrained_problem(formulation):
    problem = edge_problem()
    pinv = solvers.make("pinv").distribute(problem).forces_in_world
    assert pinv[:, 2].min() < 0 or formulation == "qp-unilateral"  # pinv pulls somewhere
    results = {}
    for backend in QP_BACKENDS:
        d = make_qp(f"{formulation}/{backend}").distribute(problem)
        assert d.status in (DistributionStatus.OPTIMAL, DistributionStatus.RELAXED,
                            DistributionStatus.INACCURATE), backend
        # RELAXED exactly when the net wrench (summed here) misses the request
        residual = d.wrench_residual(problem)
        missed = np.linalg.norm(residual[:3]) > 1e-3 * 736.0 * 1.0001 \
            or np.linalg.norm(residual[3:]) > 1e-3 * 736.0 * 0.1 * 1.0001
        assert (d.status == DistributionStatus.RELAXED) == missed, (backend, residual)
        _check_constraints(problem, d.forces_in_world, formulation.split("-")[1])
        results[backend] = d.forces_in_world
    ref = results[QP_BACKENDS[0]]
    scale = np.abs(ref).max()
    for backend, f in results.items():
        assert np.abs(f - ref).max() / scale <= 1e-5, backend


def test_cone_holds_and_pyramids_converge_to_cone():
    problem = edge_problem()
    cone = make_qp("socp-cone").distribute(problem).forces_in_world
    _check_constraints(problem, cone, "cone")
    gaps = []
    for faces in (4, 8, 16, 32, 64, 128):
        d = make_qp("qp-pyramid/proxqp", faces=faces).distribute(problem)
        _check_constraints(problem, d.forces_in_world, "pyramid", faces)
        gaps.append(np.abs(d.forces_in_world - cone).max())
    assert gaps[-1] < 0.01 * gaps[0]
    # from 32 faces on within 0.5 % of |F| (the fit's optimum moves with the facets)
    assert max(gaps[3:]) < 0.005 * np.linalg.norm(problem.force_in_world)


def test_outer_pyramid_admits_sqrt2_mu():
    problem = ContactProblem(feet()[:1], COM, [400.0, 400.0, 500.0], mu=0.5,
                             desired_zmp_in_world=feet()[0, :2])
    inner = make_qp("qp-pyramid/proxqp").distribute(problem).forces_in_world[0]
    outer_d = make_qp("qp-pyramid/proxqp", pyramid="outer")
    outer = outer_d.distribute(problem).forces_in_world[0]
    ratio_inner = np.linalg.norm(inner[:2]) / inner[2]
    ratio_outer = np.linalg.norm(outer[:2]) / outer[2]
    assert ratio_inner <= 0.5 + 1e-6
    assert ratio_outer == pytest.approx(np.sqrt(2) * 0.5, rel=1e-4)


def test_min_normal_force_and_hard_wrench():
    problem = ContactProblem(feet(), COM, [0.0, 0.0, 736.0], desired_zmp_in_world=[0.095, 0.0],
                             min_normal_force_N=20.0)
    d = make_qp("qp-unilateral/proxqp").distribute(problem)
    assert d.forces_in_world[:, 2].min() >= 20.0 - 1e-7
    hard = make_qp("qp-pyramid/daqp", hard_wrench=True).distribute(interior_problem())
    np.testing.assert_allclose(hard.wrench_residual(interior_problem()), 0.0, atol=1e-6)


def test_torque_limits_are_respected():
    rng = np.random.default_rng(3)
    problem0 = edge_problem(mu=1.0)
    tmap = rng.normal(scale=0.2, size=(6, 24))
    offset = rng.normal(scale=5.0, size=6)
    free = make_qp("qp-pyramid/proxqp").distribute(problem0).forces_in_world
    tau_free = offset + tmap @ free.reshape(-1)
    limits = np.abs(tau_free) * 0.7 + 1.0  # the unconstrained answer violates them
    problem = ContactProblem(problem0.points_in_world, COM, problem0.force_in_world,
                             problem0.moment_about_com_in_world, problem0.desired_zmp_in_world,
                             mu=1.0, joint_torque_map=tmap, joint_torque_offset_Nm=offset,
                             joint_torque_limits_Nm=limits)
    for backend in FAST:
        d = make_qp(f"qp-pyramid/{backend}", torque_limits=True).distribute(problem)
        tau = offset + tmap @ d.forces_in_world.reshape(-1)
        assert np.all(np.abs(tau) <= limits + 1e-4), backend


@pytest.mark.parametrize("backend", QP_BACKENDS)
@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_a_bound_that_loosens_between_solves_is_loosened(formulation, backend):
    """One distributor over a sequence whose bounds tighten and loosen again (the minimum
    normal force; the torque rows' bounds, which move with the offset every tick) answers
    each problem as a fresh one does: a warm start must not keep a bound that moved."""
    def at_least(fmin):
        return ContactProblem(feet(), COM, [0.0, 0.0, 736.0], desired_zmp_in_world=[0.02, 0.0],
                              min_normal_force_N=fmin)
    tmap = np.zeros((1, 24))
    tmap[0, 2] = 1.0  # tau = offset + f_z of the first corner

    def torque(offset):
        return ContactProblem(feet(), COM, [0.0, 0.0, 736.0], desired_zmp_in_world=[0.02, 0.0],
                              joint_torque_map=tmap, joint_torque_offset_Nm=[offset],
                              joint_torque_limits_Nm=[50.0])
    name = f"{formulation}/{backend}"
    for options, sequence in (({}, [at_least(f) for f in (0.0, 100.0, 0.0, 100.0, 0.0)]),
                              ({"torque_limits": True},
                               [torque(o) for o in (-100.0, 0.0, -100.0, 0.0)])):
        reused = make_qp(name, **options)
        for problem in sequence:
            fresh = make_qp(name, **options).distribute(problem)
            again = reused.distribute(problem)
            assert again.status == fresh.status, (name, options)
            np.testing.assert_allclose(again.forces_in_world, fresh.forces_in_world,
                                       atol=1e-4 * np.abs(fresh.forces_in_world).max())


def test_options_are_validated():
    with pytest.raises(InvalidOptionError, match="valid"):
        solvers.make("qp-pyramid/gurobi")
    with pytest.raises(InvalidOptionError, match="faces"):
        solvers.make("qp-pyramid", faces=2)
    with pytest.raises(InvalidOptionError, match=r"faces must be an integer in \[3, 1024\]"):
        solvers.make("qp-pyramid", faces=10**7)
    with pytest.raises(InvalidOptionError, match="inner"):
        solvers.make("qp-pyramid", pyramid="middle")
    with pytest.raises(InvalidOptionError, match="second-order"):
        solvers.make("socp-cone/proxqp")
    with pytest.raises(InvalidOptionError, match="no option"):
        solvers.make("qp-pyramid", colour="red")
    with pytest.raises(InvalidOptionError, match="torque_limits=True needs"):
        solvers.make("qp-pyramid", torque_limits=True).distribute(interior_problem())


@pytest.mark.parametrize("key", ["eps_abs", "accept_tolerance", "wrench_tolerance"])
def test_a_tolerance_of_the_whole_request_or_more_is_refused(key):
    """The tolerances are fractions of |F| (the QP is solved for the forces over |F|);
    ``wrench_tolerance=1e10`` called a distribution OPTIMAL whose net force missed the
    request by 43 N of 736 (RELAXED at the default). From 1 (an error as large as the
    request) they are refused; just below is taken."""
    for value in (1.0, 1e10, 0.0, -1e-3, float("nan")):
        with pytest.raises(InvalidOptionError, match=rf"{key} must be a number in \(0, 1\), "
                                                     rf"a fraction of the requested force"):
            solvers.make("qp-pyramid/daqp", **{key: value})
    assert solvers.make("qp-pyramid/daqp", **{key: 0.5}).distribute(interior_problem()).status \
        is DistributionStatus.OPTIMAL
    edge = make_qp("qp-pyramid/daqp").distribute(edge_problem())
    assert edge.status is DistributionStatus.RELAXED and edge.info["force_error_N"] > 40


@pytest.mark.parametrize("name", ["qp-pyramid/daqp", "qp-unilateral/osqp", "socp-cone"])
def test_a_moment_scale_or_iteration_cap_the_solvers_cannot_take_is_refused(name):
    """A moment scale under a millimetre (1e-200 m raised ZeroDivisionError building the QP)
    and an iteration cap beyond the backends' C int (OSQP failed every solve, Clarabel's
    setup raised OverflowError) are refused when the distributor is made."""
    for scale in (1e-200, 1e-4):
        with pytest.raises(InvalidOptionError, match="moment_scale_m must be at least"):
            solvers.make(name, moment_scale_m=scale)
    for cap in (2**31, 10**30):
        with pytest.raises(InvalidOptionError, match=r"max_iter must be an integer in \[1, "):
            solvers.make(name, max_iter=cap)
    solvers.make(name, moment_scale_m=1e-3, wrench_weight=100.0)  # the shortest taken
    solvers.make(name, moment_scale_m=0.01)  # the shortest with the default wrench weight
    assert solvers.make(name, max_iter=2**31 - 1).distribute(interior_problem()).status.name \
        == "OPTIMAL"


@pytest.mark.parametrize("weight, scale", [(1e300, 0.1), (1e7, 0.1), (1e9, 1.0), (1e4, 5e-3)])
def test_a_wrench_weight_beyond_what_the_backends_solve_is_refused(weight, scale):
    """A wrench row weighted beyond 1e8 times the regularization (w on the force rows, w /
    l^2 on the moment rows) is refused when the distributor is made: 1e300 was taken, ProxQP
    then spent seconds a solve, and at 1e10 DAQP's answer to a problem no constraint touches
    was 3e-4 of |F| off the closed form; at the largest taken it is within 1e-6 of it."""
    with pytest.raises(InvalidOptionError, match=r"weighs a wrench row .* beyond 1e\+08"):
        solvers.make("qp-unilateral/daqp", wrench_weight=weight, moment_scale_m=scale)
    problem = interior_problem()
    for kwargs in ({"wrench_weight": 1e6}, {"wrench_weight": 1e8, "moment_scale_m": 1.0},
                   {"moment_scale_m": 0.01}):
        largest = solvers.make("qp-unilateral/daqp", **kwargs).distribute(problem)
        assert largest.status.name == "OPTIMAL"
        np.testing.assert_allclose(largest.forces_in_world,
                                   solvers.make("pinv").distribute(problem).forces_in_world,
                                   rtol=0, atol=1e-6 * 736)


@pytest.mark.parametrize("backend", FAST)
def test_perturbed_sequence_never_fails(backend):
    """1000 perturbed problems in sequence (a squat-like drift) on each fast path."""
    rng = np.random.default_rng(7)
    d = make_qp(f"qp-pyramid/{backend}", mu=0.6)
    base = feet()
    for k in range(1000):
        phase = 2 * np.pi * k / 500
        pts = base + rng.normal(scale=2e-4, size=base.shape) * [1, 1, 0]
        com = np.array([0.02 * np.sin(phase), 0.01 * np.cos(phase), 0.79 + 0.04 * np.sin(phase)])
        force = np.array([40 * np.sin(phase), 30 * np.cos(phase), 736 + 60 * np.sin(2 * phase)])
        zmp = np.array([0.03 + 0.06 * np.sin(phase), 0.08 * np.cos(phase)])
        problem = ContactProblem(pts, com, force, np.array([0, 0, 3 * np.sin(phase)]), zmp,
                                 mu=0.6)
        out = d.distribute(problem)
        assert out.status in (DistributionStatus.OPTIMAL, DistributionStatus.INACCURATE), k
        assert np.all(np.isfinite(out.forces_in_world))
        _check_constraints(problem, out.forces_in_world, "pyramid")


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(3, 10), mu=st.floats(0.1, 1.5),
       fx=st.floats(-300, 300), fy=st.floats(-300, 300), fz=st.floats(100, 1500))
def test_property_random_sets(seed, n, mu, fx, fy, fz):
    rng = np.random.default_rng(seed)
    pts = np.column_stack([rng.uniform(-0.2, 0.2, (n, 2)), np.zeros(n)])
    zmp = rng.uniform(-0.3, 0.3, 2)  # possibly outside: the QP fits it as well as it can
    problem = ContactProblem(pts, np.array([0, 0, 0.8]), [fx, fy, fz], np.array([0, 0, 2.0]),
                             zmp, mu=mu)
    for name in ("qp-pyramid/proxqp", "socp-cone"):
        d = make_qp(name).distribute(problem)
        assert np.all(np.isfinite(d.forces_in_world))
        assert d.status != DistributionStatus.FAILED
        _check_constraints(problem, d.forces_in_world, name.split("-")[1].split("/")[0])
        # optimality sanity: zero force is feasible, so the objective is at most its value there
        qp = build(problem, solvers.make(name).options, ConstraintCache())
        x = d.forces_in_world.reshape(-1) / qp.scale_N
        assert 0.5 * x @ qp.H @ x + qp.g @ x <= 1e-6 * (1 + abs(qp.g).sum())


@pytest.fixture(scope="module")
def recorded_squat():
    from qpforce.comparisons.bench import record_problems

    return record_problems("squat", duration_s=1.0)


@pytest.mark.parametrize("name", [f"qp-pyramid/{b}" for b in FAST] + ["socp-cone"])
def test_recorded_squat_perturbed_solves_without_failure(recorded_squat, name):
    """1000 problems recorded from a squat run, perturbed, solved in sequence."""
    assert len(recorded_squat) == 1000
    rng = np.random.default_rng(11)
    d = make_qp(name, mu=0.5)
    for k, p in enumerate(recorded_squat):
        force = p.force_in_world + rng.normal(scale=[30, 30, 50])
        zmp = p.support_polygon.project(p.zmp + rng.normal(scale=0.01, size=2))
        problem = ContactProblem(p.points_in_world, p.com_in_world, force,
                                 np.array([0, 0, rng.normal(scale=3.0)]), zmp, mu=0.5)
        out = d.distribute(problem)
        assert out.status != DistributionStatus.FAILED, (k, out.info)
        _check_constraints(problem, out.forces_in_world,
                           "cone" if name == "socp-cone" else "pyramid")


def test_moment_scale_trades_moment_for_force():
    """With the ZMP asked for far outside the feet the wrench cannot be met; the moment scale
    l weighs |M - M_d|^2 / l^2 against |F - F_d|^2. Checked from the returned forces (net
    force and moment summed here, not taken from the solver): a larger l keeps the net force
    nearer the request and gives up more moment, an unconstrained problem is unaffected."""
    points = double_support()
    problem = ContactProblem(points, COM, [0.0, 0.0, 736.0], np.zeros(3), np.array([0.0, 0.3]))
    force_error, moment_error = [], []
    for scale in (0.1, 1.0, 3.0):
        d = make_qp("qp-unilateral/daqp", moment_scale_m=scale).distribute(problem)
        f = d.forces_in_world
        assert np.all(f[:, 2] >= -1e-7)
        net = f.sum(axis=0)
        moment = np.cross(points - COM, f).sum(axis=0)
        wanted_moment = np.cross([0.0, 0.3, 0.0] - COM, [0.0, 0.0, 736.0])  # M through the ZMP
        force_error.append(np.linalg.norm(net - [0.0, 0.0, 736.0]))
        moment_error.append(np.linalg.norm(moment - wanted_moment))
    assert force_error[0] > force_error[1] > force_error[2]
    assert moment_error[0] < moment_error[1] < moment_error[2]
    assert force_error[0] > 100.0 and force_error[2] < 0.05 * 736.0  # 176 N vs 12 N here
    ref = solvers.make("pinv").distribute(interior_problem()).forces_in_world
    for scale in (0.1, 1.0, 3.0):
        d = make_qp("qp-unilateral/daqp", moment_scale_m=scale).distribute(
            interior_problem())
        assert np.abs(d.forces_in_world - ref).max() <= 1e-6 * np.abs(ref).max()
    with pytest.raises(InvalidOptionError, match="moment_scale_m"):
        solvers.make("qp-pyramid/daqp", moment_scale_m=0.0)


def test_a_wrench_the_constraints_refuse_is_relaxed_never_optimal():
    """Asked for the ZMP 0.3 m beside the feet, every convex distributor gives way on the
    wrench: the status says RELAXED and info carries the errors, which match the net force
    and moment summed from the returned forces; a feasible request stays OPTIMAL."""
    points = double_support()
    far = ContactProblem(points, COM, [0.0, 0.0, 736.0], np.zeros(3), np.array([0.0, 0.3]))
    for name in ("qp-unilateral/daqp", "qp-pyramid/proxqp", "socp-cone"):
        d = make_qp(name).distribute(far)
        assert d.status == DistributionStatus.RELAXED, name
        residual = d.wrench_residual(far)
        assert d.info["force_error_N"] == pytest.approx(np.linalg.norm(residual[:3]), abs=1e-6)
        assert d.info["moment_error_Nm"] == pytest.approx(np.linalg.norm(residual[3:]),
                                                          abs=1e-6)
        assert np.linalg.norm(residual[:3]) > 0.74 or np.linalg.norm(residual[3:]) > 0.074
        ok = make_qp(name).distribute(interior_problem())
        assert ok.status == DistributionStatus.OPTIMAL, name
    with pytest.raises(InvalidOptionError, match="wrench_tolerance"):
        solvers.make("qp-pyramid/daqp", wrench_tolerance=-1.0)


@pytest.mark.parametrize("name", [f"qp-pyramid/{b}" for b in QP_BACKENDS] + ["socp-cone"])
@pytest.mark.parametrize("mu", [1e4, 1e9])
def test_a_huge_friction_coefficient_solves_as_an_unbinding_one(name, mu):
    """A cone of mu 1e4-1e9 (rows 1e4-1e9 times the normal's: OSQP failed, Clarabel
    relaxed feasible problems) is taken at MAX_FRICTION_COEFFICIENT: OPTIMAL, and the forces
    of the interior problem, where no friction bound binds, equal the closed form's."""
    problem = interior_problem(mu=mu)
    ref = solvers.make("pinv").distribute(problem).forces_in_world
    d = make_qp(name).distribute(problem)
    assert d.status == DistributionStatus.OPTIMAL, d.status
    rel = np.abs(d.forces_in_world - ref).max() / np.abs(ref).max()
    assert rel <= 5e-6, rel


@pytest.mark.skipif("osqp" not in QP_BACKENDS, reason="osqp not installed")
@pytest.mark.parametrize("cap", [{"max_iter": 1}, {"time_limit": 1e-9}])
def test_osqp_cap_gives_an_iterate_to_check_not_a_failure(cap):
    """OSQP's iteration and time caps end with an iterate, which the distributor checks by its
    residuals (as ProxQP's and Clarabel's caps): its status text "maximum iterations
    reached" had been read as a failure, 254 fallbacks in 3 s of the speed walk."""
    distributor = solvers.make("qp-pyramid/osqp")

    def scaled(force, zmp, mu):
        problem = ContactProblem(double_support(), np.array([0.02, 0.0, 0.8]), force,
                                 np.array([0.0, 0.0, 5.0]), np.array(zmp), mu=mu)
        return build(problem, distributor.options, ConstraintCache())

    backend = distributor.backend
    assert backend.solve(scaled([30.0, 10.0, 736.0], [0.02, 0.0], 1.0)).status == "optimal"
    (workspace, _), = backend._workspaces.values()
    workspace.update_settings(**cap)  # the next, new problem stops at the cap
    capped = backend.solve(scaled([60.0, 0.0, 736.0], [0.09, 0.0], 0.5))
    assert "reached" in capped.info["backend_status"]
    assert capped.status == "inaccurate"
    assert capped.x is not None and np.all(np.isfinite(capped.x))


@pytest.mark.parametrize("name", [n for n in ("daqp", "casadi:daqp", "casadi:qpoases",
                                              "qpsolvers:daqp") if n in QP_BACKENDS])
def test_the_iteration_cap_reaches_the_active_set_solvers(name):
    """``max_iter`` bounds DAQP and qpOASES too: they were called without it, so that
    ``max_iter=1`` returned an OPTIMAL solution after the 13 active-set iterations it
    takes (an unbounded solve in a real-time loop whatever the option said)."""
    problem = ContactProblem(feet(), COM, [60.0, 40.0, 736.0], np.array([0, 0, 2.0]),
                             np.array([0.07, 0.07]), mu=0.5)
    assert make_qp(f"qp-pyramid/{name}").distribute(problem).status \
        == DistributionStatus.OPTIMAL
    capped = make_qp(f"qp-pyramid/{name}", max_iter=1).distribute(problem)
    assert capped.status != DistributionStatus.OPTIMAL
    assert capped.info["iterations"] <= 1


@pytest.mark.parametrize("length", [1e155, 1e300])
def test_a_long_moment_scale_gives_the_force_priority_not_an_overflow(length):
    """A moment scale beyond 1e154 m raised Python's OverflowError from the row-weight check;
    it is a distributor whose fit weighs the moment nothing against the force."""
    d = make_qp("qp-pyramid/daqp", moment_scale_m=length)
    result = d.distribute(interior_problem())
    assert result.status == DistributionStatus.OPTIMAL
    assert np.isfinite(result.forces_in_world).all()


@pytest.mark.parametrize("name", ["qp-pyramid", "qp-unilateral", "socp-cone"])
def test_an_empty_solver_name_is_refused(name):
    """``solver=""`` (``--distributor-option solver=``) silently ran the default backend,
    while ``make("qp-pyramid/")`` is refused; it is an error listing the backends."""
    with pytest.raises(InvalidOptionError, match="clarabel"):
        solvers.make(name, solver="")


def _tilted_edge_problem():
    """:func:`edge_problem` with each contact normal tilted 0.2 rad about x: the friction
    constraints in frames that are not the world's."""
    base = edge_problem()
    normal = np.array([0.0, -np.sin(0.2), np.cos(0.2)])
    return ContactProblem(base.points_in_world, base.com_in_world, base.force_in_world,
                          base.moment, mu=base.mu, normals_in_world=np.tile(normal, (8, 1)))


def _local(problem, forces):
    frames = problem.contact_frames
    return forces if frames is None else np.einsum("jik,ji->jk", frames, forces)


@pytest.mark.parametrize("make_problem", [edge_problem, _tilted_edge_problem])
@pytest.mark.parametrize("name, kind, faces", [("qp-pyramid/daqp", "pyramid", 3),
                                               ("qp-pyramid/daqp", "pyramid", 4),
                                               ("socp-cone", "cone", 4)])
def test_a_failed_solve_falls_back_within_the_distributors_own_friction(
        monkeypatch, make_problem, name, kind, faces):
    """A failed solve's forces are the closed form moved into the constraints: qp-pyramid's
    were clipped to the friction cone, outside its inner pyramid (with 3 faces up to half of
    mu f_n beyond a face). They hold the distributor's own pyramid, or cone, now."""
    problem = make_problem()
    options = {"faces": faces} if kind == "pyramid" else {}
    distributor = make_qp(name, **options)

    def broken(qp):
        raise RuntimeError("a backend broken on purpose")

    monkeypatch.setattr(distributor.backend, "solve", broken)
    result = distributor.distribute(problem)
    assert result.status == DistributionStatus.FAILED and "broken" in result.info["error"]
    local = _local(problem, result.forces_in_world)
    _check_constraints(problem, local, kind, faces)
    assert not np.allclose(result.forces_in_world, reference_forces(problem))  # moved in


def test_zmp_truncation_is_an_option_of_the_qps_checked_when_made():
    """What the control loop gives a QP: the truncated wrench ("paper", the default, and
    what a distributor without the member gets) or the GAF's ("fit"); another name, "fit"
    with ``hard_wrench`` (the untruncated wrench exactly, infeasible once its ZMP leaves the
    support) are typed errors, "fit" with qp-unilateral (nothing bounds the horizontal force)
    a warning."""
    import warnings

    from qpforce.errors import ConfigError
    from qpforce.solvers.interface import DistributorBase, zmp_truncation_of

    assert solvers.make("qp-pyramid/daqp").zmp_truncation == "paper"
    assert zmp_truncation_of(solvers.make("pinv")) == "paper"
    assert zmp_truncation_of(object()) == "paper"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fit = solvers.make("qp-pyramid/daqp", zmp_truncation="fit")
        assert zmp_truncation_of(fit) == "fit"
        assert solvers.make("socp-cone/clarabel", zmp_truncation="fit").zmp_truncation == "fit"
    for bad in ("none", "Fit", None, 1):
        with pytest.raises(InvalidOptionError, match="zmp_truncation must be one of paper, fit"):
            solvers.make("qp-pyramid/daqp", zmp_truncation=bad)
    with pytest.raises(InvalidOptionError, match="hard_wrench=True asks the GAF's wrench"):
        solvers.make("qp-pyramid/daqp", zmp_truncation="fit", hard_wrench=True)
    with pytest.warns(UserWarning, match="qp-unilateral: its normal bounds alone"):
        solvers.make("qp-unilateral/daqp", zmp_truncation="fit")

    class Odd(DistributorBase):
        zmp_truncation = "sometimes"

    with pytest.raises(ConfigError, match="zmp_truncation 'sometimes'; it must be one of"):
        zmp_truncation_of(Odd())
