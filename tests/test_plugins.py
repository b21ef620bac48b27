"""Plugins and user registrations: docs/extending.md's plugin works as documented (a
distributor checked against an independent minimum-norm solution, a scenario, a placement
law that widens the steps in a walk), reaches the worker processes of a parallel study, and
every bad plugin or registration is a typed error that says what is wrong."""

import re
import sys
from importlib.metadata import EntryPoint
from pathlib import Path

import numpy as np
import pytest

import qpforce
from qpforce import plugins, robots, scenarios, simulate, solvers
from qpforce.cli import main
from qpforce.comparisons.push_study import PushStudy, survival_grid
from qpforce.errors import ConfigError, PluginError, UnknownNameError

DOC = Path(__file__).resolve().parents[1] / "docs" / "extending.md"


@pytest.fixture
def registries():
    """Every registry and the plugin bookkeeping as they were before the test, after it."""
    saved = {kind: dict(reg) for kind, reg in plugins._registries.items()}
    live = (plugins._journal, plugins._files, plugins._loaded, plugins._unavailable,
            plugins._replay, plugins._applied)
    state = tuple(type(x)(x) for x in live)
    yield
    for kind, reg in plugins._registries.items():
        reg.clear()
        reg.update(saved[kind])
    for name in set(plugins._files) - set(state[1]):
        sys.modules.pop(name, None)
    for now, old in zip(live, state, strict=True):
        now.clear()
        now.update(old) if isinstance(now, (dict, set)) else now.extend(old)


@pytest.fixture
def doc_plugin(tmp_path, registries):
    """docs/extending.md's plugin (its first Python block), as a file."""
    block = re.findall(r"```python\n(.*?)```", DOC.read_text(), re.S)[0]
    assert block.startswith("# my_plugin.py")
    path = tmp_path / "my_plugin.py"
    path.write_text(block)
    return path


def make_user_pinv():
    """A user's distributor factory, at a module's top level (it pickles by reference)."""
    return solvers.make("pinv")


def test_the_documented_distributor_is_the_minimum_norm_wrench_fit(doc_plugin):
    """With damping -> 0 the plugin's ``dls`` is min |f| s.t. G f = (F, M), checked against
    numpy's pseudo-inverse of G built here from cross products, on two feet's corners."""
    qpforce.load_plugin(str(doc_plugin))
    rng = np.random.default_rng(3)
    corners = np.array([[0.1, 0.05], [0.1, -0.05], [-0.05, -0.05], [-0.05, 0.05]])
    points = np.concatenate([np.c_[corners + [0.0, 0.1], np.zeros(4)],
                             np.c_[corners + [0.05, -0.1], np.zeros(4)]])
    com = np.array([0.03, 0.0, 0.7]) + rng.normal(0, 0.01, 3)
    force = np.array([20.0, -10.0, 736.0])
    moment = np.array([3.0, -5.0, 2.0])
    problem = qpforce.ContactProblem(points, com, force, moment_about_com_in_world=moment)
    forces = solvers.make("dls", damping=1e-9).distribute(problem).forces_in_world
    g = np.zeros((6, 3 * len(points)))
    for j, p in enumerate(points):
        g[:3, 3 * j:3 * j + 3] = np.eye(3)
        g[3:, 3 * j:3 * j + 3] = np.array([np.cross(p - com, e) for e in np.eye(3)]).T
    expected = np.linalg.pinv(g) @ np.concatenate([force, moment])
    assert np.allclose(forces.ravel(), expected, atol=1e-6)
    assert np.allclose(forces.sum(axis=0), force, atol=1e-6)


