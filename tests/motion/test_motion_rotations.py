"""Rotations as rotations: Euler ↔ quaternion in every BVH order, continuity, slerp."""

import numpy as np
import pytest

from morph_app.core.errors import InputError
from morph_app.motion.kinematics import axis_rotation, euler_matrices
from morph_app.motion.rotations import (
    euler_to_quat,
    hemisphere_continuous,
    matrix_to_quat,
    quat_angle,
    quat_exp,
    quat_log,
    quat_to_euler,
    quat_to_matrix,
    slerp,
    yaw_angle,
    yaw_quat,
)

ORDERS = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]


@pytest.fixture
def rng():
    return np.random.default_rng(7)


@pytest.mark.parametrize("order", ORDERS + ["X", "Y", "Z", "ZX", "XY", "YZ"])
def test_euler_quaternion_and_matrix_agree_with_kinematics(order, rng):
    a = rng.uniform(-179, 179, (100, len(order)))
    q = euler_to_quat(order, a)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(quat_to_matrix(q), euler_matrices(order, a), atol=1e-12)
    back = matrix_to_quat(euler_matrices(order, a))
    np.testing.assert_allclose(back, q * np.sign(q[:, :1]), atol=1e-12)


@pytest.mark.parametrize("order", ORDERS + ["X", "Z", "ZX", "XY"])
def test_quat_to_euler_gives_the_same_rotation(order, rng):
    a = rng.uniform(-179, 179, (100, len(order)))
    if len(order) == 3:
        a[:, 1] = rng.uniform(-89, 89, 100)
    e = quat_to_euler(euler_to_quat(order, a), order)
    np.testing.assert_allclose(euler_matrices(order, e), euler_matrices(order, a), atol=1e-10)


def test_reference_reproduces_angles_beyond_180():
    # a continuous channel that passed 180°: the reference keeps the branch
    a = np.array([[200.0, 10.0, -350.0], [201.0, 11.0, -349.0]])
    e = quat_to_euler(euler_to_quat("ZYX", a), "ZYX", reference=a[0])
    np.testing.assert_allclose(e, a, atol=1e-9)


def test_euler_stays_continuous_through_gimbal_lock_and_wraps():
    # ZXY with the middle angle sweeping through 90° (the knees at X ≈ 87–88°) and
    # the outer ones crossing ±180°: written angles must change as little as the joint does
    s = np.linspace(0.0, 1.0, 200)
    a = np.c_[170 + 30 * s, 84 + 8 * np.sin(3 * s), -175 - 20 * s]
    q = euler_to_quat("ZXY", a)
    e = quat_to_euler(q, "ZXY", reference=a[0])
    np.testing.assert_allclose(euler_matrices("ZXY", e), euler_matrices("ZXY", a), atol=1e-9)
    assert np.abs(np.diff(e, axis=0)).max() < 3 * np.abs(np.diff(a, axis=0)).max() + 1e-9
    # frame by frame (no continuity), the principal solutions of the same rotations jump
    principal = np.vstack([quat_to_euler(q[f:f + 1], "ZXY") for f in range(len(q))])
    assert np.abs(np.diff(principal, axis=0)).max() > 90.0


def test_hemisphere_continuity_removes_sign_flips(rng):
    a = np.cumsum(rng.normal(0, 3, (300, 3)), axis=0)
    q = euler_to_quat("XYZ", a)
    flipped = q * np.where(rng.random(300) < 0.5, -1.0, 1.0)[:, None]
    c = hemisphere_continuous(flipped)
    assert np.all(np.sum(c[1:] * c[:-1], axis=1) >= 0)
    np.testing.assert_allclose(quat_to_matrix(c), quat_to_matrix(q), atol=1e-12)


def test_slerp_is_the_geodesic_and_takes_the_short_way():
    q0 = euler_to_quat("Z", np.array([[170.0]]))
    q1 = euler_to_quat("Z", np.array([[-170.0]]))
    mid = slerp(q0, q1, 0.5)
    # averaging Euler components would give 0°; the rotation half-way is 180°
    np.testing.assert_allclose(quat_to_matrix(mid)[0], axis_rotation("Z", np.pi), atol=1e-12)
    np.testing.assert_allclose(slerp(q0, q1, 0.0), q0, atol=1e-15)
    np.testing.assert_allclose(np.rad2deg(quat_angle(q0, q1)), 20.0, atol=1e-10)
    for t in (0.1, 0.3, 0.8):
        q = slerp(q0, q1, t)
        np.testing.assert_allclose(np.rad2deg(quat_angle(q0, q)), 20.0 * t, atol=1e-9)


def test_log_exp_and_heading(rng):
    r = rng.normal(0, 1, (50, 3))
    r *= np.minimum(1.0, 3.0 / np.linalg.norm(r, axis=1, keepdims=True))
    np.testing.assert_allclose(quat_log(quat_exp(r)), r, atol=1e-12)
    h = rng.uniform(-3, 3, 20)
    np.testing.assert_allclose(yaw_angle(yaw_quat(h)), h, atol=1e-12)


def test_bad_order_is_an_input_error():
    with pytest.raises(InputError, match="Euler order"):
        euler_to_quat("XX", np.zeros((1, 2)))


@pytest.mark.parametrize("order", ORDERS + ["X", "Y", "Z", "ZX", "XY", "YZ"])
@pytest.mark.parametrize("with_reference", [False, True])
def test_long_takes_choose_the_same_euler_branches_compiled(order, with_reference, rng,
                                                            monkeypatch):
    # a long take (COMPILED_FROM frames or more) takes the compiled loop: the same angles
    # as the Python loop, through gimbal lock, whole turns and frame-to-frame jumps
    import morph_app.motion.rotations as rot

    n = rot.COMPILED_FROM + 7
    s = np.linspace(0.0, 6.0, n)[:, None]
    angles = np.c_[170 + 400 * np.sin(s), 88 + 6 * np.sin(5 * s), -175 - 300 * s]
    angles[::97] += rng.uniform(-180, 180, (len(angles[::97]), 3))  # a few jumps
    k = len(order)
    base = angles.copy()
    base[:, k:] = 0.0  # a joint with fewer axes turns about its own
    q = euler_to_quat(order, base[:, :k]) if k < 3 else euler_to_quat(order, base)
    ref = base[0, :k] + 360.0 if with_reference else None
    fast = quat_to_euler(q, order, reference=ref)
    monkeypatch.setattr(rot, "COMPILED_FROM", 10 ** 9)
    slow = quat_to_euler(q, order, reference=ref)
    np.testing.assert_allclose(fast, slow, atol=1e-9, rtol=0)
    assert np.abs(np.diff(fast, axis=0)).max() < 360.0
