"""The comparison harness itself: schema, a two-cell grid end to end, resume after a kill,
a failing cell, and the Ray engine against the local one."""

import csv
import json
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from qpforce.comparisons import (
    SCHEMA,
    TIMING_COLUMNS,
    Cell,
    Grid,
    Results,
    read_table,
    report,
    run,
    write_table,
)
from qpforce.errors import ConfigError, InvalidOptionError, UnknownNameError

SHORT = 0.6


def test_two_cell_grid_end_to_end(tmp_path):
    grid = Grid(("squat",), ("pinv", "qp-pyramid/daqp"), duration_s=SHORT)
    results = run(grid, tmp_path, progress=False)
    assert results.ran == 2 and results.skipped == 0
    rows = read_table(results.table_path())
    assert [r["distributor"] for r in rows] == ["pinv", "qp-pyramid/daqp"]
    for row in rows:
        assert row["status"] == "ok" and row["fell"] is False
        assert row["duration_s"] == pytest.approx(SHORT)
        assert row["tick_median_us"] > 0 and row["numpy_version"]
        cell_dir = tmp_path / "cells" / row["key"]
        assert (cell_dir / "metrics.json").is_file() and (cell_dir / "log.npz").is_file()
    md, html = report(results)
    text = md.read_text()
    assert "## Scenario squat" in text and "qp-pyramid/daqp" in text
    page = html.read_text()
    assert "data:image/png;base64," in page and "<table>" in page
    assert "src='figures" not in page  # self-contained


def test_schema(tmp_path):
    results = run(Grid(("squat",), ("pinv",), duration_s=SHORT), tmp_path, progress=False)
    header = results.table_path().read_text().splitlines()[0].split(",")
    assert header == list(SCHEMA)
    schema = json.loads(results.table_path().with_suffix(".schema.json").read_text())
    assert set(schema) == set(SCHEMA)
    assert all({"type", "description"} <= set(v) for v in schema.values())
    row = read_table(results.table_path())[0]
    types = {"float": float, "int": int, "bool": bool, "str": str}
    for key, (kind, _) in SCHEMA.items():
        if row[key] is not None:
            assert isinstance(row[key], types[kind]), key


def test_rerun_skips_and_changes_nothing(tmp_path):
    grid = Grid(("squat",), ("pinv",), duration_s=SHORT)
    run(grid, tmp_path, progress=False)
    result_file = next((tmp_path / "cells").glob("*/result.json"))
    table = tmp_path / "results.csv"
    before = (result_file.stat().st_mtime_ns, table.stat().st_mtime_ns, table.read_bytes())
    again = run(grid, tmp_path, progress=False)
    assert again.ran == 0 and again.skipped == 1
    assert (result_file.stat().st_mtime_ns, table.stat().st_mtime_ns,
            table.read_bytes()) == before


def test_failing_cell_is_recorded_and_sweep_goes_on(tmp_path):
    # the grid refuses an unknown backend when built; an extra cell is run as it is
    grid = Grid(("squat",), ("pinv",), duration_s=SHORT,
                extra=(Cell("squat", "qp-pyramid/no-such-backend", duration_s=SHORT),))
    results = run(grid, tmp_path, progress=False)
    by = {r["distributor"]: r for r in results.rows}
    assert by["qp-pyramid/no-such-backend"]["status"] == "error"
    assert "InvalidOptionError" in by["qp-pyramid/no-such-backend"]["error"]
    assert by["pinv"]["status"] == "ok"
    again = run(grid, tmp_path, progress=False)
    assert again.ran == 0  # errors are kept unless asked
    assert run(grid, tmp_path, progress=False, rerun_errors=True).ran == 1


@pytest.mark.parametrize("damage", ["[]", '"ok"', "null", "{}", "not json {",
                                    "another cell's", "no status"])
def test_a_damaged_result_file_runs_its_cell_again(tmp_path, damage):
    """A result.json that is no row of its cell (a list, a string, another cell's row, a row
    without a status) stopped the table with an AttributeError or was tabled as the cell's:
    the cell runs again, the others are kept."""
    grid = Grid(("squat",), ("pinv", "qp-pyramid/daqp"), duration_s=0.2)
    first = run(grid, tmp_path, progress=False)
    pinv, other = (tmp_path / "cells" / row["key"] / "result.json" for row in first.rows)
    kept = other.stat().st_mtime_ns
    if damage == "another cell's":
        pinv.write_text(other.read_text())
    elif damage == "no status":
        row = json.loads(pinv.read_text())
        del row["status"]
        pinv.write_text(json.dumps(row))
    else:
        pinv.write_text(damage)
    again = run(grid, tmp_path, progress=False)
    assert (again.ran, again.skipped) == (1, 1)
    assert [r["distributor"] for r in again.rows] == ["pinv", "qp-pyramid/daqp"]
    assert [r["status"] for r in read_table(again.table_path())] == ["ok", "ok"]
    assert other.stat().st_mtime_ns == kept


KILL_ON_SECOND_CELL = """
import os, signal, sys
from qpforce.comparisons import runner
from qpforce.cli import main

real, calls = runner.run_cell, []
def run_cell(*args, **kwargs):  # the process dies as it starts its second cell
    calls.append(1)
    if len(calls) == 2:
        os.kill(os.getpid(), signal.SIGKILL)
    return real(*args, **kwargs)
runner.run_cell = run_cell
sys.exit(main(sys.argv[1:]))
"""


