"""A comparison grid: scenarios x distributors x seeds x optional settings, friction and push
sweeps.

Every cell is a frozen :class:`Cell`; its ``key`` (a hash of its config) names its result, so
a rerun finds what is already done.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

from .. import plugins, robots
from ..checks import (
    check_distributors,
    check_sequence,
    expect_type,
    is_integer,
    is_real,
    refuse_repeats,
    sorted_pairs,
)
from ..control.gains import gain_preset
from ..control.settings import known_fields
from ..errors import ConfigError
from ..robots.description import description_digest
from ..scenarios import make_scenario
from ..sim.conditions import PlantConditions, refuse_friction_beyond_contact, registered_name
from ..sim.plant import CONTROL_TICK_S, MujocoPlant, Push

_SETTINGS_EXAMPLE = "(('swc.placement', 'capture-point'),)"


def _normalize(config, owner: str) -> None:
    """A :class:`Cell`'s or :class:`Grid`'s conditions as their registered name, its settings
    and distributor options as sorted pairs; ``owner`` names it in the errors."""
    object.__setattr__(config, "conditions",
                       registered_name(config.conditions, f"{owner} conditions"))
    for name, example in (("settings", _SETTINGS_EXAMPLE),
                          ("distributor_options", "(('faces', 8),)")):
        object.__setattr__(config, name, sorted_pairs(f"{owner} {name}",
                                                      getattr(config, name), example))


@dataclass(frozen=True)
class Cell:
    """One run: a scenario with one distributor (or controller) under one condition.

    Attributes:
        scenario, distributor: registry names (``distributor`` may be ``tsid`` for the peer
            baseline controller, or ``name/backend``).
        seed: 0 is the nominal run; k > 0 perturbs the initial base and joint velocities
            (N(0, 0.02 m/s), N(0, 0.05 rad/s)) and the plant masses (x U(0.97, 1.03)).
        mu: ground friction (plant and controller); None = the model's (1.0).
        push: an extra push (on the floating base unless it names a body), or None.
        duration_s: None = the scenario's default.
        gains: gain preset name.
        robot: robot name.
        conditions: simulation conditions (:mod:`qpforce.sim.conditions`), ``realistic`` or
            ``paper``; registered :class:`~qpforce.sim.conditions.PlantConditions` are
            kept as their name.
        settings: the scenario's settings, (name, value) pairs as ``make_scenario`` takes
            them (e.g. ``(("swc.placement", "capture-point"),)``); kept sorted.
        distributor_options: the distributor's options, (name, value) pairs; kept sorted.
    """

    scenario: str
    distributor: str
    seed: int = 0
    mu: float | None = None
    push: Push | None = None
    duration_s: float | None = None
    gains: str = "paper"
    robot: str = "model1"
    conditions: str = "realistic"
    settings: tuple[tuple[str, object], ...] = ()
    distributor_options: tuple[tuple[str, object], ...] = ()

    def __post_init__(self) -> None:
        """The settings and options as sorted pairs; the numbers and the push checked (a
        cell given by hand, as a grid's ``extra``, ran into numpy's "expected non-negative
        integer" for ``seed=-1``); the names are
        strings (a distributor given as a number stopped the key with an ``AttributeError``),
        which the :class:`Grid` or the run look up; the conditions and the friction are
        checked as the grid checks them (an unknown name or mu = 6 on MuJoCo's contact was
        an error row of the run)."""
        for name, example in (("scenario", "'squat'"), ("distributor", "'pinv'"),
                              ("gains", "'paper'"), ("robot", "'model1' or 'my_robot.toml'")):
            expect_type(getattr(self, name), str, f"a cell's {name}", f"a name, e.g. {example}")
        _normalize(self, "a cell's")
        if not is_integer(self.seed) or self.seed < 0:
            raise ConfigError(f"a cell's seed must be an integer >= 0 (0 is the nominal run), "
                              f"got {self.seed!r}")
        if self.mu is not None and (not is_real(self.mu) or not math.isfinite(self.mu)
                                    or self.mu <= 0):
            raise ConfigError(f"a cell's mu must be a finite number > 0 (None: the model's), "
                              f"got {self.mu!r}")
        if self.mu is not None:
            refuse_friction_of_scenarios((self.mu,), self.conditions, (self.scenario,),
                                         "a cell's mu", self.settings)
        if self.push is not None and not isinstance(self.push, Push):
            raise ConfigError(f"a cell's push must be a Push or None, got {self.push!r}")
        d = self.duration_s
        if d is not None and (not is_real(d) or not math.isfinite(d) or d < CONTROL_TICK_S):
            raise ConfigError(f"a cell's duration must be a finite number of at least one "
                              f"control tick ({CONTROL_TICK_S:g} s; None: the scenario's), "
                              f"got {d!r}")
        # as Python's int and float: numpy's (seeds=tuple(np.arange(3))) stopped the key's
        # JSON with a TypeError, and mu=1 and mu=1.0 were two keys of one cell
        object.__setattr__(self, "seed", int(self.seed))
        for name in ("mu", "duration_s"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, float(getattr(self, name)))

    def config(self) -> dict:
        d = asdict(self)
        d["push"] = None if self.push is None else asdict(self.push)
        if d["push"] is not None and d["push"]["body"] is None:  # the base: keys as before
            d["push"]["body"] = "pelvis"
        if self.conditions == "realistic":  # keys of realistic cells as before the field
            del d["conditions"]
        for name in ("settings", "distributor_options"):  # keys as before the fields
            if not d[name]:
                del d[name]
        if Path(self.robot).suffix in (".toml", ".xml", ".urdf") and \
                self.robot not in robots.available():
            # a described robot by its files' content: an edited description or model is a
            # new cell, not the last results read back as done
            d["robot_files_sha1"] = description_digest(self.robot)
        sources = {kind: digest for kind, name in (
            ("scenario", self.scenario), ("distributor", self.distributor.split("/")[0]))
            if (digest := plugins.source_digest(kind, name))}
        if sources:  # a plugin's entry by its source: an edited plugin is a new cell
            d["plugin_sources_sha1"] = sources
        return d

    @property
    def key(self) -> str:
        """Stable id: readable prefix + hash of the full config."""
        blob = json.dumps(self.config(), sort_keys=True).encode()
        digest = hashlib.sha1(blob).hexdigest()[:10]
        name = f"{self.scenario}__{self.distributor.replace('/', '_').replace(':', '-')}"
        return f"{name}__s{self.seed}__{digest}"


@known_fields
@dataclass(frozen=True)
class Grid:
    """The cartesian product of the axes, in a stable order (scenarios, distributors, seeds,
    variants, mus, pushes; the last varies fastest). The axes and names are checked when the
    grid is built (a distributor through the solvers' registry, ``tsid`` aside); ``extra``
    cells run as they are given.

    ``settings`` go to every cell; ``variants`` is an axis of settings (``compare --vary``):
    each variant is settings as ``settings`` are given (pairs or a dict), and each cell runs
    with the grid's settings and one variant's, e.g. ``variants=((("squat_amplitude_m",
    0.0),), (("squat_amplitude_m", 0.03),))``; ``()``, the default, is no axis (the cells of
    the grid's settings alone, keyed as before the field). A variant gives no setting that
    ``settings`` gives."""

    scenarios: tuple[str, ...]
    distributors: tuple[str, ...]
    seeds: tuple[int, ...] = (0,)
    mus: tuple[float | None, ...] = (None,)
    pushes: tuple[Push | None, ...] = (None,)
    duration_s: float | None = None
    gains: str = "paper"
    robot: str | None = None  # None: each scenario's own robot (model1; model2 for table-lean)
    extra: tuple[Cell, ...] = field(default_factory=tuple)
    conditions: str = "realistic"  # or registered PlantConditions, kept as their name
    settings: tuple[tuple[str, object], ...] = ()  # every scenario's (make_scenario's)
    distributor_options: tuple[tuple[str, object], ...] = ()  # every distributor's
    variants: tuple[tuple[tuple[str, object], ...], ...] = ()  # a settings axis; (): none

    def __post_init__(self) -> None:
        _normalize(self, "the grid's")
        object.__setattr__(self, "variants", _checked_variants(self.variants, self.settings))
        check_sequence("the grid's scenarios", self.scenarios, "scenario names", "('squat',)",
                       lambda name: isinstance(name, str))
        check_sequence("the grid's seeds", self.seeds, "integers >= 0 (0 is the nominal run)",
                       "(0,) or tuple(range(3))", lambda seed: is_integer(seed) and seed >= 0)
        check_sequence("the grid's mus", self.mus, "friction coefficients, finite numbers > 0 "
                       "or None (the model's)", "(None,) or (1.0, 0.3)",
                       lambda mu: mu is None or (is_real(mu) and math.isfinite(mu) and mu > 0))
        check_sequence("the grid's pushes", self.pushes, "Push or None (no push)",
                       "(None,) or (Push(3.0, (300.0, 0.0, 0.0), 0.1),)",
                       lambda push: push is None or isinstance(push, Push))
        d = self.duration_s
        if d is not None and (not is_real(d) or not math.isfinite(d) or d < CONTROL_TICK_S):
            raise ConfigError(f"the grid's duration must be a finite number > 0 [s], at "
                              f"least one control tick ({CONTROL_TICK_S:g} s; None: each "
                              f"scenario's own), got {d!r}")
        if not isinstance(self.extra, (tuple, list)) \
                or not all(isinstance(c, Cell) for c in self.extra):
            raise ConfigError(f"the grid's extra cells must be a tuple of Cell, e.g. "
                              f"(Cell('squat', 'pinv', seed=5),), got {self.extra!r}")
        # the names, before any cell runs
        gain_preset(self.gains)
        if self.robot is not None:
            robots.get_spec(self.robot)
        every = self.cell_settings()  # the settings of the cells: the grid's and a variant's
        for settings in every:
            refuse_friction_of_scenarios(self.mus, self.conditions, self.scenarios,
                                         "the grid's friction coefficients", settings)
        check_distributors("the grid's distributors", self.distributors,
                           dict(self.distributor_options), baselines=("tsid",))
        if self.distributor_options and "tsid" in self.distributors:
            raise ConfigError("the grid's distributor options go to every distributor, but "
                              "the TSID baseline is a controller without options: run it in "
                              "a grid of its own")
        for settings in every:  # the settings each scenario is given, before any cell
            for name in self.scenarios:
                make_scenario(name, **dict(settings))
        robot_names = {self.robot or _default_robot(s, settings)
                       for s in self.scenarios for settings in every}
        if self.distributor_options:  # a normal-force bound no foot of a robot carries
            from .. import solvers
            from ..control.balance import check_distributor_point_bound

            for robot in sorted(robot_names):
                for name in self.distributors:
                    check_distributor_point_bound(
                        robots.load(robot), solvers.make(name, **dict(self.distributor_options)))
        for axis in ("scenarios", "distributors", "seeds", "mus", "pushes"):
            refuse_repeats(f"the grid's {axis}", tuple(getattr(self, axis)))
        refuse_model_mu_repeats("the grid's mus", self.mus, robot_names, self.conditions)
        check_push_bodies("the grid's pushes", self.pushes, robot_names, self.conditions)

    def cell_settings(self) -> tuple[tuple[tuple[str, object], ...], ...]:
        """The settings the grid's cells run with, as sorted pairs: the grid's merged with
        each variant's, in the variants' order; the grid's alone without variants."""
        return tuple(sorted_pairs("the grid's settings", self.settings + variant,
                                  _SETTINGS_EXAMPLE) for variant in self.variants or ((),))

    def cells(self) -> list[Cell]:
        out = [Cell(s, d, seed, mu, push, self.duration_s, self.gains,
                    self.robot or _default_robot(s, settings), self.conditions, settings,
                    self.distributor_options)
               for s, d, seed, settings, mu, push in itertools.product(
                   self.scenarios, self.distributors, self.seeds, self.cell_settings(),
                   self.mus, self.pushes)]
        return out + list(self.extra)


def _checked_variants(variants, settings: tuple[tuple[str, object], ...]
                      ) -> tuple[tuple[tuple[str, object], ...], ...]:
    """A grid's ``variants`` as sorted pairs each (:func:`~qpforce.checks.sorted_pairs`); a
    ``ConfigError`` unless they are a tuple of settings, none given twice and none giving a
    setting that the grid's ``settings`` (every cell's) give."""
    example = "((('swc.placement', 'mirror'),), (('swc.placement', 'capture-point'),))"
    if not isinstance(variants, (tuple, list)):
        raise ConfigError(f"the grid's variants must be a tuple of settings, one per value "
                          f"of the axis, e.g. {example} (() for none), got {variants!r:.80}")
    if variants and all(isinstance(v, (tuple, list)) and len(v) == 2 and isinstance(v[0], str)
                        for v in variants):  # pairs: one variant's settings, not variants
        raise ConfigError(f"the grid's variants are settings, each a tuple of pairs or a "
                          f"dict, not pairs: write each pair in a tuple of its own, e.g. "
                          f"{example}; got {variants!r:.80}")
    out = tuple(sorted_pairs(f"the grid's variant {i}", variant, _SETTINGS_EXAMPLE)
                for i, variant in enumerate(variants))
    refuse_repeats("the grid's variants", tuple(dict(variant) for variant in out))
    fixed = {name for name, _ in settings}
    both = sorted(fixed & {name for variant in out for name, _ in variant})
    if both:
        raise ConfigError(f"the grid's settings and its variants both give {', '.join(both)}: "
                          f"the settings go to every cell, a variant to its own cells; give "
                          f"{both[0]} in the variants alone, with its value in each")
    return out


def refuse_friction_of_scenarios(mus: tuple[float | None, ...],
                                 conditions: str | PlantConditions,
                                 scenarios: tuple[str, ...], what: str,
                                 settings: tuple[tuple[str, object], ...] = ()) -> None:
    """A ``ConfigError`` for a friction of ``mus`` that MuJoCo's contact does not take where
    the runs of ``scenarios`` (with ``settings``) meet it: the feet (unless the corner
    springs of ``conditions``) and a scene's furniture (the table-lean's table) under any
    conditions; :func:`~qpforce.sim.conditions.refuse_friction_beyond_contact` names
    ``what``."""
    refuse_friction_beyond_contact(mus, conditions, what)
    for name in scenarios:
        # furniture: MuJoCo's contact
        if make_scenario(name, **dict(settings)).scene_editor() is not None:
            refuse_friction_beyond_contact(mus, conditions, f"{what} with {name}", scene=True)


def refuse_model_mu_repeats(what: str, mus: tuple[float | None, ...], robot_names: set[str],
                            conditions: str) -> None:
    """The model's friction (None in ``mus``) counted as the friction it runs with: a
    ``ConfigError`` if a number given beside it is the same cell, the plant model's friction
    at the feet (and the controller's default mu) for one of the grid's robots; under the
    paper's corner ground without a friction bound None is a cell of its own."""
    if None not in mus or len(mus) < 2:
        return
    from ..control.balance import ControllerConfig
    from ..sim.loop import plant_friction

    for name in sorted(robot_names):
        model = plant_friction(MujocoPlant(robots.load(name), conditions=conditions), None)
        if model == ControllerConfig().mu:  # else the controller's mu tells them apart
            refuse_repeats(what, tuple(model if m is None else m for m in mus),
                            f" ('model' is {name}'s friction, {model:g})")


def check_push_bodies(what: str, pushes: tuple[Push | None, ...], robot_names: set[str],
                      conditions: str) -> None:
    """A ``ConfigError`` before any cell runs if a push names a body that one of the grid's
    robots lacks (each cell would be recorded with that error, after the others had run)."""
    named = [p for p in pushes if p is not None and p.body is not None]
    if not named:
        return
    for name in sorted(robot_names):
        try:
            MujocoPlant(robots.load(name), conditions=conditions).add_pushes(named)
        except ConfigError as exc:
            raise ConfigError(f"{what} on robot {name}: {exc}") from None


def _default_robot(scenario: str, settings: tuple[tuple[str, object], ...] = ()) -> str:
    return make_scenario(scenario, **dict(settings)).default_robot
