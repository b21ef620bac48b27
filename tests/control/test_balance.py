"""The balance controller's tick: the desired wrench's inputs as a user may give them."""

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from qpforce import solvers
from qpforce.control.balance import BalanceController, BalanceReference, ControllerConfig
from qpforce.control.floating import FloatingPointTarget
from qpforce.control.gains import gains_for
from qpforce.control.state import RobotState
from qpforce.errors import ConfigError
from qpforce.robots.posture import standing_configuration
from qpforce.scenarios import make_scenario
from qpforce.solvers.problem import DistributionStatus


def test_a_reference_of_lists_gives_the_same_torques(model1):
    """A user's scenario may give its reference vectors as lists or integers: the same
    torques as with float arrays; a vector of the wrong length is a typed error."""
    state = RobotState(pin.neutral(model1.model), np.zeros(model1.nv), 0.0)
    arrays = BalanceReference(com_position=np.array([0.0, 0.0, 0.7]),
                              com_velocity=np.array([0.0, 0.0, 0.1]),
                              torso_angular_velocity=np.array([0.0, 0.2, 0.0]))
    lists = BalanceReference(com_position=[0, 0, 0.7], com_velocity=[0, 0, 0.1],
                             torso_angular_velocity=[0, 0.2, 0])
    a = BalanceController(model1, solvers.make("pinv")).compute(state, arrays)
    b = BalanceController(model1, solvers.make("pinv")).compute(state, lists)
    assert np.all(np.isfinite(a)) and np.any(a != 0.0)
    assert np.array_equal(a, b)
    optional_none = BalanceReference(com_position=[0, 0, 0.7], com_velocity=[0, 0, 0.1],
                                     com_acceleration=None, torso_angular_velocity=[0, 0.2, 0])
    c = BalanceController(model1, solvers.make("pinv")).compute(state, optional_none)
    assert np.array_equal(a, c)  # None for an unused feed-forward: zero, as before
    for bad in ([0.0, 0.7], np.array([0.0, 0.7]), "up", np.zeros(4), None, ["0", "0", "0.7"],
                [0, True, 0.7], [0, None, 0.7]):  # text and booleans were read as numbers
        with pytest.raises(ConfigError, match="com_position must be 3 numbers"):
            BalanceController(model1, solvers.make("pinv")).compute(
                state, BalanceReference(com_position=bad))


@pytest.mark.parametrize("change, match", [
    (lambda r: None, "the reference must be a BalanceReference"),
    (lambda r: replace(r, support_groups="left_foot"), "must be a tuple of names, e.g."),
    (lambda r: replace(r, support_groups=("left_foot", "tail")), "unknown contact group 'tail'"),
    (lambda r: replace(r, support_groups=("left_foot", "left_foot", "right_foot")),
     "must name each group once"),
    (lambda r: replace(r, torso_rotation=None), "torso_rotation must be a 3 x 3 rotation"),
    (lambda r: replace(r, base_rotation=np.zeros((3, 3))), "base_rotation must be a 3 x 3"),
    (lambda r: replace(r, torso_rotation=2.0 * np.eye(3)), "torso_rotation must be a 3 x 3"),
    (lambda r: replace(r, torso_rotation=np.diag([1.0, 1.0, -1.0])),
     "torso_rotation must be a 3 x 3 rotation matrix \\(orthonormal, det \\+1\\)"),
    (lambda r: replace(r, base_rotation=np.ones((3, 3))), "base_rotation must be a 3 x 3"),
    (lambda r: replace(r, base_rotation=[[1, 0, 0], [0, 1, 0], [0, 0, 2]]),
     "base_rotation must be a 3 x 3"),
    (lambda r: replace(r, support_groups=("left_foot",), floating_points=(
        FloatingPointTarget("right_foot", np.array([0.0, -0.1, 0.05]),
                            rotation=2.0 * np.eye(3)),)),
     "floating_points\\[0\\].rotation must be a 3 x 3 rotation"),
    (lambda r: replace(r, contact_normals=[(0, 0, 1)]), "contact_normals must be a dict"),
    (lambda r: replace(r, floating_points=FloatingPointTarget("right_foot", np.zeros(3))),
     "floating_points must be a tuple"),
    (lambda r: replace(r, support_groups=("left_foot",), floating_points=(
        FloatingPointTarget("right_foot", np.array([np.nan, -0.1, 0.05])),)),
     "floating_points\\[0\\].position must be finite"),
    (lambda r: replace(r, support_groups=("left_foot",), floating_points=(
        FloatingPointTarget("right_foot", np.array([0.0, -0.1, 0.05]), gains=(3000, 60)),)),
     "floating_points\\[0\\].gains must be a PDGains"),
    (lambda r: replace(r, support_groups=("left_foot",), floating_points=(
        FloatingPointTarget("right_foot", np.array([0.0, -0.1, 0.05]), rotation=np.eye(3),
                            orientation_gains=None),)),
     "floating_points\\[0\\].orientation_gains must be a PDGains"),
])
def test_a_reference_that_breaks_a_tick_is_named_in_a_config_error(model1, change, match):
    """What a scenario's reference got wrong, named, instead of an exception from deep in the
    tick (or, for a NaN swing target, a collapse counted as solver failures)."""
    scenario = make_scenario("squat")
    q, v = scenario.initial_state(model1)
    controller = scenario.make_controller(model1, solvers.make("pinv"),
                                          ControllerConfig(gains=gains_for(model1)))
    state = RobotState(q, v, 0.0, {"left_foot": True, "right_foot": True})
    controller.compute(state, scenario.reference(0.0))  # the reference as it is: fine
    with pytest.raises(ConfigError, match=match):
        controller.compute(state, change(scenario.reference(0.0)))


