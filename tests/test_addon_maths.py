"""The add-on's numpy rotation maths against Blender's own ``mathutils``."""

from __future__ import annotations

import numpy as np
import pytest

ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")

pytestmark = pytest.mark.blender


@pytest.fixture(scope="module")
def mx(addon):
    return addon.common.maths


def random_quats(rng, shape):
    q = rng.normal(size=shape + (4,))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def test_quaternion_products_and_matrices_match_mathutils(mx):
    from mathutils import Quaternion, Vector

    rng = np.random.default_rng(0)
    a, b = random_quats(rng, (50,)), random_quats(rng, (50,))
    ab = mx.qmul(a, b)
    v = rng.normal(size=(50, 3))
    for i in range(50):
        qa, qb = Quaternion(a[i]), Quaternion(b[i])
        np.testing.assert_allclose(ab[i], list(qa @ qb), atol=1e-6)
        np.testing.assert_allclose(mx.quat_to_matrix(a[i]), np.array(qa.to_matrix()), atol=1e-6)
        np.testing.assert_allclose(mx.qrotate(a[i], v[i]), list(qa @ Vector(v[i])), atol=1e-5)
    back = mx.matrix_to_quat(mx.quat_to_matrix(a))
    np.testing.assert_allclose(np.abs(np.sum(back * a, -1)), 1.0, atol=1e-12)
    assert (back[:, 0] >= 0).all()
    # the 180 degree cases that break the trace-only formula
    flips = np.array([[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [0, 0.6, 0.8, 0]], dtype=float)
    np.testing.assert_allclose(
        np.abs(np.sum(mx.matrix_to_quat(mx.quat_to_matrix(flips)) * flips, -1)), 1.0, atol=1e-12
    )


@pytest.mark.parametrize("order", ORDERS)
def test_euler_to_quat_matches_mathutils(mx, order):
    from mathutils import Euler

    rng = np.random.default_rng(1)
    angles = rng.uniform(-4.0, 4.0, size=(100, 3))
    ours = mx.euler_to_quat(angles, order)
    theirs = np.array([list(Euler(e, order).to_quaternion()) for e in angles])
    np.testing.assert_allclose(np.abs(np.sum(ours * theirs, -1)), 1.0, atol=1e-6)


@pytest.mark.parametrize("order", ORDERS)
def test_continuous_euler_matches_chained_to_euler_compat(mx, order):
    """Each frame equals ``Quaternion.to_euler(order, previous)``, as Blender's own importer
    makes Euler curves continuous, over a path with big steps and many wraps."""
    from mathutils import Quaternion

    rng = np.random.default_rng(2)
    n = 1500
    steps = rng.normal(size=(n, 3, 4))
    steps[..., 0] = 6.0  # rotations of up to about 40 degrees a frame
    steps /= np.linalg.norm(steps, axis=-1, keepdims=True)
    path = np.empty_like(steps)
    path[0] = random_quats(rng, (3,))
    for f in range(1, n):
        path[f] = mx.qmul(steps[f], path[f - 1])
    path[rng.random((n, 3)) < 0.3] *= -1.0  # sign flips must not matter
    euler = mx.quat_to_euler_continuous(path, order)
    for j in range(3):
        prev = Quaternion(path[0, j]).to_euler(order)
        np.testing.assert_allclose(euler[0, j], list(prev), atol=1e-5)
        for f in range(1, n):
            prev = Quaternion(path[f, j]).to_euler(order, prev)
            np.testing.assert_allclose(euler[f, j], list(prev), atol=1e-4)
    back = mx.euler_to_quat(euler, order)
    np.testing.assert_allclose(np.abs(np.sum(back * path, -1)), 1.0, atol=1e-12)
    assert np.abs(np.diff(euler, axis=0)).max() < np.pi


def test_make_continuous_keeps_rotations_and_hemisphere(mx):
    rng = np.random.default_rng(3)
    q = random_quats(rng, (200, 4))
    q[1:] = q[:1] + 0.05 * np.cumsum(rng.normal(size=(199, 4, 4)), axis=0)
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    signs = np.where(rng.random((200, 4, 1)) < 0.5, -1.0, 1.0)
    out = mx.make_continuous(q * signs)
    np.testing.assert_allclose(np.abs(out), np.abs(q), atol=1e-15)
    assert (np.sum(out[1:] * out[:-1], -1) >= 0).all()
    out_t = mx.make_continuous((q * signs).transpose(1, 0, 2), axis=1)
    np.testing.assert_allclose(out_t.transpose(1, 0, 2), out, atol=1e-15)
