"""Swing-foot placement strategies: the paper's mirror law and the capture-point adaptation."""

import numpy as np
import pytest

from qpforce import ConfigError, UnknownNameError
from qpforce.control.placement import CapturePointPlacement, MirrorPlacement, make_placement
from qpforce.scenarios import make_scenario

OMEGA = np.sqrt(9.81 / 0.8)


def test_mirror_is_eq_22():
    com, vel, p = np.array([0.1, 0.02, 0.8]), np.array([0.5, -0.1, 0.0]), np.array([0.0, 0.05])
    q, v, adapted = MirrorPlacement().target(com, vel, p, -1.0, 0.0, 0.2)
    assert not adapted
    np.testing.assert_allclose(q - com[:2], -(p - com[:2]))  # r_Q = -r_P from the CoM
    np.testing.assert_allclose(v, 2 * vel[:2])


def test_capture_point_is_the_lipm_one():
    com, vel = np.array([0.1, 0.0, 0.8]), np.array([0.7, -0.35, 0.0])
    xi = CapturePointPlacement.capture_point(com, vel)
    np.testing.assert_allclose(xi, com[:2] + vel[:2] / OMEGA)
    # a foot at xi stops the LIPM: x'' = omega^2 (x - xi) from x0 with x0' = omega (xi - x0)
    # keeps x - xi = (x0 - xi) e^{-omega t} -> 0 (integrated, independent of the code)
    x, xd, dt = com[0], vel[0], 1e-5
    for _ in range(150000):  # 1.5 s: the error decays as e^{-omega t} to 0.5 %
        xd += OMEGA**2 * (x - xi[0]) * dt
        x += xd * dt
    assert abs(x - xi[0]) < 0.02 * abs(com[0] - xi[0]) and abs(xd) < 0.02 * abs(vel[0])


def test_the_steady_gait_is_left_to_the_mirror_law():
    """Unpushed, the capture point lies within stride + v_nominal / omega: no change."""
    cp = CapturePointPlacement()
    p = np.array([0.0, -0.055])
    com, vel = np.array([0.1, 0.0, 0.8]), np.array([0.5, 0.0, 0.0])  # CoM over the front
    q_cp, _, adapted = cp.target(com, vel, p, 1.0, 0.0, 0.2)
    assert not adapted
    q_mirror, _, _ = MirrorPlacement().target(com, vel, p, 1.0, 0.0, 0.2)
    np.testing.assert_allclose(q_cp, q_mirror)


def test_after_a_push_from_behind_the_step_moves_toward_the_capture_point_within_reach():
    cp = CapturePointPlacement()
    p = np.array([0.0, -0.055])
    com, vel = np.array([0.05, 0.0, 0.8]), np.array([2.5, 0.0, 0.0])  # Delta v = 2 m/s
    xi = cp.capture_point(com, vel)
    q, _, adapted = cp.target(com, vel, p, 1.0, 0.0, 0.45)
    q_mirror, _, _ = MirrorPlacement().target(com, vel, p, 1.0, 0.0, 0.45)
    assert adapted and q[0] > q_mirror[0]  # further out than the mirror
    assert np.linalg.norm(q - xi) < np.linalg.norm(q_mirror - xi)
    assert np.linalg.norm(q - com[:2]) <= cp.max_reach_m + 1e-12  # within reach


@pytest.mark.parametrize("heading", [0.0, 0.7])
def test_a_push_sideways_does_not_cross_the_legs(heading):
    """Pushed to the robot's right while the left foot swings over the right stance foot:
    the mirror target crosses to the right of the stance foot, the capture-point target
    stays at least min_width_m on the left, across the heading."""
    cp = CapturePointPlacement()
    rot = np.array([[np.cos(heading), -np.sin(heading)], [np.sin(heading), np.cos(heading)]])
    lateral = rot @ np.array([0.0, 1.0])
    p = rot @ np.array([0.0, -0.055])
    com = np.array([*(rot @ np.array([0.0, -0.10])), 0.8])  # CoM already right of P
    vel = np.array([*(rot @ np.array([0.4, -1.3])), 0.0])
    q_mirror, _, _ = MirrorPlacement().target(com, vel, p, 1.0, heading, 0.2)
    q, _, adapted = cp.target(com, vel, p, 1.0, heading, 0.2)
    assert (q_mirror - p) @ lateral < 0  # the mirror law crosses
    assert adapted and (q - p) @ lateral >= cp.min_width_m - 1e-12


def test_placement_is_chosen_by_name_with_typed_errors():
    assert make_placement("mirror") == MirrorPlacement()
    assert make_placement("capture-point", max_reach_m=0.5).max_reach_m == 0.5
    with pytest.raises(UnknownNameError, match="available: capture-point, mirror"):
        make_placement("hop")
    with pytest.raises(ConfigError, match="max_reach_m"):
        make_placement("capture-point", max_reach_m=-1.0)
    with pytest.raises(ConfigError, match="unexpected keyword"):
        make_placement("mirror", reach=1.0)
    walk = make_scenario("driven-walk", **{"swc.placement": "capture-point"})
    assert walk.config.swc.placement == "capture-point"
    with pytest.raises(UnknownNameError, match="unknown foot placement 'hop'"):
        make_scenario("driven-walk", **{"swc.placement": "hop"})


def test_a_pushed_step_lands_on_the_capture_point_when_it_is_within_reach():
    """CoM 0.26 m past the stance point at 1.5 m/s (a push from behind): the capture point
    lies beyond the stride plus the gait's lead, within the leg's reach of the CoM, and the
    new stance foot (a 0.15 x 0.10 m sole centred on the target) contains it."""
    cp = CapturePointPlacement()
    p = np.array([0.0, -0.055])
    com, vel = np.array([0.26, 0.0, 0.8]), np.array([1.5, 0.0, 0.0])
    xi = cp.capture_point(com, vel)
    assert np.linalg.norm(xi - com[:2]) <= cp.max_reach_m
    q, _, adapted = cp.target(com, vel, p, 1.0, 0.0, 0.3)  # stride 0.2 s x 1.5 m/s
    assert adapted
    assert abs(xi[0] - q[0]) <= 0.075 and abs(xi[1] - q[1]) <= 0.05
