"""The loop's floor: the plant alone (its state, the reference, MuJoCo's step, the contact
sensing) per tick against the controller's tick, in one process, in the squat.

    python scripts/loop_floor.py [TICKS]
    python scripts/loop_floor.py --floor [ROUNDS]

The first form drives the squat with pinv for TICKS ticks (default 4000) without the
simulation loop's recorder, fall test or progress bar, and prints the medians of each part
after the first 500 ticks.

``--floor`` runs the simulation loop itself (``qpforce.simulate``, a 3 s squat with pinv)
four ways, alternating, ROUNDS times (default 3): as shipped; with the scenario's
references computed before the loop (a reference that costs nothing); with the recorder's
per-tick work cut to the contact sensing the fall test needs and no series derived at the
end (a log that costs nothing beyond it); and with both. It prints the wall time per
simulated tick over the tick's median for each: the lower bound of ``qpforce bench``'s
loop / tick that a faster reference and log can reach. docs/performance.md ("What bounds
it now") quotes both forms.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from qpforce import robots, solvers
from qpforce.comparisons.bench import squat_under_control
from qpforce.scenarios import make_scenario
from qpforce.sim import loop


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


class _Precomputed:
    """A scenario whose references for the run's ticks were computed before the loop."""

    def __init__(self, scenario, ticks: int, dt_s: float):
        self._scenario, self._dt_s = scenario, dt_s
        self._references = [scenario.reference(k * dt_s) for k in range(ticks)]

    def __getattr__(self, name):
        return getattr(self._scenario, name)

    def reference(self, time_s: float):
        return self._references[int(round(time_s / self._dt_s))]


def _sensing_only(tick_times_s: list):
    """A Recorder.record that senses the contacts (the fall test's non-foot contact) and
    keeps the tick's time, nothing else."""
    def record(self, k, t, state, ref, controller, tau, kin=None):
        other = self.plant.measure_contacts(self._forces_measured[k], self._zmp)[2]
        tick_times_s.append(controller.output.tick_time_s)
        return other
    return record


def floor(rounds: int = 3, duration_s: float = 3.0) -> None:
    model = robots.load("model1")
    shipped, shipped_series = loop.Recorder.record, loop.Recorder.series
    modes = {"as shipped": (False, False), "reference precomputed": (True, False),
             "recorder: the sensing only": (False, True), "both": (True, True)}
    ratios: dict[str, list[float]] = {name: [] for name in modes}
    for _ in range(rounds):
        for name, (precomputed, sensing_only) in modes.items():
            scenario = make_scenario("squat")
            if precomputed:
                scenario.initial_state(model)  # the robot-scaled amplitudes, as the run sets
                scenario = _Precomputed(scenario, int(round(duration_s / 1e-3)), 1e-3)
            ticks: list[float] = []
            if sensing_only:  # nothing recorded, nothing derived at the end
                loop.Recorder.record = _sensing_only(ticks)
                loop.Recorder.series = lambda self, rows: {}
            try:
                log = loop.simulate(model, scenario, solvers.make("pinv"), duration_s)
            finally:
                loop.Recorder.record, loop.Recorder.series = shipped, shipped_series
            n = len(ticks) if sensing_only else log.n
            tick_s = np.median(ticks[300:]) if sensing_only else \
                np.median(log["tick_time_us"][300:]) / 1e6
            ratios[name].append(log.wall_time_s / n / tick_s)
    for name, values in ratios.items():
        print(f"{name:28s} loop / tick {np.median(values):.2f} "
              f"({min(values):.2f}-{max(values):.2f}, {rounds} rounds)")


if __name__ == "__main__":
    if sys.argv[1:2] == ["--floor"]:
        floor(*(int(a) for a in sys.argv[2:3]))
    else:
        main(*(int(a) for a in sys.argv[1:2]))