def test_killed_sweep_resumes_keeping_finished_cells(tmp_path):
    """A sweep killed (SIGKILL, no clean-up) as it starts its second cell keeps the first and
    the rerun does only the other two: deterministic, no race with a timer."""
    out = tmp_path / "sweep"
    args = ["compare", "--scenarios", "squat", "--distributors",
            "pinv,qp-unilateral/daqp,qp-pyramid/daqp", "--duration", "0.5", "--out", str(out),
            "--no-report"]
    killed = subprocess.run([sys.executable, "-c", KILL_ON_SECOND_CELL, *args],
                            capture_output=True, text=True, timeout=300)
    assert killed.returncode == -signal.SIGKILL, killed.stderr
    finished = {p: p.stat().st_mtime_ns for p in out.glob("cells/*/result.json")}
    assert len(finished) == 1
    done = subprocess.run([sys.executable, "-m", "qpforce.cli", *args], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "1 already done, 2 to run" in done.stderr
    assert len(list(out.glob("cells/*/result.json"))) == 3
    for path, mtime in finished.items():
        assert path.stat().st_mtime_ns == mtime  # finished cells were kept, not rerun
    rows = read_table(out / "results.csv")
    assert [r["status"] for r in rows] == ["ok"] * 3


def _killed(*_args, **_kwargs):
    """A worker killed as it starts (a signal, the out-of-memory killer)."""
    import os

    os.kill(os.getpid(), signal.SIGKILL)


def test_a_worker_killed_is_a_clear_error_not_a_broken_pool(tmp_path, monkeypatch):
    """A worker process killed mid-sweep (jobs > 1) ended the sweep with concurrent.futures'
    BrokenProcessPool traceback; the push study and robustness sweep likewise."""
    from qpforce import WorkerError
    from qpforce.comparisons import runner
    from qpforce.comparisons.parallel import map_in_processes
    from qpforce.sim.progress import progress_bar

    monkeypatch.setattr(runner, "run_cell", _killed)
    with pytest.raises(WorkerError, match="a worker process \\(one of 2\\) died before its "
                                          "run finished.*the cells that finished are kept"):
        run(Grid(("squat",), ("pinv", "qp-pyramid/daqp"), duration_s=0.1), tmp_path,
            jobs=2, progress=False)
    with progress_bar(2, "runs", "runs", enabled=False) as bar, \
            pytest.raises(WorkerError, match="died before its run finished.*nothing was written"):
        map_in_processes(_killed, [1, 2], 2, bar)


def test_ray_engine_matches_local(tmp_path):
    pytest.importorskip("ray")
    grid = Grid(("squat",), ("pinv", "qp-pyramid/daqp"), seeds=(0, 1), duration_s=SHORT)
    local = run(grid, tmp_path / "local", progress=False)
    remote = run(grid, tmp_path / "ray", jobs=2, engine="ray", progress=False)
    a, b = read_table(local.table_path()), read_table(remote.table_path())
    assert [r["engine"] for r in b] == ["ray"] * 4
    skip = set(TIMING_COLUMNS) | {"key"}
    for ra, rb in zip(a, b, strict=True):
        for col in SCHEMA:
            if col in skip:
                continue
            assert ra[col] == rb[col], col


def test_cell_key_is_stable_and_distinct():
    a = Cell("squat", "pinv")
    assert a.key == Cell("squat", "pinv").key
    assert a.key != Cell("squat", "pinv", seed=1).key != Cell("squat", "pinv", mu=0.3).key
    assert Path(a.key).name == a.key


def test_a_described_robot_s_cells_are_keyed_by_its_files_content(tmp_path):
    """A cell's key held the --robot path alone: after an edit of the description (or of a
    local model file it names) a resumed sweep read the old results back as done. The key
    follows the files' content; a registered robot's keys are as they were."""
    import shutil

    from qpforce.robots import _DESCRIPTIONS

    description = tmp_path / "my_robot.toml"
    shutil.copy(_DESCRIPTIONS / "talos.toml", description)
    before = Cell("squat", "pinv", robot=str(description)).key
    assert Cell("squat", "pinv", robot=str(description)).key == before
    description.write_text(description.read_text().replace(
        "nominal_com_height_m = 0.86", "nominal_com_height_m = 0.84"))
    assert Cell("squat", "pinv", robot=str(description)).key != before
    model = tmp_path / "robot.xml"  # a local model beside its sidecar description
    model.write_text("<mujoco/>")
    (tmp_path / "robot.qpforce.toml").write_text('name = "r"\n')
    first = Cell("squat", "pinv", robot=str(model)).key
    model.write_text("<mujoco model='edited'/>")
    assert Cell("squat", "pinv", robot=str(model)).key != first
    assert "robot_files_sha1" not in Cell("squat", "pinv", robot="talos").config()


def test_tsid_baseline_row(tmp_path):
    """The TSID peer baseline drives the same Model I squat and gets its own row."""
    from qpforce.comparisons.tsid_baseline import tsid_available

    if not tsid_available():
        pytest.skip("tsid not installed (bash scripts/install_tsid.sh)")
    results = run(Grid(("squat",), ("tsid", "pinv"), duration_s=2.0), tmp_path, progress=False)
    rows = {r["distributor"]: r for r in read_table(results.table_path())}
    assert rows["tsid"]["status"] == "ok" and rows["tsid"]["fell"] is False
    assert rows["tsid"]["com_rms_z_m"] < 0.01 and rows["tsid"]["tick_median_us"] > 0
    md, _ = report(results)
    assert "ratio qpforce / TSID" in md.read_text()


def test_report_includes_a_push_study(tmp_path):
    from qpforce.comparisons.push_study import PushStudy, run_push_study

    results = run(Grid(("squat",), ("pinv",), duration_s=SHORT), tmp_path, progress=False)
    study = PushStudy("squat", ("pinv",), n_directions=2, max_force_N=200.0, push_time_s=0.5,
                      settle_s=1.0, resolution_N=100.0, gains="stiff")
    run_push_study(study, tmp_path / "push-study", progress=False)
    grid = PushStudy("squat", ("pinv",), n_directions=2, push_time_s=0.5, settle_s=1.0,
                     forces_N=(50.0, 100.0), gains="stiff")
    run_push_study(grid, tmp_path / "push-grid", progress=False)  # a survival grid beside
    md, html = report(results)
    text = md.read_text()
    assert "## Push robustness: squat" in text and "| pinv |" in text
    assert "| pinv | 50 N |" in text and "Fraction of the push times survived" in text
    assert "walking survived 1500 N" not in text  # the paper's walking: not the squat's
    assert html.read_text().count("data:image/png;base64,") >= 4


def test_a_push_study_with_a_window_too_short_for_a_fall_says_so(tmp_path):
    """``--settle 0.01`` reported the squat surviving 1500 N (nothing falls in 10 ms), where
    it falls at 100 N with a window of a second, without a word; a window under a second
    is now warned of, one of a second or more is not."""
    import warnings

    from qpforce.comparisons.push_study import SHORT_SETTLE_S, PushStudy, run_push_study

    def study(settle_s):
        return PushStudy("squat", ("pinv",), n_directions=1, push_time_s=0.5,
                         settle_s=settle_s, forces_N=(300.0,))

    with pytest.warns(UserWarning, match=r"settle_s 0.05 s is short: .* give at least 1 s"):
        short = run_push_study(study(0.05), tmp_path / "short", progress=False)
    assert short["survived"]["pinv"] == [[[True]]]  # what the warning is about
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        long = run_push_study(study(SHORT_SETTLE_S), tmp_path / "long", progress=False)
    assert long["survived"]["pinv"] == [[[False]]]  # 300 N tips the squat within the second
    assert not [w for w in caught if "settle_s" in str(w.message)]


def test_a_push_study_names_its_conditions_and_defines_its_own(tmp_path):
    """A PushStudy given conditions of one's own wrote their repr into push_study.json and
    the report's title; registered conditions are their name there (as a run's metrics),
    one's own the name with their whole definition, told apart from the registered ones."""
    import json
    from dataclasses import replace

    from qpforce.comparisons.push_study import PushStudy, run_push_study
    from qpforce.sim.conditions import PAPER

    stiff = replace(PAPER, ground=replace(PAPER.ground, stiffness_N_per_m=5e5))
    for conditions, path in ((PAPER, "registered"), (stiff, "own")):
        study = PushStudy("squat", ("pinv",), n_directions=1, push_time_s=0.5, settle_s=0.5,
                          forces_N=(100.0,), conditions=conditions)
        result = run_push_study(study, tmp_path / path, progress=False)
        assert result["survived"]["pinv"] == [[[True]]]  # 100 N for 0.1 s: the squat stands
        written = json.loads((tmp_path / path / "push_study.json").read_text())["study"]
        assert written["conditions"] == "paper"
        if conditions is PAPER:
            assert "conditions_definition" not in written
        else:
            assert written["conditions_definition"]["ground"]["stiffness_N_per_m"] == 5e5


@pytest.mark.parametrize("text, problem", [
    ('{"study": {"scenario": "squat"', "not JSON"),
    ("{}", "not a push study's result"),
    ("[1, 2]", "not a push study's result"),
    ('{"study": {}, "directions_deg": [0.0]}', "not a push study's result"),
])
def test_a_push_study_file_that_is_none_is_named_by_the_report(tmp_path, text, problem):
    """A half-written or foreign push_study.json in the comparison's folder stopped the
    report with a JSONDecodeError or a KeyError 'study'."""
    (tmp_path / "push").mkdir()
    (tmp_path / "push" / "push_study.json").write_text(text)
    with pytest.raises(ConfigError, match=f"push_study.json' in the comparison's folder is "
                                          f"{problem}.*qpforce push-study --out "):
        report(Results([], tmp_path, 0, 0))


@pytest.mark.parametrize("damage, problem", [
    ("metrics.json", "not JSON"),
    ("log.npz", "not an archive of arrays"),
    ("series", "without the series com_ref the figures draw"),
])
def test_a_finished_cells_damaged_file_is_named_by_the_report(tmp_path, damage, problem):
    """A finished cell's metrics.json or log.npz damaged after its run (cut short, edited)
    stopped the report with a JSONDecodeError, BadZipFile or KeyError."""
    results = run(Grid(("squat",), ("pinv",), duration_s=0.2), tmp_path, progress=False)
    cell = tmp_path / "cells" / results.rows[0]["key"]
    if damage == "series":
        with np.load(cell / "log.npz") as data:
            arrays = {k: data[k] for k in data.files if k != "com_ref"}
        np.savez(cell / "log.npz", **arrays)
    else:
        (cell / damage).write_bytes((cell / damage).read_bytes()[:40])
    with pytest.raises(ConfigError, match=f"{damage if damage != 'series' else 'log.npz'}' of "
                                          f"a finished cell is {problem}.*remove its folder"):
        report(results)


def test_the_reports_run_column_is_read_from_the_cells(tmp_path):
    """The paper's conditions beside this run's: the walk's height, pushes and steps as the
    cell ran them (a 1 s walk with one side push meets none of the paper's pushes)."""
    from qpforce.sim.plant import Push

    results = run(Grid(("driven-walk",), ("pinv",), pushes=(Push(0.5, (0.0, 300.0, 0.0), 0.1),),
                       duration_s=1.0), tmp_path, progress=False)
    metrics = json.loads(next(tmp_path.glob("cells/*/metrics.json")).read_text())
    text = report(results)[0].read_text()
    row = next(line for line in text.splitlines() if line.startswith("| CoM height |"))
    assert f"| {metrics['scenario_config']['com_height_m']:.3f} m |" in row
    pushes = next(line for line in text.splitlines() if line.startswith("| pushes"))
    assert "300 N (+0, +300) at 0.5 s" in pushes and "4 s apart" not in pushes


def test_the_tsid_baseline_refuses_a_walk_and_a_grid_a_run_below_one_tick():
    from qpforce.comparisons.tsid_baseline import check_tsid_scenario
    from qpforce.errors import ConfigError
    from qpforce.scenarios import make_scenario

    check_tsid_scenario(make_scenario("squat"))
    for name in ("driven-walk", "speed-walk"):
        with pytest.raises(ConfigError, match="has no walking controller"):
            check_tsid_scenario(make_scenario(name))
    with pytest.raises(ConfigError, match="at least one control tick"):
        Grid(("squat",), ("pinv",), duration_s=0.0005)


def test_cells_run_under_the_paper_conditions(tmp_path):
    """A conditions axis: realistic cells keep the key they had before the field existed,
    paper cells get their own and run on the spring ground (no friction bound)."""
    import hashlib
    from dataclasses import asdict

    plain = Cell("squat", "pinv")
    legacy = {k: v for k, v in asdict(plain).items()  # the fields that came later, unset
              if k not in ("conditions", "settings", "distributor_options")}
    digest = hashlib.sha1(json.dumps(legacy, sort_keys=True).encode()).hexdigest()[:10]
    assert plain.key.endswith(digest)
    assert Cell("squat", "pinv", conditions="paper").key != plain.key
    results = run(Grid(("squat",), ("pinv",), duration_s=SHORT, conditions="paper"), tmp_path,
                  progress=False)
    (row,) = read_table(results.table_path())
    assert row["status"] == "ok" and row["conditions"] == "paper"
    assert row["mu"] in (None, "") and row["fell"] is False


def test_a_serial_sweep_shows_each_cell_progressing(tmp_path, capsys):
    """A cell is not silent until it ends: its own bar over simulated time, with the time
    left, and the sweep's bar over cells."""
    run(Grid(("squat",), ("pinv",), duration_s=SHORT), tmp_path / "sweep", progress=True)
    err = capsys.readouterr().err
    assert "squat/pinv" in err and "s simulated" in err and "left" in err
    assert "cells:" in err and "1/1" in err


def test_a_seeded_cell_is_its_scenario_with_one_perturbation(model1):
    """The seed's perturbed start is the same at every call (TSID reads it before the run),
    differs between seeds, and the scenario's fall rule (it does not step) carries over."""
    from qpforce.comparisons.runner import _SeededScenario
    from qpforce.scenarios import make_scenario

    one, two = (_SeededScenario(make_scenario("squat"), seed) for seed in (1, 2))
    q1, v1 = one.initial_state(model1)
    assert np.array_equal(v1, one.initial_state(model1)[1])
    assert not np.array_equal(v1, two.initial_state(model1)[1])
    assert np.array_equal(q1, make_scenario("squat").initial_state(model1)[0])
    assert one.steps is False and _SeededScenario(make_scenario("driven-walk"), 1).steps


@pytest.mark.parametrize("kwargs, error, message", [
    ({"distributors": "pinv"}, ConfigError, r"not the string 'pinv' .*write \('pinv',\)"),
    ({"scenarios": "squat"}, ConfigError, r"write \('squat',\)"),
    ({"distributors": ()}, ConfigError, "must be a non-empty tuple of distributor names"),
    ({"distributors": ("nope",)}, UnknownNameError, "unknown distributor 'nope'"),
    ({"distributors": ("qp-pyramid/nope",)}, InvalidOptionError, "unknown solver 'nope'"),
    ({"scenarios": ("nope",)}, UnknownNameError, "unknown scenario 'nope'"),
    ({"gains": "ultra"}, ConfigError, r"unknown gain preset 'ultra'; valid: \['paper'"),
    ({"conditions": "ideal"}, UnknownNameError, "unknown conditions 'ideal'"),
    ({"robot": "nobody"}, UnknownNameError, "unknown robot 'nobody'"),
    ({"seeds": 3}, ConfigError, r"seeds must be a non-empty tuple .*tuple\(range\(3\)\)"),
    ({"mus": 0.5}, ConfigError, r"mus must be a non-empty tuple .*got 0.5"),
    ({"pushes": (3,)}, ConfigError, "pushes must be a tuple of Push or None"),
    ({"extra": ("squat",)}, ConfigError, "extra cells must be a tuple of Cell"),
    ({"mus": (0.5, 6.0)}, ConfigError, "friction coefficients must be at most 5 on MuJoCo's"),
    ({"mus": (1e-4, 0.5)}, ConfigError, "coefficients must be at least 0.001 on MuJoCo's"),
    # the table-lean's table is MuJoCo's contact under the paper's ground too
    ({"scenarios": ("table-lean",), "mus": (6.0,), "conditions": "paper", "robot": "model2"},
     ConfigError, "with table-lean must be at most 5 on MuJoCo's contact .* the scene's"),
])
def test_a_grid_checks_its_axes_and_names_when_built(kwargs, error, message):
    """A string is no tuple of names (it ran one error cell per letter), and every name is
    checked (a distributor's backend too) before any cell runs."""
    args = {"scenarios": ("squat",), "distributors": ("pinv",), "duration_s": 0.01, **kwargs}
    with pytest.raises(error, match=message):
        Grid(**args)


def test_a_push_on_a_body_the_robot_lacks_is_refused_before_any_cell():
    """A grid's push on a body of no robot of the grid was found by each cell, recorded as
    its error after the others had run."""
    from qpforce.sim.plant import Push

    with pytest.raises(ConfigError, match="the grid's pushes on robot model1: push body "
                                          "'l_hand' is not in the model; give one of its"):
        Grid(("squat",), ("pinv",), pushes=(Push(1.0, (50.0, 0.0, 0.0), 0.1, body="l_hand"),))
    grid = Grid(("squat",), ("pinv",), pushes=(Push(1.0, (50.0, 0.0, 0.0), 0.1, body="torso"),))
    assert grid.cells()[0].push.body == "torso"


def test_a_friction_beyond_mujocos_is_refused_before_any_cell_but_not_on_the_corner_ground():
    """``compare --mu 1e9`` ran its cells, each an error (the plant refuses mu > 5); the
    grid refuses it when built, unless the paper's corner ground, whose mu is unbounded."""
    with pytest.raises(ConfigError, match=r"at most 5 on MuJoCo's contact .*got 1000000000.0"):
        Grid(("squat",), ("pinv",), mus=(1e9,))
    assert Grid(("squat",), ("pinv",), mus=(1e9,), conditions="paper").mus == (1e9,)


def test_a_push_study_refuses_a_normal_force_bound_no_foot_carries_when_built():
    """distributor_options min_normal_force_N=1e6 failed in the first run's process, after
    the progress bar had started; refused when the study is built, as by the controller."""
    from qpforce.comparisons.push_study import PushStudy

    with pytest.raises(InvalidOptionError, match="qp-pyramid/daqp's option "
                                                 "min_normal_force_N .* give at most 184 N"):
        PushStudy(distributors=("qp-pyramid/daqp", "qp-unilateral/daqp"),
                  distributor_options=(("min_normal_force_N", 1e6),))
    PushStudy(distributors=("qp-unilateral/daqp",),
              distributor_options=(("min_normal_force_N", 10.0),))


def test_a_grid_takes_lists_names_with_backends_and_the_tsid_baseline():
    grid = Grid(["squat"], ["pinv", "qp-pyramid/daqp", "tsid"], seeds=[0, 1], mus=[None, 0.5],
                gains="stiff", robot="model1", conditions="paper")
    assert len(grid.cells()) == 12


@pytest.mark.parametrize("kwargs, message", [
    ({"forces_N": 500.0}, r"forces_N must be a non-empty tuple of numbers, e.g. \(500.0, "),
    ({"forces_N": ("500",)}, r"forces_N must be a tuple of numbers.*got '500'"),
    ({"forces_N": (True,)}, r"forces_N must be a tuple of numbers.*got True"),
    ({"forces_N": (500.0, 500.0)}, "forces_N gives 500.0 more than once"),
    ({"forces_N": (500.0,), "push_times_s": 3.0}, "push_times_s must be a non-empty tuple"),
    ({"forces_N": (500.0,), "push_times_s": "3"},
     r"push_times_s must be a tuple of numbers.*not the string '3' \(read letter by letter\): "
     r"write \(3,\)$"),
    ({"forces_N": (500.0,), "push_times_s": (3.0, 3.0)}, "push_times_s gives 3.0 more than"),
    ({"scenario": "table-lean", "robot": "model1"}, "table-lean needs hand contact groups"),
    ({"settings": (("duration_s", 20.0),)},  # accepted, and the runs kept their length
     r"set duration_s does not apply; give --settle S"),
])
def test_a_push_study_checks_its_grid_and_robot_when_built(kwargs, message):
    """A grid's forces and push times that are no tuple of numbers raised numpy's or
    Python's TypeError, a bool or a repeated value ran (a repeat counted twice in the
    share survived); a robot the scenario cannot stand on failed in the first run's
    process, after the progress bar had started."""
    from qpforce.comparisons.push_study import PushStudy

    with pytest.raises(ConfigError, match=message):
        PushStudy(**kwargs)
    assert PushStudy(forces_N=[500.0, 1000.0], push_times_s=[3.0, 3.25]).forces_N


@pytest.mark.parametrize("kwargs, message", [
    ({"faults": "latency"}, r"faults must be a tuple of fault names.*write \('latency',\)"),
    ({"scenarios": "squat"}, r"write \('squat',\)"),
    ({"distributors": "pinv"}, r"write \('pinv',\)"),
    ({"faults": ("wind",)}, "unknown fault 'wind'; faults: latency"),
    ({"jobs": "2"}, "jobs must be an integer >= 1, got '2'"),
    ({"jobs": 1.5}, "jobs must be an integer >= 1, got 1.5"),
    ({"duration_scale": "0.5"}, r"duration_scale must be a number in \(0, 1\]"),
    ({"duration_scale": 0.0}, r"duration_scale must be a number in \(0, 1\]"),
    # runs too short for the latency levels swept: refused mid-study, the chains before lost
    ({"faults": ("latency",), "scenarios": ("reach", "squat"), "duration_scale": 0.001},
     r"duration_scale 0.001 makes the squat's run 0.01 s long; it must be longer than the "
     r"0.012 s latency the study sweeps \(0.013 s or more\): give duration_scale >= 0.0013"),
    ({"faults": ("inertia",), "duration_scale": 1e-5},
     r"the squat's run 0.0001 s long; it must be at least one time step \(0.001 s or more\)"),
    # a setting the scenario's robot cannot stand with: refused before the first chain ran
    ({"settings": (("squat_amplitude_m", -1.0),)}, "takes the CoM to -0.210 m"),
])
def test_a_robustness_study_checks_its_settings_when_built(kwargs, message):
    from qpforce.comparisons.robustness import RobustnessStudy

    with pytest.raises(ConfigError, match=message):
        RobustnessStudy(**{"scenarios": ("squat",), **kwargs})


def test_a_robustness_study_refuses_faults_that_apply_to_none_of_its_scenarios():
    """The ground ahead is met by the walk only: a sweep of it over the squat alone would run
    the fault-free runs and table '-'; one fault of that kind among others is a warning."""
    import warnings

    from qpforce.comparisons.robustness import RobustnessStudy

    with pytest.raises(ConfigError, match="no fault of the study applies to its scenarios "
                                          r"\(squat\): step-up applies to walk only"):
        RobustnessStudy(faults=("step-up",), scenarios=("squat",))
    with pytest.warns(UserWarning, match="step-up applies to none of the study's scenarios "
                                         r"\(squat, reach\)"):
        RobustnessStudy(faults=("latency", "step-up"), scenarios=("squat", "reach"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        RobustnessStudy(faults=("step-up",), scenarios=("squat", "walk"))
        RobustnessStudy(scenarios=("squat",))  # every fault, the default: no warning


def _robustness_result(**changes) -> dict:
    """A one-chain robustness.json as 'qpforce robustness' writes it."""
    cell = {"level": 1.2, "held": True, "fall_time_s": None, "com_rms_m": 0.01,
            "mean_speed_mps": None}
    result = {"faults": {"inertia": {"key": "inertia_scale", "levels": [1.2, 1.5, 2.0, 3.0],
                                     "unit": "x", "description": "every inertia scaled"}},
              "scenarios": ["squat"], "distributors": ["pinv"], "duration_scale": 0.1,
              "settings": {},
              "nominal": [{"scenario": "squat", "distributor": "pinv", "held": True,
                           "fall_time_s": None, "com_rms_m": 0.01, "mean_speed_mps": None}],
              "chains": [{"fault": "inertia", "scenario": "squat", "distributor": "pinv",
                          "cells": [cell], "largest_held": 1.2}]}
    return {**result, **changes}


def test_merging_refuses_a_robustness_json_this_version_cannot_table():
    from qpforce.comparisons.robustness import format_table, merge_results

    assert "| inertia (1.2, 1.5, 2, 3 x) | 1.2 [1.0x] |" in format_table(
        merge_results([_robustness_result()], ["a.json"]))
    base = _robustness_result()
    wind = {"wind": base["faults"]["inertia"]}
    chain = {k: v for k, v in base["chains"][0].items() if k != "scenario"}
    cell = {k: v for k, v in base["chains"][0]["cells"][0].items() if k != "held"}
    for result, message in (
            (_robustness_result(faults=wind), "its fault 'wind' is unknown to this version"),
            (_robustness_result(chains=[{**base["chains"][0], "fault": "wind"}]),
             "its chain 1's fault 'wind' is unknown"),
            (_robustness_result(chains=[chain]), "its chain 1 lacks scenario"),
            (_robustness_result(nominal=[{"distributor": "pinv"}]),
             "its nominal run 1 lacks scenario"),
            (_robustness_result(chains=[{**base["chains"][0], "cells": [cell]}]),
             "a cell of its chain 1 lacks held"),
            (_robustness_result(scenarios="squat"), "its scenarios must be JSON lists")):
        with pytest.raises(ConfigError, match=f"'b.json' to merge is not a robustness.json "
                                              f".*: {message}"):
            merge_results([_robustness_result(), result], ["a.json", "b.json"])


def test_merging_studies_of_other_runs_names_the_files_and_what_to_run():
    """'the studies to merge have different duration scales' named neither file, nor the
    scales, nor what would merge."""
    from qpforce.comparisons.robustness import merge_results

    with pytest.raises(ConfigError, match=r"different duration scales: 'a.json' 0.1, 'b.json' "
                                          r"0.5 \(their runs are not alike\); merge studies "
                                          r"run with one --duration-scale$"):
        merge_results([_robustness_result(), _robustness_result(duration_scale=0.5)],
                      ["a.json", "b.json"])
    with pytest.raises(ConfigError, match=r"different scenario settings: study 1 \{\} and "
                                          r"study 2 \{'squat_amplitude_m': 0\}; merge studies "
                                          r"run with the same --set$"):
        merge_results([_robustness_result(),
                       _robustness_result(settings={"squat_amplitude_m": 0})])


def test_a_shortened_robustness_study_says_so_in_its_table_and_figure(tmp_path, monkeypatch):
    """Runs shortened by --duration-scale were told only in robustness.json; the table and
    the figure's title say it too, and the full runs' say nothing."""
    import matplotlib.pyplot as plt

    from qpforce.comparisons.robustness import figure, format_table

    titles = []
    close = plt.close
    monkeypatch.setattr(plt, "close", lambda fig: (titles.append(fig.axes[0].get_title()),
                                                   close(fig)))
    for scale, said in ((0.1, True), (1.0, False)):
        result = _robustness_result(duration_scale=scale)
        table = format_table(result)
        figure(result, tmp_path / "robustness.png")
        assert ("runs shortened to 0.1x their durations (duration scale 0.1)" in table) is said
        assert "\n\nEach cell: the largest level held (no fall by the run's end) with every " \
            "milder one held too" in table  # what the cells and their brackets are
        assert table.splitlines()[-1].startswith("runs shortened") is said
        assert ("runs shortened to 0.1x" in titles[-1]) is said
    assert "| inertia (1.2, 1.5, 2, 3 x) | 1.2 [1.0x] |" in table


@pytest.mark.parametrize("axes, message", [
    ({"mus": (None, 1.0)}, "the grid's mus gives 1.0 more than once ('model' is model1's"),
    ({"mus": (0.5, 0.5)}, "the grid's mus gives 0.5 more than once"),
    ({"seeds": (0, 0)}, "the grid's seeds gives 0 more than once"),
    ({"distributors": ("pinv", "pinv")}, "the grid's distributors gives pinv more than once")])
def test_a_grid_axis_that_names_a_cell_twice_is_refused(axes, message):
    """Through the API as through the CLI: a value twice on an axis is one cell run and
    counted twice; the model's friction (None) on Model I is mu = 1, so None and 1.0 are
    one cell too (under the paper's unbounded corner ground they are two)."""
    settings = {"distributors": ("pinv",), **axes}
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        Grid(("squat",), **settings)
    Grid(("squat",), ("pinv",), mus=(None, 1.0), conditions="paper")


@pytest.mark.parametrize("robot", ["model1", "g1"])
def test_the_random_bench_problems_stand_on_the_benched_robots_soles(robot):
    """``bench --problems random --robot g1`` used to time Model I's soles while its JSON
    said g1: the problems' points are the robot's own sole sites, as MuJoCo places them at
    the standing posture, and the forces scale with its weight."""
    import mujoco

    from qpforce.comparisons.bench import _standing_plant, random_problems

    model, plant = _standing_plant(robot)
    sites = [mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_SITE, s)
             for g in model.foot_groups for s in model.spec.contact_groups[g]]
    problems = random_problems(50, robot=robot)
    for p in problems:
        assert np.allclose(p.points_in_world, plant.data.site_xpos[sites], atol=1e-6)
    scale = model.mass_kg / 75.0  # Model I's 300-1200 N, scaled to the robot's weight
    normal = np.array([p.force_in_world[2] for p in problems])
    assert 300.0 * scale <= normal.min() and normal.max() <= 1200.0 * scale


def test_run_refuses_arguments_of_the_wrong_kind_before_any_cell(tmp_path):
    """run() with a jobs count that is no integer (Python's TypeError deep in the pool), a
    tuple for the grid (AttributeError) or a file for the directory (FileExistsError) is a
    ConfigError, and no cell is written."""
    grid = Grid(("squat",), ("pinv",), duration_s=SHORT)
    (tmp_path / "file").write_text("x")
    for kwargs, message in [({"jobs": "2"}, "jobs must be an integer >= 1, got '2'"),
                            ({"jobs": 1.5}, "jobs must be an integer >= 1, got 1.5"),
                            ({"out_dir": tmp_path / "file"}, "out_dir: cannot write the "
                                                             "comparison .* is a file")]:
        args = {"grid": grid, "out_dir": tmp_path / "out", "progress": False, **kwargs}
        with pytest.raises(ConfigError, match=message):
            run(**args)
    with pytest.raises(ConfigError, match="run takes a comparisons.Grid"):
        run(("squat",), tmp_path / "out", progress=False)
    assert not (tmp_path / "out" / "cells").exists()


def test_reading_back_refuses_what_is_no_results_table(tmp_path):
    """read_table on a missing file, a directory or a file of another header is a
    ConfigError (FileNotFoundError, IsADirectoryError, or rows of HTML before); write_table
    takes a str path (AttributeError before) and reads back as written."""
    with pytest.raises(ConfigError, match=r"no results table at .*\(no such file\)"):
        read_table(tmp_path / "results.csv")
    with pytest.raises(ConfigError, match=r"no results table at .*\(a directory\)"):
        read_table(tmp_path)
    (tmp_path / "report.html").write_text("<!doctype html><html>\n<p>a, b</p>\n")
    with pytest.raises(ConfigError, match="is no results table: its header lacks key, status"):
        read_table(tmp_path / "report.html")
    row = {"key": "k", "status": "ok", "seed": 0, "fell": False, "mu": 0.5}
    write_table([row], str(tmp_path / "results.csv"))
    back = read_table(str(tmp_path / "results.csv"))[0]
    assert {k: back[k] for k in row} == row


@pytest.mark.parametrize("column, text, message", [
    ("seed", "x", "column 'seed' holds 'x', not an integer"),
    ("seed", "1.5", "column 'seed' holds '1.5', not an integer"),
    ("fell", "maybe", "column 'fell' holds 'maybe', not True or False"),
    ("mu", "high", "column 'mu' holds 'high', not a number"),
    ("extra", "1,2", "more fields than the header's 4"),
])
def test_reading_back_refuses_a_value_not_of_its_columns_type(tmp_path, column, text,
                                                              message):
    """A results.csv edited by hand: a seed 'x' raised numpy's ValueError, a 'fell' of
    'maybe' was read as False."""
    path = tmp_path / "results.csv"
    values = {"key": "k", "status": "ok", "seed": "0", "fell": "False", "mu": "1.0"}
    header = ["key", "status", "seed", "fell"] + (["mu"] if column == "mu" else [])
    cells = [values[k] if k != column else text for k in header]
    if column == "extra":
        cells.append(text)
    path.write_text(",".join(header) + "\n" + ",".join(cells) + "\n")
    with pytest.raises(ConfigError, match=f"results.csv', line 2: {message}"):
        read_table(path)


def test_report_refuses_what_is_no_results_and_a_file_for_its_directory(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(ConfigError, match="report takes the Results"):
        report(str(tmp_path))
    with pytest.raises(ConfigError, match="out_dir: cannot write the report .* is a file"):
        report(Results([], tmp_path, 0, 0), tmp_path / "file")


def test_an_error_with_a_bar_or_a_line_break_stays_one_table_row(tmp_path):
    """A cell's error text holding '|' or a line break (MuJoCo's XML errors do) split its
    row of the Markdown report's table into broken rows."""
    error = "ModelError: XML Error: bad | attribute\nElement 'body', line 3"
    row = {"key": "squat__pinv__s0__x", "status": "error", "error": error,
           "scenario": "squat", "distributor": "pinv", "seed": 0}
    md, html_path = report(Results([row], tmp_path, 1, 0))
    lines = md.read_text().splitlines()
    at = lines.index("| cell | error |")
    assert lines[at + 2] == ("| squat__pinv__s0__x | ModelError: XML Error: bad \\| attribute"
                             "<br>Element 'body', line 3 |")
    assert lines[at + 3] == ""
    assert "bad | attribute" in html_path.read_text()  # the HTML table as it was


@pytest.mark.parametrize("kwargs, message", [
    ({"seed": -1}, r"a cell's seed must be an integer >= 0 .*got -1"),
    ({"seed": 1.5}, "a cell's seed must be an integer"),
    ({"mu": -1.0}, r"a cell's mu must be a finite number > 0 .*got -1.0"),
    ({"push": "1:100,0,0:0.1"}, "a cell's push must be a Push or None"),
    ({"duration_s": 0.0}, "a cell's duration must be a finite number of at least one"),
    # a name that is no string: the key's str.replace raised AttributeError
    ({"distributor": 5}, "a cell's distributor must be a name, e.g. 'pinv', got 5"),
    ({"scenario": None}, "a cell's scenario must be a name, e.g. 'squat', got None"),
    ({"robot": 3}, "a cell's robot must be a name, e.g. 'model1' or 'my_robot.toml', got 3"),
])
def test_a_cell_given_by_hand_checks_its_numbers(kwargs, message):
    """A grid's extra cell of seed -1 ran into numpy's "ValueError: expected non-negative
    integer", recorded as the cell's error after the sweep started."""
    with pytest.raises(ConfigError, match=message):
        Cell(**{"scenario": "squat", "distributor": "pinv", **kwargs})
    assert Cell("squat", "pinv", seed=2, mu=0.5, duration_s=0.001).seed == 2


def test_a_cell_given_by_hand_checks_its_conditions_and_friction_as_a_grid_does():
    """Cell(conditions="bogus") and Cell(mu=6) were built and only failed as error rows when
    run; they are refused when built, with the grid's messages (the table-lean's table is
    MuJoCo's contact under any conditions), and mu = 6 on the corner ground is taken."""
    with pytest.raises(UnknownNameError, match="unknown conditions 'bogus'; available: "):
        Cell("squat", "pinv", conditions="bogus")
    with pytest.raises(ConfigError, match="a cell's mu must be at most 5 on MuJoCo's contact"):
        Cell("squat", "pinv", mu=6)
    with pytest.raises(ConfigError, match="a cell's mu with table-lean must be at most 5"):
        Cell("table-lean", "pinv", mu=6, conditions="paper")
    assert Cell("squat", "pinv", mu=6, conditions="paper").mu == 6.0


def test_a_grid_takes_registered_plant_conditions_as_their_name():
    """Grid(conditions=PAPER) was built and failed in run() (its cells took names only): a
    registered PlantConditions is its name, the same cells; conditions the registry does
    not hold, which the cells' keys could not tell apart, are refused when built."""
    from dataclasses import replace

    from qpforce.sim.conditions import PAPER

    grid = Grid(("squat",), ("pinv",), conditions=PAPER)
    assert grid.conditions == "paper"
    assert grid.cells() == Grid(("squat",), ("pinv",), conditions="paper").cells()
    assert Cell("squat", "pinv", conditions=PAPER).key == Cell("squat", "pinv",
                                                               conditions="paper").key
    stiff = replace(PAPER, ground=replace(PAPER.ground, stiffness_N_per_m=1e6))
    for build in (lambda: Grid(("squat",), ("pinv",), conditions=stiff),
                  lambda: Cell("squat", "pinv", conditions=stiff)):
        with pytest.raises(ConfigError, match="conditions must be registered conditions, a "
                                              "name .* got a PlantConditions 'paper' that the "
                                              "registry does not hold"):
            build()


def test_a_cells_numbers_are_keyed_as_pythons_whatever_their_type():
    """seeds=tuple(np.arange(2)) (numpy integers, which the checks take) stopped the cell's
    key with "Object of type int64 is not JSON serializable"; mu=1 and mu=1.0 were two keys
    of one cell, so a resume ran it again."""
    grid = Grid(("squat",), ("pinv",), seeds=tuple(np.arange(2)), mus=(np.float32(0.5),),
                duration_s=np.float64(0.2))
    keys = [cell.key for cell in grid.cells()]
    assert keys == [Cell("squat", "pinv", seed=s, mu=0.5, duration_s=0.2).key for s in (0, 1)]
    assert type(grid.cells()[1].seed) is int and type(grid.cells()[0].mu) is float
    assert Cell("squat", "pinv", mu=1).key == Cell("squat", "pinv", mu=1.0).key


def test_a_grid_with_the_tsid_baseline_needs_tsid_before_any_cell_runs(tmp_path, monkeypatch,
                                                                         capsys):
    """Without tsid installed, the TSID cells would each be recorded as an error after the
    others had run: refused before the first cell, through the API and the CLI."""
    from qpforce.cli import main
    from qpforce.comparisons import tsid_baseline
    from qpforce.errors import ConfigError

    monkeypatch.setattr(tsid_baseline, "tsid_available", lambda: False)
    with pytest.raises(ConfigError, match="1 cell to run is the TSID baseline's, and tsid is "
                                          "not installed here"):
        run(Grid(("squat",), ("pinv", "tsid"), duration_s=SHORT), tmp_path / "api",
            progress=False)
    assert not list((tmp_path / "api").glob("cells/*"))
    assert main(["compare", "--scenarios", "squat", "--distributors", "pinv,tsid",
                 "--duration", "0.2", "--out", str(tmp_path / "cli"), "--no-report"]) == 2
    assert "bash scripts/install_tsid.sh" in capsys.readouterr().err
    assert not (tmp_path / "cli" / "results.csv").exists()
    run(Grid(("squat",), ("pinv",), duration_s=SHORT), tmp_path / "api", progress=False)


def test_the_report_says_when_the_runs_end_before_the_motion_starts(tmp_path):
    """A squat cut at 0.3 s never squats (its motion starts at 0.5 s): the paper table says
    so instead of describing a 10 cm squat; a run past the start describes it."""
    short = run(Grid(("squat",), ("pinv",), duration_s=0.3), tmp_path / "short", progress=False)
    md, _ = report(short)
    text = md.read_text()
    assert text.count("none within the run (it starts at 0.5 s, the run ends at 0.3 s)") == 2
    longer = run(Grid(("squat",), ("pinv",), duration_s=0.6), tmp_path / "long", progress=False)
    md, _ = report(longer)
    assert "cm p-p at" in md.read_text() and "none within the run (it" not in md.read_text()


def test_a_grid_gives_every_cell_its_settings_and_distributor_options(tmp_path):
    """``compare --set`` / ``--distributor-option``: every cell runs with them (the squat
    without its squat holds its height within a millimetre, where the nominal one moves by
    centimetres), they key the cells (a cell without them keeps its key), the table and the
    report say them, and a setting or option no scenario or distributor takes is refused
    before any cell runs."""
    from qpforce.cli import main

    assert Cell("squat", "pinv", settings={"squat_amplitude_m": 0.0}).key \
        != Cell("squat", "pinv").key
    assert Cell("squat", "pinv", settings=(("a", [1, 2]),)).settings == (("a", (1, 2)),)
    out = tmp_path / "cmp"
    assert main(["compare", "--scenarios", "squat", "--distributors", "pinv", "--duration",
                 "2", "--set", "squat_amplitude_m=0", "--distributor-option",
                 "nonnegative_region=true", "--out", str(out)]) == 0
    flat, = list(csv.DictReader((out / "results.csv").open()))
    assert json.loads(flat["settings"]) == {"squat_amplitude_m": 0.0}
    assert json.loads(flat["distributor_options"]) == {"nonnegative_region": True}
    assert float(flat["com_rms_z_m"]) < 0.001
    nominal = tmp_path / "nominal"
    assert main(["compare", "--scenarios", "squat", "--distributors", "pinv", "--duration",
                 "2", "--out", str(nominal), "--no-report"]) == 0
    row, = list(csv.DictReader((nominal / "results.csv").open()))
    assert float(row["com_rms_z_m"]) > 0.003 and row["settings"] == ""
    assert "Cells run with the scenario settings {\"squat_amplitude_m\": 0} and the " \
           "distributor options {\"nonnegative_region\": true}" in (out / "report.md").read_text()
    with pytest.raises(ConfigError, match="scenario 'squat' has no nested settings 'swc'"):
        Grid(("squat", "driven-walk"), ("pinv",), settings={"swc.placement": "capture-point"})
    with pytest.raises(InvalidOptionError, match="distributor 'pinv' has no option"):
        Grid(("squat",), ("pinv",), distributor_options={"faces": 8})
    # beside distributors that take it (the help's moment_scale_m=0.8 with the default ones)
    with pytest.raises(InvalidOptionError, match=r"distributor 'pinv' has no option\(s\) "
                                                 r"moment_scale_m; .*; the options "
                                                 r"\(moment_scale_m\) go to every one of the "
                                                 r"grid's distributors: run pinv without "
                                                 r"them, in a run of its own$"):
        Grid(("squat",), ("qp-unilateral/daqp", "pinv"),
             distributor_options={"moment_scale_m": 0.8})
    with pytest.raises(ConfigError, match="the TSID baseline is a controller without options"):
        Grid(("squat",), ("tsid",), distributor_options={"faces": 8})


def test_the_machine_names_its_processor_where_platform_does_not(monkeypatch):
    """The report's header named the CPU "?" on Linux, where platform.processor() is empty
    or the architecture; /proc/cpuinfo's model name is taken there."""
    import platform
    from pathlib import Path

    from qpforce.comparisons.runner import processor_name

    monkeypatch.setattr(platform, "processor", lambda: "Intel64 Family 6 Model 85")
    assert processor_name() == "Intel64 Family 6 Model 85"
    cpuinfo = Path("/proc/cpuinfo")
    if not cpuinfo.is_file():
        pytest.skip("no /proc/cpuinfo here")
    names = [line.split(":", 1)[1].strip() for line in cpuinfo.read_text().splitlines()
             if line.split(":", 1)[0].strip() in ("model name", "Model")]
    for empty in ("", "x86_64"):
        monkeypatch.setattr(platform, "processor", lambda e=empty: e)
        assert processor_name() == (names[0] if names else empty or "?")


@pytest.mark.parametrize("shortened", [0.1, 1.0])
def test_a_small_robustness_study_figure_shows_its_title_and_colour_bar_whole(
        tmp_path, monkeypatch, shortened):
    """One fault on one column made a figure 4.3 x 2.2 in that cut off the title (and the
    shortened runs' note under it) and the colour bar's label; every text lies inside it."""
    import matplotlib.pyplot as plt

    from qpforce.comparisons.robustness import figure

    outside = []

    def measure(fig) -> None:  # as drawn, before the figure is closed
        fig.canvas.draw()
        renderer, bounds = fig.canvas.get_renderer(), fig.bbox
        for text in (fig.axes[0].title, *(ax.yaxis.label for ax in fig.axes)):
            box = text.get_window_extent(renderer)
            if box.x0 < bounds.x0 - 1 or box.x1 > bounds.x1 + 1 or \
                    box.y0 < bounds.y0 - 1 or box.y1 > bounds.y1 + 1:
                outside.append(text.get_text())

    close = plt.close
    monkeypatch.setattr(plt, "close", lambda fig: (measure(fig), close(fig)))
    figure(_robustness_result(duration_scale=shortened), tmp_path / "robustness.png")
    assert not outside


def test_a_walk_that_ends_before_the_ground_ahead_is_marked_not_met(tmp_path):
    """A walk shortened to 1 s ends with its feet at x = 0.43 m, before the step at 0.5 m:
    every step-down level 'held' and the table said '-0.05 (all)', a result of no run that
    met the step. The cell records whether a foot reached the ground ahead, the table and the
    figure mark the chain '(not met)' and say why under it; the strip at 0.3 m is met."""
    from qpforce.comparisons.robustness import NOT_MET, format_table, run_cell

    step = run_cell("walk", "pinv", 0.1, "step-down", -0.01)
    strip = run_cell("walk", "pinv", 0.1, "friction-patch", 0.5)
    assert step["held"] and step["met"] is False
    assert strip["met"] is True
    assert "met" not in run_cell("squat", "pinv", 0.01, "slope", 2.0)  # met from the start
    chain = {"fault": "step-down", "scenario": "walk", "distributor": "pinv",
             "cells": [{"level": -0.01, **step}], "largest_held": -0.01}
    faults = {"step-down": {"key": "step_height_m", "levels": [-0.01, -0.02, -0.03, -0.05],
                            "unit": "m", "description": "the floor drops"}}
    result = _robustness_result(faults=faults, scenarios=["walk"], chains=[chain],
                                nominal=[{"scenario": "walk", "distributor": "pinv",
                                          **run_cell("walk", "pinv", 0.1)}])
    table = format_table(result)
    assert "| step-down (-0.01, -0.02, -0.03, -0.05 m) | -0.01 (not met) [" in table
    assert NOT_MET in table and NOT_MET.startswith("(not met): a level held without a foot")
    chain["cells"][0]["met"] = True
    assert "not met" not in format_table(result)
    del chain["cells"][0]["met"]  # a robustness.json written before cells recorded it
    assert "not met" not in format_table(result)


def test_a_serial_sweep_says_which_cells_fell(tmp_path, capsys):
    """A cell that ran to its end and fell was reported 'ok', as one that stood; its line
    says it fell, and why."""
    from qpforce.sim.plant import Push

    grid = Grid(("squat",), ("pinv",), duration_s=1.0,
                pushes=(None, Push.parse("0.1:3000,0,0:0.2")))
    results = run(grid, tmp_path / "sweep", progress=True)
    err = capsys.readouterr().err
    fell = [row for row in results.rows if row["fell"]]
    assert len(fell) == 1
    assert f"squat/pinv seed 0: ok, fell ({fell[0]['fall_cause']})" in err
    assert "squat/pinv seed 0: ok (" in err  # the unpushed cell stood


def test_a_robustness_study_s_progress_counts_its_fault_free_runs_too(monkeypatch, capsys):
    """One fault-free run and one chain showed as '1/2 chains' after the fault-free run."""
    from qpforce.comparisons import robustness

    def run_none(fn, items, jobs, bar):  # the runs' progress, without the runs
        bar.update(len(items))
        return [{} for _ in items]

    monkeypatch.setattr(robustness, "map_in_processes", run_none)
    study = robustness.RobustnessStudy(faults=("inertia",), scenarios=("squat",),
                                       distributors=("pinv",), duration_scale=0.1)
    robustness.run_study(study, progress=True)
    assert "2/2 fault-free runs and chains" in capsys.readouterr().err
