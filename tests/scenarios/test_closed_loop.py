"""Closed-loop physics in MuJoCo: the balanced squat, a model-mismatched plant, passivity."""

import numpy as np
import pytest

from qpforce import ControllerConfig, Push, simulate, solvers
from qpforce.analysis.energy import energy_budget
from qpforce.analysis.metrics import compute_metrics
from qpforce.scenarios import make_scenario


@pytest.fixture(scope="module")
def squat_log(model1):
    return simulate(model1, make_scenario("squat"), solvers.make("pinv"), duration_s=10.0)


def test_squat_stays_up_and_tracks(squat_log):
    m = compute_metrics(squat_log)
    assert not m["fell"]
    assert m["duration_s"] == pytest.approx(10.0)
    for axis in "xyz":
        assert m["com_rms_m"][axis] <= 0.015, (axis, m["com_rms_m"])
    assert m["torso_rms_rad"] <= 0.03
    assert m["zmp_inside_fraction"] == 1.0, "measured ZMP left the support polygon"
    assert m["solver_failures"] == 0 and m["nonfinite_torques"] == 0
    # the squat really happened: 8 cm peak to peak of CoM height, torso +-0.2 rad
    z = squat_log["com"][:, 2]
    assert np.ptp(z[3000:]) > 0.07
    assert np.abs(squat_log["torso_rpy"][3000:, 1]).max() > 0.18
    # standing still before the motion: measured contact forces per foot equal the command
    cmd = squat_log["forces_commanded"][200:500]
    meas = squat_log["forces_measured"][200:500]
    assert np.max(np.abs(cmd - meas)) < 0.01 * cmd[..., 2].sum(axis=1).mean()


def test_squat_with_heavier_plant(model1):
    """The controller's model says 75 kg; the plant weighs 10 % more."""
    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), duration_s=6.0,
                   plant_mass_scale=1.1)
    m = compute_metrics(log)
    assert not m["fell"]
    assert m["com_rms_m"]["z"] < 0.03 and m["torso_rms_rad"] < 0.05


STANDING = {"squat_amplitude_m": 0.0, "torso_pitch_amplitude_rad": 0.0}
GCOMP_ONLY = ControllerConfig(com_pd=False, base_attitude=False, heading=False,
                              torso_attitude=False)
WITH_COM_PD = ControllerConfig(base_attitude=False, heading=False, torso_attitude=False)
TOLERANCE_J = 0.05  # soft contact (1-2 mm penetration) and integration slack


@pytest.mark.parametrize("config", [GCOMP_ONLY, WITH_COM_PD], ids=["gcomp+damping", "com-pd"])
@pytest.mark.parametrize("force", [(60.0, 0.0, 0.0), (0.0, -40.0, 0.0), (-30.0, 15.0, 0.0)])
def test_passivity_energy_budget(model1, config, force):
    """V(t) - V(0) <= int v.f_push - int q'^T D q' (+ tolerance), feet in contact."""
    log = simulate(model1, make_scenario("squat", **STANDING), solvers.make("pinv"),
                   duration_s=1.5, base_config=config, pushes=[Push(0.3, force, 0.1)])
    assert not log.fell
    budget = energy_budget(log)
    assert budget["push_work_J"][-1] > 0.1, "the push must do work"
    assert budget["damping_work_J"][-1] > 0.05
    assert budget["slack_J"].min() >= -TOLERANCE_J, budget["slack_J"].min()
    # the premise: the feet stayed flat and the ZMP was never truncated (truncation changes
    # F_xy, an input that does work)
    assert log["zmp_margin_m"].min() > 0.0
    assert not log["zmp_truncated"].any()


@pytest.mark.parametrize("force", [(60.0, 0.0, 0.0), (-30.0, 15.0, 0.0)])
def test_passivity_energy_budget_holds_at_5_ms_latency(model1, force):
    """The budget with the state 5 ticks old (and the controller told so): the delay costs
    a little of the slack (about 13 mJ against 2 mJ), within the same tolerance."""
    from qpforce import Faults

    config = ControllerConfig(base_attitude=False, heading=False, torso_attitude=False,
                              latency_s=0.005)
    log = simulate(model1, make_scenario("squat", **STANDING), solvers.make("pinv"),
                   duration_s=1.5, base_config=config, pushes=[Push(0.3, force, 0.1)],
                   faults=Faults(latency_ticks=5))
    assert not log.fell
    budget = energy_budget(log)
    assert budget["push_work_J"][-1] > 0.1
    assert budget["slack_J"].min() >= -TOLERANCE_J, budget["slack_J"].min()


def _four_pushes(magnitude):
    return [Push(2.0, (magnitude, 0.0, 0.0), 0.1), Push(4.0, (-magnitude, 0.0, 0.0), 0.1),
            Push(6.0, (0.0, magnitude, 0.0), 0.1), Push(8.0, (0.0, -magnitude, 0.0), 0.1)]


@pytest.mark.parametrize("gains, magnitude", [("paper", 40.0), ("stiff", 100.0)])
def test_squat_survives_pushes_in_four_directions(model1, gains, magnitude):
    from qpforce.control.gains import GAIN_PRESETS

    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), duration_s=10.0,
                   base_config=ControllerConfig(gains=GAIN_PRESETS[gains]),
                   pushes=_four_pushes(magnitude))
    m = compute_metrics(log)
    assert not m["fell"]
    assert m["zmp_inside_fraction"] == 1.0
    assert np.abs(log["com"][-1000:, :2]).max() < 0.04  # back near the reference
