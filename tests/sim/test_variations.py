"""Plant variations: the edited MuJoCo model checked by MuJoCo's own queries (ray casts, the
subtree CoM), and the closed loop on a slope and over a step."""

import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from qpforce import ConfigError, PlantVariation, compute_metrics, solvers
from qpforce.scenarios import make_scenario
from qpforce.sim.loop import simulate
from qpforce.sim.plant import MujocoPlant


def _ground_height(plant: MujocoPlant, x: float, y: float = 0.3) -> tuple[float, str]:
    """Height of the ground below (x, y) and the geom hit, by a ray cast from 1 m up (y off
    the robot)."""
    mujoco.mj_forward(plant.model, plant.data)  # the geoms' world poses
    geom = np.zeros(1, dtype=np.int32)
    dist = mujoco.mj_ray(plant.model, plant.data, np.array([x, y, 1.0]), np.array([0, 0, -1.0]),
                         None, 1, -1, geom)
    return 1.0 - dist, plant.model.geom(int(geom[0])).name


def test_a_step_down_and_a_step_up_are_where_asked(model1):
    down = MujocoPlant(model1, variation=PlantVariation(step_height_m=-0.01, step_x_m=0.5))
    assert _ground_height(down, 0.4)[0] == pytest.approx(0.0, abs=1e-9)
    assert _ground_height(down, 0.6)[0] == pytest.approx(-0.01, abs=1e-9)
    up = MujocoPlant(model1, variation=PlantVariation(step_height_m=0.02, step_x_m=0.7))
    assert _ground_height(up, 0.6)[0] == pytest.approx(0.0, abs=1e-9)
    assert _ground_height(up, 0.8)[0] == pytest.approx(0.02, abs=1e-9)


def test_the_slope_rises_toward_plus_x_and_the_robot_starts_flat_on_it(model1):
    variation = PlantVariation(slope_deg=5.0)
    plant = MujocoPlant(model1, variation=variation)
    for x in (-1.0, 1.0):
        assert _ground_height(plant, x)[0] == pytest.approx(x * math.tan(math.radians(5)),
                                                            abs=1e-9)
    q0, _ = make_scenario("squat").initial_state(model1)
    q = variation.initial_state(model1, q0)
    data = model1.model.createData()
    pin.framesForwardKinematics(model1.model, data, q)
    corners = np.array([data.oMf[model1.frame_id(s)].translation
                        for g in model1.foot_groups for s in model1.spec.contact_groups[g]])
    assert np.allclose(corners[:, 2], corners[:, 0] * math.tan(math.radians(5)), atol=1e-9)
    assert np.allclose(data.oMi[1].rotation, np.eye(3), atol=1e-12)  # the pelvis upright


def test_a_friction_patch_and_soft_ground_set_their_contact_parameters(model1):
    plant = MujocoPlant(model1, variation=PlantVariation(
        friction_patch_mu=0.3, friction_patch_x_m=(0.3, 1.0), ground_time_constant_s=0.02),
        mu=0.9)
    height, name = _ground_height(plant, 0.5)
    assert name == "ground_friction_patch" and height == pytest.approx(0.001)
    assert plant.model.geom_friction[plant.model.geom(name).id, 0] == pytest.approx(0.3)
    assert _ground_height(plant, 1.2)[1] == "floor"
    assert plant.model.geom("floor").solref[0] == pytest.approx(0.02)


def test_the_com_offset_moves_the_plants_com_by_its_share(model1):
    offset = np.array([0.03, -0.01, 0.02])
    plain, shifted = MujocoPlant(model1), MujocoPlant(
        model1, variation=PlantVariation(com_offset_m=tuple(offset)))
    q0, v0 = make_scenario("squat").initial_state(model1)
    for plant in (plain, shifted):
        plant.reset(q0, v0)
    heaviest = int(np.argmax(plain.model.body_mass))
    rotation = plain.data.xmat[heaviest].reshape(3, 3)
    share = plain.model.body_mass[heaviest] / plain.model.body_mass.sum()
    assert np.allclose(shifted.com() - plain.com(), share * rotation @ offset, atol=1e-12)


def test_the_inertia_scale_scales_every_body(model1):
    plain, scaled = MujocoPlant(model1), MujocoPlant(
        model1, variation=PlantVariation(inertia_scale=1.5))
    assert np.allclose(scaled.model.body_inertia, 1.5 * plain.model.body_inertia)
    assert np.allclose(scaled.model.body_mass, plain.model.body_mass)


@pytest.mark.parametrize("height_m", [0.02, -0.05])
def test_a_patch_beyond_a_step_lies_on_the_floor_there(model1, height_m):
    """A friction patch wholly beyond a step is laid on the floor's height there, up or down
    (MuJoCo's ray casts: the patch 1 mm above the step's top), one wholly before it on z = 0;
    a patch over the step, or a step or patch on a slope (level slabs on a tilted floor:
    buried or floating), is refused."""
    beyond = MujocoPlant(model1, variation=PlantVariation(
        step_height_m=height_m, step_x_m=0.5, friction_patch_mu=0.2, friction_patch_x_m=(0.6,
                                                                                     1.0)))
    height, name = _ground_height(beyond, 0.8)
    assert name == "ground_friction_patch" and height == pytest.approx(height_m + 0.001)
    assert _ground_height(beyond, 1.2)[0] == pytest.approx(height_m, abs=1e-9)
    before = MujocoPlant(model1, variation=PlantVariation(
        step_height_m=height_m, step_x_m=0.5, friction_patch_mu=0.2, friction_patch_x_m=(0.1,
                                                                                     0.5)))
    assert _ground_height(before, 0.3) == (pytest.approx(0.001), "ground_friction_patch")
    with pytest.raises(ConfigError, match="spans the step at x = 0.5 m"):
        PlantVariation(step_height_m=height_m, friction_patch_mu=0.2)  # patch 0.3..1.3 m
    for feature in ({"step_height_m": height_m}, {"friction_patch_mu": 0.2}):
        with pytest.raises(ConfigError, match="slope_deg cannot be combined with"):
            PlantVariation(slope_deg=10.0, **feature)


