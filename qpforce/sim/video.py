"""Offscreen video and the interactive viewer, with the paper's Fig. 6 markers.

:class:`VideoRecorder` renders the MuJoCo plant offscreen (``MUJOCO_GL=egl`` or ``osmesa``;
qpforce sets ``egl`` on a Linux machine without a display when nothing is set) at ``fps``
frames per simulated second and pipes them to the ffmpeg binary of the ``imageio-ffmpeg``
package (``pip install "qpforce[video]"``). Markers drawn on every frame, like Fig. 6:
the CoM (red sphere) and its ground projection, the desired ZMP (green) and the measured
ZMP (blue) on the floor, and each commanded contact force as an arrow from its contact
point (``force_scale_m_per_N``; 2 mm per N by default).

:class:`InteractiveViewer` shows the same scene in MuJoCo's passive viewer where a display
exists, synchronised with the simulation (slowed to real time).
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from ..checks import is_integer, is_real
from ..control.settings import known_fields
from ..errors import ConfigError, QPForceError
from ..paths import check_output_path
from .plant import CONTROL_TICK_S

VIDEO_SUFFIXES = (".mp4", ".m4v", ".mkv", ".mov")
"""The file types of a video (its suffix, any case): containers ffmpeg writes H.264 into."""

MAX_FPS = round(1.0 / CONTROL_TICK_S)
"""The highest frame rate [1/s of simulated time]: a frame is rendered after a control tick
at most, so a higher rate would label the ticks' frames as shorter than they are."""

MAX_SIDE_PX = 8192
"""The widest and tallest frame [px]: MuJoCo renders offscreen into a framebuffer of the
frame's size, which OpenGL drivers refuse beyond some size (Mesa's EGL between 8192 and
20000 px), and a failed one read as a missing library."""

FFMPEG_MESSAGE_LINES = 6
"""How many of ffmpeg's last lines of error output a :class:`VideoError` quotes (the cause
comes a few lines before the end: "Conversion failed!", "Nothing was written ...")."""


class VideoError(QPForceError, RuntimeError):
    """Offscreen rendering or video encoding is not available on this machine."""


@known_fields
@dataclass(frozen=True)
class VideoConfig:
    """Video settings: size [px], frame rate [1/s of simulated time], camera and markers."""

    width: int = 640
    height: int = 480
    fps: int = 30
    camera_distance_m: float | None = None  # None: 4 x the CoM height (3.2 m for Model I)
    camera_azimuth_deg: float = 135.0
    camera_elevation_deg: float = -15.0
    markers: bool = True
    force_scale_m_per_N: float = 0.002

    def __post_init__(self) -> None:
        for name in ("width", "height", "fps"):
            value = getattr(self, name)
            if not is_integer(value) or value <= 0:
                raise VideoError(f"VideoConfig.{name} must be a positive integer, got {value!r}")
        for name in ("width", "height"):
            if getattr(self, name) > MAX_SIDE_PX:
                raise VideoError(f"VideoConfig.{name} must be at most {MAX_SIDE_PX} px (the "
                                 f"offscreen framebuffer MuJoCo renders a frame into), got "
                                 f"{getattr(self, name)}; give a smaller frame, e.g. "
                                 f"1920 x 1080")
        if self.fps > MAX_FPS:
            raise VideoError(f"VideoConfig.fps must be at most {MAX_FPS} (one frame per "
                             f"{CONTROL_TICK_S * 1e3:g} ms control tick), got {self.fps}: the "
                             f"video would play faster than the run; give fps <= {MAX_FPS}")
        if self.width % 2 or self.height % 2:
            raise VideoError(f"video width and height must be even (H.264), got "
                             f"{self.width} x {self.height}")
        checks = (("camera_distance_m", self.camera_distance_m is None
                   or (_finite(self.camera_distance_m) and self.camera_distance_m > 0),
                   "a finite distance > 0 [m] or None (4 x the CoM height)"),
                  ("camera_azimuth_deg", _finite(self.camera_azimuth_deg), "a finite angle [deg]"),
                  ("camera_elevation_deg", _finite(self.camera_elevation_deg),
                   "a finite angle [deg]"),
                  ("markers", isinstance(self.markers, (bool, np.bool_)), "True or False"),
                  ("force_scale_m_per_N", _finite(self.force_scale_m_per_N)
                   and self.force_scale_m_per_N >= 0, "a finite number >= 0 [m/N]"))
        for name, ok, kind in checks:
            if not ok:
                raise ConfigError(f"VideoConfig.{name} must be {kind}, got "
                                  f"{getattr(self, name)!r}")


def _finite(value) -> bool:
    """A finite real number (not a bool)."""
    return is_real(value) and bool(np.isfinite(value))


