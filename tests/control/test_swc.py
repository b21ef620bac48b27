"""Symmetric Walking Control: eq. 22's geometry, the clearance, the exchange, a short walk."""

import numpy as np
import pytest

from qpforce import RobotState, simulate, solvers
from qpforce.analysis.metrics import compute_metrics
from qpforce.control.balance import BalanceController, ControllerConfig
from qpforce.control.swc import SWCConfig, SymmetricWalkingController
from qpforce.errors import ConfigError
from qpforce.scenarios import make_scenario
from qpforce.sim.plant import Push
from qpforce.sim.variations import PlantVariation


@pytest.fixture(scope="module")
def swc(model1):
    return SymmetricWalkingController(BalanceController(model1, solvers.make("pinv")),
                                      SWCConfig.paper_eq22(stride_m=0.2))


def test_swing_target_is_symmetric_to_the_stance_point(swc):
    """Eq. 22 rows 1-2: r_Q,xy = -r_P,xy (from the CoM); row 3 (sign fixed): z_Q above P."""
    rng = np.random.default_rng(2)
    for _ in range(20):
        com = np.array([*rng.uniform(-0.2, 0.2, 2), 0.8])
        p = np.array([*rng.uniform(-0.2, 0.2, 2), 0.0])
        q, _ = swc.swing_target(com, rng.normal(size=3), p)
        np.testing.assert_allclose(q[:2] - com[:2], -(p[:2] - com[:2]), atol=1e-12)
        assert q[2] >= p[2]  # the misprinted sign would put the foot below the ground


def test_clearance_is_linear_and_zero_at_the_stride(swc):
    assert swc.clearance(0.0)[0] == pytest.approx(0.05)
    assert swc.clearance(0.1)[0] == pytest.approx(0.025)
    assert swc.clearance(0.2)[0] == 0.0 and swc.clearance(0.3)[0] == 0.0
    # lateral separation of the feet does not count toward the stride
    assert swc.distance(np.array([0.0, -0.11]), np.array([0.0, 0.0])) == pytest.approx(0.0)
    assert swc.distance(np.array([0.2, -0.11]), np.array([0.0, 0.0])) == pytest.approx(0.2)


def test_landing_velocity_is_braked(swc):
    com, p = np.array([0.1, 0.0, 0.8]), np.zeros(3)  # d = 0.2 = stride: touchdown
    _, v_land = swc.swing_target(com, np.array([0.5, 0.0, 0.0]), p)
    com_mid = np.array([0.0, 0.0, 0.8])  # d = 0: highest point, full mirrored speed
    _, v_mid = swc.swing_target(com_mid, np.array([0.5, 0.0, 0.0]), p)
    assert abs(v_land[0]) < 1e-9 and v_mid[0] == pytest.approx(1.0)


def test_the_swing_foot_descends_softly_onto_the_floor(model1):
    """``landing="soft"``: the target's vertical velocity is the clearance's descent
    d z_Q/dt (checked by a finite difference of the target height as the CoM moves) while
    the foot is high, and is braked to zero with the height left near touchdown (it was
    0.8 m/s at 1 m/s); ``horizontal`` (eq. 22's) keeps the whole descent."""
    swc = SymmetricWalkingController(BalanceController(model1, solvers.make("pinv")),
                                     SWCConfig.paper_eq22(stride_m=0.2, landing="soft"))
    eq22 = SymmetricWalkingController(BalanceController(model1, solvers.make("pinv")),
                                      SWCConfig.paper_eq22(stride_m=0.2))
    p, velocity, dt = np.zeros(3), np.array([0.5, 0.0, 0.0]), 1e-6
    threshold = swc.config.clearance_m * swc.config.landing_brake
    for x in (0.03, 0.05, 0.08, 0.095, 0.099):  # d = 2x: from mid-swing to touchdown
        com = np.array([x, 0.0, 0.8])
        q, v = swc.swing_target(com, velocity, p)
        q_next, _ = swc.swing_target(com + velocity * dt, velocity, p)
        descent = (q_next[2] - q[2]) / dt
        assert descent < 0.0
        assert v[2] == pytest.approx(descent * min(1.0, q[2] / threshold), rel=1e-5)
        assert eq22.swing_target(com, velocity, p)[1][2] == pytest.approx(descent, rel=1e-5)
    assert abs(v[2]) < 0.05 * abs(descent)  # 1 mm above the floor


def test_clearance_from_the_exchange_lifts_a_late_swing_foot(swc):
    """A late exchange (feet 0.3 m apart, stride 0.2 m): in the step's first half the
    clearance is measured against the exchange distance, so the foot lifts at once; in the
    second half it is the paper's again (zero at the stride, for the landing)."""
    p, v = np.zeros(3), np.array([0.8, 0.0, 0.0])
    com_first = np.array([-0.14, 0.0, 0.8])  # behind P, moving toward it: d = 0.28
    plain, _ = swc.swing_target(com_first, v, p)
    lifted, _ = swc.swing_target(com_first, v, p, exchange_distance_m=0.3)
    assert plain[2] == 0.0  # d > stride: the foot would drag along the ground
    assert lifted[2] == pytest.approx(0.05 * (1 - 0.28 / 0.3))
    com_second = np.array([0.14, 0.0, 0.8])  # past P, moving away: landing at the stride
    landing, _ = swc.swing_target(com_second, v, p, exchange_distance_m=0.3)
    assert landing[2] == 0.0


