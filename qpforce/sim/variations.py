"""How the simulated plant differs from the controller's model and from flat, rigid ground.

A :class:`PlantVariation` edits the plant's MuJoCo model only (the controller keeps its own
pinocchio model of the MJCF as shipped), as seeded-free, exactly reproducible changes:

- **model errors**: the heaviest body's centre of mass shifted (a payload off-centre), every
  body's rotational inertia scaled (the plant's mass: ``simulate(plant_mass_scale=...)``);
- **ground**: the floor tilted about the world y axis (the robot starts standing on it, its
  whole initial pose rotated with the floor), a step up or down across the walking direction,
  a strip of floor with another friction coefficient, soft ground (a longer contact time
  constant than the MJCF's 4 ms).

Geometry added for the ground is named ``ground_*``; the plant counts contacts with it as
contacts with the floor (a fall is still a non-foot body on the ground).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import mujoco
import numpy as np
import pinocchio as pin

from ..checks import is_real
from ..control.settings import known_fields
from ..errors import ConfigError

GROUND_PREFIX = "ground_"
_HALF_EXTENT_M = 20.0  # of the added ground geometry (the floor plane's size)


MAX_COM_OFFSET_M = 0.5
"""The largest shift of the heaviest body's CoM a plant variation takes [m]."""
MODEL_SCALE_RANGE = (0.1, 10.0)
"""The plant's mass or inertia scale a variation takes (a model error, not another robot: the
robustness sweeps go from 0.6 to 3); beyond it the plant is a different machine, whose
contacts and joints MuJoCo's step no longer resolves at the MJCF's time step."""


def check_model_scale(name: str, value) -> float:
    """``value`` as a float within :data:`MODEL_SCALE_RANGE`, else a ConfigError naming
    ``name`` and the range."""
    low, high = MODEL_SCALE_RANGE
    if not is_real(value) or not math.isfinite(value) or not low <= value <= high:
        raise ConfigError(f"{name} must be a finite number in [{low:g}, {high:g}] (a model "
                          f"error, not another robot; the robustness sweeps go from 0.6 to 3), "
                          f"got {value!r}")
    return float(value)


MAX_MUJOCO_FRICTION = 5.0
"""The largest friction coefficient MuJoCo's pyramidal contact is given: beyond it the
pyramid's edges lie almost in the floor and the contact loses its normal stiffness (Model I
standing: the squat's CoM error 9.5 mm at 5, 16.5 at 8, and at 10 the feet sink 45 mm and
the robot falls within 0.1 s). A floor that never slips is the paper's corner ground
(``conditions="paper"``, no friction bound)."""


MIN_MUJOCO_FRICTION = 1e-3
"""The smallest friction coefficient MuJoCo's pyramidal contact is given: below it the
pyramid's edges close onto the normal and the contact loses its normal stiffness too (Model I
standing in the squat: CoM error 3.3 mm at 1e-3, at 1e-4 the CoM sinks 8 cm and the robot
tips within 1 s, at 1e-5 the simulation diverges). A floor of ice is about 0.02."""


