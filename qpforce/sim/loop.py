"""Closed loop: scenario references -> controller -> MuJoCo plant, at the plant's 1 kHz.

:func:`simulate` sets up the plant and the controller and runs a small loop; a
:class:`Recorder` writes every tick into preallocated arrays, a :class:`FallDetector` ends
the run after a fall, and observers (video, viewer) see every tick. The result is a
:class:`SimulationLog` of time series (CoM and reference, ZMP desired and measured, attitudes,
contact forces commanded and measured, torques, timings, energy terms) that metrics, figures
and tests read; every array is listed in docs/logs.md.
"""

from __future__ import annotations

import json
import math
import os
import time
import warnings
import zipfile
import zlib
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path

import numpy as np

from ..checks import expect_type, is_integer, is_real
from ..control.attitude import fitted_rotations, rotation_angles, rpy_of_rotations
from ..control.balance import BalanceReference, ControllerConfig, check_latency_s
from ..control.gaf import GRAVITY_MPS2
from ..control.gains import gains_for
from ..control.interface import Controller
from ..control.kinematics import Kinematics
from ..control.placement import CapturePointPlacement
from ..control.state import RobotState
from ..errors import ConfigError, UnknownKeyError
from ..jsonvalues import jsonable
from ..paths import check_output_path
from ..robots.spec import RobotModel
from ..scenarios.base import Scenario, refuse_aliased_frequencies
from ..solvers.interface import Distributor, require_distributor
from ..solvers.support import SupportPolygonCache
from .conditions import PlantConditions, make_conditions
from .faults import FaultInjector, Faults
from .kernels import com_beyond_support_m, tick_row_into
from .plant import TICK_TOLERANCE, MujocoPlant, Push, refuse_floor_changes
from .progress import progress_bar
from .variations import PlantVariation, check_model_scale

FALL_CAUSES = ("low-com", "non-foot-contact", "tipped", "tipping-at-end", "falling-at-end",
               "diverged")
"""What made a run a fall (:attr:`SimulationLog.fall_cause`): the CoM below half its initial
height; a body other than a foot on the floor; the CoM's ground projection beyond the support
by more than :data:`TIP_MARGIN_M` (scenarios that do not step); the run ending with the
capture point that far beyond it (the same scenarios); a stepping scenario's run ending with
the pelvis tilted beyond :data:`END_TILT_RAD` and the CoM descending faster than
:data:`END_DESCENT_MPS`; MuJoCo's state diverging."""

END_TILT_RAD = 0.8
"""A stepping scenario's run that ends with the pelvis's vertical axis this far from the
world's [rad] (46 deg) while the CoM descends faster than :data:`END_DESCENT_MPS` is a fall
under way (``falling-at-end``): walks are judged by the CoM height and the contacts, which a
fall reaches a few tenths of a second after the pelvis tips over (a run cut at that moment
was counted as upright)."""

END_DESCENT_MPS = 0.3
"""The CoM's downward speed [m/s] that, with :data:`END_TILT_RAD`, makes the end of a
stepping scenario's run a fall under way (a walk's CoM bobs at about 0.1 m/s)."""

TIP_MARGIN_M = 0.05
"""How far beyond the support the CoM's ground projection may go before a scenario that does
not step (:attr:`~qpforce.scenarios.base.Scenario.steps` False) has fallen [m]. Beyond the
support's edge the centre of pressure cannot follow the CoM and gravity's moment about the
edge grows with the distance: the robot rotates over its toes or a sole's side. After the
largest pushes the standing controllers survive the CoM stays inside the support (docs/logs.md,
"Falls"); the margin leaves room for soles that reach beyond their contact sites."""

TIP_CHECK_TICKS = 10
"""How often the loop checks :data:`TIP_MARGIN_M` [ticks]: a robot tipping over an edge takes
hundreds of milliseconds, and the check costs about 2 us of a tick's 150-300 (1.5 % of the
squat's loop when made every tick)."""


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
    fall_cause: str | None = None
    """Why the run counts as a fall (:data:`FALL_CAUSES`); None without a fall."""
    wall_time_s: float = 0.0
    counters: dict[str, int] = field(default_factory=dict)
    scenario_config: dict = field(default_factory=dict)
    controller_config: dict = field(default_factory=dict)
    plant_mu: float = 1.0
    conditions: str = "realistic"
    group_site_start: dict[str, int] = field(default_factory=dict)
    faults: dict | None = None
    plant_variation: dict | None = None

    def __getitem__(self, key: str) -> np.ndarray:
        try:
            return self.series[key]
        except (KeyError, TypeError):
            raise UnknownKeyError(f"the log has no array {key!r}; its arrays: "
                                  f"{', '.join(self.series)} (docs/logs.md)") from None

    @property
    def n(self) -> int:
        return len(self.series["t"])

    def metadata(self) -> dict:
        """Every field but ``series`` as JSON values: pushes as dicts, tuples as lists,
        numpy values as Python's, non-finite floats as None (``plant_mu`` None: no friction
        bound; :meth:`load` restores it as inf); what :meth:`load` restores."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "series"}
        out["pushes"] = [p.as_dict() for p in self.pushes]
        return jsonable(out)

    def save_npz(self, path) -> None:
        """The series as arrays of ``path`` (``np.load`` reads them) and the other fields as
        one JSON string, ``log_json`` (:meth:`load` reads both)."""
        np.savez_compressed(path, **self.series, **{LOG_JSON: np.array(self._metadata_json())})

    def _metadata_json(self, **extra) -> str:
        """:meth:`metadata` (and ``extra`` entries) as strict JSON."""
        return json.dumps({**self.metadata(), **extra}, allow_nan=False)

    @classmethod
    def load(cls, path) -> SimulationLog:
        """The log a run wrote: a ``log.npz`` (:meth:`save_npz`), the directory of a streamed
        log (``simulate(log_dir=...)``, ``qpforce run --stream-log``'s ``series/``: its
        ``.npy`` files' first ``rows`` rows, memory-mapped read-only: copy an array to edit
        it, and do not stream another run into that directory while it is loaded), or a
        ``qpforce run --out`` directory holding either. The metrics of the loaded log are the
        run's (:func:`~qpforce.analysis.metrics.compute_metrics`)."""
        if not isinstance(path, (str, os.PathLike)):
            raise ConfigError(f"SimulationLog.load takes a path (str or Path) of a log.npz or "
                              f"a streamed log's directory, got {path!r}")
        path = Path(path)
        if path.is_dir() and not (path / ROWS_FILE).is_file():  # a run's --out directory
            for inner in (path / "log.npz", path / "series"):
                if inner.exists():
                    return cls.load(inner)
            if not any(path.glob("*.npy")):
                raise ConfigError(f"no log in {str(path)!r}: expected {path}/log.npz (qpforce "
                                  f"run --out), {path}/series/ (--stream-log) or the .npy "
                                  f"files, {ROWS_FILE} and {LOG_META_FILE} of "
                                  f"simulate(log_dir=...)")
        if path.is_file() and path.suffix == ".npy":
            raise ConfigError(f"{str(path)!r} is one series of a streamed log: load its "
                              f"directory, {str(path.parent)!r}")
        if path.is_dir():
            series, meta = _read_streamed(path)
        elif path.is_file():
            series, meta = _read_npz(path)
        else:
            raise ConfigError(f"no log at {str(path)!r}: give a log.npz or a streamed log's "
                              f"directory (qpforce run --out DIR writes DIR/log.npz)")
        problem = _metadata_problem(meta)
        if problem is not None:
            raise ConfigError(f"the metadata of the log at {str(path)!r} is not a "
                              f"SimulationLog's: {problem}")
        known = {f.name for f in fields(cls)}
        try:
            meta["pushes"] = [Push.from_dict(p) for p in meta.get("pushes", [])]
            if meta.get("plant_mu", 1.0) is None:
                meta["plant_mu"] = math.inf
            log = cls(**{k: v for k, v in meta.items() if k in known}, series=series)
        except (TypeError, KeyError, AttributeError, ConfigError) as error:
            raise ConfigError(f"the metadata of the log at {str(path)!r} is not a "
                              f"SimulationLog's ({type(error).__name__}: {error})") from None
        problem = _series_problem(log)
        if problem is not None:
            raise ConfigError(f"the log at {str(path)!r} is not a run's as qpforce writes it: "
                              f"{problem}; its arrays still load with np.load")
        return log


