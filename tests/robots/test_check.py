"""qpforce robot check: each problem found on a description broken on purpose, named by the
key to change."""

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from qpforce import ModelError, robots
from qpforce.cli import main
from qpforce.robots.check import check_robot

DESCRIPTIONS = Path(robots.__file__).parent / "descriptions"


def _edited(tmp_path, name: str, old: str, new: str) -> Path:
    text = (DESCRIPTIONS / f"{name}.toml").read_text()
    assert old in text
    path = tmp_path / f"{name}.toml"
    path.write_text(text.replace(old, new))
    return path


def test_the_shipped_robots_pass():
    for name in ("model1", "g1", "talos", "romeo", "icub"):
        report = check_robot(robots.load(name))
        assert report.ok, report.format()
        assert report.straight_leg_com_height_m > report.nominal_com_height_m


def test_a_squat_past_a_joint_limit_is_an_error_on_the_nominal_height(tmp_path):
    path = _edited(tmp_path, "romeo", "nominal_com_height_m = 0.67", "nominal_com_height_m = 0.65")
    report = check_robot(robots.load(str(path)))
    errors = [f for f in report.findings if f.severity == "error"]
    assert [f.key for f in errors] == ["nominal_com_height_m"]
    assert "LAnklePitch" in errors[0].message and "past its limit" in errors[0].message


def test_a_damping_prefix_that_matches_no_joint_is_a_warning(tmp_path):
    path = _edited(tmp_path, "g1", '"waist" = 3.0', '"wiast" = 3.0')
    report = check_robot(robots.load(str(path)))
    found = [f for f in report.findings if f.key == "damping_Nms"]
    assert len(found) == 1 and found[0].severity == "warning"
    assert "['wiast'] match no joint" in found[0].message
    assert not [f for f in check_robot(robots.load("g1")).findings if f.key == "damping_Nms"]


def test_motors_too_weak_to_stand_are_an_error_on_the_torque_limits(tmp_path):
    """A URDF exported from CAD gives every joint effort="0": robot init drafted 10 N m for
    each, the check passed and the squat fell at once with every motor saturated. The
    check compares the torques that hold its postures (the weight shared by the feet) with
    the limits; the shipped robots need at most a third of theirs."""
    path = _edited(tmp_path, "g1", "[damping_Nms]",
                   '[torque_limits_Nm]\n"left_knee" = 5\n\n[damping_Nms]')
    errors = [f for f in check_robot(robots.load(str(path))).findings if f.severity == "error"]
    assert [f.key for f in errors] == ["torque_limits_Nm"]
    assert re.search(r"the squat, lowest posture .* needs 1\d\.\d N m at left_knee_joint, "
                     r"\d\.\d times its limit of 5 N m", errors[0].message), errors[0].message


def test_a_one_legged_description_loads_but_is_an_error_of_the_check(tmp_path):
    text = (DESCRIPTIONS / "g1.toml").read_text()
    path = tmp_path / "g1.toml"
    path.write_text(text[:text.index("[feet.right_foot]")] + text[text.index("[damping_Nms]"):])
    robot = robots.load(str(path))  # kinematics and models of one leg are fine
    assert list(robot.foot_groups) == ["left_foot"]
    errors = [f for f in check_robot(robot).findings if f.severity == "error"]
    assert [f.key for f in errors] == ["feet"] and "[feet.right_foot]" in errors[0].message


def test_a_torso_without_pitch_is_a_warning_on_the_torso_joints():
    report = check_robot(robots.load("romeo"))
    warnings = [f.message for f in report.findings
                if f.severity == "warning" and f.key == "torso_joints"]
    assert any("cannot pitch the torso" in w for w in warnings)
    assert report.torso_axes == {"roll": False, "pitch": False, "yaw": True}


def test_misplaced_sole_corners_are_errors_on_the_corners(tmp_path):
    path = _edited(tmp_path, "talos", "[0.095, 0.062, -0.107], [0.095, -0.062, -0.107]",
                   "[0.195, 0.062, -0.107], [0.095, -0.062, -0.057]")
    report = check_robot(robots.load(str(path)))
    bad = [f for f in report.findings if f.key == "feet.left_foot.corners"]
    assert len(bad) == 2 and not report.ok
    assert "left_foot_corner0" in bad[0].message and "mm outside" in bad[0].message
    assert "left_foot_corner1" in bad[1].message


def test_corners_in_millimetres_are_errors_on_the_corners(tmp_path):
    """Corners written in mm put the lowest one 35 m below the foot: no posture was reached
    (the legs "straighten at 35 m") and the corners, compared with the foot at the standing
    posture only, were never named. They are compared at straight legs then."""
    path = _edited(tmp_path, "g1", "[[0.12, 0.03, -0.035], [0.12, -0.03, -0.035], "
                   "[-0.05, -0.025, -0.035], [-0.05, 0.025, -0.035]]",
                   "[[120, 30, -35], [120, -30, -35], [-50, -25, -35], [-50, 25, -35]]")
    report = check_robot(robots.load(str(path)))
    bad = [f for f in report.findings if f.key == "feet.left_foot.corners"]
    assert len(bad) == 4 and not report.ok
    assert "at straight legs" in bad[0].message and "mm outside" in bad[0].message


