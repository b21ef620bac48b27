"""A grid's settings axis (``Grid.variants``, ``compare --vary``): how it expands into cells,
what it refuses before any cell runs, and a short closed-loop grid whose variants move the
robot as their settings say."""

import csv
import json

import matplotlib.pyplot as plt
import numpy as np
import pytest

from qpforce.cli import _parse_variants, main
from qpforce.comparisons import Cell, Grid, Results
from qpforce.comparisons.report import _logs, _series_figure
from qpforce.errors import ConfigError

AMPLITUDE, FREQUENCY = "squat_amplitude_m", "squat_frequency_hz"


def test_the_values_of_a_key_are_an_axis_and_keys_cross_in_the_order_given():
    """``--vary`` values of one KEY form an axis in the order given, the first KEY's varying
    slowest; the cells are scenarios x distributors x seeds x variants (x mus x pushes),
    each with the grid's settings and its variant's, keyed as the same cell given by
    hand."""
    variants = _parse_variants([f"{AMPLITUDE}=0", f"{FREQUENCY}=0.5", f"{AMPLITUDE}=0.02",
                                f"{FREQUENCY}=0.25"], {})
    assert variants == (((AMPLITUDE, 0), (FREQUENCY, 0.5)), ((AMPLITUDE, 0), (FREQUENCY, 0.25)),
                        ((AMPLITUDE, 0.02), (FREQUENCY, 0.5)),
                        ((AMPLITUDE, 0.02), (FREQUENCY, 0.25)))
    grid = Grid(("squat",), ("pinv", "qp-pyramid/daqp"), seeds=(0, 1), mus=(None, 0.5),
                settings={"start_s": 0.0}, variants=({AMPLITUDE: 0.0}, {AMPLITUDE: 0.02}))
    cells = grid.cells()
    assert len(cells) == 2 * 2 * 2 * 2
    assert [(c.distributor, c.seed, dict(c.settings)[AMPLITUDE], c.mu) for c in cells[:9]] == [
        ("pinv", 0, 0.0, None), ("pinv", 0, 0.0, 0.5), ("pinv", 0, 0.02, None),
        ("pinv", 0, 0.02, 0.5), ("pinv", 1, 0.0, None), ("pinv", 1, 0.0, 0.5),
        ("pinv", 1, 0.02, None), ("pinv", 1, 0.02, 0.5), ("qp-pyramid/daqp", 0, 0.0, None)]
    cells = [c for c in cells if c.mu is None]
    assert cells[1].settings == ((AMPLITUDE, 0.02), ("start_s", 0.0))  # merged, sorted
    assert cells[1].key == Cell("squat", "pinv", settings={"start_s": 0.0,
                                                           AMPLITUDE: 0.02}).key
    assert len({c.key for c in cells}) == len(cells)
    assert grid.cell_settings() == (((AMPLITUDE, 0.0), ("start_s", 0.0)),
                                    ((AMPLITUDE, 0.02), ("start_s", 0.0)))


def test_without_variants_the_cells_and_their_keys_are_as_before():
    for grid in (Grid(("squat",), ("pinv",)), Grid(("squat",), ("pinv",), variants=()),
                 Grid(("squat",), ("pinv",), variants=((),))):  # one empty variant: the same
        cell, = grid.cells()
        assert cell.settings == () and cell.key == "squat__pinv__s0__63f342333b"
    fixed = Grid(("squat",), ("pinv",), settings={AMPLITUDE: 0.0})
    assert [c.key for c in fixed.cells()] == [Cell("squat", "pinv",
                                                   settings={AMPLITUDE: 0.0}).key]


def test_a_json_value_is_one_value_of_the_axis_not_split_at_its_commas():
    variants = _parse_variants(["swc.swing_gains=[3000, 60]", "swc.swing_gains=[2000,40]",
                                'swc.placement_options={"brake_gain": 2, "overshoot_m": 0.1}'],
                               {"swc.placement": "capture-point"})
    assert [dict(v)["swc.swing_gains"] for v in variants] == [[3000, 60], [2000, 40]]
    grid = Grid(("driven-walk",), ("pinv",), settings={"swc.placement": "capture-point"},
                variants=variants)
    assert [dict(c.settings)["swc.swing_gains"] for c in grid.cells()] == [(3000, 60),
                                                                           (2000, 40)]
    assert dict(grid.cells()[0].settings)["swc.placement_options"] == {"brake_gain": 2,
                                                                       "overshoot_m": 0.1}


