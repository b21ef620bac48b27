"""Published URDFs: meshes in folders, repeated base names, COLLADA, bad inertias; Talos and
Romeo straight from example-robot-data."""

import textwrap
import warnings

import mujoco
import numpy as np
import pytest

from qpforce import ConfigError, ModelError, compute_metrics, robots, solvers
from qpforce.robots.description import load_description
from qpforce.robots.urdf_assets import prepare_urdf
from qpforce.scenarios import make_scenario
from qpforce.sim.loop import simulate

trimesh = pytest.importorskip("trimesh")


def _link(name: str, mesh: str, parent: str | None, inertia: str = "0.01 0.01 0.01") -> str:
    ixx, iyy, izz = inertia.split()
    joint = "" if parent is None else f"""
      <joint name="{name}_joint" type="revolute"><parent link="{parent}"/><child link="{name}"/>
        <origin xyz="0 0 -0.3"/><axis xyz="0 1 0"/><limit effort="50" lower="-1" upper="1"
        velocity="5"/></joint>"""
    return f"""
      <link name="{name}"><inertial><mass value="1"/><origin xyz="0 0 0"/>
        <inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="0" ixz="0" iyz="0"/></inertial>
        <collision><geometry><mesh filename="{mesh}"/></geometry></collision></link>{joint}"""


@pytest.fixture
def package(tmp_path, monkeypatch):
    """A ROS-style package "toy" with meshes in two folders, one base name twice, one .dae."""
    root = tmp_path / "ws" / "toy"
    for folder, size in (("torso", 0.2), ("gripper", 0.05)):
        (root / "meshes" / folder).mkdir(parents=True)
        trimesh.creation.box(extents=[size] * 3).export(root / "meshes" / folder / "base_link.STL")
    trimesh.creation.icosphere(radius=0.04).export(root / "meshes" / "foot.dae")
    (root / "urdf").mkdir()
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "ws"))
    return root


def _write_urdf(root, inertia="0.01 0.01 0.01"):
    urdf = root / "urdf" / "toy.urdf"
    urdf.write_text(f"""<robot name="toy">
      {_link("base", "package://toy/meshes/torso/base_link.STL", None)}
      {_link("hand", "package://toy/meshes/gripper/base_link.STL", "base", inertia)}
      {_link("foot", "../meshes/foot.dae", "hand")}
    </robot>""")
    return urdf


def test_meshes_keep_their_folders_and_collada_is_converted(package, tmp_path):
    urdf, folder = prepare_urdf(_write_urdf(package), tmp_path / "cache")
    spec = mujoco.MjSpec.from_file(str(urdf))
    spec.meshdir = str(folder)
    model = spec.compile()
    assert model.nmesh == 3
    sizes = sorted(float(np.ptp(model.mesh_vert[model.mesh_vertadr[i]:model.mesh_vertadr[i]
                                                + model.mesh_vertnum[i]], axis=0).max())
                   for i in range(model.nmesh))
    # the two base_link.STL are two meshes (0.05 and 0.2 m boxes), the .dae a 0.08 m sphere
    assert sizes == pytest.approx([0.05, 0.08, 0.2], abs=2e-3)


def test_a_text_stl_is_converted_to_a_binary_one(package, tmp_path):
    """MuJoCo reads binary STL only; a text STL (as example-robot-data's simple humanoid's)
    becomes a binary one of the same geometry."""
    box = trimesh.creation.box(extents=[0.3, 0.2, 0.1])
    text = package / "meshes" / "torso" / "base_link.STL"
    text.write_bytes(box.export(file_type="stl_ascii").encode())
    assert text.read_bytes().startswith(b"solid")
    urdf, folder = prepare_urdf(_write_urdf(package), tmp_path / "cache")
    spec = mujoco.MjSpec.from_file(str(urdf))
    spec.meshdir = str(folder)
    model = spec.compile()
    extents = [np.ptp(model.mesh_vert[model.mesh_vertadr[i]:model.mesh_vertadr[i]
                                      + model.mesh_vertnum[i]], axis=0)
               for i in range(model.nmesh)]
    assert any(np.allclose(sorted(e), [0.1, 0.2, 0.3], atol=1e-6) for e in extents)


def test_init_drafts_torque_limits_for_joints_without_effort(tmp_path):
    from qpforce.robots.init import _joints_without_effort

    urdf = tmp_path / "r.urdf"
    urdf.write_text("""<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
      <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
        <limit effort="40" lower="-1" upper="1" velocity="1"/></joint>
      <joint name="finger" type="revolute"><parent link="b"/><child link="c"/>
        <limit lower="-1" upper="1" velocity="1"/></joint></robot>""")
    assert _joints_without_effort(urdf) == ["finger"]