LOG_JSON = "log_json"
"""The array of a ``log.npz`` that holds the log's other fields as JSON."""
LOG_META_FILE = "log.json"
"""The file beside a streamed log's ``.npy`` files that holds them."""
ROWS_FILE = "rows.json"
"""The file beside a streamed log's ``.npy`` files that gives how many rows hold the run."""

UNREADABLE = (OSError, ValueError, TypeError, KeyError, EOFError, zipfile.BadZipFile,
              zlib.error)
"""What reading a damaged ``.npz``, ``.npy`` or JSON file raises (``zlib.error``: a
compressed member whose bytes were changed, which no check of the zip archive sees)."""


def _metadata_problem(meta) -> str | None:
    """What in a log's metadata (:meth:`SimulationLog.metadata`, read back from JSON) is not
    of its field's kind, as a clause for an error message; None if nothing (a field that is
    missing is the constructor's to name, an unknown one is ignored)."""
    def real(value) -> bool:
        return is_real(value) and math.isfinite(value)

    def names(value) -> bool:
        return isinstance(value, list) and all(isinstance(v, str) for v in value)

    def counts(value) -> bool:
        return isinstance(value, dict) and all(is_integer(v) for v in value.values())

    kinds = {
        "scenario": (lambda v: isinstance(v, str), "a name (a string)"),
        "distributor": (lambda v: isinstance(v, str), "a name (a string)"),
        "robot": (lambda v: isinstance(v, str), "a name (a string)"),
        "conditions": (lambda v: isinstance(v, str), "a name (a string)"),
        "groups": (names, "a list of contact group names"),
        "joint_names": (names, "a list of joint names"),
        "dt_s": (lambda v: real(v) and v > 0, "the control tick, a finite number > 0 [s]"),
        "pushes": (lambda v: isinstance(v, list) and all(isinstance(p, dict) for p in v),
                   "a list of pushes as Push.as_dict() writes them"),
        "fell": (lambda v: isinstance(v, bool), "true or false"),
        "fall_time_s": (lambda v: v is None or (real(v) and v >= 0),
                        "null or a time >= 0 [s]"),
        "fall_cause": (lambda v: v is None or v in FALL_CAUSES,
                       f"null or one of {', '.join(FALL_CAUSES)}"),
        "wall_time_s": (lambda v: real(v) and v >= 0, "a time >= 0 [s]"),
        "counters": (counts, "an object of integer counts"),
        "group_site_start": (counts, "an object of site indices"),
        "scenario_config": (lambda v: isinstance(v, dict), "an object"),
        "controller_config": (lambda v: isinstance(v, dict), "an object"),
        "plant_mu": (lambda v: v is None or (is_real(v) and v > 0),
                     "null (no friction bound) or a number > 0"),
        "faults": (lambda v: v is None or isinstance(v, dict), "null or an object"),
        "plant_variation": (lambda v: v is None or isinstance(v, dict), "null or an object"),
    }
    if not isinstance(meta, dict):
        return f"it must be a JSON object of the log's fields, got {meta!r:.60}"
    for name, (ok, kind) in kinds.items():
        if name in meta and not ok(meta[name]):
            return f"{name} must be {kind}, got {meta[name]!r:.60}"
    return None


OPTIONAL_SERIES = ("kinematics_time_us", "loop_time_us", "site_normals", "foot_rpy")
"""The series a log may lack (the metrics then leave them out): the timings a controller
need not report, the normals a scenario with vertical ones does not write, the groups'
attitudes a log written before they were recorded lacks."""


def _series_problem(log: SimulationLog) -> str | None:
    """What in a loaded log's series is not as a run writes them (docs/logs.md): a series
    missing, not numeric, of another length than ``t``, or of another shape than its per-tick
    one for the log's groups and joints; as a clause for an error message, None if nothing."""
    series = log.series
    missing = [name for name in _SERIES_ORDER
               if name not in series and name not in OPTIONAL_SERIES]
    if missing:
        return (f"it lacks the series {', '.join(missing[:6])}"
                f"{' ...' if len(missing) > 6 else ''} (every run writes them)")
    g, j = len(log.groups), len(log.joint_names)
    sites = series["site_forces_commanded"].shape[1:2]
    shapes = {**_SERIES_SHAPES, "foot_contact": (g,), "torques": (j,),
              "site_forces_commanded": (*sites, 3), "site_normals": (*sites, 3),
              **dict.fromkeys(("forces_commanded", "forces_measured", "foot_position",
                               "foot_rpy", "floating_position", "floating_reference",
                               "floating_force"),
                              (g, 3))}
    n = series["t"].shape[0] if series["t"].ndim else None
    for name, values in series.items():
        if not (np.issubdtype(values.dtype, np.number) or values.dtype == bool):
            return f"the series {name} holds {values.dtype} values, not numbers"
        expected = (n, *shapes[name]) if name in shapes else None
        if n is None or values.ndim == 0 or values.shape[0] != n or \
                (expected is not None and values.shape != expected):
            per_tick = "" if expected is None else \
                f" ({' x '.join(map(str, expected[1:])) or 'one value'} a tick)"
            return (f"the series {name} has shape {values.shape}, a run writes "
                    f"{n if n is not None else 'n'} rows, one a tick of t{per_tick}"
                    f" for its {g} groups and {j} joints")
    return None


def _read_npz(path: Path) -> tuple[dict[str, np.ndarray], dict]:
    """(series, metadata) of a ``log.npz``."""
    if not zipfile.is_zipfile(path):
        raise ConfigError(f"{str(path)!r} is not a log.npz written by SimulationLog.save_npz: "
                          f"not a zip archive of arrays")
    try:
        with np.load(path, allow_pickle=False) as data:
            series = {k: data[k] for k in data.files if k != LOG_JSON}
            meta = json.loads(str(data[LOG_JSON])) if LOG_JSON in data.files else None
    except (*UNREADABLE, AttributeError) as error:
        raise ConfigError(f"{str(path)!r} is not a log.npz written by SimulationLog.save_npz "
                          f"({type(error).__name__}: {error})") from None
    if meta is None:
        raise ConfigError(f"{str(path)!r} has no {LOG_JSON!r} (the log's metadata): it was "
                          f"written without it (an older qpforce, or np.savez); its arrays "
                          f"load with np.load, and a run writes a loadable log.npz again")
    return series, meta


def _read_streamed(path: Path) -> tuple[dict[str, np.ndarray], dict]:
    """(series, metadata) of a streamed log's directory."""
    rows_file, meta_file = path / ROWS_FILE, path / LOG_META_FILE
    if not rows_file.is_file() or not meta_file.is_file():
        raise ConfigError(f"{str(path)!r} is not a streamed log: it needs {ROWS_FILE} and "
                          f"{LOG_META_FILE} beside the .npy files (simulate(log_dir=...) "
                          f"writes them at the end of the run; a run that stopped early has "
                          f"only the .npy files)")
    try:
        rows = json.loads(rows_file.read_text())["rows"]
        if not is_integer(rows):
            raise ValueError(f"rows must be an integer count of ticks, got {rows!r}")
        meta = json.loads(meta_file.read_text())
        if not isinstance(meta, dict):
            raise ValueError(f"{LOG_META_FILE} must hold a JSON object of the log's fields, "
                             f"got {meta!r:.60}")
        names = meta.get("series_names") or sorted(f.stem for f in path.glob("*.npy"))
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise ValueError(f"series_names must be a list of the series' names, got "
                             f"{names!r:.60}")
        series = {name: np.load(path / f"{name}.npy", mmap_mode="r", allow_pickle=False)[:rows]
                  for name in names}
    except UNREADABLE as error:
        raise ConfigError(f"the streamed log in {str(path)!r} cannot be read "
                          f"({type(error).__name__}: {error}); {ROWS_FILE}, {LOG_META_FILE} "
                          f"and the .npy files are as a run wrote them only if the run "
                          f"completed") from None
    short = sorted(name for name, values in series.items() if len(values) != rows)
    if rows < 0 or short:
        what = "it cannot be negative" if rows < 0 else \
            f"the series {', '.join(short[:4])} hold fewer"
        raise ConfigError(f"the streamed log in {str(path)!r} says {rows} rows in {ROWS_FILE}, "
                          f"but {what}; the files are not one run's as it wrote them")
    return series, meta


