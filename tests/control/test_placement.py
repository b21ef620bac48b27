"""Swing-foot placement strategies: the paper's mirror law and the capture-point adaptation."""

import numpy as np
import pytest

from qpforce import ConfigError, UnknownNameError
from qpforce.control.placement import CapturePointPlacement, MirrorPlacement, make_placement
from qpforce.scenarios import make_scenario

OMEGA = np.sqrt(9.81 / 0.8)


def test_mirror_is_eq_22():
    com, vel, p = np.array([0.1, 0.02, 0.8]), np.array([0.5, -0.1, 0.0]), np.array([0.0, 0.05])
    q, v, adapted, step_now = MirrorPlacement().target(com, vel, p, -1.0, 0.0, 0.2)
    assert not adapted and not step_now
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
    q_cp, _, adapted, _ = cp.target(com, vel, p, 1.0, 0.0, 0.2)
    assert not adapted
    q_mirror, *_ = MirrorPlacement().target(com, vel, p, 1.0, 0.0, 0.2)
    np.testing.assert_allclose(q_cp, q_mirror)


def test_after_a_push_from_behind_the_step_moves_toward_the_capture_point_within_reach():
    cp = CapturePointPlacement()
    p = np.array([0.0, -0.055])
    com, vel = np.array([0.05, 0.0, 0.8]), np.array([2.5, 0.0, 0.0])  # Delta v = 2 m/s
    xi = cp.capture_point(com, vel)
    q, _, adapted, _ = cp.target(com, vel, p, 1.0, 0.0, 0.45)
    q_mirror, *_ = MirrorPlacement().target(com, vel, p, 1.0, 0.0, 0.45)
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
    q_mirror, *_ = MirrorPlacement().target(com, vel, p, 1.0, heading, 0.2)
    q, _, adapted, _ = cp.target(com, vel, p, 1.0, heading, 0.2)
    assert (q_mirror - p) @ lateral < 0  # the mirror law crosses
    assert adapted and (q - p) @ lateral >= cp.min_width_m - 1e-12


def test_placement_is_chosen_by_name_with_typed_errors():
    assert make_placement("mirror") == MirrorPlacement()
    assert make_placement("capture-point", max_reach_m=0.5).max_reach_m == 0.5
    with pytest.raises(UnknownNameError, match="available: capture-point, mirror"):
        make_placement("hop")
    with pytest.raises(ConfigError, match="max_reach_m"):
        make_placement("capture-point", max_reach_m=-1.0)
    with pytest.raises(ConfigError, match="'mirror' has no option 'reach'; its options: none"):
        make_placement("mirror", reach=1.0)
    with pytest.raises(ConfigError, match="no option 'brake'; its options: max_reach_m"):
        make_placement("capture-point", brake=1.0)
    with pytest.raises(ConfigError, match="brake_gain must be a finite number >= 0"):
        make_placement("capture-point", brake_gain=-1.0)
    with pytest.raises(ConfigError, match="step_now_margin_m must be >= 0"):
        make_placement("capture-point", step_now_margin_m=float("nan"))
    for share in (-0.1, 1.5, float("nan")):
        with pytest.raises(ConfigError, match=r"catch_share must be a share in \[0, 1\]"):
            make_placement("capture-point", catch_share=share)
    # the options through the scenario's settings, as --set swc.placement_options={...}
    tuned = make_scenario("driven-walk", **{"swc.placement": "capture-point",
                                            "swc.placement_options": {"brake_gain": 2.0}})
    assert tuned.config.swc.placement_options == (("brake_gain", 2.0),)
    assert tuned.config.swc.placement_law().brake_gain == 2.0
    with pytest.raises(ConfigError, match=r'placement_options must be \(name, value\) pairs, '
                                          r'e.g. \{"brake_gain": 2\} or'):
        make_scenario("driven-walk", **{"swc.placement_options": 5})
    with pytest.raises(ConfigError, match=r"torso_options must be \(name, value\) pairs.*got "
                                          r"\(1, 2\) in \{1: 2\}"):  # a name is a string
        make_scenario("driven-walk", **{"swc.torso_options": {1: 2}})
    with pytest.raises(ConfigError, match="'mirror' has no option 'brake_gain'; its options: "
                                          "none; 'brake_gain' is an option of 'capture-point': "
                                          "choose that foot placement by name"):
        make_scenario("driven-walk", **{"swc.placement_options": {"brake_gain": 2.0}})
    with pytest.raises(ConfigError, match=r"has no option 'colour'; its options: [a-z_, ]+$"):
        make_scenario("driven-walk", **{"swc.placement": "capture-point",
                                        "swc.placement_options": {"colour": 2.0}})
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
    q, _, adapted, _ = cp.target(com, vel, p, 1.0, 0.0, 0.3)  # stride 0.2 s x 1.5 m/s
    assert adapted
    assert abs(xi[0] - q[0]) <= 0.075 and abs(xi[1] - q[1]) <= 0.05