def test_a_wrong_group_name_is_a_typed_error(tmp_path):
    path = _edited(tmp_path, "talos", "[feet.left_foot]", "[feet.left]")
    with pytest.raises(ModelError, match=r"\[feet.left_foot\] and \[feet.right_foot\]"):
        robots.load(str(path))


def test_the_cli_exits_1_on_errors(tmp_path, capsys):
    assert main(["robot", "check", "g1"]) == 0
    assert "no problems found" in capsys.readouterr().out
    path = _edited(tmp_path, "romeo", "nominal_com_height_m = 0.67", "nominal_com_height_m = 0.65")
    assert main(["robot", "check", str(path)]) == 1
    assert "error: nominal_com_height_m" in capsys.readouterr().out


def test_init_drafts_a_talos_description_that_squats(tmp_path, capsys):
    """robot init on TALOS's URDF as published: the draft finds the feet, their corners, the
    sagittal joints and the torso, and runs the squat as drafted (the nominal height from
    the knees bent as Model I's)."""
    from qpforce import compute_metrics, solvers
    from qpforce.robots.description import resolve_model
    from qpforce.scenarios import make_scenario
    from qpforce.sim.loop import simulate

    urdf = resolve_model("package:example-robot-data:robots/talos_data/robots/talos_reduced.urdf",
                         tmp_path)
    out = tmp_path / "talos.toml"
    assert main(["robot", "init", str(urdf), "--out", str(out)]) == 0
    text = out.read_text()
    assert 'body = "leg_left_6_link"' in text and 'torso_body = "torso_2_link"' in text
    assert '["leg_left_3_joint", "leg_left_4_joint", "leg_left_5_joint"]' in text
    robot = robots.load(str(out))
    assert check_robot(robot).ok
    log = simulate(robot, make_scenario("squat"), solvers.make("pinv"), 3.0)
    m = compute_metrics(log)
    assert not m["fell"] and max(m["com_rms_m"].values()) < 0.02


def test_init_writes_into_a_directory_or_new_folders_and_refuses_a_file_path(tmp_path):
    """``--out`` an existing directory: the draft goes in it as URDF_STEM.qpforce.toml;
    missing parent folders are made; a file where a folder should be is a ConfigError."""
    from qpforce import ConfigError
    from qpforce.robots.description import resolve_model
    from qpforce.robots.init import init_description

    urdf = resolve_model("package:example-robot-data:robots/talos_data/robots/talos_reduced.urdf",
                         tmp_path)
    folder = tmp_path / "drafts"
    folder.mkdir()
    written = init_description(urdf, folder)
    assert written == folder / "talos_reduced.qpforce.toml" and written.is_file()
    nested = tmp_path / "new" / "deeper" / "talos.toml"
    assert init_description(urdf, nested) == nested and nested.is_file()
    blocker = tmp_path / "afile"
    blocker.write_text("")
    with pytest.raises(ConfigError, match="is a file"):
        init_description(urdf, blocker / "talos.toml")


def test_init_refuses_to_write_the_draft_over_a_file_that_is_no_toml(tmp_path):
    """``--out robot.urdf`` (the URDF's own path) wrote the draft over the URDF, then failed
    to load it as a description: the URDF was lost."""
    from qpforce import ConfigError
    from qpforce.cli import main
    from qpforce.robots.init import init_description

    urdf = tmp_path / "biped.urdf"
    urdf.write_text(_biped_urdf())
    for out in (urdf, tmp_path / "biped.xml", tmp_path / "draft"):
        with pytest.raises(ConfigError, match="the output path must end in .toml"):
            init_description(urdf, out)
    assert main(["robot", "init", str(urdf), "--out", str(urdf)]) == 2
    assert urdf.read_text() == _biped_urdf()


def test_init_refuses_an_empty_out_path(tmp_path, capsys):
    """``--out ''`` wrote the draft beside the URDF, as if --out were not given."""
    from qpforce.cli import main

    urdf = tmp_path / "biped.urdf"
    urdf.write_text(_biped_urdf())
    for out in ("", "  "):
        assert main(["robot", "init", str(urdf), "--out", out]) == 2
        assert "--out needs a file to write the description into" in capsys.readouterr().err
    assert not (tmp_path / "biped.qpforce.toml").exists()


