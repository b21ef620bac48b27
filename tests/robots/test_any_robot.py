"""Any humanoid from its model file and a TOML description: the public Unitree G1 (URDF from
the PyPI package example-robot-data, converted offline) and a user's own MJCF."""

import shutil

import numpy as np
import pytest

from qpforce import ModelError, robots, simulate, solvers
from qpforce.analysis.metrics import compute_metrics
from qpforce.robots.spec import models_dir
from qpforce.scenarios import make_scenario


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv("QPFORCE_CACHE", str(tmp_path / "cache"))


@pytest.mark.parametrize("distributor", ["pinv", "qp-pyramid/daqp"])
def test_public_g1_balances_through_the_squat(distributor):
    g1 = robots.load("g1")
    assert g1.n_joints == 29 and 30.0 < g1.mass_kg < 40.0
    log = simulate(g1, make_scenario("squat"), solvers.make(distributor), 8.0)
    m = compute_metrics(log)
    assert not m["fell"]
    for axis in "xyz":
        assert m["com_rms_m"][axis] <= 0.015, m["com_rms_m"]
    assert m["torso_rms_rad"] <= 0.03 and m["zmp_inside_fraction"] == 1.0
    assert np.ptp(log["com"][3000:, 2]) > 0.07  # it squatted 8 cm peak to peak
    # measured contact forces (MuJoCo) equal the commanded ones while standing still
    cmd, meas = log["forces_commanded"][200:450], log["forces_measured"][200:450]
    assert np.abs(cmd - meas).max() < 0.02 * g1.mass_kg * 9.81


MODEL1_DESCRIPTION = """
name = "my_biped"
base_body = "pelvis"
torso_body = "torso"
torso_joints = ["waist_yaw", "waist_roll", "waist_pitch"]
nominal_com_height_m = 0.80
[feet.left_foot]
body = "l_foot"
corners = [[0.1, 0.05, -0.06], [0.1, -0.05, -0.06], [-0.05, -0.05, -0.06], [-0.05, 0.05, -0.06]]
sagittal = ["l_hip_pitch", "l_knee", "l_ankle_pitch"]
[feet.right_foot]
body = "r_foot"
corners = [[0.1, -0.05, -0.06], [0.1, 0.05, -0.06], [-0.05, 0.05, -0.06], [-0.05, -0.05, -0.06]]
sagittal = ["r_hip_pitch", "r_knee", "r_ankle_pitch"]
[damping_Nms]
"waist" = 8.0
"*" = 2.0
"""


def test_users_mjcf_with_a_sidecar_description_runs_the_squat(tmp_path):
    model = tmp_path / "my_biped.xml"
    shutil.copy(models_dir() / "model1.xml", model)
    (tmp_path / "my_biped.qpforce.toml").write_text(MODEL1_DESCRIPTION)
    robot = robots.load(str(model))
    assert robot.spec.name == "my_biped" and robot.n_joints == 17
    assert robot.site_names[:2] == ["left_foot_corner0", "left_foot_corner1"]
    log = simulate(robot, make_scenario("squat"), solvers.make("pinv"), 3.0)
    m = compute_metrics(log)
    assert not m["fell"] and m["com_rms_m"]["z"] < 0.015


