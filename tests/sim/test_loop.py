"""The simulation loop reads a controller only through the Controller interface, and its
settings beyond the duration are keyword-only."""

import numpy as np
import pytest

from qpforce import BalanceController, ControllerConfig, simulate, solvers
from qpforce.scenarios import make_scenario


class CountingController:
    """Exactly the members of qpforce.control.interface.Controller, around a balance
    controller, plus a counter of its own."""

    name = "counting"

    def __init__(self, robot):
        self._inner = BalanceController(robot, solvers.make("pinv"), ControllerConfig())
        self.ticks = 0

    @property
    def kin(self):
        return self._inner.kin

    @property
    def output(self):
        return self._inner.output

    @property
    def reference(self):
        return self._inner.reference

    @property
    def floating(self):
        return self._inner.floating

    @property
    def com_stiffness_N_per_m(self):  # noqa: N802
        return self._inner.com_stiffness_N_per_m

    def compute(self, state, reference):
        self.ticks += 1
        return self._inner.compute(state, reference)

    def counters(self):
        return {**self._inner.counters(), "ticks": self.ticks}


def test_a_controller_of_the_interface_runs_and_reports(model1):
    controller = CountingController(model1)
    log = simulate(model1, make_scenario("squat"), None, 0.3, controller=controller)
    assert log.distributor == "counting" and not log.fell
    assert log.counters["ticks"] == 300 == log.n
    assert log.counters["solver_failures"] == 0
    # the energy term uses the controller's declared CoM stiffness
    e = log["com"] - log["com_ref"]
    kp = controller.com_stiffness_N_per_m
    np.testing.assert_allclose(log["com_potential_J"], 0.5 * (e * e) @ kp)


def test_settings_after_the_duration_are_keyword_only(model1):
    with pytest.raises(TypeError):
        simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.1, ControllerConfig())


def test_progress_shows_simulated_time_and_the_time_left(model1, capsys):
    simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.3, progress=True)
    err = capsys.readouterr().err  # not a terminal: plain lines, no '\r' redraws
    assert "squat/pinv" in err and "s simulated" in err and "left" in err and "\r" not in err
    assert any(line.startswith("squat/pinv:  50% 0.15/0.3 s simulated [00:")
               for line in err.splitlines()), err
    simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.1)
    assert capsys.readouterr().err == ""  # quiet by default


def test_a_streamed_log_is_the_same_log_on_disk(model1, tmp_path):
    """With log_dir the series are .npy files memory-mapped as the run goes, equal to the
    in-memory run's; the recorder's working arrays are removed afterwards."""
    import numpy as np

    from qpforce import solvers
    from qpforce.scenarios import make_scenario
    from qpforce.sim.loop import simulate

    scenario = make_scenario("reach")
    memory = simulate(model1, scenario, solvers.make("pinv"), 0.6)
    disk = simulate(model1, make_scenario("reach"), solvers.make("pinv"), 0.6,
                    log_dir=tmp_path / "series")
    assert list(memory.series) == list(disk.series)
    for key, values in memory.series.items():
        if key in ("tick_time_us", "solve_time_us", "kinematics_time_us", "loop_time_us"):
            continue
        assert isinstance(disk[key], np.memmap), key
        assert np.array_equal(values, disk[key], equal_nan=True), key
        on_disk = np.load(tmp_path / "series" / f"{key}.npy", mmap_mode="r")
        assert on_disk.shape[0] >= memory.n
    assert not (tmp_path / "series" / ".work").exists()


def _as_json(metrics: dict):
    import json

    return json.loads(json.dumps(metrics))  # what metrics.json holds


