"""Closed loop: scenario references -> controller -> MuJoCo plant, at the plant's 1 kHz.

:func:`simulate` returns a :class:`SimulationLog` of time series (CoM and reference, ZMP
desired and measured, attitudes, contact forces commanded and measured, torques, timings,
energy terms) that metrics, figures and tests read.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..control.attitude import orientation_error, rpy_of
from ..control.balance import BalanceController, ControllerConfig
from ..errors import ConfigError
from ..robots.spec import RobotModel
from ..scenarios.base import Scenario
from ..solvers.registry import Distributor
from ..solvers.support import SupportPolygonCache
from .conditions import PlantConditions, make_conditions
from .plant import MujocoPlant, Push


@dataclass
class SimulationLog:
    """Time series, one row per control tick (arrays with a leading time axis)."""

    scenario: str
    distributor: str
    robot: str
    groups: list[str]
    joint_names: list[str]
    dt_s: float
    pushes: list[Push] = field(default_factory=list)
    series: dict[str, np.ndarray] = field(default_factory=dict)
    fell: bool = False
    fall_time_s: float | None = None
    wall_time_s: float = 0.0
    counters: dict[str, int] = field(default_factory=dict)
    scenario_config: dict = field(default_factory=dict)
    controller_config: dict = field(default_factory=dict)
    plant_mu: float = 1.0
    conditions: str = "realistic"
    group_site_start: dict[str, int] = field(default_factory=dict)

    def __getitem__(self, key: str) -> np.ndarray:
        return self.series[key]

    @property
    def n(self) -> int:
        return len(self.series["t"])

    def save_npz(self, path) -> None:
        np.savez_compressed(path, **self.series)


_SERIES_SHAPES = {
    "t": (), "com": (3,), "com_ref": (3,), "com_velocity": (3,), "com_velocity_ref": (3,),
    "zmp_desired": (2,), "zmp_truncated": (), "zmp_measured": (2,), "zmp_inside": (),
    "zmp_margin_m": (),
    "torso_rpy": (3,), "torso_ref_rpy": (3,), "torso_error_rad": (), "base_rpy": (3,),
    "force_desired": (3,), "moment_desired": (3,), "normal_force_measured": (),
    "solve_time_us": (), "tick_time_us": (), "kinetic_energy_J": (), "damping_power_W": (),
    "push_power_W": (), "com_potential_J": (), "push_force": (3,), "non_foot_contact": (),
}


def simulate(robot: RobotModel, scenario: Scenario, distributor: Distributor,
             duration_s: float | None = None, base_config: ControllerConfig | None = None,
             pushes: list[Push] | None = None, plant_mass_scale: float = 1.0,
             mu: float | None = None, progress: bool = False,
             stop_after_fall_s: float = 0.5, controller=None, video=None,
             video_config=None, viewer: bool = False,
             conditions: str | PlantConditions = "realistic") -> SimulationLog:
    """Run ``scenario`` with ``distributor`` on a MuJoCo plant of ``robot``.

    ``conditions`` (:mod:`qpforce.sim.conditions`): ``realistic``, the shipped model, or
    ``paper``, Sec. V-A's simulator (no joint or torque limits, the torque layer not
    clipping either, spring-damper sole corners; ``mu`` then bounds the corners' friction).

    ``video`` (a path) writes an MP4 with the Fig. 6 markers (:mod:`qpforce.sim.video`,
    ``video_config`` a :class:`~qpforce.sim.video.VideoConfig`); ``viewer=True`` mirrors the run
    in MuJoCo's interactive viewer (needs a display).

    ``controller`` replaces the :class:`BalanceController` (e.g. the TSID baseline): any
    object with ``compute(state, reference) -> torques``, ``output`` (a ControlOutput) and
    ``kin`` (a :class:`~qpforce.control.kinematics.Kinematics` updated by ``compute``).
    """
    conditions = make_conditions(conditions).with_friction(mu)
    config = scenario.controller_config(base_config or ControllerConfig())
    if not conditions.torque_limits:
        config = replace(config, clip_torques=False)
    if controller is None and hasattr(scenario, "make_controller"):
        controller = scenario.make_controller(robot, distributor, config)
    if controller is None:
        controller = BalanceController(robot, distributor, config)
    q0, v0 = scenario.initial_state(robot)
    plant = MujocoPlant(robot, mass_scale=plant_mass_scale, mu=mu,
                        scene=getattr(scenario, "edit_scene", None), conditions=conditions)
    plant.reset(q0, v0)
    all_pushes = list(scenario.pushes()) + list(pushes or [])
    plant.add_pushes(all_pushes)
    observers = []
    if video is not None or viewer:
        from .video import InteractiveViewer, VideoRecorder

        if video is not None:
            from .video import VideoConfig

            video_config = video_config or VideoConfig()
            azimuth = getattr(scenario, "camera_azimuth_deg", None)
            if azimuth is not None and \
                    video_config.camera_azimuth_deg == VideoConfig.camera_azimuth_deg:
                video_config = replace(video_config, camera_azimuth_deg=azimuth)
            observers.append(VideoRecorder(video, plant, robot, video_config))
        if viewer:
            observers.append(InteractiveViewer(plant, robot))
    try:
        log = _run(robot, scenario, distributor, duration_s, config, controller, plant,
                   all_pushes, mu, progress, stop_after_fall_s, observers)
    finally:
        for observer in observers:
            observer.close()
    if observers and video is not None:
        log.counters["video_frames"] = observers[0].frames
    return log


def _run(robot, scenario, distributor, duration_s, config, controller, plant, all_pushes, mu,
         progress, stop_after_fall_s, observers) -> SimulationLog:
    duration = scenario.default_duration_s if duration_s is None else float(duration_s)
    if not np.isfinite(duration) or duration < plant.dt:
        raise ConfigError(f"duration must be a finite number >= one time step ({plant.dt} s), "
                          f"got {duration_s!r}")
    n = int(round(duration / plant.dt))
    groups = list(robot.groups)
    s = {k: np.zeros((n, *shape)) for k, shape in _SERIES_SHAPES.items()}
    s["forces_commanded"] = np.zeros((n, len(groups), 3))
    s["site_forces_commanded"] = np.zeros((n, len(robot.site_names), 3))
    s["foot_position"] = np.zeros((n, len(groups), 3))
    s["foot_contact"] = np.zeros((n, len(groups)), dtype=bool)
    s["floating_position"] = np.full((n, len(groups), 3), np.nan)
    s["floating_reference"] = np.full((n, len(groups), 3), np.nan)
    s["floating_force"] = np.zeros((n, len(groups), 3))
    s["forces_measured"] = np.zeros((n, len(groups), 3))
    s["torques"] = np.zeros((n, robot.n_joints))
    site_ids = np.array([plant.model.site(name).id for name in robot.site_names])
    com0_z = plant.com()[2]
    plant_mu = float(plant.model.geom_friction[plant._floor, 0]) if mu is None else float(mu)
    ground = plant.conditions.ground
    if ground is not None:  # the feet's friction is the corner springs'
        plant_mu = float("inf") if ground.mu is None else float(ground.mu)
    name = getattr(controller, "name", None) or getattr(distributor, "name",
                                                          type(distributor).__name__)
    log = SimulationLog(scenario.name, name,
                        robot.spec.name, groups, list(robot.joint_names), plant.dt, all_pushes,
                        scenario_config=scenario.describe(),
                        controller_config={k: v for k, v in vars(config).items()
                                           if k != "gains"},
                        group_site_start={g: sl.start for g, sl in robot.group_slices.items()})
    kp_com = getattr(controller, "_com_kp", np.zeros(3)) if config.com_pd else np.zeros(3)
    measured_support = SupportPolygonCache(margin_m=0.0, refresh_ticks=10)
    group_masks: dict[tuple, list[np.ndarray]] = {}
    fall_tick = None
    rows = 0
    diverged = False
    wall0 = time.perf_counter()
    next_report = 0.1
    k = 0
    for k in range(n):
        t = k * plant.dt
        state = plant.state()
        ref = scenario.reference(t)
        tau = controller.compute(state, ref)
        plant.step(tau)
        if plant.diverged:  # MuJoCo reset its state: a fall at the latest; this tick unlogged
            if fall_tick is None:
                log.fell, log.fall_time_s = True, t
            diverged, rows = True, k
            break
        rows = k + 1
        for observer in observers:
            observer(t + plant.dt, controller)
        out = controller.output
        kin = controller.kin
        # ---- log -------------------------------------------------------------------
        s["t"][k] = t
        s["com"][k] = kin.com
        s["com_ref"][k] = ref.com_position
        s["com_velocity"][k] = kin.com_velocity
        s["com_velocity_ref"][k] = ref.com_velocity
        s["zmp_desired"][k] = out.zmp_desired
        s["zmp_truncated"][k] = out.zmp_truncated
        per_group, zmp_meas, fz_total, other = plant.contact_measurements()
        s["zmp_measured"][k] = zmp_meas
        s["normal_force_measured"][k] = fz_total
        key = tuple(out.active_sites.tolist())
        if key not in group_masks:
            group_masks[key] = [
                (out.active_sites >= robot.group_slices[g].start)
                & (out.active_sites < robot.group_slices[g].stop) for g in groups]
        active_pts = plant.data.site_xpos[site_ids[out.active_sites]]
        if len(active_pts) and np.all(np.isfinite(zmp_meas)):
            poly, _ = measured_support.get(key, active_pts)
            margin = -poly.signed_distance(zmp_meas)
            s["zmp_margin_m"][k] = margin
            s["zmp_inside"][k] = margin >= -1e-3  # sphere contacts sit within 1 mm of the sites
        s["torso_rpy"][k] = rpy_of(kin.torso_rotation)
        s["torso_ref_rpy"][k] = rpy_of(ref.torso_rotation)
        s["torso_error_rad"][k] = np.linalg.norm(
            orientation_error(kin.torso_rotation, ref.torso_rotation))
        s["base_rpy"][k] = rpy_of(kin.base_rotation)
        s["force_desired"][k] = out.force_desired_in_world
        s["moment_desired"][k] = out.moment_desired_about_com
        for gi, g in enumerate(groups):
            mask = group_masks[key][gi]
            s["forces_commanded"][k, gi] = out.forces_in_world[mask].sum(axis=0)
            s["forces_measured"][k, gi] = per_group[g]
        s["torques"][k] = tau
        s["site_forces_commanded"][k, out.active_sites] = out.forces_in_world
        if ref.contact_normals:
            if "site_normals" not in s:
                s["site_normals"] = np.tile([0.0, 0.0, 1.0], (n, len(robot.site_names), 1))
            for g, normal in ref.contact_normals.items():
                sl = robot.group_slices[g]
                s["site_normals"][k, sl] = np.asarray(normal) / np.linalg.norm(normal)
        site_xpos = plant.data.site_xpos
        for gi, g in enumerate(groups):
            s["foot_position"][k, gi] = site_xpos[site_ids[robot.group_slices[g]]].mean(axis=0)
            s["foot_contact"][k, gi] = state.contact_flags.get(g, False)
        used = getattr(controller, "reference", None) or ref  # SWC's swing target, if any
        for target in used.floating_points:
            gi = groups.index(target.group)
            s["floating_reference"][k, gi] = target.position
            s["floating_position"][k, gi] = s["foot_position"][k, gi]
            if getattr(controller, "floating", None) is not None:
                s["floating_force"][k, gi] = controller.floating.forces[target.group]
        s["solve_time_us"][k] = out.solve_time_s * 1e6
        s["tick_time_us"][k] = out.tick_time_s * 1e6
        s["kinetic_energy_J"][k] = plant.kinetic_energy()
        qd = state.v[6:]
        s["damping_power_W"][k] = float(qd @ (robot.damping_Nms * qd))
        s["push_power_W"][k] = plant.push_power(t)
        e = kin.com - ref.com_position
        s["com_potential_J"][k] = 0.5 * float(e @ (kp_com * e))
        s["push_force"][k] = plant.push_force(t)[1]
        s["non_foot_contact"][k] = other
        if fall_tick is None and (other or kin.com[2] < 0.5 * com0_z):
            fall_tick = k
            log.fell, log.fall_time_s = True, t
        if fall_tick is not None and (k - fall_tick) * plant.dt >= stop_after_fall_s:
            break
        if progress and (k + 1) / n >= next_report:
            elapsed = time.perf_counter() - wall0
            print(f"  {scenario.name}/{log.distributor}: t = {t + plant.dt:5.2f} / {duration:.2f} s"
                  f"  ({elapsed:5.1f} s wall)", file=sys.stderr, flush=True)
            next_report += 0.1
    log.wall_time_s = time.perf_counter() - wall0
    log.plant_mu = plant_mu
    log.conditions = plant.conditions.name
    log.series = {key: val[:rows] for key, val in s.items()}
    layer = getattr(controller, "torque_layer", None)
    log.counters = {
        "solver_failures": getattr(controller, "solver_failures", 0),
        "fallbacks": getattr(controller, "fallbacks", 0),
        "nonfinite_torques": getattr(controller, "nonfinite_torques", 0),
        "torque_saturations": layer.saturated if layer is not None else 0,
    }
    if diverged:
        log.counters["simulation_diverged"] = 1
    if hasattr(controller, "steps"):
        log.counters["steps"] = int(controller.steps)
    return log
