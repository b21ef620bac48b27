"""Scenario sizes scaled to the robot: Model I's lengths times the ratio of leg lengths.

The paper's scenarios are sized for Model I (0.80 m CoM height, 4 cm squat, a 10 cm reach).
A scenario setting left unset (``None``) takes Model I's value times
:func:`geometry_scale`, the robot's leg length (hip pitch axis to sole, straight legs) over
Model I's: 1 for Model I and Model II (the same legs), 0.68 for iCub, 1.16 for TALOS.
"""

from __future__ import annotations

from functools import lru_cache

from .spec import RobotModel


@lru_cache(maxsize=1)
def model1_leg_length_m() -> float:
    """Model I's hip-to-sole length [m] (the reference every scale is relative to)."""
    from . import load

    return load("model1").leg_length_m


def geometry_scale(robot: RobotModel) -> float:
    """The robot's leg length over Model I's (exactly 1.0 for Model I)."""
    return robot.leg_length_m / model1_leg_length_m()


def scaled(value_m: float | None, model1_value_m: float, robot: RobotModel) -> float:
    """``value_m`` if set, else Model I's value scaled to ``robot`` [m]."""
    return float(value_m) if value_m is not None else model1_value_m * geometry_scale(robot)