@pytest.mark.parametrize("items, fixed, message", [
    ([f"{AMPLITUDE}=0.01"], {AMPLITUDE: 0.02}, f"--set and --vary both give {AMPLITUDE}: "
     f"--set gives every cell one value, --vary each cell one of its values; drop --set "
     f"{AMPLITUDE} and give each value as --vary {AMPLITUDE}=VALUE"),
    ([f"{AMPLITUDE}=0", f"{AMPLITUDE}=0.02", f"{AMPLITUDE}=0"], {},
     f"--vary {AMPLITUDE}=0 is given twice"),
    ([f"{AMPLITUDE}=0", f"{AMPLITUDE}=0.0"], {}, f"given twice \\(as {AMPLITUDE}=0 before\\); "
                                                 f"give each value of {AMPLITUDE} once"),
    ([AMPLITUDE], {}, "bad --vary 'squat_amplitude_m'; expected KEY=VALUE"),
    (["swc.swing_gains=3000,60"], {}, r"a list is written in brackets, e.g. "
                                      r"swc.swing_gains=\[3000,60\]"),
])
def test_a_vary_that_repeats_or_clashes_with_set_is_refused_with_what_to_write(
        items, fixed, message):
    with pytest.raises(ConfigError, match=message):
        _parse_variants(items, fixed)


@pytest.mark.parametrize("variants, message", [
    (((AMPLITUDE, 0.0), (AMPLITUDE, 0.02)), "the grid's variants are settings, each a tuple "
                                            "of pairs or a dict, not pairs: write each pair in "
                                            "a tuple of its own"),
    ({AMPLITUDE: 0.0}, "the grid's variants must be a tuple of settings, one per value of "
                       "the axis"),
    ("x", "the grid's variants must be a tuple of settings"),
    ((5,), r"the grid's variant 0 must be \(name, value\) pairs"),
    (({AMPLITUDE: 0},  {AMPLITUDE: 0.0}), "the grid's variants gives .* more than once"),
    (({"start_s": 0.1},), "the grid's settings and its variants both give start_s: the "
                          "settings go to every cell, a variant to its own cells; give "
                          "start_s in the variants alone"),
    (({"depth": 0.1},), "scenario 'squat' has no setting 'depth'"),
])
def test_bad_variants_are_refused_when_the_grid_is_built(variants, message):
    with pytest.raises(ConfigError, match=message):
        Grid(("squat",), ("pinv",), settings={"start_s": 0.5}, variants=variants)


def test_a_variant_a_scenario_does_not_take_is_refused_before_any_cell_runs(tmp_path, capsys):
    """The squat has no SWC: a walk's setting in a variant of a grid with both is refused
    before the first cell, as ``--set``'s are."""
    out = tmp_path / "out"
    assert main(["compare", "--scenarios", "driven-walk,squat", "--distributors", "pinv",
                 "--duration", "0.05", "--vary", "swc.placement=mirror", "--vary",
                 "swc.placement=capture-point", "--out", str(out)]) == 2
    assert "scenario 'squat' has no nested settings 'swc'" in capsys.readouterr().err
    assert not out.exists()
    assert main(["compare", "--scenarios", "squat", "--distributors", "pinv", "--set",
                 f"{AMPLITUDE}=0", "--vary", f"{AMPLITUDE}=0.02", "--out", str(out)]) == 2
    assert f"--set and --vary both give {AMPLITUDE}" in capsys.readouterr().err
    assert not out.exists()


