"""The torque layer against MuJoCo finite differences (an independent kinematics).

    python scripts/crosscheck_torques.py [--configs 20] [--robots model1,model2] [--seed 0]

At random postures (joint angles within their limits, any base pose) and random contact
forces, tau = -sum_j J_Sj^T f_j (``TorqueLayer.contact_torques``, pinocchio's Jacobians,
J_Sj = d(p_j - c)/dq) must be the generalized force of the forces' virtual work,
tau_i = -dV/dq_i with V = sum_j f_j . (p_j(q) - c(q)), here by central differences of
MuJoCo's own site positions and CoM (h = 1e-6 rad). Also compared: the sites and the CoM of
both models at each posture. Exit code 1 if a torque differs by more than 1e-6 of the
largest, or a position by more than 1e-9 m.
"""

from __future__ import annotations

import argparse
import sys

import mujoco
import numpy as np

from qpforce import Kinematics, TorqueLayer, robots

TORQUE_TOL, POSITION_TOL_M, STEP_RAD = 1e-6, 1e-9, 1e-6


def crosscheck(name: str, n_configs: int, rng: np.random.Generator) -> dict[str, float]:
    """The largest relative torque error and position errors [m] of robot ``name``."""
    robot = robots.load(name)
    model = mujoco.MjModel.from_xml_path(str(robot.spec.mjcf_path))
    data = mujoco.MjData(model)
    address = [model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)]
               for joint in robot.joint_names]
    sites = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, s) for s in robot.site_names]
    root = next(model.jnt_bodyid[j] for j in range(model.njnt)
                if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE)
    kinematics = Kinematics(robot)
    layer = TorqueLayer(robot.damping_Nms, robot.torque_limits_Nm, robot.nv)
    lower, upper = robot.model.lowerPositionLimit[7:], robot.model.upperPositionLimit[7:]
    lower = np.where(np.isfinite(lower) & (lower > -3), lower, -1.0)
    upper = np.where(np.isfinite(upper) & (upper < 3), upper, 1.0)
    worst = {"torque": 0.0, "sites_m": 0.0, "com_m": 0.0}
    for _ in range(n_configs):
        joints, position = rng.uniform(lower, upper), rng.normal(size=3)
        quaternion = rng.normal(size=4)
        quaternion /= np.linalg.norm(quaternion)  # x, y, z, w (pinocchio's order)

        data.qpos[:3], data.qpos[3:7] = position, np.roll(quaternion, 1)  # MuJoCo: w first

        def points(q_joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            data.qpos[address] = q_joints
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            return data.site_xpos[sites].copy(), data.subtree_com[root].copy()

        kinematics.update(np.concatenate([position, quaternion, joints]), np.zeros(robot.nv))
        forces = rng.normal(size=(len(sites), 3)) * 100
        tau = layer.contact_torques(kinematics.site_jacobians, kinematics.com_jacobian, forces)
        site_positions, com = points(joints)
        worst["sites_m"] = max(worst["sites_m"],
                               float(np.abs(site_positions - kinematics.site_positions).max()))
        worst["com_m"] = max(worst["com_m"], float(np.abs(com - kinematics.com).max()))
        derivative = np.empty(len(joints))
        for i in range(len(joints)):
            step = np.eye(len(joints))[i] * STEP_RAD
            (p_plus, c_plus), (p_minus, c_minus) = points(joints + step), points(joints - step)
            derivative[i] = (np.sum(forces * (p_plus - c_plus))
                             - np.sum(forces * (p_minus - c_minus))) / (2 * STEP_RAD)
        error = np.abs(-derivative - tau).max() / max(1.0, np.abs(tau).max())
        worst["torque"] = max(worst["torque"], float(error))
    return worst


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configs", type=int, default=20)
    parser.add_argument("--robots", default="model1,model2")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    rng, failed = np.random.default_rng(args.seed), False
    for name in args.robots.split(","):
        worst = crosscheck(name, args.configs, rng)
        bad = worst["torque"] > TORQUE_TOL or max(worst["sites_m"], worst["com_m"]) \
            > POSITION_TOL_M
        failed |= bad
        print(f"{name}: {args.configs} postures, torque error {worst['torque']:.1e} of the "
              f"largest, sites {worst['sites_m']:.1e} m, CoM {worst['com_m']:.1e} m"
              + (" FAIL" if bad else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
