"""The paper's simulation conditions: the corner spring-damper ground and the limit-free plant."""

import json

import mujoco
import numpy as np
import pytest

from qpforce import (
    ConfigError,
    ControllerConfig,
    MujocoPlant,
    UnknownNameError,
    robots,
    simulate,
    solvers,
)
from qpforce.analysis.metrics import compute_metrics
from qpforce.cli import main
from qpforce.control.balance import BalanceController
from qpforce.robots.posture import standing_configuration
from qpforce.scenarios import make_scenario
from qpforce.sim.conditions import PAPER, make_conditions
from qpforce.sim.ground import CornerSpringContact, CornerSpringGround

G = 9.81


def _workspace(model1, ground=None):
    plant = MujocoPlant(model1, conditions="paper")
    return CornerSpringContact(ground or CornerSpringGround(), plant.model,
                               plant.ground.site_ids[:1])


def test_a_corner_pushes_only_while_it_penetrates_and_never_pulls(model1):
    ws = _workspace(model1)
    k, b = ws.ground.stiffness_N_per_m, ws.ground.damping_Ns_per_m
    down = ws.corner_forces(np.array([[0.0, 0.0, -0.002]]), np.zeros((1, 3)))
    assert down[0, 2] == pytest.approx(k * 0.002)
    # still 1 mm deep but leaving fast: the damper would pull; the force is zero instead
    leaving = ws.corner_forces(np.array([[0.0, 0.0, -0.001]]), np.array([[0.0, 0.0, 2.0]]))
    assert k * 0.001 - b * 2.0 < 0 and leaving[0, 2] == 0.0 and not leaving[0, :2].any()
    above = ws.corner_forces(np.array([[0.0, 0.0, 0.001]]), np.array([[0.0, 0.0, -1.0]]))
    assert not above.any() and not ws.in_contact[0]


def test_the_tangential_spring_is_anchored_at_touchdown(model1):
    ws = _workspace(model1)
    kt = ws.ground.tangential_stiffness_N_per_m
    ws.corner_forces(np.array([[0.3, 0.1, -0.001]]), np.zeros((1, 3)))  # touchdown here
    f = ws.corner_forces(np.array([[0.302, 0.099, -0.001]]), np.zeros((1, 3)))
    np.testing.assert_allclose(f[0, :2], [-kt * 0.002, kt * 0.001], rtol=1e-9)
    # without a friction bound nothing slips: |f_t| may exceed f_z
    assert np.linalg.norm(f[0, :2]) > f[0, 2]
    # lift off, land elsewhere: a new anchor
    ws.corner_forces(np.array([[0.4, 0.1, 0.01]]), np.zeros((1, 3)))
    f = ws.corner_forces(np.array([[0.5, 0.2, -0.001]]), np.zeros((1, 3)))
    np.testing.assert_allclose(f[0, :2], 0.0, atol=1e-12)
    np.testing.assert_allclose(ws.anchors_xy[0], [0.5, 0.2])


def test_a_friction_bound_makes_the_anchor_slide(model1):
    ws = _workspace(model1, CornerSpringGround(mu=0.5))
    ws.corner_forces(np.array([[0.0, 0.0, -0.001]]), np.zeros((1, 3)))
    f = ws.corner_forces(np.array([[0.01, 0.0, -0.001]]), np.zeros((1, 3)))
    assert np.linalg.norm(f[0, :2]) == pytest.approx(0.5 * f[0, 2])
    assert f[0, 0] < 0  # against the displacement
    # the anchor followed: a step back by the spring's share of the limit unloads it
    back = 0.5 * f[0, 2] / ws.ground.tangential_stiffness_N_per_m
    f = ws.corner_forces(np.array([[0.01 - back, 0.0, -0.001]]), np.zeros((1, 3)))
    np.testing.assert_allclose(f[0, :2], 0.0, atol=1e-9)


def test_standing_on_the_corners_the_ground_carries_the_weight(model1):
    """Newton, independent of the ground code: at rest the corner forces sum to m g, every
    corner pushes (none pulls), and the feet rest a stiffness-predicted depth in."""
    plant = MujocoPlant(model1, conditions="paper")
    controller = BalanceController(model1, solvers.make("pinv"),
                                   ControllerConfig(clip_torques=False))
    from qpforce.control.balance import BalanceReference

    plant.reset(standing_configuration(model1, 0.80))
    ref = BalanceReference(com_position=np.array([0.0, 0.0, 0.80]))
    totals, min_fz = [], np.inf
    for k in range(1500):
        plant.step(controller.compute(plant.state(), ref))
        forces = plant.ground.forces_in_world
        if k >= 1000:
            totals.append(forces.sum(axis=0))
            min_fz = min(min_fz, forces[:, 2].min())
    total = np.mean(totals, axis=0)
    weight = model1.mass_kg * G
    assert total[2] == pytest.approx(weight, rel=2e-3)
    assert np.all(np.abs(total[:2]) < 1e-2 * weight)
    assert min_fz > 0.0
    depth = -plant.data.site_xpos[plant.ground.site_ids, 2]
    expected = weight / 8 / plant.conditions.ground.stiffness_N_per_m
    assert np.all(np.abs(depth - expected) < 0.5 * expected)
    assert all(plant.state().contact_flags[g] for g in model1.foot_groups)