def check_video_path(path, what: str = "video") -> None:
    """A ``ConfigError`` (``what``: the argument or option it came from) unless ``path`` is a
    path (str or os.PathLike) of a :data:`VIDEO_SUFFIXES` file that can be written."""
    check_output_path(path, what, "video", "run.mp4")
    if Path(path).suffix.lower() not in VIDEO_SUFFIXES:
        raise ConfigError(f"{what}: a video is written as H.264 in one of "
                          f"{', '.join(VIDEO_SUFFIXES)} (its file's suffix), got "
                          f"{str(path)!r}; give e.g. 'run.mp4'")


def _ffmpeg_executable() -> str:
    try:
        import imageio_ffmpeg
    except ImportError:
        exe = shutil.which("ffmpeg")
        if exe:
            return exe
        raise VideoError(
            "writing a video needs ffmpeg: pip install \"qpforce[video]\" (the imageio-ffmpeg "
            "package ships the binary), or install ffmpeg on the PATH") from None
    return imageio_ffmpeg.get_ffmpeg_exe()


def make_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """An offscreen renderer; a :class:`VideoError` naming the system packages otherwise."""
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    try:
        return mujoco.Renderer(model, height, width)
    except Exception as exc:  # mujoco raises FatalError, RuntimeError or AttributeError here
        backend = os.environ.get("MUJOCO_GL", "(unset)")
        if "framebuffer is not complete" in str(exc):  # rendering works, not at this size
            raise VideoError(f"offscreen rendering with MUJOCO_GL={backend} cannot make a "
                             f"framebuffer of {width} x {height} px: {exc}; give a smaller "
                             f"frame, e.g. 1920 x 1080") from exc
        raise VideoError(
            f"offscreen rendering failed with MUJOCO_GL={backend}: {exc}. On a machine "
            f"without a display set MUJOCO_GL=egl (needs Debian's libegl1, e.g. apt-get "
            f"install libegl1 libgl1-mesa-dri) or MUJOCO_GL=osmesa (needs libosmesa6) before "
            f"Python starts") from exc


def _add_geom(scene: mujoco.MjvScene, kind: int, size, pos, rgba, mat=None) -> None:
    if scene.ngeom >= scene.maxgeom:
        return
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(geom, kind, np.asarray(size, float), np.asarray(pos, float),
                        np.eye(3).ravel() if mat is None else mat, np.asarray(rgba, np.float32))
    scene.ngeom += 1


def _add_arrow(scene: mujoco.MjvScene, start, end, width: float, rgba) -> None:
    if scene.ngeom >= scene.maxgeom or np.linalg.norm(np.subtract(end, start)) < 1e-4:
        return
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3),
                        np.eye(3).ravel(), np.asarray(rgba, np.float32))
    mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, width,
                         np.asarray(start, float), np.asarray(end, float))
    scene.ngeom += 1


def add_markers(scene: mujoco.MjvScene, com: np.ndarray, zmp_desired: np.ndarray,
                zmp_measured: np.ndarray, points: np.ndarray, forces: np.ndarray,
                force_scale_m_per_N: float) -> None:
    """Fig. 6 markers into a MuJoCo scene (world frame, m; forces N on the robot)."""
    sphere, cylinder = mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_CYLINDER
    _add_geom(scene, sphere, (0.03, 0, 0), com, (0.9, 0.1, 0.1, 1.0))
    _add_geom(scene, cylinder, (0.02, 0.002, 0), (com[0], com[1], 0.002), (0.9, 0.1, 0.1, 0.8))
    for zmp, rgba in ((zmp_desired, (0.1, 0.8, 0.2, 0.9)), (zmp_measured, (0.1, 0.3, 0.9, 0.9))):
        if np.all(np.isfinite(zmp)):
            _add_geom(scene, cylinder, (0.025, 0.003, 0), (zmp[0], zmp[1], 0.004), rgba)
    for p, f in zip(points, forces, strict=True):
        _add_arrow(scene, p, p + force_scale_m_per_N * f, 0.008, (1.0, 0.6, 0.0, 0.9))


class _Observer:
    """Reads what a frame shows from the plant and the controller's last output."""

    def __init__(self, plant, robot):
        self.plant = plant
        self.site_ids = np.array([plant.model.site(n).id for n in robot.site_names])

    def marker_data(self, controller):
        out = controller.output
        _, zmp_measured, _, _ = self.plant.contact_measurements()
        points = self.plant.data.site_xpos[self.site_ids[out.active_sites]]
        return self.plant.com(), out.zmp_desired, zmp_measured, points, out.forces_in_world