_SERIES_SHAPES = {
    "t": (), "com": (3,), "com_ref": (3,), "com_velocity": (3,), "com_velocity_ref": (3,),
    "zmp_desired": (2,), "zmp_truncated": (), "zmp_measured": (2,), "zmp_inside": (),
    "zmp_margin_m": (),
    "torso_rpy": (3,), "torso_ref_rpy": (3,), "torso_error_rad": (), "base_rpy": (3,),
    "force_desired": (3,), "moment_desired": (3,), "normal_force_measured": (),
    "solve_time_us": (), "tick_time_us": (), "kinematics_time_us": (), "loop_time_us": (),
    "kinetic_energy_J": (),
    "damping_power_W": (), "push_power_W": (), "com_potential_J": (), "push_force": (3,),
    "non_foot_contact": (),
}
_SERIES_ORDER = (*_SERIES_SHAPES, "forces_commanded", "site_forces_commanded", "foot_position",
                 "foot_rpy", "foot_contact", "floating_position", "floating_reference",
                 "floating_force", "forces_measured", "torques")


def simulate(robot: RobotModel, scenario: Scenario, distributor: Distributor | None,
             duration_s: float | None = None, *, base_config: ControllerConfig | None = None,
             pushes: list[Push] | None = None, plant_mass_scale: float = 1.0,
             mu: float | None = None, progress: bool = False,
             stop_after_fall_s: float = 0.5, controller: Controller | None = None,
             video=None, video_config=None, viewer: bool = False, rerun=None,
             conditions: str | PlantConditions = "realistic",
             faults: Faults | None = None,
             variation: PlantVariation | None = None,
             log_dir=None) -> SimulationLog:
    """Run ``scenario`` with ``distributor`` on a MuJoCo plant of ``robot``.

    ``conditions`` (:mod:`qpforce.sim.conditions`): ``realistic``, the shipped model;
    ``paper``, Sec. V-A's simulator (no joint or torque limits, the torque layer not
    clipping either, spring-damper sole corners; ``mu`` then bounds the corners' friction);
    or the shipped model with its torque limits, joint ranges or both lifted
    (``ideal-motors``, ``no-joint-limits``, ``unlimited``).
    ``pushes`` are added to the scenario's own; ``plant_mass_scale`` scales the plant only.
    ``mu``: the floor's friction coefficient, and the controller's too unless ``base_config``
    is given (as ``--mu``); a ``base_config`` with another ``mu`` is warned of.

    ``video`` (a path) writes an MP4 with the Fig. 6 markers (:mod:`qpforce.sim.video`,
    ``video_config`` a :class:`~qpforce.sim.video.VideoConfig`); ``viewer=True`` mirrors the run
    in MuJoCo's interactive viewer (needs a display). ``rerun`` (a ``.rrd`` path, or
    ``"spawn"`` for a live viewer) logs the run to Rerun (:mod:`qpforce.sim.rerun_log`).

    ``faults`` (:class:`~qpforce.sim.faults.Faults`): latency, sensor and torque noise, an
    actuator lag and contact-flag faults between the plant and the controller; the log then
    holds the plant's true state, recorded with a kinematics of its own.

    ``variation`` (:class:`~qpforce.sim.variations.PlantVariation`): model errors (a CoM
    offset, inertia) and ground (a slope, a step, a friction patch, soft ground) of the plant
    only; on a slope the scenario's initial pose is rotated with the floor.

    ``log_dir``: stream the log's series to ``.npy`` files in this directory as the run goes
    (the memory of a long run stays flat); the log's arrays are then memory-mapped from it.

    ``controller`` replaces the scenario's controller (e.g. the TSID baseline; then
    ``distributor`` may be None): any :class:`~qpforce.control.interface.Controller`; its
    torques are checked every tick (their number; a non-finite tick applies zeros and is
    counted in ``nonfinite_torques``).

    The run stops ``stop_after_fall_s`` after a fall; ``log.fell``, ``fall_time_s`` and
    ``fall_cause`` say when and why (:data:`FALL_CAUSES`, docs/logs.md "Falls").
    """
    _check_arguments(robot, scenario, distributor, controller, pushes, plant_mass_scale,
                     stop_after_fall_s, faults, variation, base_config, mu, log_dir)
    _check_run_options(duration_s, progress, viewer, video, video_config, rerun)
    plant_mass_scale, stop_after_fall_s = float(plant_mass_scale), float(stop_after_fall_s)
    mu = None if mu is None else float(mu)  # numpy's numbers as Python's (the metadata's JSON)
    conditions = make_conditions(conditions).with_friction(mu)
    refuse_floor_changes(conditions, variation)  # before the variation's warnings
    if not conditions.torque_limits and getattr(distributor, "needs_torque_map", False):
        raise ConfigError(f"under {conditions.name} conditions the motors have no torque "
                          f"limits, but the distributor {distributor.name!r} bounds the forces "
                          f"by the model's (torque_limits=true): drop the option or use "
                          f"conditions with torque limits (realistic, no-joint-limits)")
    scenario.use_conditions(conditions)
    config = scenario.controller_config(_friction_config(base_config, mu, robot))
    if not conditions.torque_limits:
        config = replace(config, clip_torques=False)
    if conditions.ground is not None and conditions.ground.mu is None:  # corners never slip
        config = replace(config, yaw_torsion_fraction=math.inf)
    controller_was_given = controller is not None
    if controller is None:
        controller = scenario.make_controller(robot, distributor, config)
    q0, v0 = _checked_initial_state(scenario, robot)
    if variation is not None:
        q0 = variation.initial_state(robot, q0)
        away = variation.features_away_from_feet(robot, q0) \
            if not getattr(scenario, "steps", True) else []
        where = {"step_height_m": f"the step at x = {variation.step_x_m:g} m",
                 "friction_patch_mu": "the friction patch over x = {:g}..{:g} m".format(
                     *variation.friction_patch_x_m)}
        for name in away:
            warnings.warn(f"{name} changes nothing in this run: the scenario "
                          f"{scenario.name!r} does not step, and its feet start off "
                          f"{where[name]}; move it under the feet or run a walk",
                          stacklevel=2)
    plant = MujocoPlant(robot, mass_scale=plant_mass_scale, mu=mu,
                        scene=scenario.scene_editor(), conditions=conditions,
                        variation=variation)
    plant.reset(q0, v0)
    all_pushes = [p.on_body(robot.spec.base_body)
                  for p in list(scenario.pushes()) + list(pushes or [])]
    plant.add_pushes(all_pushes)
    try:
        duration = scenario.default_duration_s if duration_s is None else float(duration_s)
    except (TypeError, ValueError):
        duration = math.nan
    if not np.isfinite(duration) or duration < plant.dt:
        raise ConfigError(f"duration must be a finite number >= one time step ({plant.dt} s), "
                          f"got {duration_s!r}")
    check_latency_s(config.latency_s, "ControllerConfig.latency_s", duration)
    _warn_about_partial_tick(duration, plant.dt)
    _check_push_ticks(all_pushes, plant.dt, robot.mass_kg * GRAVITY_MPS2)
    _check_log_size(robot, duration, plant.dt, log_dir)
    refuse_aliased_frequencies(getattr(scenario, "config", None), plant.dt)
    # the caller's pushes only: a scenario's own sequence may run past a short run on purpose
    late = [p for p in pushes or () if p.start_s >= duration]
    if late:
        warnings.warn(f"{len(late)} push(es) start at or after the run's end ({duration:g} s), "
                      f"at {', '.join(f'{p.start_s:g}' for p in late)} s: not applied; give "
                      f"a longer duration", stacklevel=2)
    observers = _observers(scenario, plant, robot, video, video_config, viewer)
    if rerun is not None:
        from .rerun_log import RerunRecorder

        observers.append(RerunRecorder(rerun, plant, robot))
    log = _new_log(scenario, controller, robot, plant, config, all_pushes, mu)
    injector = None
    if faults is not None and faults.active:
        injector = FaultInjector(faults, robot.n_joints, plant.dt)
        _warn_about_idle_faults(faults, None if controller_was_given else config,
                                duration, plant.dt, scenario.name)
    log.faults = None if faults is None else faults.describe()
    log.plant_variation = None if variation is None else variation.describe()
    try:
        _run(log, scenario, controller if not controller_was_given
             else _TorqueChecked(controller, robot.n_joints), plant, duration, observers,
             FallDetector(plant.com()[2], stop_after_fall_s,
                          None if getattr(scenario, "steps", True) else TIP_MARGIN_M),
             progress, injector, log_dir)
    finally:
        for observer in observers:
            observer.close()
    if video is not None:
        log.counters["video_frames"] = observers[0].frames
    if rerun is not None:
        log.counters["rerun_frames"] = observers[-1].frames
    if log_dir is not None:  # what SimulationLog.load needs beside the series: which they are
        (Path(log_dir) / LOG_META_FILE).write_text(
            log._metadata_json(series_names=list(log.series)))
    return log