def test_xml_that_is_not_a_urdf_is_a_model_error(tmp_path, capsys):
    """Well-formed XML whose root is not <robot> (an MJCF, a typo'd file): a ModelError
    naming the root element, for robot init and for a description's model alike (init
    raised MuJoCo's bare ValueError "Unrecognized XML model type")."""
    from qpforce.cli import main
    from qpforce.robots.urdf_assets import read_urdf

    urdf = tmp_path / "foo.urdf"
    urdf.write_text("<foo/>")
    with pytest.raises(ModelError, match=r"foo.urdf is not a URDF: its root element is <foo>"):
        read_urdf(urdf)
    assert main(["robot", "init", str(urdf), "--out", str(tmp_path / "foo.toml")]) == 2
    assert "a URDF's is <robot>" in capsys.readouterr().err


def test_a_negative_mass_in_a_urdf_is_a_model_error(tmp_path):
    """A link of mass -1 kg: robot init's draft (MuJoCo's boundmass in its [compiler] table)
    raised it to 1e-4 kg without a word and the draft's robot check passed; now read_urdf
    refuses it, naming the links. A massless link (0) stays fine."""
    from qpforce.robots.init import draft_description
    from qpforce.robots.urdf_assets import read_urdf

    urdf = tmp_path / "r.urdf"
    link = ('<link name="{0}"><inertial><mass value="{1}"/><inertia ixx="0.01" iyy="0.01" '
            'izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>')
    joints = "".join(f'<joint name="{child}_joint" type="fixed"><parent link="base"/><child '
                     f'link="{child}"/></joint>' for child in ("foot", "sensor"))
    urdf.write_text(f'<robot name="r">{link.format("base", 5)}{link.format("foot", -1)}'
                    f'{link.format("sensor", 0)}{joints}</robot>')
    with pytest.raises(ModelError, match=r"r.urdf: the mass of link\(s\) foot \('-1'\) is not "
                                         r"a finite number >= 0"):
        read_urdf(urdf)
    with pytest.raises(ModelError, match="the mass of link"):
        draft_description(urdf, tmp_path / "cache")
    urdf.write_text(urdf.read_text().replace('value="-1"', 'value="1"'))
    assert read_urdf(urdf).getroot().tag == "robot"


_TWO_LINKS = """<robot name="r">
  <link name="base"><inertial><mass value="5"/><inertia ixx="0.1" iyy="0.1" izz="0.1"
    ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="shank"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01"
    ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.1 0.1 0.3"/></geometry></collision></link>
  <joint name="knee" type="revolute"><parent link="base"/><child link="shank"/>
    <origin xyz="0 0 -0.3"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="2" effort="100" velocity="10"/></joint>
</robot>"""


@pytest.mark.parametrize("old, new, match", [
    # MuJoCo's URDF import raised a bare ValueError ("repeated URDF name: ", "bad format in
    # attribute", "URDF joint parent or child missing", "URDF body not found")
    ('<link name="shank">', '<link name="base">', "link name.*'base' given more than once"),
    ('<box size="0.1 0.1 0.3"/>', '<box size="0.1 0.1 0.3m"/>',
     "link 'shank': <box size=\"0.1 0.1 0.3m\"> must be 3 finite numbers"),
    ('ixx="0.01"', 'ixx="abc"', "link 'shank': <inertia ixx=\"abc\"> must be 1 finite"),
    ('<origin xyz="0 0 -0.3"/>', '<origin xyz="0 0 nan"/>', "joint 'knee': <origin xyz"),
    ('<child link="shank"/>', '<child link="shin"/>',
     "joint 'knee': its <child link=...> 'shin' is not a link"),
    ('</robot>', '<joint name="loop" type="fixed"><parent link="shank"/><child link="base"/>'
     '</joint></robot>', "the joints close a loop and there is no root link"),
    # taken silently: a repeated joint lost its name (the draft's sagittal list had ""), a
    # zero axis, lower above upper (robot check called it a posture past a limit)
    ('</robot>', '<link name="foot"/><joint name="knee" type="fixed"><parent link="shank"/>'
     '<child link="foot"/></joint></robot>', "joint name.*'knee' given more than once"),
    ('<axis xyz="0 1 0"/>', '<axis xyz="0 0 0"/>', "joint 'knee': its <axis xyz=\"0 0 0\"> is "
     "zero"),
    ('lower="0" upper="2"', 'lower="2" upper="0"',
     "joint 'knee': its <limit lower=\"2\" upper=\"0\"> has lower above upper; swap them"),
])
def test_a_malformed_urdf_is_a_model_error_naming_the_element(tmp_path, old, new, match):
    from qpforce.robots.init import draft_description

    assert old in _TWO_LINKS
    urdf = tmp_path / "r.urdf"
    urdf.write_text(_TWO_LINKS.replace(old, new, 1))
    with pytest.raises(ModelError, match=match):
        draft_description(urdf, tmp_path / "cache")


