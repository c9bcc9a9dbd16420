"""The feet-placement constraint of the OMPL whole-body baseline (``ompl_whole_body.py``).

The contact feet of a phase must stay where they are at its anchor configuration: per foot
the position of its first sole point (3 equations) and its orientation (3, a rotation vector),
per knee or toe group the position only.  :class:`FeetResidual` gives the residual and its
analytic Jacobian, batched over configurations (with :mod:`humo.kinematics`) and for one
configuration (a scalar pass over the legs' chain, which is what OMPL calls per Newton step).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from humo.model import kinematics as kin
from humo.model.rotations import skew
from humo.model.skeleton import DOF, HumanModel


class FeetResidual:
    """Placement error of the held contact groups relative to an anchor configuration.

    For each group of ``support``: the world position error (3,) [m] of its first contact
    point, and, when the group has more than one point (a foot), the world rotation vector
    (3,) [rad] of ``R R_anchor^T``.  Zero exactly when the group sits where it sits at the
    anchor, i.e. when every one of its points does.

    ``residual``/``jacobian`` take batches and use :mod:`humo.kinematics`; ``residual1``/
    ``jacobian1`` do the same for one configuration with a forward pass over the legs' chain
    only (about 20x cheaper than a whole-body pose for one configuration), which is what
    OMPL calls per projection step: the baseline gets the fastest constraint we can write."""

    def __init__(self, model: HumanModel, support, anchor: np.ndarray):
        self.model = model
        self.groups = [model.contacts[s] for s in support]
        pose = kin.pose_soa(model, np.asarray(anchor, float)[None])
        self.anchor_x = [kin.points_soa(pose, np.array([b]), pts[:1])[0, :, 0] for b, pts in self.groups]
        self.anchor_R = [pose.R[b][:, :, 0] for b, _ in self.groups]
        self.dim = sum(6 if len(pts) > 1 else 3 for _, pts in self.groups)
        self.chain = _Chain(model, [b for b, _ in self.groups])

    def residual(self, Q: np.ndarray) -> np.ndarray:
        """(N, 38) -> (N, k) placement errors."""
        Q = np.atleast_2d(Q)
        pose = kin.pose_soa(self.model, Q)
        out = []
        for g, (b, pts) in enumerate(self.groups):
            x = kin.points_soa(pose, np.array([b]), pts[:1])[0].T  # (N, 3)
            out.append(x - self.anchor_x[g])
            if len(pts) > 1:
                E = pose.R[b].transpose(2, 0, 1) @ self.anchor_R[g].T  # R R_a^T, (N, 3, 3)
                out.append(Rotation.from_matrix(E).as_rotvec())
        return np.concatenate(out, axis=1)

    def jacobian(self, Q: np.ndarray) -> np.ndarray:
        """(N, 38) -> (N, k, 38): d residual / d q.  For a rotation error phi the rate is
        J_l(phi)^-1 omega (left Jacobian of SO(3)), omega the body's world angular velocity."""
        Q = np.atleast_2d(Q)
        pose = kin.pose_soa(self.model, Q)
        axes = kin.dof_axes_soa(self.model, Q, pose)
        rows = []
        for g, (b, pts) in enumerate(self.groups):
            x = kin.points_soa(pose, np.array([b]), pts[:1])[0]  # (3, N)
            rows.append(kin.point_jacobian_soa(self.model, axes, b, x).transpose(2, 1, 0))
            if len(pts) > 1:
                E = pose.R[b].transpose(2, 0, 1) @ self.anchor_R[g].T
                phi = Rotation.from_matrix(E).as_rotvec()
                Jw = kin.rotation_jacobian_soa(self.model, axes, b).transpose(2, 1, 0)  # (N, 3, 38)
                rows.append(_left_jacobian_inv(phi) @ Jw)
        return np.concatenate(rows, axis=1)

    def residual1(self, q: np.ndarray) -> np.ndarray:
        """One configuration (38,) -> (k,)."""
        R, p, _ = self.chain.forward(q)
        out = []
        for g, (b, pts) in enumerate(self.groups):
            out.append(p[b] + R[b] @ pts[0] - self.anchor_x[g])
            if len(pts) > 1:
                out.append(_log(R[b] @ self.anchor_R[g].T))
        return np.concatenate(out)

    def jacobian1(self, q: np.ndarray) -> np.ndarray:
        """One configuration (38,) -> (k, 38)."""
        R, p, axes = self.chain.forward(q)
        J = np.zeros((self.dim, DOF))
        r = 0
        for g, (b, pts) in enumerate(self.groups):
            cols = self.chain.moves[b]
            W = np.array([axes[d][0] for d in cols])  # (n, 3)
            P = np.array([axes[d][1] for d in cols])
            x = p[b] + R[b] @ pts[0]
            D = x - P
            J[r:r + 3, cols] = (W[:, [1, 2, 0]] * D[:, [2, 0, 1]] - W[:, [2, 0, 1]] * D[:, [1, 2, 0]]).T
            J[r:r + 3, 0:3] = np.eye(3)
            r += 3
            if len(pts) > 1:
                Linv = _left_jacobian_inv1(_log(R[b] @ self.anchor_R[g].T))
                J[r:r + 3, cols] = Linv @ W.T
                r += 3
        return J


