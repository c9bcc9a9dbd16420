"""Triangle meshes of the body's capsules (for glTF), built from plain arrays.

A capsule is a segment a-b with a radius: a UV sphere cut at its equator, the two halves
pushed apart along the axis.  Its normals are the sphere's normals, exactly.
"""
from __future__ import annotations

import numpy as np

from humo.model.rotations import euler_zyx_to_matrix


def capsule_mesh(a: np.ndarray, b: np.ndarray, radius: float, segments: int = 16,
                 rings: int = 6) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mesh of the capsule a (3,) - b (3,) [m] with ``radius`` [m].

    ``segments`` around the axis, ``rings`` latitude steps per hemisphere.
    Returns vertices (V, 3) float, normals (V, 3) float (unit), faces (F, 3) int
    (counter-clockwise seen from outside).
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    axis = b - a
    length = float(np.linalg.norm(axis))
    w = axis / length if length > 1e-12 else np.array([0.0, 0.0, 1.0])
    u = np.cross(w, [1.0, 0.0, 0.0] if abs(w[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    # latitudes from the south pole (-pi/2) to the north pole; the equator appears twice, once
    # for each half, so the band between the copies is the cylinder.
    lat = np.concatenate([np.linspace(-np.pi / 2, 0.0, rings + 1), np.linspace(0.0, np.pi / 2, rings + 1)])
    lift = np.r_[np.zeros(rings + 1), np.full(rings + 1, length)]
    lon = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    cl, sl = np.cos(lat)[:, None], np.sin(lat)[:, None]
    n = (cl * np.cos(lon))[..., None] * u + (cl * np.sin(lon))[..., None] * v + np.broadcast_to(sl[..., None] * w, (len(lat), segments, 3))
    verts = a + radius * n + lift[:, None, None] * w
    R = len(lat)
    i, j = np.meshgrid(np.arange(R - 1), np.arange(segments), indexing="ij")
    p00 = i * segments + j
    p01 = i * segments + (j + 1) % segments
    p10 = (i + 1) * segments + j
    p11 = (i + 1) * segments + (j + 1) % segments
    faces = np.concatenate([np.stack([p00, p01, p11], -1).reshape(-1, 3),
                            np.stack([p00, p11, p10], -1).reshape(-1, 3)])
    # rows at the poles collapse to a point: drop their zero-area triangles
    area2 = np.linalg.norm(np.cross(verts.reshape(-1, 3)[faces[:, 1]] - verts.reshape(-1, 3)[faces[:, 0]],
                                    verts.reshape(-1, 3)[faces[:, 2]] - verts.reshape(-1, 3)[faces[:, 0]]), axis=1)
    faces = faces[area2 > 1e-12 * max(radius, 1e-3) ** 2]
    return verts.reshape(-1, 3), n.reshape(-1, 3), faces.astype(np.int64)


def local_rotations(model, Q: np.ndarray) -> np.ndarray:
    """Every body's rotation relative to its parent, ``A Rz(rz) Ry(ry) Rx(rx) A^T`` (the root:
    ``Rz(yaw) Ry(pitch) Rx(roll)``): (T, 38) -> (T, B, 3, 3).  Written from the model's
    definition rather than taken from the kinematics internals, so the exports and the FK
    they are tested against are two separate computations."""
    Qf = np.asarray(Q, dtype=float).reshape(-1, 38)
    M = joint_matrices(model, Qf)
    A = model.body_axes
    return np.einsum("bij,tbjk,blk->tbil", A, M, A)


def joint_matrices(model, Qf: np.ndarray) -> np.ndarray:
    """``Rz(rz) Ry(ry) Rx(rx)`` of every body from q (dropped DOFs 0): (N, 38) -> (N, B, 3, 3)."""
    idx = model.body_dof  # (B, 3) slots x, y, z
    ang = np.where(idx >= 0, Qf[:, np.maximum(idx, 0)], 0.0)  # (N, B, 3) as x, y, z
    return euler_zyx_to_matrix(ang[..., ::-1])
