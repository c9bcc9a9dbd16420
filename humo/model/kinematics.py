"""Batched forward kinematics, capsules, centre of mass and Jacobians.

Every public function takes ``Q`` of shape (..., 38) with any leading batch axes and returns
arrays with the same leading axes.  Internally the batch is the *last* axis ("structure of
arrays": a rotation is (3, 3, N)), because numpy's small-matrix products are several times
faster that way than with (N, 3, 3) and ``matmul``; there is no Python loop over
configurations, only over the 17 bodies.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from humo.model.skeleton import DOF, HumanModel


class Pose(NamedTuple):
    """World placement of every body, batch last: R (B, 3, 3, N), p (B, 3, N) [m]."""

    R: np.ndarray
    p: np.ndarray


def _flat(Q: np.ndarray) -> tuple[np.ndarray, tuple[int, ...]]:
    Q = np.asarray(Q, dtype=float)
    if Q.shape[-1] != DOF:
        raise ValueError(f"configurations must have {DOF} values in the last axis, got shape {Q.shape}")
    lead = Q.shape[:-1]
    return Q.reshape(-1, DOF), lead


def _plan(model: HumanModel) -> dict:
    """Precomputed, per model: bodies grouped by how many DOFs their joint keeps, so that each
    group's local rotations come from one closed-form expression over (bodies, N) arrays."""
    if "plan" in model._cache:
        return model._cache["plan"]
    slots = model.body_dof
    full = [b for b in range(model.n_bodies) if np.all(slots[b] >= 0)]
    xz = [b for b in range(model.n_bodies) if slots[b, 0] >= 0 and slots[b, 1] < 0 and slots[b, 2] >= 0]
    single = [b for b in range(model.n_bodies) if (slots[b] >= 0).sum() == 1]
    other = set(range(model.n_bodies)) - set(full) - set(xz) - set(single)
    if other:
        raise ValueError(f"unsupported joint DOF pattern on bodies {sorted(other)}")
    A = model.body_axes
    kron = np.einsum("bik,bjl->bijkl", A, A).reshape(-1, 9, 9)  # vec(M) -> vec(A M A^T)
    s_axis = np.array([np.flatnonzero(slots[b] >= 0)[0] for b in single], dtype=int)
    w = np.stack([A[b][:, k] for b, k in zip(single, s_axis)]) if single else np.zeros((0, 3))
    K = np.stack([_skew(v) for v in w]) if single else np.zeros((0, 3, 3))
    plan = {
        "full": np.array(full), "xz": np.array(xz), "single": np.array(single),
        "kron_full": kron[full], "kron_xz": kron[xz],
        "dof_full": slots[full], "dof_xz": slots[xz], "dof_single": slots[single, s_axis] if single else np.zeros(0, int),
        "K1": K.reshape(-1, 9, 1), "K2": (K @ K).reshape(-1, 9, 1),
    }
    model._cache["plan"] = plan
    return plan


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _angles(model: HumanModel, Qf: np.ndarray) -> np.ndarray:
    """(N, 38) -> (3, B, N) joint angles per body slot (x, y, z); dropped slots are 0."""
    idx = model.body_dof.T  # (3, B)
    ang = Qf.T[np.maximum(idx, 0)]  # (3, B, N)
    return np.where((idx >= 0)[..., None], ang, 0.0)