def test_init_finds_icubs_feet_torso_and_forward_axis(tmp_path):
    """iCub's URDF as published: its root link faces -x, an ankle link hangs as low as the
    foot below it, the pelvis sits below a massless base link; the draft turns the model,
    names l_foot / r_foot on their sides, the three torso joints and the sagittal hinges."""
    from qpforce.robots.description import resolve_model

    urdf = resolve_model(
        "package:example-robot-data:robots/icub_description/robots/icub_reduced.urdf", tmp_path)
    out = tmp_path / "icub.toml"
    assert main(["robot", "init", str(urdf), "--out", str(out)]) == 0
    text = out.read_text()
    assert 'forward_axis = "-x"' in text
    left, right = text.index("[feet.left_foot]"), text.index("[feet.right_foot]")
    assert 'body = "l_foot"' in text[left:right] and 'body = "r_foot"' in text[right:]
    assert '["l_hip_pitch", "l_knee", "l_ankle_pitch"]' in text
    assert 'torso_body = "chest"' in text
    assert 'torso_joints = ["torso_pitch", "torso_roll", "torso_yaw"]' in text
    robot = robots.load(str(out))
    assert robot.torso_axes() == {"roll": True, "pitch": True, "yaw": True}


def test_soles_narrow_for_the_stance_advise_the_stiff_gains(tmp_path):
    """The G1 with the paper's gains (its description's preset removed): a warning on the
    gains key; with its own description none."""
    g1 = _edited(tmp_path, "g1", 'gains = "stiff"', "")
    report = check_robot(robots.load(str(g1)))
    assert report.ok and [f.key for f in report.findings if "narrow" in f.message] == ["gains"]
    assert not any(f.key == "gains" for f in check_robot(robots.load("g1")).findings)
    assert not any(f.key == "gains" for f in check_robot(robots.load("model1")).findings)


@pytest.mark.parametrize("corners", [
    "[[0.095, 0.062, -0.107], [0.095, -0.062, -0.107]]",  # two points: a line
    "[[0.0, 0.0, -0.107], [0.0, 0.0, -0.107], [0.0, 0.0, -0.107], [0.0, 0.0, -0.107]]",
    "[[0.1, 0.0, -0.107], [0.0, 0.0, -0.107], [-0.1, 0.0, -0.107]]",  # collinear
])
def test_a_sole_without_area_is_a_model_error(tmp_path, corners):
    path = _edited(tmp_path, "talos", "corners = [[0.095, 0.062, -0.107], [0.095, -0.062, "
                   "-0.107], [-0.108, -0.062, -0.107], [-0.108, 0.062, -0.107]]\nsagittal = "
                   '["leg_left', f'corners = {corners}\nsagittal = ["leg_left')
    with pytest.raises(ModelError, match="left_foot.* span no area"):
        robots.load(str(path))
    assert main(["robot", "check", str(path)]) == 2


def test_the_shipped_robots_corner_spheres_touch_the_floor_at_their_corners():
    """Each corner sphere's lowest point is its corner site at the standing posture, whichever
    way the foot body's z axis points (iCub's points down: its spheres sat 1 cm in the floor
    and the first tick's 6.5 kN threw the 28 kg robot up)."""
    import mujoco

    from qpforce.scenarios import make_scenario
    from qpforce.sim.plant import MujocoPlant

    for name in ("g1", "talos", "romeo", "icub"):
        robot = robots.load(name)
        plant = MujocoPlant(robot)
        plant.reset(*make_scenario("squat").initial_state(robot))
        mujoco.mj_forward(plant.model, plant.data)
        for sites in robot.spec.contact_groups.values():
            for site in sites:
                geom = plant.model.geom(f"{site}_geom").id
                lowest = plant.data.geom_xpos[geom][2] - plant.model.geom_size[geom][0]
                assert abs(lowest - plant.data.site(site).xpos[2]) < 1e-6, (name, site)
        assert all(plant.data.contact[i].dist > -1e-3 for i in range(plant.data.ncon)), name


_ONE_LEG_URDF = """<robot name="oneleg">
  <link name="pelvis"><inertial><mass value="5"/><inertia ixx="0.1" iyy="0.1" izz="0.1"
    ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="foot"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01"
    ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.2 0.1 0.02"/></geometry></collision></link>
  <joint name="knee" type="revolute"><parent link="pelvis"/><child link="foot"/>
    <origin xyz="0 0 -0.6"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="100" velocity="10"/></joint>
</robot>
"""


def test_init_without_two_feet_says_how_to_give_them(tmp_path):
    """A tree with one foot on one branch: robot init cannot find two feet and says where
    to give them by hand, as docs/robots.md describes."""
    from qpforce.robots.init import draft_description

    urdf = tmp_path / "oneleg.urdf"
    urdf.write_text(_ONE_LEG_URDF)
    with pytest.raises(ModelError, match=r"not two feet .*write the \[feet.left_foot\] and "
                                         r"\[feet.right_foot\] tables by hand"):
        draft_description(urdf, tmp_path / "cache")