@pytest.mark.parametrize("change, match", [
    (lambda d: "colour = 'red'\n" + d, "unknown keys \\['colour'\\]"),
    (lambda d: d.replace('base_body = "pelvis"', 'base_body = "hips"'), "base_body 'hips'"),
    (lambda d: d.replace('body = "l_foot"', 'body = "l_sock"'), "contact body 'l_sock'"),
    # a torso body not in the model: reported as a missing contact site of the plant MJCF
    (lambda d: d.replace('torso_body = "torso"', 'torso_body = "nosuch"'),
     "torso_body 'nosuch' is not a body of my_biped.xml; give one of its bodies: pelvis, "
     "waist_yaw_link, .*, \\.\\.\\.$"),
    (lambda d: d.replace('sagittal = ["l_hip_pitch", "l_knee", "l_ankle_pitch"]', ""),
     "sagittal must list"),
    (lambda d: d.replace("[[0.1, 0.05, -0.06],", "[[0.1, 0.05],"), "corners must be"),
    # a hand's sagittal joints were read and ignored
    (lambda d: d + '[hands.left_hand]\nbody = "torso"\ncorners = [[0, 0, 0], [0.1, 0, 0], '
               '[0, 0.1, 0]]\nsagittal = ["l_hip_pitch", "l_knee", "l_ankle_pitch"]\n',
     "\\[hands.left_hand\\] takes no sagittal"),
    # a hand of one corner, or of corners on a line, loaded: a contact the hand turns about
    (lambda d: d + '[hands.left_hand]\nbody = "torso"\ncorners = [[0.1, 0.2, 0.3]]\n',
     "\\[hands.left_hand\\].corners span no area \\(fewer than 3, or they coincide or lie "
     "on a line\\): a contact surface needs at least 3 corners around it.*hold the hand from "
     "turning about it\\); got 1: \\[\\[0.1, 0.2, 0.3\\]\\]"),
    (lambda d: d + '[hands.left_hand]\nbody = "torso"\ncorners = [[0, 0, 0], [0, 0.05, 0], '
               '[0, 0.1, 0]]\n', "\\[hands.left_hand\\].corners span no area.*got 3:"),
    (lambda d: d.replace("[[0.1, 0.05, -0.06], [0.1, -0.05, -0.06], [-0.05, -0.05, -0.06], "
                         "[-0.05, 0.05, -0.06]]", "[[0.1, 0.05, -0.06], [0.1, -0.05, -0.06]]"),
     "\\[feet.left_foot\\].corners span no area.*hold the foot from turning"),
    # true/false read as 1/0: a corner 1 m away that loaded and only robot check refused
    (lambda d: d.replace("[[0.1, 0.05, -0.06],", "[[true, 0.05, -0.06],"),
     "corners must be a list of \\[x, y, z\\] points .*got \\[\\[True, 0.05"),
    (lambda d: d.replace('name = "my_biped"', ""), "missing required keys \\['name'\\]"),
    # a group of each kind with one name: MuJoCo's repeated-site ValueError
    (lambda d: d + '[hands.left_foot]\nbody = "torso"\ncorners = [[0.1, 0.2, 0.3], '
               '[0.1, -0.2, 0.3], [0.2, 0, 0.3]]\n',
     "\\[hands.left_foot\\] has the name of a foot; give each contact group its own name"),
    # the world body as the base: an AttributeError on its parent
    (lambda d: d.replace('base_body = "pelvis"', 'base_body = "world"'),
     "base_body 'world' is MuJoCo's world body itself; give the robot's floating base"),
    (lambda d: d + "\n= = =\n", "not valid TOML"),
    (lambda d: d.replace("[feet.left_foot]", "[feet.lfoot]"),
     "feet must be the tables \\[feet.left_foot\\] and \\[feet.right_foot\\].*feet.lfoot"),
    (lambda d: d[:d.index("[feet.left_foot]")] + "feet = {}\n" + d[d.index("[damping_Nms]"):],
     "\\[feet\\] needs at least one foot"),
    (lambda d: d.replace('body = "r_foot"', 'body = "l_foot"'),
     "contact groups \\['left_foot', 'right_foot'\\] name the same body 'l_foot'"),
    (lambda d: 'gains = "soft"\n' + d,
     "gains must be a gain preset, one of \\['paper', 'stiff'\\]"),
    (lambda d: 'forward_axis = "-x"\n' + d, "forward_axis is for URDF models"),
    (lambda d: d.replace('body = "l_foot"', 'body = "l_foot"\ncheck_corners = 1'),
     "check_corners must be true or false"),
    (lambda d: d.replace('sagittal = ["l_hip_pitch", "l_knee", "l_ankle_pitch"]',
                         'sagittal = ["l_hip_roll", "l_knee", "l_ankle_pitch"]'),
     "sagittal joint 'l_hip_roll' of left_foot turns about .* not about the lateral axis y"),
    # joints of another branch or twice: they loaded, and the torso PD drove a knee, the
    # checks' postures bent the other leg
    (lambda d: d.replace('torso_joints = ["waist_yaw", "waist_roll", "waist_pitch"]',
                         'torso_joints = ["waist_pitch", "l_knee"]'),
     "torso joint.*l_knee not on the chain from the base to the torso body 'torso', whose "
     "joints are \\['waist_yaw', 'waist_roll', 'waist_pitch'\\]"),
    (lambda d: d.replace('torso_joints = ["waist_yaw", "waist_roll", "waist_pitch"]',
                         'torso_joints = ["waist_pitch", "waist_pitch"]'),
     "torso joint.* list waist_pitch more than once"),
    (lambda d: d.replace('torso_body = "torso"', 'torso_body = "l_foot"'),
     "waist_yaw, waist_roll, waist_pitch not on the chain from the base to the torso body "
     "'l_foot'"),
    (lambda d: d.replace('sagittal = ["l_hip_pitch", "l_knee", "l_ankle_pitch"]',
                         'sagittal = ["r_hip_pitch", "r_knee", "r_ankle_pitch"]', 1),
     "the sagittal joints of left_foot: r_hip_pitch, r_knee, r_ankle_pitch not on the chain "
     "from the base to its contact body 'l_foot'"),
    (lambda d: d.replace('sagittal = ["l_hip_pitch", "l_knee", "l_ankle_pitch"]',
                         'sagittal = ["l_hip_pitch", "l_knee", "l_knee"]'),
     "the sagittal joints of left_foot list l_knee more than once"),
    # the chain given foot first: the posture bent the ankle as a hip, robot check then said
    # no height could be reached, the straight-leg height's neighbour suggested
    (lambda d: d.replace('sagittal = ["l_hip_pitch", "l_knee", "l_ankle_pitch"]',
                         'sagittal = ["l_ankle_pitch", "l_knee", "l_hip_pitch"]'),
     "the sagittal joints of left_foot must be the hip pitch, knee and ankle pitch in that "
     "order \\(from the base down\\), got \\['l_ankle_pitch', 'l_knee', 'l_hip_pitch'\\]; "
     "give \\['l_hip_pitch', 'l_knee', 'l_ankle_pitch'\\]"),
    # a friction --mu refuses (0: no cone; 100: the feet sink), and a number for a table
    (lambda d: "friction = 0\n" + d, "friction must be a number in \\(0, 5\\]"),
    (lambda d: "friction = 100\n" + d, "friction must be a number in \\(0, 5\\].*got 100"),
    (lambda d: "compiler = 5\n" + d, "compiler must be a table \\[compiler\\]"),
    # MuJoCo's bindings took true as a 1 kg boundmass, and inf wrote a plant MJCF that
    # MuJoCo then refused to load (its bare ValueError)
    (lambda d: d + "\n[compiler]\nboundmass = true\n",
     "\\[compiler\\] boundmass must be a finite number \\(MuJoCo's float\\), got True"),
    (lambda d: d + "\n[compiler]\nboundmass = inf\n", "boundmass must be a finite number"),
    (lambda d: d + "\n[compiler]\nbalanceinertia = 1\n", "balanceinertia must be true or false"),
    # corner spheres as large as the sole: no corners (5 m loaded and passed robot check)
    (lambda d: "contact_radius_m = 5\n" + d, "contact_radius_m = 5 m is not under half"),
])
def test_bad_descriptions_are_clear_errors(tmp_path, change, match):
    model = tmp_path / "my_biped.xml"
    shutil.copy(models_dir() / "model1.xml", model)
    (tmp_path / "my_biped.qpforce.toml").write_text(change(MODEL1_DESCRIPTION))
    with pytest.raises(ModelError, match=match):
        robots.load(str(model))


