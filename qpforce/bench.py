"""``qpforce bench``: per-tick timing of the controller on a real closed-loop run.

All numbers come from one process and one run: the controller tick (kinematics, GAF,
distribution, torques), the distributor call alone, and the real-time factor of the whole
simulation loop (MuJoCo step and logging included).
"""

from __future__ import annotations

import json
import platform
import time

import numpy as np

from . import robots, solvers
from .controller import BalanceController
from .metrics import timing_stats
from .plant import MujocoPlant
from .scenarios import make_scenario
from .simulation import simulate


def _time_calls(fn, n: int) -> np.ndarray:
    out = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter_ns()
        fn()
        out[i] = (time.perf_counter_ns() - t0) / 1e3
    return out


def run_bench(distributors: list[str], scenario: str = "squat", duration_s: float = 5.0,
              robot: str = "model1") -> dict:
    """Benchmark each distributor in the closed loop of ``scenario``; returns a dict."""
    model = robots.load(robot)
    rows = []
    for name in distributors:
        log = simulate(model, make_scenario(scenario), solvers.make(name), duration_s=duration_s)
        rows.append({
            "name": name,
            "tick_us": timing_stats(log["tick_time_us"]),
            "solve_us": timing_stats(log["solve_time_us"]),
            "real_time_factor": duration_s / log.wall_time_s,
            "failures": log.counters["solver_failures"],
            "fell": log.fell,
        })
    # pieces of the tick, measured on one state
    plant = MujocoPlant(model)
    q0, v0 = make_scenario(scenario).initial_state(model)
    plant.reset(q0, v0)
    state = plant.state()
    ctrl = BalanceController(model, solvers.make(distributors[0]))
    ref = make_scenario(scenario).reference(0.0)
    zero = np.zeros(model.n_joints)
    pieces = {
        "kinematics_us": timing_stats(_time_calls(lambda: ctrl.kin.update(state.q, state.v), 3000)),
        "controller_tick_us": timing_stats(_time_calls(lambda: ctrl.compute(state, ref), 3000)),
        "mujoco_step_us": timing_stats(_time_calls(lambda: plant.step(zero), 3000)),
    }
    return {"scenario": scenario, "robot": robot, "duration_s": duration_s,
            "machine": {"python": platform.python_version(), "processor": platform.processor(),
                        "machine": platform.machine()},
            "distributors": rows, "pieces": pieces}


def format_table(result: dict) -> str:
    lines = [f"closed loop: {result['scenario']} on {result['robot']}, "
             f"{result['duration_s']:.1f} s simulated per distributor",
             f"{'distributor':<16}{'tick med':>10}{'tick p99':>10}{'tick max':>10}"
             f"{'solve med':>11}{'solve p99':>11}{'RTF':>7}{'fail':>6}"]
    for r in result["distributors"]:
        lines.append(f"{r['name']:<16}{r['tick_us']['median']:>10.1f}{r['tick_us']['p99']:>10.1f}"
                     f"{r['tick_us']['max']:>10.1f}{r['solve_us']['median']:>11.1f}"
                     f"{r['solve_us']['p99']:>11.1f}{r['real_time_factor']:>7.2f}"
                     f"{r['failures']:>6d}")
    lines.append("pieces (one state, 3000 calls) [us]:  " + "  ".join(
        f"{k[:-3]} {v['median']:.1f} (p99 {v['p99']:.1f})" for k, v in result["pieces"].items()))
    return "\n".join(lines)


def write_json(result: dict, path: str) -> None:
    with open(path, "w") as fh:
        json.dump(result, fh, indent=2)
