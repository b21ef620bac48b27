"""Logging a run to Rerun (https://rerun.io): scrub through it instead of reading log.npz.

An observer of :func:`~qpforce.sim.loop.simulate` (``simulate(..., rerun="run.rrd")``,
``qpforce run ... --rerun FILE.rrd``, or ``rerun="spawn"`` / ``--rerun-viewer`` for a live
viewer) logs on the timeline ``sim_time`` every ``every_ticks`` ticks, world frame, metres:

- ``world/robot/bodies`` (points) and ``world/robot/links`` (each body to its parent);
- ``world/com``, ``world/zmp/desired``, ``world/zmp/measured`` (on the floor);
- ``world/contact_forces``: every commanded contact force as an arrow from its point
  (``force_scale_m_per_N`` per newton, 2 mm by default), ``world/push``: an active push on
  the body it acts on;
- time series under ``metrics/``: ``com/{x,y,z}`` and ``com_ref/{x,y,z}`` [m],
  ``zmp_error_m``, ``torso_pitch_rad``, ``base_pitch_rad``, ``solve_time_us``,
  ``tick_time_us``.

Needs ``rerun-sdk`` (``pip install "qpforce[rerun]"``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..paths import check_output_path


def check_rerun_target(target, what: str = "rerun") -> None:
    """A ``ConfigError`` (``what``: the argument or option it came from) unless ``target`` is
    ``"spawn"`` or a path (str or os.PathLike) of a recording that can be written; checked
    before rerun-sdk is imported."""
    if isinstance(target, str) and target == "spawn":
        return
    check_output_path(target, what, "recording", "run.rrd",
                      alternative=", or 'spawn' for a live viewer")


def _rerun():
    try:
        import rerun
    except ImportError:
        raise ConfigError("logging to Rerun needs rerun-sdk: pip install \"qpforce[rerun]\""
                          ) from None
    return rerun


class RerunRecorder:
    """Observer writing a Rerun recording (a ``.rrd`` file, or a spawned viewer)."""

    def __init__(self, target: str | Path, plant, robot, every_ticks: int = 10,
                 force_scale_m_per_N: float = 0.002):
        check_rerun_target(target)
        rr = self.rr = _rerun()
        if every_ticks < 1:
            raise ConfigError(f"every_ticks must be >= 1, got {every_ticks}")
        self.plant, self.robot = plant, robot
        self.every_ticks = int(every_ticks)
        self.force_scale = float(force_scale_m_per_N)
        self.rec = rr.RecordingStream("qpforce")
        if str(target) == "spawn":
            from .video import display_available

            if not display_available():
                raise ConfigError("a live Rerun viewer (rerun='spawn', --rerun-viewer) needs a "
                                  "display (DISPLAY is not set); write a recording instead: "
                                  "rerun='run.rrd' (--rerun run.rrd), open it with rerun "
                                  "run.rrd")
            self.rec.spawn()
            self.path = None
        else:
            self.path = Path(target)
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.rec.save(str(self.path))
        self.site_ids = np.array([plant.model.site(n).id for n in robot.site_names])
        model = plant.model
        self._bodies = np.arange(1, model.nbody)  # not the world body
        self._parents = model.body_parentid[self._bodies]
        self.frames = 0
        self._tick = 0

    def __call__(self, time_s: float, controller) -> None:
        self._tick += 1
        if (self._tick - 1) % self.every_ticks:
            return
        rr, rec, data = self.rr, self.rec, self.plant.data
        rec.set_time("sim_time", duration=float(time_s))
        positions = data.xpos[self._bodies]
        rec.log("world/robot/bodies", rr.Points3D(positions, radii=0.02))
        links = [[data.xpos[p], data.xpos[b]] for b, p in zip(self._bodies, self._parents,
                                                               strict=True) if p > 0]
        rec.log("world/robot/links", rr.LineStrips3D(links, radii=0.008))
        out, kin = controller.output, controller.kin
        rec.log("world/com", rr.Points3D([kin.com], radii=0.03, colors=[[220, 30, 30]]))
        _, zmp_measured, _, _ = self.plant.contact_measurements()
        for name, zmp, color in (("desired", out.zmp_desired, [30, 180, 30]),
                                 ("measured", zmp_measured, [30, 30, 220])):
            if np.all(np.isfinite(zmp)):
                rec.log(f"world/zmp/{name}",
                        rr.Points3D([[zmp[0], zmp[1], 0.0]], radii=0.02, colors=[color]))
        points = data.site_xpos[self.site_ids[out.active_sites]]
        rec.log("world/contact_forces",
                rr.Arrows3D(origins=points, vectors=self.force_scale * out.forces_in_world,
                            colors=[[255, 140, 0]]))
        pushes = self.plant.push_forces(float(time_s))
        vectors = [self.force_scale * f for f in pushes.values()] or np.zeros((0, 3))
        origins = [data.xpos[body] for body in pushes] or np.zeros((0, 3))
        rec.log("world/push", rr.Arrows3D(origins=origins, vectors=vectors,
                                           colors=[[200, 0, 200]]))
        self._log_metrics(controller, zmp_measured)
        self.frames += 1

    def _log_metrics(self, controller, zmp_measured: np.ndarray) -> None:
        from ..control.attitude import rpy_of

        rr, rec, out, kin = self.rr, self.rec, controller.output, controller.kin
        reference = controller.reference
        for i, axis in enumerate("xyz"):
            rec.log(f"metrics/com/{axis}", rr.Scalars(float(kin.com[i])))
            if reference is not None:
                rec.log(f"metrics/com_ref/{axis}",
                        rr.Scalars(float(reference.com_position[i])))
        error = np.linalg.norm(zmp_measured - out.zmp_desired)
        if np.isfinite(error):
            rec.log("metrics/zmp_error_m", rr.Scalars(float(error)))
        rec.log("metrics/torso_pitch_rad", rr.Scalars(float(rpy_of(kin.torso_rotation)[1])))
        rec.log("metrics/base_pitch_rad", rr.Scalars(float(rpy_of(kin.base_rotation)[1])))
        rec.log("metrics/solve_time_us", rr.Scalars(out.solve_time_s * 1e6))
        rec.log("metrics/tick_time_us", rr.Scalars(out.tick_time_s * 1e6))

    def close(self) -> None:
        """Flush and finish the recording."""
        self.rec.flush()
        self.rec.disconnect()
