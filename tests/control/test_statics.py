"""Statics of the torque layer (eq. 12 with eq. 13): gravity compensation through J_S^T alone.

At rest, the layer's torques plus commanded contact forces with total m*g_up and zero moment
about the CoM, applied as external forces, give zero generalized acceleration in pinocchio's
forward dynamics (ABA) - no g(q) is computed anywhere in the layer.
"""

import numpy as np
import pinocchio as pin
import pytest

from qpforce.control.gaf import GRAVITY_MPS2
from qpforce.control.kinematics import Kinematics
from qpforce.control.torque import TorqueLayer


def _min_norm_forces(points, com, total):
    """Independent: lstsq of [sum f = total, sum (p - c) x f = 0]."""
    n = len(points)
    a = np.zeros((6, 3 * n))
    for j, p in enumerate(points):
        r = p - com
        a[:3, 3 * j:3 * j + 3] = np.eye(3)
        a[3:, 3 * j:3 * j + 3] = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    f, *_ = np.linalg.lstsq(a, np.concatenate([total, np.zeros(3)]), rcond=None)
    return f.reshape(n, 3)


def _acceleration(model1, q, tau_joints, points, forces):
    model = model1.model
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    for name, p, f in zip(model1.site_names, points, forces, strict=True):
        joint = model.frames[model1.frame_id(name)].parentJoint
        placement = data.oMi[joint]
        local = placement.actInv(pin.Force(f, np.cross(p, f)))  # world wrench about origin
        fext[joint] = fext[joint] + local
    tau = np.concatenate([np.zeros(6), tau_joints])
    return pin.aba(model, data, q, np.zeros(model.nv), tau, fext)


def _setup(model1, rng):
    q = pin.randomConfiguration(model1.model, -np.ones(model1.nq), np.ones(model1.nq))
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    kin = Kinematics(model1)
    kin.update(q, np.zeros(model1.nv))
    total = np.array([0.0, 0.0, model1.mass_kg * GRAVITY_MPS2])
    forces = _min_norm_forces(kin.site_positions, kin.com, total)
    layer = TorqueLayer(model1.damping_Nms, model1.torque_limits_Nm, model1.nv)
    return q, kin, forces, layer


def test_gravity_compensation_through_jacobian_transpose(model1, rng):
    for _ in range(10):
        q, kin, forces, layer = _setup(model1, rng)
        tau = layer.contact_torques(kin.site_jacobians, kin.com_jacobian, forces)
        qdd = _acceleration(model1, q, tau, kin.site_positions, forces)
        np.testing.assert_allclose(qdd, 0.0, atol=1e-8)


def test_eq12_printed_sign_does_not_compensate(model1, rng):
    """Misprint eq. 12/13: tau = +J_S^T f with f on the robot (or f_P = +m g pushing the
    ground) accelerates the robot; only tau = -J_S^T F holds it."""
    q, kin, forces, layer = _setup(model1, rng)
    tau = layer.contact_torques(kin.site_jacobians, kin.com_jacobian, forces)
    qdd = _acceleration(model1, q, -tau, kin.site_positions, forces)
    assert np.max(np.abs(qdd)) > 1.0


def test_damping_dissipates(model1, rng):
    """The damping term of eq. 12 (printed +D q') must be -D q': its power is negative."""
    layer = TorqueLayer(model1.damping_Nms, model1.torque_limits_Nm, model1.nv)
    qd = rng.normal(size=model1.n_joints)
    tau = layer.torques(np.zeros((0, 3, model1.nv)), np.zeros((3, model1.nv)),
                        np.zeros((0, 3)), qd, clip=False)
    assert qd @ tau < 0
    np.testing.assert_allclose(tau, -model1.damping_Nms * qd)


def test_torque_clipping_counts(model1):
    layer = TorqueLayer(model1.damping_Nms, model1.torque_limits_Nm, model1.nv)
    qd = np.full(model1.n_joints, 1e4)
    tau = layer.torques(np.zeros((0, 3, model1.nv)), np.zeros((3, model1.nv)),
                        np.zeros((0, 3)), qd)
    assert np.all(np.abs(tau) <= model1.torque_limits_Nm + 1e-12)
    assert layer.saturated == 1