def test_the_paper_plant_has_no_joint_or_torque_limits(model1):
    real, paper = MujocoPlant(model1), MujocoPlant(model1, conditions="paper")
    assert real.model.jnt_limited[1:].all() and not paper.model.jnt_limited.any()
    assert real.model.actuator_ctrllimited.all() and not paper.model.actuator_ctrllimited.any()
    # MuJoCo's own foot contacts are off on the spring ground, the rest still collide
    feet = paper._is_foot_body[paper.model.geom_bodyid]
    assert not paper.model.geom_contype[feet].any()
    assert paper.model.geom_contype[~feet & (paper.model.geom_bodyid > 0)].any()
    knee = model1.joint_names.index("l_knee")
    tau = np.zeros(model1.n_joints)
    tau[knee] = 1000.0  # over the shipped 300 N m
    for plant in (real, paper):
        plant.reset(standing_configuration(model1, 0.80))
        plant.step(tau)
    act = [real.model.actuator(a).name for a in range(real.model.nu)].index("l_knee")
    assert real.data.actuator_force[act] == pytest.approx(300.0)
    assert paper.data.actuator_force[act] == pytest.approx(1000.0)


@pytest.mark.parametrize("name, ranges, motors_limited", [
    ("ideal-motors", True, False), ("no-joint-limits", False, True), ("unlimited", False, False)])
def test_the_realistic_plant_with_a_limit_lifted(model1, name, ranges, motors_limited):
    """The ablation conditions lift the realistic plant's joint ranges, its torque limits or
    both and keep MuJoCo's foot contacts and qpforce's settings; the controller's torque
    layer clips exactly where the motors are limited."""
    plant = MujocoPlant(model1, conditions=name)
    assert (plant.model.jnt_limited[1:].all() if ranges else not plant.model.jnt_limited.any())
    assert (plant.model.actuator_ctrllimited.all() if motors_limited
            else not plant.model.actuator_ctrllimited.any())
    assert plant.ground is None and plant.conditions.ground is None
    assert not plant.conditions.paper_settings
    assert np.array_equal(plant.model.geom_contype, MujocoPlant(model1).model.geom_contype)
    knee = model1.joint_names.index("l_knee")
    tau = np.zeros(model1.n_joints)
    tau[knee] = 1000.0  # over the shipped 300 N m
    plant.reset(standing_configuration(model1, 0.80))
    plant.step(tau)
    act = [plant.model.actuator(a).name for a in range(plant.model.nu)].index("l_knee")
    assert plant.data.actuator_force[act] == pytest.approx(300.0 if motors_limited else 1000.0)
    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05, conditions=name)
    assert log.conditions == name
    assert log.controller_config["clip_torques"] is motors_limited


def test_conditions_are_chosen_by_name_with_typed_errors():
    assert make_conditions("paper") is PAPER
    assert make_conditions("paper").with_friction(0.7).ground.mu == 0.7
    # conditions built in code: a string for a flag read as True, a ground of the wrong kind
    # failed in the run as an AttributeError
    from qpforce.sim.conditions import PlantConditions

    for kwargs, message in (({"joint_limits": "no"}, "joint_limits must be True or False"),
                            ({"ground": "springs"}, "ground must be a CornerSpringGround"),
                            ({"name": ""}, "name must not be empty"),
                            ({"description": None}, "description must be a string")):
        with pytest.raises(ConfigError, match=message):
            PlantConditions(**({"name": "mine", "description": "a plant"} | kwargs))
    with pytest.raises(ConfigError, match="friction bound mu must be a number"):
        PAPER.with_friction("abc")
    with pytest.raises(UnknownNameError, match="available: ideal-motors, no-joint-limits, "
                                               "paper, realistic, unlimited"):
        make_conditions("mars")
    for wrong in (["paper"], 5, None):  # a list was an unhashable-type TypeError
        with pytest.raises(ConfigError, match="conditions must be a name, one of ideal-motors, "
                                              "no-joint-limits, paper, realistic, unlimited, "
                                              "or a PlantConditions"):
            make_conditions(wrong)
    with pytest.raises(ConfigError, match="stiffness_N_per_m"):
        CornerSpringGround(stiffness_N_per_m=-1.0)
    with pytest.raises(ConfigError, match="substeps"):
        CornerSpringGround(substeps=0)
    with pytest.raises(ConfigError, match="mu"):
        CornerSpringGround(mu=float("nan"))


@pytest.mark.parametrize(("name", "value"), [
    ("stiffness_N_per_m", "1e5"), ("stiffness_N_per_m", True), ("damping_Ns_per_m", None),
    ("tangential_damping_Ns_per_m", [1.0]), ("mu", "0.5"), ("mu", True)])
