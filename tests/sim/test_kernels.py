"""The plant's compiled kernels against the Python they replace (bit for bit) and against
MuJoCo's own per-contact forces."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from qpforce import scenarios, solvers
from qpforce.control.state import mujoco_to_pinocchio, pinocchio_to_mujoco
from qpforce.sim.kernels import (
    com_beyond_support_m,
    contact_code,
    feet_measurements_into,
    free_flyer_state,
    sense_feet_into,
    tick_row_into,
)
from qpforce.sim.loop import tick_row_layout
from qpforce.sim.plant import MujocoPlant
from qpforce.solvers.problem import zmp_of_wrench


def _python_contacts(contact_geoms, geom_body, is_ground, is_foot_geom):
    """The contact list read in plain Python: (bodies touching, a non-foot body on the
    ground)."""
    touching, other = set(), False
    for g1, g2 in contact_geoms.tolist():
        touching.update((geom_body[g1], geom_body[g2]))
        if is_ground[g1] or is_ground[g2]:
            other = other or not is_foot_geom[g2 if is_ground[g1] else g1]
    return touching, other


@pytest.fixture(scope="module")
def standing_plant(model1):
    """The robot standing under the balance controller (0.3 s of the squat's start)."""
    from qpforce.comparisons.bench import squat_under_control

    return squat_under_control("model1", 300)[3]


def test_contact_code_matches_python_on_random_lists(standing_plant):
    plant = standing_plant
    rng = np.random.default_rng(3)
    ngeom = plant.model.ngeom
    for _ in range(500):
        geoms = rng.integers(0, ngeom, size=(rng.integers(0, 12), 2)).astype(np.int32)
        padded = np.vstack([geoms, rng.integers(0, ngeom, size=(3, 2)).astype(np.int32)])
        code = contact_code(padded, len(geoms), plant._geom_body, plant._body_bits,
                            plant._is_ground_geom, plant._is_foot_geom)  # the rows beyond: not
        touching, other = _python_contacts(geoms, plant._geom_body.tolist(),
                                           plant._is_ground_geom.tolist(),
                                           plant._is_foot_geom.tolist())
        assert bool(code & 1) == other
        for i, body in enumerate(plant._group_bodies.tolist()):
            assert bool(code & (2 << i)) == (body in touching)


def test_contact_flags_of_a_standing_and_a_fallen_robot(model1, standing_plant):
    flags, other = standing_plant._contacts()
    assert flags["left_foot"] and flags["right_foot"] and not other
    fallen = MujocoPlant(model1)
    fallen.reset(*scenarios.make_scenario("squat").initial_state(model1))
    others = []
    for _ in range(3000):  # no torques: the robot collapses
        fallen.step(np.zeros(model1.n_joints))
        others.append(fallen._contacts()[1])
    assert not others[0] and others[-1]  # a non-foot body on the floor at the end


def test_persistent_contact_view_is_the_bindings_list_through_a_fall(model1):
    """The plant's view of MuJoCo's contact list holds, step after step, the geom pairs the
    bindings' ``data.contact.geom`` gives: standing, stepping off the feet and falling (the
    number and the set of contacts change many times)."""
    plant = MujocoPlant(model1)
    plant.reset(*scenarios.make_scenario("squat").initial_state(model1))
    counts = set()
    for _ in range(2500):  # no torques: the robot collapses onto its back or front
        plant.step(np.zeros(model1.n_joints))
        geoms, ncon = plant._contact_geoms()
        truth = plant.data.contact.geom
        assert ncon == len(truth)
        assert np.array_equal(geoms[:ncon], truth)
        counts.add(ncon)
    assert plant._contact_view is not None and plant._contact_view_ok
    assert not plant._contact_view.flags.writeable
    assert len(counts) >= 4  # the view was tried on many lists


def test_persistent_contact_view_is_dropped_if_the_list_moves(model1, caplog):
    """If MuJoCo ever kept its contact list elsewhere, the periodic check drops the view and
    the plant reads the bindings' list from then on (with a warning)."""
    from qpforce.sim import plant as plant_module

    plant = MujocoPlant(model1)
    plant.reset(*scenarios.make_scenario("squat").initial_state(model1))
    plant.step(np.zeros(model1.n_joints))
    plant._contact_geoms()
    view = plant._contact_view
    assert view is not None
    moved = np.zeros((len(view), 4), dtype=np.int32)[:, :2]  # another address, another stride
    plant._contact_view = moved
    for _ in range(plant_module.CONTACT_VIEW_CHECK_STEPS + 1):
        plant.step(np.zeros(model1.n_joints))
        geoms, ncon = plant._contact_geoms()
    assert "moved" in caplog.text and not plant._contact_view_ok
    assert plant._contact_view is None
    assert np.array_equal(geoms[:ncon], plant.data.contact.geom)


def test_arena_view_refuses_lists_that_do_not_show_the_layout():
    from qpforce.sim.plant import arena_contact_geoms

    assert arena_contact_geoms(np.zeros((1, 2), dtype=np.int32), 1 << 20) is None  # no stride
    assert arena_contact_geoms(np.zeros((4, 2), dtype=np.int64), 1 << 20) is None
    assert arena_contact_geoms(np.zeros((4, 80), dtype=np.int32)[:, :2], 320) is None  # small


def test_feet_measurements_bit_for_bit_against_numpy():
    rng = np.random.default_rng(4)
    for _ in range(2000):
        cfrc = rng.normal(size=(6, 6)) * [5, 5, 5, 50, 50, 400]
        cfrc[[2, 4], 5] = np.abs(cfrc[[2, 4], 5])
        groups, feet = np.array([2, 4, 5], dtype=np.int64), np.array([2, 4], dtype=np.int64)
        root_com = rng.normal(size=3)
        forces, zmp = np.zeros((3, 3)), np.zeros(2)
        fz = feet_measurements_into(cfrc, groups, feet, root_com, forces, zmp)
        assert np.array_equal(forces, cfrc[groups, 3:])
        wrench = cfrc[2].copy()
        wrench += cfrc[4]
        assert fz == wrench[5]
        if wrench[5] > 1e-6:
            assert np.array_equal(zmp, zmp_of_wrench(root_com, wrench[3:], wrench[:3], 0.0))
        else:
            assert np.all(np.isnan(zmp))


def test_sense_feet_is_the_code_and_the_feet_measurements(standing_plant):
    """The one-call sensing after a step returns what its two parts return."""
    plant = standing_plant
    d = plant.data
    n = len(plant.groups)
    mujoco.mj_rnePostConstraint(plant.model, d)
    forces_a, zmp_a, forces_b, zmp_b = np.zeros((n, 3)), np.zeros(2), np.zeros((n, 3)), np.zeros(2)
    code, fz = sense_feet_into(d.contact.geom, d.ncon, plant._geom_body, plant._body_bits,
                               plant._is_ground_geom, plant._is_foot_geom, plant._cfrc,
                               plant._group_bodies, plant._foot_bodies, plant._subtree_com,
                               plant._root_body, forces_a, zmp_a)
    assert code == contact_code(d.contact.geom, d.ncon, plant._geom_body, plant._body_bits,
                                plant._is_ground_geom, plant._is_foot_geom)
    assert fz == feet_measurements_into(plant._cfrc, plant._group_bodies, plant._foot_bodies,
                                        plant._subtree_com[plant._root_body], forces_b, zmp_b)
    assert np.array_equal(forces_a, forces_b) and np.array_equal(zmp_a, zmp_b)
    feet = [i for i, g in enumerate(plant.groups) if g in plant.robot.foot_groups]
    assert all(code & (2 << i) for i in feet) and not code & 1 and fz > 0  # standing


def test_feet_measurements_against_mujoco_contact_forces(model1, standing_plant):
    """The feet's force and ZMP from the per-body wrenches equal those of MuJoCo's contact
    forces (mj_contactForce in each contact's frame, at the contact points)."""
    plant = standing_plant
    m, d = plant.model, plant.data
    forces = np.zeros((len(plant.groups), 3))
    zmp, fz, _ = plant.measure_contacts(forces)
    total, moment_about_origin = np.zeros(3), np.zeros(3)
    f6 = np.zeros(6)
    feet = set(plant._foot_bodies.tolist())
    for i in range(d.ncon):
        contact = d.contact[i]
        mujoco.mj_contactForce(m, d, i, f6)
        force = contact.frame.reshape(3, 3).T @ f6[:3]  # on geom2, world frame
        for geom, sign in ((contact.geom1, -1.0), (contact.geom2, 1.0)):
            if int(m.geom_bodyid[geom]) in feet:
                total += sign * force
                moment_about_origin += np.cross(contact.pos, sign * force)
    assert fz == pytest.approx(total[2], rel=1e-9)
    assert fz == pytest.approx(model1.mass_kg * 9.81, rel=0.05)  # standing still
    expected = np.array([-moment_about_origin[1], moment_about_origin[0]]) / total[2]
    assert np.allclose(zmp, expected, atol=1e-9)
    assert np.allclose(forces[[plant.groups.index(g) for g in ("left_foot", "right_foot")]]
                       .sum(axis=0), total, rtol=1e-9, atol=1e-9)


def test_tick_row_layout_round_trip():
    rng = np.random.default_rng(5)
    n_joints, n_sites = 7, 6
    layout = tick_row_layout(n_joints, n_sites)
    width = max(cols.stop for cols, _ in layout.values())
    values = {name: rng.normal(size=shape) if shape else float(rng.normal())
              for name, (_, shape) in layout.items() if name not in (
                  "rotations", "site_positions", "site_forces_commanded")}
    rotations = rng.normal(size=(3, 3, 3))
    site_xpos = rng.normal(size=(10, 3))
    site_ids = np.array([9, 1, 2, 3, 4, 0], dtype=np.int64)
    active = np.array([1, 4, 5], dtype=np.int64)  # not consecutive
    forces = rng.normal(size=(3, 3))
    row = np.zeros(width)
    v = values
    fixed = tick_row_into(row, v["t"], v["com"], v["com_ref"], v["com_velocity"],
                          v["com_velocity_ref"], v["zmp_desired"], v["force_desired"],
                          v["moment_desired"], v["zmp_truncated"], v["solve_time_us"],
                          v["tick_time_us"], v["kinematics_time_us"], v["torques"],
                          rotations[0], rotations[1], rotations[2], v["zmp_measured"],
                          v["normal_force_measured"], v["kinetic_energy_J"], v["push_power_W"],
                          v["non_foot_contact"], v["joint_velocities"], v["com_stiffness"],
                          site_xpos, site_ids, forces, active)
    assert fixed == layout["site_positions"][0].start
    for name, value in values.items():
        cols, shape = layout[name]
        assert np.array_equal(row[cols].reshape(shape), value), name
    cols, shape = layout["rotations"]
    assert np.array_equal(row[cols].reshape(shape), rotations)
    cols, shape = layout["site_positions"]
    assert np.array_equal(row[cols].reshape(shape), site_xpos[site_ids])
    cols, shape = layout["site_forces_commanded"]
    expected = np.zeros(shape)
    expected[active] = forces
    assert np.array_equal(row[cols].reshape(shape), expected)


def test_loop_time_covers_the_run(model1):
    import qpforce

    log = qpforce.simulate(model1, scenarios.make_scenario("squat"), solvers.make("pinv"), 0.3)
    loop = log["loop_time_us"]
    assert np.all(loop > 0) and np.all(loop >= log["tick_time_us"])
    # every tick is timed once; the derived series at the end are not in it
    assert 0.5 * log.wall_time_s < loop.sum() * 1e-6 <= log.wall_time_s


def test_recorder_takes_a_reference_of_lists(model1):
    """A user's scenario may hand plain lists: the compiled row copy falls back to floats."""
    import dataclasses

    import qpforce

    class ListSquat(type(scenarios.make_scenario("squat"))):
        def reference(self, time_s):
            ref = super().reference(time_s)
            return dataclasses.replace(ref, com_position=ref.com_position.tolist(),
                                       com_velocity=ref.com_velocity.tolist())

    plain = qpforce.simulate(model1, scenarios.make_scenario("squat"), solvers.make("pinv"), 0.3)
    lists = qpforce.simulate(model1, ListSquat(), solvers.make("pinv"), 0.3)
    assert not lists.fell
    assert np.array_equal(lists["com_ref"], plain["com_ref"])
    assert np.array_equal(lists["com_velocity_ref"], plain["com_velocity_ref"])
    assert np.array_equal(lists["torques"], plain["torques"])


def test_free_flyer_state_is_the_python_conversion_bit_for_bit():
    """The plant's compiled state conversion against mujoco_to_pinocchio (random states,
    quaternions of any norm, large velocities), and a round trip through the inverse."""
    rng = np.random.default_rng(11)
    for n_joints in (0, 1, 23):
        for _ in range(300):
            qpos = rng.normal(size=7 + n_joints) * rng.choice([1e-3, 1.0, 1e3])
            qvel = rng.normal(size=6 + n_joints) * rng.choice([1e-3, 1.0, 1e3])
            q, v = free_flyer_state(qpos, qvel)
            q_py, v_py = mujoco_to_pinocchio(qpos, qvel)
            assert q.tobytes() == q_py.tobytes() and v.tobytes() == v_py.tobytes()
    qpos = np.r_[0.1, -0.2, 0.8, np.array([0.9, 0.1, -0.3, 0.2]) / np.linalg.norm(
        [0.9, 0.1, -0.3, 0.2]), rng.normal(size=5)]
    qvel = rng.normal(size=11)
    back = pinocchio_to_mujoco(*free_flyer_state(qpos, qvel))  # world velocity recovered
    np.testing.assert_allclose(back[0], qpos, atol=1e-15)
    np.testing.assert_allclose(back[1], qvel, atol=1e-14)


def _hull_distance(points_xy: np.ndarray, point_xy: np.ndarray) -> float:
    """The signed distance of a point to the convex hull of ``points_xy`` from scipy's qhull
    (> 0 outside): the nearest of the hull's edges, the sign from its facet equations."""
    from scipy.spatial import ConvexHull

    hull = ConvexHull(points_xy)
    vertices = points_xy[hull.vertices]
    nearest = np.inf
    for a, b in zip(vertices, np.roll(vertices, -1, axis=0), strict=True):
        u = np.clip((point_xy - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        nearest = min(nearest, float(np.linalg.norm(point_xy - (a + u * (b - a)))))
    inside = np.all(hull.equations[:, :2] @ point_xy + hull.equations[:, 2] <= 0.0)
    return -nearest if inside else nearest


def test_com_beyond_support_is_the_distance_to_qhulls_hull(rng):
    """Random contact groups, some in contact, sites in any order: the kernel's signed
    distance is the one of scipy's convex hull (an independent hull algorithm)."""
    checked = 0
    for _ in range(400):
        n_groups, per = int(rng.integers(1, 4)), int(rng.integers(3, 6))
        sites = rng.normal(size=(n_groups * per, 3)) * 0.1
        ids = rng.permutation(n_groups * per).astype(np.int64)
        start = np.arange(n_groups, dtype=np.int64) * per
        flags = rng.random(n_groups) < 0.7
        com = np.r_[rng.normal(size=2) * 0.15, 0.8]
        got = com_beyond_support_m(com, sites, ids, flags, start, start + per)
        if not flags.any():
            assert np.isnan(got)
            continue
        points = np.concatenate([sites[ids[start[g]:start[g] + per], :2]
                                 for g in np.flatnonzero(flags)])
        assert got == pytest.approx(_hull_distance(points, com[:2]), abs=1e-12)
        checked += 1
    assert checked > 200


def test_com_beyond_support_of_a_com_that_is_not_finite_is_nan():
    sites = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    for com in ([np.nan, 0.0, 0.8], [0.0, np.inf, 0.8]):
        assert np.isnan(com_beyond_support_m(
            np.array(com), sites, np.arange(3, dtype=np.int64), np.array([True]),
            np.array([0], dtype=np.int64), np.array([3], dtype=np.int64)))


@pytest.mark.parametrize("points, com, expected", [
    ([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]], [0.3, 0.4], 0.5),  # one point, repeated
    ([[0.0, 0.0], [1.0, 0.0], [0.5, 0.0]], [0.5, 0.2], 0.2),  # collinear: a segment
    ([[0.0, 0.0], [1.0, 0.0], [0.5, 0.0]], [1.3, -0.4], 0.5),  # beyond its end
    ([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], [0.5, 0.4], -0.4),  # inside
    ([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], [1.0, 0.5], 0.0),  # on an edge
])
def test_com_beyond_support_of_degenerate_supports(points, com, expected):
    sites = np.c_[np.array(points), np.zeros(len(points))]
    got = com_beyond_support_m(np.r_[com, 0.8], sites, np.arange(len(points), dtype=np.int64),
                               np.array([True]), np.array([0], dtype=np.int64),
                               np.array([len(points)], dtype=np.int64))
    assert got == pytest.approx(expected, abs=1e-12)