def test_a_model_without_masses_is_an_error_of_the_check():
    """A description whose links carry no mass (a URDF with every <mass value="0"/> loads
    with MuJoCo's boundmass grams and ran as a robot): the check reports it on `model`; Model
    I's 75 kg pass."""
    import copy

    from qpforce.robots.check import MIN_MASS_KG

    model1 = robots.load("model1")
    light = copy.copy(model1)
    light.mass_kg = 0.001
    report = check_robot(light)
    assert not report.ok and light.mass_kg < MIN_MASS_KG
    assert any(f.key == "model" and "missing or zero" in f.message for f in report.findings)
    assert not any(f.key == "model" for f in check_robot(model1).findings)


def test_init_drafts_a_description_that_loads_whatever_the_urdfs_path(tmp_path):
    """A URDF under a folder with a quote in its name wrote ``model = "..."..."`` (no TOML
    escaping, a draft that does not parse), and ``.talos.urdf`` the name ".talos", which a
    description refuses (not a plain name): the strings are escaped, the name a plain one."""
    import shutil
    import tomllib

    from qpforce.robots.description import resolve_model
    from qpforce.robots.init import init_description

    urdf = resolve_model("package:example-robot-data:robots/talos_data/robots/talos_reduced.urdf",
                         tmp_path)
    folder = tmp_path / 'it\'s "quoted" \\ here'
    folder.mkdir()
    copy = folder / ".talos.urdf"
    shutil.copy(urdf, copy)
    written = init_description(copy, tmp_path / "draft.toml")  # loads it to suggest a height
    draft = tomllib.loads(written.read_text())
    assert draft["model"] == str(copy) and draft["name"] == "talos"


def _biped_urdf(before: str = "") -> str:
    """A 3-DOF-per-leg biped (hip pitch, knee, ankle pitch), pelvis 0.75 m above the soles;
    ``before`` is URDF text put first (a root link above the pelvis)."""
    inertia = 'ixx="{0}" iyy="{0}" izz="{0}" ixy="0" ixz="0" iyz="0"'
    parts = [f'<robot name="biped">{before}<link name="pelvis"><inertial><mass value="20"/>'
             f'<inertia {inertia.format(0.3)}/></inertial><collision><geometry>'
             f'<box size="0.2 0.3 0.1"/></geometry></collision></link>']
    for side, y in (("l", 0.1), ("r", -0.1)):
        chain = (("hip", "pelvis", f"0 {y} -0.05", "-2 1", "thigh", "0.3", "0 0 -0.15"),
                 ("knee", "thigh", "0 0 -0.3", "0 2.5", "shank", "0.3", "0 0 -0.15"),
                 ("ankle", "shank", "0 0 -0.3", "-1 1", "foot", "0.02", "0.03 0 -0.06"))
        for joint, parent, xyz, limits, child, height, centre in chain:
            lower, upper = limits.split()
            size = "0.2 0.1" if child == "foot" else "0.05 0.05"
            parts.append(
                f'<link name="{side}_{child}"><inertial><mass value="3"/>'
                f'<inertia {inertia.format(0.02)}/></inertial><collision><origin '
                f'xyz="{centre}"/><geometry><box size="{size} {height}"/></geometry>'
                f'</collision></link><joint name="{side}_{joint}" type="revolute"><parent '
                f'link="{side + "_" + parent if parent != "pelvis" else parent}"/><child '
                f'link="{side}_{child}"/><origin xyz="{xyz}"/><axis xyz="0 1 0"/><limit '
                f'lower="{lower}" upper="{upper}" effort="200" velocity="10"/></joint>')
    return "\n".join(parts) + "</robot>"


def test_a_missing_visual_mesh_is_drawn_without_and_a_missing_collision_mesh_refused(
        tmp_path):
    """A package shipped without its visual meshes stopped ``robot init`` ("mesh ... not
    found"), though the draft discards visuals and the plant collides with <collision>
    geometry; such visuals are now dropped with a warning naming them, and the draft and
    its robot's mass are the complete URDF's. A missing collision mesh is still a
    ModelError."""
    from qpforce.errors import ModelError
    from qpforce.robots.init import init_description

    visual = ('<visual><geometry><mesh filename="package://biped_meshes/pelvis.stl"/>'
              '</geometry></visual>')
    urdf = tmp_path / "biped.urdf"
    urdf.write_text(_biped_urdf().replace('<collision><geometry><box size="0.2 0.3 0.1"/>',
                                          visual + '<collision><geometry><box size="0.2 0.3 '
                                          '0.1"/>', 1))
    with pytest.warns(UserWarning, match=r"1 visual mesh\(es\) not found, drawn without "
                                         r"them: pelvis \(package://biped_meshes/pelvis.stl\)"
                      ) as caught:
        draft = init_description(urdf, tmp_path / "biped.toml")
    # the draft's preparation and its check's: said once
    assert sum("visual mesh(es) not found" in str(w.message) for w in caught) == 1
    (tmp_path / "plain").mkdir()
    plain = tmp_path / "plain" / "biped.urdf"
    plain.write_text(_biped_urdf())
    reference = init_description(plain, tmp_path / "plain" / "biped.toml")
    assert draft.read_text() == reference.read_text().replace(str(plain), str(urdf))
    assert robots.load(str(draft)).mass_kg == pytest.approx(robots.load(str(reference)).mass_kg)
    broken = tmp_path / "broken.urdf"
    broken.write_text(_biped_urdf().replace(
        '<box size="0.2 0.3 0.1"/>', '<mesh filename="package://biped_meshes/pelvis.stl"/>', 1))
    with pytest.raises(ModelError, match="mesh 'package://biped_meshes/pelvis.stl' not found"):
        init_description(broken, tmp_path / "broken.toml")


