"""The analysis scripts' numerics, against an independent computation."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_lateral_catch_pendulum_matches_a_numerical_integration():
    """advance's closed form against RK4 on c'' = omega^2 (c - p), and the bisection's answer
    sits on the bound: a little faster is not caught."""
    catch = _load("lateral_catch")
    omega, p = np.sqrt(9.81 / 0.672), 0.05
    for c0, v0, t in ((0.0, 0.7, 0.3), (-0.03, 1.2, 0.2), (0.1, -0.4, 0.5)):
        state, n = np.array([c0, v0]), 5000
        dt = t / n

        def f(s):
            return np.array([s[1], omega**2 * (s[0] - p)])

        for _ in range(n):
            k1 = f(state)
            k2 = f(state + 0.5 * dt * k1)
            k3 = f(state + 0.5 * dt * k2)
            k4 = f(state + dt * k3)
            state = state + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        assert catch.advance(c0, v0, p, omega, t) == pytest.approx(tuple(state), abs=1e-9)

    def landing(v0):
        return catch.advance(0.0, v0, p, omega, 0.1)[1]

    limit = 2.0
    v = catch.largest_velocity(landing, limit)
    assert landing(v) <= limit < landing(v + 1e-6)


def test_the_loop_floor_restores_the_recorder_and_reports_every_way(capsys):
    """``loop_floor.py --floor``: the four ways of the loop each give a wall time per tick
    above the tick (the loop contains it), and the shipped recorder is back afterwards (a
    later run logs its series)."""
    from qpforce import simulate, solvers
    from qpforce.robots import load
    from qpforce.scenarios import make_scenario
    from qpforce.sim import loop

    shipped = loop.Recorder.record, loop.Recorder.series
    _load("loop_floor").floor(rounds=1, duration_s=0.4)
    lines = [line for line in capsys.readouterr().out.splitlines() if "loop / tick" in line]
    assert len(lines) == 4
    assert all(float(line.split("loop / tick")[1].split()[0]) > 1.0 for line in lines)
    assert (loop.Recorder.record, loop.Recorder.series) == shipped
    log = simulate(load("model1"), make_scenario("squat"), solvers.make("pinv"), 0.05)
    assert len(log["tick_time_us"]) == 50
