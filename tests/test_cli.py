"""The CLI end to end: run writes metrics.json, log.npz, figure.png; list commands; bench."""

import json

import numpy as np
import pytest

from qpforce.cli import main
from qpforce.errors import ConfigError

REQUIRED = {"scenario", "distributor", "robot", "duration_s", "fell", "com_rms_m",
            "torso_rms_rad", "zmp_rms_m", "solve_time_us", "tick_time_us", "real_time_factor",
            "solver_failures", "fallbacks"}


def test_run_writes_outputs(tmp_path, capsys):
    out = tmp_path / "squat"
    code = main(["run", "squat", "--duration", "1.5", "--out", str(out), "--energy",
                 "--push", "0.8:30,0,0:0.1", "--plant-mass-scale", "1.05"])
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics) >= REQUIRED
    assert metrics["scenario"] == "squat" and metrics["distributor"] == "pinv"
    assert metrics["duration_s"] == 1.5 and metrics["fell"] is False
    assert set(metrics["com_rms_m"]) == {"x", "y", "z"}
    assert set(metrics["tick_time_us"]) == {"median", "p99", "max"}
    assert metrics["pushes"][0]["force_N"] == [30.0, 0.0, 0.0]
    assert metrics["plant_mass_scale"] == 1.05 and metrics["distributor_options"] == {}
    log = np.load(out / "log.npz")
    assert log["com"].shape == (1500, 3) and np.all(np.isfinite(log["torques"]))
    assert (out / "figure.png").stat().st_size > 10_000
    assert (out / "energy.png").stat().st_size > 10_000
    assert "CoM RMS" in capsys.readouterr().out


def test_list_commands(capsys):
    assert main(["distributors"]) == 0
    assert "pinv" in capsys.readouterr().out
    assert main(["scenarios"]) == 0
    assert "squat" in capsys.readouterr().out


def test_bench_json(tmp_path, capsys):
    path = tmp_path / "bench.json"
    assert main(["bench", "--duration", "0.3", "--distributors", "pinv,qp-pyramid/daqp",
                 "--json", str(path)]) == 0
    result = json.loads(path.read_text())
    assert result["n_problems"] == 300
    names = [r["name"] for r in result["distributors"]]
    assert names == ["pinv", "qp-pyramid/daqp"]
    for row in result["distributors"]:
        assert {"name", "median_us", "p99_us", "max_us", "failures"} <= set(row)
        assert row["failures"] == 0 and 0 < row["median_us"] <= row["p99_us"] <= row["max_us"]
    assert result["distributors"][1]["yardstick"]["name"] == "qp-pyramid/qpsolvers:daqp"
    assert result["closed_loop"][0]["real_time_factor"] > 0
    # the loop's overheads as ratios: a tick contains the kinematics, a loop tick contains
    # the controller tick and MuJoCo's step, a distribute call contains its solver call
    ratios = result["ratios"]
    assert ratios["tick_over_kinematics"] > 1.0
    # the tick's own kinematics update is part of the tick
    assert ratios["tick_over_kinematics_in_tick"] > 1.0
    loop = result["closed_loop"][0]
    assert 0 < loop["kinematics_us"]["median"] < loop["tick_us"]["median"]
    assert ratios["loop_over_tick"] > 1.0 and ratios["loop_over_tick_plus_step"] > 0.5
    # a loop tick holds the controller tick and the MuJoCo step: its median is above both
    assert ratios["loop_median_over_tick"] > 1.0
    # the driven walk: SWC's work on top of the balance tick, walking, not fallen
    assert result["walk_loop"]["steps"] >= 1 and not result["walk_loop"]["fell"]
    # two ticks timed in two runs: their ratio is the bench's to show (typically 1.5-1.8), not
    # a unit test's to bound (a loaded machine turned it below 1 once)
    assert 0.0 < ratios["walk"]["tick_over_squat_tick"] < float("inf")
    assert ratios["walk"]["loop_median_over_tick"] > 1.0
    assert ratios["mujoco_step_us"] > 0.0
    assert set(ratios["distributors"]) == {"pinv", "qp-pyramid/daqp"}
    assert all(e["in_loop_over_bench"] > 0 for e in ratios["distributors"].values())
    assert ratios["distributors"]["qp-pyramid/daqp"]["call_over_solver"] > 1.0
    out = capsys.readouterr().out
    assert "median" in out and "tick / kinematics" in out


def test_bench_says_when_it_has_no_tsid_ratio():
    """Without TSID the bench's TSID / qpforce tick ratios (README, docs/performance.md) were
    left out without a word; the table says they were not measured, and why."""
    from qpforce.comparisons.bench import format_table

    ratios = {"tick_over_kinematics": 2.9, "tick_over_kinematics_in_tick": 2.1,
              "loop_over_tick": 1.7, "mujoco_step_us": 20.0, "loop_over_tick_plus_step": 1.5,
              "distributors": {}}
    result = {"n_problems": 1, "problems": "squat", "distributors": [], "closed_loop": [],
              "ratios": ratios}
    assert "  TSID tick / qpforce tick: not measured, TSID is not installed (bash " \
           "scripts/install_tsid.sh)" in format_table(result)
    ratios["tsid_over_qpforce"] = {"squat": 2.5, "reach": 2.6}
    table = format_table(result)
    assert "TSID tick / qpforce tick, squat: 2.50" in table and "not measured" not in table


def test_bench_refuses_a_duration_shorter_than_a_tick(capsys):
    """0.1 ms of squat or of random problems is no problem at all (one per 1 ms tick): the
    bench printed nan medians; now it says what duration it needs."""
    for problems in ("random", "squat"):
        assert main(["bench", "--problems", problems, "--duration", "0.0001",
                     "--distributors", "pinv", "--no-loop"]) == 2
        assert "at least one control tick (0.001 s" in capsys.readouterr().err


def test_bench_refuses_problems_beyond_the_machines_memory(capsys):
    """A duration whose problems cannot fit in memory is refused before anything is built,
    with the bench's own hint: random problems used to be drawn until the machine ran out
    of memory, and recorded ones pointed to ``qpforce run --stream-log``."""
    for problems in ("random", "squat"):
        assert main(["bench", "--problems", problems, "--duration", "1e9",
                     "--distributors", "pinv", "--no-loop"]) == 2
        err = capsys.readouterr().err
        assert "GiB of contact problems" in err and "give a shorter --duration" in err
        assert "stream-log" not in err


def test_bench_rounds_take_the_median_of_each_ratio():
    from qpforce.comparisons.bench import _median_ratios, run_bench
    from qpforce.errors import ConfigError

    rounds = [{"a": 1.0, "d": {"x": {"r": 3.0}}}, {"a": 5.0, "d": {"x": {"r": 1.0}}},
              {"a": 2.0, "d": {"x": {"r": 2.0}}}]
    assert _median_ratios(rounds) == {"a": 2.0, "d": {"x": {"r": 2.0}}}
    with pytest.raises(ConfigError, match="rounds"):
        run_bench(["pinv"], rounds=0)