def test_a_latency_below_1e_150_s_leaves_the_base_pd_unlimited(model1):
    """The delay-limited base PD's K_P bound i_h (x / tau)^2 overflowed Python's float for a
    latency of 8e-189 s (found by the fuzzer): an OverflowError building the controller. A
    latency that small limits nothing; 5 ms limits as before."""
    from qpforce.robots.posture import standing_configuration

    unlimited = BalanceController(model1, solvers.make("pinv"), ControllerConfig())
    tiny = BalanceController(model1, solvers.make("pinv"), ControllerConfig(latency_s=8e-189))
    assert np.array_equal(tiny._base_kp, unlimited._base_kp)
    assert np.array_equal(tiny._base_kd, unlimited._base_kd)
    limited = BalanceController(model1, solvers.make("pinv"), ControllerConfig(latency_s=0.005))
    assert np.all(limited._base_kp[:2] < unlimited._base_kp[:2])
    q = standing_configuration(model1)
    tau = tiny.compute(RobotState(q, np.zeros(model1.nv), 0.0),
                       BalanceReference(com_position=np.array([0.0, 0.0, 0.79])))
    assert np.all(np.isfinite(tau))


@pytest.mark.parametrize("bad, match", [
    (lambda q, v: (q, v), "state must be a qpforce.RobotState"),
    (lambda q, v: RobotState(q, v, 0.0, ["left_foot"]), "contact_flags must be a dict"),
    (lambda q, v: RobotState(q, v, 0.0, {"left_foot", "right_foot"}),
     "contact_flags must be a dict"),
])
def test_a_state_of_the_wrong_kind_is_named_in_a_typed_error(model1, bad, match):
    """A state that is not a RobotState, or contact flags that are not a dict, were an
    AttributeError from inside the tick."""
    from qpforce.errors import InvalidProblemError

    scenario = make_scenario("squat")
    q, v = scenario.initial_state(model1)
    controller = BalanceController(model1, solvers.make("pinv"))
    with pytest.raises(InvalidProblemError, match=match):
        controller.compute(bad(q, v), scenario.reference(0.0))


@pytest.mark.parametrize("time_s", [float("nan"), float("inf"), "0.1", None])
def test_a_time_that_is_not_a_finite_number_is_refused(model1, time_s):
    """A NaN time was taken: with the CoM integral on it made the integral NaN for good
    (every later tick a solver failure on the fallback), and during a support blend it gave
    NaN forces; a string failed with a TypeError at the next tick."""
    from qpforce.control.swc import SymmetricWalkingController
    from qpforce.errors import InvalidProblemError

    scenario = make_scenario("squat")
    q, v = scenario.initial_state(model1)
    config = ControllerConfig(com_integral_gain_N_per_ms=(0.0, 0.0, 5000.0))
    controller = BalanceController(model1, solvers.make("pinv"), config)
    controller.compute(RobotState(q, v, 0.0), scenario.reference(0.0))
    with pytest.raises(InvalidProblemError, match="time_s must be a finite number"):
        controller.compute(RobotState(q, v, time_s), scenario.reference(0.0))
    controller.compute(RobotState(q, v, 0.001), scenario.reference(0.0))
    assert controller.counters()["solver_failures"] == 0
    assert np.all(np.isfinite(controller._com_error_integral))
    swc = SymmetricWalkingController(BalanceController(model1, solvers.make("pinv")))
    with pytest.raises(InvalidProblemError, match="time_s must be a finite number"):
        swc.compute(RobotState(q, v, time_s), scenario.reference(0.0))
    assert np.all(np.isfinite(controller.compute(RobotState(q, v, 1), scenario.reference(0.0))))