def test_init_floats_the_pelvis_below_a_footprint_root(tmp_path):
    """ROS URDFs hang the robot from a massless base_footprint on the floor: init made it
    the floating base, whose frame went below the soles as the knees bent, so robot check
    found no posture it could stand in ("cannot be reached ... try" the nominal height
    itself), and pushes went to the floor. The pelvis is the base now, the footprint hangs
    from it where it was."""
    from qpforce.robots.init import init_description

    urdf = tmp_path / "biped.urdf"
    urdf.write_text(_biped_urdf(
        '<link name="base_footprint"/><joint name="footprint" type="fixed"><parent '
        'link="base_footprint"/><child link="pelvis"/><origin xyz="0 0 0.75"/></joint>'))
    draft = init_description(urdf, tmp_path / "biped.toml")
    assert 'base_body = "pelvis"' in draft.read_text()
    robot = robots.load(str(draft))
    report = check_robot(robot)
    assert report.ok, report.format()
    data = robot.model.createData()
    q = robots.standing_configuration(robot)
    pin.framesForwardKinematics(robot.model, data, q)
    footprint = data.oMf[robot.model.getFrameId("base_footprint")].translation
    pelvis = data.oMf[robot.model.getFrameId("pelvis")].translation
    assert np.allclose(footprint - pelvis, [0.0, 0.0, -0.75])


def _footprint_and_high_descriptions(tmp_path: Path) -> tuple[str, Path, Path]:
    """(the drafted nominal height, a description floating a massless base_footprint on the
    floor, which stands at no height, and one of the drafted biped at 0.600 m, above its
    straight legs, whose drafted height stands)."""
    from qpforce.robots.init import init_description

    urdf = tmp_path / "biped.urdf"
    urdf.write_text(_biped_urdf(
        '<link name="base_footprint"/><joint name="footprint" type="fixed"><parent '
        'link="base_footprint"/><child link="pelvis"/><origin xyz="0 0 0.75"/></joint>'))
    draft = init_description(urdf, tmp_path / "biped.toml")
    text = draft.read_text()
    nominal = re.search(r"nominal_com_height_m = ([0-9.]+)", text).group(1)
    footprint = tmp_path / "footprint.toml"
    footprint.write_text(text.replace('base_body = "pelvis"', 'base_body = "base_footprint"'))
    high = tmp_path / "high.toml"
    high.write_text(text.replace(f"nominal_com_height_m = {nominal}", "nominal_com_height_m = "
                                                                      "0.600"))
    return nominal, footprint, high


def test_robot_check_suggests_a_height_that_stands_never_the_one_that_failed(tmp_path):
    """A description floating a massless base_footprint on the floor stands at no height
    (its base goes below the soles as the knees bend): robot check said the nominal height
    "cannot be reached ... try" that very height. It suggests a height only where every
    posture can be stood in, and one other than the nominal."""
    nominal, footprint, high = _footprint_and_high_descriptions(tmp_path)
    report = check_robot(robots.load(str(footprint)))
    unreached = [f.message for f in report.findings if "cannot be reached" in f.message]
    assert f"{report.suggested_nominal_com_height_m:.3f}" == nominal and len(unreached) == 3
    assert not any("try" in message for message in unreached), unreached
    report = check_robot(robots.load(str(high)))  # above the straight legs: it stands
    unreached = [f.message for f in report.findings if "cannot be reached" in f.message]
    assert unreached and all(m.endswith(f"; try {nominal} m") for m in unreached), unreached


def test_robot_checks_header_suggests_no_height_that_does_not_stand(tmp_path):
    """The report's header called the knees-bent height "suggested" where the findings had
    stopped suggesting it, every posture failing there. It says that height does not stand
    and suggests none; where it stands, it is the suggested one."""
    nominal, footprint, high = _footprint_and_high_descriptions(tmp_path)
    header = check_robot(robots.load(str(footprint))).format().splitlines()[1]
    assert "(suggested" not in header and f"give {nominal} m" in header, header
    assert "not every posture" in header and "none suggested" in header, header
    header = check_robot(robots.load(str(high))).format().splitlines()[1]
    assert f"(suggested {nominal} m: knees at 0.95 rad)" in header, header