def test_bisection_brackets_the_threshold(monkeypatch):
    """largest_push on a known threshold (a stand-in for the closed loop): the answer is
    survived, the answer plus the resolution is not, and the cap is returned when survived."""
    from qpforce.comparisons import push_study
    from qpforce.comparisons.push_study import PushStudy, largest_push

    threshold = {0.0: 237.0, np.pi: 118.0}
    calls = []

    def survives(study, distributor, force, push_time_s=None):
        calls.append(float(np.linalg.norm(force)))
        angle = 0.0 if force[0] >= 0 else np.pi
        return np.linalg.norm(force) <= threshold[angle]

    monkeypatch.setattr(push_study, "survives", survives)
    study = PushStudy("squat", ("pinv",), max_force_N=400.0, resolution_N=25.0)
    for angle, limit in threshold.items():
        found = largest_push(study, "pinv", angle)
        assert found <= limit < found + 25.0
    assert largest_push(PushStudy("squat", ("pinv",), max_force_N=100.0), "pinv", 0.0) == 100.0
    assert calls[0] == 400.0  # the cap is tried first
    monkeypatch.setattr(push_study, "survives", lambda *args, **kwargs: False)
    with pytest.warns(UserWarning, match="fails the 'upright' criterion without a push"):
        assert largest_push(study, "pinv", 0.0) == 0.0


@pytest.mark.slow  # the closed loop of the bisection; its logic: the test above
def test_push_study_bisects(tmp_path):
    from qpforce.comparisons.push_study import PushStudy, largest_push, run_push_study

    study = PushStudy("squat", ("pinv",), n_directions=2, max_force_N=400.0, push_time_s=1.0,
                      settle_s=1.5, resolution_N=50.0, gains="stiff")
    result = run_push_study(study, tmp_path, progress=False)
    forward, backward = result["largest_push_N"]["pinv"]
    assert 0 < backward < forward <= 400.0  # the heel is closer to the ankle than the toe
    assert (tmp_path / "push_study.png").stat().st_size > 5000
    # the bisection brackets the threshold: a bit more than the answer falls
    from qpforce.comparisons.push_study import survives

    assert survives(study, "pinv", np.array([-backward, 0.0]))
    assert not survives(study, "pinv", np.array([-(backward + 50.0), 0.0]))
    assert largest_push(study, "pinv", np.pi) == backward


def test_push_study_survival_grid(tmp_path, capsys):
    """The grid mode runs every (direction, force, push time) once, in two processes here:
    a 50 N push is survived at every phase, a 2000 N one at none (the squat's bisection above
    brackets its thresholds between those)."""
    from qpforce.comparisons.push_study import PushStudy, format_table, run_push_study

    study = PushStudy("squat", ("pinv",), n_directions=2, push_duration_s=0.1, settle_s=1.0,
                      gains="stiff", forces_N=(50.0, 2000.0), push_times_s=(1.0, 1.05),
                      jobs=2)
    result = run_push_study(study, tmp_path, progress=False)
    assert result["survival_fraction"]["pinv"] == [[1.0, 0.0], [1.0, 0.0]]
    # [direction][force][push time]
    assert result["survived"]["pinv"] == [[[True, True], [False, False]]] * 2
    # the standing survivors' feet do not move: never crossed, so survived uncrossed
    assert [d[0] for d in result["leg_crossing_m"]["pinv"]] == [[0.0, 0.0]] * 2
    assert "largest_push_N" not in result
    saved = json.loads((tmp_path / "push_study.json").read_text())
    assert saved["survival_fraction"] == result["survival_fraction"]
    assert saved["study"]["push_times_s"] == [1.0, 1.05]
    assert (tmp_path / "push_study.png").stat().st_size > 5000
    table = format_table(result)
    assert "2000N" in table and "0.50 of 8 runs" in table
    assert "0.50 survived with the feet never crossed" in table
    # each run's fall signs: 2000 N for 0.1 s (2.7 m/s on 75 kg) throws the robot off its
    # feet, motors at their limits first; the 50 N survivors show no sign at all
    signs = result["fall_signs"]["pinv"]
    assert all(signs[d][0][t]["first"] is None for d in range(2) for t in range(2))
    summary = result["fall_signs_summary"]["pinv"]
    assert summary["fell"]["runs"] == 4 and summary["survived"]["runs"] == 4
    for sign in ("torque_saturation", "flight"):
        assert summary["fell"]["signs"][sign]["runs"] == 4
        assert 0.0 < summary["fell"]["signs"][sign]["median_onset_s"] < 0.2
    assert summary["fell"]["signs"]["torque_saturation"]["first"] == 4
    assert "the signs of a fall" in table and "fell (4)" in table
    assert saved["fall_signs"] == result["fall_signs"]


def test_push_study_runs_on_the_ground_friction_it_is_given(monkeypatch, tmp_path):
    """``mu`` (``--mu``) is the friction of the plant's floor and of the controller, as in
    ``qpforce run``: the same 400 N push slides the feet 5 cm on mu = 0.15 and about 1 mm
    on the model's mu = 1; above what MuJoCo's contact takes it is refused at once."""
    from qpforce.analysis.metrics import foot_slip
    from qpforce.comparisons import push_study
    from qpforce.comparisons.push_study import PushStudy

    slip = {}
    for mu in (None, 0.15):
        study = PushStudy("squat", ("pinv",), settle_s=0.6, gains="stiff", mu=mu)
        log, _, _ = push_study._pushed_run(study, "pinv", np.array([400.0, 0.0]), 1.0)
        assert log.plant_mu == log.controller_config["mu"] == (1.0 if mu is None else mu)
        slip[mu] = foot_slip(log["foot_position"], log["foot_contact"])
    assert slip[0.15] > 0.03 and slip[None] < 0.005
    for bad in (0.0, -1.0, float("nan"), "0.5"):
        with pytest.raises(ConfigError, match="mu must be a finite number > 0"):
            PushStudy(mu=bad)
    with pytest.raises(ConfigError, match="mu must be at most 5 on MuJoCo's contact"):
        PushStudy(mu=6.0)
    with pytest.raises(ConfigError, match="mu must be at least 0.001 on MuJoCo's contact"):
        PushStudy(mu=1e-4)
    PushStudy(mu=6.0, conditions="paper")  # the corner springs take any
    with pytest.raises(ConfigError, match="the scene's furniture stands on MuJoCo's contact"):
        PushStudy(scenario="table-lean", robot="model2", conditions="paper", mu=6.0)
    # the table says the friction when it is not the model's
    table = push_study.format_table({"directions_deg": [0.0], "largest_push_N": {"pinv": [1.0]},
                                     "study": {"mu": 0.4}})
    assert "mu = 0.4)" in table
    seen = {}
    monkeypatch.setattr(push_study, "run_push_study",
                        lambda study, out: seen.setdefault("study", study) and {})
    monkeypatch.setattr(push_study, "format_table", lambda result: "")
    main(["push-study", "--scenario", "squat", "--mu", "0.4", "--out", str(tmp_path)])
    assert seen["study"].mu == 0.4


