"""Where a closed-loop tick goes: cProfile of a 3 s squat (pinv), cumulative time per tick of
the loop's parts [us, with the profiler's own overhead, so read the shares, not the sums].

    python scripts/profile_loop.py [SCENARIO] [DISTRIBUTOR]

The table in docs/performance.md comes from this script.
"""

from __future__ import annotations

import cProfile
import pstats
import sys

from qpforce import robots, solvers
from qpforce.scenarios import make_scenario
from qpforce.sim.loop import simulate

# (function name, a part of its file name) -> label
PARTS = {
    ("_run", "loop.py"): "the loop (per simulated tick)",
    ("compute", "balance.py"): "controller tick",
    ("update", "kinematics.py"): "  kinematics (pinocchio)",
    ("_desired_wrench", "balance.py"): "  desired wrench and attitude PDs",
    ("_contact_forces", "balance.py"): "  ZMP truncation and distribution",
    ("torques", "torque.py"): "  torque layer",
    ("step", "plant.py"): "plant step (MuJoCo and pushes)",
    ("state", "plant.py"): "plant state (MuJoCo -> pinocchio)",
    ("reference", "scenarios"): "scenario reference",
    ("record", "loop.py"): "recorder, per tick",
    ("measure_contacts", "plant.py"): "  contact sensing",
    ("contact_measurements", "plant.py"): "  contact sensing",
    ("series", "loop.py"): "recorder, derived series (once, per tick)",
}


def main(scenario: str = "squat", distributor: str = "pinv", duration_s: float = 3.0) -> None:
    robot = robots.load("model1")
    simulate(robot, make_scenario(scenario), solvers.make(distributor), 0.2)  # compile, warm
    profile = cProfile.Profile()
    profile.enable()
    log = simulate(robot, make_scenario(scenario), solvers.make(distributor), duration_s)
    profile.disable()
    rows = dict.fromkeys(PARTS.values(), 0.0)
    for (path, _, name), (_, _, _, cumulative, _) in pstats.Stats(profile).stats.items():
        for (fn, where), label in PARTS.items():
            if name == fn and where in path:
                rows[label] += cumulative / log.n * 1e6
    print(f"{scenario} / {distributor}, {log.n} ticks, cProfile cumulative per tick [us]")
    for label, us in rows.items():
        print(f"{label:44s}{us:8.1f}")


if __name__ == "__main__":
    main(*sys.argv[1:3])
