"""The controller tick against pinocchio's kinematics, warm, in one process.

    python scripts/warm_tick.py [REPEATS]

Runs the squat (pinv) for 1.5 s, then times ``BalanceController.compute`` and
``Kinematics.update`` at that one mid-squat state, 4000 calls each, alternating REPEATS times
(default 5), and prints the medians and their ratio: the tick's own overhead above pinocchio
with both warm in the cache, the steadiest figure on a machine whose speed drifts (the
closed loop's, with the MuJoCo step in between, is ``qpforce bench``).
"""

from __future__ import annotations

import sys
import time

import numpy as np

from qpforce.comparisons.bench import squat_under_control


def _median_us(call, n: int = 4000) -> float:
    call()
    times = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter_ns()
        call()
        times[i] = time.perf_counter_ns() - t0
    return float(np.median(times)) / 1e3


def main(repeats: int = 5) -> None:
    _, scenario, ctrl, plant = squat_under_control("model1", 1500)
    state, reference = plant.state(), scenario.reference(1.5)
    rows = [(_median_us(lambda: ctrl.compute(state, reference)),
             _median_us(lambda: ctrl.kin.update(state.q, state.v))) for _ in range(repeats)]
    tick, kin = np.median([r[0] for r in rows]), np.median([r[1] for r in rows])
    ratio = np.median([r[0] / r[1] for r in rows])
    print(f"tick {tick:.1f} us, kinematics {kin:.1f} us, tick / kinematics {ratio:.2f} "
          f"(medians of {repeats})")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)
