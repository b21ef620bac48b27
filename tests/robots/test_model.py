"""Models I and II: masses, and pinocchio vs MuJoCo kinematics from the same MJCF
(docs/design.md: conventions, the robots)."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from qpforce import robots
from qpforce.control.kinematics import Kinematics
from qpforce.control.state import mujoco_to_pinocchio, pinocchio_to_mujoco
from qpforce.robots import standing_configuration


@pytest.fixture(scope="module")
def mj(model1):
    m = mujoco.MjModel.from_xml_path(str(model1.spec.mjcf_path))
    return m, mujoco.MjData(m)


def _subtree_mass(m, root_name):
    root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, root_name)
    total = 0.0
    for b in range(m.nbody):
        a = b
        while a > 0 and a != root:
            a = m.body_parentid[a]
        if a == root:
            total += m.body_mass[b]
    return total


def test_masses(model1, mj):
    m, _ = mj
    assert model1.mass_kg == pytest.approx(75.0, abs=1e-9)
    assert m.body_mass.sum() == pytest.approx(75.0, abs=1e-9)
    assert _subtree_mass(m, "l_hip_yaw_link") == pytest.approx(14.2, abs=1e-9)
    assert _subtree_mass(m, "r_hip_yaw_link") == pytest.approx(14.2, abs=1e-9)
    assert _subtree_mass(m, "waist_yaw_link") == pytest.approx(39.1, abs=1e-9)
    pelvis = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "pelvis")
    assert m.body_mass[pelvis] == pytest.approx(7.5)


def test_dimensions_and_limits(model1):
    q = pin.neutral(model1.model)
    q[2] = 0.0
    data = model1.model.createData()
    pin.framesForwardKinematics(model1.model, data, q)
    hip = data.oMi[model1.model.getJointId("l_hip_pitch")].translation
    soles = np.array([data.oMf[model1.frame_id(s)].translation for s in model1.site_names])
    assert hip[2] - soles[:, 2].min() == pytest.approx(0.70, abs=1e-9)  # hip height 0.7 m
    left = soles[:4]
    assert np.ptp(left[:, 0]) == pytest.approx(0.15)  # sole length
    assert np.ptp(left[:, 1]) == pytest.approx(0.10)  # sole width
    ankle = data.oMi[model1.model.getJointId("l_ankle_roll")].translation
    assert ankle[0] - left[:, 0].min() == pytest.approx(0.05)  # ankle 5 cm in front of the heel
    assert np.all(np.isfinite(model1.torque_limits_Nm))
    assert np.all(model1.torque_limits_Nm >= 80.0)


def test_walking_height_with_bent_knees(model1):
    q = standing_configuration(model1, 0.80)
    data = model1.model.createData()
    assert pin.centerOfMass(model1.model, data, q)[2] == pytest.approx(0.80, abs=1e-8)
    knee = q[model1.q_index("l_knee")]
    assert 0.6 < knee < 1.4, "0.8 m must be reached with the knees clearly bent"


@pytest.mark.parametrize("height", [0.05, 0.1, 0.15])
def test_a_height_below_a_deep_squat_is_refused(model1, height):
    """Below a deep squat Newton's lean can fold the legs through the floor (the pelvis at
    -0.23 m for 0.1 m, hips at -4.4 rad): refused as out of reach, as 0.3 m is; whatever is
    returned keeps every joint above the soles (pinocchio's placements, independent of the
    solve)."""
    from qpforce.errors import ConfigError

    with pytest.raises(ConfigError, match="cannot stand with its CoM"):
        standing_configuration(model1, height)
    q = standing_configuration(model1, 0.6)
    data = model1.model.createData()
    pin.forwardKinematics(model1.model, data, q)
    assert min(data.oMi[j].translation[2] for j in range(1, model1.model.njoints)) > 0.0


@pytest.mark.parametrize("fraction", [0.6, 2.0 / 3.0, 0.8])
def test_knee_bent_walking_height_checked_in_mujoco(model1, mj, fraction):
    """com_height_for_hip_fraction: at the standing posture of the height it returns, MuJoCo
    (the same MJCF, its own kinematics) has the hip pitch axes ``fraction`` of the 0.70 m leg
    above the lowest sole corner (within the legs' lean, 2 mm) and the CoM at that height;
    the two-link geometry (0.32 m thigh and shank, ankle 0.06 m above the sole) gives the
    same knee angle."""
    from qpforce.control.state import pinocchio_to_mujoco
    from qpforce.robots.posture import com_height_for_hip_fraction

    m, d = mj
    height = com_height_for_hip_fraction(model1, fraction)
    q = standing_configuration(model1, height)
    d.qpos[:], _ = pinocchio_to_mujoco(q, np.zeros(model1.nv))
    mujoco.mj_forward(m, d)
    assert d.subtree_com[0, 2] == pytest.approx(height, abs=1e-6)
    sole_z = min(d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, s)][2]
                 for s in model1.site_names)
    hips = [d.xanchor[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)][2]
            for j in ("l_hip_pitch", "r_hip_pitch")]
    assert (np.mean(hips) - sole_z) / 0.70 == pytest.approx(fraction, abs=0.003)
    knee = q[model1.q_index("l_knee")]
    assert 0.06 + 0.64 * np.cos(knee / 2) == pytest.approx(fraction * 0.70, abs=0.003)


def test_walking_height_rejects_fractions_out_of_reach(model1):
    from qpforce.errors import ConfigError
    from qpforce.robots.posture import com_height_for_hip_fraction

    for bad in (0.0, 1.0, 1.2, "x", float("nan")):
        with pytest.raises(ConfigError, match="fraction"):
            com_height_for_hip_fraction(model1, bad)


def _random_state(model1, rng):
    q = pin.randomConfiguration(model1.model, -np.ones(model1.nq), np.ones(model1.nq))
    q[:3] = rng.uniform(-1, 1, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    v = rng.normal(size=model1.nv)
    return q, v


@pytest.fixture(scope="module", params=["model1", "model2", "g1"])
def shipped(request):
    robot = robots.load(request.param)
    m = mujoco.MjModel.from_xml_path(str(robot.spec.mjcf_path))
    return robot, m, mujoco.MjData(m)


def test_model2_masses_and_joints(shipped):
    robot, m, _ = shipped
    if robot.spec.name != "model2":
        pytest.skip("Model II only")
    assert robot.n_joints == 31 and m.nu == 31
    assert robot.mass_kg == pytest.approx(75.0, abs=1e-9)
    for side in "lr":
        assert _subtree_mass(m, f"{side}_hip_yaw_link") == pytest.approx(14.2, abs=1e-9)
        assert _subtree_mass(m, f"{side}_shoulder_pitch_link") == pytest.approx(5.0, abs=1e-9)
        arm = [j for j in robot.joint_names if j.startswith(side + "_")
               and any(k in j for k in ("shoulder", "elbow", "wrist"))]
        assert len(arm) == 7
    trunk = _subtree_mass(m, "waist_yaw_link") - 10.0
    assert trunk == pytest.approx(29.1, abs=1e-9)
    assert robot.foot_groups == ("left_foot", "right_foot")
    assert set(robot.groups) == {"left_foot", "right_foot", "left_hand", "right_hand"}


def test_conversion_roundtrip(model1, rng):
    for _ in range(5):
        q, v = _random_state(model1, rng)
        qpos, qvel = pinocchio_to_mujoco(q, v)
        q2, v2 = mujoco_to_pinocchio(qpos, qvel)
        np.testing.assert_allclose(q2, q, atol=1e-14)
        np.testing.assert_allclose(v2, v, atol=1e-12)


def test_pinocchio_matches_mujoco(shipped, rng):
    """CoM, CoM velocity (J_C v), contact-site positions and velocities (J v) agree to 1e-9."""
    model1, m, d = shipped
    kin = Kinematics(model1)
    jacp = np.zeros((3, m.nv))
    jacr = np.zeros((3, m.nv))
    for _ in range(10):
        q, v = _random_state(model1, rng)
        qpos, qvel = pinocchio_to_mujoco(q, v)
        d.qpos[:], d.qvel[:] = qpos, qvel
        mujoco.mj_forward(m, d)
        kin.update(q, v)
        np.testing.assert_allclose(kin.com, d.subtree_com[1], atol=1e-9)
        mujoco.mj_jacSubtreeCom(m, d, jacp, 1)
        np.testing.assert_allclose(kin.com_velocity, jacp @ qvel, atol=1e-9)
        site_vel = kin.site_velocities(v)
        for i, name in enumerate(model1.site_names):
            sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, name)
            np.testing.assert_allclose(kin.site_positions[i], d.site_xpos[sid], atol=1e-9)
            mujoco.mj_jacSite(m, d, jacp, jacr, sid)
            np.testing.assert_allclose(site_vel[i], jacp @ qvel, atol=1e-9)
            # the joint columns (what the torque layer uses) are convention-free
            np.testing.assert_allclose(kin.site_jacobians[i][:, 6:], jacp[:, 6:], atol=1e-9)
        mujoco.mj_jacSubtreeCom(m, d, jacp, 1)
        np.testing.assert_allclose(kin.com_jacobian[:, 6:], jacp[:, 6:], atol=1e-9)
        # torso angular velocity (world)
        tid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, model1.spec.torso_body)
        mujoco.mj_jacBody(m, d, jacp, jacr, tid)
        np.testing.assert_allclose(kin.torso_angular_velocity, jacr @ qvel, atol=1e-9)


def test_unknown_robot_lists_names():
    from qpforce import UnknownNameError

    with pytest.raises(UnknownNameError, match="model1"):
        robots.load("nao")


@pytest.mark.parametrize("text", ["", "<robot name='r'><link name='a'/></robot>"])
def test_a_spec_whose_mjcf_pinocchio_cannot_read_is_a_model_error(tmp_path, text):
    """A RobotSpec by hand whose mjcf_path is empty or a URDF raised pinocchio's bare
    ValueError with its C++ file and line."""
    from dataclasses import replace

    from qpforce import ModelError

    path = tmp_path / "robot.xml"
    path.write_text(text)
    with pytest.raises(ModelError, match="robot 'mine': its MJCF .*robot.xml is not a model "
                                         "pinocchio can read \\(This is not a standard mujoco "
                                         "model. Cannot parse it.\\); mjcf_path must be"):
        robots.RobotModel(replace(robots.MODEL1, name="mine", mjcf_path=path))


@pytest.mark.parametrize("value, shown", [(-5.0, "-5.0"), ("x", "'x'"), (float("nan"), "nan"),
                                          (True, "True")])
def test_a_spec_damping_that_is_no_number_at_least_0_is_a_model_error(value, shown):
    """A RobotSpec by hand with a damping of "x" raised float()'s ValueError; -5 was taken,
    a joint damper feeding energy in."""
    from dataclasses import replace

    from qpforce import ModelError

    spec = replace(robots.MODEL1, name="mine", joint_damping_Nms={"waist": 8.0, "*": value})
    with pytest.raises(ModelError, match=f"robot 'mine': joint_damping_Nms\\['\\*'\\] \\(joint "
                                         f"'l_hip_yaw'\\) must be a finite number >= 0 "
                                         f"\\[N m s/rad\\], got {shown}"):
        robots.RobotModel(spec)


def test_register_takes_a_named_robot_spec():
    """robots.register("g2") raised AttributeError: 'str' object has no attribute 'name'."""
    from dataclasses import replace

    from qpforce import ConfigError

    for bad in ("g2", None, robots.load("model1")):
        with pytest.raises(ConfigError, match="robots.register\\(\\): spec must be a RobotSpec"):
            robots.register(bad)
    with pytest.raises(ConfigError, match="the spec's name must be a non-empty string"):
        robots.register(replace(robots.MODEL1, name=""))
    assert "" not in robots.available()
