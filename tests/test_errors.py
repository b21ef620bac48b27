"""Bad input never yields NaN: each gets a typed QPForceError with a helpful message."""

import json
import re

import numpy as np
import pytest

from qpforce import (
    ConfigError,
    ContactProblem,
    InvalidOptionError,
    InvalidProblemError,
    Push,
    QPForceError,
    UnknownNameError,
    ZMPOutsideSupportError,
    solvers,
)
from qpforce.cli import main
from qpforce.scenarios import make_scenario

PTS = np.array([[0.1, 0.05, 0], [0.1, -0.05, 0], [-0.05, -0.05, 0], [-0.05, 0.05, 0.0]])
COM = np.array([0.0, 0.0, 0.8])
F = np.array([0.0, 0.0, 700.0])


@pytest.mark.parametrize("kwargs, match", [
    ({"points_in_world": np.full((4, 3), np.nan)}, "NaN or inf"),
    ({"points_in_world": np.zeros((4, 2))}, r"shape \(alpha, 3\)"),
    ({"points_in_world": np.zeros((0, 3))}, "at least one contact point"),
    ({"com_in_world": [0, 0, np.inf]}, "NaN or inf"),
    ({"com_in_world": [0, 0]}, r"shape \(3,\)"),
    ({"force_in_world": [0, np.nan, 1]}, "NaN or inf"),
    ({"force_in_world": "up"}, r"force_in_world must be real numbers of shape \(3,\), got text"),
    ({"mu": -0.1}, "mu must be >= 0"),
    ({"mu": float("nan")}, "finite"),
    ({"mu": True}, "mu must be a finite number, got True"),
    ({"min_normal_force_N": -1.0}, ">= 0"),
    ({"desired_zmp_in_world": [0.0]}, r"shape \(2,\)"),
    ({"desired_zmp_in_world": [0.02, 0, 5]},  # was cut to (0.02, 0), its z dropped unseen
     r"must have shape \(2,\), the ZMP's \(x, y\) on the contact plane \[m\], got shape "
     r"\(3,\) \(\[0.02, 0.0, 5.0\]\); give x and y only"),
    ({"desired_zmp_in_world": np.zeros((2, 2))}, r"got shape \(2, 2\) \(\[\[0.0, 0.0\]"),
    ({"desired_zmp_in_world": [0.0, 0.0], "moment_about_com_in_world": [1.0, 0, 0]}, "not both"),
])
def test_bad_problem_is_rejected(kwargs, match):
    args = {"points_in_world": PTS, "com_in_world": COM, "force_in_world": F, **kwargs}
    with pytest.raises(InvalidProblemError, match=match) as err:
        ContactProblem(**args)
    assert isinstance(err.value, QPForceError) and isinstance(err.value, ValueError)


def test_pinv_rejects_what_it_cannot_do():
    pinv = solvers.make("pinv")
    with pytest.raises(InvalidProblemError, match="positive normal force"):
        pinv.distribute(ContactProblem(PTS, COM, [0, 0, -10.0]))
    raised = PTS.copy()
    raised[0, 2] = 0.2
    with pytest.raises(InvalidProblemError, match="horizontal plane"):
        solvers.make("pinv", general_contacts=False).distribute(ContactProblem(raised, COM, F))
    with pytest.raises(InvalidProblemError, match="zero rows"):
        ContactProblem(PTS, COM, F, normals_in_world=np.zeros_like(PTS))
    with pytest.raises(InvalidProblemError, match="shape"):
        ContactProblem(PTS, COM, F, normals_in_world=np.ones((1, 3)))
    with pytest.raises(ZMPOutsideSupportError):
        pinv.distribute(ContactProblem(PTS, COM, F, desired_zmp_in_world=[0.5, 0.0]))
    # a single point: only a ZMP at that point is feasible, no yaw moment
    one = ContactProblem(PTS[:1], COM, F, desired_zmp_in_world=PTS[0, :2])
    d = pinv.distribute(one)
    np.testing.assert_allclose(d.forces_in_world, F[None])
    d = pinv.distribute(ContactProblem(PTS[:1], COM, F, np.array([0, 0, 5.0]), PTS[0, :2]))
    assert d.info.get("yaw_moment_unachievable") and np.all(np.isfinite(d.forces_in_world))


def test_registry_errors_list_the_valid_names():
    with pytest.raises(UnknownNameError, match="available distributors: pinv"):
        solvers.make("qp-magic")
    with pytest.raises(InvalidOptionError, match="zmp_tolerance_m"):
        solvers.make("pinv", tolerance=1)
    with pytest.raises(UnknownNameError, match="squat"):
        make_scenario("moonwalk")


def test_bad_push_and_config():
    with pytest.raises(ConfigError, match="T:FX,FY,FZ:DUR"):
        Push.parse("1.0:100,0:0.1")
    with pytest.raises(ConfigError, match="duration > 0"):
        Push.parse("1.0:100,0,0:-0.1")
    assert Push.parse("2:10,-5,0:0.25").force_N == (10.0, -5.0, 0.0)


