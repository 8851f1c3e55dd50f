"""Vectorised rotation maths in numpy (no bpy): quaternions (w, x, y, z), matrices, Euler angles.

Conventions match ``mathutils``: Hamilton quaternions acting on column vectors, and a Blender
Euler order such as ``'XYZ'`` means X is applied first, i.e. R = Rz @ Ry @ Rx.
"""

import numpy as np

_AXIS = {"X": 0, "Y": 1, "Z": 2}


def qmul(a, b):
    """Hamilton product a * b of quaternion arrays (..., 4), broadcasting."""
    aw, ax, ay, az = np.moveaxis(np.asarray(a, dtype=np.float64), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, dtype=np.float64), -1, 0)
    return np.stack(
        (
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ),
        axis=-1,
    )


def qconj(q):
    """Conjugate (the inverse of a unit quaternion)."""
    q = np.array(q, dtype=np.float64, copy=True)
    q[..., 1:] *= -1.0
    return q


def qnormalize(q):
    """Unit quaternions; zero-norm inputs become the identity."""
    q = np.asarray(q, dtype=np.float64)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    out = np.divide(q, n, out=np.zeros_like(q), where=n > 0.0)
    out[..., 0] = np.where(n[..., 0] > 0.0, out[..., 0], 1.0)
    return out


def qrotate(q, v):
    """Rotate vectors v (..., 3) by unit quaternions q (..., 4)."""
    q = np.asarray(q, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    u = q[..., 1:]
    w = q[..., :1]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def rotate(m, v):
    """m[j] @ v[..., j, :] for matrices m (J, 3, 3) and vectors v (..., J, 3)."""
    return v[..., 0:1] * m[:, :, 0] + v[..., 1:2] * m[:, :, 1] + v[..., 2:3] * m[:, :, 2]


def rotate_transposed(m, v):
    """m[j].T @ v[..., j, :] for matrices m (J, 3, 3) and vectors v (..., J, 3)."""
    return v[..., 0:1] * m[:, 0, :] + v[..., 1:2] * m[:, 1, :] + v[..., 2:3] * m[:, 2, :]


def quat_to_matrix(q):
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4)."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    m = np.empty(w.shape + (3, 3))
    m[..., 0, 0] = 1 - 2 * (y * y + z * z)
    m[..., 0, 1] = 2 * (x * y - w * z)
    m[..., 0, 2] = 2 * (x * z + w * y)
    m[..., 1, 0] = 2 * (x * y + w * z)
    m[..., 1, 1] = 1 - 2 * (x * x + z * z)
    m[..., 1, 2] = 2 * (y * z - w * x)
    m[..., 2, 0] = 2 * (x * z - w * y)
    m[..., 2, 1] = 2 * (y * z + w * x)
    m[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return m


def matrix_to_quat(m):
    """Unit quaternions (..., 4) with w >= 0 of rotation matrices (..., 3, 3).

    Uses the largest of the four candidate divisors for every element (Shepperd), so it is stable
    for any rotation.
    """
    m = np.asarray(m, dtype=np.float64)
    m00, m11, m22 = m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]
    t = np.stack((m00 + m11 + m22, m00 - m11 - m22, -m00 + m11 - m22, -m00 - m11 + m22), -1)
    k = np.argmax(t, axis=-1)
    r = np.sqrt(np.maximum(1.0 + np.take_along_axis(t, k[..., None], -1)[..., 0], 1e-300))
    s = 0.5 / r
    d21, d02, d10 = (
        m[..., 2, 1] - m[..., 1, 2],
        m[..., 0, 2] - m[..., 2, 0],
        m[..., 1, 0] - m[..., 0, 1],
    )
    a01, a02, a12 = (
        m[..., 0, 1] + m[..., 1, 0],
        m[..., 0, 2] + m[..., 2, 0],
        m[..., 1, 2] + m[..., 2, 1],
    )
    cand = np.stack(
        (
            np.stack((0.5 * r, d21 * s, d02 * s, d10 * s), -1),
            np.stack((d21 * s, 0.5 * r, a01 * s, a02 * s), -1),
            np.stack((d02 * s, a01 * s, 0.5 * r, a12 * s), -1),
            np.stack((d10 * s, a02 * s, a12 * s, 0.5 * r), -1),
        ),
        -2,
    )
    q = np.take_along_axis(cand, k[..., None, None], -2)[..., 0, :]
    q = np.where(q[..., :1] < 0.0, -q, q)
    return qnormalize(q)