def test_a_saved_log_loads_back_with_the_runs_metrics(model1, tmp_path):
    """log.npz and a streamed log's directory load back into a SimulationLog whose metrics
    are the run's, key for key (a pushed walk: pushes, counters, steps, crossing), and whose
    series are the run's bit for bit."""
    from qpforce import SimulationLog, compute_metrics
    from qpforce.sim.plant import Push

    push = [Push(0.5, (0.0, 150.0, 0.0), 0.1)]
    log = simulate(model1, make_scenario("driven-walk"), solvers.make("pinv"), 1.0, pushes=push)
    log.save_npz(tmp_path / "log.npz")
    loaded = SimulationLog.load(tmp_path)  # a run's --out directory: its log.npz
    assert _as_json(compute_metrics(loaded)) == _as_json(compute_metrics(log))
    assert loaded.pushes == log.pushes and loaded.groups == log.groups
    for key, values in log.series.items():
        assert np.array_equal(values, loaded[key], equal_nan=True), key
    from qpforce import UnknownKeyError

    with pytest.raises(UnknownKeyError, match=r"the log has no array 'time'; its arrays: t, "):
        loaded["time"]  # a KeyError too, for the code that catches one
    assert issubclass(UnknownKeyError, KeyError)
    streamed = simulate(model1, make_scenario("driven-walk"), solvers.make("pinv"), 1.0,
                        pushes=push, log_dir=tmp_path / "series")
    from_disk = SimulationLog.load(tmp_path / "series")
    assert _as_json(compute_metrics(from_disk)) == _as_json(compute_metrics(streamed))
    assert from_disk.n == streamed.n and list(from_disk.series) == list(streamed.series)


@pytest.mark.parametrize("robot_name", ["model1", "icub"])
def test_the_logged_foot_attitude_is_mujocos_body_orientation(robot_name, model1, tmp_path,
                                                               monkeypatch):
    """``foot_rpy``, fitted from each group's contact sites, is the attitude of the group's
    body in MuJoCo relative to the zero posture, R R0^T (``xmat`` read by an observer at
    every tick, R0 at MuJoCo's own zero posture), within 1e-9 rad: through a pushed walk
    whose soles tip and turn (Model I, R0 = I) and a squat of iCub, whose foot frames have
    z down at the zero posture. A log saved before the series existed loads."""
    import mujoco

    import qpforce.sim.loop as loop
    from qpforce import SimulationLog
    from qpforce import robots as shipped
    from qpforce.control.attitude import rpy_of_rotations
    from qpforce.sim.plant import Push

    seen, zero = [], []
    observers = loop._observers

    def with_recorder(scenario, plant, robot, *args):
        ids = [mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_BODY,
                                 robot.spec.contact_bodies[g]) for g in robot.groups]
        at_zero = mujoco.MjData(plant.model)
        mujoco.mj_kinematics(plant.model, at_zero)
        zero.append(at_zero.xmat[ids].reshape(-1, 3, 3).copy())

        class Recorder:
            frames = 0

            def __call__(self, t, controller):
                seen.append(plant.data.xmat[ids].reshape(-1, 3, 3).copy())

            def close(self):
                pass

        return [*observers(scenario, plant, robot, *args), Recorder()]

    monkeypatch.setattr(loop, "_observers", with_recorder)
    if robot_name == "model1":
        push = [Push(0.5, (400.0, 400.0, 0.0), 0.1)]
        log = simulate(model1, make_scenario("driven-walk"), solvers.make("pinv"), 1.5,
                       pushes=push)
    else:
        log = simulate(shipped.load(robot_name), make_scenario("squat"), solvers.make("pinv"),
                       0.3)
    relative = np.einsum("ngij,gkj->ngik", np.array(seen), zero[0])
    theirs = np.stack([rpy_of_rotations(relative[:, i]) for i in range(relative.shape[1])],
                      axis=1)
    ours = log["foot_rpy"]
    assert ours.shape == (log.n, len(log.groups), 3) == theirs.shape
    assert np.abs(np.angle(np.exp(1j * (ours - theirs)))).max() < 1e-9
    if robot_name == "model1":
        assert np.abs(ours[..., 1]).max() > 0.05  # the soles did tip
        log.save_npz(tmp_path / "log.npz")
        with np.load(tmp_path / "log.npz") as saved:
            np.savez(tmp_path / "old.npz",
                     **{k: saved[k] for k in saved.files if k != "foot_rpy"})
        old = SimulationLog.load(tmp_path / "old.npz")
        assert "foot_rpy" not in old.series and old.n == log.n


