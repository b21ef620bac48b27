"""The simulated robot: a MuJoCo plant with torque motors, pushes and contact sensing.

The plant loads the same MJCF as the controller's model and may differ from it on purpose
(``mass_scale`` scales every body's mass and inertia, ``mu`` the ground friction, and
``conditions`` the joint and torque limits and the ground model: :mod:`qpforce.sim.conditions`).
It exposes only what a real robot would: a :class:`RobotState`, contact flags, and for
analysis the measured contact forces and ZMP.
"""

from __future__ import annotations

import ctypes
import logging
import math
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from ..checks import expect_type, few_names, is_real
from ..control.state import RobotState, pinocchio_to_mujoco
from ..errors import ConfigError
from ..robots.spec import RobotModel
from ..solvers.problem import zmp_of_wrench
from .conditions import PlantConditions, make_conditions, refuse_friction_beyond_contact
from .ground import CornerSpringContact
from .kernels import contact_code, free_flyer_state_into, sense_feet_into
from .kernels import warm_up as warm_up_kernels
from .variations import (
    GROUND_PREFIX,
    PlantVariation,
    check_model_scale,
)

MUJOCO_LOGGER = logging.getLogger("qpforce.mujoco")

CONTROL_TICK_S = 1e-3
"""The shipped robots' control tick, MuJoCo's time step [s] (``MujocoPlant.dt``): the shortest
run, the shortest video frame."""
TICK_TOLERANCE = 1e-6
"""A time within this fraction of a tick of a tick is on it: a push's start and end
(:meth:`Push.ticks`), a run's duration (``simulate`` warns of one between ticks)."""


# MuJoCo's warnings of a state it reset: a huge or non-finite acceleration, position, velocity
_BADQACC = int(mujoco.mjtWarning.mjWARN_BADQACC)
_BADQPOS = int(mujoco.mjtWarning.mjWARN_BADQPOS)
_BADQVEL = int(mujoco.mjtWarning.mjWARN_BADQVEL)

CONTACT_VIEW_CHECK_STEPS = 1000
"""How often the plant's persistent view of MuJoCo's contact list is checked against the
bindings' list [physics steps] (:meth:`MujocoPlant._contact_geoms`)."""


def arena_contact_geoms(geoms: np.ndarray, arena_bytes: int) -> np.ndarray | None:
    """A read-only view of the geom pairs of every contact MuJoCo's arena can hold, built from
    the bindings' ``data.contact.geom`` of a list with two or more contacts (its address is
    the first contact's, its first stride ``sizeof(mjContact)``); None if ``geoms`` cannot
    show them. MuJoCo keeps the contact list at the start of the arena, so the view stays
    valid for the life of its ``MjData``; the bindings build a new list object on every
    access (about 1 us warm, 4 in the loop)."""
    if geoms.ndim != 2 or geoms.shape[0] < 2 or geoms.dtype != np.int32 \
            or geoms.strides[1] != 4:
        return None
    stride = geoms.strides[0]
    rows = arena_bytes // stride - 1  # the first contact's geom field lies within a stride
    if stride < 8 or rows < geoms.shape[0]:
        return None
    size = (rows - 1) * stride + 8
    buffer = (ctypes.c_char * size).from_address(geoms.__array_interface__["data"][0])
    view = np.ndarray((rows, 2), dtype=np.int32, buffer=buffer, strides=(stride, 4))
    view.flags.writeable = False
    return view


def _forward_mujoco_warning(message: str) -> None:
    """MuJoCo's warnings go to the ``qpforce.mujoco`` logger instead of a MUJOCO_LOG.TXT in
    the working directory (a diverged run is reported by :attr:`MujocoPlant.diverged`)."""
    MUJOCO_LOGGER.warning("MuJoCo: %s", message.strip())


if mujoco.get_mju_user_warning() is None:  # leave a handler the user installed alone
    mujoco.set_mju_user_warning(_forward_mujoco_warning)