def test_a_urdf_of_no_link_or_of_two_trees_is_a_model_error_naming_them(tmp_path):
    """robot init said "expected one root link, found 2" without naming them, and "found
    0" for a URDF with no link at all, and "found 0: ;" for one of the world link alone
    (MuJoCo's world body, no robot). A world link holding two trees is two roots."""
    from qpforce.robots.init import draft_description
    from qpforce.robots.urdf_assets import read_urdf

    urdf = tmp_path / "r.urdf"
    urdf.write_text('<robot name="r"/>')
    with pytest.raises(ModelError, match="r.urdf: the URDF has no <link>"):
        draft_description(urdf, tmp_path / "cache")
    urdf.write_text('<robot name="r"><link name="world"/></robot>')
    for read in (lambda: draft_description(urdf, tmp_path / "cache"), lambda: read_urdf(urdf)):
        with pytest.raises(ModelError, match="r.urdf: the URDF has no <link> but 'world' "
                                             "\\(MuJoCo's world body\\): nothing to build"):
            read()
    urdf.write_text(_TWO_LINKS.replace("</robot>", (
        '<link name="world"/><joint name="free" type="floating"><parent link="world"/>'
        '<child link="base"/></joint><link name="stray"/><joint name="fix" type="fixed">'
        '<parent link="world"/><child link="stray"/></joint></robot>')))
    with pytest.raises(ModelError, match="r.urdf: expected one root link \\(the floating "
                                         "base\\), found 2: base, stray; a robot is one tree"):
        draft_description(urdf, tmp_path / "cache")  # the world's bodies, as MuJoCo builds
    urdf.write_text(_TWO_LINKS.replace("</robot>", '<link name="stray"/></robot>'))
    with pytest.raises(ModelError, match="expected one root link \\(the floating base\\), "
                                         "found 2: base, stray; a robot is one tree"):
        draft_description(urdf, tmp_path / "cache")
    with pytest.raises(ModelError, match="r.urdf: expected one root link .* found 2: base, "
                                         "stray"):
        read_urdf(urdf)  # every reader of the URDF: a description's load too


@pytest.mark.parametrize("name, text", [
    ("r.urdf", _TWO_LINKS.replace('<robot name="r">', '<robot name="r" xmlns:xacro='
                                  '"http://wiki.ros.org/xacro"><xacro:property name="l" '
                                  'value="0.3"/>')),
    ("r.urdf", _TWO_LINKS.replace('xyz="0 0 -0.3"', 'xyz="0 0 ${-l}"')),
    ("r.urdf.xacro", _TWO_LINKS),
])
def test_a_xacro_file_is_a_model_error_saying_to_expand_it(tmp_path, name, text):
    """A ROS package's robot.urdf.xacro, or a URDF that still holds xacro: "needs a .urdf
    file", or a number that is not one."""
    from qpforce.robots.init import draft_description

    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(ModelError, match=r"xacro file.*expand it first, e\.g\. xacro "):
        draft_description(path, tmp_path / "cache")


def test_a_missing_mesh_names_where_it_looked(package, tmp_path):
    urdf = _write_urdf(package)
    urdf.write_text(urdf.read_text().replace("foot.dae", "nofoot.dae"))
    with pytest.raises(ModelError, match="nofoot.dae' not found; looked in"):
        prepare_urdf(urdf, tmp_path / "cache")


def _description(package, tmp_path, extra=""):
    desc = tmp_path / "toy.toml"
    desc.write_text(textwrap.dedent(f"""
        name = "toy"
        model = "{package / 'urdf' / 'toy.urdf'}"
        base_body = "base"
        torso_body = "base"
        torso_joints = []
        {extra}
        [feet.left_foot]
        body = "foot"
        corners = [[0.05, 0.03, -0.04], [0.05, -0.03, -0.04], [-0.05, -0.03, -0.04]]
        sagittal = ["hand_joint", "hand_joint", "foot_joint"]
        [torque_limits_Nm]
        "*" = 10
        """))
    return desc