def test_cli_reports_errors_without_traceback(capsys, tmp_path):
    assert main(["run", "squat", "--distributor", "nope", "--out", str(tmp_path)]) == 2
    assert "available distributors" in capsys.readouterr().err
    assert main(["run", "squat", "--push", "bad", "--out", str(tmp_path)]) == 2
    assert main(["run", "squat", "--plant-mass-scale", "0", "--duration", "0.01",
                 "--out", str(tmp_path), "--quiet"]) == 2


def test_bad_durations_and_scenario_settings(tmp_path, capsys):
    for args in (["--duration", "-1"], ["--duration", "0"], ["--duration", "nan"],
                 ["--set", "squat_amplitude_m=abc"], ["--set", "com_feedforward=3"],
                 ["--set", "no_such_setting=1"]):
        assert main(["run", "squat", *args, "--quiet", "--out", str(tmp_path)]) == 2, args
    err = capsys.readouterr().err
    assert "one time step" in err and "finite number" in err and "true or false" in err


def test_nested_scenario_settings(tmp_path, capsys):
    """``--set group.key=value`` reaches a nested settings dataclass (SWC's); every mistake
    is a typed error naming what was wrong and what is valid."""
    from qpforce.scenarios import make_scenario

    walk = make_scenario("driven-walk", **{"swc.stride_m": 0.25, "swc.swing_gains": [2000, 40]})
    assert walk.config.swc.stride_m == 0.25 and tuple(walk.config.swc.swing_gains) == (2000, 40)
    assert walk.config.swc.clearance_from_exchange  # the walks' own default is kept
    for item, message in (("swc.bogus=1", "its settings: stride_m"),
                          ("nothing.stride_m=1", "no nested settings 'nothing'"),
                          ("swc.stride_m=abc", "must be a finite number"),
                          ("swc.swing_gains=[1,", "is not a JSON list"),
                          ("swc.swing_gains=2000,40",
                           "a list is written in brackets, e.g. swc.swing_gains=[2000,40]"),
                          ("swc.placement_options={brake_gain: 2}", "is not a JSON object"),
                          ('swc.placement_options={"brake_gain": 2}',
                           "'mirror' has no option 'brake_gain'")):
        assert main(["run", "driven-walk", "--set", item, "--duration", "0.01", "--quiet",
                     "--out", str(tmp_path)]) == 2, item
        assert message in capsys.readouterr().err, item
    # a list value through the CLI, end to end
    assert main(["run", "driven-walk", "--set", "swc.swing_gains=[2500,50]", "--duration",
                 "0.05", "--quiet", "--out", str(tmp_path / "ok")]) == 0
    config = json.loads((tmp_path / "ok" / "metrics.json").read_text())
    assert "2500" in json.dumps(config)
    # a placement law's options as a JSON object, recorded with the run
    assert main(["run", "driven-walk", "--set", "swc.placement=capture-point", "--set",
                 'swc.placement_options={"brake_gain": 2}', "--duration", "0.05", "--quiet",
                 "--out", str(tmp_path / "options")]) == 0
    config = json.loads((tmp_path / "options" / "metrics.json").read_text())
    assert config["scenario_config"]["swc"]["placement_options"] == [["brake_gain", 2]]


def test_a_diverging_simulation_counts_as_a_fall(model1):
    """A push MuJoCo cannot integrate (1e30 N) makes it reset its state with a warning; the
    run is then a fall at that tick, not a robot standing again at the model's defaults."""
    from qpforce import simulate, solvers
    from qpforce.scenarios import make_scenario
    from qpforce.sim.plant import Push

    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.3,
                   pushes=[Push(0.05, (1e30, 0.0, 0.0), 0.01)])
    assert log.fell and log.counters["simulation_diverged"] == 1
    assert log.fall_cause == "diverged"
    assert log.fall_time_s == pytest.approx(0.05, abs=2e-3)
    assert log.n == int(round(log.fall_time_s / log.dt_s))  # nothing logged after the reset
    assert all(np.all(np.isfinite(v)) for k, v in log.series.items()
               if k not in ("floating_position", "floating_reference", "zmp_measured"))


def test_mujoco_warnings_reach_the_logger_not_a_file(model1, tmp_path, monkeypatch, caplog):
    """MuJoCo writes its warnings to MUJOCO_LOG.TXT in the working directory unless a handler
    is installed; qpforce's goes to the ``qpforce.mujoco`` logger."""
    from qpforce import simulate, solvers
    from qpforce.scenarios import make_scenario
    from qpforce.sim.plant import Push

    monkeypatch.chdir(tmp_path)
    with caplog.at_level("WARNING", logger="qpforce.mujoco"):
        simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.2,
                 pushes=[Push(0.05, (1e30, 0.0, 0.0), 0.01)])
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert any("unstable" in r.getMessage() for r in caplog.records)