@dataclass(frozen=True)
class Push:
    """An external force on a body: ``force_N`` (world, N) from ``start_s`` for ``duration_s``;
    ``body`` None: the robot's floating base (``RobotSpec.base_body``, Model I's pelvis)."""

    start_s: float
    force_N: tuple[float, float, float]
    duration_s: float
    body: str | None = None

    def __post_init__(self) -> None:
        try:
            if isinstance(self.force_N, (str, bytes)):  # its characters are no force
                raise TypeError
            values = (*self.force_N, self.start_s, self.duration_s)
            if not all(is_real(v) for v in values):  # "5.0" and True are no numbers
                raise TypeError
            force = tuple(float(f) for f in self.force_N)
            start, duration = float(self.start_s), float(self.duration_s)
        except (TypeError, ValueError):
            raise ConfigError(f"a push needs numbers: start [s], force (fx, fy, fz) [N], "
                              f"duration [s]; got {self.start_s!r}, {self.force_N!r}, "
                              f"{self.duration_s!r}") from None
        if len(force) != 3 or not all(math.isfinite(v) for v in (*force, start, duration)) \
                or start < 0 or duration <= 0:
            raise ConfigError(f"a push needs a finite start >= 0 s, a finite force (fx, fy, fz) "
                              f"[N] and duration > 0 s; got start {self.start_s!r}, force "
                              f"{self.force_N!r}, duration {self.duration_s!r}")
        if self.body is not None and (not isinstance(self.body, str) or not self.body):
            raise ConfigError(f"a push's body must be a body name of the model (or None for "
                              f"the floating base), got {self.body!r}")
        object.__setattr__(self, "force_N", force)
        object.__setattr__(self, "start_s", start)
        object.__setattr__(self, "duration_s", duration)

    def ticks(self, dt_s: float) -> range:
        """The control ticks k (at k ``dt_s``) within the push, ``start_s <= k dt < start_s
        + duration_s``, to a millionth of a tick (0.2 + 0.1 s ends at tick 300, not 301):
        how many ticks it acts on. The plant reads its start and end on MuJoCo's clock, a
        sum of time steps, which may fall a tick later
        (:meth:`MujocoPlant.applied_push_ticks`)."""
        first = math.ceil(self.start_s / dt_s - TICK_TOLERANCE)
        end = math.ceil((self.start_s + self.duration_s) / dt_s - TICK_TOLERANCE)
        return range(first, max(first, end))

    def active(self, time_s: float) -> bool:
        return self.start_s <= time_s < self.start_s + self.duration_s

    def on_body(self, default_body: str) -> Push:
        """This push, on ``default_body`` if it names none."""
        return self if self.body is not None else replace(self, body=default_body)

    def as_dict(self) -> dict:
        """{"start_s", "force_N" (a list), "duration_s", "body"}: the push as JSON values."""
        return {"start_s": self.start_s, "force_N": list(self.force_N),
                "duration_s": self.duration_s, "body": self.body}

    @classmethod
    def from_dict(cls, values: dict) -> Push:
        """The push of :meth:`as_dict`'s dict."""
        return cls(values["start_s"], tuple(values["force_N"]), values["duration_s"],
                   values.get("body"))

    @classmethod
    def parse(cls, text: str, body: str | None = None) -> Push:
        """``T:FX,FY,FZ:DUR`` (s, N, s), e.g. ``2.0:150,0,0:0.2``."""
        if not isinstance(text, str):
            raise ConfigError(f"a push to parse is the text T:FX,FY,FZ:DUR, e.g. "
                              f"'2.0:150,0,0:0.2', got {text!r:.60} (build a Push(start_s, "
                              f"force_N, duration_s) from numbers)")
        if "_" in text:  # Python's float() reads 1_500 as 1500
            raise ConfigError(f"bad push {text!r}: write its numbers without digit grouping "
                              f"(underscores), e.g. {text.replace('_', '')}")
        try:
            t, f, d = text.split(":")
            fx, fy, fz = (float(x) for x in f.split(","))
            return cls(float(t), (fx, fy, fz), float(d), body)
        except ConfigError as exc:  # numbers, but not a push
            raise ConfigError(f"bad push {text!r}: {exc}") from None
        except ValueError:
            raise ConfigError(
                f"bad push {text!r}; expected T:FX,FY,FZ:DUR, e.g. 2.0:150,0,0:0.2") from None