@pytest.mark.parametrize("name", ["../escaped", "sub/dir", "back\\\\slash", ".hidden", "tab\\t"])
def test_a_robot_name_that_is_no_plain_name_is_refused(tmp_path, name):
    """The description's name names the plant MJCF in the cache: "../escaped" wrote the MJCF
    beside the cache folder, "sub/dir" into a folder of it."""
    model = tmp_path / "my_biped.xml"
    shutil.copy(models_dir() / "model1.xml", model)
    (tmp_path / "my_biped.qpforce.toml").write_text(
        MODEL1_DESCRIPTION.replace('name = "my_biped"', f'name = "{name}"'))
    with pytest.raises(ModelError, match="name must be a plain name without '/'"):
        robots.load(str(model))
    assert sorted(p.name for p in tmp_path.rglob("*.xml")) == ["my_biped.xml"]


def test_a_description_that_is_not_utf8_text_is_a_clear_error(tmp_path):
    """A description in Latin-1 (or any binary file named .toml) raised UnicodeDecodeError."""
    description = tmp_path / "r.toml"
    description.write_bytes(MODEL1_DESCRIPTION.replace("my_biped", "m\xfcller").encode("latin-1"))
    with pytest.raises(ModelError, match="r.toml: not a TOML description: not UTF-8 text "
                                         "\\(byte 10 is b'\\\\xfc'\\)"):
        robots.load(str(description))