def test_streaming_into_a_used_directory_drops_the_earlier_runs_metadata(tmp_path):
    """A run streamed where another one was: the earlier rows.json and log.json go at once,
    so an interrupted run never loads as the earlier one's."""
    from qpforce.sim.loop import LOG_META_FILE, ROWS_FILE, _Storage

    for name in (ROWS_FILE, LOG_META_FILE):
        (tmp_path / name).write_text("{}")
    _Storage(tmp_path)
    assert not (tmp_path / ROWS_FILE).exists() and not (tmp_path / LOG_META_FILE).exists()


def test_what_is_not_a_log_is_refused_with_what_would_be(tmp_path):
    from qpforce import ConfigError, SimulationLog

    with pytest.raises(ConfigError, match="no log at"):
        SimulationLog.load(tmp_path / "missing.npz")
    with pytest.raises(ConfigError, match="takes a path"):
        SimulationLog.load(5)
    np.savez(tmp_path / "bare.npz", t=np.zeros(3))
    with pytest.raises(ConfigError, match="has no 'log_json'"):
        SimulationLog.load(tmp_path / "bare.npz")
    np.savez(tmp_path / "other.npz", t=np.zeros(3), log_json=np.array('{"robot": "x"}'))
    with pytest.raises(ConfigError, match="is not a SimulationLog's"):
        SimulationLog.load(tmp_path / "other.npz")
    (tmp_path / "empty.npz").write_bytes(b"")
    with pytest.raises(ConfigError, match="is not a log.npz .*not a zip archive"):
        SimulationLog.load(tmp_path / "empty.npz")
    np.save(tmp_path / "array.npy", np.zeros(3))
    with pytest.raises(ConfigError, match="one series of a streamed log: load its directory"):
        SimulationLog.load(tmp_path / "array.npy")
    (tmp_path / "text.npz").write_text("not a zip")
    with pytest.raises(ConfigError, match="is not a log.npz"):
        SimulationLog.load(tmp_path / "text.npz")
    (tmp_path / "series").mkdir()
    with pytest.raises(ConfigError, match="no log in .*log.npz .*--stream-log"):
        SimulationLog.load(tmp_path / "series")
    np.save(tmp_path / "series" / "t.npy", np.zeros(3))  # the .npy files alone: cut short
    with pytest.raises(ConfigError, match="is not a streamed log"):
        SimulationLog.load(tmp_path / "series")
    (tmp_path / "series" / "rows.json").write_text("{broken")
    (tmp_path / "series" / "log.json").write_text("{}")
    with pytest.raises(ConfigError, match="cannot be read"):
        SimulationLog.load(tmp_path / "series")
    for rows, message in ((4, "says 4 rows in rows.json, but the series t hold fewer"),
                          (-1, "it cannot be negative")):
        (tmp_path / "series" / "rows.json").write_text(f'{{"rows": {rows}}}')
        with pytest.raises(ConfigError, match=message):
            SimulationLog.load(tmp_path / "series")


@pytest.fixture(scope="module")
def saved_log(tmp_path_factory):
    """A short squat's log.npz and its streamed directory."""
    from qpforce import robots

    out = tmp_path_factory.mktemp("saved")
    robot = robots.load("model1")
    simulate(robot, make_scenario("squat"), solvers.make("pinv"), 0.01).save_npz(out / "log.npz")
    simulate(robot, make_scenario("squat"), solvers.make("pinv"), 0.01, log_dir=out / "series")
    return out


def test_a_log_npz_whose_compressed_bytes_are_damaged_is_refused(saved_log, tmp_path):
    """A log.npz with bytes overwritten inside a compressed series (a bad copy, a bad disk)
    raised zlib.error from its first read: the archive's own checks pass until then."""
    import struct
    import zipfile

    from qpforce import ConfigError, SimulationLog

    data = bytearray((saved_log / "log.npz").read_bytes())
    first = zipfile.ZipFile(saved_log / "log.npz").infolist()[0]
    name_len, extra_len = struct.unpack("<HH", data[first.header_offset + 26:
                                                     first.header_offset + 30])
    start = first.header_offset + 30 + name_len + extra_len  # the member's deflated bytes
    data[start] = 0xFF  # block type 3: reserved, "invalid block type"
    (tmp_path / "log.npz").write_bytes(bytes(data))
    with pytest.raises(ConfigError, match="is not a log.npz written by SimulationLog.save_npz "
                                          "\\(error: Error -3 while decompressing data: "
                                          "invalid block type\\)"):
        SimulationLog.load(tmp_path / "log.npz")


