"""Registry of the paper's scenarios."""

from __future__ import annotations

from .base import Scenario, available, entries, make_scenario, register_scenario
from .reach import ReachConfig, ReachScenario
from .squat import SquatConfig, SquatScenario
from .table import TableLeanConfig, TableLeanScenario
from .walk import WalkConfig, WalkScenario, driven_walk, speed_walk

register_scenario("squat", SquatScenario,
                  "balanced squat with torso swinging (Sec. V-B, Figs. 6-7)")
register_scenario("reach", ReachScenario,
                  "single-support leg reaching, 0.2 Hz swing-foot sinusoids "
                  "(Sec. V-B, Figs. 9-10)")
register_scenario("table-lean", TableLeanScenario,
                  "Model II leaning with both hands on a table: feet + hands multi-contact "
                  "(Fig. 4(b)-style contact set; --robot model2)")
register_scenario("driven-walk", driven_walk,
                  "SWC walking driven by pushes, balancing off (Sec. V-C, Fig. 11)")
register_scenario("speed-walk", speed_walk,
                  "SWC walking with CoM speed feedback to 1 m/s, -1500 N push (Fig. 12)")

__all__ = ["ReachConfig", "ReachScenario", "Scenario", "SquatConfig", "SquatScenario",
           "TableLeanConfig", "TableLeanScenario", "WalkConfig", "WalkScenario", "available",
           "driven_walk", "entries", "make_scenario", "register_scenario", "speed_walk"]
