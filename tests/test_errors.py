"""Bad input never yields NaN: each gets a typed QPForceError with a helpful message."""

import json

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
    ({"force_in_world": "up"}, "numeric"),
    ({"mu": -0.1}, "mu must be >= 0"),
    ({"mu": float("nan")}, "finite"),
    ({"min_normal_force_N": -1.0}, ">= 0"),
    ({"desired_zmp_in_world": [0.0]}, r"shape \(2,\)"),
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
                          ("swc.swing_gains=[1,", "is not a list")):
        assert main(["run", "driven-walk", "--set", item, "--duration", "0.01", "--quiet",
                     "--out", str(tmp_path)]) == 2, item
        assert message in capsys.readouterr().err, item
    # a list value through the CLI, end to end
    assert main(["run", "driven-walk", "--set", "swc.swing_gains=[2500,50]", "--duration",
                 "0.05", "--quiet", "--out", str(tmp_path / "ok")]) == 0
    config = json.loads((tmp_path / "ok" / "metrics.json").read_text())
    assert "2500" in json.dumps(config)


def test_a_diverging_simulation_counts_as_a_fall(model1):
    """A push MuJoCo cannot integrate (1e30 N) makes it reset its state with a warning; the
    run is then a fall at that tick, not a robot standing again at the model's defaults."""
    from qpforce import simulate, solvers
    from qpforce.scenarios import make_scenario
    from qpforce.sim.plant import Push

    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.3,
                   pushes=[Push(0.05, (1e30, 0.0, 0.0), 0.01)])
    assert log.fell and log.counters["simulation_diverged"] == 1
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