def _npz_with(path, target, **changes):
    """``path``'s log.npz with its metadata's ``changes`` (a value of None: the field
    removed), written at ``target``."""
    import json

    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays["log_json"]))
    meta.update(changes)
    arrays["log_json"] = np.array(json.dumps(meta))
    np.savez(target, **arrays)
    return target


@pytest.mark.parametrize(("field", "value", "message"), [
    ("dt_s", "abc", "dt_s must be the control tick, a finite number > 0"),
    ("dt_s", -1.0, "dt_s must be the control tick"),
    ("counters", [1], "counters must be an object of integer counts"),
    ("plant_mu", "x", "plant_mu must be null .* or a number > 0"),
    ("fell", "yes", "fell must be true or false"),
    ("fall_cause", "bogus", "fall_cause must be null or one of low-com"),
    ("groups", "left_foot", "groups must be a list of contact group names"),
])
def test_a_logs_metadata_of_the_wrong_kind_is_refused_at_load(saved_log, tmp_path, field,
                                                              value, message):
    """A log whose fields are not of their kind (another program's, edited by hand) is
    refused naming the field: it loaded, and the metrics failed with numpy's TypeError, or
    gave a negative duration."""
    from qpforce import ConfigError, SimulationLog

    bad = _npz_with(saved_log / "log.npz", tmp_path / "log.npz", **{field: value})
    with pytest.raises(ConfigError, match=f"is not a SimulationLog's: {message}"):
        SimulationLog.load(bad)


def test_a_logs_series_missing_or_of_another_shape_are_refused_at_load(saved_log, tmp_path):
    """A log.npz lacking a series, or one of another length or per-tick shape (another
    layout, an edited file), is refused naming the series: it loaded, and the metrics failed
    with a KeyError or numpy's broadcasting error."""
    from qpforce import ConfigError, SimulationLog

    with np.load(saved_log / "log.npz") as data:
        arrays = {k: data[k] for k in data.files}
    cases = [({"com": None}, "it lacks the series com"),
             ({"t": None}, "it lacks the series t"),
             ({"com": arrays["com"][:4]}, r"the series com has shape \(4, 3\), a run writes 10"),
             ({"com": arrays["com"][:, :2]}, r"com has shape \(10, 2\).*\(3 a tick\)"),
             ({"torques": arrays["torques"][:, :3]}, r"torques has shape \(10, 3\)"),
             ({"t": np.zeros((10, 2))}, r"the series t has shape \(10, 2\).*one value a tick"),
             ({"com": np.full((10, 3), "x")}, "the series com holds <U1 values, not numbers")]
    for changes, message in cases:
        edited = {k: v for k, v in {**arrays, **changes}.items() if v is not None}
        np.savez(tmp_path / "log.npz", **edited)
        with pytest.raises(ConfigError, match=message):
            SimulationLog.load(tmp_path / "log.npz")
    np.savez(tmp_path / "log.npz", **{k: v for k, v in arrays.items()
                                       if k not in ("loop_time_us", "kinematics_time_us")})
    assert SimulationLog.load(tmp_path / "log.npz").n == 10  # the optional timings


def test_a_streamed_logs_files_of_the_wrong_kind_are_refused(saved_log, tmp_path):
    import shutil

    from qpforce import ConfigError, SimulationLog

    series = shutil.copytree(saved_log / "series", tmp_path / "series")
    assert SimulationLog.load(series).n == 10
    for rows in ("3.7", "true", '"3"'):
        (series / "rows.json").write_text(f'{{"rows": {rows}}}')
        with pytest.raises(ConfigError, match="rows must be an integer count of ticks"):
            SimulationLog.load(series)
    (series / "rows.json").write_text('{"rows": 10}')
    (series / "log.json").write_text("[1]")
    with pytest.raises(ConfigError, match="log.json must hold a JSON object"):
        SimulationLog.load(series)