def test_an_inertia_mujoco_rejects_is_balanced_with_a_warning_naming_the_link(
        package, tmp_path, monkeypatch):
    monkeypatch.setenv("QPFORCE_CACHE", str(tmp_path / "cache"))
    _write_urdf(package, inertia="0.001 0.001 0.01")  # 0.001 + 0.001 < 0.01
    with pytest.warns(UserWarning, match="inertias of hand violate A \\+ B >= C"):
        load_description(_description(package, tmp_path))


def test_compiler_options_from_the_description(package, tmp_path, monkeypatch):
    monkeypatch.setenv("QPFORCE_CACHE", str(tmp_path / "cache"))
    _write_urdf(package, inertia="0.001 0.001 0.01")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # balanceinertia given: no warning
        load_description(_description(package, tmp_path, "[compiler]\nbalanceinertia = true"))
    with pytest.raises(ModelError, match="'balance' is not a MuJoCo compiler option"):
        load_description(_description(package, tmp_path, "[compiler]\nbalance = true"))


@pytest.mark.parametrize("name, pitch", [("talos", True), ("romeo", False), ("icub", True)])
def test_published_humanoids_squat_from_their_package(name, pitch):
    """Straight from example-robot-data's URDFs (Talos: STL in folders with repeated names;
    Romeo: COLLADA, unbalanced inertias, a trunk that only yaws; iCub: COLLADA, a root link
    facing -x, feet frames with z down)."""
    robot = robots.load(name)
    assert robot.torso_axes()["pitch"] is pitch
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        log = simulate(robot, make_scenario("squat"), solvers.make("pinv"), 3.0)
    m = compute_metrics(log)
    assert not m["fell"] and max(m["com_rms_m"].values()) < 0.03
    assert m["torso_rms_rad"] < 0.02  # what it cannot track is not asked of it
    dropped = [w for w in caught if "torso pitch reference is dropped" in str(w.message)]
    assert bool(dropped) is (not pitch)


@pytest.mark.parametrize("axis, forward_in_root", [("-x", (-1, 0, 0)), ("+y", (0, 1, 0)),
                                                    ("-y", (0, -1, 0))])
def test_a_root_link_facing_another_way_is_turned_to_face_x(tmp_path, axis, forward_in_root):
    """face_forward against pinocchio's own parse of both files: every frame of the turned
    model is the original's turned by the yaw that maps the root's forward axis onto +x."""
    import pinocchio as pin

    from qpforce.robots.urdf_assets import face_forward

    source = tmp_path / "odd.urdf"
    source.write_text("""<robot name="odd">
      <link name="root"><inertial><mass value="2"/><origin xyz="0.1 0.02 0" rpy="0.1 0 0.3"/>
        <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <link name="leg"><inertial><mass value="1"/>
        <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="hip" type="revolute"><parent link="root"/><child link="leg"/>
        <origin xyz="0.03 -0.07 -0.1" rpy="0.2 -0.4 1.1"/><axis xyz="0 1 0"/>
        <limit effort="5" lower="-1" upper="1" velocity="1"/></joint>
    </robot>""")
    import xml.etree.ElementTree as ET

    tree = ET.parse(source)
    face_forward(tree.getroot(), axis)
    turned = tmp_path / "turned.urdf"
    tree.write(turned)
    before, after = pin.buildModelFromUrdf(str(source)), pin.buildModelFromUrdf(str(turned))
    forward = np.array(forward_in_root, dtype=float)
    yaw = -np.arctan2(forward[1], forward[0])
    turn = pin.utils.rpyToMatrix(0.0, 0.0, yaw)
    assert np.allclose(turn @ forward, [1, 0, 0])
    q = np.array([0.37])
    for model in (before, after):
        model.data = model.createData()
        pin.framesForwardKinematics(model, model.data, q)
    for name in ("leg", "hip"):
        a = before.data.oMf[before.getFrameId(name)]
        b = after.data.oMf[after.getFrameId(name)]
        assert np.allclose(b.translation, turn @ a.translation, atol=1e-12)
        assert np.allclose(b.rotation, turn @ a.rotation, atol=1e-12)
    com = [pin.centerOfMass(m, m.data, q) for m in (before, after)]
    assert np.allclose(com[1], turn @ com[0], atol=1e-12)
    with pytest.raises(ModelError, match="forward_axis must be one of"):
        face_forward(ET.parse(source).getroot(), "x")
    with pytest.raises(ModelError, match="forward_axis: expected one root link \\(the floating "
                                         "base\\), found 2: a, b; a robot is one tree"):
        face_forward(ET.fromstring('<robot><link name="a"/><link name="b"/></robot>'), "-x")


