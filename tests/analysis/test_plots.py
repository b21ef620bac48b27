"""Figures: nothing drawn after a fall's aftermath, flat panels labelled, overlaid runs
distinguishable, legends outside the data."""

import numpy as np

from qpforce import simulate, solvers
from qpforce.analysis.plots import distinguishable, mark_if_flat, scenario_figure, until_fall
from qpforce.scenarios import make_scenario
from qpforce.sim.plant import Push


def test_a_fallen_run_is_drawn_only_until_just_after_its_fall(model1, tmp_path):
    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 1.5,
                   pushes=[Push(0.2, (2500.0, 0.0, 0.0), 0.2)])
    assert log.fell
    cut = until_fall(log)
    assert cut["t"][-1] <= log.fall_time_s + 0.1 + 1e-9 < log["t"][-1]
    assert len(cut["com"]) == len(cut["t"])
    assert until_fall(simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.2)).n \
        == 200  # a run that stood is drawn whole
    path = scenario_figure(log, tmp_path / "fell.png")
    assert path.stat().st_size > 10_000


def test_flat_panels_are_labelled_and_overlays_differ():
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    assert mark_if_flat(ax, np.zeros(10), np.full(10, 1e-9))
    assert "identically 0" in ax.texts[0].get_text()
    assert not mark_if_flat(ax, np.zeros(10), np.linspace(0.0, 0.01, 10))
    plt.close(fig)
    styles = [distinguishable(i) for i in range(4)]
    assert len({(s["ls"], s["lw"]) for s in styles}) == 4


def test_a_figure_path_that_cannot_be_written_is_a_clear_error(model1, tmp_path):
    import matplotlib.pyplot as plt
    import pytest

    from qpforce import ConfigError

    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05)
    before = len(plt.get_fignums())
    with pytest.raises(ConfigError, match="does not exist"):
        scenario_figure(log, tmp_path / "missing" / "x.png")
    with pytest.raises(ConfigError, match="its file's suffix"):
        scenario_figure(log, tmp_path / "x.xyz")
    assert len(plt.get_fignums()) == before  # closed either way
    assert scenario_figure(log, tmp_path / "x.png").stat().st_size > 0


def test_a_figure_takes_a_log_and_a_path(model1, tmp_path):
    """A path given for the log (AttributeError: no attribute 'counters') and None for the
    figure's path (TypeError from pathlib) are ConfigErrors; the figure is closed."""
    import matplotlib.pyplot as plt
    import pytest

    from qpforce import ConfigError
    from qpforce.analysis.plots import energy_figure, reach_figure, squat_figure, walk_figure

    for figure in (scenario_figure, squat_figure, reach_figure, walk_figure, energy_figure):
        with pytest.raises(ConfigError, match=f"{figure.__name__} takes a SimulationLog"):
            figure("runs/squat/log.npz", tmp_path / "x.png")
    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05)
    before = len(plt.get_fignums())
    for bad in (None, 3):
        with pytest.raises(ConfigError, match="a figure's path must be a file path"):
            scenario_figure(log, bad)
    assert len(plt.get_fignums()) == before


def test_a_log_without_ticks_is_no_figure_and_a_fall_at_0_s_is_titled(model1, tmp_path,
                                                                      monkeypatch):
    """A log without ticks gave an empty PNG (the energy figure refused it); a fall dated
    0.0 s was left out of the title (``if log.fall_time_s``)."""
    from dataclasses import replace

    import matplotlib.pyplot as plt
    import pytest

    from qpforce import ConfigError
    from qpforce.analysis.plots import reach_figure, squat_figure, walk_figure

    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05)
    empty = replace(log, series={k: v[:0] for k, v in log.series.items()})
    for figure in (scenario_figure, squat_figure, reach_figure, walk_figure):
        with pytest.raises(ConfigError, match=f"{figure.__name__}: the log has no ticks"):
            figure(empty, tmp_path / "x.png")
        assert not (tmp_path / "x.png").exists()
    titles = []
    real = plt.Figure.suptitle
    monkeypatch.setattr(plt.Figure, "suptitle",
                        lambda fig, text, *a, **k: titles.append(text) or real(fig, text, *a, **k))
    squat_figure(replace(log, fell=True, fall_time_s=0.0), tmp_path / "fell.png")
    assert "FELL at 0.00 s" in titles[-1]


def test_pushes_after_a_short_run_are_not_drawn_nor_stretch_its_time_axis(model1, tmp_path,
                                                                          monkeypatch):
    """A 2 s driven walk's figure had a 0-22 s time axis: every push of the scenario was
    drawn, those after the log's end too. Only the pushes starting within the log are drawn,
    cut at its end."""
    import matplotlib.pyplot as plt

    from qpforce.analysis import plots

    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.2,
                   pushes=[Push(0.15, (5.0, 0.0, 0.0), 0.2), Push(20.0, (5.0, 0.0, 0.0), 0.2)])
    assert len(log.pushes) == 2 and log["t"][-1] < 0.25
    kept = {}
    monkeypatch.setattr(plots, "_save", lambda fig, path: kept.setdefault("fig", fig))
    plots.squat_figure(log, tmp_path / "x.png")
    fig = kept["fig"]
    for ax in fig.axes:
        assert ax.get_xlim()[1] < 0.3
    bands = [p for p in fig.axes[0].patches]
    assert len(bands) == 1
    assert bands[0].get_x() + bands[0].get_width() <= log["t"][-1] + 1e-12
    plt.close(fig)