def _refresh_subtree_masses(model: mujoco.MjModel) -> None:
    """``body_subtreemass`` from ``body_mass`` after the masses were edited in a compiled
    model, as ``mj_setConst`` sums them (leaves to the root): MuJoCo divides by it for every
    ``subtree_com``, so a stale one puts the plant's CoM off by the mass scale. The other
    constants of ``mj_setConst`` (the inverse weights that scale the contacts' softness) stay
    the compiled model's."""
    subtree = model.body_mass.copy()
    for body in range(model.nbody - 1, 0, -1):
        subtree[model.body_parentid[body]] += subtree[body]
    model.body_subtreemass[:] = subtree


def _check_plant_arguments(robot, mu, scene, variation) -> None:
    """A ``ConfigError`` naming the argument of :class:`MujocoPlant` of the wrong kind
    (instead of an ``AttributeError`` or a ``TypeError`` deep in the model's build)."""
    expect_type(robot, RobotModel, "MujocoPlant: robot",
                "a RobotModel, e.g. qpforce.robots.load('model1')")
    if mu is not None and not is_real(mu):
        raise ConfigError(f"MujocoPlant: mu must be a finite number > 0 or None (the MJCF's "
                          f"friction), got {mu!r:.60}")
    if scene is not None and not callable(scene):
        raise ConfigError(f"MujocoPlant: scene must be a callable that edits the "
                          f"mujoco.MjSpec before it is compiled (a scenario's scene_editor()), "
                          f"or None, got {scene!r:.60}")
    expect_type(variation, PlantVariation, "MujocoPlant: variation",
                "a PlantVariation (e.g. PlantVariation(slope_deg=5)) or None", optional=True)


def refuse_floor_changes(conditions: PlantConditions, variation: PlantVariation | None) -> None:
    """A ``ConfigError`` when ``variation`` changes MuJoCo's floor (a slope, a step, a
    friction patch, soft ground) under ``conditions`` whose feet stand on the corner springs
    instead, where it would change nothing: the plant's check, which ``simulate`` makes
    first, before any warning about the variation."""
    changed = variation.ground_changes() if variation is not None else []
    if conditions.ground is not None and changed:
        raise ConfigError(
            f"under {conditions.name} conditions the feet stand on spring-damper "
            f"corners over the flat floor z = 0, not on MuJoCo's floor; "
            f"{', '.join(changed)} would change only MuJoCo's floor: use realistic "
            f"conditions for uneven or soft ground")