def make_continuous(q, axis=0):
    """Flip quaternion signs along ``axis`` (time) so neighbours lie in the same hemisphere.

    The rotations are unchanged; component-wise interpolation between keys (what F-curves do)
    then takes the short way round.
    """
    q = np.asarray(q, dtype=np.float64)
    qa = np.moveaxis(q, axis, 0)
    if qa.shape[0] < 2:
        return q.copy()
    dots = np.einsum("...k,...k->...", qa[1:], qa[:-1])
    flips = np.where(dots < 0.0, -1.0, 1.0)
    sign = np.concatenate((np.ones_like(flips[:1]), np.cumprod(flips, axis=0)), axis=0)
    return np.moveaxis(qa * sign[..., None], 0, axis)


def axis_angle_to_quat(axis_index, angle):
    """Quaternions of rotations by ``angle`` (radians, array) about a coordinate axis (0, 1, 2)."""
    angle = np.asarray(angle, dtype=np.float64)
    q = np.zeros(angle.shape + (4,))
    q[..., 0] = np.cos(0.5 * angle)
    q[..., 1 + axis_index] = np.sin(0.5 * angle)
    return q


def euler_to_quat(euler, order="XYZ"):
    """Quaternions of Euler angles (..., 3) given as (x, y, z) radians, Blender order ``order``."""
    euler = np.asarray(euler, dtype=np.float64)
    q = None
    for ch in order:  # the first axis of the order is applied first (rightmost factor)
        i = _AXIS[ch]
        qi = axis_angle_to_quat(i, euler[..., i])
        q = qi if q is None else qmul(qi, q)
    return q


def _euler_from_matrix_pair(m, order):
    """Both Euler solutions (2, ..., 3) for rotation matrices m (..., 3, 3), Blender order."""
    i, j, k = (_AXIS[c] for c in order)
    parity = (j - i) % 3 == 2  # odd permutation (e.g. XZY)
    mat = np.asarray(m, dtype=np.float64)
    # Blender's mat3_normalized_to_eulO_ex works on the transposed index pattern below.
    cy = np.hypot(mat[..., i, i], mat[..., j, i])
    e1 = np.empty(mat.shape[:-2] + (3,))
    e2 = np.empty_like(e1)
    big = cy > 16.0 * np.finfo(np.float32).eps
    e1i = np.arctan2(mat[..., k, j], mat[..., k, k])
    e1j = np.arctan2(-mat[..., k, i], cy)
    e1k = np.arctan2(mat[..., j, i], mat[..., i, i])
    e2i = np.arctan2(-mat[..., k, j], -mat[..., k, k])
    e2j = np.arctan2(-mat[..., k, i], -cy)
    e2k = np.arctan2(-mat[..., j, i], -mat[..., i, i])
    # Gimbal lock: the i and k angles are not separable; put everything on i.
    gi = np.arctan2(-mat[..., j, k], mat[..., j, j])
    e1[..., i] = np.where(big, e1i, gi)
    e1[..., j] = e1j
    e1[..., k] = np.where(big, e1k, 0.0)
    e2[..., i] = np.where(big, e2i, gi)
    e2[..., j] = np.where(big, e2j, e1j)
    e2[..., k] = np.where(big, e2k, 0.0)
    if parity:
        e1, e2 = -e1, -e2
    return np.stack((e1, e2))


def quat_to_euler(q, order="XYZ"):
    """Euler angles (..., 3) of unit quaternions, Blender order, each axis in [-pi, pi]."""
    pair = _euler_from_matrix_pair(quat_to_matrix(q), order)
    pick = np.sum(np.abs(pair[0]), -1) <= np.sum(np.abs(pair[1]), -1)
    return np.where(pick[..., None], pair[0], pair[1])


def _wrap_near(e, ref):
    """Add multiples of 2 pi to each angle of ``e`` so it lies within pi of ``ref``."""
    return e - 2.0 * np.pi * np.round((e - ref) / (2.0 * np.pi))


def quat_to_euler_continuous(q, order="XYZ"):
    """Euler angles (F, ..., 3) of unit quaternions (F, ..., 4), continuous along axis 0.

    Frame 0 takes the solution Blender's ``to_euler(order)`` gives; each later frame takes, of the
    two equivalent Euler triples (each shifted by multiples of 2 pi), the one nearest the
    previous frame's angles, like ``Matrix.to_euler(order, compat)`` chained over frames.
    """
    q = np.asarray(q, dtype=np.float64)
    pair = _euler_from_matrix_pair(quat_to_matrix(q), order)  # (2, F, ..., 3)
    out = np.empty(q.shape[:-1] + (3,))
    out[0] = quat_to_euler(q[:1], order)[0]
    for f in range(1, q.shape[0]):
        prev = out[f - 1]
        a = _wrap_near(pair[0, f], prev)
        b = _wrap_near(pair[1, f], prev)
        da = np.sum(np.abs(a - prev), -1)
        db = np.sum(np.abs(b - prev), -1)
        out[f] = np.where((da <= db)[..., None], a, b)
    return out