def test_exchange_conditions(model1):
    ctrl = SymmetricWalkingController(BalanceController(model1, solvers.make("pinv")),
                                      SWCConfig.paper_eq22(stride_m=0.2))
    p = np.array([0.0, 0.055, 0.0])
    com, v = np.array([0.1, 0.0, 0.8]), np.array([0.5, 0.0, 0.0])
    state = RobotState(np.zeros(model1.nq), np.zeros(model1.nv), 1.0,
                       {"left_foot": True, "right_foot": True})
    ctrl._maybe_exchange(state, np.array([0.1, -0.055, 0.05]), p, com, v)  # foot still up
    assert ctrl.stance == "left_foot"
    ctrl._maybe_exchange(state, np.array([0.15, -0.055, 0.0]), p, com, v)  # short of stride
    assert ctrl.stance == "left_foot"
    ctrl._maybe_exchange(state, np.array([0.2, -0.055, 0.0]), p, com, -v)  # CoM coming back
    assert ctrl.stance == "left_foot"
    ctrl._maybe_exchange(state, np.array([0.2, -0.055, 0.0]), p, com, v)
    assert ctrl.stance == "right_foot" and ctrl.swing == "left_foot" and ctrl.steps == 1


@pytest.mark.parametrize("rule", ["away-from-stance", "toward-swing"])
def test_the_exchange_goes_to_the_foot_the_com_moves_toward(model1, rule):
    """After a side push at speed (a log of the speed walk: stance foot ahead on the right,
    swing foot behind on the left, the CoM at 0.9 m/s forward and 0.56 m/s to the left) the
    CoM moves away from P sideways while it still approaches P along the walk: eq. 22's
    printed test hands the support to the foot behind the CoM; ``toward-swing`` waits for a
    swing foot the CoM moves toward, and both exchange onto a foot ahead."""
    ctrl = SymmetricWalkingController(BalanceController(model1, solvers.make("pinv")),
                                      SWCConfig(exchange=rule), stance="right_foot",
                                      swing="left_foot")
    state = RobotState(np.zeros(model1.nq), np.zeros(model1.nv), 1.0,
                       {"left_foot": True, "right_foot": True})
    com, v = np.array([0.0, 0.0, 0.67]), np.array([0.89, 0.56, 0.0])
    behind, ahead = np.array([-0.15, 0.07, 0.0]), np.array([0.15, 0.07, 0.0])
    exchanged = ctrl._maybe_exchange(state, behind, np.array([0.06, -0.12, 0.0]), com, v)
    assert exchanged == (rule == "away-from-stance")
    ctrl = SymmetricWalkingController(BalanceController(model1, solvers.make("pinv")),
                                      SWCConfig(exchange=rule), stance="right_foot",
                                      swing="left_foot")
    assert ctrl._maybe_exchange(state, ahead, np.array([-0.06, -0.12, 0.0]), com, v)
    assert ctrl.stance == "left_foot"


def test_the_papers_conditions_walk_with_eq22s_rules(model1):
    """Under ``--conditions paper`` the walks take eq. 22's exchange test and descent and no
    heading bound (the corners do not slip); on the realistic plant the shipped rules."""
    from qpforce.sim.conditions import make_conditions

    for name, exchange, landing, torso in (
            ("paper", "away-from-stance", "horizontal", "world"),
            ("realistic", "toward-swing", "soft", "waist-gated")):
        walk = make_scenario("speed-walk")
        walk.use_conditions(make_conditions(name))
        walk.initial_state(model1)
        assert (walk.swc.exchange, walk.swc.landing, walk.swc.torso) == (exchange, landing,
                                                                         torso)
    paper = simulate(model1, make_scenario("driven-walk", pushes=()), solvers.make("pinv"),
                     0.01, conditions="paper")
    realistic = simulate(model1, make_scenario("driven-walk", pushes=()),
                         solvers.make("pinv"), 0.01)
    assert compute_metrics(paper)["controller_config"]["yaw_torsion_fraction"] is None  # inf
    assert compute_metrics(realistic)["controller_config"]["yaw_torsion_fraction"] == 1.0


def test_unknown_exchange_rule_is_a_typed_error():
    from qpforce.errors import UnknownNameError

    with pytest.raises(UnknownNameError, match="toward-swing"):
        SWCConfig(exchange="sideways")
    assert SWCConfig.paper_eq22().exchange == "away-from-stance"
    with pytest.raises(UnknownNameError, match="soft"):
        SWCConfig(landing="hard")
    assert SWCConfig.paper_eq22().landing == "horizontal"


def test_short_walk_does_not_fall(model1):
    """A push starts SWC walking; it keeps alternating steps and stays up for 6 s."""
    log = simulate(model1, make_scenario("driven-walk", pushes=()), solvers.make("pinv"), 6.0)
    m = compute_metrics(log)
    assert not m["fell"]
    # the stride grows with speed (footnote 5, stride_time_s): fewer, longer steps than the
    # fixed 0.20 m stride's 8; each one a real step of at least the minimum stride's worth
    assert m["steps"] >= 6
    assert log["com"][-1, 0] > 1.0  # it went somewhere: more than 1 m forward
    assert log["com"][-1, 0] / m["steps"] > 0.15
    # single-to-single exchanges blend without a failed distribution (the old stance set
    # gets its own ZMP, not one outside its polygon)
    assert m["solver_failures"] == 0 and m["fallbacks"] == 0
    contact = log["foot_contact"]
    assert contact[:, 0].any() and contact[:, 1].any() and (~contact[3000:]).any(axis=0).all()
    assert abs(m["heading_error_rad"]) < 0.2


def test_driven_walk_settles_near_half_a_metre_per_second_upright(model1):
    """The driven walk (no speed feedback) keeps the paper's gait: about 0.5 m/s with the
    pelvis within 0.3 rad of upright (it dragged the new swing foot, pitched 0.6 rad
    forward every step and sped up to 1 m/s before the foot was lifted at once)."""
    log = simulate(model1, make_scenario("driven-walk", pushes=()), solvers.make("pinv"), 8.0)
    m = compute_metrics(log)
    assert not m["fell"]
    steady = log["t"] >= 2.0
    speed = log["com_velocity"][steady, 0].mean()
    assert 0.3 <= speed <= 0.7, speed
    assert np.abs(log["base_rpy"][steady, :2]).max() < 0.3


