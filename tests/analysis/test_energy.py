"""The passivity budget of a log."""

import numpy as np
import pytest

from qpforce.analysis.energy import energy_budget
from qpforce.errors import ConfigError
from qpforce.sim.loop import SimulationLog


def test_the_budget_takes_a_log():
    """A path for the log raised AttributeError ('str' object has no attribute 'dt_s')."""
    for bad in ("runs/squat/log.npz", None, {}):
        with pytest.raises(ConfigError, match="energy_budget takes a SimulationLog .*load"):
            energy_budget(bad)


def test_the_budget_of_a_log_built_by_hand():
    n, dt = 4, 1e-3
    series = {"t": np.arange(n) * dt, "kinetic_energy_J": np.array([0.0, 1.0, 1.0, 1.0]),
              "com_potential_J": np.zeros(n), "push_power_W": np.full(n, 1000.0),
              "damping_power_W": np.zeros(n)}
    budget = energy_budget(SimulationLog("s", "d", "r", [], [], dt, series=series))
    np.testing.assert_allclose(budget["push_work_J"], [0.0, 1.0, 2.0, 3.0])
    np.testing.assert_allclose(budget["slack_J"], [0.0, 0.0, 1.0, 2.0])


def test_the_budget_of_a_log_without_ticks_is_refused():
    """A run that ended before its first tick has no budget (an IndexError of storage[0]),
    and no energy figure."""
    from qpforce.analysis.plots import energy_figure

    names = ("t", "kinetic_energy_J", "com_potential_J", "push_power_W", "damping_power_W")
    empty = SimulationLog("s", "d", "r", [], [], 1e-3,
                          series={k: np.zeros(0) for k in names})
    with pytest.raises(ConfigError, match="energy_budget: the log has no ticks"):
        energy_budget(empty)
    with pytest.raises(ConfigError, match="energy_budget: the log has no ticks"):
        energy_figure(empty, "energy.png")
