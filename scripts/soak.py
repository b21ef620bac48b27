"""Long runs: memory and tick time over a long simulation (a benchmark, not a test).

    python scripts/soak.py SCENARIO DURATION_S [--stream]

SCENARIO is ``squat`` or ``walk`` (0.5 m/s, unpushed). Samples the process's resident
memory (RSS) every simulated second and prints its growth after the first 10 s, and the
controller tick's median over the first and the last 10 s. ``--stream`` writes the log to
``.npy`` files as the run goes (``simulate(log_dir=...)``), the way to keep a long run's
memory flat. Needs psutil.
"""

from __future__ import annotations

import argparse
import json
import tempfile

import numpy as np
import psutil

from qpforce import compute_metrics, robots, solvers
from qpforce.scenarios import make_scenario
from qpforce.sim import loop


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", choices=["squat", "walk"])
    parser.add_argument("duration_s", type=float)
    parser.add_argument("--stream", action="store_true")
    args = parser.parse_args()
    process = psutil.Process()
    samples: list[tuple[float, float]] = []
    record = loop.Recorder.record

    def sampled(self, k, *rest, **kw):
        if k % 1000 == 0:
            samples.append((k * self.plant.dt, process.memory_info().rss / 1e6))
        return record(self, k, *rest, **kw)

    loop.Recorder.record = sampled
    scenario = make_scenario("squat") if args.scenario == "squat" else make_scenario(
        "speed-walk", speed_mps=0.5, pushes=())
    with tempfile.TemporaryDirectory() as tmp:
        log = loop.simulate(robots.load("model1"), scenario, solvers.make("pinv"),
                            args.duration_s, log_dir=tmp if args.stream else None)
        metrics = compute_metrics(log)
        tick = np.asarray(log["tick_time_us"])
    s = np.array(samples)
    at_10 = s[np.argmin(np.abs(s[:, 0] - 10.0))]
    print(json.dumps({
        "scenario": args.scenario, "duration_s": args.duration_s, "stream": args.stream,
        "fell": metrics["fell"],
        "rss_growth_after_10s_MB": round(float(s[-1, 1] - at_10[1]), 1),
        "rss_max_MB": round(float(s[:, 1].max()), 1),
        "tick_median_first_10s_us": round(float(np.median(tick[1000:11000])), 1),
        "tick_median_last_10s_us": round(float(np.median(tick[-10000:])), 1)}, indent=1))


if __name__ == "__main__":
    main()