def test_a_run_with_the_feet_never_on_the_ground_completes(model1):
    """The robot starts 0.2 m above the floor (the floor lowered under it): no tick has a
    measured ZMP, the log's margins are empty rather than a crash."""
    from qpforce.sim.variations import PlantVariation

    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05,
                   variation=PlantVariation(step_height_m=-0.2, step_x_m=-5.0))
    assert log.n == 50 and not log["zmp_inside"].any()
    assert np.all(np.isnan(log["zmp_measured"])) and np.all(log["zmp_margin_m"] == 0.0)
    assert not log["foot_contact"].any()


@pytest.mark.parametrize("how", ["push", "mass"])
def test_a_diverging_plant_is_a_fall_with_finite_torques(model1, how):
    """A push of 1e300 N: the state leaves floating point, the run ends as a fall (not a
    crash in a factorization), the torques stay finite and the failed distributions are
    counted. A plant ten times heavier than its model (the largest scale taken) collapses
    under its weight: a fall too, with finite torques."""
    from qpforce.sim.plant import Push

    kwargs = {"pushes": [Push(0.01, (1e300, 0.0, 0.0), 0.01)]} if how == "push" \
        else {"plant_mass_scale": 10.0}
    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.5, **kwargs)
    assert log.fell
    assert np.all(np.isfinite(log["torques"]))
    if how == "push":
        assert log.counters["solver_failures"] > 0 or log.counters.get("simulation_diverged")


@pytest.mark.parametrize("scale", [1e300, 10.5, 0.05, 0.0, -1.0, float("nan")])
def test_a_plant_mass_scale_beyond_a_model_error_is_refused(model1, scale):
    """A plant 0.1-10 times its model's mass is a model error; 1e300 times is no robot, and is
    refused before the run (by simulate, the plant and a push study alike)."""
    from qpforce.comparisons.push_study import PushStudy
    from qpforce.errors import ConfigError
    from qpforce.sim.plant import MujocoPlant

    in_range = r"must be a finite number in \[0.1, 10\]"
    with pytest.raises(ConfigError, match="plant_mass_scale " + in_range):
        simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.01,
                 plant_mass_scale=scale)
    with pytest.raises(ConfigError, match="mass_scale " + in_range):
        MujocoPlant(model1, mass_scale=scale)
    with pytest.raises(ConfigError, match="plant_mass_scale must be a finite number"):
        PushStudy("squat", ("pinv",), plant_mass_scale=scale)


def test_a_floor_variation_on_the_corner_ground_is_refused_before_any_warning(model1):
    """A friction patch under the paper's conditions (the feet on the corner springs) is
    refused; simulate warned first that the squat never reaches the patch, a warning about
    a run that was not going to start."""
    import warnings

    from qpforce import ConfigError, PlantVariation

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ConfigError, match="under paper conditions the feet stand on "
                                              "spring-damper corners .* friction_patch_mu "
                                              "would change only MuJoCo's floor"):
            simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05,
                     conditions="paper", variation=PlantVariation(friction_patch_mu=0.3))


def test_a_log_too_large_for_the_machine_is_refused_before_the_run(model1, tmp_path):
    from qpforce.errors import ConfigError
    from qpforce.sim.loop import Recorder, log_bytes_per_tick
    from qpforce.sim.plant import MujocoPlant

    # the estimate is the recorder's own arrays: a 1 s run's table and group arrays
    recorder = Recorder(model1, MujocoPlant(model1), 1000)
    arrays = recorder._table.nbytes + sum(a.nbytes for a in recorder.s.values())
    assert arrays <= 1000 * log_bytes_per_tick(model1) <= 1.5 * arrays
    with pytest.raises(ConfigError, match="memory.*stream"):
        simulate(model1, make_scenario("squat"), solvers.make("pinv"), 1e8)
    with pytest.raises(ConfigError, match="free"):
        simulate(model1, make_scenario("squat"), solvers.make("pinv"), 1e12,
                 log_dir=tmp_path / "series")