def test_contact_flags_of_none_are_refused_by_both_layers(model1):
    """SWC read None flags with .get (an AttributeError once the swing foot was up); both
    layers now say a state's flags are a dict ({} for none)."""
    from qpforce.control.swc import SymmetricWalkingController
    from qpforce.errors import InvalidProblemError

    scenario = make_scenario("squat")
    q, v = scenario.initial_state(model1)
    for controller in (BalanceController(model1, solvers.make("pinv")),
                       SymmetricWalkingController(BalanceController(model1,
                                                                    solvers.make("pinv")))):
        with pytest.raises(InvalidProblemError, match="contact_flags must be a dict"):
            controller.compute(RobotState(q, v, 0.0, None), scenario.reference(0.0))


def test_a_time_earlier_than_the_last_ticks_is_refused(model1):
    """A controller reused for a second run from t = 0 integrated the CoM error over the
    negative dt of the jump back (the integral's full 0.3 m g, the wrong way, at the new run's
    first tick); its ticks must come in time order, the same time twice is fine."""
    from qpforce.errors import InvalidProblemError

    scenario = make_scenario("squat")
    q, v = scenario.initial_state(model1)
    config = ControllerConfig(com_integral_gain_N_per_ms=(0.0, 0.0, 5000.0))
    controller = BalanceController(model1, solvers.make("pinv"), config)
    for t in (0.0, 10.0, 10.0):
        controller.compute(RobotState(q, v, t), scenario.reference(0.0))
    integral = controller._com_error_integral.copy()
    with pytest.raises(InvalidProblemError, match="went back from 10.0 s to 0.0 s.*new "
                                                  "controller for a new run"):
        controller.compute(RobotState(q, v, 0.0), scenario.reference(0.0))
    np.testing.assert_array_equal(controller._com_error_integral, integral)


@pytest.mark.parametrize("robot_name", ["model1", "g1"])
def test_a_point_bound_a_foot_alone_cannot_carry_is_refused(robot_name):
    """200 N on each of Model I's 4 sole corners is 800 N of one foot, over its 736 N weight:
    the QPs pushed the robot up at every single-support tick (every fit relaxed). Refused
    when the controller is built, the bound a foot's corners can carry named; a bound under
    it is taken."""
    from qpforce import robots

    robot = robots.load(robot_name)
    weight_N = robot.mass_kg * 9.81
    corners = min(len(robot.spec.contact_groups[g]) for g in robot.foot_groups)
    too_much = 1.05 * weight_N / corners
    with pytest.raises(ConfigError, match=r"min_point_normal_force_N .* more than .* weight"):
        BalanceController(robot, solvers.make("qp-unilateral/daqp"),
                          ControllerConfig(min_point_normal_force_N=too_much))
    BalanceController(robot, solvers.make("qp-unilateral/daqp"),
                      ControllerConfig(min_point_normal_force_N=0.9 * weight_N / corners))


def test_a_distributor_point_bound_a_foot_alone_cannot_carry_is_refused(model1):
    """A QP's own min_normal_force_N (--distributor-option min_normal_force_N=1e6) overrides
    the config's bound: it was taken, the robot launched and only wrench_relaxations told.
    Refused when the controller is built, naming the option and the bound a foot can carry;
    a bound under it is taken."""
    from qpforce.errors import InvalidOptionError

    corners = min(len(model1.spec.contact_groups[g]) for g in model1.foot_groups)
    most = model1.mass_kg * 9.81 / corners
    with pytest.raises(InvalidOptionError, match=r"option min_normal_force_N .* more than "
                       rf".* weight .* give at most {most:.0f} N"):
        BalanceController(model1, solvers.make("qp-unilateral/daqp", min_normal_force_N=1e6))
    BalanceController(model1, solvers.make("qp-unilateral/daqp",
                                           min_normal_force_N=0.9 * most))


