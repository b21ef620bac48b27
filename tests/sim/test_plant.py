"""The MuJoCo plant: what it is built from and what it reports."""

import numpy as np
import pytest

from qpforce import simulate, solvers
from qpforce.scenarios import make_scenario
from qpforce.sim.plant import MujocoPlant


@pytest.mark.parametrize("scale", [0.5, 2.0])
def test_a_mass_scaled_plant_reports_its_own_centre_of_mass(model1, scale):
    """A uniform mass scale moves no CoM: MuJoCo's subtree CoM (the plant's ``com()``, the
    fall test's and the tip test's) against the mass-weighted mean of the bodies' CoMs."""
    q, v = make_scenario("squat").initial_state(model1)
    nominal, scaled = MujocoPlant(model1), MujocoPlant(model1, mass_scale=scale)
    for plant in (nominal, scaled):
        plant.reset(q, v)
    masses, centres = scaled.model.body_mass[1:], scaled.data.xipos[1:]
    weighted = (masses[:, None] * centres).sum(axis=0) / masses.sum()
    np.testing.assert_allclose(scaled.com(), weighted, atol=1e-9)
    np.testing.assert_allclose(scaled.com(), nominal.com(), atol=1e-9)
    assert scaled.model.body_subtreemass[0] == pytest.approx(scale * model1.mass_kg)


def test_a_twice_heavier_plant_sags_without_a_false_fall(model1):
    """The controller's model is half the plant's mass: the squat sags (the GAF's gravity
    term is half the weight) but stays well above the fall test's half height."""
    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 1.0,
                   plant_mass_scale=2.0)
    assert not log.fell
    assert log["com"][:, 2].min() > 0.5  # the fall test: below 0.395 m


def test_a_friction_beyond_what_mujocos_pyramid_holds_is_refused(model1):
    """Above mu = 5 MuJoCo's pyramidal contact lets the feet sink (a squat falls at mu = 10);
    the paper's corner ground has no such bound."""
    from qpforce import ConfigError, PlantVariation

    with pytest.raises(ConfigError, match="mu must be at most 5 on MuJoCo's contact"):
        MujocoPlant(model1, mu=10.0)
    for patch in (100.0, 1e-4):
        with pytest.raises(ConfigError, match=r"friction_patch_mu must be in \[0.001, 5\]"):
            PlantVariation(friction_patch_mu=patch)
    MujocoPlant(model1, mu=10.0, conditions="paper")
    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.5, mu=5.0)
    assert not log.fell and np.abs(log["com"][:, 2] - log["com_ref"][:, 2]).max() < 0.012


def test_a_friction_below_what_mujocos_pyramid_holds_is_refused(model1):
    """Below mu = 1e-3 MuJoCo's pyramid closes onto the normal: at 1e-4 the robot standing
    in the squat sank 8 cm and tipped within 1 s, at 1e-5 the simulation diverged, and both
    were reported as runs. At the bound the same second stands as at mu = 1 (an icy floor
    does not trouble a robot standing still); the corner ground takes any friction."""
    from qpforce import ConfigError

    with pytest.raises(ConfigError, match="mu must be at least 0.001 on MuJoCo's contact"):
        MujocoPlant(model1, mu=1e-4)
    MujocoPlant(model1, mu=1e-4, conditions="paper")
    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 1.0, mu=1e-3)
    assert not log.fell and np.abs(log["com"][:, 2] - log["com_ref"][:, 2]).max() < 0.012


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"mu": "0.5"}, "mu must be a finite number > 0 or None"),
    ({"scene": "table"}, "scene must be a callable"),
    ({"variation": {"slope_deg": 5}}, r"variation must be a PlantVariation \(e.g."),
])
def test_a_plants_arguments_of_the_wrong_kind_are_refused(model1, kwargs, message):
    """The plant's arguments of the wrong kind are ConfigErrors naming them: numpy's
    TypeError, "'str' object is not callable" and an AttributeError before."""
    from qpforce import ConfigError

    with pytest.raises(ConfigError, match=f"MujocoPlant: {message}"):
        MujocoPlant(model1, **kwargs)
    with pytest.raises(ConfigError, match="MujocoPlant: robot must be a RobotModel"):
        MujocoPlant("model1")


def test_a_reset_to_a_state_of_the_wrong_size_is_refused(model1):
    """reset() of a q or v of the wrong size or with a NaN is a ConfigError giving nq and nv
    (an IndexError of the conversion, or MuJoCo resetting the NaN state later)."""
    from qpforce import ConfigError

    plant = MujocoPlant(model1)
    q, v = make_scenario("squat").initial_state(model1)
    nq, nv = model1.model.nq, model1.model.nv
    with pytest.raises(ConfigError, match=rf"nq = {nq} and nv = {nv}.*got shapes \(3,\)"):
        plant.reset(np.zeros(3))
    with pytest.raises(ConfigError, match=r"got shapes .* \(4,\)"):
        plant.reset(q, np.zeros(4))
    with pytest.raises(ConfigError, match="with non-finite entries"):
        plant.reset(np.full(nq, np.nan), v)
    plant.reset(q)  # v None: at rest
    assert np.all(plant.data.qvel == 0.0)


@pytest.mark.parametrize("text", [None, 5, ("1", "100,0,0", "0.1")])
def test_a_push_to_parse_that_is_not_text_is_refused(text):
    """Push.parse of no text said "'NoneType' object has no attribute 'split'"."""
    from qpforce import ConfigError
    from qpforce.sim.plant import Push

    with pytest.raises(ConfigError, match="the text T:FX,FY,FZ:DUR, e.g. '2.0:150,0,0:0.2'"):
        Push.parse(text)


