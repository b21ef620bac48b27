"""Scenario sizes scaled to the robot: Model I's lengths times the ratio of leg lengths.

The paper's scenarios are sized for Model I (0.80 m CoM height, 4 cm squat, a 10 cm reach).
A scenario setting left unset (``None``) takes Model I's value times
:func:`geometry_scale`, the robot's leg length (hip pitch axis to sole, straight legs) over
Model I's: 1 for Model I and Model II (the same legs), 0.68 for iCub, 1.16 for TALOS.
Forces that start a motion scale with the mass (:func:`mass_scale`), the feet's lateral
offsets with the stance (:func:`stance_scale`).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .spec import RobotModel

MODEL1_NOMINAL_COM_HEIGHT_M = 0.80
"""Model I's nominal standing CoM height, the paper's walking height [m]."""


@lru_cache(maxsize=1)
def _model1() -> tuple[float, float, float]:
    """Model I's leg length [m], mass [kg] and feet half separation [m] (the references)."""
    from . import load

    model1 = load("model1")
    return model1.leg_length_m, model1.mass_kg, feet_half_separation_m(model1)


def feet_half_separation_m(robot: RobotModel) -> float:
    """Half the lateral distance between the feet's sole centres at the zero posture [m]."""
    import pinocchio as pin

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, pin.neutral(robot.model))
    ys = [robot.group_centre(data, g)[1] for g in robot.foot_groups]
    return 0.5 * (max(ys) - min(ys))


def _ratio(value: float, reference: float) -> float:
    """value / reference, exactly 1.0 within 1e-9 of it (Model II's 75 kg summed in another
    order is 0.9999999999999997 of Model I's: the same robot for every size)."""
    ratio = value / reference
    return 1.0 if abs(ratio - 1.0) < 1e-9 else ratio


def geometry_scale(robot: RobotModel) -> float:
    """The robot's leg length over Model I's (exactly 1.0 for Model I and Model II)."""
    return _ratio(robot.leg_length_m, _model1()[0])


def mass_scale(robot: RobotModel) -> float:
    """The robot's mass over Model I's 75 kg (exactly 1.0 for Model I and Model II)."""
    return _ratio(robot.mass_kg, _model1()[1])


def stance_scale(robot: RobotModel) -> float:
    """The feet's lateral half separation over Model I's (exactly 1.0 for Model I)."""
    return _ratio(feet_half_separation_m(robot), _model1()[2])


def sole_y_m(robot: RobotModel, data, group: str) -> np.ndarray:
    """The lateral coordinates (k,) [m] of a contact group's corners in a pinocchio ``data``
    whose frame placements are up to date."""
    return np.array([data.oMf[robot.frame_id(s)].translation[1]
                     for s in robot.spec.contact_groups[group]])


def scaled(value_m: float | None, model1_value_m: float, robot: RobotModel) -> float:
    """``value_m`` if set, else Model I's value scaled to ``robot`` [m]."""
    return float(value_m) if value_m is not None else model1_value_m * geometry_scale(robot)
