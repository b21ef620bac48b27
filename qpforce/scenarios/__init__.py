"""Registry of the paper's scenarios."""

from __future__ import annotations

from .base import Scenario, available, entries, make_scenario, register_scenario
from .reach import ReachConfig, ReachScenario
from .squat import SquatConfig, SquatScenario

register_scenario("squat", SquatScenario,
                  "balanced squat with torso swinging (Sec. V-B, Figs. 6-7)")
register_scenario("reach", ReachScenario,
                  "single-support leg reaching, 0.2 Hz swing-foot sinusoids "
                  "(Sec. V-B, Figs. 9-10)")

__all__ = ["ReachConfig", "ReachScenario", "Scenario", "SquatConfig", "SquatScenario",
           "available", "entries", "make_scenario", "register_scenario"]