def test_icub_faces_forward_with_its_frames_read_from_the_zero_posture():
    """iCub's root link faces -x and its feet have z down: the controller's attitudes are
    relative to the zero posture, the knees flex with negative angles, and the standing
    posture puts both soles flat under a CoM at the nominal height (pinocchio vs MuJoCo)."""
    import pinocchio as pin

    from qpforce.control.kinematics import Kinematics
    from qpforce.control.state import pinocchio_to_mujoco

    icub = robots.load("icub")
    assert icub.sagittal_signs["left_foot"] == icub.sagittal_signs["right_foot"]
    assert icub.sagittal_signs["left_foot"][1] == -1.0  # the knee's axis along -y
    assert icub.frame_offsets, "the feet's frames are not aligned at the zero posture"
    q = robots.standing_configuration(icub)
    kin = Kinematics(icub)
    kin.update(q, np.zeros(icub.nv))
    assert np.allclose(kin.base_rotation, np.eye(3))
    assert np.allclose(kin.torso_rotation, np.eye(3), atol=1e-4)
    for group in icub.foot_groups:
        rotation, _, _ = kin.group_frame(group, np.zeros(icub.nv))
        assert np.allclose(rotation, np.eye(3), atol=1e-4)  # flat, facing +x (the URDF's
        # rpy are rounded to 1.5708: its hinge axes are off by a few micro-radians)
    model = mujoco.MjModel.from_xml_path(str(icub.spec.mjcf_path))
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = pinocchio_to_mujoco(q, np.zeros(icub.nv))
    mujoco.mj_forward(model, data)
    left = [data.site_xpos[model.site(s).id] for s in icub.spec.contact_groups["left_foot"]]
    right = [data.site_xpos[model.site(s).id] for s in icub.spec.contact_groups["right_foot"]]
    assert np.allclose(np.array(left + right)[:, 2], 0.0, atol=1e-5)  # both soles flat
    assert np.mean(left, axis=0)[1] > 0.05 > -0.05 > np.mean(right, axis=0)[1]  # left at +y
    front = max(p[0] for p in left)
    ankle = data.xanchor[model.joint("l_ankle_pitch").id]
    assert front - ankle[0] > 0.08  # the toes ahead of the ankle: it faces +x
    assert abs(data.subtree_com[0][2] - icub.spec.nominal_com_height_m) < 1e-6
    assert abs(pin.centerOfMass(icub.model, icub.model.createData(), q)[2]
               - data.subtree_com[0][2]) < 1e-9


@pytest.mark.parametrize("name", ["icub", "g1"])
@pytest.mark.parametrize("distributor", ["pinv", "qp-pyramid/daqp"])
def test_small_robots_reach_on_one_foot(name, distributor):
    """iCub and the G1 (soles narrow for their stance) shift onto one foot, lift the other by
    the scaled lift height and reach with it: no fall, the swing foot within 2 cm of its
    target, the CoM over the stance sole (its polygon holds the measured ZMP)."""
    from qpforce.robots.scaling import geometry_scale

    robot = robots.load(name)
    scenario = make_scenario("reach")
    log = simulate(robot, scenario, solvers.make(distributor), 8.0)
    m = compute_metrics(log)
    assert not m["fell"]
    assert max(m["swing_rms_m"].values()) < 0.02, m["swing_rms_m"]
    lifted = log["floating_position"][..., 2]
    assert np.nanmax(lifted) > 0.8 * 0.06 * geometry_scale(robot)  # the foot left the floor
    after = log["t"] > scenario.switch_time_s + 0.5
    assert np.all(log["zmp_inside"][after])
    assert m["com_rms_m"]["x"] < 0.01 and m["com_rms_m"]["y"] < 0.015, m["com_rms_m"]


def test_a_push_without_a_body_goes_to_the_robots_floating_base():
    """iCub has no body named "pelvis": a push goes to its base_link (the CLI's --push and
    every scenario's pushes), and the base moves with it."""
    from qpforce.sim.plant import MujocoPlant, Push

    icub = robots.load("icub")
    plant = MujocoPlant(icub)
    plant.add_pushes([Push(0.0, (30.0, 0.0, 0.0), 0.1)])
    body, force = plant.push_force(0.05)
    assert plant.model.body(body).name == "base_link" and force[0] == 30.0
    with pytest.raises(ConfigError, match="push body .hips. is not in the model"):
        plant.add_pushes([Push(0.0, (1.0, 0.0, 0.0), 0.1, body="hips")])
