"""The vectorized attitude helpers against pinocchio's per-rotation functions."""

import numpy as np
import pinocchio as pin
import pytest

from qpforce.control.attitude import (
    fitted_rotations,
    orientation_error,
    rotation_angles,
    rotation_rpy,
    rpy_of,
    rpy_of_rotations,
)


def _rotations(rng, n):
    """Random rotations, with small angles, angles near pi and pitches near +-pi/2."""
    out = [pin.exp3(rng.normal(size=3) * s) for s in rng.choice([1e-7, 1e-3, 0.3, 2.0], n)]
    out += [pin.exp3(np.pi * (1 - 1e-9) * v / np.linalg.norm(v)) for v in rng.normal(size=(5, 3))]
    out += [rotation_rpy(*rng.uniform(-3, 3, 3)) for _ in range(n)]
    out += [rotation_rpy(r, np.pi / 2 - d, y) for r, d, y in
            zip(rng.uniform(-3, 3, 5), [1e-2, 1e-3, 2e-3, 0.05, 0.2], rng.uniform(-3, 3, 5),
                strict=True)]
    return np.array(out)


def test_rpy_of_many_rotations_is_pinocchios_one_by_one():
    rots = _rotations(np.random.default_rng(0), 300)
    ours = rpy_of_rotations(rots)
    theirs = np.array([rpy_of(r) for r in rots])
    wrapped = np.angle(np.exp(1j * (ours - theirs)))  # roll and yaw are defined modulo 2 pi
    assert np.abs(wrapped).max() < 1e-9
    # and each triple rebuilds its rotation
    rebuilt = np.array([rotation_rpy(*a) for a in ours])
    assert np.abs(rebuilt - rots).max() < 1e-9


def test_fitted_rotations_recover_a_rigid_motion_of_a_sole():
    """Four coplanar corners (a sole) moved by random rotations and translations give their
    rotations back, never a reflection; noise of 0.1 mm on the corners moves the fit by
    less than 5 mrad; no ticks give no rotations, a non-finite tick a NaN one."""
    rng = np.random.default_rng(2)
    sole = np.array([[0.1, 0.05, 0.0], [0.1, -0.05, 0.0], [-0.05, -0.05, 0.0],
                     [-0.05, 0.05, 0.0]])
    rots = _rotations(rng, 100)
    moved = np.einsum("nij,kj->nki", rots, sole) + rng.normal(size=(len(rots), 1, 3))
    fit = fitted_rotations(sole, moved)
    assert np.abs(fit - rots).max() < 1e-9
    assert np.allclose(np.linalg.det(fit), 1.0)
    noisy = moved + rng.normal(scale=1e-4, size=moved.shape)
    assert rotation_angles(np.einsum("nji,njk->nik", fitted_rotations(sole, noisy),
                                     rots)).max() < 5e-3
    assert fitted_rotations(sole, moved[:0]).shape == (0, 3, 3)
    moved[3, 2, 1] = np.nan  # a diverged sample: its rotation NaN, the others unchanged
    with_nan = fitted_rotations(sole, moved)
    assert np.isnan(with_nan[3]).all() and np.array_equal(np.delete(with_nan, 3, axis=0),
                                                          np.delete(fit, 3, axis=0))


def test_rotation_angles_are_the_norms_of_pinocchios_log():
    rots = _rotations(np.random.default_rng(1), 300)
    ours = rotation_angles(rots)
    theirs = np.array([np.linalg.norm(orientation_error(r, np.eye(3))) for r in rots])
    assert np.abs(ours - theirs).max() < 1e-7  # pinocchio's acos branch near 0 and pi
    assert np.all((ours >= 0) & (ours <= np.pi))
    small = theirs < 1e-3
    assert np.allclose(ours[small], theirs[small], rtol=1e-6, atol=1e-12)


@pytest.mark.parametrize("shape", [(0, 3, 3), (1, 3, 3)])
def test_the_helpers_keep_the_leading_axis(shape):
    rots = np.broadcast_to(np.eye(3), shape)
    assert rpy_of_rotations(rots).shape == (shape[0], 3)
    assert rotation_angles(rots).shape == (shape[0],)


def test_compiled_log3_is_pinocchios():
    """log3_into against pinocchio's log3: the same bits on this machine's builds (a few ulp
    are allowed: the two compilers may pick other instructions elsewhere), the same vector
    for nearly orthonormal matrices and every layout; near pi it declines (pinocchio's
    singular branch) and orientation_error hands those to pinocchio."""
    from qpforce.control.attitude import log3_into

    rng = np.random.default_rng(2)
    out = np.empty(3)
    rots = list(_rotations(rng, 400))
    rots += [r + rng.normal(size=(3, 3)) * 1e-9 for r in rots[:200]]  # not quite orthonormal
    declined = 0
    for r in rots:
        for layout in (r, np.asfortranarray(r), r.T):
            theirs = pin.log3(layout)
            if not log3_into(layout, out):
                declined += 1
                assert np.linalg.norm(theirs) > np.pi - 1e-2
                assert np.array_equal(orientation_error(layout, np.eye(3)), theirs)
                continue
            assert np.all(np.abs(out - theirs) <= 4 * np.spacing(np.abs(theirs).max() + 1.0))
    assert declined > 0  # the rotations near pi reached the fallback
    assert log3_into(np.eye(3), out) and np.array_equal(out, np.zeros(3))


def test_orientation_error_is_log_of_the_relative_rotation():
    """log(R R_ref^T) by the compiled path and by pinocchio on numpy's product agree, for
    the shared identity, C and Fortran references, and lists (numpy's path)."""
    from qpforce.control.attitude import IDENTITY

    rng = np.random.default_rng(3)
    for _ in range(500):
        r, ref = (pin.exp3(rng.normal(size=3)) for _ in range(2))
        expected = pin.log3(r @ ref.T)
        for given in (ref, np.asfortranarray(ref), ref.tolist()):
            np.testing.assert_allclose(orientation_error(r, given), expected, atol=1e-12)
        np.testing.assert_allclose(orientation_error(r, IDENTITY), pin.log3(r), atol=1e-15)


def test_is_rotation_is_numpys_allclose_and_determinant(rng):
    """The compiled check against numpy's allclose(M^T M, I, atol=1e-6) and det > 0, on
    rotations perturbed by 1e-8 to 1e-4 and on reflections."""
    import pinocchio as pin

    from qpforce.control.attitude import is_rotation

    agreed = {True: 0, False: 0}
    for _ in range(600):
        r = pin.exp3(rng.normal(size=3))
        r = r + rng.normal(size=(3, 3)) * 10.0 ** rng.uniform(-8, -4)
        if rng.random() < 0.2:
            r = r @ np.diag([1.0, 1.0, -1.0])
        expected = bool(np.allclose(r.T @ r, np.eye(3), atol=1e-6) and np.linalg.det(r) > 0)
        assert is_rotation(r) == expected
        agreed[expected] += 1
    assert min(agreed.values()) > 100
    assert not is_rotation(np.full((3, 3), np.nan))