class VideoRecorder(_Observer):
    """Observer of :func:`~qpforce.sim.loop.simulate` that writes an MP4 (H.264)."""

    def __init__(self, path: str | Path, plant, robot, config: VideoConfig | None = None):
        check_video_path(path)
        super().__init__(plant, robot)
        self.config = config or VideoConfig()
        if self.config.fps * plant.dt > 1.0 + 1e-9:
            raise VideoError(f"VideoConfig.fps = {self.config.fps} is above this plant's "
                             f"control rate ({1.0 / plant.dt:g} Hz): give fps <= "
                             f"{int(1.0 / plant.dt + 1e-9)}")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        c = self.config
        self.renderer = make_renderer(plant.model, c.width, c.height)
        self.camera = mujoco.MjvCamera()
        if c.camera_distance_m is not None:
            self.camera.distance = c.camera_distance_m
        else:
            self.camera.distance = 4.0 * float(plant.com()[2])
        self.camera.azimuth = c.camera_azimuth_deg
        self.camera.elevation = c.camera_elevation_deg
        self.frames = 0
        self._next_time = 0.0
        self._stderr: str | None = None  # ffmpeg's error output, read once it has stopped
        self._failed = False
        cmd = [_ffmpeg_executable(), "-loglevel", "error", "-y", "-f", "rawvideo",
               "-pix_fmt", "rgb24", "-s", f"{c.width}x{c.height}", "-r", str(c.fps), "-i", "-",
               "-an", "-vcodec", "libx264", "-pix_fmt", "yuv420p", "-preset", "veryfast",
               str(self.path)]
        self._proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)

    def __call__(self, time_s: float, controller) -> None:
        if time_s + 1e-9 < self._next_time:
            return
        self._next_time += 1.0 / self.config.fps
        com, zd, zm, points, forces = self.marker_data(controller)
        self.camera.lookat[:] = (com[0], com[1], 0.85 * com[2])
        self.renderer.update_scene(self.plant.data, self.camera)
        if self.config.markers:
            add_markers(self.renderer.scene, com, zd, zm, points, forces,
                        self.config.force_scale_m_per_N)
        frame = self.renderer.render()
        try:
            self._proc.stdin.write(np.ascontiguousarray(frame).tobytes())
        except BrokenPipeError:
            self._failed = True
            raise self._ffmpeg_error("stopped writing") from None
        self.frames += 1

    def _ffmpeg_error(self, what: str) -> VideoError:
        """A :class:`VideoError` quoting the last lines ffmpeg wrote to its error output (read
        once: ffmpeg has stopped); the empty file it leaves is removed."""
        if self._stderr is None:
            self._stderr = self._proc.stderr.read().decode(errors="replace")
        status = self._proc.wait(timeout=60)
        lines = [re.sub(r" @ 0x[0-9a-f]+", "", line.strip())  # not its objects' addresses
                 for line in self._stderr.splitlines() if line.strip()]
        said = "; ".join(lines[-FFMPEG_MESSAGE_LINES:]) or "no message"
        if self.path.is_file() and self.path.stat().st_size == 0:
            self.path.unlink()
        return VideoError(f"ffmpeg {what} {self.path} (exit status {status}): {said}")

    def close(self) -> None:
        """Finish the file (idempotent); a :class:`VideoError` with ffmpeg's message if it
        failed (once: not again after the frame that found it stopped)."""
        try:
            if self._proc.stdin and not self._proc.stdin.closed:
                with contextlib.suppress(BrokenPipeError):  # ffmpeg stopped: see its status
                    self._proc.stdin.close()
                if self._proc.wait(timeout=60) != 0 and not self._failed:
                    self._failed = True
                    raise self._ffmpeg_error("failed writing")
        finally:
            self.renderer.close()


def display_available() -> bool:
    """Whether a window can be opened: always off POSIX, else when DISPLAY or
    WAYLAND_DISPLAY is set."""
    return os.name != "posix" or bool(os.environ.get("DISPLAY")
                                      or os.environ.get("WAYLAND_DISPLAY"))


class InteractiveViewer(_Observer):
    """Observer that mirrors the simulation in MuJoCo's passive viewer, in real time."""

    def __init__(self, plant, robot, force_scale_m_per_N: float = VideoConfig.force_scale_m_per_N):
        super().__init__(plant, robot)
        if not display_available():
            raise VideoError("--viewer needs a display (DISPLAY is not set); use --video "
                             "FILE.mp4 to render offscreen instead")
        import mujoco.viewer

        self.force_scale = force_scale_m_per_N
        self.handle = mujoco.viewer.launch_passive(plant.model, plant.data)
        self._wall0 = time.perf_counter()

    def __call__(self, time_s: float, controller) -> None:
        if not self.handle.is_running():
            return
        if int(round(time_s / self.plant.dt)) % 16:  # ~60 Hz
            return
        with self.handle.lock():
            self.handle.user_scn.ngeom = 0
            add_markers(self.handle.user_scn, *self.marker_data(controller),
                        self.force_scale)
        self.handle.sync()
        lag = time_s - (time.perf_counter() - self._wall0)
        if lag > 0:
            time.sleep(lag)

    def close(self) -> None:
        self.handle.close()