def test_the_variants_of_a_squat_run_as_their_settings_say_and_the_report_names_them(
        tmp_path):
    """The squat from the start (no stand, the torso still): without its height motion the
    CoM holds its height within half a millimetre, with 3 cm of it the CoM lags the
    reference by millimetres; the table keys each variant's row by its settings, and the
    report's lines and paragraph name the setting that varies and the ones in common, its
    figure's legend each run's value and each reference the runs follow."""
    out = tmp_path / "cmp"
    assert main(["compare", "--scenarios", "squat", "--distributors", "pinv", "--duration",
                 "0.6", "--set", "start_s=0", "--set", "ramp_s=0.2", "--set",
                 "torso_pitch_amplitude_rad=0", "--vary", f"{AMPLITUDE}=0", "--vary",
                 f"{AMPLITUDE}=0.03", "--out", str(out)]) == 0
    rows = list(csv.DictReader((out / "results.csv").open()))
    by = {json.loads(row["settings"])[AMPLITUDE]: row for row in rows}
    assert sorted(by) == [0, 0.03] and len(rows) == 2
    assert all(row["status"] == "ok" and row["fell"] == "False" for row in rows)
    still, squat = float(by[0]["com_rms_z_m"]), float(by[0.03]["com_rms_z_m"])
    assert still < 0.0005 < 0.003 < squat
    assert json.loads(by[0.03]["settings"]) == {"ramp_s": 0.2, AMPLITUDE: 0.03, "start_s": 0,
                                                "torso_pitch_amplitude_rad": 0}
    text = (out / "report.md").read_text()
    assert f"| pinv {AMPLITUDE}=0 |" in text and f"| pinv {AMPLITUDE}=0.03 |" in text
    assert f"The cells differ in the scenario settings {AMPLITUDE}, whose values each line" \
        in text
    assert 'every cell runs with the scenario settings {"ramp_s": 0.2, "start_s": 0, ' \
           '"torso_pitch_amplitude_rad": 0}' in text
    assert "Cells run with the scenario settings" not in text
    results = Results([json.loads((out / "cells" / row["key"] / "result.json").read_text())
                       for row in rows], out, 0, 2)
    fig = _series_figure("squat", _logs(results, "squat"))
    height, forward = (ax.get_legend_handles_labels()[1] for ax in fig.axes)
    assert height == [f"pinv {AMPLITUDE}=0", f"pinv {AMPLITUDE}=0.03",
                      f"reference ({AMPLITUDE}=0)", f"reference ({AMPLITUDE}=0.03)"]
    assert forward[-1] == "reference"  # one forward reference for both


def _walk_log(t, offset_m: float) -> dict:
    """A walk's log as the series figure reads it: a swing foot (group 0) tracking a
    reference of its own, ``offset_m`` from the others', and one shared CoM reference."""
    swing = np.full((len(t), 2, 3), np.nan)
    swing[:, 0, 0] = 0.4 * t + offset_m
    com = np.zeros((len(t), 3))
    com[:, 1] = -0.02 * t
    return {"t": t, "floating_reference": swing, "floating_position": swing + 0.005,
            "com": com, "com_ref": np.zeros((len(t), 3))}


def test_the_series_figure_names_each_reference_once_and_keeps_long_legends_inside():
    """Two distributors x two ``--vary`` values of a walk: each run's swing foot follows a
    reference of its own, so the four references are named by their runs (two were named
    by the setting alone, twice the same label); the CoM's one shared reference is
    "reference"; and the legends of such long labels stay inside the figure (two columns
    of them ran past its right edge)."""
    t = np.linspace(0.0, 3.0, 301)
    runs = [(f"{d} swc.placement={v}", v) for d in ("pinv", "qp-pyramid/daqp")
            for v in ("mirror", "capture-point")]
    logs = [(name, _walk_log(t, 0.01 * i), f"swc.placement={v}")
            for i, (name, v) in enumerate(runs)]
    fig = _series_figure("driven-walk", logs)
    swing, com = (ax.get_legend_handles_labels()[1] for ax in fig.axes)
    assert swing == [name for name, _ in runs] + [f"reference ({name})" for name, _ in runs]
    assert com == [name for name, _ in runs] + ["reference"]
    fig.canvas.draw()
    width, height = fig.canvas.get_width_height()
    for ax in fig.axes:
        box = ax.get_legend().get_window_extent()
        assert box.x0 >= 0.0 and box.x1 <= width and box.y0 >= 0.0 and box.y1 <= height
    plt.close(fig)


def test_the_figures_name_the_friction_and_push_cells_differ_in(tmp_path):
    """Cells that differ only in their friction (``--mu 0.6,1.0``) or push had one legend label,
    "pinv", for every line; the labels name the values that differ, and nothing where the
    cells agree."""
    out = tmp_path / "cmp"
    assert main(["compare", "--scenarios", "squat", "--distributors", "pinv", "--duration",
                 "0.3", "--mu", "0.6,1.0", "--out", str(out)]) == 0
    rows = list(csv.DictReader((out / "results.csv").open()))
    results = Results([json.loads((out / "cells" / row["key"] / "result.json").read_text())
                       for row in rows], out, 0, 2)
    labels = sorted(name for name, _, _ in _logs(results, "squat"))
    assert labels == ["pinv mu=0.60", "pinv mu=1.00"]
    one = Results([json.loads((out / "cells" / rows[0]["key"] / "result.json").read_text())],
                  out, 0, 1)
    assert [name for name, _, _ in _logs(one, "squat")] == ["pinv"]
