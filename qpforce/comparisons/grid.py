"""A comparison grid: scenarios x distributors x seeds x optional friction and push sweeps.

Every cell is a frozen :class:`Cell`; its ``key`` (a hash of its config) names its result, so
a rerun finds what is already done.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ..checks import is_real
from ..control.settings import known_fields
from ..errors import ConfigError
from ..sim.plant import CONTROL_TICK_S, Push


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
            ``paper``.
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

    def config(self) -> dict:
        d = asdict(self)
        d["push"] = None if self.push is None else asdict(self.push)
        if d["push"] is not None and d["push"]["body"] is None:  # the base: keys as before
            d["push"]["body"] = "pelvis"
        if self.conditions == "realistic":  # keys of realistic cells as before the field
            del d["conditions"]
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
    """The cartesian product of the axes, in a stable order."""

    scenarios: tuple[str, ...]
    distributors: tuple[str, ...]
    seeds: tuple[int, ...] = (0,)
    mus: tuple[float | None, ...] = (None,)
    pushes: tuple[Push | None, ...] = (None,)
    duration_s: float | None = None
    gains: str = "paper"
    robot: str | None = None  # None: each scenario's own robot (model1; model2 for table-lean)
    extra: tuple[Cell, ...] = field(default_factory=tuple)
    conditions: str = "realistic"

    def __post_init__(self) -> None:
        if not self.scenarios or not self.distributors:
            raise ConfigError("a grid needs at least one scenario and one distributor")
        if not self.seeds:
            raise ConfigError("a grid needs at least one seed")
        bad = [s for s in self.seeds
               if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0]
        if bad:
            raise ConfigError(f"the grid's seeds must be integers >= 0 (0 is the nominal run), "
                              f"got {bad} in {self.seeds}")
        d = self.duration_s
        if d is not None and (not is_real(d) or not math.isfinite(d) or d < CONTROL_TICK_S):
            raise ConfigError(f"the grid's duration must be a finite number > 0 [s], at "
                              f"least one control tick ({CONTROL_TICK_S:g} s; None: each "
                              f"scenario's own), got {d!r}")
        for mu in self.mus:
            if mu is not None and (not is_real(mu) or not math.isfinite(mu) or mu <= 0):
                raise ConfigError(f"the grid's friction coefficients must be finite numbers "
                                  f"> 0 (None: the model's), got {mu!r} in {self.mus}")

    def cells(self) -> list[Cell]:
        out = [Cell(s, d, seed, mu, push, self.duration_s, self.gains,
                    self.robot or _default_robot(s), self.conditions)
               for s, d, seed, mu, push in itertools.product(
                   self.scenarios, self.distributors, self.seeds, self.mus, self.pushes)]
        return out + list(self.extra)


def _default_robot(scenario: str) -> str:
    from ..scenarios import make_scenario

    return make_scenario(scenario).default_robot