def test_a_standing_robot_rolling_over_its_toes_has_fallen_before_it_lands(model1):
    """100 N x 0.1 s forward on the paper's compliant gains: the CoM creeps to the toes,
    hovers there and tips over them about 2.5 s after the push. The fall is the CoM's ground
    projection 5 cm beyond the soles (``tipped``), about 1 s before the CoM is down at half
    its height; the log, run on for 3 s after it, shows that it was one."""
    from qpforce.sim.loop import TIP_CHECK_TICKS, TIP_MARGIN_M
    from qpforce.sim.plant import Push

    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 6.0,
                   pushes=[Push(1.0, (100.0, 0.0, 0.0), 0.1)], stop_after_fall_s=3.0)
    assert log.fell and log.fall_cause == "tipped"
    com, t = log["com"], log["t"]
    low = np.flatnonzero(com[:, 2] < 0.5 * com[0, 2])
    assert len(low) and t[low[0]] > log.fall_time_s + 0.5  # it is on the floor later
    # at the fall the CoM is the margin beyond the soles' front sites, taken from MuJoCo at
    # the start (the feet have not slid: their centres moved less than 5 mm until then)
    import mujoco

    from qpforce.sim.plant import MujocoPlant

    plant = MujocoPlant(model1)
    plant.reset(*make_scenario("squat").initial_state(model1))
    mujoco.mj_forward(plant.model, plant.data)
    toes_x = max(plant.data.site(name).xpos[0] for name in model1.site_names)
    k = int(round(log.fall_time_s / log.dt_s))
    feet = log["foot_position"]
    assert np.abs(feet[k, :, :2] - feet[0, :, :2]).max() < 5e-3
    assert TIP_MARGIN_M < com[k, 0] - toes_x < TIP_MARGIN_M + 5e-3  # checked every 10 ms
    assert k % TIP_CHECK_TICKS == 0


def test_a_run_ending_while_the_robot_tips_is_a_fall(model1):
    """The same push, the run ended 0.1 s before the CoM is 5 cm beyond the toes: the capture
    point is already beyond them by more than that, so the run is a fall under way
    (``tipping-at-end``), not a robot standing; a walk, which may step, is judged by its
    CoM height and contacts only."""
    from qpforce.sim.plant import Push

    push = [Push(1.0, (100.0, 0.0, 0.0), 0.1)]
    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 3.6, pushes=push)
    assert log.fell and log.fall_cause == "tipping-at-end"
    assert log.fall_time_s == pytest.approx(3.6, abs=2e-3)
    standing = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 3.6)
    assert not standing.fell and standing.fall_cause is None
    assert make_scenario("driven-walk").steps and not make_scenario("reach").steps


def test_a_run_ending_with_the_robot_in_the_air_is_a_fall(model1):
    """A 100 kN push for 10 ms throws the squatting robot off the ground: at the end of a
    0.05 s run no foot touches it, the support is empty and its distance NaN, which no
    margin exceeds; it was reported upright. No support at the end is a fall under way."""
    from qpforce.sim.plant import Push

    log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05,
                   pushes=[Push(0.01, (1e5, 0.0, 0.0), 0.01)])
    assert not log["foot_contact"][-1].any()
    assert np.linalg.norm(log["com_velocity"][-1]) > 5.0
    assert log.fell and log.fall_cause == "tipping-at-end"


def test_a_walk_ending_while_it_topples_is_a_fall(model1):
    """Romeo's speed walk tips over sideways within its first second: at 1.0 s the pelvis is
    tilted 0.93 rad and the CoM comes down at 0.76 m/s (at 80 % of its height). A run cut
    there is a fall under way (``falling-at-end``), as the longer run confirms (low-com at
    1.12 s); an unpushed Model I walk that ends mid-stride is not one."""
    from qpforce import robots
    from qpforce.sim.loop import END_DESCENT_MPS, END_TILT_RAD

    romeo = robots.load("romeo")
    log = simulate(romeo, make_scenario("speed-walk"), solvers.make("pinv"), 1.0)
    assert log.fell and log.fall_cause == "falling-at-end"
    assert log.fall_time_s == pytest.approx(1.0, abs=2e-3)
    roll, pitch, _ = log["base_rpy"][-1]
    assert np.arccos(np.cos(roll) * np.cos(pitch)) > END_TILT_RAD
    assert log["com_velocity"][-1, 2] < -END_DESCENT_MPS
    longer = simulate(romeo, make_scenario("speed-walk"), solvers.make("pinv"), 1.3)
    assert longer.fell and longer.fall_cause == "low-com" and 1.0 < longer.fall_time_s < 1.3
    walk = simulate(model1, make_scenario("speed-walk", pushes=()), solvers.make("pinv"), 2.3)
    assert not walk.fell