class _TorqueChecked:
    """A user's controller whose torques are checked every tick: ``n_joints`` finite numbers.
    Too few or too many are a ``ConfigError``; a non-finite tick applies zero torques and is
    counted (``nonfinite_torques``, warned once), as the balance controller's own fallback
    never lets a NaN reach the motors (MuJoCo would zero the controls of that step with a
    warning, and the log would carry the NaN). Every other member is the controller's."""

    def __init__(self, controller: Controller, n_joints: int):
        self._controller, self._n_joints = controller, n_joints
        self._nonfinite = 0

    def __getattr__(self, name: str):
        return getattr(self._controller, name)

    def compute(self, state: RobotState, reference: BalanceReference) -> np.ndarray:
        tau = self._controller.compute(state, reference)
        try:
            tau = np.asarray(tau, dtype=float)
        except (TypeError, ValueError):
            tau = np.empty(0)
        if tau.shape != (self._n_joints,):
            raise ConfigError(f"the controller's compute() must return {self._n_joints} joint "
                              f"torques [N m] (the robot's joints), got an array of shape "
                              f"{tau.shape}")
        if not np.all(np.isfinite(tau)):
            if not self._nonfinite:
                warnings.warn("the controller returned non-finite torques: zero torques are "
                              "applied at such ticks and counted (nonfinite_torques)",
                              stacklevel=2)
            self._nonfinite += 1
            tau = np.zeros(self._n_joints)
        return tau

    def counters(self) -> dict[str, int]:
        counters = dict(self._controller.counters())
        if self._nonfinite:
            counters["nonfinite_torques"] = counters.get("nonfinite_torques", 0) \
                + self._nonfinite
        return counters


def _check_arguments(robot, scenario, distributor, controller, pushes, plant_mass_scale,
                     stop_after_fall_s, faults, variation, base_config, mu=None,
                     log_dir=None) -> None:
    """A ``ConfigError`` naming the argument of :func:`simulate` that has the wrong kind."""
    def expect(value, kind, what: str, hint: str, optional: bool = False) -> None:
        expect_type(value, kind, f"simulate(): {what}", hint, optional)

    expect(robot, RobotModel, "robot", "a RobotModel, e.g. qpforce.robots.load('model1')")
    if not all(callable(getattr(scenario, m, None)) for m in ("initial_state", "reference")):
        raise ConfigError(f"simulate(): scenario must be a Scenario (initial_state and "
                          f"reference), e.g. qpforce.scenarios.make_scenario('squat'), "
                          f"got {scenario!r}")
    if controller is not None:
        missing = [m for m in ("name", "kin", "output", "reference", "floating",
                               "com_stiffness_N_per_m", "compute", "counters")
                   if not hasattr(controller, m)]
        if missing:
            raise ConfigError(f"simulate(): controller lacks {', '.join(missing)} of the "
                              f"Controller interface (qpforce.control.interface.Controller: "
                              f"name, kin, output, reference, floating, com_stiffness_N_per_m, "
                              f"compute(state, reference), counters()), got {controller!r:.80}")
    if controller is None and not callable(getattr(distributor, "distribute", None)):
        raise ConfigError(f"simulate(): distributor must be a distributor, e.g. "
                          f"qpforce.solvers.make('pinv') (or give a controller), "
                          f"got {distributor!r}")
    if controller is None:
        require_distributor(distributor, "simulate()'s distributor")
    expect(pushes, (list, tuple), "pushes", "a list of Push", optional=True)
    for push in pushes or ():
        expect(push, Push, "each push", "a Push, e.g. Push(5.0, (100.0, 0.0, 0.0), 0.1)")
    expect(faults, Faults, "faults", "a Faults (e.g. Faults(latency_ticks=5)) or None",
           optional=True)
    expect(variation, PlantVariation, "variation",
           "a PlantVariation (e.g. PlantVariation(slope_deg=5)) or None", optional=True)
    expect(base_config, ControllerConfig, "base_config", "a ControllerConfig or None",
           optional=True)
    check_model_scale("simulate(): plant_mass_scale", plant_mass_scale)
    for name, value, positive in (("stop_after_fall_s", stop_after_fall_s, False),
                                  ("mu", 1.0 if mu is None else mu, True)):
        if not is_real(value) or not math.isfinite(value) or value < 0 \
                or (positive and value == 0):
            raise ConfigError(f"simulate(): {name} must be a finite number "
                              f"{'> 0' if positive else '>= 0'}, got {value!r}")
    if log_dir is not None:
        check_output_path(log_dir, "simulate(): log_dir", "log", "logs", directory=True,
                          alternative=", or None")


LOG_MEMORY_FACTOR = 2.5
"""A log in memory takes about this many times its recorder's arrays at the end of a run (the
derived series beside the table they come from)."""


def log_bytes_per_tick(robot: RobotModel) -> int:
    """The recorder's arrays for one control tick of ``robot`` [bytes]: the tick table's row
    and the per-group forces, targets and flags (as 8-byte values)."""
    layout = tick_row_layout(robot.n_joints, len(robot.site_names))
    width = max(cols.stop for cols, _ in layout.values())
    return 8 * (width + 10 * len(robot.groups) + 2)


