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