class _Chain:
    """Forward kinematics of one configuration over the bodies from the root to ``ends``
    (the support bodies): the same joint model as :mod:`humo.model.kinematics`
    (local rotation ``A Rz Ry Rx A^T``, root ``Rz(yaw) Ry(pitch) Rx(roll)``), written for
    one configuration with scalar maths (numpy's per-call overhead dominates at this size).
    The last pass is cached: OMPL's Newton step asks for function and Jacobian at one point."""

    def __init__(self, model: HumanModel, ends):
        bodies = set()
        for b in ends:
            while b >= 0:
                bodies.add(int(b))
                b = int(model.body_parent[b])
        self.bodies = sorted(bodies)  # topological: parents come first
        self.model = model
        self.parent = {b: int(model.body_parent[b]) for b in self.bodies}
        self.slots = {b: [(s, int(d)) for s, d in enumerate(model.body_dof[b]) if d >= 0] for b in self.bodies}
        self.A = {b: np.asarray(model.body_axes[b], float) for b in self.bodies}
        self.origin = {b: np.asarray(model.body_origin[b], float) for b in self.bodies}
        self.moves = {}  # body -> rotational DOFs that move it
        for b in self.bodies:
            dofs, a = [], b
            while a >= 0:
                dofs.extend(int(d) for d in model.body_dof[a] if d >= 0)
                a = int(model.body_parent[a])
            self.moves[b] = np.array(sorted(d for d in dofs if d >= 3))
        self._key = None

    def forward(self, q: np.ndarray):
        """World rotations {body: (3, 3)}, positions {body: (3,)} and, for the Jacobian, the
        world axis and joint point of every chain DOF {dof: ((3,), (3,))}."""
        key = q.tobytes()
        if key == self._key:
            return self._out
        R, p, axes = {}, {}, {}
        for b in self.bodies:
            ang = [0.0, 0.0, 0.0]
            for s, d in self.slots[b]:
                ang[s] = q[d]
            cx, sx = math.cos(ang[0]), math.sin(ang[0])
            cy, sy = math.cos(ang[1]), math.sin(ang[1])
            cz, sz = math.cos(ang[2]), math.sin(ang[2])
            M = np.array([[cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
                          [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
                          [-sy, cy * sx, cy * cx]])
            A = self.A[b]
            par = self.parent[b]
            Rp = R[par] if par >= 0 else None
            R[b] = A @ M @ A.T if Rp is None else Rp @ (A @ M @ A.T)
            p[b] = np.asarray(q[0:3], float) if Rp is None else p[par] + Rp @ self.origin[b]
            # The DOF axes: z fixed in the parent frame, y turned by Rz, x by Rz Ry.
            local = ((cz * cy, sz * cy, -sy), (-sz, cz, 0.0), (0.0, 0.0, 1.0))
            for s, d in self.slots[b]:
                v = A @ local[s]
                axes[d] = (v if Rp is None else Rp @ v, p[b])
        self._key, self._out = key, (R, p, axes)
        return self._out


def _log(E: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) of one rotation matrix (3, 3)."""
    v = 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
    cos = 0.5 * (E[0, 0] + E[1, 1] + E[2, 2] - 1.0)
    if cos > 1.0 - 1e-10:
        return v  # sin(th) ~ th
    if cos < -0.99:  # near a half turn the antisymmetric part loses the axis
        return Rotation.from_matrix(E).as_rotvec()
    th = math.acos(cos)
    return v * (th / math.sin(th))


def _left_jacobian_inv1(phi: np.ndarray) -> np.ndarray:
    """Inverse left Jacobian of SO(3) at one rotation vector (3,) -> (3, 3)."""
    x, y, z = phi
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    th = math.sqrt(x * x + y * y + z * z)
    c = 1.0 / 12.0 if th < 1e-6 else 1.0 / th**2 - (1.0 + math.cos(th)) / (2.0 * th * math.sin(th))
    return np.eye(3) - 0.5 * K + c * (K @ K)


def _left_jacobian_inv(phi: np.ndarray) -> np.ndarray:
    """Inverse left Jacobian of SO(3) at rotation vectors (N, 3) -> (N, 3, 3)."""
    th = np.linalg.norm(phi, axis=-1)[:, None, None]
    K = skew(phi)
    small = th < 1e-6
    ths = np.where(small, 1.0, th)
    c = np.where(small, 1.0 / 12.0, 1.0 / ths**2 - (1.0 + np.cos(ths)) / (2.0 * ths * np.sin(ths)))
    return np.eye(3) - 0.5 * K + c * (K @ K)
