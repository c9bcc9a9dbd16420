"""Rotation glossary, written once for all of humo.

Conventions (every module uses these and no others):

- ``R``: rotation matrix, shape (..., 3, 3), acting on column vectors: ``v_world = R @ v_local``.
- ``T``: homogeneous transform, shape (..., 4, 4).
- ``p``: position, shape (..., 3), metres.
- Euler angles are always *intrinsic Z-Y-X* (yaw, pitch, roll):
  ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``.  This is the order of the root orientation in the
  configuration vector and, written with the angles of a joint's x, y and z DOF, the order CMU
  ASF/AMC files use (``rx ry rz`` values compose as ``Rz @ Ry @ Rx``).
- Quaternions are (w, x, y, z), scalar first, unit norm.  Pinocchio stores (x, y, z, w); the
  conversion lives in :mod:`humo.model.dynamics` only.
- Angles are radians everywhere except in YAML files and ASF/AMC text, which use degrees.
"""
from __future__ import annotations

import numpy as np


def rot_x(a: np.ndarray) -> np.ndarray:
    """Rotation about x by angle ``a`` (...,) [rad] -> (..., 3, 3)."""
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([o, z, z, z, c, -s, z, s, c], axis=-1).reshape(a.shape + (3, 3))


def rot_y(a: np.ndarray) -> np.ndarray:
    """Rotation about y by angle ``a`` (...,) [rad] -> (..., 3, 3)."""
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([c, z, s, z, o, z, -s, z, c], axis=-1).reshape(a.shape + (3, 3))


def rot_z(a: np.ndarray) -> np.ndarray:
    """Rotation about z by angle ``a`` (...,) [rad] -> (..., 3, 3)."""
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([c, -s, z, s, c, z, z, z, o], axis=-1).reshape(a.shape + (3, 3))


def euler_zyx_to_matrix(zyx: np.ndarray) -> np.ndarray:
    """(..., 3) angles (z, y, x) [rad] -> (..., 3, 3) ``Rz(z) @ Ry(y) @ Rx(x)``."""
    zyx = np.asarray(zyx, dtype=float)
    cz, cy, cx = np.cos(zyx[..., 0]), np.cos(zyx[..., 1]), np.cos(zyx[..., 2])
    sz, sy, sx = np.sin(zyx[..., 0]), np.sin(zyx[..., 1]), np.sin(zyx[..., 2])
    m = np.stack(
        [
            cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx,
            sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx,
            -sy, cy * sx, cy * cx,
        ],
        axis=-1,
    )
    return m.reshape(zyx.shape[:-1] + (3, 3))