def test_a_second_root_link_in_a_described_urdf_is_a_model_error_naming_the_roots(tmp_path):
    """A link no joint holds, beside the robot's tree: robot init refused it, but a
    description over that URDF loaded it as a static body at the origin (a 30 cm box where
    the robot stands). Every read of the URDF refuses it, naming the roots."""
    from qpforce.robots.init import init_description

    urdf = tmp_path / "biped.urdf"
    urdf.write_text(_biped_urdf())
    draft = init_description(urdf, tmp_path / "biped.toml")
    urdf.write_text(_biped_urdf().replace("</robot>", (
        '<link name="stray"><inertial><mass value="2"/><inertia ixx="0.01" iyy="0.01" '
        'izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial><collision><geometry><box '
        'size="0.3 0.3 0.3"/></geometry></collision></link></robot>')))
    with pytest.raises(ModelError, match="biped.toml: biped.urdf: expected one root link "
                                         "\\(the floating base\\), found 2: pelvis, stray; a "
                                         "robot is one tree of links"):
        robots.load(str(draft))
    # a root link named world (MuJoCo's world body) holding the robot and the stray link:
    # one root in the URDF, two trees in the model MuJoCo compiles
    stray = ('<link name="stray"><inertial><mass value="2"/><inertia ixx="0.01" iyy="0.01" '
             'izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial><collision><geometry><box '
             'size="0.3 0.3 0.3"/></geometry></collision></link>')
    urdf.write_text(_biped_urdf().replace("</robot>", (
        '<link name="world"/><joint name="float" type="floating"><parent link="world"/>'
        '<child link="pelvis"/></joint>' + stray + '<joint name="fix" type="fixed"><parent '
        'link="world"/><child link="stray"/></joint></robot>')))
    with pytest.raises(ModelError, match="biped.toml: biped.urdf: expected one root link "
                                         "\\(the floating base\\), found 2: pelvis, stray"):
        robots.load(str(draft))


def _toed_out_biped() -> str:
    """:func:`_biped_urdf` with each leg turned 0.3 rad toes-out at the hip (the feet turned
    in yaw at the zero posture, their soles still flat)."""
    text = _biped_urdf()
    for side, y, yaw in (("l", "0.1", "0.3"), ("r", "-0.1", "-0.3")):
        text = re.sub(rf'(<joint name="{side}_hip".*?<origin xyz="0 {y} -0.05")',
                      rf'\1 rpy="0 0 {yaw}"', text)
    assert text.count('rpy="0 0 ') == 2
    return text


def test_a_sole_turned_in_yaw_is_boxed_in_the_foots_own_axes(tmp_path):
    """Feet turned 0.3 rad toes-out: init boxed each sole in the world's axes, two of its
    corners 5 cm beside the 10 cm wide sole in the foot's frame, and robot check, comparing
    with the world box around the turned foot, passed them. The draft's corners are the
    straight feet's (in the foot's frame), and the check compares in the foot's axes."""
    import tomllib

    from qpforce.robots.init import draft_description, init_description

    straight, toed = tmp_path / "straight.urdf", tmp_path / "toed.urdf"
    straight.write_text(_biped_urdf())
    toed.write_text(_toed_out_biped())
    cache = tmp_path / "cache"
    want = tomllib.loads(draft_description(straight, cache))["feet"]
    got = tomllib.loads(draft_description(toed, cache))["feet"]
    for group in ("left_foot", "right_foot"):
        np.testing.assert_allclose(got[group]["corners"], want[group]["corners"], atol=1e-4)
    draft = init_description(toed, tmp_path / "toed.toml")
    report = check_robot(robots.load(str(draft)))
    assert report.ok, report.format()
    # the world-boxed corners written by hand: outside the sole, an error now
    text = draft.read_text()
    old = ("[[0.1250, 0.0450, -0.0700], [0.1250, -0.0450, -0.0700], [-0.0650, -0.0450, "
           "-0.0700], [-0.0650, 0.0450, -0.0700]]")
    assert text.count(old) == 2
    world_boxed = tmp_path / "world_boxed.toml"
    world_boxed.write_text(text.replace(old, "[[0.1520, 0.0380, -0.0700], [0.1092, -0.1002, "
                                             "-0.0700], [-0.0920, -0.0380, -0.0700], [-0.0492, "
                                             "0.1002, -0.0700]]", 1))
    errors = [f for f in check_robot(robots.load(str(world_boxed))).findings
              if f.severity == "error"]
    assert {f.key for f in errors} == {"feet.left_foot.corners"} and len(errors) == 4
    assert all(re.search(r"is [25]\d mm outside .* \(in the foot's axes, turned 17 deg: x ",
                         f.message) for f in errors), errors


def _toed_biped(tmp_path) -> Path:
    """:func:`_biped_urdf` with a toe link hinged to each foot's front, as low as its sole."""
    toes = "".join(
        f'<link name="{side}_toe"><inertial><mass value="0.2"/><inertia ixx="1e-4" '
        f'iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial><collision><origin '
        f'xyz="0.03 0 0"/><geometry><box size="0.06 0.1 0.02"/></geometry></collision>'
        f'</link><joint name="{side}_toe_pitch" type="revolute"><parent link="{side}_foot"/>'
        f'<child link="{side}_toe"/><origin xyz="0.13 0 -0.06"/><axis xyz="0 1 0"/><limit '
        f'lower="-0.5" upper="0.5" effort="20" velocity="5"/></joint>' for side in "lr")
    urdf = tmp_path / "biped.urdf"
    urdf.write_text(_biped_urdf().replace("</robot>", toes + "</robot>"))
    return urdf