@pytest.mark.parametrize("fy", [500.0, -500.0], ids=["from-right", "from-left"])
def test_driven_walk_survives_a_lateral_push(model1, fy):
    """500 N x 0.1 s on the base from either side while walking: it steps aside and walks
    on (the dragging gait fell to both)."""
    log = simulate(model1, make_scenario("driven-walk", pushes=((5.0, 0.0, fy),)),
                   solvers.make("pinv"), 9.0)
    m = compute_metrics(log)
    assert not m["fell"], m["fall_time_s"]
    assert log["com_velocity"][log["t"] >= 8.0, 0].mean() > 0.2  # still walking forward


def test_stride_grows_with_speed_between_its_bounds():
    from qpforce.control.swc import SWCConfig, SymmetricWalkingController

    swc = SymmetricWalkingController(None, SWCConfig(stride_m=0.2, stride_time_s=0.25,
                                                     max_stride_m=0.45))
    assert swc.stride(np.array([0.4, 0.0, 0.0])) == pytest.approx(0.2)   # slow: the minimum
    assert swc.stride(np.array([1.2, 0.5, 0.0])) == pytest.approx(0.25 * 1.3)
    assert swc.stride(np.array([3.0, 0.0, 0.0])) == pytest.approx(0.45)  # capped
    z, _ = swc.clearance(0.3, stride=0.325)
    assert z > 0.0 and swc.clearance(0.33, stride=0.325)[0] == 0.0


def test_contact_gating_is_debounced_and_never_empties_the_support(model1):
    from qpforce import BalanceController, BalanceReference, ControllerConfig, RobotState

    q, v = make_scenario("squat").initial_state(model1)
    ctrl = BalanceController(model1, solvers.make("pinv"),
                             ControllerConfig(gate_with_contact_flags=True, transition_s=0.0))
    ref = BalanceReference(com_position=np.array([0.0, 0.0, 0.79]))
    both = {"left_foot": True, "right_foot": True}
    ctrl.compute(RobotState(q, v, 0.0, both), ref)
    assert len(ctrl.output.active_sites) == 8
    # a 5 ms flicker of one foot: still both (off-delay 20 ms)
    ctrl.compute(RobotState(q, v, 0.005, {"left_foot": False, "right_foot": True}), ref)
    assert len(ctrl.output.active_sites) == 8
    # off for 30 ms: the left foot is dropped
    ctrl.compute(RobotState(q, v, 0.030, {"left_foot": False, "right_foot": True}), ref)
    assert len(ctrl.output.active_sites) == 4
    # both flags off for long (a bounce, a flight): the support is kept, gravity compensated
    ctrl.compute(RobotState(q, v, 0.2, {"left_foot": False, "right_foot": False}), ref)
    assert len(ctrl.output.active_sites) == 8
    assert ctrl.output.forces_in_world[:, 2].sum() > 0.5 * model1.mass_kg * 9.81


@pytest.mark.parametrize("name", ["pinv", "qp-unilateral/daqp"])
def test_speed_walk_holds_1mps(model1, name):
    """Fig. 12's speed feedback to 1 m/s, unpushed, with the closed form and a QP: within
    10 % over the last 3 s. (Before the new swing foot was lifted at once in the speed walk
    too, qp-unilateral/daqp fell here at 5.8 s - the dragged foot pitched the pelvis 0.7 rad -
    and qp-pyramid/daqp stalled at 0.03 m/s.)"""
    log = simulate(model1, make_scenario("speed-walk", pushes=()), solvers.make(name), 9.0)
    m = compute_metrics(log)
    assert not m["fell"], m["fall_time_s"]
    assert abs(m["mean_speed_mps"] - 1.0) <= 0.1, m["mean_speed_mps"]
    assert m["steps"] >= 18 and m["solver_failures"] == 0 and m["fallbacks"] == 0
    # the pelvis stays near upright (0.15 / 0.14 rad measured; 0.44 / 0.53 with the swing
    # foot's vertical PD as soft as its horizontal one, when the foot hovered before landing)
    assert np.abs(log["base_rpy"][log["t"] >= 2.0, :2]).max() < 0.3


def test_speed_walk_catches_a_push_from_the_front(model1):
    """-500 N x 0.1 s at 4 s (survived at all four phases of the README's grid): slowed to
    below 0.5 m/s, it walks on and is back near 1 m/s over the last 3 s (of 12)."""
    log = simulate(model1, make_scenario("speed-walk", pushes=((4.0, -500.0, 0.0),)),
                   solvers.make("pinv"), 12.0)
    m = compute_metrics(log)
    assert not m["fell"], m["fall_time_s"]
    t, v = log["t"], log["com_velocity"][:, 0]
    assert v[(t > 4.1) & (t < 4.8)].min() < 0.5  # the push really slowed it
    assert abs(m["mean_speed_mps"] - 1.0) <= 0.1, m["mean_speed_mps"]


def test_speed_walk_survives_the_paper_push_and_recovers_within_3s(model1):
    """Fig. 12 on the realistic plant: -1500 N x 0.1 s at 4 s, the knee-bent gait and the
    speed loop with its integral term: no fall, back within 10 % of 1 m/s within 3 s (2.66 s
    measured; at the paper's 0.80 m with the proportional loop this run fell at 5.9 s)."""
    log = simulate(model1, make_scenario("speed-walk"), solvers.make("pinv"), 12.0)
    m = compute_metrics(log)
    assert [p["force_N"][0] for p in m["pushes"]] == [375.0, -1500.0]
    assert not m["fell"], m["fall_time_s"]
    assert abs(m["mean_speed_mps"] - 1.0) <= 0.1, m["mean_speed_mps"]
    assert m["recovery_time_s"] is not None and m["recovery_time_s"] <= 3.0


