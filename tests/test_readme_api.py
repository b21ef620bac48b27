"""The README's "API in a dozen lines" runs as written (durations shortened)."""

import numpy as np


def test_readme_api_snippet():
    import qpforce
    from qpforce import robots, scenarios, solvers

    robot = robots.load("model1")
    dist = solvers.make("pinv")
    log = qpforce.simulate(robot, scenarios.make_scenario("squat"), dist, duration_s=0.5)
    rms = qpforce.metrics.compute_metrics(log)["com_rms_m"]
    assert set(rms) == {"x", "y", "z"}
    walk = qpforce.simulate(robot, scenarios.make_scenario("driven-walk"), dist, 0.5,
                            conditions="paper")
    assert walk.conditions == "paper" and not walk.fell
    pts = np.array([[0.1, 0.105, 0], [0.1, 0.005, 0], [-0.05, 0.005, 0], [-0.05, 0.105, 0],
                    [0.1, -0.005, 0], [0.1, -0.105, 0], [-0.05, -0.105, 0], [-0.05, -0.005, 0]])
    com = np.array([0.0, 0.0, 0.8])
    problem = qpforce.ContactProblem(points_in_world=pts, com_in_world=com,
                                     force_in_world=[0, 0, 736.0],
                                     desired_zmp_in_world=[0.02, 0])
    forces = dist.distribute(problem).forces_in_world
    assert forces.shape == (8, 3) and np.isclose(forces[:, 2].sum(), 736.0)