def _sole(centre: np.ndarray, heading: float, length: float = 0.15, width: float = 0.10
          ) -> np.ndarray:
    """The four corners of a sole centred at ``centre`` along ``heading`` (world, (4, 2))."""
    rot = np.array([[np.cos(heading), -np.sin(heading)], [np.sin(heading), np.cos(heading)]])
    corners = np.array([[sx * length / 2, sy * width / 2] for sx in (-1, 1) for sy in (-1, 1)])
    return centre + corners @ rot.T


@pytest.mark.parametrize("heading", [0.0, -0.6])
def test_a_push_toward_the_stance_side_lands_the_swing_foot_beside_it_now(heading):
    """The right foot stands, the left swings, the CoM runs to the right at 1.2 m/s: the
    capture point lies beyond the right sole's outer edge, where no step of the left foot
    reaches it without crossing. The law answers ``step_now`` with the crossing-free point
    nearest to it: beside the stance foot, ``min_width_m`` across the heading on the left."""
    cp = CapturePointPlacement()
    rot = np.array([[np.cos(heading), -np.sin(heading)], [np.sin(heading), np.cos(heading)]])
    lateral = rot @ np.array([0.0, 1.0])
    p = rot @ np.array([0.0, -0.055])
    com = np.array([*(rot @ np.array([0.02, -0.09])), 0.67])
    vel = np.array([*(rot @ np.array([0.4, -1.2])), 0.0])
    xi = cp.capture_point(com, vel)
    assert (xi - p) @ -lateral > 0.05 + 0.1  # far beyond the sole's outer edge
    q, _, adapted, step_now = cp.target(com, vel, p, 1.0, heading, 0.25, _sole(p, heading))
    assert adapted and step_now
    assert (q - p) @ lateral == pytest.approx(cp.min_width_m, abs=1e-12)
    assert np.linalg.norm(q - com[:2]) <= cp.max_reach_m + 1e-12


def test_a_capture_point_the_stance_sole_holds_does_not_step_now():
    """The same push, weaker: the capture point outward of the sole's centre but inside its
    outer edge (0.05 m out): no step now, but the stance phase brakes; and the capture point
    toward the swing foot's side (the steady gait) asks neither."""
    cp = CapturePointPlacement()
    p = np.array([0.0, -0.055])
    com, vel = np.array([0.02, -0.07, 0.67]), np.array([0.4, -0.05, 0.0])
    xi = cp.capture_point(com, vel)
    assert -0.05 < (xi - p)[1] < 0.0
    *_, step_now = cp.target(com, vel, p, 1.0, 0.0, 0.25, _sole(p, 0.0))
    assert not step_now
    assert cp.stance_acceleration(com, vel, p, 1.0, 0.0) is not None
    steady = np.array([0.05, -0.02, 0.67]), np.array([0.5, 0.1, 0.0])
    assert not cp.target(*steady, p, 1.0, 0.0, 0.25, _sole(p, 0.0)).step_now
    assert cp.stance_acceleration(*steady, p, 1.0, 0.0) is None


@pytest.mark.parametrize("gain", [0.5, 1.0, 2.0])
@pytest.mark.parametrize(("heading", "sign"), [(0.0, 1.0), (0.7, 1.0), (-2.5, -1.0)])
def test_the_stance_brake_brings_the_capture_point_back_to_the_stance_foot(gain, heading, sign):
    """The linear inverted pendulum over the stance point P (omega^2 = g / h), driven by the
    law's acceleration tick by tick, the CoM moving outward (away from the swing foot's side,
    ``sign`` +1: the swing foot on the left) across the heading: the capture point's outward
    offset e decays as e0 exp(-k omega t) (the divergent component's closed form) and the
    CoM comes to rest near P; without the brake (the ZMP under the CoM, the driven walk) it
    runs on at its speed."""
    h, dt, duration = 0.67, 1e-4, 3.0
    omega = np.sqrt(9.81 / h)
    cp = CapturePointPlacement(brake_gain=gain)
    rot = np.array([[np.cos(heading), -np.sin(heading)], [np.sin(heading), np.cos(heading)]])
    outward = rot @ np.array([0.0, -sign])
    p = rot @ np.array([0.3, -0.055 * sign])
    c0, v0 = p + 0.02 * outward, 0.3 * outward
    e0 = (c0 + v0 / omega - p) @ outward
    for brake in (True, False):
        c, v = c0.copy(), v0.copy()
        for k in range(int(duration / dt)):
            com, vel = np.array([*c, h]), np.array([*v, 0.0])
            a = cp.stance_acceleration(com, vel, p, sign, heading) if brake else None
            v = v + (np.zeros(2) if a is None else a[:2]) * dt
            c = c + v * dt
            if k == int(0.3 / dt) - 1 and brake:
                e = (c + v / omega - p) @ outward
                assert e == pytest.approx(e0 * np.exp(-gain * omega * 0.3), rel=2e-3)
        if brake:
            assert np.linalg.norm(v) < 0.02 * np.linalg.norm(v0)
            assert np.linalg.norm(c - p) < 0.01
        else:
            assert (c - p) @ outward == pytest.approx(0.02 + 0.3 * duration, rel=1e-6)