def test_paper_conditions_driven_walk_survives_the_paper_pushes_from_front_and_back(model1):
    """Under the paper's conditions (no joint or torque limits, spring-damper corners) the
    mirror-law walk takes the paper's 1500 N pushes from the front and from behind, walking
    off with them, and its heading is back under 0.1 rad within 2 s of each."""
    pushes = ((5.0, -1500.0, 0.0), (9.0, 1500.0, 0.0))
    log = simulate(model1, make_scenario("driven-walk", pushes=pushes), solvers.make("pinv"),
                   11.0, conditions="paper")
    m = compute_metrics(log)
    assert not m["fell"], m["fall_time_s"]
    assert m["steps"] >= 20
    assert all(r is not None and r < 2.0 for r in m["heading_recovery_s"])
    v = log["com_velocity"][:, 0]
    t = log["t"]
    assert v[(t > 5.1) & (t < 5.6)].mean() < 0.0 < v[(t > 9.1) & (t < 9.6)].mean()


def test_the_speed_integral_learns_only_near_the_target_and_is_bounded(model1):
    swc = SymmetricWalkingController(BalanceController(model1, solvers.make("pinv")),
                                     SWCConfig(), speed_integral_gain_N_per_m=100.0)
    state = lambda t: RobotState(np.zeros(model1.nq), np.zeros(model1.nv), t, {})  # noqa: E731
    want = np.array([1.0, 0.0])
    for k in range(1001):  # 1 s at 0.9 m/s: inside the 20 % band
        force = swc.speed_integral_force(state(k * 1e-3), want, np.array([0.9, 0.0]))
    assert force == pytest.approx([100.0 * 0.1 * 1.0, 0.0])
    for k in range(1001, 2001):  # a push: 1 m/s of error, outside the band: frozen
        frozen = swc.speed_integral_force(state(k * 1e-3), want, np.array([0.0, 0.0]))
    np.testing.assert_allclose(frozen, force)
    for k in range(2001, 40001):  # long inside the band: clamped to 0.1 m g
        force = swc.speed_integral_force(state(k * 1e-3), want, np.array([0.85, 0.0]))
    assert force[0] == pytest.approx(0.1 * model1.mass_kg * 9.81)


def test_paper_conditions_qp_with_com_height_moment_scale_survives_the_side_push(model1):
    """The paper's sequence shifted by 0.2 s up to its side push (1500 N from the front, from
    behind, then 1000 N from the left as the left foot lifts: the phase at which the
    unilateral QP with its default weighting falls at 14.1 s). Weighing moment against force
    errors by the CoM height (moment_scale_m = 0.8 m) the walk takes all three, the heading
    back under 0.1 rad within 2 s of each; the contact forces stay unilateral."""
    from qpforce.scenarios.walk import PAPER_DRIVEN_PUSHES

    pushes = tuple((5.0 + 4.0 * i, fx, fy) for i, (fx, fy) in enumerate(PAPER_DRIVEN_PUSHES))
    scenario = make_scenario("driven-walk", pushes=pushes[:3], push_offset_s=0.2)
    log = simulate(model1, scenario, solvers.make("qp-unilateral/daqp", moment_scale_m=0.8),
                   16.0, conditions="paper")
    m = compute_metrics(log)
    assert [p["force_N"][1] for p in m["pushes"]][-1] < -900.0  # from the left: towards -y
    assert not m["fell"], m["fall_time_s"]
    assert m["steps"] >= 30
    assert all(r is not None and r < 2.0 for r in m["heading_recovery_s"])
    assert log["site_forces_commanded"][:, :, 2].min() >= -1e-6


def test_walks_bend_the_knees_except_under_the_papers_conditions(model1):
    """The walks' CoM height: knee-bent (hips at 2/3 of the 0.70 m leg: 0.672 m on Model I)
    by default, the paper's 0.80 m under conditions that take the paper's settings
    (``--conditions paper``), a given ``com_height_m`` under both; the metrics record it."""
    from qpforce.sim.conditions import PAPER, REALISTIC

    for name in ("driven-walk", "speed-walk"):
        walk = make_scenario(name)
        walk.use_conditions(REALISTIC)
        q, _ = walk.initial_state(model1)
        assert walk.describe()["com_height_m"] == pytest.approx(0.672, abs=5e-4)
        assert walk.reference(5.0).com_position[2] == walk.describe()["com_height_m"]
        walk.use_conditions(PAPER)
        walk.initial_state(model1)
        assert walk.describe()["com_height_m"] == 0.80
        given = make_scenario(name, com_height_m=0.75)
        for conditions in (REALISTIC, PAPER):
            given.use_conditions(conditions)
            given.initial_state(model1)
            assert given.describe()["com_height_m"] == 0.75
    with pytest.raises(ConfigError, match="hip_height_fraction"):
        make_scenario("driven-walk", hip_height_fraction=1.0)
    log = simulate(model1, make_scenario("driven-walk", pushes=()), solvers.make("pinv"), 0.5,
                   conditions="paper")
    assert log["com_ref"][-1, 2] == 0.80


def test_the_defaults_are_the_shipped_gait_and_eq22_is_a_constructor():
    """Both walks run SWCConfig() as it is on Model I (its lengths sized to other robots);
    the paper's eq. 22 (fixed 0.15 m stride, 5 cm clearance from the target alone) is a
    named constructor, overridable."""
    from qpforce import robots

    for name in ("driven-walk", "speed-walk"):
        walk = make_scenario(name)
        assert walk.config.swc is None and walk.swc == SWCConfig()
        walk.initial_state(robots.load("model1"))
        assert walk.swc == SWCConfig()
        walk.initial_state(robots.load("g1"))
        assert walk.swc.stride_m < SWCConfig().stride_m
        assert walk.swc.lateral_half_separation_m > 0.1  # G1's feet are 0.24 m apart
    paper = SWCConfig.paper_eq22()
    assert (paper.stride_m, paper.clearance_m, paper.stride_time_s) == (0.15, 0.05, 0.0)
    assert not paper.clearance_from_foot and not paper.clearance_from_exchange
    assert SWCConfig.paper_eq22(stride_m=0.2).stride_m == 0.2