def test_a_normal_force_bound_of_zero_is_refused(model1):
    """At min_normal_force_fraction = 0 a desired force that points down (the CoM asked to
    fall faster than g) is clipped to F_z = 0, which has no ZMP: the truncation would raise
    mid-run. The bound is > 0."""
    from qpforce import ControllerConfig
    from qpforce.errors import ConfigError

    with pytest.raises(ConfigError, match=r"min_normal_force_fraction must be a finite "
                                          r"number in \(0.0, 1.0\], got 0.0"):
        ControllerConfig(min_normal_force_fraction=0.0)
    ControllerConfig(min_normal_force_fraction=1e-3)


@pytest.mark.parametrize("flag, refused", [("False", True), (None, True), (0.5, True),
                                           (np.nan, True), (np.bool_(False), False),
                                           (0, False), (True, False)])
def test_a_contact_flag_that_is_not_true_or_false_is_refused(model1, flag, refused):
    """A flag "False" (a string from a config file) read as contact (any non-empty string
    is truthy); a flag is True or False (a numpy bool or a 0/1 int is one), in both layers."""
    from qpforce.control.swc import SymmetricWalkingController
    from qpforce.errors import InvalidProblemError

    scenario = make_scenario("squat")
    q, v = scenario.initial_state(model1)
    state = RobotState(q, v, 0.0, {"left_foot": True, "right_foot": flag})
    for controller in (BalanceController(model1, solvers.make("pinv")),
                       SymmetricWalkingController(BalanceController(model1,
                                                                    solvers.make("pinv")))):
        if refused:
            with pytest.raises(InvalidProblemError,
                               match=r"contact_flags\['right_foot'\] must be True or False"):
                controller.compute(state, scenario.reference(0.0))
        else:
            assert np.all(np.isfinite(controller.compute(state, scenario.reference(0.0))))


def test_a_state_with_a_sensors_nan_gets_damping_once_warned_and_poisons_nothing(
        model1, capfd):
    """A NaN in q or v went through the kinematics into the distribution (LAPACK printed
    "DLASCL parameter number 4 had an illegal value"), the CoM integral took the NaN and
    kept it, so every later tick fell back too, and nothing was said. Now the tick answers
    the joints' damping, says so once, computes nothing from the state, and the next finite
    tick's torques are those of a controller that never saw the bad one."""
    import warnings

    q = standing_configuration(model1, 0.79)
    v = np.linspace(-0.1, 0.1, model1.nv)
    ref = BalanceReference(np.array([0.01, 0.0, 0.80]))
    config = ControllerConfig(com_integral_gain_N_per_ms=(200.0, 200.0, 5000.0))
    seen, clean = (BalanceController(model1, solvers.make("pinv"), config) for _ in range(2))
    for controller in (seen, clean):
        controller.compute(RobotState(q, v, 0.0), ref)
    bad_q = q.copy()
    bad_q[9] = np.nan
    bad_v = v.copy()
    bad_v[10] = np.inf
    with pytest.warns(UserWarning, match=r"RobotState at 0.001 s has non-finite entries in q "
                                         r"and v .* the joints' damping alone"):
        tau = seen.compute(RobotState(bad_q, bad_v, 0.001), ref)
    finite_v = np.where(np.isfinite(bad_v), bad_v, 0.0)
    assert np.allclose(tau, -model1.damping_Nms * finite_v[6:])
    assert seen.output.status is DistributionStatus.FALLBACK and seen.nonfinite_torques == 1
    assert "DLASCL" not in capfd.readouterr().err
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # said once
        seen.compute(RobotState(bad_q, v, 0.0015), ref)
    assert seen.nonfinite_torques == 2
    after = seen.compute(RobotState(q, v, 0.002), ref)
    assert np.all(np.isfinite(after))
    np.testing.assert_array_equal(after, clean.compute(RobotState(q, v, 0.002), ref))


