"""Model I of the paper (Sec. V-A, Fig. 1(b)): 7-DOF legs, 3-DOF HAT, 75 kg."""

from __future__ import annotations

from .spec import RobotSpec, models_dir


def corner_sites(prefix: str) -> tuple[str, ...]:
    """Site names of a contact face's 4 corners: front-outer, front-inner, back-inner,
    back-outer (counter-clockwise on the left side)."""
    return tuple(f"{prefix}_{corner}" for corner in ("fo", "fi", "bi", "bo"))


MODEL1 = RobotSpec(
    name="model1",
    mjcf_path=models_dir() / "model1.xml",
    base_body="pelvis",
    torso_body="torso",
    torso_joints=("waist_yaw", "waist_roll", "waist_pitch"),
    contact_groups={"left_foot": corner_sites("l_sole"), "right_foot": corner_sites("r_sole")},
    contact_bodies={"left_foot": "l_foot", "right_foot": "r_foot"},
    sagittal_chains={
        "left_foot": ("l_hip_pitch", "l_knee", "l_ankle_pitch"),
        "right_foot": ("r_hip_pitch", "r_knee", "r_ankle_pitch"),
    },
    # Sec. V-A: d_legs = 2, d_torso = 8 [N m s/rad]
    joint_damping_Nms={"waist": 8.0, "*": 2.0},
    nominal_com_height_m=0.80,
)
