"""Model I of the paper (Sec. V-A, Fig. 1(b)): 7-DOF legs, 3-DOF HAT, 75 kg."""

from __future__ import annotations

from pathlib import Path

from .spec import RobotSpec

_MODELS = Path(__file__).parent / "models"


def _sole(prefix: str) -> tuple[str, ...]:
    return tuple(f"{prefix}_sole_{corner}" for corner in ("fo", "fi", "bi", "bo"))


MODEL1 = RobotSpec(
    name="model1",
    mjcf_path=_MODELS / "model1.xml",
    base_body="pelvis",
    torso_body="torso",
    torso_joints=("waist_yaw", "waist_roll", "waist_pitch"),
    contact_groups={"left_foot": _sole("l"), "right_foot": _sole("r")},
    contact_bodies={"left_foot": "l_foot", "right_foot": "r_foot"},
    sagittal_chains={
        "left_foot": ("l_hip_pitch", "l_knee", "l_ankle_pitch"),
        "right_foot": ("r_hip_pitch", "r_knee", "r_ankle_pitch"),
    },
    # Sec. V-A: d_legs = 2, d_torso = 8 [N m s/rad]
    joint_damping_Nms={"waist": 8.0, "*": 2.0},
    nominal_com_height_m=0.80,
)
