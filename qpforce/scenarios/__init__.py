"""Registry of the paper's scenarios."""

from __future__ import annotations

from .base import Scenario, available, entries, make_scenario, register_scenario
from .squat import SquatConfig, SquatScenario

register_scenario("squat", SquatScenario,
                  "balanced squat with torso swinging (Sec. V-B, Figs. 6-7)")

__all__ = ["Scenario", "SquatConfig", "SquatScenario", "available", "entries", "make_scenario",
           "register_scenario"]