def test_an_adapted_step_aims_beyond_the_capture_point():
    """After a push from behind (the capture point beyond the stride plus the gait's lead,
    within reach), the target lies ``overshoot_m`` beyond the capture point, away from the
    CoM; with ``overshoot_m`` 0 it is the capture point itself."""
    p = np.array([0.0, -0.055])
    com, vel = np.array([0.15, 0.04, 0.67]), np.array([2.0, 0.0, 0.0])
    for overshoot in (0.0, 0.1):
        cp = CapturePointPlacement(overshoot_m=overshoot, max_reach_m=1.0)
        xi = cp.capture_point(com, vel)
        q, _, adapted, step_now = cp.target(com, vel, p, 1.0, 0.0, 0.24)
        away = (xi - com[:2]) / np.linalg.norm(xi - com[:2])
        assert adapted and not step_now
        np.testing.assert_allclose(q, xi + overshoot * away, atol=1e-12)


def test_a_catch_outer_step_goes_to_the_capture_point_at_speed():
    """At 1 m/s, the support just handed to the inner foot at a step now, the CoM 8 cm
    outside it and running outward at 0.42 m/s (the speed walk after 500 N from the left):
    the capture point lies within the stride plus the gait's forward lead of the stance
    point, so an ordinary step keeps the mirror's target, which carries the lateral speed on.
    The catch's outer step (``catching``) aims ``overshoot_m`` beyond the capture point
    instead, within reach and on its own side; ``catch_share`` blends between the two; the
    mirror law reads no flag."""
    omega = np.sqrt(9.81 / 0.668)
    p = np.zeros(2)  # the left foot stands; the right one (lateral sign -1) swings
    com, vel = np.array([-0.15, -0.08, 0.668]), np.array([0.89, -0.42, 0.0])
    xi = com[:2] + vel[:2] / omega  # independent of the code
    stride = 0.2
    assert np.linalg.norm(xi - p) < stride + 1.0 / omega  # within the gait's lead
    cp = CapturePointPlacement()
    mirror, *_ = MirrorPlacement().target(com, vel, p, -1.0, 0.0, stride)
    ordinary = cp.target(com, vel, p, -1.0, 0.0, stride)
    assert not ordinary.adapted and not ordinary.step_now
    np.testing.assert_allclose(ordinary.position_xy, mirror)
    catch = cp.target(com, vel, p, -1.0, 0.0, stride, catching=True)
    away = (xi - com[:2]) / np.linalg.norm(xi - com[:2])
    goal = xi + cp.overshoot_m * away
    assert catch.adapted and not catch.step_now
    np.testing.assert_allclose(catch.position_xy, goal, atol=1e-12)
    assert catch.position_xy[1] < mirror[1] - 0.05  # further out than the mirror's
    assert np.linalg.norm(catch.position_xy - com[:2]) <= cp.max_reach_m
    half = CapturePointPlacement(catch_share=0.5).target(com, vel, p, -1.0, 0.0, stride,
                                                          catching=True)
    np.testing.assert_allclose(half.position_xy, 0.5 * (mirror + goal), atol=1e-12)
    off = CapturePointPlacement(catch_share=0.0).target(com, vel, p, -1.0, 0.0, stride,
                                                         catching=True)
    assert not off.adapted
    np.testing.assert_allclose(off.position_xy, mirror)
    flagged = MirrorPlacement().target(com, vel, p, -1.0, 0.0, stride, catching=True)
    np.testing.assert_array_equal(flagged.position_xy, mirror)


def test_a_min_width_beyond_the_reach_is_contradictory():
    """The width is kept after the reach: min_width_m 0.5 with max_reach_m 0.45 put a target
    0.5 m from a CoM over the stance foot, past the reach it was to stay within."""
    law = CapturePointPlacement(min_width_m=0.4, max_reach_m=0.45)
    com, p = np.array([0.0, 0.05, 0.8]), np.array([0.0, 0.05])
    q = law.target(com, np.zeros(3), p, -1.0, 0.0, 0.2).position_xy
    assert np.linalg.norm(q - com[:2]) <= 0.45 + 1e-12
    with pytest.raises(ConfigError, match="min_width_m 0.5 m must be below max_reach_m 0.45"):
        CapturePointPlacement(min_width_m=0.5, max_reach_m=0.45)
    with pytest.raises(ConfigError, match="min_width_m .* must be below max_reach_m"):
        make_scenario("driven-walk", **{"swc.placement": "capture-point",
                                        "swc.placement_options": {"max_reach_m": 0.05}})