def matrix_to_euler_zyx(R: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation -> (..., 3) angles (z, y, x) with y in [-pi/2, pi/2].

    At the singularity (|y| = pi/2) the roll is set to 0 and the yaw absorbs it.
    """
    R = np.asarray(R, dtype=float)
    sy = np.clip(-R[..., 2, 0], -1.0, 1.0)
    y = np.arcsin(sy)
    cy = np.sqrt(R[..., 0, 0] ** 2 + R[..., 1, 0] ** 2)
    regular = cy > 1e-9
    z = np.where(regular, np.arctan2(R[..., 1, 0], R[..., 0, 0]), np.arctan2(-R[..., 0, 1], R[..., 1, 1]))
    x = np.where(regular, np.arctan2(R[..., 2, 1], R[..., 2, 2]), 0.0)
    return np.stack([z, y, x], axis=-1)


def axis_angle_to_matrix(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rodrigues: unit ``axis`` (..., 3) and ``angle`` (...,) [rad] -> (..., 3, 3)."""
    axis = np.asarray(axis, dtype=float)
    angle = np.asarray(angle, dtype=float)
    K = skew(axis)
    s = np.sin(angle)[..., None, None]
    c = np.cos(angle)[..., None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def skew(v: np.ndarray) -> np.ndarray:
    """(..., 3) -> (..., 3, 3) cross-product matrix, ``skew(a) @ b == cross(a, b)``."""
    v = np.asarray(v, dtype=float)
    z = np.zeros_like(v[..., 0])
    return np.stack(
        [z, -v[..., 2], v[..., 1], v[..., 2], z, -v[..., 0], -v[..., 1], v[..., 0], z], axis=-1
    ).reshape(v.shape[:-1] + (3, 3))


def matrix_to_quat(R: np.ndarray) -> np.ndarray:
    """(..., 3, 3) -> (..., 4) unit quaternion (w, x, y, z) with w >= 0."""
    R = np.asarray(R, dtype=float)
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    # Shepperd's method: pick the largest diagonal term for numerical stability.
    t = np.stack([1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22], -1)
    k = np.argmax(t, axis=-1)
    q = np.empty(R.shape[:-2] + (4,))
    r = np.sqrt(np.maximum(np.take_along_axis(t, k[..., None], -1)[..., 0], 1e-300))
    cand = [
        np.stack([r, (R[..., 2, 1] - R[..., 1, 2]) / r, (R[..., 0, 2] - R[..., 2, 0]) / r, (R[..., 1, 0] - R[..., 0, 1]) / r], -1),
        np.stack([(R[..., 2, 1] - R[..., 1, 2]) / r, r, (R[..., 0, 1] + R[..., 1, 0]) / r, (R[..., 0, 2] + R[..., 2, 0]) / r], -1),
        np.stack([(R[..., 0, 2] - R[..., 2, 0]) / r, (R[..., 0, 1] + R[..., 1, 0]) / r, r, (R[..., 1, 2] + R[..., 2, 1]) / r], -1),
        np.stack([(R[..., 1, 0] - R[..., 0, 1]) / r, (R[..., 0, 2] + R[..., 2, 0]) / r, (R[..., 1, 2] + R[..., 2, 1]) / r, r], -1),
    ]
    for i in range(4):
        q = np.where((k == i)[..., None], cand[i], q)
    q = 0.5 * q
    q = np.where(q[..., :1] < 0, -q, q)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """(..., 4) quaternion (w, x, y, z), normalised here -> (..., 3, 3)."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    m = np.stack(
        [
            1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
        ],
        axis=-1,
    )
    return m.reshape(q.shape[:-1] + (3, 3))


def rotation_angle(Ra: np.ndarray, Rb: np.ndarray) -> np.ndarray:
    """Geodesic angle [rad] between rotations (..., 3, 3) and (..., 3, 3) -> (...,)."""
    tr = np.einsum("...ij,...ij->...", Ra, Rb)
    return np.arccos(np.clip((tr - 1.0) / 2.0, -1.0, 1.0))


def euler_zyx_rates_to_body(zyx: np.ndarray, rates: np.ndarray) -> np.ndarray:
    """Body-frame angular velocity from Z-Y-X Euler angles and their rates.

    zyx, rates: (..., 3) as (yaw, pitch, roll) and their time derivatives [rad/s].
    Returns omega expressed in the rotated (body) frame, (..., 3) [rad/s].
    """
    _, th, ph = zyx[..., 0], zyx[..., 1], zyx[..., 2]
    dps, dth, dph = rates[..., 0], rates[..., 1], rates[..., 2]
    sth, cth, sph, cph = np.sin(th), np.cos(th), np.sin(ph), np.cos(ph)
    return np.stack(
        [dph - sth * dps, cph * dth + cth * sph * dps, -sph * dth + cth * cph * dps], axis=-1
    )


def euler_zyx_body_acceleration(zyx: np.ndarray, rates: np.ndarray, accel: np.ndarray) -> np.ndarray:
    """Time derivative of :func:`euler_zyx_rates_to_body`, (..., 3) [rad/s^2]."""
    _, th, ph = zyx[..., 0], zyx[..., 1], zyx[..., 2]
    dps, dth, dph = rates[..., 0], rates[..., 1], rates[..., 2]
    aps, ath, aph = accel[..., 0], accel[..., 1], accel[..., 2]
    sth, cth, sph, cph = np.sin(th), np.cos(th), np.sin(ph), np.cos(ph)
    wx = aph - sth * aps - cth * dth * dps
    wy = (cph * ath - sph * dph * dth + cth * sph * aps
          - sth * dth * sph * dps + cth * cph * dph * dps)
    wz = (-sph * ath - cph * dph * dth + cth * cph * aps
          - sth * dth * cph * dps - cth * sph * dph * dps)
    return np.stack([wx, wy, wz], axis=-1)
