"""The loop's floor: the plant alone (its state, the reference, MuJoCo's step, the contact
sensing) per tick against the controller's tick, in one process, in the squat.

    python scripts/loop_floor.py [TICKS]

Drives the squat with pinv for TICKS ticks (default 4000) without the simulation loop's
recorder, fall test or progress bar, and prints the medians of each part after the first
500 ticks. docs/performance.md ("What bounds it now") quotes it.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from qpforce.comparisons.bench import squat_under_control


def main(ticks: int = 4000) -> None:
    _, scenario, controller, plant = squat_under_control("model1", 0)
    forces = np.zeros((len(plant.groups), 3))
    parts = ("state", "reference", "tick", "step", "sensing")
    times = np.zeros((ticks, len(parts) + 1))
    clock = time.perf_counter_ns
    for k in range(ticks):
        t0 = clock()
        state = plant.state()
        t1 = clock()
        reference = scenario.reference(k * plant.dt)
        t2 = clock()
        tau = controller.compute(state, reference)
        t3 = clock()
        plant.step(tau)
        t4 = clock()
        plant.measure_contacts(forces)
        t5 = clock()
        times[k] = (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4, t5 - t0)
    median = np.median(times[min(500, ticks // 2):], axis=0) / 1e3
    print(", ".join(f"{name} {us:.1f} us" for name, us in zip(parts, median, strict=False)))
    tick, whole = median[2], median[-1]
    print(f"plant, reference and tick / tick: {whole / tick:.2f}; without the sensing: "
          f"{(whole - median[4]) / tick:.2f}")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:2]))