def test_push_study_survival_criterion_judges_the_crossing(tmp_path, monkeypatch):
    """``uncrossed`` counts a run survived only if the feet never crossed: with runs faked
    to stand (upright) and to cross by 0.2 m at 90 deg only, the upright grid is all 1 and the
    uncrossed one 0 at 90 deg; the table says which criterion it shows, and the CLI takes
    it by name (an unknown one lists the criteria)."""
    from qpforce.comparisons import push_study
    from qpforce.comparisons.push_study import PushStudy, format_table, judge, run_push_study
    from qpforce.errors import UnknownNameError

    def grid_run(study, distributor, force, push_time_s=None):
        return push_study.GridRun(True, 0.2 if force[1] > 1.0 else 0.0)

    monkeypatch.setattr(push_study, "grid_run", grid_run)
    grids = {}
    for criterion in ("upright", "uncrossed"):
        study = PushStudy("squat", ("pinv",), n_directions=4, forces_N=(100.0,),
                          push_times_s=(1.0, 1.1), criterion=criterion)
        grids[criterion] = run_push_study(study, tmp_path / criterion, progress=False)
    assert grids["upright"]["survival_fraction"]["pinv"] == [[1.0]] * 4
    assert grids["uncrossed"]["survival_fraction"]["pinv"] == [[1.0], [0.0], [1.0], [1.0]]
    assert "survived with the feet never crossed)" in format_table(grids["uncrossed"])
    assert "0.75 survived with the feet never crossed" in format_table(grids["upright"])
    assert grids["uncrossed"]["upright"]["pinv"] == [[[True, True]]] * 4  # kept apart
    assert judge("uncrossed", True, None) and not judge("uncrossed", False, 0.0)
    with pytest.raises(UnknownNameError, match="upright, uncrossed"):
        judge("uncrosed", True, 0.0)
    with pytest.raises(UnknownNameError, match="upright, uncrossed"):
        PushStudy("squat", criterion="no-fall")
    with pytest.raises(SystemExit):  # argparse's choices: "invalid choice ... upright"
        main(["push-study", "--criterion", "no-fall", "--out", str(tmp_path)])


def test_push_study_warns_of_the_scenarios_own_pushes(tmp_path, monkeypatch):
    """A study on the speed walk as it comes would give every run Fig. 12's -1500 N at 4 s
    besides its own push: the study says so and how to remove them; with ``pushes=None``
    (and for the driven walk's starting push, long before) it is silent."""
    import warnings

    from qpforce.comparisons import push_study
    from qpforce.comparisons.push_study import PushStudy, run_push_study

    monkeypatch.setattr(push_study, "grid_run",
                        lambda *args, **kwargs: push_study.GridRun(True, 0.0))
    study = PushStudy("speed-walk", ("pinv",), n_directions=1, forces_N=(100.0,),
                      push_times_s=(4.1,))
    assert [(p.start_s, p.force_N[0]) for p in study.own_pushes_in_runs()] == [(4.0, -1500.0)]
    with pytest.warns(UserWarning, match=r"own pushes .*4 s, -1500 / 0 N.*pushes=none"):
        run_push_study(study, tmp_path / "a", progress=False)
    for scenario in ("speed-walk", "driven-walk"):
        quiet = PushStudy(scenario, ("pinv",), n_directions=1, forces_N=(100.0,),
                          push_times_s=(4.1,), settings=(("pushes", None),))
        assert quiet.own_pushes_in_runs() == []
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            run_push_study(quiet, tmp_path / scenario, progress=False)
    # pushed 0.8 s after the driven walk's starting push, which pushes=none keeps: not one
    # of its own pushes (that advice would not remove it), but a gait still forming
    early = PushStudy("driven-walk", ("pinv",), n_directions=1, forces_N=(100.0,),
                      push_times_s=(1.0,), settle_s=0.5, settings=(("pushes", None),))
    assert early.own_pushes_in_runs() == []
    assert [(p.start_s, p.force_N[0]) for p in early.starting_pushes_before()] == [(0.2, 375.0)]
    with pytest.warns(UserWarning, match=r"starting push \(0.2 s, 375 N, which pushes=none "
                                         r"keeps\).*push later"):
        run_push_study(early, tmp_path / "early", progress=False)


def test_push_study_runs_on_the_scenarios_robot_or_the_one_named(tmp_path, capsys):
    """table-lean needs hands: the study takes the scenario's own robot (Model II) and its
    gains unless told, ``--robot`` names another, and an unknown name is a usage error that
    lists the robots."""
    from qpforce import robots

    out = str(tmp_path / "lean")
    grid = ["push-study", "--scenario", "table-lean", "--forces", "300", "--directions", "1",
            "--push-times", "2.0", "--settle", "0.5", "--distributors", "pinv", "--jobs", "1"]
    assert main([*grid, "--out", out]) == 0
    study = json.loads((tmp_path / "lean" / "push_study.json").read_text())["study"]
    assert study["robot"] == "model2" and study["gains"] == robots.get_spec("model2").gain_preset
    assert study["forces_N"] == [300.0]
    capsys.readouterr()
    assert main([*grid, "--robot", "nosuch", "--out", str(tmp_path / "x")]) == 2
    assert "model2" in capsys.readouterr().err


def test_push_study_grid_errors(tmp_path, capsys):
    from qpforce.comparisons.push_study import PushStudy
    from qpforce.errors import ConfigError

    for kwargs, match in [({"forces_N": (1000.0, -5.0)}, "forces_N"),
                          ({"forces_N": (float("nan"),)}, "forces_N"),
                          ({"push_times_s": (5.0,)}, "give forces_N"),
                          ({"forces_N": (100.0,), "push_times_s": (-1.0,)}, "push_times_s"),
                          ({"jobs": 0}, "jobs"), ({"n_directions": 0}, "n_directions"),
                          ({"settle_s": 0.0}, "settle_s")]:
        with pytest.raises(ConfigError, match=match):
            PushStudy("squat", **kwargs)
    out = str(tmp_path)
    assert main(["push-study", "--forces", "1000,abc", "--out", out]) == 2
    assert "--forces takes comma-separated numbers" in capsys.readouterr().err
    assert main(["push-study", "--push-times", "5.0", "--out", out]) == 2
    assert "give forces_N" in capsys.readouterr().err