def test_a_corner_ground_of_no_numbers_is_refused_naming_the_setting(name, value):
    """Text, None or a bool for a spring's setting is a ConfigError naming it (numpy's
    TypeError from isfinite before; True was taken as 1 N/m)."""
    with pytest.raises(ConfigError, match=f"CornerSpringGround.{name} must be"):
        CornerSpringGround(**{name: value})


@pytest.mark.parametrize("scenario,duration,keys,tolerance", [
    ("squat", 5.0, ("z",), 0.05),         # CoM z RMS within 5 % of MuJoCo's contact
    ("reach", 6.0, ("x", "y", "z"), 0.1),  # swing-foot RMS within 10 %
])
def test_squat_and_reach_track_on_the_spring_ground_as_on_mujoco(model1, scenario, duration,
                                                                  keys, tolerance):
    results = {}
    for conditions in ("realistic", "paper"):
        log = simulate(model1, make_scenario(scenario), solvers.make("pinv"), duration,
                       conditions=conditions)
        results[conditions] = compute_metrics(log)
        assert not log.fell
    metric = "com_rms_m" if scenario == "squat" else "swing_rms_m"
    for key in keys:
        real = results["realistic"][metric][key]
        assert results["paper"][metric][key] == pytest.approx(real, rel=tolerance, abs=2e-4)
    assert results["paper"]["conditions"] == "paper" and results["paper"]["mu"] is None
    assert results["paper"]["zmp_inside_fraction"] > 0.99


def test_a_lifted_foot_carries_no_force(model1):
    """The reach lifts the right foot: its measured force is exactly zero while it is up."""
    log = simulate(model1, make_scenario("reach"), solvers.make("pinv"), 7.5,
                   conditions="paper")
    right = log.groups.index("right_foot")
    up = log["foot_position"][:, right, 2] > 0.005
    assert up.sum() > 500
    assert not log["forces_measured"][up, right].any()


def test_cli_runs_the_paper_conditions(tmp_path):
    out = tmp_path / "paper"
    assert main(["run", "squat", "--conditions", "paper", "--duration", "0.5", "--quiet",
                 "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["conditions"] == "paper" and metrics["mu"] is None
    assert metrics["friction_violations"] is None and not metrics["fell"]
    with pytest.raises(SystemExit):
        main(["run", "squat", "--conditions", "moon"])


def test_mujoco_sees_the_corner_forces_as_applied_forces(model1):
    """The generalized force written by the ground equals sum_i J_i^T f_i with each corner's
    translational Jacobian from mj_jacSite (an independent computation)."""
    plant = MujocoPlant(model1, conditions="paper")
    q = standing_configuration(model1, 0.80)
    plant.reset(q)
    plant.data.qpos[2] -= 0.002  # 2 mm into the floor
    mujoco.mj_forward(plant.model, plant.data)
    mujoco.mj_step1(plant.model, plant.data)
    plant.ground.apply(plant.model, plant.data)
    expected = np.zeros(plant.model.nv)
    jac = np.zeros((3, plant.model.nv))
    for i, sid in enumerate(plant.ground.site_ids):
        mujoco.mj_jacSite(plant.model, plant.data, jac, None, int(sid))
        expected += jac.T @ plant.ground.forces_in_world[i]
    assert plant.ground.forces_in_world[:, 2].min() > 0
    np.testing.assert_allclose(plant.data.qfrc_applied, expected, atol=1e-9)


def test_a_light_foot_gets_the_substeps_its_damping_needs():
    """The corners' explicit damping n_c b h / m stays at most 1: Model I's 2 kg feet keep the
    paper's 0.5 ms step, lighter feet get a finer one, never coarser than asked."""
    ground = CornerSpringGround()
    assert ground.stable_substeps(1e-3, 4, 2.0) == 2
    assert ground.stable_substeps(1e-3, 4, 0.608) == 7
    assert ground.stable_substeps(1e-3, 4, 20.0) == 2  # a heavy foot: the set minimum
    assert CornerSpringGround(substeps=5).stable_substeps(1e-3, 4, 2.0) == 5
    soft = CornerSpringGround(damping_Ns_per_m=100.0, tangential_damping_Ns_per_m=300.0)
    assert soft.stable_substeps(1e-3, 4, 0.3) == 4  # the larger damping, tangential here


def test_the_g1_stands_on_the_spring_ground_without_chatter():
    """Independent of the substep rule: on the G1's 0.61 kg feet the measured corner forces
    follow the commanded ones within a few percent of the weight (at the paper's 0.5 ms
    step they chattered between 0 and twice the weight, an RMS error of 640 N)."""
    robot = robots.load("g1")
    log = simulate(robot, make_scenario("squat"), solvers.make("pinv"), 1.0, conditions="paper")
    metrics = compute_metrics(log)
    weight = robot.mass_kg * G
    assert not metrics["fell"]
    assert metrics["contact_force_rms_N"] < 0.05 * weight
    assert metrics["zmp_rms_m"] < 0.005