@pytest.mark.parametrize("moment", [np.array([3.0, -2.0, 1.0])])
def test_contact_moment_acts_on_base_only(model1, rng, moment):
    """Forces with a moment M about the CoM: joints stay balanced, the base gets M."""
    q, kin, _, layer = _setup(model1, rng)
    n = len(kin.site_positions)
    total = np.array([0.0, 0.0, model1.mass_kg * GRAVITY_MPS2])
    a = np.zeros((6, 3 * n))
    for j, p in enumerate(kin.site_positions):
        r = p - kin.com
        a[:3, 3 * j:3 * j + 3] = np.eye(3)
        a[3:, 3 * j:3 * j + 3] = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    f, *_ = np.linalg.lstsq(a, np.concatenate([total, moment]), rcond=None)
    forces = f.reshape(n, 3)
    tau = layer.contact_torques(kin.site_jacobians, kin.com_jacobian, forces)
    model = model1.model
    data = model.createData()
    # generalized force balance at rest: S^T tau + J^T f - g(q) = pure moment on the base
    g = pin.computeGeneralizedGravity(model, data, q)
    gen = np.concatenate([np.zeros(6), tau]) - g
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    for name, fj in zip(model1.site_names, forces, strict=True):
        jac = pin.getFrameJacobian(model, data, model1.frame_id(name),
                                   pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        gen += jac.T @ fj
    np.testing.assert_allclose(gen[6:], 0.0, atol=1e-8)  # joints balanced
    np.testing.assert_allclose(gen[:3], 0.0, atol=1e-8)  # no net force
    rotation = data.oMi[1].rotation
    np.testing.assert_allclose(rotation @ gen[3:6], moment, atol=1e-8)  # the moment M


def test_floating_point_acts_as_an_external_force_on_the_foot(model1, rng):
    """Eqs. 14, 15, 20: with F <- F + f_F and the moment (r_F - c) x f_F in the contact wrench,
    the controller's torques plus ground forces plus gravity are exactly f_F on the floating
    point: q'' = M^-1 J_F^T f_F at rest, nothing else moves."""
    from qpforce.control.floating import FloatingPointTarget, floating_terms
    from qpforce.control.gains import PDGains

    q, kin, _, layer = _setup(model1, rng)
    v = np.zeros(model1.nv)
    sl = model1.group_slices["right_foot"]
    r_f = kin.site_positions[sl].mean(axis=0)
    f_f = np.array([12.0, -7.0, 30.0])
    target = FloatingPointTarget("right_foot", r_f + f_f, gains=PDGains(1.0, 0.0))
    terms = floating_terms(kin, model1, (target,), v)
    np.testing.assert_allclose(terms.force_sum, f_f, atol=1e-12)
    stance = model1.group_slices["left_foot"]
    points = kin.site_positions[stance]
    total = np.array([0.0, 0.0, model1.mass_kg * GRAVITY_MPS2]) + terms.force_sum
    n = len(points)
    a = np.zeros((6, 3 * n))
    for j, p in enumerate(points):
        r = p - kin.com
        a[:3, 3 * j:3 * j + 3] = np.eye(3)
        a[3:, 3 * j:3 * j + 3] = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    f, *_ = np.linalg.lstsq(a, np.concatenate([total, terms.moment_about_com]), rcond=None)
    forces = f.reshape(n, 3)
    tau = layer.contact_torques(kin.site_jacobians[stance], kin.com_jacobian, forces)
    tau += terms.torques
    model = model1.model
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    for name, p, fj in zip(model1.site_names[stance], points, forces, strict=True):
        joint = model.frames[model1.frame_id(name)].parentJoint
        fext[joint] = fext[joint] + data.oMi[joint].actInv(pin.Force(fj, np.cross(p, fj)))
    qdd = pin.aba(model, data, q, v, np.concatenate([np.zeros(6), tau]), fext)
    jac = kin.site_jacobians[sl].mean(axis=0)
    expected = np.linalg.solve(_mass_matrix(model, q), jac.T @ f_f)
    np.testing.assert_allclose(qdd, expected, atol=1e-8)


def _mass_matrix(model, q):
    data = model.createData()
    m = pin.crba(model, data, q)
    return np.triu(m) + np.triu(m, 1).T


def test_the_com_integral_learns_a_missing_weight(model1):
    """A plant 20 % heavier than the model: the paper's PD alone leaves the CoM about
    dm g / K_P = 29 mm low; the integral term (z) removes the offset within seconds."""
    from qpforce import ControllerConfig, compute_metrics, solvers
    from qpforce.scenarios import make_scenario
    from qpforce.sim.loop import simulate

    def offset(config):
        log = simulate(model1, make_scenario("squat", squat_amplitude_m=0.0,
                                             torso_pitch_amplitude_rad=0.0),
                       solvers.make("pinv"), 5.0, plant_mass_scale=1.2, base_config=config)
        assert not compute_metrics(log)["fell"]
        late = log["t"] > 4.0
        return float(np.mean(log["com"][late, 2] - log["com_ref"][late, 2]))

    expected = 0.2 * model1.mass_kg * 9.81 / 5000.0
    assert offset(ControllerConfig()) == pytest.approx(-expected, rel=0.15)
    assert abs(offset(ControllerConfig(com_integral_gain_N_per_ms=(0.0, 0.0, 5000.0)))) < 2e-3


def test_the_com_integral_is_clamped_and_checked(model1):
    from qpforce import BalanceController, ConfigError, ControllerConfig, solvers
    from qpforce.control.balance import COM_INTEGRAL_LIMIT_G, BalanceReference
    from qpforce.control.state import RobotState
    from qpforce.robots.posture import standing_configuration

    ctrl = BalanceController(model1, solvers.make("pinv"),
                             ControllerConfig(com_integral_gain_N_per_ms=(0.0, 0.0, 1e5)))
    q = standing_configuration(model1)
    ctrl.kin.update(q, np.zeros(model1.nv))
    far = BalanceReference(com_position=ctrl.kin.com + np.array([0.0, 0.0, 0.5]))
    for k in range(200):
        force = ctrl.com_integral_force(RobotState(q, np.zeros(model1.nv), k * 1e-3), far)
    limit = COM_INTEGRAL_LIMIT_G * model1.mass_kg * 9.81
    assert force[2] == pytest.approx(limit) and force[0] == force[1] == 0.0
    with pytest.raises(ConfigError, match="com_integral_gain_N_per_ms"):
        BalanceController(model1, solvers.make("pinv"),
                          ControllerConfig(com_integral_gain_N_per_ms=(0.0, -1.0, 0.0)))
