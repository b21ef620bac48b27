"""Scenario interface and registry: a scenario gives the initial state, the references and
the controller configuration of one of the paper's experiments."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import plugins
from ..checks import check_registry_entry
from ..control.balance import BalanceController, BalanceReference, ControllerConfig
from ..control.interface import Controller
from ..control.settings import validate_settings
from ..errors import ConfigError, QPForceError, UnknownNameError
from ..robots.spec import RobotModel
from ..sim.conditions import PlantConditions
from ..sim.plant import CONTROL_TICK_S, Push
from ..solvers.interface import Distributor


class Scenario:
    """One of the paper's experiments: the initial state, the references and the controller
    settings that :func:`qpforce.sim.loop.simulate` runs.

    A subclass sets ``name``, a frozen ``config`` dataclass and ``default_duration_s`` and
    implements :meth:`initial_state` and :meth:`reference`; every other member has a
    default here.
    """

    name: str
    config: object
    default_duration_s: float
    default_robot: str = "model1"
    camera_azimuth_deg: float | None = None
    """The video camera's azimuth [deg] (None: the video's default)."""
    steps: bool = True
    """Whether the controller may step (the walks). A scenario that does not (the squat, the
    reach, the table lean) has also fallen once the CoM's ground projection leaves the
    support by more than :data:`qpforce.sim.loop.TIP_MARGIN_M`, or the run ends with the
    capture point that far beyond it; one that may step is judged by its CoM height and its
    non-foot contacts only (what a walk's CoM does between its steps is no fall)."""

    def initial_state(self, robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) at t = 0 in pinocchio's layout."""
        raise NotImplementedError

    def use_conditions(self, conditions: PlantConditions) -> None:
        """Told the simulation conditions before anything else (:func:`~qpforce.sim.loop.
        simulate` calls it first); a scenario whose defaults depend on them (the walks' CoM
        height) sets them here. Nothing by default."""

    def reference(self, time_s: float) -> BalanceReference:
        """The references at ``time_s`` [s]."""
        raise NotImplementedError

    def controller_config(self, base: ControllerConfig) -> ControllerConfig:
        """The controller settings this scenario needs, from ``base``."""
        return base

    def make_controller(self, robot: RobotModel, distributor: Distributor,
                        config: ControllerConfig) -> Controller:
        """The controller to run (an upper layer over the balance controller for walking)."""
        return BalanceController(robot, distributor, config)

    def scene_editor(self) -> Callable | None:
        """A callable editing the plant's ``mujoco.MjSpec`` (furniture), or None."""
        return None

    def pushes(self) -> list[Push]:
        """The scenario's own pushes (its starting pushes among them)."""
        return []

    def starting_pushes(self) -> list[Push]:
        """Those of :meth:`pushes` that start the scenario (a walk's first push), which
        ``pushes=none`` leaves in place; none by default."""
        return []

    def given_nested(self, head: str, names: tuple[str, ...]) -> None:
        """Told by :func:`make_scenario` which fields ``names`` of the nested settings
        ``head`` dotted keys gave (``swc.stride_m``): a scenario that sizes those settings
        to the robot or the conditions (the walks' SWC) keeps its own for the others.
        Nothing by default."""

    def describe(self) -> dict:
        """The settings, for metrics.json."""
        from dataclasses import asdict

        return {"name": self.name, **asdict(self.config)}


@dataclass(frozen=True)
class ScenarioEntry:
    name: str
    factory: Callable[..., Scenario]
    description: str


_REGISTRY: dict[str, ScenarioEntry] = {}
plugins.track("scenario", _REGISTRY)


def register_scenario(name: str, factory: Callable[..., Scenario], description: str) -> None:
    """Register a scenario factory (a :class:`Scenario` class or a function returning one,
    taking its settings as keywords) under ``name``: a non-empty string without ``/`` or
    ``,`` (the CLI's lists and a comparison's cell folders split there); a ``ConfigError``
    otherwise."""
    check_registry_entry("scenario", name, factory, "--scenarios splits at ',', a "
                         "comparison's cell folders at '/'", "my-squat", "Scenario")
    _REGISTRY[name] = ScenarioEntry(name, factory, description)
    plugins.note_registration("scenario", name)


def available() -> list[str]:
    return sorted(_REGISTRY)


def entries() -> list[ScenarioEntry]:
    return [_REGISTRY[n] for n in available()]


def make_scenario(name: str, /, *positional, **config) -> Scenario:
    """Build a registered scenario; an error that lists the available names otherwise."""
    if positional:
        raise ConfigError(f"make_scenario takes the scenario's name and its settings by "
                          f"keyword, e.g. make_scenario('squat', duration_s=5.0), got "
                          f"{len(positional)} more positional argument(s) {positional!r:.80}")
    if not isinstance(name, str):
        raise ConfigError(f"a scenario's name must be a string, one of {', '.join(available())}; "
                          f"got {name!r:.80}")
    if name not in _REGISTRY:
        raise UnknownNameError(
            f"unknown scenario {name!r}; available scenarios: {', '.join(available())}"
            f"{plugins.unknown_hint('scenario', name)}")
    factory = _REGISTRY[name].factory
    flat = {k: v for k, v in config.items() if "." not in k}
    nested: dict[str, dict] = {}
    for key, value in config.items():
        if "." in key:
            head, _, rest = key.partition(".")
            nested.setdefault(head, {})[rest] = value
    _check_setting_names(name, factory, flat)
    try:
        if nested:  # "swc.stride_m": a field of a nested settings dataclass
            base = factory(**flat)
            for head, sub in nested.items():
                flat[head] = _replace_nested(name, base, head, sub)
        scenario = factory(**flat)
        for head, sub in nested.items():
            scenario.given_nested(head, tuple(sub))
        return scenario
    except TypeError as exc:
        raise ConfigError(f"scenario {name!r}: {exc}") from None
    except ValueError as exc:
        if isinstance(exc, QPForceError):  # the scenario's own check says what is right
            raise
        given = ", ".join(f"{k}={v!r}" for k, v in config.items()) or "no settings"
        raise ConfigError(f"scenario {name!r} could not be built with {given}: "
                          f"{type(exc).__name__}: {exc}; give each setting a value of the "
                          f"kind the scenario takes") from exc


def _check_setting_names(name: str, factory: Callable[..., Scenario], flat: dict) -> None:
    """A :class:`ConfigError` listing the scenario's settings when a key is not one."""
    import dataclasses

    if not flat:
        return
    try:
        config = factory().config
    except TypeError:  # a factory that needs a setting: its own call says what it takes
        return
    if not dataclasses.is_dataclass(config):
        return
    fields = [f.name for f in dataclasses.fields(config)]
    unknown = [k for k in flat if k not in fields]
    if unknown:
        raise ConfigError(f"scenario {name!r} has no setting {unknown[0]!r}; its settings: "
                          f"{', '.join(fields)}")


def _replace_nested(name: str, scenario: Scenario, head: str, sub: dict):
    import dataclasses

    current = getattr(scenario.config, head, None)
    if current is None:  # unset (sized to the robot): the scenario's own default then
        current = getattr(scenario, head, None)
    if current is None or not dataclasses.is_dataclass(current):
        raise ConfigError(f"scenario {name!r} has no nested settings {head!r} (a dotted key "
                          f"names a field of a settings group, e.g. swc.stride_m)")
    fields = [f.name for f in dataclasses.fields(current)]
    unknown = [k for k in sub if k not in fields]
    if unknown:
        raise ConfigError(f"scenario {name!r}: {head} has no setting {unknown[0]!r}; its "
                          f"settings: {', '.join(fields)}")
    new = dataclasses.replace(current, **sub)
    validate_config(new)
    return new


def validate_config(config) -> None:
    """A scenario config's fields checked (:func:`~qpforce.control.settings.validate_settings`:
    finite numbers, bools, the class's ``NONNEGATIVE`` fields >= 0), its default duration
    > 0 and its frequencies below the shipped robots' Nyquist frequency
    (:func:`refuse_aliased_frequencies`)."""
    validate_settings(config)
    duration = getattr(config, "duration_s", None)
    if duration is not None and duration <= 0:
        raise ConfigError(f"{type(config).__name__}.duration_s (the default run length) must "
                          f"be > 0 [s], got {duration!r}")
    refuse_aliased_frequencies(config)


def refuse_aliased_frequencies(config, dt_s: float = CONTROL_TICK_S) -> None:
    """A ``ConfigError`` for a field ``*frequency_hz`` of the scenario config ``config`` at or
    above the Nyquist frequency 1 / (2 ``dt_s``) of a control tick: sampled once a tick, such
    a reference aliases to another (or to none), and far beyond it (1e154 Hz) its
    derivatives overflow to inf and NaN. A config checks itself at the shipped robots' tick
    (:data:`~qpforce.sim.plant.CONTROL_TICK_S`), ``simulate`` again at its plant's."""
    import dataclasses

    if not dataclasses.is_dataclass(config):
        return
    nyquist = 0.5 / dt_s
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if f.name.endswith("frequency_hz") and isinstance(value, (int, float)) \
                and value >= nyquist:
            raise ConfigError(f"{type(config).__name__}.{f.name} = {value:g} Hz is at or above "
                              f"the control rate's Nyquist frequency ({nyquist:g} Hz at "
                              f"{dt_s * 1e3:g} ms a tick): give a frequency well below it")


def refuse_still_sine(config, frequency: str, amplitude: str, example: str) -> None:
    """A ``ConfigError`` when ``config``'s ``frequency`` field is 0 while its ``amplitude``
    field is not (None: the robot's default, not 0): sin(0) holds the reference still, so
    the amplitude would change nothing; ``example`` is the default frequency, as text."""
    if getattr(config, frequency) == 0 and getattr(config, amplitude) != 0:
        raise ConfigError(f"{type(config).__name__}.{frequency} must be > 0 [Hz] ({example} by "
                          f"default): at 0 the sinusoid stays at its start and {amplitude} "
                          f"would change nothing; {amplitude}=0 holds it still")


def smoothstep(t: float, t0: float, ramp_s: float) -> tuple[float, float, float]:
    """C2 ramp 0 -> 1 over [t0, t0 + ramp_s]: value, first and second derivatives."""
    if ramp_s <= 0:
        return (1.0, 0.0, 0.0) if t >= t0 else (0.0, 0.0, 0.0)
    s = (t - t0) / ramp_s
    if s <= 0:
        return 0.0, 0.0, 0.0
    if s >= 1:
        return 1.0, 0.0, 0.0
    v = s**3 * (10 - 15 * s + 6 * s * s)
    d1 = 30 * s * s * (1 - s) ** 2 / ramp_s
    try:
        d2 = 60 * s * (1 - s) * (1 - 2 * s) / ramp_s**2
    except OverflowError:  # a ramp over 1e154 s: its second derivative is 0 to the last bit
        d2 = 0.0
    return v, d1, d2


def ramped_sine(t: float, amplitude: float, frequency_hz: float, t0: float,
                ramp_s: float, envelope: tuple[float, float, float] | None = None
                ) -> tuple[float, float, float]:
    """a(t) sin(w (t - t0)) with the amplitude ramped in smoothly; value, d/dt, d2/dt2.
    ``envelope``: ``smoothstep(t, t0, ramp_s)`` if the caller has it (sines sharing a ramp)."""
    e, de, dde = smoothstep(t, t0, ramp_s) if envelope is None else envelope
    if t <= t0:
        return 0.0, 0.0, 0.0
    w = 2 * math.pi * frequency_hz
    phase = w * (t - t0)
    s, c = math.sin(phase), math.cos(phase)  # libm's, as np.sin / np.cos on a float64
    value = amplitude * e * s
    d1 = amplitude * (de * s + e * w * c)
    d2 = amplitude * (dde * s + 2 * de * w * c - e * w * w * s)
    return value, d1, d2