class MujocoPlant:
    """MuJoCo simulation of a :class:`RobotModel`'s MJCF; one :meth:`step` is one control
    tick of the MJCF's time step (``dt``), split into physics substeps by a spring ground."""

    def __init__(self, robot: RobotModel, mass_scale: float = 1.0, mu: float | None = None,
                 scene=None, conditions: str | PlantConditions = "realistic",
                 variation: PlantVariation | None = None):
        """``scene``: optional callable editing the ``mujoco.MjSpec`` before it is compiled
        (a scenario's furniture: a table, a wall); the controller's model never sees it.
        ``conditions``: ``realistic`` (the MJCF as it is) or ``paper`` (no joint or torque
        limits, spring-damper sole corners; ``mu`` then bounds their friction).
        ``variation``: model errors and uneven or soft ground
        (:class:`~qpforce.sim.variations.PlantVariation`)."""
        _check_plant_arguments(robot, mu, scene, variation)
        mass_scale = check_model_scale("mass_scale", mass_scale)
        self.robot = robot
        self.conditions = make_conditions(conditions).with_friction(mu)
        self.variation = variation if variation is not None else PlantVariation()
        refuse_floor_changes(self.conditions, self.variation)
        self.model = self._build_model(robot, mass_scale, mu, scene)
        self.dt = float(self.model.opt.timestep)
        self._floor = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        self._is_ground_geom = np.array([
            i == self._floor or (self.model.geom(i).name or "").startswith(GROUND_PREFIX)
            for i in range(self.model.ngeom)], dtype=bool)
        # actuator k drives joint robot.joint_names[k]: build the ctrl permutation
        act_joint = [self.model.joint(int(self.model.actuator_trnid[a, 0])).name
                     for a in range(self.model.nu)]
        missing = set(robot.joint_names) - set(act_joint)
        if missing:
            raise ConfigError(f"joints without a motor in the MJCF: {sorted(missing)}")
        self._ctrl_index = np.array([robot.joint_names.index(j) for j in act_joint])
        self._gear = self.model.actuator_gear[:, 0].copy()
        body_of_group = {g: mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, b)
                         for g, b in robot.spec.contact_bodies.items()}
        self._group_of_body = {b: g for g, b in body_of_group.items()}
        self._body_of_group = body_of_group
        self._foot_bodies = np.array([body_of_group[g] for g in robot.foot_groups])
        self._is_foot_body = np.zeros(self.model.nbody, dtype=bool)
        self._is_foot_body[self._foot_bodies] = True
        self.groups = list(body_of_group)
        self._group_bodies = np.array([body_of_group[g] for g in self.groups])
        self._geom_body = self.model.geom_bodyid.copy()  # int32, as MuJoCo's
        self._is_foot_geom = self._is_foot_body[self.model.geom_bodyid]
        # each group's bit (2 << index) on its body: the contact list read as one integer
        if len(self.groups) > 61:
            raise ConfigError(f"at most 61 contact groups, got {len(self.groups)}")
        self._body_bits = np.zeros(self.model.nbody, dtype=np.int64)
        self._group_body_list = self._group_bodies.tolist()
        for i, b in enumerate(self._group_body_list):
            self._body_bits[b] |= 2 << i
        self._flags_of_code: dict[int, dict[str, bool]] = {}
        warm_up_kernels()
        self._root_body = int(self.model.body_rootid[self._foot_bodies[0]])
        self.ground: CornerSpringContact | None = None
        self._substeps = 1
        if self.conditions.ground is not None:
            self._use_corner_ground(robot)
        self.data = mujoco.MjData(self.model)
        self._bind_views()
        self._pushes: list[Push] = []
        self._push_bodies: dict[str, int] = {}
        # the pushes as (start, end, body id, force): the per-tick look-up without objects
        self._push_table: list[tuple[float, float, int, np.ndarray]] = []
        self._push_applied: list[list[int]] = []  # per push: [first, end) tick it acted on
        self._tick = 0  # control ticks stepped since the reset
        self._xfrc_dirty = False
        # (step count, ncon, time) of the contact list _flags / _other_contact describe
        self._contacts_step: tuple | None = None
        self._steps = 0
        self._flags: dict[str, bool] = {}
        self._other_contact = False
        # the persistent view of the contact list (built once a list of >= 2 contacts shows
        # it), the step at which it is next checked, and whether it may be used
        self._contact_view: np.ndarray | None = None
        self._contact_view_check = 0
        self._contact_view_ok = True
        # ctrl = torque / gear in actuator order; the plain copy when that is the identity
        self._unit_gears = bool(np.all(self._gear == 1.0))
        self._ctrl_identity = self._unit_gears and bool(
            np.array_equal(self._ctrl_index, np.arange(self.model.nu)))

    def _bind_views(self) -> None:
        """Views of MjData's buffers the loop reads every tick (each attribute access of
        the bindings builds a new view; the buffers live as long as ``data``)."""
        d = self.data
        self._qpos, self._qvel, self._ctrl = d.qpos, d.qvel, d.ctrl
        self._nq, self._nv = self._qpos.shape[0], self._qvel.shape[0]
        self._xfrc, self._cfrc, self._subtree_com = d.xfrc_applied, d.cfrc_ext, d.subtree_com
        self._site_xpos = d.site_xpos
        self._warning_counts = d.warning.number  # a view of the warnings' counters
        self._energy = d.energy

    def _build_model(self, robot: RobotModel, mass_scale: float, mu: float | None,
                     scene) -> mujoco.MjModel:
        """The MJCF with the scene's edits, the mass scale, the friction and the conditions'
        joint and torque limits."""
        variation = self.variation
        if scene is None and not variation.active:
            model = mujoco.MjModel.from_xml_path(str(robot.spec.mjcf_path))
        else:
            spec = mujoco.MjSpec.from_file(str(robot.spec.mjcf_path))
            if scene is not None:
                scene(spec)
            variation.edit(spec)
            model = spec.compile()
            softest = 2.0 * model.opt.timestep  # MuJoCo clamps stiffer time constants to it
            if variation.ground_time_constant_s is not None and \
                    variation.ground_time_constant_s < softest:
                raise ConfigError(f"ground_time_constant_s must be at least {softest:g} s, twice "
                                  f"the plant's {model.opt.timestep:g} s physics step (MuJoCo "
                                  f"raises a shorter contact time constant to that, so the "
                                  f"ground would not change; soft ground is longer, e.g. "
                                  f"0.02), got {variation.ground_time_constant_s!r}")
        model.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
        if mass_scale != 1.0:
            model.body_mass[1:] *= mass_scale
            model.body_inertia[1:] *= mass_scale
            _refresh_subtree_masses(model)
        if mu is not None:
            if not np.isfinite(mu) or mu <= 0:
                raise ConfigError(f"mu must be a finite number > 0 (a floor without friction "
                                  f"cannot carry the balance's horizontal forces, and MuJoCo's "
                                  f"pyramidal cone degenerates at 0; a slippery floor is e.g. "
                                  f"0.1), got {mu}")
            refuse_friction_beyond_contact((mu,), self.conditions, "mu",
                                           scene=scene is not None)
            model.geom_friction[:, 0] = mu
            if variation.friction_patch_mu is not None:  # the patch keeps its own
                patch = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM,
                                          f"{GROUND_PREFIX}friction_patch")
                model.geom_friction[patch, 0] = variation.friction_patch_mu
        if not self.conditions.joint_limits:
            model.jnt_limited[:] = 0
        if not self.conditions.torque_limits:
            model.actuator_ctrllimited[:] = 0
        return model

    def _use_corner_ground(self, robot: RobotModel) -> None:
        """The feet meet the floor through the corner springs only (the paper's ground)."""
        feet = self._is_foot_body[self.model.geom_bodyid]
        self.model.geom_contype[feet] = 0
        self.model.geom_conaffinity[feet] = 0
        corners = [name for g in robot.foot_groups
                   for name in robot.site_names[robot.group_slices[g]]]
        ground = self.conditions.ground
        self._substeps = max(ground.stable_substeps(
            self.dt, robot.group_slices[g].stop - robot.group_slices[g].start,
            float(self.model.body_mass[self._body_of_group[g]])) for g in robot.foot_groups)
        self.model.opt.timestep = self.dt / self._substeps
        self.ground = CornerSpringContact(
            self.conditions.ground, self.model,
            np.array([self.model.site(name).id for name in corners]))
        self._corner_slices: dict[str, slice] = {}  # each foot's rows of the corners
        start = 0
        for g in robot.foot_groups:
            size = robot.group_slices[g].stop - robot.group_slices[g].start
            self._corner_slices[g] = slice(start, start + size)
            start += size

    @property
    def floor_friction(self) -> float:
        """The floor geom's sliding friction coefficient (MuJoCo's contact)."""
        return float(self.model.geom_friction[self._floor, 0])

    # -- state ---------------------------------------------------------------------------

    def reset(self, q: np.ndarray, v: np.ndarray | None = None) -> None:
        """Set the state from pinocchio (q, v): ``nq`` and ``nv`` finite numbers (v None:
        at rest)."""
        nq, nv = self.robot.model.nq, self.robot.model.nv
        try:
            q = np.asarray(q, dtype=float)
            v = np.zeros(nv) if v is None else np.asarray(v, dtype=float)
        except (TypeError, ValueError):
            q = v = np.empty(0)
        if q.shape != (nq,) or v.shape != (nv,) or not (np.all(np.isfinite(q))
                                                         and np.all(np.isfinite(v))):
            raise ConfigError(f"MujocoPlant.reset takes (q, v): finite arrays of the robot's "
                              f"nq = {nq} and nv = {nv} (pinocchio's convention; v None: at "
                              f"rest), got shapes {q.shape} and {v.shape}"
                              + ("" if q.shape != (nq,) or v.shape != (nv,)
                                 else " with non-finite entries"))
        qpos, qvel = pinocchio_to_mujoco(q, v)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        mujoco.mj_forward(self.model, self.data)
        self._steps += 1  # a new contact list
        self._tick = 0
        self._push_applied = [[-1, -1] for _ in self._pushes]
        self._xfrc_dirty = False  # mj_resetData cleared xfrc_applied
        if self.ground is not None:
            self.ground.reset()

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def state(self) -> RobotState:
        """The measured state (pinocchio convention) with per-foot contact flags."""
        q, v = np.empty(self._nq), np.empty(self._nv)
        free_flyer_state_into(self._qpos, self._qvel, q, v)  # mujoco_to_pinocchio, compiled
        flags = dict(self._contacts()[0])
        if self.ground is not None:
            for g, sl in self._corner_slices.items():
                flags[g] = bool(self.ground.in_contact[sl].any())
        return RobotState(q, v, float(self.data.time), flags)

    def _contacts(self) -> tuple[dict[str, bool], bool]:
        """(per contact group, whether its body is in MuJoCo's contact list; whether a
        non-foot body touches the ground), read once per step or reset (the state and the
        contact sensing share it; a contact list recomputed otherwise, by a direct
        ``mj_forward`` at another time or with another number of contacts, is read again)."""
        d = self.data
        key = (self._steps, d.ncon, d.time)
        if self._contacts_step != key:
            geoms, ncon = self._contact_geoms()
            self._read_contact_code(contact_code(geoms, ncon, self._geom_body,
                                                 self._body_bits, self._is_ground_geom,
                                                 self._is_foot_geom), key)
        return self._flags, self._other_contact

    def _contact_geoms(self) -> tuple[np.ndarray, int]:
        """(the geom pairs of MuJoCo's contact list, at least ``ncon`` rows; ``ncon``): the
        persistent view of :func:`arena_contact_geoms` once built, the bindings' list
        otherwise; every ``CONTACT_VIEW_CHECK_STEPS`` steps the view is compared with the
        bindings' list, and dropped for good (a warning) if MuJoCo moved it."""
        d = self.data
        ncon = d.ncon
        view = self._contact_view
        if view is not None and self._steps < self._contact_view_check and ncon <= len(view):
            return view, ncon
        geoms = d.contact.geom
        if ncon >= 2 and self._contact_view_ok:
            fresh = arena_contact_geoms(geoms, d.narena)
            if view is not None and (fresh is None or fresh.__array_interface__["data"][0]
                                     != view.__array_interface__["data"][0]
                                     or fresh.strides != view.strides):
                MUJOCO_LOGGER.warning("MuJoCo's contact list moved in its arena: the plant "
                                      "reads it through the bindings from now on")
                self._contact_view_ok, fresh = False, None
            self._contact_view = fresh
            self._contact_view_check = self._steps + CONTACT_VIEW_CHECK_STEPS
        return geoms, ncon

    def _read_contact_code(self, code: int, key: tuple) -> None:
        """The contact list's code (:func:`~qpforce.sim.kernels.contact_code`) as the
        per-group flags and the non-foot contact, for the contact list ``key`` names."""
        flags = self._flags_of_code.get(code)
        if flags is None:
            flags = self._flags_of_code[code] = {
                g: bool(code & (2 << i)) for i, g in enumerate(self.groups)}
        self._flags, self._other_contact = flags, bool(code & 1)
        self._contacts_step = key

    # -- actuation -----------------------------------------------------------------------
    def add_pushes(self, pushes: list[Push]) -> None:
        """Pushes to apply; those without a body go to the robot's floating base."""
        pushes = [p.on_body(self.robot.spec.base_body) for p in pushes]
        for p in pushes:
            if p.body not in self._push_bodies:
                bid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, p.body)
                if bid < 0:
                    bodies = [self.model.body(b).name for b in range(1, self.model.nbody)]
                    raise ConfigError(f"push body {p.body!r} is not in the model; give one of "
                                      f"its bodies ({few_names(bodies)}) or None for its "
                                      f"floating base ({self.robot.spec.base_body!r})")
                if bid == 0:  # MuJoCo's world body: a force on it moves nothing
                    raise ConfigError(f"push body {p.body!r} is the world, which a force "
                                      f"cannot move; push a body of the robot (None: its "
                                      f"floating base)")
                self._push_bodies[p.body] = bid
        self._pushes.extend(pushes)
        self._push_table = [(p.start_s, p.start_s + p.duration_s, self._push_bodies[p.body],
                             np.asarray(p.force_N, dtype=float)) for p in self._pushes]
        self._push_applied += [[-1, -1] for _ in pushes]

    def push_forces(self, time_s: float) -> dict[int, np.ndarray]:
        """{body id: force} of the pushes active at ``time_s`` (:meth:`Push.active`), summed
        per body."""
        return self._active_pushes(time_s, None)

    def _active_pushes(self, time_s: float, tick: int | None) -> dict[int, np.ndarray]:
        """:meth:`push_forces`; with ``tick``, each active push records it as applied."""
        out: dict[int, np.ndarray] = {}
        for i, (start, end, push_body, force) in enumerate(self._push_table):
            if start <= time_s < end:  # Push.active
                out[push_body] = out[push_body] + force if push_body in out else force.copy()
                if tick is not None:
                    applied = self._push_applied[i]
                    if applied[0] < 0:
                        applied[0] = tick
                    applied[1] = tick + 1
        return out

    def applied_push_ticks(self) -> list[range]:
        """Per push (:attr:`pushes`' order), the ticks since the last reset the plant applied
        it on: from the first tick whose start MuJoCo's clock (a sum of time steps) reads
        within the push, which may be a tick after :meth:`Push.ticks`' (a push at 4 s acts
        from tick 4001); empty for one not reached."""
        return [range(first, end) if first >= 0 else range(0)
                for first, end in self._push_applied]

    def push_force(self, time_s: float) -> tuple[int, np.ndarray]:
        """(body id, force) of the pushes acting on the tick at ``time_s``: the force summed
        over every pushed body, the body the first of them (-1: none);
        :meth:`push_forces` gives each body's."""
        forces = self.push_forces(time_s)
        if not forces:
            return -1, np.zeros(3)
        return next(iter(forces)), np.sum(list(forces.values()), axis=0)

    def step(self, torques_Nm: np.ndarray) -> None:
        """Apply joint torques (robot joint order) and pushes, advance one time step."""
        if self._ctrl_identity:
            self._ctrl[:] = torques_Nm
        elif self._unit_gears:  # x / 1.0 is x: the permutation alone
            torques_Nm.take(self._ctrl_index, out=self._ctrl)
        else:
            self._ctrl[:] = torques_Nm[self._ctrl_index] / self._gear
        self._steps += 1
        if self._xfrc_dirty:  # only the pushes write xfrc_applied
            self._xfrc[:] = 0.0
            self._xfrc_dirty = False
        if self._push_table:
            for body, force in self._active_pushes(float(self.data.time), self._tick).items():
                self._xfrc[body, :3] = force
                self._xfrc_dirty = True
        self._tick += 1
        if self.ground is None:
            mujoco.mj_step(self.model, self.data)
            return
        for _ in range(self._substeps):  # the corner forces at every physics step
            mujoco.mj_step1(self.model, self.data)
            self.ground.apply(self.model, self.data)
            mujoco.mj_step2(self.model, self.data)

    @property
    def diverged(self) -> bool:
        """True once MuJoCo met a NaN/Inf/huge acceleration, position or velocity; it then
        resets its state to the model's defaults and warns, so what follows is not the run's
        state."""
        counts = self._warning_counts
        return bool(counts[_BADQACC] > 0 or counts[_BADQPOS] > 0 or counts[_BADQVEL] > 0)

    # -- measurements for analysis -------------------------------------------------------
    @property
    def pushes(self) -> list[Push]:
        """The pushes added to this plant (:meth:`add_pushes`)."""
        return list(self._pushes)

    def contact_measurements(self) -> tuple[dict[str, np.ndarray], np.ndarray, float, bool]:
        """Per-group contact force on the robot (world, N; hands included), the measured ZMP
        (x, y) [m] of the feet on the floor, the feet's total normal force [N], and whether
        a non-foot body touches the floor (see :meth:`measure_contacts`)."""
        forces = np.zeros((len(self.groups), 3))
        zmp, fz, other = self.measure_contacts(forces)
        return dict(zip(self.groups, forces, strict=True)), zmp, fz, other

    def measure_contacts(self, group_forces_out: np.ndarray, zmp_out: np.ndarray | None = None
                         ) -> tuple[np.ndarray, float, bool]:
        """Write each group's contact force on the robot (world, N) into ``group_forces_out``
        (len(groups), 3) and return (the measured ZMP (x, y) [m] of the feet on the floor,
        the feet's total normal force [N], whether a non-foot body touches the floor); the
        ZMP is written into ``zmp_out`` (2,) if given (MuJoCo's contact; the spring ground
        returns a new array).

        From MuJoCo's per-body external contact wrenches (``cfrc_ext`` after
        ``mj_rnePostConstraint``), the state of the last step (what a foot F/T sensor gives);
        on the spring ground, the feet's from the corner forces of the last physics step.
        """
        d = self.data
        mujoco.mj_rnePostConstraint(self.model, d)
        if self.ground is not None:
            other = self._contacts()[1]
            cfrc = self._cfrc
            for i, b in enumerate(self._group_body_list):
                group_forces_out[i] = cfrc[b, 3:]
            return self._corner_measurements(group_forces_out, other)
        zmp = np.empty(2) if zmp_out is None else zmp_out
        geoms, ncon = self._contact_geoms()
        code, fz = sense_feet_into(geoms, ncon, self._geom_body, self._body_bits,
                                   self._is_ground_geom, self._is_foot_geom, self._cfrc,
                                   self._group_bodies, self._foot_bodies, self._subtree_com,
                                   self._root_body, group_forces_out, zmp)
        self._read_contact_code(code, (self._steps, ncon, d.time))  # for state() too
        return zmp, fz, self._other_contact

    def _corner_measurements(self, group_forces: np.ndarray, other: bool
                             ) -> tuple[np.ndarray, float, bool]:
        """:meth:`measure_contacts` on the spring ground: point forces f_i at the corners
        p_i, ZMP on the floor z = 0 of their wrench (x = sum(x_i f_zi - z_i f_xi) / sum f_zi,
        y alike)."""
        forces = self.ground.forces_in_world
        points = self.data.site_xpos[self.ground.site_ids]
        for g, sl in self._corner_slices.items():
            group_forces[self.groups.index(g)] = forces[sl].sum(axis=0)
        fz = float(forces[:, 2].sum())
        if fz > 1e-6:  # the corner forces' wrench about the world origin
            zmp = zmp_of_wrench(np.zeros(3), forces.sum(axis=0),
                                np.cross(points, forces).sum(axis=0), 0.0)
        else:
            zmp = np.full(2, np.nan)
        return zmp, fz, other

    def kinetic_energy(self) -> float:
        """K = 1/2 qvel^T M qvel [J] (MuJoCo's own computation, armature included)."""
        return float(self._energy[1])

    def push_power(self, time_s: float) -> float:
        """The active pushes' power, v . f at each pushed body's CoM, summed [W]."""
        power, vel = 0.0, np.zeros(6)
        for body, force in self.push_forces(time_s).items():
            mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_BODY, body,
                                     vel, 0)
            power += float(vel[3:] @ force)
        return power

    def com(self) -> np.ndarray:
        """Whole-robot CoM (world) from MuJoCo [m]."""
        return self.data.subtree_com[1].copy()
