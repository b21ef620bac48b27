"""Model II of the paper (Sec. V-A, Fig. 1(c)): Model I's legs and base, a 3-DOF trunk and
two 7-DOF arms (31 joints, 75 kg; masses in ``models/model2.xml``)."""

from __future__ import annotations

from .model1 import MODEL1, corner_sites
from .spec import RobotSpec, models_dir

MODEL2 = RobotSpec(
    name="model2",
    mjcf_path=models_dir() / "model2.xml",
    base_body=MODEL1.base_body,
    torso_body=MODEL1.torso_body,
    torso_joints=MODEL1.torso_joints,
    contact_groups={**MODEL1.contact_groups,
                    "left_hand": corner_sites("l_hand"), "right_hand": corner_sites("r_hand")},
    contact_bodies={**MODEL1.contact_bodies, "left_hand": "l_hand", "right_hand": "r_hand"},
    sagittal_chains=MODEL1.sagittal_chains,
    # Model I's d (Sec. V-A) for legs and trunk; arms lighter: 1 N m s/rad
    joint_damping_Nms={"waist": 8.0, "l_shoulder": 1.0, "r_shoulder": 1.0, "l_elbow": 1.0,
                       "r_elbow": 1.0, "l_wrist": 0.5, "r_wrist": 0.5, "*": 2.0},
    # knees at 0.91 rad (Model I: 0.95 rad at 0.80 m); Model II's CoM sits lower
    nominal_com_height_m=0.76,
)