def test_the_documented_plugin_balances_a_squat_and_widens_the_walks_steps(doc_plugin,
                                                                          monkeypatch):
    """In closed loop: the guide's own Python (the slow squat with ``dls``) stands and
    tracks; the driven walk with ``wide-mirror`` walks with its feet further apart than the
    mirror law's, at least ``min_width_m`` apart at every touchdown."""
    monkeypatch.chdir(doc_plugin.parent)  # the guide loads "my_plugin.py" from here
    namespace: dict = {}
    exec(re.findall(r"```python\n(.*?)```", DOC.read_text(), re.S)[1], namespace)
    squat = namespace["log"]
    model1 = robots.load("model1")
    assert not squat.fell
    assert np.abs(squat["com"] - squat["com_ref"])[:, [0, 2]].max() < 0.03
    assert scenarios.make_scenario("slow-squat").config.squat_frequency_hz == 0.25

    widths = {}
    for law in ("mirror", "wide-mirror"):
        walk = scenarios.make_scenario("driven-walk", pushes=(), **{"swc.placement": law})
        log = simulate(model1, walk, solvers.make("pinv"), 4.0)
        assert not log.fell, law
        feet, contact = log["foot_position"], log["foot_contact"]
        both = contact.all(axis=1)
        landing = np.flatnonzero(both[1:] & ~both[:-1]) + 1  # double support begins
        landing = landing[log["t"][landing] > 1.5]  # after the starting push
        widths[law] = np.abs(feet[landing, 0, 1] - feet[landing, 1, 1])
    assert len(widths["wide-mirror"]) >= 4
    assert widths["wide-mirror"].min() > 0.15 - 0.02  # its minimum, within the landing's slip
    assert widths["wide-mirror"].mean() > widths["mirror"].mean() + 0.02


def test_a_distributor_registered_in_a_function_reaches_a_studys_worker_processes(registries):
    """A name registered after qpforce's import (a script's main()) was unknown in the
    spawned processes of a study with jobs=2; now it runs there as it does here. A lambda
    cannot be sent: the worker's error says so and what to do."""
    solvers.register("user-pinv", make_user_pinv, "a user's copy of pinv")
    study = PushStudy(scenario="squat", distributors=("user-pinv", "pinv"), n_directions=2,
                      forces_N=(60.0, 600.0), push_times_s=(1.0,), settle_s=0.5, jobs=2)
    mine, pinv = (survival_grid(study, name, progress=False) for name in ("user-pinv", "pinv"))
    assert mine[2] == pinv[2]  # each run as pinv's, in the workers as here
    assert [[runs[0] for runs in row] for row in mine[2]] == [[True, False], [True, False]]

    solvers.register("user-lambda", lambda: solvers.make("pinv"), "a lambda")
    study = PushStudy(scenario="squat", distributors=("user-lambda",), n_directions=2,
                      forces_N=(150.0,), push_times_s=(1.0,), settle_s=0.5, jobs=2)
    with pytest.raises(ConfigError, match=r"this parallel run \(jobs=2\) needs what this "
                                          r"process registered but its worker processes "
                                          r"cannot have \(distributor 'user-lambda': it "
                                          r"cannot be pickled: .*no run was started: register "
                                          r"a class or a function defined at a module's top "
                                          r"level, in a module or a plugin file \(qpforce "
                                          r"--plugin\).*jobs=1$"):
        survival_grid(study, "user-lambda", progress=False)


def test_a_worker_that_cannot_rebuild_an_entry_says_why(registries):
    """An entry pickled by reference to a function its worker does not have (an interactive
    interpreter's): the worker's unknown-name error gives the reason."""
    import pickle

    payload = pickle.dumps([("scenario", "ghost", pickle.dumps(make_user_pinv)
                             .replace(b"make_user_pinv", b"make_user_pinx"), None)])
    plugins.init_worker((), False, payload)
    with pytest.raises(UnknownNameError, match="unknown scenario 'ghost'.*cannot be rebuilt "
                                               "here: AttributeError"):
        scenarios.make_scenario("ghost")