def _local_rotations(model: HumanModel, Qf: np.ndarray) -> np.ndarray:
    """Joint rotations ``A Rz Ry Rx A^T`` of every body, (B, 3, 3, N)."""
    pl = _plan(model)
    n = Qf.shape[0]
    ang = np.ascontiguousarray(Qf[:, 3:].T)  # (35, N): the rotational DOFs only
    S = np.empty((DOF, n))
    C = np.empty((DOF, n))
    np.sin(ang, out=S[3:])
    np.cos(ang, out=C[3:])
    L = np.empty((model.n_bodies, 9, n))
    d = pl["dof_full"]
    if len(d):
        sx, sy, sz, cx, cy, cz = S[d[:, 0]], S[d[:, 1]], S[d[:, 2]], C[d[:, 0]], C[d[:, 1]], C[d[:, 2]]
        szsy, czsy = sz * sy, cz * sy
        M = np.stack([cz * cy, czsy * sx - sz * cx, czsy * cx + sz * sx,
                      sz * cy, szsy * sx + cz * cx, szsy * cx - cz * sx,
                      -sy, cy * sx, cy * cx], axis=1)  # (g, 9, N)
        L[pl["full"]] = np.matmul(pl["kron_full"], M)
    d = pl["dof_xz"]
    if len(d):
        sx, sz, cx, cz = S[d[:, 0]], S[d[:, 2]], C[d[:, 0]], C[d[:, 2]]
        z = np.zeros_like(sx)
        M = np.stack([cz, -sz * cx, sz * sx, sz, cz * cx, -cz * sx, z, sx, cx], axis=1)
        L[pl["xz"]] = np.matmul(pl["kron_xz"], M)
    d = pl["dof_single"]
    if len(d):
        L[pl["single"]] = (np.eye(3).reshape(1, 9, 1) + pl["K1"] * S[d][:, None, :]
                           + pl["K2"] * (1.0 - C[d])[:, None, :])
    # The root (body 0) uses yaw/pitch/roll as its z/y/x slots with A = I: covered by "full".
    return L.reshape(model.n_bodies, 3, 3, n)


def _levels(model: HumanModel) -> list[tuple[np.ndarray, np.ndarray]]:
    """Bodies grouped by depth in the tree, root excluded: [(bodies (k,), their parents (k,))].
    A level's bodies only need the level above, so FK is one batched product per level (6 for
    the human) instead of one per body (16): the per-call numpy overhead, not the arithmetic,
    is what small batches pay for."""
    if "levels" in model._cache:
        return model._cache["levels"]
    depth = np.zeros(model.n_bodies, int)
    for b in range(1, model.n_bodies):  # parents come before children
        depth[b] = depth[model.body_parent[b]] + 1
    out = [(np.flatnonzero(depth == d), np.asarray(model.body_parent)[depth == d]) for d in range(1, depth.max() + 1)]
    model._cache["levels"] = out
    return out


def pose_soa(model: HumanModel, Qf: np.ndarray) -> Pose:
    """World rotation and position of every body for (N, 38) configurations, batch last."""
    n = Qf.shape[0]
    L = _local_rotations(model, Qf)
    R = np.empty((model.n_bodies, 3, 3, n))
    p = np.empty((model.n_bodies, 3, n))
    R[0] = L[0]
    p[0] = Qf[:, 0:3].T
    origin = model.body_origin
    for bodies, parents in _levels(model):
        Rp = R[parents]                                            # (k, 3, 3, n)
        R[bodies] = np.einsum("kijn,kjln->kiln", Rp, L[bodies])
        p[bodies] = p[parents] + np.einsum("kijn,kj->kin", Rp, origin[bodies])
    return Pose(R, p)


def fk(model: HumanModel, Q: np.ndarray) -> np.ndarray:
    """Body transforms: (..., 38) -> (..., B, 4, 4) world placements of the B=17 bodies."""
    Qf, lead = _flat(Q)
    R, p = pose_soa(model, Qf)
    n = Qf.shape[0]
    T = np.zeros((n, model.n_bodies, 4, 4))
    T[:, :, :3, :3] = R.transpose(3, 0, 1, 2)
    T[:, :, :3, 3] = p.transpose(2, 0, 1)
    T[:, :, 3, 3] = 1.0
    return T.reshape(lead + (model.n_bodies, 4, 4))


