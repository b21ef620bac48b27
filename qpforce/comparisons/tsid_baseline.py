"""The peer baseline: TSID (inverse-dynamics QP, Del Prete et al.) driving the same Model I
in the same MuJoCo plant, on the same scenario references.

Formulation (in the spirit of TSID's biped examples, written for qpforce): one Contact6d per
stance foot (its 4 sole corners, the plant's mu, f_z in [1, 1500] N), a CoM task with the reference
acceleration fed forward (kp 100, kd 2 sqrt(kp)), an orientation-only SE(3) task for the torso
(kp 300) and for the pelvis (kp 300), a joint posture task (kp 10), a swing-foot SE(3) task
when the scenario has a floating point, solved by SolverHQuadProgFast. It needs TSID built
against the installed pin (``bash scripts/install_tsid.sh``, about 5.5 minutes).
"""

from __future__ import annotations

import time

import numpy as np

from ..control.balance import ControlOutput
from ..control.kinematics import Kinematics
from ..errors import ConfigError
from ..solvers.problem import DistributionStatus


def tsid_available() -> bool:
    try:
        import tsid  # noqa: F401
    except ImportError:
        return False
    return True


class TSIDController:
    """TSID as a drop-in controller for :func:`qpforce.sim.loop.simulate` (it implements
    :class:`qpforce.control.interface.Controller`)."""

    name = "tsid"

    def __init__(self, robot, q0: np.ndarray, dt: float = 0.001, mu: float = 1.0):
        try:
            import pinocchio as pin
            import tsid
        except ImportError:
            raise ConfigError(
                "the TSID baseline needs tsid: bash scripts/install_tsid.sh") from None
        if robot.frame_offsets:
            names = sorted(robot.model.names[j] for j in robot.frame_offsets)
            raise ConfigError(
                f"the TSID baseline takes the torso's and feet's frames as upright and flat "
                f"at identity; robot {robot.spec.name!r} has frames turned at its zero "
                f"posture (joints {names}): run it with qpforce's distributors")
        self._tsid, self._pin = tsid, pin
        self.robot = robot
        self.kin = Kinematics(robot)
        self.dt = dt
        self.wrapper = tsid.RobotWrapper(robot.model, tsid.FLOATING_BASE_SYSTEM, False)
        self.formulation = tsid.InverseDynamicsFormulationAccForce("tsid", self.wrapper, False)
        self.formulation.computeProblemData(0.0, q0, np.zeros(robot.nv))
        data = self.formulation.data()
        self.contacts: dict[str, object] = {}
        self._contact_points: dict[str, np.ndarray] = {}
        for group, body in robot.spec.contact_bodies.items():
            frame = robot.model.getFrameId(body)
            sites = robot.site_names[robot.group_slices[group]]
            points = np.array([robot.model.frames[robot.frame_id(s)].placement.translation
                               for s in sites]).T  # in the body frame (same parent joint)
            contact = tsid.Contact6d(f"contact_{group}", self.wrapper, body, points,
                                     np.array([0.0, 0.0, 1.0]), mu, 1.0, 1500.0)
            contact.setKp(30.0 * np.ones(6))
            contact.setKd(2.0 * np.sqrt(30.0) * np.ones(6))
            contact.setReference(self.wrapper.framePosition(data, frame))
            self.formulation.addRigidContact(contact, 1e-5)
            self.contacts[group] = contact
            self._contact_points[group] = points
        self.active = set(self.contacts)
        self.com_task = tsid.TaskComEquality("com", self.wrapper)
        self.com_task.setKp(100.0 * np.ones(3))
        self.com_task.setKd(2.0 * np.sqrt(100.0) * np.ones(3))
        self.formulation.addMotionTask(self.com_task, 1.0, 1, 0.0)
        self.torso_task = self._orientation_task("torso", robot.spec.torso_body, 300.0, 1.0)
        self.base_task = self._orientation_task("pelvis", robot.spec.base_body, 300.0, 1.0)
        self.posture = tsid.TaskJointPosture("posture", self.wrapper)
        self.posture.setKp(10.0 * np.ones(robot.n_joints))
        self.posture.setKd(2.0 * np.sqrt(10.0) * np.ones(robot.n_joints))
        self.formulation.addMotionTask(self.posture, 1e-3, 1, 0.0)
        posture_ref = tsid.TrajectoryEuclidianConstant("posture", q0[7:])
        self.posture.setReference(posture_ref.computeNext())
        self.swing_tasks: dict[str, object] = {}
        self.solver = tsid.SolverHQuadProgFast("qp")
        self.solver.resize(self.formulation.nVar, self.formulation.nEq, self.formulation.nIn)
        self.solver_failures = 0
        self.fallbacks = 0
        self.nonfinite_torques = 0
        self.output: ControlOutput | None = None
        self.reference = None  # the reference of the last tick
        self.floating = None
        self.com_stiffness_N_per_m = np.zeros(3)  # no CoM PD in the passivity sense
        self._limits = robot.torque_limits_Nm

    def counters(self) -> dict[str, int]:
        """The controller interface's counters (TSID has no fallback; torques are clipped to
        the limits without counting)."""
        return {"solver_failures": self.solver_failures, "fallbacks": self.fallbacks,
                "nonfinite_torques": self.nonfinite_torques, "torque_saturations": 0}

    def _orientation_task(self, name: str, frame: str, kp: float, weight: float):
        tsid = self._tsid
        task = tsid.TaskSE3Equality(name, self.wrapper, frame)
        task.setKp(kp * np.ones(6))
        task.setKd(2.0 * np.sqrt(kp) * np.ones(6))
        task.setMask(np.array([0.0, 0.0, 0.0, 1.0, 1.0, 1.0]))
        self.formulation.addMotionTask(task, weight, 1, 0.0)
        return task

    def _se3_sample(self, rotation: np.ndarray, position: np.ndarray, velocity=None,
                    angular_velocity=None):
        sample = self._tsid.TrajectorySample(12, 6)
        pos = np.concatenate([position, rotation.reshape(-1, order="F")])
        sample.value(pos)
        vel = np.zeros(6)
        if velocity is not None:
            vel[:3] = velocity
        if angular_velocity is not None:
            vel[3:] = angular_velocity
        sample.derivative(vel)
        sample.second_derivative(np.zeros(6))
        return sample

    def compute(self, state, reference) -> np.ndarray:
        start = time.perf_counter()
        tsid = self._tsid
        self.reference = reference
        self.kin.update(state.q, state.v)
        support = set(reference.support_groups)
        for group in list(self.active - support):  # lift-off: remove the rigid contact
            self.formulation.removeRigidContact(self.contacts[group].name, 0.1)
            self.active.discard(group)
        com = tsid.TrajectorySample(3)
        com.value(reference.com_position)
        com.derivative(reference.com_velocity)
        com.second_derivative(reference.com_acceleration)
        self.com_task.setReference(com)
        self.torso_task.setReference(self._se3_sample(
            reference.torso_rotation, np.zeros(3),
            angular_velocity=reference.torso_angular_velocity))
        self.base_task.setReference(self._se3_sample(reference.base_rotation, np.zeros(3)))
        for target in reference.floating_points:
            task = self.swing_tasks.get(target.group)
            if task is None:
                body = self.robot.spec.contact_bodies[target.group]
                task = tsid.TaskSE3Equality(f"swing_{target.group}", self.wrapper, body)
                task.setKp(400.0 * np.ones(6))
                task.setKd(2.0 * np.sqrt(400.0) * np.ones(6))
                self.formulation.addMotionTask(task, 1.0, 1, 0.0)
                self.swing_tasks[target.group] = task
            # the target is the sole centre; the body frame sits above it (mean offset)
            offset = self._contact_points[target.group].mean(axis=1)
            rotation = target.rotation if target.rotation is not None else np.eye(3)
            task.setReference(self._se3_sample(rotation, target.position - rotation @ offset,
                                               target.velocity))
        problem = self.formulation.computeProblemData(state.time_s, state.q, state.v)
        solve_start = time.perf_counter()
        solution = self.solver.solve(problem)
        solve_time = time.perf_counter() - solve_start
        status = DistributionStatus.OPTIMAL
        if solution.status != 0:
            self.solver_failures += 1
            status = DistributionStatus.FAILED
            tau = -self.robot.damping_Nms * state.v[6:]
        else:
            tau = np.array(self.formulation.getActuatorForces(solution))
        if not np.all(np.isfinite(tau)):
            self.nonfinite_torques += 1
            tau = np.zeros(self.robot.n_joints)
        np.clip(tau, -self._limits, self._limits, out=tau)
        forces, active = self._contact_forces(solution)
        self.output = ControlOutput(tau, np.full(3, np.nan), np.full(3, np.nan),
                                    np.full(2, np.nan), False, forces, active, status,
                                    solve_time, time.perf_counter() - start,
                                    self.kin.update_time_s)
        return tau

    def _contact_forces(self, solution) -> tuple[np.ndarray, np.ndarray]:
        forces, active = [], []
        for group in self.robot.groups:
            if group not in self.active:
                continue
            f = np.array(self.formulation.getContactForce(self.contacts[group].name, solution))
            if f.size == 12:
                forces.append(f.reshape(4, 3))
                sl = self.robot.group_slices[group]
                active.extend(range(sl.start, sl.stop))
        if not forces:
            return np.zeros((0, 3)), np.zeros(0, dtype=int)
        return np.vstack(forces), np.array(active)


def check_tsid_scenario(scenario) -> None:
    """A ``ConfigError`` for a scenario that steps: the TSID baseline holds its CoM and feet
    tasks where they are (no SWC), so a walk would stand still and read as a result."""
    if getattr(scenario, "steps", True):
        raise ConfigError(f"the TSID baseline has no walking controller (it balances in place): "
                          f"scenario {scenario.name!r} steps; compare TSID on squat, reach or "
                          f"table-lean")


def simulate_tsid(robot, scenario, duration_s, pushes, mass_scale: float = 1.0,
                  mu: float | None = None):
    """:func:`qpforce.sim.loop.simulate` with the TSID controller (a scenario that stands:
    the baseline has no walking controller)."""
    from ..sim.loop import simulate
    from ..sim.plant import MujocoPlant

    check_tsid_scenario(scenario)

    q0, _ = scenario.initial_state(robot)
    # the friction the plant will have: the grid's, else the MJCF floor's
    friction = float(mu) if mu is not None else MujocoPlant(robot).floor_friction
    controller = TSIDController(robot, q0, mu=friction)
    return simulate(robot, scenario, None, duration_s, pushes=pushes,
                    plant_mass_scale=mass_scale, mu=mu, controller=controller)