def test_the_fall_detector_names_the_first_cause():
    """One cause per fall, the first tick's: the CoM low before a non-foot contact before
    tipping; tipping only for a detector with a margin; a NaN distance during the run is no
    tip (a tick not checked); the end of a run with the capture point beyond the margin, or
    with no support to measure it against (NaN), is a fall under way."""
    from qpforce.sim.loop import FallDetector, SimulationLog

    def log():
        return SimulationLog("s", "d", "r", [], [], 1e-3)

    for args, cause in (((0.3, True, 1.0), "low-com"), ((0.8, True, 1.0), "non-foot-contact"),
                        ((0.8, False, 1.0), "tipped"), ((float("nan"), False, 0.0), "low-com")):
        run = log()
        FallDetector(0.8, 0.5, tip_margin_m=0.05).update(run, 10, 0.01, *args)
        assert run.fell and run.fall_cause == cause and run.fall_time_s == 0.01
    for detector, beyond in ((FallDetector(0.8, 0.5), 1.0),
                             (FallDetector(0.8, 0.5, tip_margin_m=0.05), float("nan")),
                             (FallDetector(0.8, 0.5, tip_margin_m=0.05), 0.05)):
        run = log()
        assert not detector.update(run, 10, 0.01, 0.8, False, beyond) and not run.fell
    run, detector = log(), FallDetector(0.8, 0.5, tip_margin_m=0.05)
    detector.tipping_at_end(run, 3.0, 0.05)
    assert not run.fell
    detector.tipping_at_end(run, 3.0, 0.06)
    assert run.fell and run.fall_cause == "tipping-at-end" and run.fall_time_s == 3.0
    run = log()
    detector.tipping_at_end(run, 3.0, float("nan"))  # no foot on the ground at the end
    assert run.fell and run.fall_cause == "tipping-at-end"
    run = log()
    FallDetector(0.8, 0.5).tipping_at_end(run, 3.0, float("nan"))  # a walk: not this test
    assert not run.fell


def test_a_users_controller_has_its_torques_checked(model1):
    """A controller of one's own: NaN torques are applied as zeros and counted (the log and
    metrics stay finite: metrics.json was invalid JSON with a bare NaN); the wrong number of
    torques, or a controller missing part of the interface, is a ConfigError naming it."""
    import json

    from qpforce import compute_metrics
    from qpforce.errors import ConfigError

    class Broken(CountingController):
        def __init__(self, robot, result):
            super().__init__(robot)
            self.result = result

        def compute(self, state, reference):
            tau = super().compute(state, reference)
            return self.result(tau) if state.time_s >= 0.1 else tau

    squat = make_scenario("squat")
    with pytest.warns(UserWarning, match="non-finite torques"):
        log = simulate(model1, squat, None, 0.2,
                       controller=Broken(model1, lambda tau: np.full_like(tau, np.nan)))
    assert log.counters["nonfinite_torques"] == 100
    assert np.all(np.isfinite(log["torques"])) and np.all(log["torques"][100:] == 0.0)
    json.dumps(compute_metrics(log), allow_nan=False)
    with pytest.raises(ConfigError, match="must return 17 joint torques.*shape \\(3,\\)"):
        simulate(model1, squat, None, 0.2, controller=Broken(model1, lambda tau: tau[:3]))

    class NoKinematics:
        name = "bare"

        def compute(self, state, reference):
            return np.zeros(model1.n_joints)

    with pytest.raises(ConfigError, match="controller lacks kin, output, reference"):
        simulate(model1, squat, None, 0.2, controller=NoKinematics())