@known_fields
@dataclass(frozen=True)
class PlantVariation:
    """The plant's differences from the controller's model and from flat ground (defaults:
    none).

    Attributes:
        com_offset_m: (x, y, z) shift of the heaviest body's CoM, in that body's frame [m].
        inertia_scale: every body's rotational inertia times this (in [0.1, 10]).
        slope_deg: the floor's tilt about the world y axis, uphill toward +x [deg], |.| < 30
            (not with a step or a friction patch: they are level slabs).
        step_height_m: the floor beyond ``step_x_m`` raised (> 0) or lowered (< 0) [m].
        step_x_m: where the step is, world x [m] (a step up ahead of the feet at the start:
            checked by :meth:`initial_state`).
        friction_patch_mu: friction coefficient of a 1 mm raised strip of floor (None: none).
        friction_patch_x_m: the strip's (start, end) along world x [m], wholly on one side of a
            step (it lies on the floor's height there).
        ground_time_constant_s: the floor's contact time constant (soft ground) [s] (None:
            the MJCF's; at least twice the plant's physics step, which MuJoCo clamps it to).
    """

    com_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia_scale: float = 1.0
    slope_deg: float = 0.0
    step_height_m: float = 0.0
    step_x_m: float = 0.5
    friction_patch_mu: float | None = None
    friction_patch_x_m: tuple[float, float] = (0.3, 1.3)
    ground_time_constant_s: float | None = None

    def __post_init__(self) -> None:
        def number(name: str, value) -> float:
            if not is_real(value) or not math.isfinite(value):
                raise ConfigError(f"{name} must be a finite number, got {value!r}")
            return float(value)

        offset = tuple(self.com_offset_m) if np.ndim(self.com_offset_m) == 1 else ()
        if len(offset) != 3:
            raise ConfigError(f"com_offset_m must be (x, y, z) [m], got {self.com_offset_m!r}")
        object.__setattr__(self, "com_offset_m", tuple(number("com_offset_m", v) for v in offset))
        if math.hypot(*self.com_offset_m) > MAX_COM_OFFSET_M:
            raise ConfigError(f"com_offset_m must be within {MAX_COM_OFFSET_M:g} m of the body's "
                              f"CoM (a model error, not another robot; the sweeps go to 0.1 m), "
                              f"got {self.com_offset_m!r}")
        check_model_scale("inertia_scale", self.inertia_scale)
        if abs(number("slope_deg", self.slope_deg)) >= 30:
            raise ConfigError(f"slope_deg must be within (-30, 30) deg, got {self.slope_deg!r}")
        if abs(number("step_height_m", self.step_height_m)) > 0.2:
            raise ConfigError(f"step_height_m must be within +-0.2 m, got {self.step_height_m!r}")
        number("step_x_m", self.step_x_m)
        if self.friction_patch_mu is not None and not MIN_MUJOCO_FRICTION <= number(
                "friction_patch_mu", self.friction_patch_mu) <= MAX_MUJOCO_FRICTION:
            raise ConfigError(f"friction_patch_mu must be in [{MIN_MUJOCO_FRICTION:g}, "
                              f"{MAX_MUJOCO_FRICTION:g}] (MuJoCo's friction cone loses its "
                              f"normal stiffness outside), got {self.friction_patch_mu!r}")
        patch = tuple(self.friction_patch_x_m) if np.ndim(self.friction_patch_x_m) == 1 else ()
        if len(patch) != 2 or number("friction_patch_x_m", patch[0]) >= number(
                "friction_patch_x_m", patch[1]):
            raise ConfigError(f"friction_patch_x_m must be (start, end) with start < end [m], "
                              f"got {self.friction_patch_x_m!r}")
        object.__setattr__(self, "friction_patch_x_m", tuple(float(v) for v in patch))
        if self.ground_time_constant_s is not None and number(
                "ground_time_constant_s", self.ground_time_constant_s) <= 0:
            raise ConfigError(f"ground_time_constant_s must be > 0 s, got "
                              f"{self.ground_time_constant_s!r}")
        self._check_floor_features()

    def _check_floor_features(self) -> None:
        """The step and the friction patch are level slabs: refused on a slope (they would be
        buried uphill and float downhill), and a patch must lie on one side of a step (it
        is laid on the floor's height there)."""
        features = [name for name, on in (("step_height_m", bool(self.step_height_m)), (
            "friction_patch_mu", self.friction_patch_mu is not None)) if on]
        if self.slope_deg and features:
            raise ConfigError(f"slope_deg cannot be combined with {' or '.join(features)}: the "
                              f"step and the friction patch are level slabs, which a tilted "
                              f"floor would bury or leave floating; vary one at a time")
        start, end = self.friction_patch_x_m
        if len(features) == 2 and start < self.step_x_m < end:
            raise ConfigError(f"the friction patch over x = {start:g}..{end:g} m spans the step "
                              f"at x = {self.step_x_m:g} m: give friction_patch_x_m wholly "
                              f"before or beyond step_x_m (it lies on the floor there)")

    @classmethod
    def from_settings(cls, settings: dict) -> PlantVariation:
        """From ``KEY=VALUE`` settings (the CLI's ``--plant``); unknown keys list the valid."""
        valid = [f.name for f in fields(cls)]
        unknown = sorted(set(settings) - set(valid))
        if unknown:
            raise ConfigError(f"unknown plant variation {unknown[0]!r}; variations: "
                              f"{', '.join(valid)}")
        for where, thing, what in (("step_x_m", "step", "step_height_m"),
                                   ("friction_patch_x_m", "friction patch", "friction_patch_mu")):
            if where in settings and not settings.get(what):
                raise ConfigError(f"{where} places the {thing}; give {what} too (alone it "
                                  f"changes nothing)")
        return cls(**settings)

    @property
    def active(self) -> bool:
        return self != PlantVariation()

    def describe(self) -> dict:
        return asdict(self)

    # -- applied to the plant -------------------------------------------------------------
    def ground_changes(self) -> list[str]:
        """The settings that change the floor (not the robot) and are set."""
        return [name for name, value in (
            ("slope_deg", self.slope_deg), ("step_height_m", self.step_height_m),
            ("friction_patch_mu", self.friction_patch_mu),
            ("ground_time_constant_s", self.ground_time_constant_s))
            if value is not None and value != 0.0]

    def edit(self, spec: mujoco.MjSpec) -> None:
        """Apply the variation to the plant's ``spec`` before it is compiled."""
        bodies = [b for b in spec.bodies if b.name != "world"]
        if any(self.com_offset_m):
            heaviest = max(bodies, key=lambda b: b.mass)
            heaviest.ipos = np.asarray(heaviest.ipos) + np.asarray(self.com_offset_m)
        if self.inertia_scale != 1.0:
            for body in bodies:
                body.inertia = np.asarray(body.inertia) * self.inertia_scale
                if np.all(np.isfinite(body.fullinertia)):
                    body.fullinertia = np.asarray(body.fullinertia) * self.inertia_scale
        floor = spec.geom("floor")
        if self.ground_time_constant_s is not None:
            floor.solref = [self.ground_time_constant_s, 1.0]
            floor.priority = 1  # the floor's contact parameters, not a mix with the sole's
        if self.slope_deg:
            floor.quat = self.slope_rotation_quat_wxyz()
        if self.step_height_m:
            self._add_step(spec, floor)
        if self.friction_patch_mu is not None:
            start, end = self.friction_patch_x_m
            # on the floor where it lies: beyond a step, the step's height (up or down)
            z = self.step_height_m if self.step_height_m and start >= self.step_x_m else 0.0
            spec.worldbody.add_geom(
                name=f"{GROUND_PREFIX}friction_patch", type=mujoco.mjtGeom.mjGEOM_BOX,
                pos=[0.5 * (start + end), 0.0, z], size=[0.5 * (end - start), 2.0, 0.001],
                friction=[self.friction_patch_mu, *list(floor.friction)[1:]],
                solref=floor.solref, priority=2, rgba=[0.3, 0.5, 0.8, 1.0])

    def _add_step(self, spec: mujoco.MjSpec, floor) -> None:
        """A step up: a slab beyond ``step_x_m``; a step down: the floor lowered and a slab at
        z = 0 before it."""
        h = self.step_height_m
        if h > 0:
            x0, x1, top = self.step_x_m, self.step_x_m + 2 * _HALF_EXTENT_M, h
        else:
            x0, x1, top = self.step_x_m - 2 * _HALF_EXTENT_M, self.step_x_m, 0.0
            floor.pos = [0.0, 0.0, h]
        thickness = 0.5
        spec.worldbody.add_geom(
            name=f"{GROUND_PREFIX}step", type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[0.5 * (x0 + x1), 0.0, top - 0.5 * thickness],
            size=[0.5 * (x1 - x0), _HALF_EXTENT_M, 0.5 * thickness],
            friction=floor.friction, solref=floor.solref, priority=floor.priority,
            rgba=[0.6, 0.6, 0.6, 1.0])

    @staticmethod
    def _sole_x_m(robot, q: np.ndarray) -> list[float]:
        """World x [m] of the feet's contact sites at configuration ``q`` (pinocchio)."""
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, q)
        return [float(data.oMf[robot.frame_id(site)].translation[0])
                for g in robot.foot_groups for site in robot.spec.contact_groups[g]]

    def features_away_from_feet(self, robot, q: np.ndarray) -> list[str]:
        """The settings of floor features that the soles at ``q`` do not stand on or over:
        a step (``step_height_m``) beyond them, a friction patch (``friction_patch_mu``)
        that none of them is over. A robot that does not walk never meets these."""
        x = self._sole_x_m(robot, q)
        away = []
        if self.step_height_m and self.step_x_m > max(x):
            away.append("step_height_m")
        start, end = self.friction_patch_x_m
        if self.friction_patch_mu is not None and not any(start <= xi <= end for xi in x):
            away.append("friction_patch_mu")
        return away

    def _check_step_ahead_of_feet(self, robot, q: np.ndarray) -> None:
        """The floor rises at ``step_x_m``: the soles must start before it."""
        x = self._sole_x_m(robot, q)
        if self.step_x_m <= max(x):
            raise ConfigError(
                f"step_x_m = {self.step_x_m:g} m puts the step up under or behind the feet, "
                f"whose soles span x = {min(x):.3f} to {max(x):.3f} m at the start (they would "
                f"start inside it); the floor rises at step_x_m, so give a step_x_m beyond "
                f"{max(x):.3f} m")

    def slope_rotation_quat_wxyz(self) -> list[float]:
        """The floor's rotation about world y (uphill toward +x: a negative pitch)."""
        half = -0.5 * math.radians(self.slope_deg)
        return [math.cos(half), 0.0, math.sin(half), 0.0]

    def initial_state(self, robot, q: np.ndarray) -> np.ndarray:
        """The scenario's initial configuration (pinocchio) on the tilted floor: the pelvis
        kept upright, each ankle pitched by the slope (the legs' sagittal chains) so that the
        soles lie flat on it, the robot lowered or raised onto it. A step up must lie ahead
        of the soles (a ``ConfigError`` otherwise: the feet would start inside the slab); a
        step down under or behind them starts them over the drop, in the air, as asked."""
        if self.step_height_m > 0:
            self._check_step_ahead_of_feet(robot, q)
        if not self.slope_deg:
            return q
        model, data = robot.model, robot.model.createData()
        w, x, y, z = self.slope_rotation_quat_wxyz()
        tilt = pin.Quaternion(w, x, y, z).toRotationMatrix()
        foot = robot.frame_id(robot.spec.contact_bodies[robot.foot_groups[0]])
        pin.framesForwardKinematics(model, data, q)
        wanted = tilt @ data.oMf[foot].rotation  # the sole turned with the floor
        angle = math.radians(self.slope_deg)
        best, best_error = q, math.inf
        for sign in (1.0, -1.0):  # the ankle's axis direction is the robot's own
            candidate = q.copy()
            for _, _, ankle in robot.spec.sagittal_chains.values():
                candidate[robot.q_index(ankle)] += sign * angle
            pin.framesForwardKinematics(model, data, candidate)
            error = float(np.linalg.norm(pin.log3(data.oMf[foot].rotation @ wanted.T)))
            if error < best_error:
                best, best_error = candidate, error
        pin.framesForwardKinematics(model, data, best)
        normal = tilt[:, 2]  # the floor through the origin: normal . p = 0
        corners = np.array([data.oMf[robot.frame_id(site)].translation
                            for g in robot.foot_groups for site in robot.spec.contact_groups[g]])
        out = best.copy()
        out[2] -= float(np.mean(corners @ normal)) / normal[2]
        return out