def test_init_takes_the_foot_not_a_toe_hinged_to_its_front(tmp_path):
    """A foot with a toe link as low as its sole: init took the toe (the deepest of the
    lowest bodies) for the foot, its pitch hinge for the ankle and the ankle for the knee,
    and the check found no height to stand at. The foot is the low body with the largest
    footprint on the leg."""
    from qpforce.robots.init import draft_description

    draft = draft_description(_toed_biped(tmp_path), tmp_path / "cache")
    assert 'body = "l_foot"' in draft and 'body = "r_foot"' in draft
    assert 'sagittal = ["l_hip", "l_knee", "l_ankle"]' in draft


def test_a_toe_on_the_floor_is_part_of_the_foot_not_a_fall(tmp_path):
    """The toes' geoms touched the floor beside the foot's corner spheres: every run of the
    draft fell at 0.00 s, a non-foot body on the ground. The bodies a contact body carries
    collide with nothing, as its own geoms."""
    from qpforce import compute_metrics, solvers
    from qpforce.robots.init import init_description
    from qpforce.scenarios import make_scenario
    from qpforce.sim.loop import simulate

    robot = robots.load(str(init_description(_toed_biped(tmp_path), tmp_path / "b.toml")))
    log = simulate(robot, make_scenario("squat"), solvers.make("pinv"), 0.05)
    assert not compute_metrics(log)["fell"]


@pytest.mark.parametrize("edit, match", [
    # the feet pitched 0.3 rad at the zero posture: the sole band held the toe edge only,
    # and the draft's corners crossed (x0 > x1) on a 1 cm sliver that robot check passed
    (lambda t: re.sub(r'(<joint name="._ankle".*?<origin xyz="0 0 -0.3")', r'\1 rpy="0 0.3 0"',
                      t), r"the sole of l_foot is not flat at the zero posture: within 5 mm of "
                          r"its bottom its collision geometry spans 0.0\d\d x 0.100 m of the "
                          r"foot's 0.1\d\d x 0.100 m"),
    # a sole 15 mm wide: corners 5 mm inside it 5 mm apart, as close as the spheres' radius
    (lambda t: t.replace('size="0.2 0.1 0.02"', 'size="0.2 0.015 0.02"'),
     r"the sole of l_foot spans 0.200 x 0.015 m \(x by y\): too small for corners 5 mm "
     r"inside its edges"),
])
def test_init_refuses_a_sole_it_cannot_take_corners_from(tmp_path, edit, match):
    from qpforce.robots.init import draft_description

    urdf = tmp_path / "biped.urdf"
    urdf.write_text(edit(_biped_urdf()))
    assert urdf.read_text() != _biped_urdf()
    with pytest.raises(ModelError, match=match):
        draft_description(urdf, tmp_path / "cache")


def test_init_on_feet_without_collision_geometry_says_why_it_took_the_shanks(tmp_path):
    """Feet with <visual> geometry only: init took the shanks, the lowest links it sees, and
    said only that the leg to a shank has 2 hinges along y."""
    from qpforce.robots.init import draft_description

    urdf = tmp_path / "biped.urdf"
    urdf.write_text(re.sub(r'(<link name="._foot">.*?)<collision>(.*?)</collision>',
                           r"\1<visual>\2</visual>", _biped_urdf()))
    with pytest.raises(ModelError, match=r"the leg to ._shank has 2 hinges along y .* a foot "
                                         r"with <visual> geometry only is not seen"):
        draft_description(urdf, tmp_path / "cache")


def test_joints_named_as_their_child_links_load(tmp_path):
    """A URDF may name each joint as the link it moves: pinocchio's look-up of the torso's
    or a foot's frame by name raised its bare ValueError "Several frames match the
    filter"; a body's frame is taken before a joint's."""
    from qpforce.robots.init import init_description

    text = re.sub(r'<joint name="[^"]+"( type="[^"]+"><parent link="[^"]+"/><child link=")'
                  r'([^"]+)"', r'<joint name="\2"\1\2"', _biped_urdf())
    assert '<joint name="l_shank"' in text
    urdf = tmp_path / "biped.urdf"
    urdf.write_text(text)
    robot = robots.load(str(init_description(urdf, tmp_path / "biped.toml")))
    assert robot.spec.sagittal_chains["left_foot"] == ("l_thigh", "l_shank", "l_foot")
    assert robot.model.frames[robot.frame_id("l_foot")].type == pin.FrameType.BODY
    assert check_robot(robot).ok