def test_a_zmp_margin_a_sole_has_no_room_for_is_warned_once_when_built(model1):
    """A margin at or beyond a sole's inradius (Model I's 0.15 x 0.10 m soles: 0.05 m) left
    no point that far inside every edge, silently; the controller says so when it is built,
    with the largest margin the soles take. The default 0.01 m is not warned of."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        BalanceController(model1, solvers.make("pinv"))
        BalanceController(model1, solvers.make("pinv"), ControllerConfig(zmp_margin_m=0.049))
    for margin in (0.05, 0.2):
        with pytest.warns(UserWarning, match=rf"zmp_margin_m = {margin:g} m is not smaller "
                          r"than the inradius of model1's left_foot sole \(0.05 m, .*the "
                          r"desired ZMP is held to the sole's deepest point or segment.*give "
                          r"a margin below 0.05 m") as record:
            BalanceController(model1, solvers.make("pinv"), ControllerConfig(zmp_margin_m=margin))
        assert len(record) == 1


class _Recording:
    """A distributor that keeps the problems it is given and answers with ``inner``'s."""

    def __init__(self, inner):
        self.inner, self.problems = inner, []
        self.name, self.needs_torque_map = inner.name, inner.needs_torque_map
        self.admissible_zmp_region = inner.admissible_zmp_region
        self.zmp_truncation = inner.zmp_truncation

    def distribute(self, problem):
        self.problems.append(problem)
        return self.inner.distribute(problem)


def test_a_fit_distributor_is_given_the_asked_wrench_and_trades_it_within_friction(model1):
    """Standing on both soles with the pelvis asked to pitch 0.4 rad (the base attitude PD's
    160 N m about the CoM), the desired ZMP lies 0.22 m behind the CoM, beyond the heels.
    With ``zmp_truncation="paper"`` the QP is given the truncated wrench (its ZMP inside the
    support); with ``"fit"`` the GAF's own force and moment about the CoM, and its forces
    then stay unilateral and within the pyramid, their CoP inside the support, and their
    wrench misses the asked one by less, in the QP's weighted norm (|dF|^2 + |dM|^2 / l^2),
    than the paper's truncated wrench does: that one is among the fit's candidates (its
    forces within friction here)."""
    from qpforce.solvers.pinv import wrench_matrix
    from qpforce.solvers.support import SupportPolygon

    q = standing_configuration(model1)
    state = RobotState(q, np.zeros(model1.nv), 0.0)
    lean = pin.rpy.rpyToMatrix(0.0, 0.4, 0.0)
    answers = {}
    for truncation in ("paper", "fit"):
        dist = _Recording(solvers.make("qp-pyramid/daqp", moment_scale_m=0.67,
                                       zmp_truncation=truncation))
        ctrl = BalanceController(model1, dist)
        ctrl.compute(state, BalanceReference(com_position=np.zeros(3)))  # kinematics first
        com = ctrl.kin.com.copy()
        ctrl.compute(state, BalanceReference(com_position=com, base_rotation=lean))
        problem, out = dist.problems[-1], ctrl.output
        points = problem.points_in_world
        support = SupportPolygon.from_points(points)
        asked_zmp = problem.zmp if truncation == "fit" else out.zmp_desired
        answers[truncation] = (problem, out, points, support)
        if truncation == "paper":
            assert out.zmp_truncated and support.contains(problem.zmp)
            np.testing.assert_allclose(problem.force_in_world[2], out.force_desired_in_world[2])
            continue
        np.testing.assert_allclose(problem.force_in_world, out.force_desired_in_world)
        np.testing.assert_allclose(problem.moment[:2], out.moment_desired_about_com[:2])
        assert not support.contains(asked_zmp)  # the GAF's ZMP: beyond the heels
    problem, out, points, support = answers["fit"]
    forces = out.forces_in_world
    assert forces[:, 2].min() >= -1e-9
    mu_4 = 1.0 * np.cos(np.pi / 4)  # the inner pyramid's faces
    assert np.all(np.abs(forces[:, :2]) <= mu_4 * forces[:, 2:3] + 1e-6)
    g = wrench_matrix(points, problem.com_in_world)
    wrench = g @ forces.reshape(-1)
    h = problem.com_in_world[2] - points[:, 2].mean()
    cop = problem.com_in_world[:2] + np.array(
        [-(h * wrench[0] + wrench[4]), -(h * wrench[1] - wrench[3])]) / wrench[2]
    assert support.contains(cop)
    asked = np.concatenate([problem.force_in_world, problem.moment])
    weights = np.array([1, 1, 1, 1 / 0.67**2, 1 / 0.67**2, 1 / 0.67**2])
    paper_wrench = g @ answers["paper"][1].forces_in_world.reshape(-1)
    fit_error = float(weights @ (wrench - asked) ** 2)
    paper_error = float(weights @ (paper_wrench - asked) ** 2)
    assert fit_error < 0.9 * paper_error, (fit_error, paper_error)