def test_knee_bent_driven_walk_takes_1000_newtons_from_behind(model1):
    """On the realistic plant, at the knee-bent walking height, 1000 N x 0.1 s from behind
    (about 1.3 m/s) is caught at every phase of the survival grid (at the paper's 0.80 m at
    none): the walk goes on forward, faster, with the pelvis within 0.6 rad of upright."""
    log = simulate(model1, make_scenario("driven-walk", pushes=((5.1, 1000.0, 0.0),)),
                   solvers.make("pinv"), 9.0)
    m = compute_metrics(log)
    assert not m["fell"], m["fall_time_s"]
    assert log["com_ref"][-1, 2] == pytest.approx(0.672, abs=5e-4)
    t, v = log["t"], log["com_velocity"][:, 0]
    assert v[(t > 5.2) & (t < 5.4)].mean() > 1.2  # the push really happened
    assert v[t > 8.0].mean() > 0.2  # still walking forward
    assert np.abs(log["base_rpy"][t > 2.0, :2]).max() < 0.6


def test_speed_walk_catches_a_diagonal_push_at_speed(model1):
    """1000 N x 0.1 s diagonally from behind on the left at 4.2 s, walking at 1 m/s on the
    realistic plant: the CoM is thrown 0.9 m/s sideways; with eq. 22's printed exchange test
    and an unbounded heading moment this fell at 5.2 s (the support went to the foot behind
    the CoM, then the sole was asked several times its torsional friction). Caught: the
    pelvis within 0.5 rad of upright and of the heading, walking on forward."""
    force = 1000.0 / np.sqrt(2.0)
    log = simulate(model1, make_scenario("speed-walk", pushes=((4.2, force, -force),)),
                   solvers.make("pinv"), 7.2)
    m = compute_metrics(log)
    assert not m["fell"], m["fall_time_s"]
    t, v, rpy = log["t"], log["com_velocity"], log["base_rpy"]
    assert v[(t > 4.2) & (t < 4.6), 1].min() < -0.6  # the push really happened
    assert v[t > 6.2, 0].mean() > 0.8
    assert np.abs(rpy[t > 2.0, :2]).max() < 0.5
    assert np.abs(rpy[:, 2]).max() < 0.8


def _pelvis_tilt(rpy: np.ndarray) -> np.ndarray:
    """The angle of the z axis of roll-pitch-yaw attitudes from the vertical [rad]."""
    return np.arccos(np.clip(np.cos(rpy[:, 0]) * np.cos(rpy[:, 1]), -1.0, 1.0))


def _waist_load(robot, torques: np.ndarray) -> np.ndarray:
    """Per tick, the largest |torque| of the waist joints over their limits."""
    idx = np.asarray(robot.torso_v_indices) - 6
    return np.max(np.abs(torques[:, idx]) / robot.torque_limits_Nm[idx], axis=1)


def test_after_a_hard_push_the_torso_reference_tilts_with_the_pelvis_once_the_waist_saturates(
        model1):
    """1500 N x 0.1 s from behind on the left (315 deg) at 5.0 s, the shipped rule
    (waist-gated: 0.2 rad dead zone, 95 % of the waist's limit, 1 s hold): the waist saturates
    during the push, the pelvis tilts past the dead zone after it, and the torso's reference
    (logged as applied) is tilted by the excess exactly while the rule is engaged, the
    engagement recomputed here from the logged waist torques and pelvis attitude; upright
    before the push and whenever disengaged. The robot stays up 1.5 s after the push (held in
    the world frame, the torso's reference let it fall 1.2 s after), the pelvis within 1 rad."""
    force = 1500.0 / np.sqrt(2.0)
    log = simulate(model1, make_scenario("driven-walk", pushes=((5.0, force, -force),)),
                   solvers.make("pinv"), 6.5)
    assert not compute_metrics(log)["fell"]
    t, ref = log["t"], log["torso_ref_rpy"]
    pelvis, load = _pelvis_tilt(log["base_rpy"]), _waist_load(model1, log["torques"])
    engaged = np.zeros(t.size, dtype=bool)
    last_saturation = -np.inf
    for k in range(1, t.size):  # the rule reads the last tick's torques
        if load[k - 1] >= 0.95:
            last_saturation = t[k]
        if pelvis[k] > 0.2:
            engaged[k] = engaged[k - 1] or t[k] - last_saturation <= 1.0
    margin = np.abs(pelvis - 0.2) > 1e-6  # away from the dead zone's edge
    assert (load[(t > 5.0) & (t < 5.2)] >= 0.95).any()
    assert engaged[t > 5.0].sum() > 100 and not engaged[t < 5.0].any()
    assert np.all(ref[t < 5.0] == 0.0)
    np.testing.assert_allclose(_pelvis_tilt(ref)[engaged & margin],
                               pelvis[engaged & margin] - 0.2, atol=1e-6)
    assert np.abs(ref[~engaged & margin]).max() == 0.0
    assert pelvis.max() < 1.0


def test_a_pelvis_tilted_without_a_loaded_waist_keeps_the_papers_torso_reference(model1):
    """The 0.5 m/s walk on a plant whose CoM is 10 cm ahead of the model's: the pelvis tilts
    beyond the 0.2 rad dead zone for much of the walk while the waist stays far from its
    limits, and the shipped rule leaves the torso's reference upright (as ``world`` would);
    the robot stays up and walks on."""
    log = simulate(model1, make_scenario("speed-walk", speed_mps=0.5, pushes=()),
                   solvers.make("pinv"), 3.0,
                   variation=PlantVariation(com_offset_m=(0.1, 0.0, 0.0)))
    m = compute_metrics(log)
    assert not m["fell"] and m["steps"] >= 4
    t = log["t"]
    assert (_pelvis_tilt(log["base_rpy"])[t > 0.5] > 0.2).mean() > 0.25
    assert _waist_load(model1, log["torques"]).max() < 0.8
    assert np.all(log["torso_ref_rpy"] == 0.0)