def test_missing_files_and_packages_are_clear_errors(tmp_path):
    with pytest.raises(ModelError, match="robot model not found: .*nothing.xml"):
        robots.load(str(tmp_path / "nothing.xml"))
    (tmp_path / "r.toml").write_text('model = "package:no-such-dist:x"\n' + MODEL1_DESCRIPTION)
    with pytest.raises(ModelError, match="pip install no-such-dist"):
        robots.load(str(tmp_path / "r.toml"))


@pytest.mark.parametrize("text", ["<mujoco><bad", ""])
def test_a_model_mujoco_cannot_parse_is_a_clear_error(tmp_path, text):
    model = tmp_path / "my_biped.xml"
    model.write_text(text)
    (tmp_path / "my_biped.qpforce.toml").write_text(MODEL1_DESCRIPTION)
    with pytest.raises(ModelError, match="my_biped.xml is not a model MuJoCo can read"):
        robots.load(str(model))


def test_urdf_without_effort_limits_asks_for_torque_limits(tmp_path):
    urdf = tmp_path / "two_link.urdf"
    urdf.write_text("""<robot name="two_link">
  <link name="base"><inertial><mass value="5"/><inertia ixx="0.1" iyy="0.1" izz="0.1"
    ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="foot"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01"
    ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="knee" type="revolute"><parent link="base"/><child link="foot"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="0" velocity="1"/></joint>
</robot>""")
    (tmp_path / "two_link.qpforce.toml").write_text("""
name = "two_link"
base_body = "base"
torso_body = "base"
torso_joints = []
[feet.left_foot]
body = "foot"
corners = [[0.1, 0.05, 0], [0.1, -0.05, 0], [-0.05, 0, 0]]
sagittal = ["knee", "knee", "knee"]
""")
    with pytest.raises(ModelError, match="torque_limits_Nm"):
        robots.load(str(urdf))


def test_cli_runs_a_described_robot_and_reports_bad_ones(tmp_path, capsys):
    from qpforce.cli import main

    model = tmp_path / "my_biped.xml"
    shutil.copy(models_dir() / "model1.xml", model)
    (tmp_path / "my_biped.qpforce.toml").write_text(MODEL1_DESCRIPTION)
    out = tmp_path / "run"
    assert main(["run", "squat", "--robot", str(model), "--duration", "0.3", "--quiet",
                 "--out", str(out)]) == 0
    assert '"robot": "my_biped"' in (out / "metrics.json").read_text()
    assert main(["run", "squat", "--robot", str(tmp_path / "missing.xml"), "--duration",
                 "0.3", "--quiet", "--out", str(out)]) == 2
    assert "robot model not found" in capsys.readouterr().err