@pytest.mark.parametrize("args, message", [
    (["push-study", "--distributors", "", "--forces", "100"], "--distributors needs at least"),
    (["push-study", "--forces", "100,100"], "--forces gives 100.0 more than once"),
    (["push-study", "--forces", "100", "--push-times", "3,3"], "--push-times gives 3.0"),
    (["push-study", "--forces", "100", "--max-force", "50"], "--max-force set the bisection"),
    (["push-study", "--forces", "100", "--resolution", "5"], "--resolution set the bisection"),
    (["push-study", "--forces", ""], "--forces takes comma-separated numbers"),
    (["robustness", "--faults", ""], "--faults needs at least one name"),
    (["robustness", "--scenarios", " , "], "--scenarios needs at least one name"),
    (["robustness", "--distributors", "pinv,pinv"], "--distributors gives pinv"),
    (["compare", "--mu", ""], "--mu needs at least one"),
    (["compare", "--mu", "0.5,0.5"], "--mu gives 0.5 more than once"),
    # the model's friction named as the user gives it (it said "None")
    (["compare", "--mu", "model,model"], "--mu gives model more than once; give each once"),
    (["compare", "--mu", "0.5,,model"], "--mu gives model more than once (an empty entry "
                                        "is the model's friction as well)"),
    (["push-study", "--forces", "100", "--push-times", ""],
     "--push-times takes comma-separated numbers, e.g. --push-times 5.0,5.1"),
    (["compare", "--mu", "model,1.0", "--scenarios", "squat"],
     "the grid's mus gives 1.0 more than once ('model' is model1's friction, 1)"),
    (["compare", "--mu", "1,model", "--scenarios", "table-lean"],
     "the grid's mus gives 1.0 more than once ('model' is model2's friction, 1)"),
    (["compare", "--scenarios", "squat,squat"], "--scenarios gives squat"),
    (["compare", "--seeds", "0"], "--seeds is how many seeds to run (0..N-1, seed 0 the "
                                  "nominal run): give N >= 1, got 0"),
    (["compare", "--seeds", "-2"], "give N >= 1, got -2"),
    (["bench", "--distributors", ""], "--distributors needs at least one name"),
    (["bench", "--distributors", "pinv,pinv"], "--distributors gives pinv"),
])
def test_empty_and_repeated_lists_are_refused_before_any_run(tmp_path, capsys, args,
                                                              message):
    from qpforce.cli import main

    out = [] if args[0] == "bench" else ["--out", str(tmp_path / "out")]
    assert main(args + out) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_unknown_conditions_are_refused(tmp_path, capsys):
    from qpforce.comparisons.push_study import PushStudy
    from qpforce.errors import UnknownNameError

    with pytest.raises(UnknownNameError, match="available: ideal-motors, no-joint-limits, paper, "
                                               "realistic, unlimited"):
        PushStudy("squat", conditions="moon")
    for command in (["push-study"], ["compare"]):
        with pytest.raises(SystemExit):
            main([*command, "--conditions", "moon", "--out", str(tmp_path)])
    assert "invalid choice: 'moon'" in capsys.readouterr().err


def test_help_shows_the_defaults(capsys, monkeypatch):
    """Every subcommand's --help states the defaults a user would otherwise have to guess:
    the scenarios' durations, the output folders, the distributor."""
    import pytest

    from qpforce.cli import main
    from qpforce.scenarios import available, make_scenario

    monkeypatch.setenv("COLUMNS", "400")  # no line wrapping inside the names
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for name in available():
        assert f"{name} {make_scenario(name).config.duration_s:g} s" in text, name
    assert "(default: runs/latest)" in text and "(default: pinv)" in text
    for command, folder in (("compare", "runs/compare"), ("push-study", "runs/push-study")):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        assert f"(default: {folder})" in " ".join(capsys.readouterr().out.split()), command


def test_push_study_passes_distributor_options(tmp_path, capsys):
    """--distributor-option reaches every distributor of the study (checked by an option the
    distributor rejects) and is recorded in push_study.json."""
    import pytest

    from qpforce.cli import main
    from qpforce.comparisons.push_study import PushStudy, run_push_study
    from qpforce.errors import InvalidOptionError

    with pytest.raises(InvalidOptionError, match="faces"):  # refused when the study is built
        PushStudy("squat", ("qp-unilateral/daqp",), distributor_options=(("faces", 2),))
    assert main(["push-study", "--distributors", "pinv", "--distributor-option",
                 "moment_scale_m=1", "--out", str(tmp_path)]) == 2
    assert "moment_scale_m" in capsys.readouterr().err
    study = PushStudy("squat", ("qp-unilateral/daqp",), n_directions=1, settle_s=0.3,
                      push_time_s=0.2, forces_N=(50.0,),
                      distributor_options=(("moment_scale_m", 0.8),))
    result = run_push_study(study, tmp_path, progress=False)
    assert result["survival_fraction"]["qp-unilateral/daqp"] == [[1.0]]
    saved = json.loads((tmp_path / "push_study.json").read_text())
    assert saved["study"]["distributor_options"] == [["moment_scale_m", 0.8]]


def test_run_with_faults_and_a_varied_plant_records_them(tmp_path, capsys):
    """--fault and --plant reach the run and metrics.json; the controller is told the
    injected latency unless --controller-latency-s says otherwise."""
    out = tmp_path / "faulty"
    code = main(["run", "squat", "--duration", "1.0", "--out", str(out), "--quiet",
                 "--fault", "latency_ticks=3", "--fault", "joint_position_noise_rad=0.001",
                 "--plant", "slope_deg=3", "--plant", "com_offset_m=[0.01,0,0]"])
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["faults"]["latency_ticks"] == 3
    assert metrics["faults"]["joint_position_noise_rad"] == 0.001
    assert metrics["plant_variation"]["slope_deg"] == 3.0
    assert metrics["plant_variation"]["com_offset_m"] == [0.01, 0.0, 0.0]
    assert metrics["controller_config"]["latency_s"] == pytest.approx(0.003)
    assert not metrics["fell"]
    code = main(["run", "squat", "--duration", "0.2", "--out", str(out), "--quiet",
                 "--fault", "latency_ticks=3", "--controller-latency-s", "0"])
    assert json.loads((out / "metrics.json").read_text())["controller_config"]["latency_s"] == 0


@pytest.mark.parametrize("args, message", [
    (["--fault", "latency=3"], "unknown fault 'latency'; faults: latency_ticks"),
    (["--fault", "latency_ticks"], "expected KEY=VALUE, e.g. latency_ticks=5"),
    # an empty KEY: "unknown fault ''", and "distributor 'pinv' has no option(s) ;"
    (["--fault", " =3"], "bad --fault ' =3': no KEY before the '='; expected KEY=VALUE, e.g. "
                         "latency_ticks=5"),
    (["--distributor-option", "=1"], "bad --distributor-option '=1': no KEY before the '='"),
    (["--set", "=0"], "bad --set '=0': no KEY before the '='; expected KEY=VALUE, e.g. "
                      "squat_amplitude_m=0"),
    (["--fault", "torque_noise_Nm=-1"], "torque_noise_Nm must be a finite number >= 0"),
    (["--plant", "slope=5"], "unknown plant variation 'slope'"),
    (["--plant", "slope_deg=90"], "slope_deg must be within"),
    (["--fault", "seed=3"], "seed=3 seeds the noises and the contact-flag faults, and none is "
                            "given: alone it changes nothing"),
    (["--fault", "seed=3", "--fault", "latency_ticks=2"], "alone it changes nothing"),
    (["--controller-latency-s", "-1"], "--controller-latency-s must be a finite number >= 0"),
    (["--controller-latency-s", "nan"], "--controller-latency-s must be a finite number >= 0"),
    (["--controller-latency-s", "10"], "latency_s = 10 s must be shorter than the run (0.1 s)"),
    (["--fault", "latency_ticks=100"], "latency_s = 0.1 s must be shorter than the run"),
])
def test_bad_faults_and_variations_are_clear_errors(tmp_path, capsys, args, message):
    code = main(["run", "squat", "--duration", "0.1", "--out", str(tmp_path), "--quiet", *args])
    assert code == 2
    assert message in capsys.readouterr().err