def points_soa(pose: Pose, body: np.ndarray, local: np.ndarray) -> np.ndarray:
    """World positions of body-fixed points: body (K,), local (K, 3) -> (K, 3, N)."""
    body = np.asarray(body)
    n = pose.p.shape[-1]
    if n * len(body) <= 4096:  # small batches: one gathered product beats a loop over bodies
        return pose.p[body] + np.einsum("kijn,kj->kin", pose.R[body], local)
    out = np.empty((len(body), 3, n))
    for b in np.unique(body):  # a loop over bodies (<= 17), each one BLAS product
        k = np.flatnonzero(body == b)
        out[k] = pose.p[b][None] + np.einsum("kj,ijn->kin", local[k], pose.R[b])
    return out


def capsules_soa(model: HumanModel, pose: Pose) -> tuple[np.ndarray, np.ndarray]:
    """Capsule end points, batch last: (C, 3, N) each."""
    return (points_soa(pose, model.capsule_body, model.capsule_a),
            points_soa(pose, model.capsule_body, model.capsule_b))


def capsules(model: HumanModel, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World capsules: (..., 38) -> p0 (..., C, 3), p1 (..., C, 3) [m], radii (C,) [m]."""
    Qf, lead = _flat(Q)
    a, b = capsules_soa(model, pose_soa(model, Qf))
    shape = lead + (len(model.capsule_names), 3)
    return a.transpose(2, 0, 1).reshape(shape), b.transpose(2, 0, 1).reshape(shape), model.capsule_radius


def com(model: HumanModel, Q: np.ndarray) -> np.ndarray:
    """Whole-body centre of mass: (..., 38) -> (..., 3) [m]."""
    Qf, lead = _flat(Q)
    c = points_soa(pose_soa(model, Qf), np.arange(model.n_bodies), model.body_com)  # (B, 3, N)
    out = np.tensordot(model.body_mass, c, axes=(0, 0)) / model.body_mass.sum()
    return out.T.reshape(lead + (3,))


def frame_points(model: HumanModel, Q: np.ndarray, name: str) -> np.ndarray:
    """World position of a named frame (hands, feet, head): (..., 38) -> (..., 3)."""
    body, pt = _frame(model, name)
    Qf, lead = _flat(Q)
    x = points_soa(pose_soa(model, Qf), np.array([body]), pt[None])[0]
    return x.T.reshape(lead + (3,))


def frame_rotation(model: HumanModel, Q: np.ndarray, name: str) -> np.ndarray:
    """World orientation of a named frame (that of its body): (..., 38) -> (..., 3, 3)."""
    body, _ = _frame(model, name)
    Qf, lead = _flat(Q)
    R = pose_soa(model, Qf).R[body]
    return R.transpose(2, 0, 1).reshape(lead + (3, 3))


def contact_points(model: HumanModel, Q: np.ndarray, name: str) -> np.ndarray:
    """World positions of a contact group's points: (..., 38) -> (..., K, 3)."""
    if name not in model.contacts:
        raise KeyError(f"no contact group {name!r}; available: {', '.join(model.contacts)}")
    body, pts = model.contacts[name]
    Qf, lead = _flat(Q)
    x = points_soa(pose_soa(model, Qf), np.full(len(pts), body), pts)  # (K, 3, N)
    return x.transpose(2, 0, 1).reshape(lead + pts.shape)


def _frame(model: HumanModel, name: str) -> tuple[int, np.ndarray]:
    if name in model.frames:
        return model.frames[name]
    if name in model.body_names:
        return model.body_names.index(name), np.zeros(3)
    raise KeyError(f"no frame {name!r}; available: {', '.join(list(model.frames) + list(model.body_names))}")


# ------------------------------------------------------------------------------------------
# Jacobians
# ------------------------------------------------------------------------------------------
class Axes(NamedTuple):
    """World axis w (38, 3, N) and a point on it (38, 3, N) of every DOF; translation DOFs
    have their direction in ``w`` and a zero point (they have no axis)."""

    w: np.ndarray
    p: np.ndarray


def dof_axes_soa(model: HumanModel, Qf: np.ndarray, pose: Pose | None = None) -> Axes:
    """Instantaneous world axes of all 38 DOFs for (N, 38) configurations.

    A joint's local rotation is ``A Rz Ry Rx A^T``: its z axis is fixed in the parent frame,
    its y axis is turned by Rz, its x axis by Rz Ry.  For the root, A = I and the parent is
    the world frame.
    """
    pose = pose if pose is not None else pose_soa(model, Qf)
    n = Qf.shape[0]
    ang = _angles(model, Qf)  # (3, B, N)
    cz, sz = np.cos(ang[2]), np.sin(ang[2])
    cy, sy = np.cos(ang[1]), np.sin(ang[1])
    zero, one = np.zeros_like(cz), np.ones_like(cz)
    # local (pre-A) axis vectors, (3 slots, 3 xyz, B, N)
    v = np.stack([
        np.stack([cz * cy, sz * cy, -sy]),        # x axis after Rz Ry
        np.stack([-sz, cz, zero]),                # y axis after Rz
        np.stack([zero, zero, one]),              # z axis
    ])
    Av = np.einsum("bij,sjbn->sbin", model.body_axes, v)  # (3, B, 3, N) in the parent frame
    d, b, sl, par = _dof_slots(model)
    w = np.empty((DOF, 3, n))
    pt = np.zeros((DOF, 3, n))
    w[0:3] = np.eye(3)[:, :, None]
    a = Av[sl, b]                                           # (K, 3, N) local axis of every DOF
    Rp = pose.R[np.maximum(par, 0)]                         # (K, 3, 3, N); the root's is unused
    world = Rp[:, :, 0] * a[:, None, 0] + Rp[:, :, 1] * a[:, None, 1] + Rp[:, :, 2] * a[:, None, 2]
    w[d] = np.where((par < 0)[:, None, None], a, world)    # the root's parent is the world
    pt[d] = pose.p[b]
    return Axes(w, pt)


def _dof_slots(model: HumanModel) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every rotational DOF as (DOF index, body, slot 0-2, parent body or -1), each (K,)."""
    if "dof_slots" not in model._cache:
        b, sl = np.nonzero(model.body_dof >= 0)
        model._cache["dof_slots"] = (model.body_dof[b, sl], b, sl, np.asarray(model.body_parent)[b])
    return model._cache["dof_slots"]


def _ancestor_mask(model: HumanModel) -> np.ndarray:
    """(B, 38) bool: DOF j moves body b."""
    if "anc" not in model._cache:
        desc = model.descendants()
        db = model.dof_body()
        mask = desc[db].T.copy()  # desc[db[j], b]
        mask.setflags(write=False)
        model._cache["anc"] = mask
    return model._cache["anc"]


def point_jacobian(model: HumanModel, Q: np.ndarray, body: int, point: np.ndarray) -> np.ndarray:
    """Jacobian of a body-fixed point's world position: (..., 38) -> (..., 3, 38) [m/rad, 1]."""
    Qf, lead = _flat(Q)
    pose = pose_soa(model, Qf)
    x = points_soa(pose, np.array([body]), np.asarray(point, float)[None])[0]  # (3, N)
    w, pt = dof_axes_soa(model, Qf, pose)
    J = np.cross(w, x[None] - pt, axis=1)  # (38, 3, N)
    J[0:3] = np.eye(3)[:, :, None]
    J *= _ancestor_mask(model)[body][:, None, None]
    return J.transpose(2, 1, 0).reshape(lead + (3, DOF))


def frame_jacobian(model: HumanModel, Q: np.ndarray, name: str) -> np.ndarray:
    """Spatial Jacobian of a named frame: (..., 38) -> (..., 6, 38).

    Rows 0-2: velocity of the frame point in world axes; rows 3-5: the frame's angular
    velocity in world axes (Pinocchio's LOCAL_WORLD_ALIGNED convention).
    """
    body, pt_local = _frame(model, name)
    Qf, lead = _flat(Q)
    pose = pose_soa(model, Qf)
    x = points_soa(pose, np.array([body]), pt_local[None])[0]
    w, pt = dof_axes_soa(model, Qf, pose)
    Jv = np.cross(w, x[None] - pt, axis=1)
    Jv[0:3] = np.eye(3)[:, :, None]
    Jw = w.copy()
    Jw[0:3] = 0.0
    mask = _ancestor_mask(model)[body][:, None, None]
    J = np.concatenate([Jv * mask, Jw * mask], axis=1)  # (38, 6, N)
    return J.transpose(2, 1, 0).reshape(lead + (6, DOF))


def com_jacobian(model: HumanModel, Q: np.ndarray) -> np.ndarray:
    """Jacobian of the whole-body CoM: (..., 38) -> (..., 3, 38)."""
    Qf, lead = _flat(Q)
    Jc = com_jacobian_soa(model, Qf)
    return Jc.transpose(2, 1, 0).reshape(lead + (3, DOF))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (k, 3, N) arrays along axis 1 (np.cross moves axes and costs
    several times more per call on these small batch-last arrays)."""
    return np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
                     a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)


def _columns(dofs: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """(DOF indices (d,), positions among them of the root translations (t,), which are 0-2)."""
    d = np.arange(DOF) if dofs is None else np.asarray(dofs)
    return d, np.flatnonzero(d < 3)


def point_jacobian_soa(model: HumanModel, axes: Axes, body: int, x: np.ndarray,
                       dofs: np.ndarray | None = None) -> np.ndarray:
    """Jacobian (d, 3, N) of world points x (3, N) rigidly attached to ``body``, for the DOFs
    ``dofs`` (d,) (default: all 38); ``axes`` holds those DOFs' axes only (``Axes(w[dofs],
    p[dofs])``) when ``dofs`` is given."""
    d, tr = _columns(dofs)
    J = _cross(axes.w, x[None] - axes.p)
    J[tr] = np.eye(3)[d[tr]][:, :, None]
    return J * _ancestor_mask(model)[body][d][:, None, None]


def rotation_jacobian_soa(model: HumanModel, axes: Axes, body: int,
                          dofs: np.ndarray | None = None) -> np.ndarray:
    """Angular-velocity Jacobian (d, 3, N) of ``body`` in world axes (``dofs`` and ``axes`` as
    in :func:`point_jacobian_soa`)."""
    d, tr = _columns(dofs)
    J = axes.w * _ancestor_mask(model)[body][d][:, None, None]
    J[tr] = 0.0
    return J


def com_jacobian_soa(model: HumanModel, Qf: np.ndarray, pose: Pose | None = None,
                     axes: Axes | None = None, dofs: np.ndarray | None = None) -> np.ndarray:
    """CoM Jacobian, batch last: (d, 3, N) for the DOFs ``dofs`` (default all 38; ``axes`` as in
    :func:`point_jacobian_soa`).  Uses subtree mass moments so the cost is O(d + B) vector
    operations rather than O(d * B)."""
    pose = pose if pose is not None else pose_soa(model, Qf)
    d, tr = _columns(dofs)
    m = model.body_mass
    c = points_soa(pose, np.arange(model.n_bodies), model.body_com)  # (B, 3, N)
    anc = _ancestor_mask(model)[:, d].astype(float)  # (B, d)
    mc = anc.T @ (m[:, None] * c.reshape(len(m), -1))  # (d, 3N): sum over moved bodies
    mc = mc.reshape(len(d), 3, -1)
    msub = anc.T @ m  # (d,)
    if axes is None:
        full = dof_axes_soa(model, Qf, pose)
        axes = Axes(full.w[d], full.p[d])
    J = _cross(axes.w, mc - msub[:, None, None] * axes.p) / m.sum()
    J[tr] = np.eye(3)[d[tr]][:, :, None]
    return J