@pytest.mark.parametrize("side", [1.0, -1.0], ids=["right-stance", "left-stance"])
def test_a_step_now_lands_the_swing_foot_and_exchanges_at_touchdown(model1, side):
    """Pushed toward the stance foot's side (``side`` +1: the right foot stands, the CoM
    runs right; -1: the mirror image): with the capture-point law the swing target comes
    down to the ground at once, beside the stance foot on the swing foot's side, and the
    support changes at touchdown although the feet are closer than the stride and the CoM
    moves away from the new stance foot; the flag is then cleared for the new swing foot.
    The mirror law in the same state keeps its clearance and its stance foot."""
    stance, swing = ("right_foot", "left_foot") if side > 0 else ("left_foot", "right_foot")
    sole = np.array([[sx * 0.075, side * (-0.055 + sy * 0.05), 0.0]
                     for sx in (-1, 1) for sy in (-1, 1)])
    p = np.array([0.0, -0.055 * side, 0.0])
    com, v = np.array([0.02, -0.09 * side, 0.67]), np.array([0.4, -1.2 * side, 0.0])
    state = RobotState(np.zeros(model1.nq), np.zeros(model1.nv), 1.0,
                       {"left_foot": True, "right_foot": True})
    beside = np.array([0.05, 0.03 * side, 0.0])  # the swing foot down, 8.5 cm inside
    feedforward = ControllerConfig(com_feedforward=True)  # the walks' (the brake's term)
    for placement in ("capture-point", "mirror"):
        ctrl = SymmetricWalkingController(
            BalanceController(model1, solvers.make("pinv"), feedforward),
            SWCConfig(placement=placement), stance=stance, swing=swing)
        target, _ = ctrl.swing_target(com, v, p, np.array([0.0, 0.0, 0.04]), 0.0, 0.0, 0.25,
                                      sole)
        assert ctrl.step_now == (placement == "capture-point")
        exchanged = ctrl._maybe_exchange(state, beside, p, com, v, 0.25)
        if placement == "capture-point":
            assert target[2] == p[2]
            assert (target[1] - p[1]) * side == pytest.approx(0.08)
            assert exchanged and ctrl.stance == swing and not ctrl.step_now
            assert ctrl.catching  # the outer foot, lifted next, is the catch's step
            # its touchdown a stride on, the CoM leaving the inner foot: an ordinary
            # exchange, after which the swing is an ordinary step again
            later = RobotState(state.q, state.v, 1.5, state.contact_flags)
            outer = np.array([0.35, -0.2 * side, 0.0])
            ahead, forward = np.array([0.2, -0.1 * side, 0.67]), np.array([0.6, 0.0, 0.0])
            assert ctrl._maybe_exchange(later, outer, beside, ahead, forward, 0.25)
            assert ctrl.stance == stance and not ctrl.catching
        else:
            assert target[2] > 0.0 and not exchanged and ctrl.stance == stance
            assert not ctrl.catching


def test_the_capture_brake_reaches_the_gaf_through_the_feedforward(model1):
    """The walks add m c''_ref to the GAF when the placement law brakes (and only then: the
    mirror law's walks are as before); a controller built without that term is warned that
    the brake would be lost, unless the brake is off."""
    config = ControllerConfig()
    for placement, expected in (("mirror", False), ("capture-point", True)):
        walk = make_scenario("driven-walk", **{"swc.placement": placement})
        assert walk.controller_config(config).com_feedforward is expected
    off = make_scenario("driven-walk", **{"swc.placement": "capture-point",
                                          "swc.placement_options": (("brake_gain", 0.0),)})
    assert not off.controller_config(config).com_feedforward
    with pytest.warns(UserWarning, match="com_feedforward is False"):
        SymmetricWalkingController(BalanceController(model1, solvers.make("pinv")),
                                   SWCConfig(placement="capture-point"))


def test_step_adaptation_catches_a_diagonal_push_without_crossing_the_legs(model1):
    """500 N from the front on the left (toward the right stance foot's side) at 5.0 s in the
    driven walk: the mirror law survives it by stepping through its stance leg (the feet
    side by side in the wrong order); the capture-point law catches it with the feet never
    crossed (``leg_crossing_m`` 0), stepping beside the stance foot first."""
    from qpforce.analysis.metrics import leg_crossing

    push = ((5.0, -353.55, -353.55),)
    crossing = {}
    for placement in ("capture-point", "mirror"):
        log = simulate(model1, make_scenario("driven-walk", pushes=push,
                                             **{"swc.placement": placement}),
                       solvers.make("pinv"), 8.0)
        assert not log.fell, (placement, log.fall_time_s)
        crossing[placement] = leg_crossing(log, after_s=5.0)["leg_crossing_m"]
    assert crossing["capture-point"] == 0.0
    assert crossing["mirror"] > 0.1


def test_an_adapted_target_is_tracked_within_the_lead(model1):
    """The PD target of an adapted step lies at most ``adapted_swing_lead_m`` from the swing
    foot horizontally, on the segment toward the law's target, its height kept; a target
    within the lead, or a lead of 0, is the law's own."""
    feedforward = ControllerConfig(com_feedforward=True)  # the walks' (the brake's term)
    ctrl = SymmetricWalkingController(
        BalanceController(model1, solvers.make("pinv"), feedforward),
        SWCConfig(placement="capture-point"))
    foot = np.array([0.3, -0.1, 0.05])
    far = np.array([0.6, 0.3, 0.02])  # 0.5 m away horizontally
    pd_target = ctrl._within_lead(far, foot[:2])
    assert np.hypot(*(pd_target[:2] - foot[:2])) == pytest.approx(0.1)
    direction = (far[:2] - foot[:2]) / np.linalg.norm(far[:2] - foot[:2])
    assert (pd_target[:2] - foot[:2]) / 0.1 == pytest.approx(direction)
    assert pd_target[2] == far[2]
    near = np.array([0.35, -0.05, 0.04])
    assert ctrl._within_lead(near, foot[:2]) is near
    unbounded = SymmetricWalkingController(
        BalanceController(model1, solvers.make("pinv"), feedforward),
        SWCConfig(placement="capture-point", adapted_swing_lead_m=0.0))
    assert unbounded._within_lead(far, foot[:2]) is far
    with pytest.raises(ConfigError, match="adapted_swing_lead_m"):
        SWCConfig(adapted_swing_lead_m=-0.1)


