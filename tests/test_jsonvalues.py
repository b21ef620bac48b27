"""qpforce's JSON files are strict JSON: non-finite numbers as null, never NaN or Infinity."""

import json
import math

import numpy as np
import pytest

from qpforce import simulate, solvers
from qpforce.jsonvalues import json_text, jsonable
from qpforce.scenarios import make_scenario


def strict_loads(text: str):
    """json.loads that refuses NaN and Infinity, as JavaScript's and most readers do."""
    def refuse(constant):
        raise ValueError(f"{constant} is not JSON")
    return json.loads(text, parse_constant=refuse)


def test_non_finite_numbers_are_null_and_numpy_values_python_s():
    value = {"nan": math.nan, "inf": [1.0, -math.inf], 3: np.float64(2.5),
             "array": np.array([1.0, np.nan]), "tuple": (np.int64(1), True, None)}
    assert strict_loads(json_text(value)) == {
        "nan": None, "inf": [1.0, None], "3": 2.5, "array": [1.0, None],
        "tuple": [1, True, None]}
    assert jsonable(np.bool_(True)) is True


def test_a_cells_metrics_with_a_timing_the_controller_does_not_report_are_strict_json(
        model1, tmp_path, monkeypatch):
    """A controller that reports no kinematics time (TSID's) has NaN timings: metrics.json
    wrote them as NaN, which strict readers refuse; they are null."""
    from qpforce.comparisons import Cell, runner

    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.01)
    log.series["kinematics_time_us"] = np.full_like(log.series["kinematics_time_us"], np.nan)
    monkeypatch.setattr(runner, "simulate_cell", lambda cell, progress: log)
    row = runner.run_cell(Cell("squat", "pinv", duration_s=0.01), str(tmp_path))
    assert row["status"] == "ok", row
    metrics = strict_loads(next(tmp_path.glob("cells/*/metrics.json")).read_text())
    assert metrics["kinematics_time_us"] == {"median": None, "p99": None, "max": None}


@pytest.mark.parametrize("argv", [["run", "squat", "--duration", "0.01", "--quiet"]])
def test_a_runs_metrics_json_is_strict_json(argv, tmp_path, monkeypatch):
    from qpforce import cli
    from qpforce.analysis import metrics as metrics_module

    real = metrics_module.compute_metrics

    def with_nan(log):
        out = real(log)
        out["kinematics_time_us"] = {"median": math.nan, "p99": math.nan, "max": math.nan}
        return out

    monkeypatch.setattr(metrics_module, "compute_metrics", with_nan)
    assert cli.main([*argv, "--out", str(tmp_path)]) == 0
    metrics = strict_loads((tmp_path / "metrics.json").read_text())
    assert metrics["kinematics_time_us"]["median"] is None


def test_a_cells_result_json_is_strict_json_and_the_row_the_same_run_now_or_resumed(
        model1, tmp_path, monkeypatch):
    """result.json wrote a NaN metric as NaN; it is null, and the row run_cell returns is
    the one a resumed sweep loads from the file (None, not NaN, in both)."""
    from qpforce.analysis import metrics as metrics_module
    from qpforce.comparisons import Cell, runner

    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.01)
    real = metrics_module.compute_metrics
    monkeypatch.setattr(runner, "simulate_cell", lambda cell, progress: log)
    monkeypatch.setattr(metrics_module, "compute_metrics",
                        lambda log: {**real(log), "torso_rms_rad": math.nan})
    cell = Cell("squat", "pinv", duration_s=0.01)
    row = runner.run_cell(cell, str(tmp_path))
    saved = strict_loads(next(tmp_path.glob("cells/*/result.json")).read_text())
    assert saved["torso_rms_rad"] is None and row == saved == runner.load_result(tmp_path, cell)


def test_robustness_and_bench_json_are_strict_json(tmp_path):
    from qpforce.comparisons.bench import write_json
    from qpforce.comparisons.robustness import format_table, write

    from .comparisons.test_comparisons import _robustness_result

    result = _robustness_result()
    result["nominal"][0]["com_rms_m"] = math.nan  # a run whose CoM RMS is not finite
    write(result, tmp_path)
    saved = strict_loads((tmp_path / "robustness.json").read_text())
    assert saved["nominal"][0]["com_rms_m"] is None
    assert "| inertia (1.2, 1.5, 2, 3 x) | 1.2 [n/a] |" in format_table(saved)
    write_json({"median_us": math.nan, "ratios": [1.0, math.inf]}, str(tmp_path / "b.json"))
    assert strict_loads((tmp_path / "b.json").read_text()) == {"median_us": None,
                                                              "ratios": [1.0, None]}


def test_robustness_files_are_written_whole_or_not_at_all(tmp_path, monkeypatch):
    """robustness.json (as push_study.json and the bench's JSON) was written in place: a run
    stopped while writing left half a file. It is written beside and moved in, so the last
    whole file stays."""
    import os

    from qpforce import paths
    from qpforce.comparisons.robustness import write

    from .comparisons.test_comparisons import _robustness_result

    write(_robustness_result(), tmp_path)
    before = (tmp_path / "robustness.json").read_text()

    def interrupted(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(paths.os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write(_robustness_result(duration_scale=0.5), tmp_path)
    assert (tmp_path / "robustness.json").read_text() == before
    assert not [p for p in os.listdir(tmp_path) if p.endswith(".tmp")]