def test_robustness_sweeps_levels_until_the_first_fall(tmp_path, capsys):
    """A two-chain sweep: the levels run mildest first, a chain stops at its first fall, the
    table and the figure are written."""
    code = main(["robustness", "--faults", "latency", "--scenarios", "squat", "--distributors",
                 "pinv", "--duration-scale", "0.25", "--jobs", "1", "--quiet",
                 "--out", str(tmp_path)])
    assert code == 0
    result = json.loads((tmp_path / "robustness.json").read_text())
    (chain,) = result["chains"]
    levels = [c["level"] for c in chain["cells"]]
    assert levels == [2, 5, 8, 12][:len(levels)]
    assert all(c["held"] for c in chain["cells"][:-1])
    if not chain["cells"][-1]["held"]:
        assert chain["largest_held"] == (levels[-2] if len(levels) > 1 else None)
    assert (tmp_path / "robustness.png").stat().st_size > 5_000
    assert "latency (2, 5, 8, 12 ms)" in capsys.readouterr().out
    assert main(["robustness", "--faults", "wind", "--out", str(tmp_path)]) == 2


def test_compare_counts_the_model_friction_apart_where_it_runs_unbounded():
    """Under the paper's conditions 'model' is the corner ground without a friction bound:
    another cell than any number's."""
    from qpforce.comparisons.grid import refuse_model_mu_repeats

    refuse_model_mu_repeats("mus", (None, 1.0), {"model1"}, "paper")
    refuse_model_mu_repeats("mus", (None, 0.5), {"model1", "model2"}, "realistic")


@pytest.mark.parametrize("option", [["--faults", "latency"], ["--scenarios", "squat"],
                                    ["--distributors", "pinv"], ["--set", "pushes=none"],
                                    ["--duration-scale", "0.5"], ["--jobs", "2"]])
def test_robustness_merge_refuses_the_options_of_a_sweep(tmp_path, capsys, option):
    """--merge runs nothing: a sweep's option beside it would be ignored."""
    assert main(["robustness", "--merge", str(tmp_path / "a.json"), *option,
                 "--out", str(tmp_path / "merged")]) == 2
    assert f"--merge only merges the studies' robustness.json, it runs nothing: {option[0]} " \
           f"would be ignored" in capsys.readouterr().err
    assert not (tmp_path / "merged").exists()


def test_robustness_merge_names_the_file_it_cannot_table(tmp_path, capsys):
    """A fault of another version, or a chain without its scenario: a clear error naming the
    file, not a KeyError from the table."""
    chain = {"fault": "wind", "scenario": "squat", "distributor": "pinv", "cells": [],
             "largest_held": None}
    study = {"faults": {"wind": {"levels": [1], "unit": "m/s"}}, "scenarios": ["squat"],
             "distributors": ["pinv"], "nominal": [], "chains": [chain], "duration_scale": 1.0}
    path = tmp_path / "robustness.json"
    path.write_text(json.dumps(study))
    assert main(["robustness", "--merge", str(path), "--out", str(tmp_path / "merged")]) == 2
    assert f"{str(path)!r} to merge is not a robustness.json (written by 'qpforce " \
           f"robustness'): its fault 'wind' is unknown" in capsys.readouterr().err
    del chain["scenario"]
    path.write_text(json.dumps({**study, "faults": {}}))
    assert main(["robustness", "--merge", str(path), "--out", str(tmp_path / "merged")]) == 2
    assert "its chain 1 lacks scenario" in capsys.readouterr().err
    assert not (tmp_path / "merged").exists()


def test_robustness_refuses_faults_that_apply_to_none_of_its_scenarios(tmp_path, capsys):
    assert main(["robustness", "--faults", "step-up", "--scenarios", "squat",
                 "--out", str(tmp_path / "out")]) == 2
    assert "no fault of the study applies to its scenarios (squat): step-up applies to walk " \
           "only" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_robustness_merges_studies(tmp_path, capsys):
    """Two one-distributor studies as one table: the union of their columns."""
    for name in ("pinv", "qp-unilateral/daqp"):
        assert main(["robustness", "--faults", "inertia", "--scenarios", "squat",
                     "--distributors", name, "--duration-scale", "0.1", "--jobs", "1",
                     "--quiet", "--out", str(tmp_path / name.replace("/", "_"))]) == 0
    capsys.readouterr()
    assert main(["robustness", "--merge", str(tmp_path / "pinv" / "robustness.json"),
                 str(tmp_path / "qp-unilateral_daqp" / "robustness.json"),
                 "--out", str(tmp_path / "merged")]) == 0
    merged = json.loads((tmp_path / "merged" / "robustness.json").read_text())
    assert merged["distributors"] == ["pinv", "qp-unilateral/daqp"]
    assert len(merged["chains"]) == 2
    assert "squat, pinv | squat, qp-unilateral/daqp" in capsys.readouterr().out


def test_robustness_settings_reach_every_run_and_are_checked(tmp_path, capsys):
    """``--set`` overrides every swept scenario's settings (recorded in the JSON and the
    table), in the fault-free runs and in the chains: a squat without its squat and torso
    motions tracks its still reference far more closely than the squat; a bad setting is a
    clear error; studies of different settings do not merge."""
    runs = {}
    still_settings = ["--set", "squat_amplitude_m=0", "--set", "torso_pitch_amplitude_rad=0"]
    for tag, extra in (("still", still_settings), ("squat", [])):
        assert main(["robustness", "--faults", "inertia", "--scenarios", "squat",
                     "--distributors", "pinv", "--duration-scale", "0.2", "--jobs", "1",
                     "--quiet", "--out", str(tmp_path / tag), *extra]) == 0
        runs[tag] = json.loads((tmp_path / tag / "robustness.json").read_text())
    assert runs["still"]["settings"] == {"squat_amplitude_m": 0, "torso_pitch_amplitude_rad": 0}
    (still,), (squat,) = runs["still"]["nominal"], runs["squat"]["nominal"]
    assert still["com_rms_m"] < 0.2 * squat["com_rms_m"]
    (still_chain,), (squat_chain,) = runs["still"]["chains"], runs["squat"]["chains"]
    assert still_chain["cells"][0]["com_rms_m"] < 0.2 * squat_chain["cells"][0]["com_rms_m"]
    assert "settings: squat_amplitude_m=0, torso_pitch_amplitude_rad=0" in capsys.readouterr().out
    assert main(["robustness", "--scenarios", "walk", "--set", "swc.torso=upright",
                 "--out", str(tmp_path / "bad")]) == 2
    assert "unknown torso reference 'upright'" in capsys.readouterr().err
    assert main(["robustness", "--merge", str(tmp_path / "still" / "robustness.json"),
                 str(tmp_path / "squat" / "robustness.json"),
                 "--out", str(tmp_path / "merged")]) == 2
    assert "different scenario settings" in capsys.readouterr().err