def test_the_swing_force_is_not_compensated_while_the_law_brakes(model1, monkeypatch):
    """Through the closed loop, 1000 N from the left at 2.0 s in the driven walk with the
    capture-point law: on every tick the brake acts (the driven walk's only CoM acceleration
    reference), the swing foot's force is left out of the GAF; on every other tick it is
    compensated (eq. 15), as the mirror law's always is."""
    ticks = []
    original = BalanceController.compute

    def record(self, state, reference, *args, **kwargs):
        swing = [t for t in reference.floating_points if t.group not in reference.support_groups]
        if swing and reference.com_acceleration is not None:
            ticks.append((bool(np.any(reference.com_acceleration[:2] != 0.0)),
                          swing[0].compensate_force))
        return original(self, state, reference, *args, **kwargs)

    monkeypatch.setattr(BalanceController, "compute", record)
    for placement in ("capture-point", "mirror"):
        ticks.clear()
        simulate(model1, make_scenario("driven-walk", pushes=((2.0, 0.0, -1000.0),),
                                       **{"swc.placement": placement}),
                 solvers.make("pinv"), 2.6)
        braking = [compensated for brakes, compensated in ticks if brakes]
        free = [compensated for brakes, compensated in ticks if not brakes]
        assert free and all(free)
        if placement == "capture-point":
            assert len(braking) > 20 and not any(braking)
        else:
            assert not braking


def test_step_adaptation_catches_1000_newtons_from_the_side_without_crossing(model1):
    """1000 N from the left at 5.0 s, toward the right stance foot's side (the CoM runs 0.37
    m beyond it in capture-point terms): the two-step catch holds it with the feet never
    crossed; without the lead bound and with the swing force compensated against the brake,
    the same push made the law fall (docs/walking.md, "Step adaptation")."""
    from qpforce.analysis.metrics import leg_crossing

    log = simulate(model1, make_scenario("driven-walk", pushes=((5.0, 0.0, -1000.0),),
                                         **{"swc.placement": "capture-point"}),
                   solvers.make("pinv"), 8.0)
    assert not log.fell, log.fall_time_s
    assert leg_crossing(log, after_s=5.0)["leg_crossing_m"] == 0.0


@pytest.mark.parametrize(("push_s", "force_y_N"), [(4.1, -500.0), (4.2, 500.0)],
                         ids=["from-the-left", "from-the-right"])
def test_the_speed_walk_catches_a_side_push_in_two_steps(model1, push_s, force_y_N):
    """500 N from a side toward the stance foot's side at 1 m/s: the capture point lies
    within the forward lead of the mirror step, so only the catch's outer step aimed at it
    (``catch_share`` 1, the default) stops the lateral run; the walk stays up with the feet
    never crossed. With ``catch_share`` 0 (the outer step the mirror's) the same push from
    the right made the walk fall, the feet crossed (docs/walking.md, "After the catch")."""
    from qpforce.analysis.metrics import leg_crossing

    def walk(share: float):
        scenario = make_scenario("speed-walk", pushes=((push_s, 0.0, force_y_N),),
                                 **{"swc.placement": "capture-point",
                                    "swc.placement_options": {"catch_share": share}})
        return simulate(model1, scenario, solvers.make("pinv"), push_s + 3.0)

    log = walk(1.0)
    assert not log.fell, log.fall_time_s
    assert leg_crossing(log, after_s=push_s)["leg_crossing_m"] == 0.0
    if force_y_N > 0:
        assert walk(0.0).fell


def test_every_step_of_the_capture_point_law_pulls_within_the_lead(model1, monkeypatch):
    """500 N from behind at 4.2 s at 1 m/s: the step after a clamped one keeps the mirror
    target, which then starts 0.15 m across from the foot (the CoM no longer midway between
    the feet). The capture-point law ``leads_every_step``: every swing target of the walk is
    tracked within ``adapted_swing_lead_m`` of the foot, and the walk stays up with the feet
    never crossed; with only adapted targets bounded (the law's flag off) the unbounded pull
    rolled the pelvis and the same push made the walk fall (docs/walking.md, "After the
    catch")."""
    from qpforce.analysis.metrics import leg_crossing
    from qpforce.control.placement import CapturePointPlacement, MirrorPlacement

    assert CapturePointPlacement().leads_every_step and not MirrorPlacement().leads_every_step

    def walk():
        scenario = make_scenario("speed-walk", pushes=((4.2, 500.0, 0.0),),
                                 **{"swc.placement": "capture-point"})
        return simulate(model1, scenario, solvers.make("pinv"), 7.2)

    log = walk()
    assert not log.fell, log.fall_time_s
    assert leg_crossing(log, after_s=4.2)["leg_crossing_m"] == 0.0
    target, foot = log["floating_reference"][:, :, :2], log["foot_position"][:, :, :2]
    swinging = np.isfinite(target[..., 0]) & (log["t"][:, None] >= 1.0)
    gap = np.linalg.norm(target - foot, axis=-1)[swinging]
    assert swinging.sum() > 3000 and gap.max() <= 0.1 + 1e-9, gap.max()
    monkeypatch.setattr(CapturePointPlacement, "leads_every_step", False)
    assert walk().fell