@pytest.mark.parametrize("kwargs, match", [
    ({"video": "a.mp4", "video_config": {"fps": 10}},
     r"video_config must be a qpforce.sim.video.VideoConfig, e.g. VideoConfig\(fps=10\)"),
    ({"video": 123}, r"video must be a file path \(str or os.PathLike\)"),
    ({"video": "DIR"}, "cannot write the video .*it is a directory"),
    ({"video": "a.gif"}, r"H.264 in one of .mp4"),
    ({"rerun": 5}, r"rerun must be a file path .*or 'spawn'"),
    ({"rerun": "DIR"}, "cannot write the recording .*it is a directory"),
    ({"rerun": "FILE/run.rrd"}, "its folder .* cannot be a directory, .* is a file"),
])
def test_video_and_rerun_arguments_are_checked_before_the_run(model1, tmp_path, monkeypatch,
                                                               kwargs, match):
    from qpforce.errors import ConfigError

    monkeypatch.chdir(tmp_path)  # a.mp4, a.gif: nothing written where the tests run
    (tmp_path / "FILE").write_text("")
    paths = {"DIR": str(tmp_path), "FILE/run.rrd": str(tmp_path / "FILE" / "run.rrd")}
    kwargs = {k: paths.get(v, v) if isinstance(v, str) else v for k, v in kwargs.items()}
    with pytest.raises(ConfigError, match=match):
        simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.05, **kwargs)
    assert not list(tmp_path.glob("*.mp4")) and not (tmp_path / "a.gif").exists()


def test_a_duration_between_ticks_is_rounded_with_a_warning(model1):
    """0.0104 s is 10.4 ticks of 1 ms: the run is 10 ticks, as before, and now says so; a
    whole number of ticks, even off by float rounding (0.1 * 3), runs without a word."""
    import warnings

    with pytest.warns(UserWarning, match=r"the duration 0.0104 s is not a whole number of "
                                         r"0.001 s ticks: the run is 0.01 s \(10 ticks\)"):
        log = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.0104)
    assert len(log.series["t"]) == 10
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.1 * 0.3)


def test_a_push_between_two_ticks_is_refused_and_a_partial_one_warned(model1):
    """A push of 0.1 ms at 1.2345 s covered no tick and was silently never applied; one of
    1.5 ms acts on one tick, half its impulse lost."""
    from qpforce import ConfigError, Push

    squat = make_scenario("squat")
    with pytest.raises(ConfigError, match="lies between two control ticks"):
        simulate(model1, squat, solvers.make("pinv"), 0.01,
                 pushes=[Push(0.0025, (100.0, 0.0, 0.0), 0.0001)])
    with pytest.warns(UserWarning, match=r"acts on 1 control tick\(s\).*impulse is \(0.1, 0, 0\)"):
        simulate(model1, squat, solvers.make("pinv"), 0.01,
                 pushes=[Push(0.0025, (100.0, 0.0, 0.0), 0.0015)])


def test_a_push_far_beyond_the_robots_weight_is_warned_of(model1):
    """``--push 0.5:1e12,0,0:0.1`` ran, MuJoCo diverged at the push's first tick and the run
    ended before it logged the push, without a word on its size; a push beyond 20 times the
    robot's weight is warned of, the paper's 1500 N is not."""
    import warnings

    from qpforce.sim.plant import Push

    squat = make_scenario("squat")
    with pytest.warns(UserWarning, match=r"the push at 0.05 s is 1e\+12 N, 1.36e\+09 times "
                                         r"the robot's weight \(735.\d N"):
        simulate(model1, squat, solvers.make("pinv"), 0.1,
                 pushes=[Push(0.05, (1e12, 0.0, 0.0), 0.01)])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        simulate(model1, squat, solvers.make("pinv"), 0.06,
                 pushes=[Push(0.05, (1500.0, 0.0, 0.0), 0.01)])
    assert not [w for w in caught if "times the robot's weight" in str(w.message)]