def test_bad_plugins_are_plugin_errors_that_name_the_cause(tmp_path, registries):
    with pytest.raises(PluginError, match="plugin 'no_such_plugin': no module of that name"):
        qpforce.load_plugin("no_such_plugin")
    with pytest.raises(PluginError, match="no Python file there"):
        qpforce.load_plugin(str(tmp_path / "absent.py"))
    broken = tmp_path / "broken.py"
    broken.write_text("raise ValueError('the lab server is down')\n")
    with pytest.raises(PluginError, match="failed to import: ValueError: the lab server"):
        qpforce.load_plugin(str(broken))
    needs = tmp_path / "needs.py"
    needs.write_text("import no_such_dependency\n")
    with pytest.raises(PluginError, match="failed to import: .*no_such_dependency"):
        qpforce.load_plugin(str(needs))
    with pytest.raises(ConfigError, match="a plugin is a module name"):
        qpforce.load_plugin("")
    good = tmp_path / "good.py"
    good.write_text("from qpforce import solvers\nsolvers.register('g', solvers.pinv."
                    "ClosedFormDistributor, 'g')\n")
    assert qpforce.load_plugin(str(good)) is qpforce.load_plugin(str(good))  # once
    assert plugins.loaded_plugins().count(str(good)) == 1
    other = tmp_path / "elsewhere"
    other.mkdir()
    (other / "good.py").write_text("")
    with pytest.raises(PluginError, match="a plugin module named 'good' is loaded already"):
        qpforce.load_plugin(str(other / "good.py"))