@pytest.mark.parametrize("kwargs, match", [
    ({"stance": "left"}, "stance must be a foot group of the robot: left_foot, right_foot"),
    ({"swing": 1}, "swing must be a foot group"),
    ({"stance": "left_foot", "swing": "left_foot"}, "must be two feet"),
    ({"speed_integral_gain_N_per_m": "a"}, "speed_integral_gain_N_per_m must be a finite"),
    ({"speed_integral_gain_N_per_m": -100.0}, "must be a finite number >= 0"),
    ({"speed_integral_gain_N_per_m": float("nan")}, "must be a finite number >= 0"),
    ({"start_s": float("nan")}, "start_s must be a finite time"),
    ({"config": {"stride_m": 0.2}}, "config must be an SWCConfig"),
])
def test_a_walking_controller_built_wrongly_is_a_config_error(model1, kwargs, match):
    """An unknown stance foot was a KeyError at the first tick, one foot for both a walk on
    one leg, a negative or NaN speed gain positive feedback or NaN, a dict config an
    AttributeError."""
    with pytest.raises(ConfigError, match=match):
        SymmetricWalkingController(BalanceController(model1, solvers.make("pinv")), **kwargs)
    with pytest.raises(ConfigError, match="balance layer must be a BalanceController"):
        SymmetricWalkingController("pinv")


def test_a_placement_option_given_twice_is_refused():
    """(("brake_gain", 1), ("brake_gain", 2)) took the last silently, and with values that do
    not compare (None and 2) said the options were not a mapping."""
    for values in ((1.0, 2.0), (None, 2.0)):
        with pytest.raises(ConfigError, match="placement_options gives brake_gain more than "
                                              "once"):
            SWCConfig(placement="capture-point",
                      placement_options=(("brake_gain", values[0]), ("brake_gain", values[1])))
    pairs = SWCConfig(placement="capture-point",
                      placement_options={"overshoot_m": 0.2, "brake_gain": 2}).placement_options
    assert pairs == (("brake_gain", 2), ("overshoot_m", 0.2))
    # the values as given, for the law's own checks: a NaN is not read as None ("a number")
    with pytest.raises(ConfigError, match="brake_gain must be a finite number >= 0"):
        SWCConfig(placement="capture-point", placement_options={"brake_gain": float("nan")})


@pytest.mark.parametrize("settings, message", [
    ({"stride_m": 0.0}, "stride_m must be > 0 m"),
    ({"landing_brake": 1.5}, r"landing_brake must be in \[0, 1\]")])
def test_a_zero_stride_or_a_landing_brake_beyond_the_clearance_is_refused(settings, message):
    """A zero stride made eq. 22's exchange test hold at every tick (and the clearance 0);
    a landing brake beyond 1 braked every step from its lift-off."""
    from qpforce.errors import ConfigError

    with pytest.raises(ConfigError, match=message):
        SWCConfig(**settings)
    SWCConfig(landing_brake=1.0, stride_m=0.01)


def test_a_sensors_nan_in_the_walk_costs_three_ticks_of_damping_not_the_speed_loop(model1):
    """A NaN state reached SWC's exchange test, swing target and speed integral: the
    integral kept the NaN, every later tick fell back to damping and the walk fell. Three
    ticks of NaN at 2 s now cost three ticks of damping, counted, and the walk goes on at
    the speed of the walk that never saw them."""
    from contextlib import nullcontext
    from dataclasses import replace as replaced

    def walk(bad_ticks):
        scenario = make_scenario("speed-walk")
        build = scenario.make_controller

        class WithNaN:
            def __init__(self, inner):
                self._inner = inner

            def __getattr__(self, name):
                return getattr(self._inner, name)

            def compute(self, state, reference):
                if int(round(state.time_s * 1000)) in bad_ticks:
                    q = state.q.copy()
                    q[12] = np.nan
                    state = replaced(state, q=q)
                return self._inner.compute(state, reference)

        scenario.make_controller = lambda *args: WithNaN(build(*args))
        with pytest.warns(UserWarning, match="non-finite entries in q") if bad_ticks \
                else nullcontext():
            log = simulate(model1, scenario, solvers.make("pinv"), 4.0)
        return compute_metrics(log)

    clean, hit = walk(()), walk((2000, 2001, 2002))
    assert not hit["fell"] and hit["nonfinite_torques"] == 3 and clean["nonfinite_torques"] == 0
    assert abs(hit["mean_speed_mps"] - clean["mean_speed_mps"]) < 0.05


def test_realistic_driven_walk_fitting_the_asked_wrench_catches_1500_n_from_behind(model1):
    """The realistic plant, the capture-point law, qp-pyramid/daqp given the GAF's wrench
    (``zmp_truncation="fit"``, moment against force weighed by the CoM height): 1500 N from
    behind at 5.3 s is caught (given the paper's truncated wrench, with the same weighting,
    that run falls at 6.75 s, and at 7.17 s after the same push at 5.0 s), the feet
    never crossed, every commanded corner force unilateral and inside the inner friction
    pyramid, the feet leaving the floor only in steps."""
    scenario = make_scenario("driven-walk", pushes=None, **{"swc.placement": "capture-point"})
    distributor = solvers.make("qp-pyramid/daqp", moment_scale_m=0.67, zmp_truncation="fit")
    log = simulate(model1, scenario, distributor, 8.3,
                   pushes=[Push(5.3, np.array([1500.0, 0.0, 0.0]), 0.1)])
    m = compute_metrics(log)
    assert [p["force_N"][0] for p in m["pushes"]][-1] == 1500.0
    assert not m["fell"], m["fall_time_s"]
    assert m["leg_crossing_m"] == 0.0
    assert m["steps"] >= 12
    forces = log["site_forces_commanded"]
    assert forces[:, :, 2].min() >= -1e-6
    tangential = np.abs(forces[:, :, :2]).max(axis=2)
    assert np.all(tangential <= np.cos(np.pi / 4) * forces[:, :, 2] + 1e-3)