def test_init_refuses_to_replace_a_description_unless_forced(tmp_path, capsys):
    """Running ``robot init`` again replaced a draft reviewed and edited by hand without a
    word; it is refused now, and ``--force`` replaces it."""
    from qpforce.cli import main

    urdf = tmp_path / "biped.urdf"
    urdf.write_text(_biped_urdf())
    out = tmp_path / "biped.toml"
    assert main(["robot", "init", str(urdf), "--out", str(out)]) == 0
    out.write_text(out.read_text() + "# reviewed\n")
    capsys.readouterr()
    assert main(["robot", "init", str(urdf), "--out", str(out)]) == 2
    assert "exists (a description you may have edited); give --force" in \
        capsys.readouterr().err
    assert out.read_text().endswith("# reviewed\n")
    assert main(["robot", "init", str(urdf), "--out", str(out), "--force"]) == 0
    assert "# reviewed" not in out.read_text()


def test_swapped_feet_are_an_error_and_short_legs_a_warning_of_the_check(tmp_path):
    """A description whose [feet.left_foot] names the right leg loaded, passed the check and
    squatted with its left foot at y = -0.2 m; H1's 5-joint legs (no ankle roll) passed
    silently, and its reach stood on the soles' edges. The shipped robots show neither."""
    text = (DESCRIPTIONS / "g1.toml").read_text()
    swapped = text.replace("[feet.left_foot]", "[feet.x]").replace(
        "[feet.right_foot]", "[feet.left_foot]").replace("[feet.x]", "[feet.right_foot]")
    path = tmp_path / "g1.toml"
    path.write_text(swapped)
    errors = [f for f in check_robot(robots.load(str(path))).findings if f.severity == "error"]
    assert [f.key for f in errors] == ["feet"]
    assert re.search(r"\[feet.left_foot\] is at y = -0\.\d+ m of the base, to the right of "
                     r"\[feet.right_foot\] at y = \+0\.\d+ m .* swap the two tables",
                     errors[0].message), errors[0].message
    for name in ("model1", "model2", "g1", "talos", "romeo", "icub"):
        assert not [f for f in check_robot(robots.load(name)).findings
                    if f.key in ("feet", "feet.left_foot", "feet.right_foot")], name
    urdf = tmp_path / "biped.urdf"  # hip pitch, knee, ankle pitch: three joints a leg
    urdf.write_text(_biped_urdf())
    assert main(["robot", "init", str(urdf), "--out", str(tmp_path / "biped.toml")]) == 0
    short = [f for f in check_robot(robots.load(str(tmp_path / "biped.toml"))).findings
             if f.key.startswith("feet.") and "joints between the base" in f.message]
    assert [(f.key, f.severity) for f in short] == [("feet.left_foot", "warning"),
                                                    ("feet.right_foot", "warning")]
    assert "its leg has 3 joints between the base and the foot (l_hip, l_knee, l_ankle)" \
        in short[0].message


def _cube_stl(path: Path, half_m: float = 0.05) -> None:
    """A binary STL cube of side 2 half_m, centred on the origin."""
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half_m
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
             (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    body = b"".join(np.zeros(3, "<f4").tobytes() + corners[list(f)].astype("<f4").tobytes()
                    + b"\0\0" for f in faces)
    path.write_bytes(b"\0" * 80 + len(faces).to_bytes(4, "little") + body)


def test_a_cached_plant_whose_mesh_was_deleted_is_built_again(tmp_path, monkeypatch):
    """The cached plant MJCF links the robot's own mesh files; once one was deleted the
    cache still named it, and MuJoCo's "Error opening file" named neither the URDF's mesh
    nor a fix. The plant is built again from the files as they are: the error names the
    mesh and where it was looked for; the file put back, the robot loads again."""
    from qpforce.errors import ModelError

    monkeypatch.setenv("QPFORCE_CACHE", str(tmp_path / "cache"))
    (tmp_path / "meshes").mkdir()
    _cube_stl(tmp_path / "meshes" / "pelvis.stl")
    urdf = tmp_path / "biped.urdf"
    urdf.write_text(_biped_urdf().replace('<collision><geometry><box size="0.2 0.3 0.1"/>',
                                          '<collision><geometry><mesh filename='
                                          '"meshes/pelvis.stl"/>', 1))
    assert main(["robot", "init", str(urdf), "--out", str(tmp_path / "biped.toml")]) == 0
    mass = robots.load(str(tmp_path / "biped.toml")).mass_kg
    kept = (tmp_path / "meshes" / "pelvis.stl").read_bytes()
    (tmp_path / "meshes" / "pelvis.stl").unlink()
    with pytest.raises(ModelError, match=r"mesh 'meshes/pelvis.stl' not found; looked in"):
        robots.load(str(tmp_path / "biped.toml"))
    (tmp_path / "meshes" / "pelvis.stl").write_bytes(kept)
    assert robots.load(str(tmp_path / "biped.toml")).mass_kg == mass