def test_push_study_runs_on_the_plant_given(tmp_path, monkeypatch, capsys):
    """``--plant`` and ``--plant-mass-scale`` reach every run and the JSON: a squat that holds
    a 50 N push on its own plant falls on one four times as heavy (its gravity compensation a
    quarter of the weight); the variation is handed to
    the simulation as given; a bad plant setting is a clear error."""
    from qpforce.comparisons import push_study
    from qpforce.comparisons.push_study import PushStudy, survives

    kwargs = {"n_directions": 1, "push_duration_s": 0.1, "settle_s": 1.0, "gains": "stiff",
              "forces_N": (50.0,), "push_times_s": (1.0,)}
    push = np.array([50.0, 0.0])
    assert survives(PushStudy("squat", ("pinv",), **kwargs), "pinv", push, 1.0)
    assert not survives(PushStudy("squat", ("pinv",), plant_mass_scale=4.0, **kwargs), "pinv",
                        push, 1.0)
    seen = []
    real = push_study.simulate

    def spy(*args, **kw):
        seen.append((kw.get("variation"), kw.get("plant_mass_scale")))
        return real(*args, **kw)

    monkeypatch.setattr(push_study, "simulate", spy)
    assert main(["push-study", "--scenario", "squat", "--directions", "1", "--forces", "50",
                 "--push-times", "1.0", "--settle", "0.5", "--jobs", "1", "--plant",
                 "slope_deg=5", "--plant-mass-scale", "1.1", "--out", str(tmp_path)]) == 0
    assert seen and all((v.slope_deg, m) == (5, 1.1) for v, m in seen)
    saved = json.loads((tmp_path / "push_study.json").read_text())
    assert saved["study"]["plant"] == [["slope_deg", 5]]
    assert saved["study"]["plant_mass_scale"] == 1.1
    capsys.readouterr()
    assert main(["push-study", "--plant", "slope_deg=45", "--out", str(tmp_path)]) == 2
    assert "slope_deg must be within" in capsys.readouterr().err


def test_compare_exits_nonzero_when_cells_fail(tmp_path, capsys, monkeypatch):
    """A grid whose cells raised as they ran is not a success for a script or CI: exit 1, the
    count on stderr, the errors in the table. What the CLI can know before the first cell
    (the TSID baseline on the paper's plant or on a walk) it refuses at once."""
    from qpforce.comparisons import runner
    from qpforce.errors import SolverError

    def fails(*args, **kwargs):
        raise SolverError("a cell that fails as it runs")

    monkeypatch.setattr(runner, "simulate_cell", fails)
    out = tmp_path / "grid"
    assert main(["compare", "--scenarios", "squat", "--distributors", "pinv", "--duration",
                 "0.2", "--out", str(out), "--no-report"]) == 1
    assert "1 of 1 cells failed" in capsys.readouterr().err
    assert "SolverError" in (out / "results.csv").read_text()
    for args, message in ((["--scenarios", "squat", "--conditions", "paper"],
                           "runs on the realistic plant only"),
                          (["--scenarios", "driven-walk"], "has no walking controller")):
        assert main(["compare", *args, "--distributors", "tsid", "--duration", "0.2",
                     "--out", str(tmp_path / "refused"), "--no-report"]) == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / "refused" / "results.csv").exists()


@pytest.mark.parametrize("flags, message", [
    (["--gcomp-only", "--feedforward"], "--gcomp-only is gravity compensation"),
    (["--gcomp-only", "--com-integral-gain", "0,0,5000"], "--com-integral-gain would add"),
    (["--gcomp-only", "--set", "com_feedforward=true"], "com_feedforward=true would add"),
    (["--feedforward", "--set", "com_feedforward=false"], "ask opposite things")])
def test_run_refuses_flags_that_ask_opposite_things_of_the_gaf(tmp_path, capsys, flags,
                                                                message):
    assert main(["run", "squat", "--duration", "0.01", "--out", str(tmp_path), *flags]) != 0
    assert message in capsys.readouterr().err
    assert not (tmp_path / "metrics.json").exists()