def test_a_push_on_a_body_not_in_the_model_names_the_bodies(model1):
    """The error said only that the body is not in the model, not which are."""
    from qpforce import ConfigError
    from qpforce.sim.plant import Push

    with pytest.raises(ConfigError, match=r"'hand' is not in the model; give one of its bodies "
                                          r"\(pelvis, .*\) or None for its floating base "
                                          r"\('pelvis'\)"):
        MujocoPlant(model1).add_pushes([Push(1.0, (10.0, 0.0, 0.0), 0.1, "hand")])


def test_the_logs_push_force_is_what_the_plant_applied(model1):
    """The log's push_force was derived on k dt: it showed the walks' start push (0.2 s for
    0.1 s; 0.2 + 0.1 > 0.3) on 101 ticks where the plant applied 100, and a push at 4 s from
    tick 4000 where the plant, on MuJoCo's clock (a sum of time steps), applied it from
    4001. The plant now reports the ticks it applied each push on, and the log shows those:
    the impulse is the force times 100 ticks."""
    from qpforce.sim.plant import Push

    plant = MujocoPlant(model1)
    q, v = make_scenario("squat").initial_state(model1)
    plant.reset(q, v)
    pushes = [Push(0.2, (100.0, 0.0, 0.0), 0.1), Push(4.0, (0.0, -50.0, 0.0), 0.1)]
    plant.add_pushes(pushes)
    applied = []
    for _ in range(4200):
        plant.step(np.zeros(model1.n_joints))
        applied.append(plant._xfrc.any())
    reported = plant.applied_push_ticks()
    assert list(np.flatnonzero(applied)) == [*reported[0], *reported[1]]
    assert [len(ticks) for ticks in reported] == [100, 100]
    assert [len(p.ticks(plant.dt)) for p in pushes] == [100, 100]
    plant.reset(q, v)
    assert plant.applied_push_ticks() == [range(0), range(0)]
    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.4,
                   pushes=pushes[:1])
    pushed = np.flatnonzero(log["push_force"][:, 0])
    assert list(pushed) == list(reported[0])
    impulse = log["push_force"][:, 0].sum() * plant.dt
    assert impulse == pytest.approx(100.0 * 0.1, rel=1e-12)


def test_pushes_on_two_bodies_at_once_each_act_on_their_own_body(model1):
    """A push on the torso and one on the pelvis at the same time: the plant summed both
    onto the last one's body (the torso took 150 N, the pelvis none)."""
    from qpforce.sim.plant import Push

    plant = MujocoPlant(model1)
    q, v = make_scenario("squat").initial_state(model1)
    plant.reset(q, v)
    plant.add_pushes([Push(0.0, (100.0, 0.0, 0.0), 0.01, "pelvis"),
                      Push(0.0, (0.0, 50.0, 0.0), 0.01, "torso")])
    plant.step(np.zeros(model1.n_joints))
    pelvis, torso = (plant.model.body(name).id for name in ("pelvis", "torso"))
    np.testing.assert_array_equal(plant._xfrc[pelvis, :3], [100.0, 0.0, 0.0])
    np.testing.assert_array_equal(plant._xfrc[torso, :3], [0.0, 50.0, 0.0])
    forces = plant.push_forces(0.005)
    assert set(forces) == {pelvis, torso}
    body, total = plant.push_force(0.005)
    np.testing.assert_array_equal(total, [100.0, 50.0, 0.0])


def test_a_friction_beyond_mujocos_pyramid_is_refused_on_furniture_under_the_paper_ground():
    """Under --conditions paper the mu bound of MuJoCo's contact was skipped, but the
    table-lean's hands still rest on MuJoCo's contact: at mu = 10 they sank 27 cm through
    the table (0.92 -> 0.65 m) carrying 3 % of the weight, and the run reported no fall.
    The corner ground without furniture takes any mu."""
    from qpforce import ConfigError, robots

    model2 = robots.load("model2")
    table = make_scenario("table-lean")
    table.initial_state(model2)
    with pytest.raises(ConfigError, match="mu must be at most 5 on MuJoCo's contact .* the "
                                          "scene's furniture stands"):
        MujocoPlant(model2, mu=10.0, conditions="paper", scene=table.scene_editor())
    MujocoPlant(model2, mu=5.0, conditions="paper", scene=table.scene_editor())
    MujocoPlant(model2, mu=10.0, conditions="paper")


def test_the_floors_friction_is_the_controllers_unless_a_config_says_otherwise(model1):
    """simulate(mu=0.3) changed the floor alone while the controller planned for mu = 1 (the
    command line's --mu sets both): without a base_config the controller now takes the
    floor's mu; a base_config believing another friction is warned of and kept."""
    import dataclasses
    import warnings

    from qpforce import ControllerConfig, compute_metrics

    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05, mu=0.3)
    assert compute_metrics(log)["controller_config"]["mu"] == 0.3
    assert log.plant_mu == 0.3
    config = ControllerConfig()
    with pytest.warns(UserWarning, match=r"the floor's friction is mu = 0.3 but base_config.mu "
                                         r"= 1: .*mu=0.3"):
        log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05, mu=0.3,
                       base_config=config)
    assert compute_metrics(log)["controller_config"]["mu"] == 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05, mu=0.3,
                 base_config=dataclasses.replace(config, mu=0.3))
