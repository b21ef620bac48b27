"""Metrics that say when the robot was off the ground."""

from qpforce import compute_metrics, robots, solvers
from qpforce.cli import _summary
from qpforce.scenarios import make_scenario
from qpforce.sim.loop import simulate
from qpforce.sim.plant import Push


def test_a_launched_robot_shows_in_the_feet_loaded_fraction_and_the_summary():
    """A 3000 N upward push on the pelvis for 0.3 s throws Model I off the ground: the feet
    carry no load for most of the run, which the summary line says beside the ZMP's share."""
    model = robots.load("model1")
    standing = compute_metrics(simulate(model, make_scenario("squat"), solvers.make("pinv"),
                                        0.6))
    assert standing["feet_loaded_fraction"] == 1.0
    launched = compute_metrics(simulate(model, make_scenario("squat"), solvers.make("pinv"),
                                        1.0, pushes=[Push(0.1, (0.0, 0.0, 3000.0), 0.3)]))
    assert launched["feet_loaded_fraction"] < 0.5
    assert "of ticks with the feet on the ground" in _summary("squat", "pinv", launched)
    assert "feet on the ground" not in _summary("squat", "pinv", standing)