def test_installed_plugins_load_from_their_entry_points(tmp_path, monkeypatch, registries,
                                                        request):
    (tmp_path / "lab_plugin.py").write_text(
        "from qpforce import scenarios\n"
        "from qpforce.scenarios import SquatScenario\n"
        "def register():\n"
        "    scenarios.register_scenario('lab-squat', SquatScenario, 'the lab squat')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    request.addfinalizer(lambda: sys.modules.pop("lab_plugin", None))
    entries = [EntryPoint("lab", "lab_plugin:register", plugins.ENTRY_POINT_GROUP)]
    monkeypatch.setattr("importlib.metadata.entry_points", lambda group: entries)
    assert plugins.worker_setup()[1] is False  # a worker loads them only if this process did
    assert plugins.load_entry_point_plugins() == ["lab"]
    assert plugins.worker_setup()[1] is True
    assert "lab-squat" in scenarios.available()
    assert plugins.user_registrations()["scenario"][-1] == "lab-squat"
    assert plugins.load_entry_point_plugins() == []  # loaded once
    entries[:] = [EntryPoint("bad", "lab_plugin:missing", plugins.ENTRY_POINT_GROUP)]
    with pytest.raises(PluginError, match="the plugin 'bad' .*'lab_plugin:missing'.* failed"
                                          ".*QPFORCE_DISABLE_PLUGIN_AUTOLOAD=1"):
        plugins.load_entry_point_plugins()
    monkeypatch.setenv(plugins.DISABLE_AUTOLOAD, "1")
    assert plugins.load_entry_point_plugins() == []  # skipped, the broken one too


def test_the_command_line_loads_plugins_before_the_command(doc_plugin, capsys):
    assert main(["--plugin", str(doc_plugin), "scenarios"]) == 0
    assert "slow-squat" in capsys.readouterr().out
    assert main([f"--plugin={doc_plugin}", "distributors"]) == 0
    listing = capsys.readouterr().out
    assert "dls " in listing and "dls/" not in listing  # no backend to choose
    assert main(["--plugin", "no_such_plugin", "scenarios"]) == 2
    assert "plugin 'no_such_plugin': no module" in capsys.readouterr().err


@pytest.mark.parametrize("value, said", [
    ("abc", "dls: damping must be a finite number >= 0, e.g. 1e-3, got 'abc'"),
    ("-1", "dls: damping must be a finite number >= 0, e.g. 1e-3, got -1")])
def test_the_documented_distributor_refuses_a_bad_damping(doc_plugin, tmp_path, capsys, value,
                                                          said):
    """``--distributor-option damping=abc`` printed Python's ValueError from float() with a
    traceback; the guide's distributor checks its option and the command line says so."""
    assert main(["--plugin", str(doc_plugin), "run", "slow-squat", "--distributor", "dls",
                 "--distributor-option", f"damping={value}", "--duration", "0.05", "--quiet",
                 "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert f"qpforce: error: {said}" in err and "Traceback" not in err
    with pytest.raises(qpforce.InvalidOptionError, match=said):
        solvers.make("dls", damping=float(value) if value != "abc" else value)


def test_bad_strategies_are_refused_when_registered(registries):
    from dataclasses import dataclass

    class NotADataclass:
        pass

    @dataclass(frozen=True)
    class NoBrake:
        name = "no-brake"

        def target(self, *args, **kwargs):
            return None

    with pytest.raises(ConfigError, match="a strategy is a dataclass class"):
        qpforce.register_placement("mine", NotADataclass)
    with pytest.raises(ConfigError, match="NoBrake lacks brakes, leads_every_step, "
                                          "stance_acceleration of the foot placement"):
        qpforce.register_placement("mine", NoBrake)
    with pytest.raises(ConfigError, match="lacks reference of the torso reference protocol"):
        qpforce.register_torso_reference("mine", NoBrake)
    with pytest.raises(ConfigError, match="name must be a non-empty string without '/'"):
        qpforce.register_placement("a/b", qpforce.MirrorPlacement)
    qpforce.register_placement("my-mirror", qpforce.MirrorPlacement)
    assert "my-mirror" in qpforce.placement.available()
    assert plugins.user_registrations()["foot placement"] == ["my-mirror"]


def test_the_strategies_are_listed_with_their_options(doc_plugin, capsys):
    assert main(["--plugin", str(doc_plugin), "strategies"]) == 0
    listing = capsys.readouterr().out
    for line in ("capture-point", "mirror", "wide-mirror", "world", "waist-gated",
                 "options: min_width_m=0.15", "options: deadzone_rad=0.2, fraction=1.0, "
                 "waist_load_fraction=0.95, hold_s=1.0", "swc.torso_options="):
        assert line in listing, line


def test_a_torso_rule_of_ones_own_takes_its_options_and_keeps_its_defaults(registries):
    """A rule's options go through ``swc.torso_options``; SWC's own torso settings reach it
    only when changed (before, its defaults replaced a rule's own, e.g. fraction 0.5 -> 1)."""
    from dataclasses import dataclass
    from typing import ClassVar

    from qpforce.control.swc import SWCConfig

    @dataclass(frozen=True)
    class HalfFollow(qpforce.FollowPelvisTorso):
        name: ClassVar[str] = "half-follow"
        fraction: float = 0.5
        deadzone_rad: float = 0.05

    qpforce.register_torso_reference("half-follow", HalfFollow)
    assert SWCConfig(torso="half-follow").torso_rule() == HalfFollow()
    assert SWCConfig(torso="half-follow", torso_options={"fraction": 0.3}).torso_rule() \
        == HalfFollow(fraction=0.3)
    assert SWCConfig(torso="half-follow", torso_follow_fraction=0.7).torso_rule() \
        == HalfFollow(fraction=0.7)
    with pytest.raises(ConfigError, match="fraction is given twice"):
        SWCConfig(torso="half-follow", torso_follow_fraction=0.7,
                  torso_options={"fraction": 0.3})
    with pytest.raises(ConfigError, match="has no option 'gain'"):
        SWCConfig(torso="half-follow", torso_options={"gain": 1.0})
    assert SWCConfig().torso_rule() == qpforce.WaistGatedTorso()  # the shipped defaults


def test_a_users_broken_answers_are_said_counted_and_replaced(tmp_path, registries, capsys):
    """A distributor without distribute() is refused when made; one that answers NaN with a
    success status or forces of the wrong shape is warned about once, each tick counted and
    replaced by the fallback's forces (the robot stands), and the run's summary line says
    so; one that does not time itself is timed by the loop. A placement law whose answer is
    not a SwingPlacement and a torso rule whose answer is not (rotation, rate) are errors
    that name them."""
    (tmp_path / "broken_answers.py").write_text('''
import numpy as np
from dataclasses import dataclass
from typing import ClassVar
from qpforce import MirrorPlacement, WorldTorso, register_placement, register_torso_reference
from qpforce import solvers
from qpforce.solvers import Distribution, DistributorBase

class NoDistribute:
    name = "no-distribute"

class NaNs(DistributorBase):
    name = "nans"
    def distribute(self, problem):
        return Distribution(np.full((problem.n_points, 3), np.nan))

class Flat(DistributorBase):
    name = "flat"
    def distribute(self, problem):
        return Distribution(np.zeros(3 * problem.n_points))

class Untimed(DistributorBase):
    name = "untimed"
    def distribute(self, problem):
        return solvers.make("pinv").distribute(problem).__class__(
            solvers.make("pinv").distribute(problem).forces_in_world)

@dataclass(frozen=True)
class TwoValues(MirrorPlacement):
    name: ClassVar[str] = "two-values"
    def target(self, *args, **kwargs):
        answer = super().target(*args, **kwargs)
        return answer.position_xy, answer.velocity_xy

@dataclass(frozen=True)
class OneValue(WorldTorso):
    name: ClassVar[str] = "one-value"
    def reference(self, rotation, *args):
        return rotation

for cls in (NoDistribute, NaNs, Flat, Untimed):
    solvers.register(cls.name, cls, cls.name)
register_placement("two-values", TwoValues)
register_torso_reference("one-value", OneValue)
''')
    plugin = str(tmp_path / "broken_answers.py")
    qpforce.load_plugin(plugin)
    with pytest.raises(ConfigError, match="'no-distribute' returned is no distributor: .* "
                                          "lacks .*distribute"):
        solvers.make("no-distribute")
    model1 = robots.load("model1")
    for name, what in (("nans", "non-finite forces with status optimal"),
                       ("flat", r"forces of shape \(24,\) for 8 contact points")):
        with pytest.warns(UserWarning, match=f"distributor '{name}' returned {what}"):
            log = simulate(model1, scenarios.make_scenario("squat"), solvers.make(name), 0.2)
        assert log.counters["fallbacks"] == log.counters["solver_failures"] == log.n
        assert not log.fell and np.abs(log["com"] - log["com_ref"]).max() < 0.01
    assert main(["--plugin", plugin, "run", "squat", "--distributor", "nans", "--duration",
                 "0.1", "--out", str(tmp_path / "run")]) == 0
    assert "100 ticks on the fallback's forces (100 failed distributions)" in \
        capsys.readouterr().out
    timed = simulate(model1, scenarios.make_scenario("squat"), solvers.make("untimed"), 0.1)
    assert (timed["solve_time_us"] > 0).all()
    for settings, match in (({"swc.placement": "two-values"}, "foot placement 'two-values'"),
                            ({"swc.torso": "one-value"}, "torso reference 'one-value'")):
        walk = scenarios.make_scenario("driven-walk", pushes=(), **settings)
        with pytest.raises(ConfigError, match=match):
            simulate(model1, walk, solvers.make("pinv"), 0.5)


def test_a_scenario_that_needs_settings_does_not_stop_the_command_line(tmp_path, registries,
                                                                       capsys):
    """The help lists every scenario's default duration by building it: a plugin's scenario
    that needs a setting stopped every command with a traceback; now its own run says what
    it needs. --plugin after the command, or a plugin file given by module name, is told
    how to give it."""
    (tmp_path / "needs_depth.py").write_text(
        "from qpforce import scenarios\n"
        "class Deep(scenarios.SquatScenario):\n"
        "    name = 'deep'\n"
        "    def __init__(self, depth, **config):\n"
        "        super().__init__(**config)\n"
        "scenarios.register_scenario('deep', Deep, 'needs depth')\n")
    plugin = str(tmp_path / "needs_depth.py")
    assert main(["--plugin", plugin, "scenarios"]) == 0
    assert "deep" in capsys.readouterr().out
    assert main(["--plugin", plugin, "run", "deep", "--duration", "0.1",
                 "--out", str(tmp_path / "o")]) == 2
    assert "missing 1 required positional argument: 'depth'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["scenarios", "--plugin", plugin])
    assert "--plugin goes before the command" in capsys.readouterr().err


def test_a_plugin_file_named_as_a_module_is_told_to_give_its_path(tmp_path, monkeypatch,
                                                                   registries):
    (tmp_path / "here_plugin.py").write_text("")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(PluginError, match=r"here_plugin.py is a file here: give it as a "
                                          r"path, ./here_plugin.py"):
        qpforce.load_plugin("here_plugin")


def test_a_lambda_a_plugin_registers_reaches_the_workers_and_an_edit_is_a_new_cell(
        tmp_path, registries):
    """A worker imports the plugin itself, so what the plugin registers needs no pickling
    (a lambda); a comparison cell of a plugin's entry is keyed by the plugin's source, so
    editing the plugin runs the cell again, while a shipped cell's key stays."""
    from qpforce.comparisons.grid import Cell

    path = tmp_path / "lambda_plugin.py"
    path.write_text("from qpforce import solvers\n"
                    "solvers.register('lambda-pinv', lambda: solvers.make('pinv'), 'a lambda')\n")
    qpforce.load_plugin(str(path))
    study = PushStudy(scenario="squat", distributors=("lambda-pinv",), n_directions=2,
                      forces_N=(60.0,), push_times_s=(1.0,), settle_s=0.5, jobs=2)
    assert survival_grid(study, "lambda-pinv", progress=False)[2] == [[[True]], [[True]]]
    shipped, mine = Cell("squat", "pinv"), Cell("squat", "lambda-pinv")
    before = (shipped.key, mine.key)
    path.write_text(path.read_text() + "# tuned\n")
    assert shipped.key == before[0] and mine.key != before[1]


def test_a_parallel_run_from_a_script_on_standard_input_is_refused_before_it_starts(
        monkeypatch):
    """Spawned processes run the main script again from its file: from ``python - <
    script.py`` each died at start-up, reported as killed by a signal."""
    import types

    from qpforce.comparisons.parallel import process_pool

    fake = types.ModuleType("__main__")
    fake.__file__ = "<stdin>"
    monkeypatch.setitem(sys.modules, "__main__", fake)
    with pytest.raises(ConfigError, match="from a main script read from <stdin>.*jobs=1"), \
            process_pool(2, "nothing was written"):
        pass


def test_a_worker_setup_applied_twice_keeps_what_the_plugins_registered(tmp_path, registries):
    """A Ray worker runs every task's setup: the second time, a lambda its plugin registered
    was taken for one the worker could not rebuild and removed. A setup already applied is
    skipped, and an entry this process registered itself is kept."""
    path = tmp_path / "twice_plugin.py"
    path.write_text("from qpforce import solvers\n"
                    "solvers.register('twice-pinv', lambda: solvers.make('pinv'), 'a lambda')\n")
    qpforce.load_plugin(str(path))
    setup = plugins.worker_setup()
    assert setup[0] == (str(path.resolve()),)
    for _ in range(2):
        plugins.init_worker(*setup)
        assert "twice-pinv" in solvers.available()
    plugins._applied.clear()  # not seen before: its entries are checked again
    plugins.init_worker(*setup)
    assert solvers.make("twice-pinv").name == "pinv"


def test_a_grid_needing_what_its_workers_cannot_have_is_refused_before_any_cell(
        tmp_path, registries):
    """A lambda registered in a script's main() (or a class defined in a function) cannot
    be sent to the worker processes: each of its cells failed there, one by one, as error
    rows. The run is refused before any cell, naming the entry and what to do; an entry the
    grid does not use keeps it from nothing."""
    from qpforce.comparisons import Grid, run
    from qpforce.scenarios import SquatScenario

    class LocalSquat(SquatScenario):
        name = "local-squat"

    solvers.register("main-lambda", lambda: solvers.make("pinv"), "a lambda in main()")
    scenarios.register_scenario("local-squat", LocalSquat, "a class defined in a function")
    for grid, named in ((Grid(("squat",), ("main-lambda", "pinv"), duration_s=0.05),
                         "distributor 'main-lambda'"),
                        (Grid(("local-squat",), ("pinv",), duration_s=0.05),
                         "scenario 'local-squat'")):
        with pytest.raises(ConfigError, match=rf"\(jobs=2\) needs what this process "
                                              rf"registered but its worker processes cannot "
                                              rf"have \({named}: it cannot be pickled: .*; "
                                              rf"no run was started"):
            run(grid, tmp_path / "refused", jobs=2, progress=False)
        assert not (tmp_path / "refused" / "cells").exists() or \
            not any((tmp_path / "refused" / "cells").iterdir())
    results = run(Grid(("squat",), ("pinv",), duration_s=0.05), tmp_path / "ok", jobs=2,
                  progress=False)
    assert [row["status"] for row in results.rows] == ["ok"]


def test_the_names_a_parallel_run_sends_are_every_string_of_its_work():
    from qpforce.comparisons.grid import Cell

    cell = Cell("squat", "qp-pyramid/daqp", settings=(("swc.placement", "my-law"),))
    names = plugins.names_in([(cell, {"k": ("v",)}, 3.0)])
    assert {"squat", "qp-pyramid/daqp", "qp-pyramid", "swc.placement", "my-law", "k",
            "v"} <= names


def test_the_loops_answers_leave_a_distributors_own_objects_alone(tmp_path, registries):
    """The loop timed an untimed distribution by writing into it: a distributor that
    returns one object every tick got the first tick's time frozen into it."""
    import numpy as np

    class Cached(solvers.DistributorBase):
        name = "cached"

        def __init__(self):
            self.answer = None

        def distribute(self, problem):
            if self.answer is None or self.answer.forces_in_world.shape[0] != problem.n_points:
                forces = solvers.make("pinv").distribute(problem).forces_in_world
                self.answer = qpforce.Distribution(np.array(forces))
            return self.answer

    cached = Cached()
    log = simulate(robots.load("model1"), scenarios.make_scenario("squat"), cached, 0.05)
    assert cached.answer.solve_time_s == 0.0 and (log["solve_time_us"] > 0).all()


def test_a_grids_scenarios_are_built_with_its_settings_and_numpy_values_key(registries):
    """The grid's friction check built each scenario without the grid's settings (a
    scenario that needs one could not be compared); a numpy number in the settings stopped
    the key's JSON; an abbreviated --plugin parsed but loaded nothing."""
    from qpforce.comparisons import Cell, Grid

    class Deep(scenarios.SquatScenario):
        name = "deep"

        def __init__(self, depth, **config):
            super().__init__(**config)

    scenarios.register_scenario("deep", Deep, "needs depth")
    Grid(("deep",), ("pinv",), mus=(0.5,), settings={"depth": 0.1})
    Cell("deep", "pinv", mu=0.5, settings={"depth": 0.1})
    cell = Cell("squat", "pinv", settings={"squat_amplitude_m": np.float64(0.0),
                                           "ramp_s": np.int64(2)})
    assert cell.key == Cell("squat", "pinv", settings={"squat_amplitude_m": 0.0,
                                                       "ramp_s": 2}).key
    assert main(["--plug", "x.py", "scenarios"]) == 2


REPLACED = "is registered again: yours replaces the one qpforce ships"


def test_a_registration_that_replaces_a_shipped_name_warns_once_naming_it(tmp_path,
                                                                         registries):
    """A plugin's ``pinv`` silently took the place of the shipped one. The first registration
    of a shipped name warns (the registry, the name, a new name to give), pointing at the
    plugin's line; registering it again, or a name of one's own, does not."""
    import dataclasses
    import warnings

    path = tmp_path / "shadow_plugin.py"
    path.write_text("from qpforce import solvers\n"
                    "solvers.register('pinv', solvers.pinv.ClosedFormDistributor, 'mine')\n"
                    "solvers.register('pinv', solvers.pinv.ClosedFormDistributor, 'mine')\n")
    with pytest.warns(UserWarning, match=f"the distributor registry's 'pinv' {REPLACED} .*"
                                         f"register yours under a new name, e.g. 'my-pinv'"
                      ) as caught:
        qpforce.load_plugin(str(path))
    assert len(caught) == 1 and (caught[0].filename, caught[0].lineno) == (str(path.resolve()), 2)
    assert solvers.registry._REGISTRY["pinv"].description == "mine"
    for register, registry in (
            (lambda: qpforce.register_placement("mirror", qpforce.MirrorPlacement),
             "foot placement"),
            (lambda: qpforce.register_torso_reference("world", qpforce.WorldTorso),
             "torso reference"),
            (lambda: scenarios.register_scenario("squat", scenarios.SquatScenario, "mine"),
             "scenario"),
            # a shipped description, registered when first loaded: shipped all the same
            (lambda: robots.register(dataclasses.replace(robots.MODEL1, name="icub")), "robot")):
        with pytest.warns(UserWarning, match=f"the {registry} registry's '.*' {REPLACED}"):
            register()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        solvers.register("my-pinv", solvers.pinv.ClosedFormDistributor, "mine")
        qpforce.register_placement("mirror", qpforce.MirrorPlacement)  # replaced before
        robots.register(dataclasses.replace(robots.MODEL1, name="my-robot"))


def test_a_worker_applying_the_main_processs_setup_does_not_warn_again(tmp_path, registries):
    """A worker loads the main process's plugins and applies its registrations afresh: each
    replaced shipped name would warn again in every worker of a study; the main process has
    warned."""
    import warnings

    shipped = {kind: dict(reg) for kind, reg in plugins._registries.items()}
    path = tmp_path / "worker_shadow.py"
    path.write_text("from qpforce import solvers\n"
                    "solvers.register('pinv', solvers.pinv.ClosedFormDistributor, 'plugin')\n")
    with pytest.warns(UserWarning, match=REPLACED):
        qpforce.load_plugin(str(path))
    with pytest.warns(UserWarning, match=f"the scenario registry's 'squat' {REPLACED}"):
        scenarios.register_scenario("squat", scenarios.SquatScenario, "main()'s")
    setup = plugins.worker_setup()
    # a fresh worker: qpforce's own entries, no plugin loaded, nothing registered
    for kind, reg in plugins._registries.items():
        reg.clear()
        reg.update(shipped[kind])
    for name in plugins._files:
        sys.modules.pop(name, None)
    for state in (plugins._journal, plugins._files, plugins._applied):
        state.clear()
    del plugins._loaded[:], plugins._replay[:]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plugins.init_worker(*setup)
    assert solvers.registry._REGISTRY["pinv"].description == "plugin"
    assert scenarios.base._REGISTRY["squat"].description == "main()'s"
    assert not plugins._replaying


def test_the_spawned_workers_of_a_grid_do_not_repeat_the_warning(tmp_path, registries, capfd):
    """The study's spawned processes load the plugin again: the warning is the main
    process's alone, and the cells run with the plugin's entry."""
    path = tmp_path / "grid_shadow.py"
    path.write_text("from qpforce import solvers\n"
                    "solvers.register('pinv', solvers.pinv.ClosedFormDistributor, 'plugin')\n")
    with pytest.warns(UserWarning, match=REPLACED):
        qpforce.load_plugin(str(path))
    from qpforce.comparisons import Grid, run

    results = run(Grid(("squat",), ("pinv", "qp-pyramid/daqp"), duration_s=0.05), tmp_path,
                  jobs=2, progress=False)
    assert [row["status"] for row in results.rows] == ["ok", "ok"]
    assert "registered again" not in capfd.readouterr().err


def test_a_script_that_replaces_a_shipped_name_warns_once_not_in_its_workers(tmp_path):
    """A spawned worker runs the main script again, and with it the script's top-level
    registration: the warning comes from the main process alone."""
    import subprocess

    script = tmp_path / "shadow_script.py"
    script.write_text(
        "import sys\n"
        "from qpforce import solvers\n"
        "from qpforce.comparisons import Grid, run\n"
        "solvers.register('pinv', solvers.pinv.ClosedFormDistributor, 'the script')\n"
        "if __name__ == '__main__':\n"
        "    grid = Grid(('squat',), ('pinv', 'qp-pyramid/daqp'), duration_s=0.05)\n"
        "    rows = run(grid, sys.argv[1], jobs=2, progress=False).rows\n"
        "    print([row['status'] for row in rows])\n")
    done = subprocess.run([sys.executable, str(script), str(tmp_path / "out")],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "['ok', 'ok']"
    assert done.stderr.count("registered again") == 1, done.stderr