def machine_memory_bytes() -> int | None:
    """The machine's physical memory [bytes]; None where the system does not say (not
    POSIX)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        return None


def _warn_about_partial_tick(duration_s: float, dt_s: float) -> None:
    """A ``UserWarning`` for a duration that is not a whole number of control ticks: the
    run is rounded to the nearest tick (as :func:`_run` does), which it says."""
    ticks = round(duration_s / dt_s)
    if abs(ticks * dt_s - duration_s) > TICK_TOLERANCE * dt_s:
        warnings.warn(f"the duration {duration_s!r} s is not a whole number of {dt_s:g} s "
                      f"ticks: the run is {ticks * dt_s:.6g} s ({ticks} ticks)", stacklevel=3)


HARD_PUSH_WEIGHTS = 20.0
"""A push stronger than this many times the robot's weight is warned of [-]: the paper's
hardest is 2 (1500 N on 75 kg); far beyond, MuJoCo's state diverges within a tick and the
run ends before it logs the push."""


def _check_push_ticks(pushes: list[Push], dt_s: float, weight_N: float | None = None) -> None:
    """A ``ConfigError`` for a push that acts on no control tick (it lies between two: the
    plant would never apply it), a ``UserWarning`` for one whose ticks (:meth:`Push.ticks`)
    last longer or shorter than its duration, which says the impulse the plant applies, and
    for one beyond :data:`HARD_PUSH_WEIGHTS` times ``weight_N`` (the robot's weight)."""
    for p in pushes:
        magnitude = float(np.linalg.norm(p.force_N))
        if weight_N and magnitude > HARD_PUSH_WEIGHTS * weight_N:
            warnings.warn(f"the push at {p.start_s:g} s is {magnitude:.4g} N, "
                          f"{magnitude / weight_N:.3g} times the robot's weight ({weight_N:.4g} "
                          f"N; the paper's hardest push is 2 times): the simulation may "
                          f"diverge at once and end before it logs the push", stacklevel=3)
        ticks = p.ticks(dt_s)
        where = f"the push at {p.start_s:g} s for {p.duration_s:g} s"
        if not ticks:
            raise ConfigError(f"{where} lies between two control ticks ({dt_s:g} s apart) and "
                              f"would never act: give a duration of at least one tick, e.g. "
                              f"{dt_s:g} s")
        applied = len(ticks) * dt_s
        if abs(applied - p.duration_s) > TICK_TOLERANCE * dt_s:
            impulse = ", ".join(f"{f * applied:.4g}" for f in p.force_N)
            warnings.warn(f"{where} acts on {len(ticks)} control tick(s) of {dt_s:g} s, "
                          f"{applied:.6g} s: its impulse is ({impulse}) N s, not force x "
                          f"duration; give a whole number of ticks",
                          stacklevel=3)


def _check_log_size(robot: RobotModel, duration_s: float, dt_s: float, log_dir) -> None:
    """A ``ConfigError`` before the run if its log cannot fit: in memory (about
    ``LOG_MEMORY_FACTOR`` x the recorder's arrays against the machine's memory), or with
    ``log_dir`` on the disk that holds it."""
    import shutil

    need = duration_s / dt_s * log_bytes_per_tick(robot)
    gib = 2.0 ** 30
    if log_dir is None:
        memory = machine_memory_bytes()
        if memory is None:  # not a POSIX system: numpy will tell
            return
        if need * LOG_MEMORY_FACTOR > memory:
            in_memory = need * LOG_MEMORY_FACTOR / gib
            raise ConfigError(f"a {duration_s:g} s run logs about {in_memory:.3g} GiB, more "
                              f"than this machine's {memory / gib:.3g} GiB of memory: stream "
                              f"the log to disk (simulate(log_dir=...), qpforce run "
                              f"--stream-log) or give a shorter duration")
        return
    parent = Path(log_dir)
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    free = shutil.disk_usage(parent).free
    if need > free:
        raise ConfigError(f"a {duration_s:g} s run streams about {need / gib:.3g} GiB to "
                          f"{str(log_dir)!r}, whose disk has {free / gib:.3g} GiB free: give a "
                          f"shorter duration or another log_dir")


def _checked_initial_state(scenario: Scenario, robot: RobotModel
                           ) -> tuple[np.ndarray, np.ndarray]:
    """The scenario's (q, v) as finite float arrays of the robot's sizes; a ``ConfigError``
    naming what is wrong otherwise (MuJoCo would reset a non-finite state and end the run
    before its first tick)."""
    state = scenario.initial_state(robot)
    nq, nv = robot.model.nq, robot.model.nv
    try:
        q, v = (np.asarray(x, dtype=float) for x in state)
    except (TypeError, ValueError):
        q = v = None
    if q is None or q.shape != (nq,) or v.shape != (nv,) or not np.all(np.isfinite(q)) \
            or not np.all(np.isfinite(v)):
        raise ConfigError(f"{type(scenario).__name__}.initial_state() must return (q, v): "
                          f"finite arrays of the robot's nq = {nq} and nv = {nv} (pinocchio's "
                          f"convention), got {state!r:.120}")
    return q, v


def _check_run_options(duration_s, progress, viewer, video=None, video_config=None,
                       rerun=None) -> None:
    """A ``ConfigError`` for a duration that is not a number (a string, a bool), for on/off
    options that are not bools (``progress="no"`` would read as on), for a video's settings
    without a video, and for a video, its settings or a Rerun target of the wrong kind or at
    a path that cannot be written (before the run, not after it)."""
    if video_config is not None and video is None:
        raise ConfigError("simulate(): video_config sets the video, but no video path was "
                          "given: add video='run.mp4', or drop video_config")
    if video is not None:
        from .video import VideoConfig, check_video_path

        check_video_path(video, "simulate(): video")
        if video_config is not None and not isinstance(video_config, VideoConfig):
            example = "VideoConfig(fps=10)"
            if isinstance(video_config, dict) and video_config:
                example = f"VideoConfig({', '.join(f'{k}={v!r}' for k, v in video_config.items())})"
            raise ConfigError(f"simulate(): video_config must be a qpforce.sim.video."
                              f"VideoConfig, e.g. {example}, or None, got {video_config!r}")
    if rerun is not None:
        from .rerun_log import check_rerun_target

        check_rerun_target(rerun, "simulate(): rerun")
    if duration_s is not None and (isinstance(duration_s, (bool, np.bool_, str, bytes))
                                   or not isinstance(duration_s, (int, float, np.number))):
        raise ConfigError(f"simulate(): duration_s must be a number of seconds or None (the "
                          f"scenario's), got {duration_s!r}")
    for name, value in (("progress", progress), ("viewer", viewer)):
        if not isinstance(value, (bool, np.bool_)):
            raise ConfigError(f"simulate(): {name} must be True or False, got {value!r}")


def _friction_config(base_config: ControllerConfig | None, mu: float | None,
                     robot: RobotModel) -> ControllerConfig:
    """The controller's configuration before the scenario's changes: ``base_config``, or the
    robot's gains, with the floor's ``mu`` (as ``--mu`` sets both) when no ``base_config``
    is given; a given one that believes another friction is warned of (the plant and the
    controller then disagree: a study of that mismatch, or a forgotten ``mu``)."""
    if base_config is None:
        config = ControllerConfig(gains=gains_for(robot))
        return config if mu is None else replace(config, mu=mu)
    if mu is not None and base_config.mu != mu:
        warnings.warn(f"the floor's friction is mu = {mu:g} but base_config.mu = "
                      f"{base_config.mu:g}: the controller plans its forces for another floor "
                      f"than the plant's; give base_config=dataclasses.replace(config, "
                      f"mu={mu:g}) to match (as the command line's --mu does), or keep the "
                      f"mismatch on purpose", stacklevel=3)
    return base_config


def _warn_about_idle_faults(faults: Faults, config: ControllerConfig | None, duration_s: float,
                            dt_s: float, scenario: str) -> None:
    """A warning for faults that cannot act on this run: contact-flag faults on a controller
    that does not read the flags (``config``: the scenario's, None for a user's controller),
    a latency as long as the run."""
    contact_faults = faults.contact_dropout_probability > 0 or faults.false_contact_probability > 0
    if contact_faults and config is not None and not config.gate_with_contact_flags:
        warnings.warn(f"contact-flag faults (contact_dropout_probability, "
                      f"false_contact_probability) change nothing in this run: the controller "
                      f"of scenario {scenario!r} does not read the contact flags "
                      f"(ControllerConfig.gate_with_contact_flags is False), so the run is the "
                      f"fault-free one; the walks read them", stacklevel=3)
    if faults.latency_ticks and config is not None and not config.latency_s:
        delay = faults.latency_ticks * dt_s
        warnings.warn(f"latency_ticks={faults.latency_ticks} delays the torques by {delay:g} s, "
                      f"but the controller is not told (ControllerConfig.latency_s is 0), as "
                      f"qpforce run and the robustness sweep tell it: it acts on states "
                      f"{delay:g} s old without compensating; give base_config="
                      f"ControllerConfig(latency_s={delay:g}) to tell it (ignore this if the "
                      f"untold latency is what you study)", stacklevel=3)
    if faults.latency_ticks * dt_s >= duration_s:
        warnings.warn(f"latency_ticks={faults.latency_ticks} ({faults.latency_ticks * dt_s:g} s) "
                      f"is as long as the run ({duration_s:g} s): the controller never sees "
                      f"the plant move", stacklevel=3)


def _new_log(scenario: Scenario, controller: Controller, robot: RobotModel,
             plant: MujocoPlant, config: ControllerConfig, pushes: list[Push],
             mu: float | None) -> SimulationLog:
    """An empty log with the run's description."""
    return SimulationLog(scenario.name, controller.name, robot.spec.name, list(robot.groups),
                         list(robot.joint_names), plant.dt, pushes,
                         scenario_config=scenario.describe(),
                         # as JSON values: null for an unbounded setting
                         controller_config=jsonable({**vars(config),
                                                     "gains": asdict(config.gains)}),
                         group_site_start={g: sl.start for g, sl in robot.group_slices.items()},
                         plant_mu=plant_friction(plant, mu), conditions=plant.conditions.name)


def _observers(scenario: Scenario, plant: MujocoPlant, robot: RobotModel, video,
               video_config, viewer: bool) -> list:
    """The video recorder and the viewer asked for: called after every tick."""
    observers = []
    if video is not None or viewer:
        from .video import InteractiveViewer, VideoConfig, VideoRecorder

        if video is not None:
            video_config = video_config or VideoConfig()
            azimuth = scenario.camera_azimuth_deg
            if azimuth is not None and \
                    video_config.camera_azimuth_deg == VideoConfig.camera_azimuth_deg:
                video_config = replace(video_config, camera_azimuth_deg=azimuth)
            observers.append(VideoRecorder(video, plant, robot, video_config))
        if viewer:
            observers.append(InteractiveViewer(plant, robot))
    return observers


def plant_friction(plant: MujocoPlant, mu: float | None) -> float:
    """The plant's friction coefficient at the feet (inf on the corner ground without one)."""
    ground = plant.conditions.ground
    if ground is not None:  # the feet's friction is the corner springs'
        return float("inf") if ground.mu is None else float(ground.mu)
    return plant.floor_friction if mu is None else float(mu)


class FallDetector:
    """A fall, with its cause (:data:`FALL_CAUSES`): the CoM below half its initial height,
    not finite (the state diverged) or a non-foot body on the floor; for a scenario that does
    not step (``tip_margin_m`` given), also the CoM's ground projection more than
    ``tip_margin_m`` outside the support (the convex hull of the contact sites of the groups
    in contact): a robot rolling over its toes has fallen before it lands. The run goes on
    for ``stop_after_fall_s`` after it."""

    def __init__(self, initial_com_height_m: float, stop_after_fall_s: float,
                 tip_margin_m: float | None = None):
        self.initial_com_height_m = initial_com_height_m
        self.stop_after_fall_s = stop_after_fall_s
        self.tip_margin_m = tip_margin_m
        self.fall_tick: int | None = None

    def update(self, log: SimulationLog, tick: int, time_s: float, com_height_m: float,
               non_foot_contact: bool, beyond_support_m: float = math.nan) -> bool:
        """Record a fall in ``log``; True when the run should stop. ``beyond_support_m``:
        the plant's CoM's distance outside the support (:func:`~qpforce.sim.kernels.
        com_beyond_support_m`), read only with a ``tip_margin_m``."""
        if self.fall_tick is None:
            cause = None
            if not com_height_m >= 0.5 * self.initial_com_height_m:
                cause = "low-com"
            elif non_foot_contact:
                cause = "non-foot-contact"
            elif self.tip_margin_m is not None and beyond_support_m > self.tip_margin_m:
                cause = "tipped"
            if cause is not None:
                self.fall_tick = tick
                log.fell, log.fall_time_s, log.fall_cause = True, time_s, cause
        return self.fall_tick is not None and \
            (tick - self.fall_tick) * log.dt_s >= self.stop_after_fall_s

    def tipping_at_end(self, log: SimulationLog, time_s: float,
                       capture_point_beyond_support_m: float) -> None:
        """The run ended with the capture point more than ``tip_margin_m`` outside the
        support, or with no support at all (NaN: no group in contact, the robot thrown off
        the ground), in a scenario that does not step: a fall under way, at the end at the
        latest."""
        if self.fall_tick is None and self.tip_margin_m is not None \
                and not capture_point_beyond_support_m <= self.tip_margin_m:
            log.fell, log.fall_time_s, log.fall_cause = True, time_s, "tipping-at-end"

    def falling_at_end(self, log: SimulationLog, time_s: float, base_tilt_rad: float,
                       com_vertical_velocity_mps: float) -> None:
        """A stepping scenario's run ended with the pelvis tilted beyond
        :data:`END_TILT_RAD` and the CoM descending faster than :data:`END_DESCENT_MPS`: a
        fall under way, at the end at the latest."""
        if self.fall_tick is None and self.tip_margin_m is None \
                and base_tilt_rad > END_TILT_RAD \
                and com_vertical_velocity_mps < -END_DESCENT_MPS:
            log.fell, log.fall_time_s, log.fall_cause = True, time_s, "falling-at-end"

    def diverged(self, log: SimulationLog, time_s: float) -> None:
        """MuJoCo reset its state: a fall at the latest now."""
        if self.fall_tick is None:
            log.fell, log.fall_time_s, log.fall_cause = True, time_s, "diverged"


def _run(log: SimulationLog, scenario: Scenario, controller: Controller, plant: MujocoPlant,
         duration_s: float, observers: list, falls: FallDetector, progress: bool,
         injector: FaultInjector | None = None, log_dir=None) -> None:
    n = int(round(duration_s / plant.dt))
    recorder = Recorder(plant.robot, plant, n, log_dir)
    # with faults the controller's kinematics are of what it was given: the truth apart
    truth = None if injector is None else Kinematics(plant.robot)
    rows = 0
    diverged = False
    wall0 = time.perf_counter()
    bar = progress_bar(n, f"{scenario.name}/{log.distributor}", "s simulated",
                       enabled=progress, leave=False, unit_scale=plant.dt)
    report_every = max(n // 100, 1)
    loop_time_us = recorder.loop_time_us
    clock = time.perf_counter
    tick_start = clock()
    for k in range(n):
        if k:  # the last tick's wall time, start to start
            now = clock()
            loop_time_us[k - 1] = (now - tick_start) * 1e6
            tick_start = now
        t = k * plant.dt
        state = plant.state()
        ref = scenario.reference(t)
        if injector is None:
            tau = controller.compute(state, ref)
            plant.step(tau)
        else:
            tau = controller.compute(injector.sense(state), ref)
            plant.step(injector.actuate(tau))
        if plant.diverged:  # MuJoCo reset its state: a fall at the latest; this tick unlogged
            falls.diverged(log, t)
            diverged, rows = True, k
            break
        rows = k + 1
        for observer in observers:
            observer(t + plant.dt, controller)
        kin = controller.kin
        if truth is not None:
            truth.update(state.q, state.v)
            kin = truth
        other = recorder.record(k, t, state, ref, controller, tau, kin)
        if falls.update(log, k, t, kin.com[2], other,
                        recorder.com_beyond_support_m() if falls.tip_margin_m is not None
                        and k % TIP_CHECK_TICKS == 0 else math.nan):
            break
        if (k + 1) % report_every == 0:
            bar.update(report_every)
    if rows:
        loop_time_us[rows - 1] = (clock() - tick_start) * 1e6
        if not diverged and falls.tip_margin_m is not None:  # a fall under way at the end
            com = recorder.plant_com  # the plant's CoM, as above
            xi = CapturePointPlacement.capture_point(com, kin.com_velocity,
                                                     recorder.feet_height_m())
            falls.tipping_at_end(log, t, recorder.com_beyond_support_m(
                np.array([xi[0], xi[1], com[2]])))
        elif not diverged:  # a walk: the pelvis tipped over and the body coming down
            tilt = math.acos(min(max(float(kin.base_rotation[2, 2]), -1.0), 1.0))
            falls.falling_at_end(log, t, tilt, float(kin.com_velocity[2]))
    bar.close()
    log.series = recorder.series(rows)
    log.wall_time_s = time.perf_counter() - wall0  # the derived series included
    if log_dir is not None:  # the working arrays are no longer needed; the files' length
        import shutil

        shutil.rmtree(Path(log_dir) / ".work", ignore_errors=True)
        (Path(log_dir) / ROWS_FILE).write_text(json.dumps(
            {"rows": rows, "dt_s": plant.dt, "note": "the first `rows` rows of each .npy are "
             "the run; the rest (after a fall) is unused"}))
    log.counters = dict(controller.counters())
    if injector is not None:
        log.counters.update(injector.counters())
    if diverged:
        log.counters["simulation_diverged"] = 1


class _Storage:
    """Where a recorder's arrays live: in memory, or (``directory`` given) in ``.npy`` files
    memory-mapped there, so that a long run's log goes to disk as it is written instead of
    growing the process's memory (read back with ``np.load(path, mmap_mode="r")``)."""

    RELEASE_TICKS = 5000
    """How often a streaming recorder hands the rows it has written to the disk [ticks]."""

    def __init__(self, directory=None):
        self.directory = None if directory is None else Path(directory)
        self.mapped: list[np.memmap] = []
        if self.directory is not None:
            self.directory.mkdir(parents=True, exist_ok=True)
            for name in (ROWS_FILE, LOG_META_FILE):  # an earlier run's: not this one's
                (self.directory / name).unlink(missing_ok=True)

    def array(self, name: str, shape: tuple, dtype=float, fill=0) -> np.ndarray:
        if self.directory is None:
            return np.full(shape, fill, dtype=dtype) if fill else np.zeros(shape, dtype=dtype)
        out = np.lib.format.open_memmap(self.directory / f"{name}.npy", mode="w+", dtype=dtype,
                                        shape=shape)
        if fill:
            out[...] = fill
        self.mapped.append(out)
        return out

    def release(self, rows: int) -> None:
        """Write the first ``rows`` rows of every mapped array to its file and drop them from
        the process's memory (they are read back from the file when used)."""
        import mmap

        for array in self.mapped:
            buffer = getattr(array, "_mmap", None)
            if buffer is None or not array.shape or array.shape[0] == 0:
                continue
            array.flush()
            start = array.ctypes.data - np.frombuffer(buffer, dtype=np.uint8).ctypes.data
            end = start + rows * array.strides[0]
            length = end - end % mmap.PAGESIZE
            if length > 0:
                buffer.madvise(mmap.MADV_DONTNEED, 0, length)

    def keep(self, name: str, values: np.ndarray) -> np.ndarray:
        """A derived series: on disk too when streaming."""
        if self.directory is None:
            return values
        out = self.array(name, values.shape, values.dtype)
        out[...] = values
        return out


def tick_row_layout(n_joints: int, n_sites: int) -> dict[str, tuple[slice, tuple[int, ...]]]:
    """Where each value of a tick sits in the recorder's row: name -> (columns, shape), in
    the order :func:`~qpforce.sim.kernels.tick_row_into` writes them."""
    fields = [("t", ()), ("com", (3,)), ("com_ref", (3,)), ("com_velocity", (3,)),
              ("com_velocity_ref", (3,)), ("zmp_desired", (2,)), ("force_desired", (3,)),
              ("moment_desired", (3,)), ("zmp_truncated", ()), ("solve_time_us", ()),
              ("tick_time_us", ()), ("kinematics_time_us", ()), ("torques", (n_joints,)),
              ("rotations", (3, 3, 3)), ("zmp_measured", (2,)), ("normal_force_measured", ()),
              ("kinetic_energy_J", ()), ("push_power_W", ()), ("non_foot_contact", ()),
              ("joint_velocities", (n_joints,)), ("com_stiffness", (3,)),
              ("site_positions", (n_sites, 3)), ("site_forces_commanded", (n_sites, 3))]
    layout, start = {}, 0
    for name, shape in fields:
        size = int(np.prod(shape, dtype=int))
        layout[name] = (slice(start, start + size), shape)
        start += size
    return layout


class Recorder:
    """Every tick of a run into preallocated arrays (the series of :class:`SimulationLog`).

    :meth:`record` only copies what the tick produced: the states, references, outputs,
    the contact sensing, the rotation matrices, the sites' positions and commanded forces
    into one row of a table (a compiled copy, :func:`~qpforce.sim.kernels.tick_row_into`),
    the per-group measured forces, contact flags and floating targets into arrays of their
    own; what is derived from those (roll, pitch and yaw, the
    torso's attitude error, the measured ZMP's margin to the support polygon, per-group
    sums, the energy terms, the pushes) is computed once, vectorized, by :meth:`series`.
    """

    def __init__(self, robot: RobotModel, plant: MujocoPlant, n_ticks: int, directory=None):
        """``directory``: stream the arrays to ``.npy`` files there (see :class:`_Storage`);
        the working arrays (the tick table, the active sets' keys) go to its ``.work``
        subfolder."""
        self.robot, self.plant, self.n = robot, plant, n_ticks
        self.storage = store = _Storage(directory)
        self._work = work = _Storage(None if directory is None else Path(directory) / ".work")
        self.groups = list(robot.groups)
        n, g, n_sites = n_ticks, len(self.groups), len(robot.site_names)
        self.layout = tick_row_layout(robot.n_joints, n_sites)
        width = max(cols.stop for cols, _ in self.layout.values())
        self._table = work.array("ticks", (n, width))
        s = {}
        s["foot_contact"] = store.array("foot_contact", (n, g), dtype=bool)
        s["floating_reference"] = store.array("floating_reference", (n, g, 3), fill=np.nan)
        s["floating_force"] = store.array("floating_force", (n, g, 3))
        s["forces_measured"] = store.array("forces_measured", (n, g, 3))
        self.s = s
        self._forces_measured = s["forces_measured"]
        self._foot_contact = s["foot_contact"]
        self._zmp = np.empty(2)  # the measured ZMP of a tick, copied into its row
        self.loop_time_us = s["loop_time_us"] = store.array("loop_time_us", (n,))
        """Wall time of each tick of the loop, from its start to the next's [us] (the
        simulation loop writes it)."""
        self._active_key = work.array("active_key", (n,), dtype=np.int64, fill=-1)
        self._keys: dict[tuple, int] = {}
        self._last_active: tuple[np.ndarray, int, np.ndarray] | None = None
        self._active_of_key: list[np.ndarray] = []
        self._last_flags: dict | None = None  # the last tick's contact flags, as a row
        self._last_flag_row = np.zeros(g, dtype=bool)
        self.site_ids = np.array([plant.model.site(name).id for name in robot.site_names],
                                 dtype=np.int64)
        self._site_xpos = plant.data.site_xpos  # a view of MjData's buffer
        self._group_index = {grp: i for i, grp in enumerate(self.groups)}
        self._group_start = np.array([robot.group_slices[grp].start for grp in self.groups],
                                     dtype=np.int64)
        self._group_stop = np.array([robot.group_slices[grp].stop for grp in self.groups],
                                    dtype=np.int64)
        self._is_foot = [grp in robot.foot_groups for grp in self.groups]
        self.plant_com = plant.data.subtree_com[1]
        """The plant's CoM (world) [m], a view of MjData's buffer: after a step, the CoM of
        the state the step started from (MuJoCo's positions stage), the tick just recorded."""
        self._pushed = np.zeros(n, dtype=bool)
        for p in plant.pushes:
            k0 = max(int(np.floor(p.start_s / plant.dt)) - 1, 0)
            self._pushed[k0:int(np.ceil((p.start_s + p.duration_s) / plant.dt)) + 1] = True

    def record(self, k: int, t: float, state: RobotState, ref: BalanceReference,
               controller: Controller, tau: np.ndarray, kin: Kinematics | None = None) -> bool:
        """Tick ``k`` at ``t`` [s] (``kin``: the kinematics of ``state``, by default the
        controller's); returns whether a non-foot body touches the floor."""
        out, plant = controller.output, self.plant
        kin = controller.kin if kin is None else kin
        used = controller.reference or ref  # the reference applied (an upper layer's, SWC's)
        zmp, fz_total, other = plant.measure_contacts(self._forces_measured[k], self._zmp)
        values = (t, kin.com, ref.com_position, kin.com_velocity, ref.com_velocity,
                  out.zmp_desired, out.force_desired_in_world, out.moment_desired_about_com,
                  float(out.zmp_truncated), out.solve_time_s * 1e6, out.tick_time_s * 1e6,
                  out.kinematics_time_s * 1e6, tau, kin.torso_rotation, used.torso_rotation,
                  kin.base_rotation, zmp, fz_total, plant.kinetic_energy(),
                  plant.push_power(t) if self._pushed[k] else 0.0, float(other), state.v[6:],
                  controller.com_stiffness_N_per_m, self._site_xpos, self.site_ids,
                  out.forces_in_world, self._active_sites(k, out.active_sites))
        try:
            tick_row_into(self._table[k], *values)
        except TypeError:  # a reference of lists or integers (a user's scenario): as floats
            tick_row_into(self._table[k], *(np.asarray(v, dtype=float) if not isinstance(
                v, (float, np.ndarray)) else v for v in values))
        if ref.contact_normals:
            self._record_normals(k, ref)
        self._record_feet(k, state, used, controller)
        if self.storage.directory is not None and (k + 1) % _Storage.RELEASE_TICKS == 0:
            self.storage.release(k + 1)
            self._work.release(k + 1)
        return other

    def com_beyond_support_m(self, point: np.ndarray | None = None) -> float:
        """How far ``point``'s ground projection (default: the plant's CoM, MuJoCo's, which
        a plant variation may move off the model's) lies outside the support at the last
        recorded tick (the hull of the contact sites of the groups in contact; NaN with
        none) [m]."""
        return com_beyond_support_m(self.plant_com if point is None else point,
                                    self._site_xpos, self.site_ids, self._last_flag_row,
                                    self._group_start, self._group_stop)

    def feet_height_m(self) -> float:
        """The mean height of the feet's contact sites in contact at the last recorded tick
        (a hand on a table is no floor; 0 with no foot in contact) [m]."""
        heights = [self._site_xpos[self.site_ids[self._group_start[g]:self._group_stop[g]], 2]
                   for g in np.flatnonzero(self._last_flag_row) if self._is_foot[g]]
        return float(np.mean(np.concatenate(heights))) if heights else 0.0

    def _active_sites(self, k: int, active: np.ndarray) -> np.ndarray:
        """Key the tick by its active set (the support polygon of :meth:`series`) and return
        the set as int64 indices."""
        # the same array object as the last tick's is taken to hold the same sites (the
        # balance controller hands out one read-only array per support set)
        last = self._last_active
        if last is not None and last[0] is active:
            key_id, indices = last[1], last[2]
        else:
            key = tuple(active.tolist())
            key_id = self._keys.get(key)
            if key_id is None:
                key_id = self._keys[key] = len(self._active_of_key)
                self._active_of_key.append(active.copy())
            indices = self._active_of_key[key_id].astype(np.int64)
            self._last_active = (active, key_id, indices)
        self._active_key[k] = key_id
        return indices

    def _record_normals(self, k: int, ref: BalanceReference) -> None:
        """The contact normals the reference names (the others: +z)."""
        s, robot = self.s, self.robot
        if "site_normals" not in s:
            s["site_normals"] = self.storage.array("site_normals",
                                                   (self.n, len(robot.site_names), 3))
            s["site_normals"][..., 2] = 1.0
        for g, normal in ref.contact_normals.items():
            sl = robot.group_slices[g]
            s["site_normals"][k, sl] = np.asarray(normal) / np.linalg.norm(normal)

    def _record_feet(self, k: int, state: RobotState, used: BalanceReference,
                     controller: Controller) -> None:
        """Contact flags; the floating points' targets and forces (``used``: the reference
        the controller applied, with SWC's swing target)."""
        flags = state.contact_flags
        if flags != self._last_flags:  # the flags change at touchdowns and lift-offs only
            self._last_flags = flags
            self._last_flag_row = np.array([bool(flags.get(g, False)) for g in self.groups])
        self._foot_contact[k] = self._last_flag_row
        if not used.floating_points:
            return
        s = self.s
        for target in used.floating_points:
            gi = self._group_index[target.group]
            s["floating_reference"][k, gi] = target.position
            if controller.floating is not None:
                s["floating_force"][k, gi] = controller.floating.forces[target.group]

    # -- the derived series, computed once --------------------------------------------------
    def series(self, rows: int) -> dict[str, np.ndarray]:
        """The log's series over the first ``rows`` ticks (docs/logs.md)."""
        table = self._table[:rows]
        columns = {name: np.ascontiguousarray(table[:, cols]).reshape(rows, *shape)
                   for name, (cols, shape) in self.layout.items()}
        out = {key: columns[key] for key in _SERIES_SHAPES if key in columns}
        out["torques"] = columns["torques"]
        out.update({key: val[:rows] for key, val in self.s.items()})
        rotations = columns["rotations"]
        out["torso_rpy"] = rpy_of_rotations(rotations[:, 0])
        out["torso_ref_rpy"] = rpy_of_rotations(rotations[:, 1])
        out["torso_error_rad"] = rotation_angles(
            np.einsum("nij,nkj->nik", rotations[:, 0], rotations[:, 1]))
        out["base_rpy"] = rpy_of_rotations(rotations[:, 2])
        sites = columns["site_positions"]
        out["site_forces_commanded"] = commanded = columns["site_forces_commanded"]
        g = len(self.groups)
        out["forces_commanded"] = np.zeros((rows, g, 3))
        out["foot_position"] = np.zeros((rows, g, 3))
        for gi, grp in enumerate(self.groups):
            sl = self.robot.group_slices[grp]
            out["forces_commanded"][:, gi] = commanded[:, sl].sum(axis=1)
            out["foot_position"][:, gi] = sites[:, sl].mean(axis=1)
        out["foot_rpy"] = np.zeros((rows, g, 3))
        if rows:
            for gi, grp in enumerate(self.groups):
                sl = self.robot.group_slices[grp]
                out["foot_rpy"][:, gi] = rpy_of_rotations(fitted_rotations(
                    self.robot.neutral_site_positions[sl], sites[:, sl]))
        floating = ~np.isnan(out["floating_reference"][..., 0])
        out["floating_position"] = np.full((rows, g, 3), np.nan)
        out["floating_position"][floating] = out["foot_position"][floating]
        out["zmp_margin_m"], out["zmp_inside"] = self._zmp_margins(rows, out["zmp_measured"],
                                                                   sites)
        qd = columns["joint_velocities"]
        out["damping_power_W"] = np.einsum("ij,ij->i", qd, self.robot.damping_Nms * qd)
        e = out["com"] - out["com_ref"]
        out["com_potential_J"] = 0.5 * np.einsum("ij,ij->i", e, columns["com_stiffness"] * e)
        out["push_force"] = np.zeros((rows, 3))
        for p, ticks in zip(self.plant.pushes, self.plant.applied_push_ticks(), strict=True):
            out["push_force"][min(ticks.start, rows):min(ticks.stop, rows)] += p.force_N
        derived = {key: self.storage.keep(key, val) if key not in self.s else val
                   for key, val in out.items()}  # the table's columns to files when streaming
        return {key: derived[key] for key in _SERIES_ORDER} | {
            key: val for key, val in derived.items() if key not in _SERIES_ORDER}

    def _zmp_margins(self, rows: int, zmp_measured: np.ndarray, site_positions: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
        """The measured ZMP's distance inside the support polygon of the active sites (the
        polygon refreshed every 10 ticks of a contact set, as in the loop) and whether it
        is inside (sphere contacts sit within 1 mm of the sites)."""
        margin, inside = np.zeros(rows), np.zeros(rows)
        refresh = 10
        cache = SupportPolygonCache(margin_m=0.0, refresh_ticks=refresh)
        keys = list(self._keys)
        key_of_tick = self._active_key[:rows]
        valid = np.all(np.isfinite(zmp_measured), axis=1) & (key_of_tick >= 0)
        ticks = np.flatnonzero(valid)
        # runs of one contact set among the valid ticks: the cache refreshes at the start of
        # each and every ``refresh`` ticks within it
        starts = np.flatnonzero(np.diff(key_of_tick[ticks], prepend=-2) != 0).tolist()
        ends = [*starts[1:], len(ticks)] if starts else []  # no valid tick: no run
        for run_start, run_end in zip(starts, ends, strict=True):
            key_id = int(key_of_tick[ticks[run_start]])
            active = self._active_of_key[key_id]
            if not len(active):
                continue
            run = ticks[run_start:run_end]
            margin[run] = -cache.replay_signed_distances(
                keys[key_id], site_positions[run[::refresh]][:, active], zmp_measured[run])
        inside[valid] = margin[valid] >= -1e-3
        return margin, inside