@pytest.mark.parametrize("scenario", ["driven-walk", "reach"])
def test_feedforward_on_a_scenario_without_the_setting_names_the_flag(tmp_path, capsys,
                                                                      scenario):
    """--feedforward on a walk was refused as "scenario 'driven-walk' has no setting
    'com_feedforward'", a setting the command line did not give."""
    assert main(["run", scenario, "--feedforward", "--duration", "0.01", "--out",
                 str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert f"--feedforward sets a scenario's com_feedforward (m c''_ref added to the GAF), " \
           f"which {scenario} does not have; scenarios that do: squat, table-lean" in err
    assert not (tmp_path / "metrics.json").exists()


def test_a_duration_given_twice_as_an_option_and_a_setting_is_refused(tmp_path, capsys):
    """--duration 0.01 --set duration_s=5 ran 0.01 s, the setting ignored; the same length
    both ways goes."""
    args = ["run", "squat", "--quiet", "--out", str(tmp_path)]
    assert main([*args, "--duration", "0.01", "--set", "duration_s=5"]) == 2
    assert "--duration 0.01 and --set duration_s=5 both give the run's length" in \
        capsys.readouterr().err
    assert not (tmp_path / "metrics.json").exists()
    assert main([*args, "--duration", "0.01", "--set", "duration_s=0.01"]) == 0


def test_gcomp_only_refuses_the_capture_brake_and_takes_it_off(tmp_path, capsys):
    """The capture-point placement's brake is a CoM force term, which --gcomp-only excludes;
    with the brake off the same run goes."""
    args = ["run", "driven-walk", "--gcomp-only", "--duration", "0.01", "--quiet", "--set",
            "swc.placement=capture-point"]
    assert main([*args, "--out", str(tmp_path / "brake")]) != 0
    assert "capture brake would add a CoM force term" in capsys.readouterr().err
    assert main([*args, "--set", 'swc.placement_options={"brake_gain": 0}',
                 "--out", str(tmp_path / "off")]) == 0


def test_a_setting_given_twice_with_two_values_is_refused(tmp_path, capsys):
    for flag, first, second in (("--distributor-option", "faces=8", "faces=16"),
                                ("--set", "squat_amplitude_m=0.01", "squat_amplitude_m=0.02")):
        args = ["run", "squat", "--distributor", "qp-pyramid/daqp", "--duration", "0.01",
                "--out", str(tmp_path), flag, first, flag, second]
        assert main(args) != 0
        assert "is given twice" in capsys.readouterr().err
    assert main(["run", "squat", "--duration", "0.01", "--quiet", "--out", str(tmp_path),
                 "--set", "squat_amplitude_m=0.01", "--set", "squat_amplitude_m=0.01"]) == 0


@pytest.mark.parametrize("argv", [
    ["run", "squat", "--duration", "0.01", "--duration", "0.02"],
    ["run", "squat", "--distributor", "pinv", "--distributor", "qp-unilateral/daqp"],
    ["push-study", "--scenario", "squat", "--jobs", "1", "--jobs", "2"],
    ["compare", "--out", "a", "--out", "b"],
    ["robustness", "--merge", "a.json", "--merge", "b.json"]])
def test_an_option_of_one_value_given_twice_is_refused(argv, capsys):
    """argparse keeps the last of a repeated option without a word (``--duration 0.01
    --duration 0.02`` ran 0.02 s): refused, naming the option; the options that add up
    (``--set``, ``--push``) may repeat (the test above)."""
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2
    assert f"{argv[-2]} given twice: give it once" in capsys.readouterr().err


def test_a_run_replaces_the_other_form_of_an_earlier_runs_log(tmp_path):
    from qpforce.cli import main

    out = tmp_path / "run"
    base = ["run", "squat", "--duration", "0.02", "--quiet", "--out", str(out)]
    assert main(base) == 0 and (out / "log.npz").is_file()
    assert main(base + ["--stream-log"]) == 0
    assert (out / "series" / "rows.json").is_file() and not (out / "log.npz").exists()
    assert main(base) == 0 and (out / "log.npz").is_file() and not (out / "series").exists()
    (out / "series").mkdir()  # a folder of the user's (no rows.json): left alone
    assert main(base) == 0 and (out / "series").is_dir()


def test_a_distributor_mu_beside_the_grounds_is_said(tmp_path, capsys):
    from qpforce.cli import main

    args = ["run", "squat", "--duration", "0.01", "--quiet", "--out", str(tmp_path),
            "--distributor", "qp-pyramid/daqp", "--mu", "0.5"]
    assert main(args + ["--distributor-option", "mu=0.9"]) == 0
    assert "plans with mu = 0.9" in capsys.readouterr().err
    assert main(args + ["--distributor-option", "mu=0.5"]) == 0
    assert "plans with mu" not in capsys.readouterr().err


def test_compare_refuses_a_scenario_the_robot_cannot_stand_before_any_cell(tmp_path, capsys):
    from qpforce.cli import main

    out = tmp_path / "grid"
    assert main(["compare", "--scenarios", "squat,table-lean", "--robot", "model1",
                 "--distributors", "pinv", "--duration", "0.05", "--out", str(out),
                 "--no-report"]) == 2
    assert "table-lean needs hand contact groups" in capsys.readouterr().err
    assert not out.exists()  # no cell ran


def test_bench_json_that_cannot_be_written_is_refused_before_the_timing(tmp_path, capsys,
                                                                        monkeypatch):
    """A directory, a file where its folder should be, or an empty path: refused before any
    timing; a missing folder is made."""
    import qpforce.comparisons.bench as bench

    def no_timing(*args, **kwargs):
        raise AssertionError("timed before the --json path was checked")

    monkeypatch.setattr(bench, "run_bench", no_timing)
    (tmp_path / "afile").write_text("")
    for path, message in ((tmp_path, "is a directory"),
                          (tmp_path / "afile" / "b.json", "afile' is a file")):
        assert main(["bench", "--distributors", "pinv", "--duration", "0.05", "--no-loop",
                     "--json", str(path)]) == 2
        err = capsys.readouterr().err
        assert f"--json: cannot write {str(path)!r}" in err and message in err, err
    for empty in ("", " "):  # was taken as no --json: the results timed and not written
        assert main(["bench", "--distributors", "pinv", "--json", empty]) == 2
        assert f"qpforce: error: --json needs a file to write the results into, got an empty " \
               f"path {empty!r}; give one, e.g. --json bench.json, or leave --json out to " \
               f"print them only" in capsys.readouterr().err
    monkeypatch.setattr(bench, "run_bench", lambda *args, **kwargs: {"n_problems": 0})
    monkeypatch.setattr(bench, "format_table", lambda result: "table")
    path = tmp_path / "new" / "bench.json"
    assert main(["bench", "--distributors", "pinv", "--json", str(path)]) == 0
    assert json.loads(path.read_text()) == {"n_problems": 0}


def test_run_rerun_to_a_directory_is_refused_before_the_run(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "squat", "--duration", "0.1", "--quiet", "--out", str(out),
                 "--rerun", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--rerun: cannot write the recording" in err and "it is a directory" in err, err
    assert not (out / "metrics.json").exists()


def test_run_refuses_a_rerun_recording_with_the_live_viewer(tmp_path, capsys):
    """--rerun FILE with --rerun-viewer: the recording was dropped without a word for the
    viewer (with a display)."""
    out = tmp_path / "run"
    assert main(["run", "squat", "--duration", "0.1", "--quiet", "--out", str(out),
                 "--rerun", str(tmp_path / "run.rrd"), "--rerun-viewer"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("qpforce: error: --rerun ") and "give one" in err, err
    assert not (out / "metrics.json").exists()


def test_a_gain_preset_the_scenario_overrides_is_said_and_the_gains_used_are_recorded(
        tmp_path, capsys):
    """The walks set the horizontal CoM gains, the only ones the presets differ in: --gains
    stiff ran the paper's gains without a word, and metrics.json recorded no gains. The run
    says so, and controller_config.gains holds what ran (the squat's stiff CoM gains are the
    preset's, (900, 500) horizontally; the walk's horizontal CoM gains are 0)."""
    from qpforce import STIFF_GAINS

    assert main(["run", "driven-walk", "--gains", "stiff", "--duration", "0.01", "--quiet",
                 "--out", str(tmp_path / "walk")]) == 0
    assert "--gains stiff gives driven-walk the gains --gains paper gives" in \
        capsys.readouterr().err
    walk = json.loads((tmp_path / "walk" / "metrics.json").read_text())
    assert walk["controller_config"]["gains"]["com"]["kp"][:2] == [0.0, 0.0]
    assert main(["run", "squat", "--gains", "stiff", "--duration", "0.01", "--quiet",
                 "--out", str(tmp_path / "squat")]) == 0
    assert "gives squat the gains" not in capsys.readouterr().err
    squat = json.loads((tmp_path / "squat" / "metrics.json").read_text())
    assert squat["controller_config"]["gains"]["com"]["kp"] == list(STIFF_GAINS.com.kp)
    assert squat["controller_config"]["gains"]["com"]["kd"] == list(STIFF_GAINS.com.kd)


def test_a_warning_is_one_line_of_the_command_line_s_own(tmp_path):
    """Warnings showed Python's form (the library's file, line number and the source line of
    its call, "UserWarning: ..."); the command line shows them as it shows errors."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "qpforce.cli", "run", "squat", "--duration",
                           "0.0104", "--quiet", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "qpforce: warning: the duration 0.0104 s is not a whole number" in done.stderr
    assert "UserWarning" not in done.stderr and ".py:" not in done.stderr


@pytest.mark.parametrize("command", [
    ["run", "squat", "--duration", "0.01", "--quiet"],
    ["compare", "--scenarios", "squat", "--distributors", "pinv", "--duration", "0.01",
     "--no-report"],
    ["push-study", "--forces", "500", "--directions", "1"]])
def test_an_empty_output_directory_is_refused(command, tmp_path, monkeypatch, capsys):
    """``--out ''`` wrote the run into the current directory; refused, '.' named for it."""
    monkeypatch.chdir(tmp_path)
    assert main([*command, "--out", ""]) == 2
    assert "--out needs a directory to write into, got an empty path ''" in \
        capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_a_number_with_digit_grouping_in_a_setting_is_refused(tmp_path, capsys):
    """``--set x=1_0`` was read as 10 (Python's digit grouping); refused, naming the key and
    the value; a text with an underscore stays a text."""
    for flag, item, fix in (("--set", "squat_amplitude_m=0.0_5", "squat_amplitude_m=0.05"),
                            ("--distributor-option", "faces=1_6", "faces=16")):
        assert main(["run", "squat", "--distributor", "qp-pyramid/daqp", "--duration", "0.01",
                     "--quiet", "--out", str(tmp_path), flag, item]) == 2
        err = capsys.readouterr().err
        assert f"bad {flag} {item!r}: {item.split('=')[1]!r} is a number only with Python's " \
               f"digit grouping" in err and f"e.g. {fix}" in err, err
    from qpforce.cli import _parse_settings

    assert _parse_settings(["swc.placement=capture_point"]) == {
        "swc.placement": "capture_point"}


def test_an_output_directory_that_exists_as_no_directory_is_named_as_it_is(capsys):
    """``--out /dev/null`` was called a file; it exists and is not a directory."""
    assert main(["run", "squat", "--duration", "0.01", "--quiet", "--out", "/dev/null"]) == 2
    err = capsys.readouterr().err
    assert "'/dev/null' exists and is not a directory" in err and "is a file" not in err, err


def test_a_warning_during_a_progress_bar_starts_a_line_of_its_own(monkeypatch):
    """A warning printed while a run's bar was drawn ran on after the bar's text on the
    same line (``0/0.3 s simulated [...]qpforce: warning: ...``); progress through a pipe
    is whole lines, which a warning follows as it is."""
    import io

    from qpforce.cli import _format_warning
    from qpforce.sim.progress import progress_bar

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    assert _format_warning("w", UserWarning, "f.py", 1) == "qpforce: warning: w\n"
    with progress_bar(10, "run", "ticks"):  # pytest's captured stderr: no terminal
        assert _format_warning("w", UserWarning, "f.py", 1) == "qpforce: warning: w\n"
    monkeypatch.setattr("sys.stderr", Terminal())
    with progress_bar(10, "run", "ticks"):
        assert _format_warning("w", UserWarning, "f.py", 1) == "\nqpforce: warning: w\n"
    with progress_bar(10, "run", "ticks", enabled=False):
        assert _format_warning("w", UserWarning, "f.py", 1) == "qpforce: warning: w\n"


def test_every_number_of_the_command_line_refuses_digit_grouping(capsys):
    """``--duration 1_0`` ran 10 s and ``--forces 1_000`` pushed 1000 N (Python reads 1_0 as
    10): every number the command line takes refuses it, saying what to write."""
    with pytest.raises(SystemExit):
        main(["run", "squat", "--duration", "1_0"])
    assert "argument --duration: '1_0' is a number only with Python's digit grouping (read " \
           "as 10); write it without underscores, e.g. 10" in capsys.readouterr().err
    assert main(["push-study", "--scenario", "squat", "--forces", "500,1_000",
                 "--push-times", "1"]) == 2
    assert "--forces: '1_000' is a number only with Python's digit grouping (read as 1000)" \
           "; write it without underscores, e.g. --forces 500,1000" in capsys.readouterr().err
    assert main(["run", "squat", "--push", "1:1_500,0,0:0.1"]) == 2
    assert "bad push '1:1_500,0,0:0.1': write its numbers without digit grouping " \
           "(underscores), e.g. 1:1500,0,0:0.1" in capsys.readouterr().err


def test_the_run_summary_names_inaccurate_relaxed_and_nonfinite_ticks(tmp_path, capsys):
    """A reach whose every solve was INACCURATE (an OSQP time limit no solve meets) doubled
    its tracking error, and the summary line said nothing; it now names the inaccurate and
    relaxed distributions and the non-finite ticks, where there are any, and the nominal
    run's line is unchanged."""
    from qpforce.cli import _summary

    out = tmp_path / "r"
    assert main(["run", "reach", "--duration", "0.3", "--distributor", "qp-pyramid/osqp",
                 "--distributor-option", "time_limit_s=1e-9", "--quiet", "--out",
                 str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["inaccurate_solves"] > 0
    line = capsys.readouterr().out
    assert f"{metrics['inaccurate_solves']} inaccurate and {metrics['wrench_relaxations']} " \
           f"relaxed distributions" in line
    clean = {**metrics, "inaccurate_solves": 0, "wrench_relaxations": 0, "nonfinite_torques": 0}
    assert "inaccurate" not in _summary("reach", "x", clean)
    assert "3 non-finite ticks on damping alone" in _summary(
        "reach", "x", {**clean, "nonfinite_torques": 3})


def test_a_run_leaves_no_earlier_runs_energy_figure_in_its_folder(tmp_path):
    """A run without --energy into a folder where an earlier run drew energy.png left that
    figure beside its own outputs, as if it were this run's."""
    out = tmp_path / "r"
    args = ["run", "squat", "--duration", "0.2", "--quiet", "--out", str(out)]
    assert main([*args, "--energy"]) == 0 and (out / "energy.png").is_file()
    assert main(args) == 0
    assert (out / "figure.png").is_file() and not (out / "energy.png").exists()


def test_an_interrupted_command_says_so_without_a_traceback(monkeypatch, tmp_path, capsys):
    """Ctrl-C during ``qpforce run`` printed Python's KeyboardInterrupt traceback; the
    command line says it was interrupted and exits 130, as a shell does."""
    from qpforce import cli

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "_cmd_run", interrupted)
    try:
        code = main(["run", "squat", "--duration", "0.01", "--quiet",
                     "--out", str(tmp_path / "run")])
    except KeyboardInterrupt:  # not re-raised: it would stop the test run
        pytest.fail("the KeyboardInterrupt left main()")
    assert code == 130
    assert capsys.readouterr().err == "qpforce: interrupted\n"