@pytest.mark.parametrize("time_constant_s", [1e-6, 0.001, 0.00199])
def test_a_ground_stiffer_than_mujoco_resolves_is_refused(model1, time_constant_s):
    """MuJoCo raises a contact time constant below twice the physics step (1 ms) to 2 ms: a
    shorter one would change nothing (the same trajectory bit for bit), so it is refused;
    2 ms itself is taken."""
    with pytest.raises(ConfigError, match="at least 0.002 s, twice"):
        MujocoPlant(model1, variation=PlantVariation(ground_time_constant_s=time_constant_s))
    plant = MujocoPlant(model1, variation=PlantVariation(ground_time_constant_s=0.002))
    assert plant.model.geom("floor").solref[0] == pytest.approx(0.002)


@pytest.mark.parametrize("settings", [
    {"slope_deg": 45.0}, {"inertia_scale": 0.0}, {"inertia_scale": 1e9},
    {"inertia_scale": 0.01}, {"com_offset_m": (0.1, 0.0)},
    {"com_offset_m": (5.0, 0.0, 0.0)}, {"friction_patch_mu": 100.0},
    {"friction_patch_x_m": (1.0, 0.5)}, {"friction_patch_mu": -0.1},
    {"ground_time_constant_s": float("nan")}, {"step_height_m": "1cm"}])
def test_bad_variations_are_typed_errors(settings):
    with pytest.raises(ConfigError, match=next(iter(settings))):
        PlantVariation(**settings)
    with pytest.raises(ConfigError, match="variations: com_offset_m"):
        PlantVariation.from_settings({"slope": 5})


def test_a_position_without_what_it_places_is_refused():
    """``step_x_m`` or ``friction_patch_x_m`` alone changes nothing: refused, not ignored."""
    with pytest.raises(ConfigError, match="step_x_m places the step; give step_height_m"):
        PlantVariation.from_settings({"step_x_m": 0.5})
    with pytest.raises(ConfigError, match="give friction_patch_mu too"):
        PlantVariation.from_settings({"friction_patch_x_m": [0.1, 0.5]})
    assert PlantVariation.from_settings({"step_x_m": 0.5, "step_height_m": 0.01}).step_x_m == 0.5


@pytest.mark.parametrize("step_x_m", [0.0, 0.099, -1.0])
def test_a_step_up_under_or_behind_the_feet_is_refused(model1, step_x_m):
    """The floor rises at ``step_x_m``: with the soles' toes at 0.10 m, a step up there or
    behind would start the feet inside the slab. A step down there starts them over the
    drop, in the air (the run of the feet never on the ground, tests/sim/test_loop.py)."""
    q, _ = make_scenario("squat").initial_state(model1)
    with pytest.raises(ConfigError, match="give a step_x_m beyond 0.100 m"):
        PlantVariation(step_height_m=0.05, step_x_m=step_x_m).initial_state(model1, q)
    for height_m, x_m in ((0.05, 0.11), (-0.05, step_x_m)):
        variation = PlantVariation(step_height_m=height_m, step_x_m=x_m)
        assert np.array_equal(variation.initial_state(model1, q), q)


def test_the_squat_holds_on_a_5_degree_slope(model1):
    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 4.0,
                   variation=PlantVariation(slope_deg=5.0))
    m = compute_metrics(log)
    assert not m["fell"] and max(m["com_rms_m"].values()) < 0.015
    assert m["plant_variation"]["slope_deg"] == 5.0


def test_the_half_speed_walk_steps_down_a_centimetre(model1):
    scenario = make_scenario("speed-walk", speed_mps=0.5, pushes=())
    log = simulate(model1, scenario, solvers.make("pinv"), 6.0,
                   variation=PlantVariation(step_height_m=-0.01, step_x_m=0.5))
    assert not log.fell
    assert log["com"][-1, 0] > 1.0  # it walked past the step
    feet_z = log["foot_position"][-1, :, 2]
    assert feet_z.min() < -0.005  # and its stance foot stands on the lower floor


def test_floor_features_a_standing_scenario_never_reaches_are_warned_about(model1):
    """The squat does not step: a step 0.5 m ahead or a friction patch from 0.3 m on
    changes nothing in its run, which simulate says; the same patch under the soles (toes
    at 0.10 m, heels at -0.05 m) acts, and a walk, which reaches both, is not warned."""
    import warnings

    q, _ = make_scenario("squat").initial_state(model1)
    away = PlantVariation(step_height_m=0.02, step_x_m=1.5, friction_patch_mu=0.3)
    assert away.features_away_from_feet(model1, q) == ["step_height_m", "friction_patch_mu"]
    under = PlantVariation(friction_patch_mu=0.3, friction_patch_x_m=(0.0, 1.0))
    assert under.features_away_from_feet(model1, q) == []
    with pytest.warns(UserWarning) as caught:
        simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05, variation=away)
    messages = [str(w.message) for w in caught]
    assert any("step_height_m changes nothing" in m and "x = 1.5 m" in m for m in messages)
    assert any("friction_patch_mu changes nothing" in m and "0.3..1.3 m" in m for m in messages)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05, variation=under)
        simulate(model1, make_scenario("driven-walk"), solvers.make("pinv"), 0.05,
                 variation=away)