def test_unknown_scenario_setting_lists_the_valid_ones(tmp_path, capsys):
    from qpforce.cli import main

    assert main(["run", "squat", "--set", "foo=1", "--duration", "0.01", "--quiet",
                 "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "has no setting 'foo'" in err and "squat_amplitude_m" in err
    assert "__init__" not in err and "keyword argument" not in err


def test_missing_robot_files_are_named_as_given(tmp_path, capsys):
    from qpforce.cli import main

    missing = tmp_path / "missing.xml"
    assert main(["run", "squat", "--robot", str(missing), "--duration", "0.01", "--quiet",
                 "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert f"robot model not found: {missing}" in err and ".qpforce.toml" not in err
    missing.write_text("<mujoco/>")
    assert main(["run", "squat", "--robot", str(missing), "--duration", "0.01", "--quiet",
                 "--out", str(tmp_path)]) == 2
    assert "missing.qpforce.toml" in capsys.readouterr().err


def test_install_hints_name_what_installs_the_missing_piece():
    """Every ``qpforce[EXTRA]`` the code suggests exists in pyproject.toml and adds something
    beyond the core dependencies; a missing qpsolvers backend is named by its own package."""
    import re
    import tomllib
    from pathlib import Path

    from qpforce.solvers.backends import install_hint

    root = Path(__file__).resolve().parents[1]
    project = tomllib.loads((root / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    core = {re.split(r"[<>=\[]", d)[0] for d in project["dependencies"]}
    for name, deps in extras.items():
        added = {re.split(r"[<>=\[]", d)[0] for d in deps} - core
        assert added, f"the extra {name!r} adds nothing to the core dependencies"
    for path in [*root.glob("qpforce/**/*.py"), root / "README.md", *root.glob("docs/**/*.md")]:
        for extra in re.findall(r"qpforce\[([\w-]+)\]", path.read_text()):
            assert extra in extras, f"{path.name} suggests qpforce[{extra}], which is no extra"
    assert install_hint("qpsolvers:highs") == "pip install highspy"
    assert install_hint("daqp") == "pip install daqp"
    assert install_hint("casadi:qpoases") == "pip install 'qpforce[casadi]'"


# -- inputs found wrong by trying the library as a new user would ----------------------------

def test_output_paths_blocked_by_a_file_are_clear_errors(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    for args in (["run", "squat", "--duration", "0.01", "--quiet", "--out", str(blocker)],
                 ["run", "squat", "--duration", "0.01", "--quiet", "--out",
                  str(blocker / "sub")],
                 ["run", "squat", "--duration", "0.01", "--quiet", "--out", str(tmp_path / "ok"),
                  "--video", str(blocker / "v.mp4")],
                 ["push-study", "--forces", "500", "--directions", "1", "--out", str(blocker)],
                 ["compare", "--scenarios", "squat", "--distributors", "pinv", "--out",
                  str(blocker)],
                 ["robustness", "--merge", str(blocker), "--out", str(blocker)],
                 ["bench", "--json", str(blocker / "bench.json")]):
        assert main(args) == 2, args
        err = capsys.readouterr().err
        assert "is a file" in err, args
        assert "--video" in err if "--video" in args else "--json" in err if "--json" in args \
            else "--out" in err, (args, err)
    # a run that fails its checks leaves no output directory behind
    assert main(["run", "squat", "--duration", "-1", "--quiet", "--out",
                 str(tmp_path / "never")]) == 2
    assert not (tmp_path / "never").exists()


def test_bad_values_of_the_study_commands_are_clear_errors(tmp_path, capsys):
    from qpforce.comparisons.push_study import PushStudy

    assert main(["compare", "--scenarios", "squat", "--distributors", "pinv", "--mu", "abc",
                 "--out", str(tmp_path / "c")]) == 2
    assert "--mu takes comma-separated numbers" in capsys.readouterr().err
    for args, message in ((["--duration", "-1"], "duration must be a finite number > 0"),
                          (["--mu", "-1"], "friction coefficients, finite numbers > 0")):
        assert main(["compare", "--scenarios", "squat", "--distributors", "pinv", *args,
                     "--out", str(tmp_path / "c")]) == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / "c").exists()  # refused before any cell ran
    for kwargs in ({"resolution_N": 0.0}, {"resolution_N": -1.0}, {"max_force_N": -1000.0},
                   {"max_force_N": float("nan")}, {"push_time_s": -1.0}):
        with pytest.raises(ConfigError, match="must be a finite number"):
            PushStudy(**kwargs)
    merge = tmp_path / "bad.json"
    for text, message in ((None, "cannot read"), ("{bad", "is not JSON"),
                          ("{}", "lacks faults")):
        if text is not None:
            merge.write_text(text)
        assert main(["robustness", "--merge", str(merge if text else tmp_path / "none.json"),
                     "--out", str(tmp_path / "r")]) == 2
        assert message in capsys.readouterr().err


def test_robot_init_names_what_is_wrong_with_the_urdf(tmp_path, capsys):
    garbage = tmp_path / "g.urdf"
    garbage.write_text("garbage")
    assert main(["robot", "init", str(garbage)]) == 2
    assert "not a well-formed URDF" in capsys.readouterr().err
    assert main(["robot", "init", str(tmp_path / "missing.urdf")]) == 2
    assert "URDF file not found" in capsys.readouterr().err


@pytest.mark.parametrize("scenario, item, message", [
    ("squat", "name=foo", "has no setting 'name'"),
    ("squat", "squat_amplitude_m=-5", "takes the CoM to -4.2"),
    ("squat", "squat_frequency_hz=-1", "squat_frequency_hz must be >= 0"),
    ("reach", "swing_gains=[1]", "ReachConfig.swing_gains must be (K_P, K_D)"),
    ("driven-walk", "pushes=garbage", "pushes must be a list of (time s, fx N, fy N)"),
    ("driven-walk", "pushes=5", "pushes must be a list of (time s, fx N, fy N)"),
    ("driven-walk", "pushes=[[1,2]]", "must be (time s, fx N, fy N) triples"),
    ("driven-walk", 'pushes=[["a",1,2]]', "must be (time s, fx N, fy N) triples"),
    ("speed-walk", 'pushes=["1:100,0,0:0.1"]', "'T:FX,FY,FZ:DURATION' is what the CLI's --push"),
    ("driven-walk", "swc.swing_gains=[1]", "SWCConfig.swing_gains must be (K_P, K_D)"),
    ("driven-walk", "swc.swing_gains=[-3000,60]", "must be finite and >= 0"),
    ("driven-walk", "swc=1", "WalkConfig.swc must be an SWCConfig"),
    ("driven-walk", "swc.clearance_m=-0.1", "SWCConfig.clearance_m must be >= 0"),
    ("driven-walk", "swc.stride_time_s=-1", "SWCConfig.stride_time_s must be >= 0"),
    ("speed-walk", "speed_gain_Ns_per_m=-100", "speed_gain_Ns_per_m must be >= 0"),
    ("speed-walk", "speed_mps=50", "a walk stays below sqrt(g h) = 2.57 m/s"),
    ("speed-walk", "speed_mps=-3", "a walk stays below sqrt(g h)"),
    # the speed loop's gains on the driven walk, which has none: they changed nothing
    ("driven-walk", "speed_gain_Ns_per_m=500", "speed_gain_Ns_per_m sets the speed loop, which "
                                               "a walk without speed_mps"),
    ("driven-walk", "speed_integral_gain_N_per_m=0", "give speed_mps too"),
    ("driven-walk", "swc.stride_m=5", "stride_m 5 m exceeds max_stride_m 0.45 m"),
    ("reach", "double_support_fraction=2", "double_support_fraction must be in [0, 1]"),
    ("reach", "amplitude_m=[0.1,0.1]", "amplitude_m must be 3 finite numbers"),
    ("squat", "torso_pitch_amplitude_rad=3", "torso_pitch_amplitude_rad must be below pi/2"),
    ("driven-walk", 'swc.placement_options={"name": "mirror"}', "has no option 'name'"),
    ("reach", "amplitude_m=5", "amplitude_m must be 3 finite numbers"),
    ("reach", 'amplitude_m=[0.1,0.1,"x"]', "amplitude_m must be 3 finite numbers"),
])
def test_scenario_settings_out_of_their_range_are_refused(tmp_path, capsys, scenario, item,
                                                          message):
    assert main(["run", scenario, "--set", item, "--duration", "0.01", "--quiet",
                 "--out", str(tmp_path)]) == 2, item
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err, err


def test_option_errors_name_the_flag_given(tmp_path, capsys):
    for args, message in (
            (["--plant", "com_offset_m=[0.1"], "bad --plant"),
            (["--distributor-option", "faces"], "bad --distributor-option 'faces'"),
            (["--distributor-option", "faces=[8"], "bad --distributor-option"),
            (["--com-integral-gain", "a,b,c"], "e.g. --com-integral-gain 0,0,5000")):
        assert main(["run", "squat", "--distributor", "qp-pyramid/daqp", *args, "--duration",
                     "0.01", "--quiet", "--out", str(tmp_path)]) == 2, args
        err = capsys.readouterr().err
        assert message in err and "bad --set" not in err, err


def test_on_off_options_take_only_true_or_false():
    for name, option in (("qp-pyramid/daqp", "torque_limits"), ("qp-unilateral", "hard_wrench"),
                         ("qp-pyramid/daqp", "warm_start"), ("pinv", "nonnegative_region"),
                         ("pinv", "general_contacts")):
        for text in ("no", "yes", 1, None):
            with pytest.raises(InvalidOptionError, match=f"{option} must be true or false"):
                solvers.make(name, **{option: text})
    assert solvers.make("qp-pyramid/daqp", torque_limits=np.bool_(True)).options.torque_limits
    assert not solvers.make("qp-pyramid/daqp", torque_limits=False).options.torque_limits


def test_optional_bounds_say_how_the_command_line_writes_none(tmp_path, capsys):
    """``--distributor-option mu=null`` was told "a number >= 0 or None", which the command
    line cannot write: it now names ``none``, the spelling it takes."""
    for option in ("mu", "min_normal_force_N"):
        with pytest.raises(InvalidOptionError, match="none on the command line"):
            solvers.make("qp-pyramid/daqp", **{option: "null"})
    assert main(["run", "squat", "--distributor", "qp-pyramid/daqp", "--distributor-option",
                 "mu=none", "--duration", "0.01", "--quiet", "--out", str(tmp_path)]) == 0


def test_distributor_names_and_options_that_do_nothing_are_refused():
    for name in ("socp-cone", "qp-unilateral/daqp"):
        for option in ({"faces": 8}, {"pyramid": "outer"}):
            with pytest.raises(InvalidOptionError, match="has no option"):
                solvers.make(name, **option)
    assert solvers.make("qp-pyramid/daqp", faces=8, pyramid="outer").options.faces == 8
    with pytest.raises(UnknownNameError, match="no backend after 'qp-pyramid/'"):
        solvers.make("qp-pyramid/")
    with pytest.raises(InvalidOptionError, match="'pinv' has no backend to choose"):
        solvers.make("pinv/daqp")
    for name in (None, 3):
        with pytest.raises(UnknownNameError, match="named by a string"):
            solvers.make(name)
    with pytest.raises(InvalidOptionError, match="knows no backend of that name") as err:
        solvers.make("qp-pyramid/qpsolvers:nosuch")
    assert "pip install nosuch" not in str(err.value)


def test_a_frictionless_floor_is_refused_before_the_run(tmp_path, capsys, model1):
    from qpforce import simulate

    assert main(["run", "squat", "--mu", "0", "--duration", "0.05", "--quiet",
                 "--out", str(tmp_path)]) == 2
    assert "mu must be a finite number > 0" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="mu must be a finite number > 0"):
        simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05, mu=0.0)


def test_ground_variations_under_the_paper_corner_ground_are_refused(tmp_path, capsys):
    for item in ("ground_time_constant_s=0.5", "slope_deg=5", "step_height_m=0.01",
                 "friction_patch_mu=0.3"):
        assert main(["run", "squat", "--conditions", "paper", "--plant", item, "--duration",
                     "0.05", "--quiet", "--out", str(tmp_path)]) == 2, item
        err = capsys.readouterr().err
        assert "use realistic conditions" in err and item.split("=")[0] in err, err
    assert main(["run", "squat", "--conditions", "paper", "--plant", "com_offset_m=[0.01,0,0]",
                 "--duration", "0.05", "--quiet", "--out", str(tmp_path)]) == 0


def test_a_push_after_the_run_is_warned_about(model1):
    from qpforce import simulate

    with pytest.warns(UserWarning, match=r"start at or after the run's end \(0.05 s\), at 5 s"):
        log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05,
                       pushes=[Push(5.0, (100.0, 0.0, 0.0), 0.1)])
    assert not np.any(log.series["push_force"])


def test_simulate_names_an_argument_of_the_wrong_kind(model1, tmp_path):
    from qpforce import simulate
    from qpforce.robots import load

    blocker = tmp_path / "afile"
    blocker.write_text("")
    squat, pinv = make_scenario("squat"), solvers.make("pinv")
    for args, kwargs, message in (
            (("model1", squat, pinv), {}, "robot must be a RobotModel"),
            ((model1, "squat", pinv), {}, "scenario must be a Scenario"),
            ((model1, squat, "pinv"), {}, "distributor must be a distributor"),
            ((model1, squat, None), {}, "distributor must be a distributor"),
            ((model1, squat, pinv), {"pushes": Push(0.1, (1, 0, 0), 0.1)}, "list of Push"),
            ((model1, squat, pinv), {"faults": {"latency_ticks": 1}}, "faults must be"),
            ((model1, squat, pinv), {"variation": {}}, "variation must be"),
            ((model1, squat, pinv), {"plant_mass_scale": "2"}, "plant_mass_scale must be"),
            ((model1, squat, pinv), {"stop_after_fall_s": -1}, "stop_after_fall_s must be"),
            ((model1, squat, pinv), {"mu": "x"}, "mu must be a finite number > 0"),
            ((model1, squat, pinv), {"mu": 0.0}, "mu must be a finite number > 0"),
            ((model1, squat, pinv), {"log_dir": 123}, "log_dir must be a directory path"),
            ((model1, squat, pinv), {"log_dir": blocker / "run"}, "is a file")):
        with pytest.raises(ConfigError, match=message):
            simulate(*args, 0.01, **kwargs)
    for name in (None, 3):
        with pytest.raises(UnknownNameError, match="named by a string or a path"):
            load(name)


def test_a_controller_refuses_bad_normals_and_a_state_of_the_wrong_size(model1):
    from qpforce import BalanceController, BalanceReference, RobotState
    from qpforce.robots.posture import standing_configuration

    controller = BalanceController(model1, solvers.make("pinv"))
    q = standing_configuration(model1, 0.79)
    state = RobotState(q, np.zeros(model1.nv))
    for normals, message in (({"left_foot": (0, 0, 0)}, "non-zero 3-vectors"),
                             ({"left_foot": (0, np.nan, 1)}, "finite"),
                             ({"nosuch": (0, 0, 1)}, r"names \['nosuch'\], not contact groups")):
        with pytest.raises(ConfigError, match=message):
            controller.compute(state, BalanceReference(np.array([0.0, 0.0, 0.79]),
                                                       contact_normals=normals))
    with pytest.raises(ConfigError, match="BalanceReference.com_position must be finite"):
        controller.compute(state, BalanceReference(np.array([0.0, np.nan, 0.79])))
    nan_state = RobotState(np.where(np.arange(model1.nq) == 9, np.nan, q), np.zeros(model1.nv))
    before = controller.counters()["nonfinite_torques"]  # a sensor's NaN: counted, no NaN out
    tau = controller.compute(nan_state, BalanceReference(np.array([0.0, 0.0, 0.79])))
    assert np.all(np.isfinite(tau)) and controller.counters()["nonfinite_torques"] == before + 1
    with pytest.raises(ConfigError, match=r"contact_flags names \['left_fot'\]"):
        controller.compute(RobotState(q, np.zeros(model1.nv), contact_flags={"left_fot": True}),
                           BalanceReference(np.array([0.0, 0.0, 0.79])))
    with pytest.raises(InvalidProblemError, match=f"q of {model1.nq} and v of {model1.nv}"):
        controller.compute(RobotState(q[:-2], np.zeros(model1.nv)),
                           BalanceReference(np.array([0.0, 0.0, 0.79])))
    with pytest.raises(InvalidProblemError, match=r"got list and list: give numpy arrays"):
        controller.compute(RobotState(q.tolist(), [0.0] * model1.nv),
                           BalanceReference(np.array([0.0, 0.0, 0.79])))


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_nonfinite_reference_after_good_ticks_is_refused_at_once(model1, bad):
    """After good ticks the failure fallback holds the last good forces for 20 ticks: a NaN
    or inf reference is the caller's bug and still raises on its first tick, while a
    sensor's NaN in the state is bridged (no error, finite torques)."""
    from qpforce import BalanceController, BalanceReference, RobotState
    from qpforce.robots.posture import standing_configuration

    controller = BalanceController(model1, solvers.make("pinv"))
    q = standing_configuration(model1, 0.79)
    good = BalanceReference(np.array([0.0, 0.0, 0.79]))
    controller.compute(RobotState(q, np.zeros(model1.nv), 0.0), good)
    with pytest.raises(ConfigError, match="BalanceReference.com_position must be finite"):
        controller.compute(RobotState(q, np.zeros(model1.nv), 0.001),
                           BalanceReference(np.array([0.0, bad, 0.79])))
    nan_state = RobotState(np.where(np.arange(model1.nq) == 9, np.nan, q), np.zeros(model1.nv),
                           0.002)
    assert np.all(np.isfinite(controller.compute(nan_state, good)))


def test_a_state_whose_quaternion_is_no_rotation_is_refused_and_a_near_unit_one_normalized(
        model1):
    """Pinocchio reads a quaternion of norm n as a rotation scaled by n^2 (the torques then
    scale with it): a nearly unit one is normalized, one that is no rotation refused."""
    from qpforce import BalanceController, BalanceReference, RobotState
    from qpforce.robots.posture import standing_configuration

    q = standing_configuration(model1, 0.79)
    q[3:7] = [0.0, np.sin(0.05), 0.0, np.cos(0.05)]  # pitched by 0.1 rad
    ref = BalanceReference(np.array([0.0, 0.0, 0.79]))

    def torques(quaternion_scale):
        scaled = q.copy()
        scaled[3:7] *= quaternion_scale
        controller = BalanceController(model1, solvers.make("pinv"))
        return controller.compute(RobotState(scaled, np.zeros(model1.nv)), ref)
    unit = torques(1.0)
    np.testing.assert_allclose(torques(1.0 + 1e-4), unit, rtol=1e-9, atol=1e-9)
    for scale in (2.0, 0.5, 0.0):
        with pytest.raises(InvalidProblemError, match="must be a unit quaternion"):
            torques(scale)


def test_a_controller_built_from_names_says_what_it_is_built_from(model1):
    from qpforce import BalanceController

    pinv = solvers.make("pinv")
    for args, message in (((model1, "pinv"), r"solvers.make\('pinv'\)"),
                          ((model1, None), "must be a Distributor"),
                          (("model1", pinv), r"qpforce.robots.load\('model1'\)"),
                          ((model1, pinv, {"mu": 1.0}), "must be a ControllerConfig")):
        with pytest.raises(ConfigError, match=message):
            BalanceController(*args)


def test_a_wrench_beyond_floating_point_fails_with_finite_forces():
    """|F| = 1e155 N and beyond overflow the QPs' scaling: FAILED, finite forces, no NaN."""
    import warnings

    from qpforce.solvers import DistributionStatus
    from qpforce.solvers.backends import available_backends

    names = [f"qp-pyramid/{b}" for b, ok in available_backends(False).items()
             if ok and ":" not in b] + ["socp-cone"]
    for magnitude in (1e155, 1e200, 1e300):
        problem = ContactProblem(PTS, COM, [0.0, 0.0, magnitude], desired_zmp_in_world=[0.02, 0])
        for name in names:
            with warnings.catch_warnings():
                warnings.simplefilter("error", RuntimeWarning)
                d = solvers.make(name).distribute(problem)
            assert d.status == DistributionStatus.FAILED, (name, magnitude)
            assert np.all(np.isfinite(d.forces_in_world)), (name, magnitude)


def test_metrics_refuse_a_settling_time_past_the_log(model1):
    from qpforce import compute_metrics, simulate

    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.2)
    assert compute_metrics(log, skip_s=0.1)["com_rms_m"]["z"] >= 0.0
    for skip in (5.0, -1.0, float("nan")):
        with pytest.raises(ConfigError, match=r"skip_s must be a number in \[0, 0.199\]"):
            compute_metrics(log, skip_s=skip)


def test_faults_that_cannot_act_are_warned_about(model1):
    """Contact-flag faults on the squat (whose controller does not read the flags) and a
    latency as long as the run: warnings, the runs still made; the walk reads the flags."""
    from qpforce import simulate
    from qpforce.sim.faults import Faults

    squat, pinv = make_scenario("squat"), solvers.make("pinv")
    with pytest.warns(UserWarning, match="change nothing in this run: the controller of "
                                         "scenario 'squat' does not read the contact flags"):
        simulate(model1, squat, pinv, 0.02, faults=Faults(contact_dropout_probability=0.5))
    with pytest.warns(UserWarning, match="as long as the run"):
        simulate(model1, squat, pinv, 0.02, faults=Faults(latency_ticks=20))
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        simulate(model1, make_scenario("driven-walk"), pinv, 0.02,
                 faults=Faults(contact_dropout_probability=0.5))
    assert not [w for w in caught if "change nothing" in str(w.message)]


def test_torque_limited_distribution_under_unlimited_motors_is_refused(model1):
    from qpforce import simulate

    for conditions in ("paper", "ideal-motors", "unlimited"):
        with pytest.raises(ConfigError, match="the motors have no torque limits.*conditions "
                                              "with torque limits \\(realistic, no-joint"):
            simulate(model1, make_scenario("squat"), solvers.make("qp-pyramid/daqp",
                                                                   torque_limits=True),
                     0.01, conditions=conditions)
    simulate(model1, make_scenario("squat"), solvers.make("qp-pyramid/daqp", torque_limits=True),
             0.01, conditions="no-joint-limits")


@pytest.mark.parametrize("name", ["pinv", "qp-pyramid/daqp", "socp-cone"])
@pytest.mark.parametrize("bad", [None, {}, PTS])
def test_distribute_takes_a_contact_problem(name, bad):
    with pytest.raises(InvalidProblemError, match="takes a qpforce.ContactProblem"):
        solvers.make(name).distribute(bad)


@pytest.mark.parametrize("kwargs, match", [
    ({"duration_s": "0.05"}, "duration_s must be a number"),
    ({"duration_s": True}, "duration_s must be a number"),
    ({"duration_s": 0.01, "progress": "no"}, "progress must be True or False"),
    ({"duration_s": 0.01, "viewer": "no"}, "viewer must be True or False"),
    ({"duration_s": 0.01, "video_config": object()}, "no video path"),
])
def test_simulate_refuses_options_of_the_wrong_kind(model1, kwargs, match):
    from qpforce import simulate

    with pytest.raises(ConfigError, match=match):
        simulate(model1, make_scenario("squat"), solvers.make("pinv"), **kwargs)


def test_numpy_numbers_are_numbers_in_scenario_settings():
    scenario = make_scenario("squat", com_height_m=np.float32(0.75), start_s=np.int64(1))
    assert type(scenario.config.com_height_m) is float and scenario.config.start_s == 1.0
    assert scenario.config.com_height_m == float(np.float32(0.75))
    walk = make_scenario("driven-walk", **{"swc.stride_m": np.float64(0.2)})
    assert type(walk.config.swc.stride_m) is float
    with pytest.raises(ConfigError, match="must be true or false"):
        make_scenario("squat", com_feedforward=np.int64(1))


@pytest.mark.parametrize("name", ["squat", "reach", "driven-walk", "table-lean"])
def test_a_scenario_default_duration_must_be_positive(name):
    with pytest.raises(ConfigError, match="duration_s .* must be > 0"):
        make_scenario(name, duration_s=-1.0)


@pytest.mark.parametrize("args, message", [
    (["run", "squat", "--push", "-1:100,0,0:0.1"], "a push needs a finite start >= 0 s"),
    (["run", "squat", "--com-integral-gain", "-1,0,0"], "three finite gains >= 0"),
    (["push-study", "--forces", "-100,200"], "forces_N must be finite and > 0"),
])
def test_a_value_starting_with_a_minus_is_checked_not_taken_for_an_option(args, message,
                                                                         tmp_path, capsys):
    assert main([*args, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert message in err and "expected one argument" not in err, err


@pytest.mark.parametrize("start, force, duration", [
    (0.1, "150", 0.1), (True, (100.0, 0.0, 0.0), 0.1), ("5.0", (100.0, 0.0, 0.0), 0.1),
    (0.1, (100.0, "0", 0.0), 0.1), (0.1, (100.0, 0.0, 0.0), True), (0.1, (None, 0, 0), 0.1)])
def test_a_push_of_something_other_than_numbers_is_refused(start, force, duration):
    """A string force, or a start, duration or force component that is a string or a bool
    (True was read as 1 s, "5.0" as 5 s), is refused; numpy's numbers are taken."""
    from qpforce import Push

    with pytest.raises(ConfigError, match="a push needs numbers"):
        Push(start, force, duration)
    assert Push(np.float32(0.5), np.array([100.0, 0.0, 0.0]), 1).start_s == 0.5


def test_a_scenario_is_made_from_its_name_and_keyword_settings():
    from qpforce.scenarios import make_scenario

    with pytest.raises(ConfigError, match="settings by keyword"):
        make_scenario("squat", 1)
    with pytest.raises(ConfigError, match="name must be a string"):
        make_scenario(["squat"])


def test_an_empty_robot_name_is_refused(capsys):
    assert main(["run", "squat", "--robot", "", "--duration", "0.01"]) == 2
    assert "--robot needs a name" in capsys.readouterr().err


@pytest.mark.parametrize("broken", ["nan", "short", "lists", "none"])
def test_a_bad_initial_state_is_refused_before_the_run(model1, broken):
    from qpforce import simulate

    base = make_scenario("squat")

    class Broken(type(base)):
        def initial_state(self, robot):
            q, v = super().initial_state(robot)
            q = q.copy()
            if broken == "nan":
                q[7] = np.nan
                return q, v
            if broken == "short":
                return q[:-1], v
            if broken == "lists":  # fine: converted
                return q.tolist(), v.tolist()
            return None

    if broken == "lists":
        assert simulate(model1, Broken(), solvers.make("pinv"), 0.02).n == 20
        return
    with pytest.raises(ConfigError, match="initial_state\\(\\) must return \\(q, v\\)"):
        simulate(model1, Broken(), solvers.make("pinv"), 0.02)


def test_metrics_of_a_log_without_ticks_say_so(model1):
    from qpforce import compute_metrics, simulate

    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.02)
    log.series = {key: value[:0] for key, value in log.series.items()}
    with pytest.raises(ConfigError, match="no ticks"):
        compute_metrics(log)


@pytest.mark.parametrize("body, match", [("world", "is the world"), (3, "body name"),
                                         ("", "body name"), ("no_such_body", "not in the model")])
def test_a_push_on_no_body_of_the_robot_is_refused(model1, body, match):
    from qpforce import simulate

    with pytest.raises(ConfigError, match=match):
        simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05,
                 pushes=[Push(0.01, (300.0, 0.0, 0.0), 0.01, body=body)])


@pytest.mark.parametrize("kwargs, error", [
    ({"n_directions": 2.5}, ConfigError), ({"jobs": 1.5}, ConfigError),
    ({"push_duration_s": "0.1"}, ConfigError), ({"distributors": ()}, ConfigError),
    ({"distributors": ("nope",)}, UnknownNameError), ({"scenario": "nope"}, UnknownNameError),
    ({"gains": "soft"}, ConfigError), ({"robot": "nope"}, UnknownNameError),
    ({"settings": (("bogus", 1),)}, ConfigError),
    ({"distributor_options": (("bogus", 1),)}, InvalidOptionError),
    ({"resolution_N": 1500.0}, ConfigError), ({"max_force_N": 20.0}, ConfigError),
])
def test_a_push_study_checks_its_settings_when_built(kwargs, error):
    from qpforce.comparisons.push_study import PushStudy

    with pytest.raises(error):
        PushStudy(**kwargs)


def test_a_push_study_says_its_times_must_be_finite():
    """``push-study --settle nan`` was told "must be > 0, got nan"."""
    from qpforce.comparisons.push_study import PushStudy

    for name in ("settle_s", "push_duration_s"):
        for value in (float("nan"), float("inf"), 0.0):
            with pytest.raises(ConfigError, match=f"{name} must be a finite number > 0"):
                PushStudy(**{name: value})


def test_a_grid_needs_seeds_that_are_non_negative_integers():
    from qpforce.comparisons import Grid

    for seeds in ((-1,), (0.5,), (True,)):
        with pytest.raises(ConfigError, match="seeds must be a tuple of integers >= 0"):
            Grid(("squat",), ("pinv",), seeds)
    # a string is read letter by letter; the hint writes what was meant, a tuple of numbers
    with pytest.raises(ConfigError, match=re.escape("not the string '3' (read letter by "
                                                    "letter): write (3,)")):
        Grid(("squat",), ("pinv",), "3")
    with pytest.raises(ConfigError, match=re.escape("write (0.5,)")):
        Grid(("squat",), ("pinv",), mus="0.5")
    with pytest.raises(ConfigError, match=r"string 'x' \(read letter by letter\)$"):
        Grid(("squat",), ("pinv",), "x")
    assert len(Grid(("squat",), ("pinv",), (0, 1)).cells()) == 2


@pytest.mark.parametrize("scenario, setting", [("squat", "squat_frequency_hz"),
                                               ("squat", "torso_frequency_hz"),
                                               ("reach", "frequency_hz")])
def test_a_reference_frequency_beyond_the_control_rate_is_refused(model1, scenario, setting):
    from qpforce import simulate

    with pytest.raises(ConfigError, match="Nyquist frequency \\(500 Hz"):
        simulate(model1, make_scenario(scenario, **{setting: 600.0}), solvers.make("pinv"),
                 0.01)
    simulate(model1, make_scenario(scenario, **{setting: 2.0}), solvers.make("pinv"), 0.01)
