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


class _Corrupted:
    """A distributor's answers changed by ``corrupt(problem, forces)`` and called OPTIMAL."""

    def __init__(self, inner, corrupt):
        self.inner, self.corrupt, self.name = inner, corrupt, inner.name

    def distribute(self, problem):
        from qpforce import Distribution, DistributionStatus

        forces = self.inner.distribute(problem).forces_in_world
        return Distribution(self.corrupt(problem, forces), DistributionStatus.OPTIMAL)


def _sliding_pair(problem, forces):
    """Equal and opposite forces of |F| along the line between the first two points: the
    same net force and moment, outside every friction cone."""
    p = problem.points_in_world
    d = (p[0] - p[1]) / np.linalg.norm(p[0] - p[1]) * np.linalg.norm(problem.force_in_world)
    return forces + np.vstack([d, -d, np.zeros((len(p) - 2, 3))])


def test_the_distributor_crosscheck_passes_and_fails_what_it_should(monkeypatch, capsys):
    """``crosscheck_distributors.py`` on 20 problems: pinv, qp-pyramid/daqp and socp-cone
    pass with their table; a distributor whose OPTIMAL answers miss the wrench by 1 %, one
    that keeps the wrench but slides (a self-balanced pair outside the cones) and one that
    answers NaN each make it exit 1, with the check that caught them."""
    from types import SimpleNamespace

    from qpforce import solvers

    script = _load("crosscheck_distributors")
    assert script.main(["--problems", "20", "--distributors",
                        "pinv,qp-pyramid/daqp,socp-cone"]) == 0
    out = capsys.readouterr().out
    assert "0 failed checks" in out
    assert all(f"| `{name}` | " in out for name in ("pinv", "qp-pyramid/daqp", "socp-cone"))
    for corrupt, caught in ((lambda problem, f: 1.01 * f, "wrench missed"),
                            (_sliding_pair, "constraint violated"),
                            (lambda problem, f: np.full_like(f, np.nan), "non-finite")):
        monkeypatch.setattr(script, "solvers", SimpleNamespace(
            make=lambda name, corrupt=corrupt: _Corrupted(solvers.make(name), corrupt)))
        assert script.main(["--problems", "20", "--distributors", "qp-pyramid/daqp"]) == 1
        assert caught in capsys.readouterr().out


def test_the_torque_crosscheck_passes_and_fails_what_it_should(monkeypatch, capsys):
    """``crosscheck_torques.py``: Model I's torque layer matches MuJoCo's finite
    differences; a layer 0.1 % off makes it exit 1."""
    from qpforce import TorqueLayer

    script = _load("crosscheck_torques")
    assert script.main(["--configs", "2", "--robots", "model1"]) == 0
    shipped = TorqueLayer.contact_torques
    monkeypatch.setattr(TorqueLayer, "contact_torques",
                        lambda self, *args: 1.001 * shipped(self, *args))
    assert script.main(["--configs", "2", "--robots", "model1"]) == 1
    assert "FAIL" in capsys.readouterr().out
