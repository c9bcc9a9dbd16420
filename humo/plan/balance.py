"""Static balance: support polygons, CoM margins, and the IK that pushes the CoM back inside.

The support polygon is the convex hull of the ground contact points of the support groups
(sole points of the feet on the ground, knee points when kneeling).  The CoM margin is the
signed distance from the CoM's ground projection to the polygon *boundary* (positive inside),
not to the feet's centres.
"""
from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np

from humo.model import kinematics as kin
from humo.model.rotations import rotation_angle
from humo.model.skeleton import DOF, HumanModel


def support_points(model: HumanModel, Q: np.ndarray, support: Sequence[str]) -> np.ndarray:
    """World positions of all support contact points: (..., 38) -> (..., P, 3)."""
    return np.concatenate([kin.contact_points(model, Q, name) for name in support], axis=-2)


def hull_edges(points_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Batched convex-hull edge lines of point sets.

    points_xy: (N, P, 2).  Returns ``normals`` (N, E, 2) and ``offsets`` (N, E) with E = P(P-1)
    candidate edges; an edge (i, j) is a hull edge when every point lies on its inner side, and
    for those ``n . x - offset`` is the signed distance to the edge line (positive inside).
    Candidate pairs that are not hull edges get offset -inf, so they never bind a minimum.
    """
    P = points_xy.shape[1]
    i, j = np.where(~np.eye(P, dtype=bool))
    a, b = points_xy[:, i], points_xy[:, j]  # (N, E, 2)
    d = b - a
    length = np.linalg.norm(d, axis=-1)
    ok = length > 1e-9
    n = np.stack([-d[..., 1], d[..., 0]], axis=-1) / np.where(ok, length, 1.0)[..., None]  # left normal
    off = np.einsum("nek,nek->ne", n, a)
    side = np.einsum("nek,npk->nep", n, points_xy) - off[..., None]
    is_edge = ok & np.all(side >= -1e-9, axis=-1)
    return n, np.where(is_edge, off, -np.inf)


def polygon_margin(points_xy: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Signed distance (N,) of x (N, 2) to the convex hull boundary of points (N, P, 2)."""
    n, off = hull_edges(points_xy)
    dist = np.einsum("nek,nk->ne", n, x) - off  # +inf where not an edge
    dist = np.where(np.isfinite(off), dist, np.inf)
    return dist.min(axis=-1)


def com_margin(model: HumanModel, Q: np.ndarray, support: Sequence[str]) -> np.ndarray:
    """Static balance margin [m]: (..., 38) -> (...,), positive when the CoM's ground
    projection is inside the support polygon, equal to its distance to the boundary."""
    Q = np.asarray(Q, float)
    lead = Q.shape[:-1]
    Qf = Q.reshape(-1, DOF)
    pts = support_points(model, Qf, support)[..., :2]
    c = kin.com(model, Qf)[:, :2]
    return polygon_margin(pts, c).reshape(lead)


def polygon_centre(points_xy: np.ndarray) -> np.ndarray:
    """A robust interior point of each hull (N, P, 2) -> (N, 2): the mean of hull vertices."""
    n, off = hull_edges(points_xy)
    P = points_xy.shape[1]
    i, _ = np.where(~np.eye(P, dtype=bool))
    on_hull = np.zeros(points_xy.shape[:2])
    np.add.at(on_hull, (slice(None), i), np.isfinite(off).astype(float))
    w = (on_hull > 0).astype(float)
    return (points_xy * w[..., None]).sum(1) / w.sum(1, keepdims=True)


class BalanceResult(NamedTuple):
    q: np.ndarray          # (N, 38) projected configurations
    ok: np.ndarray         # (N,) bool: margin reached and feet held
    margin: np.ndarray     # (N,) final CoM margin [m]
    foot_error: np.ndarray  # (N,) largest contact-point displacement [m]


def balance_ik(
    model: HumanModel,
    Q: np.ndarray,
    support: Sequence[str],
    *,
    margin: float = 0.02,
    movable: np.ndarray | None = None,
    anchors: np.ndarray | None = None,
    iterations: int = 30,
    damping: float = 1e-3,
    foot_tol: float = 1e-3,
) -> BalanceResult:
    """Push the CoM inside the support polygon with the contact feet held fixed.

    Damped least squares on the stacked Jacobian [contact frames (6 per support group: the
    group body's point position and orientation); CoM xy].  The CoM target is the polygon
    centre, reached as far as needed: iteration stops for a configuration once its margin is
    at least ``margin`` [m] with every contact point within ``foot_tol`` [m] of its anchor.

    Q: (N, 38).  movable: (38,) bool mask of DOFs the IK may change (default: all).
    anchors: (N, 38) configurations whose contact placements are to be held (default: Q).
    Joint limits always hold.  Vectorised over N; ``iterations`` small fixed steps.
    """
    Q = np.array(np.atleast_2d(Q), dtype=float)
    N = Q.shape[0]
    movable = np.ones(DOF, bool) if movable is None else np.asarray(movable, bool)
    anchors = Q.copy() if anchors is None else np.atleast_2d(anchors)
    groups = [model.contacts[s] for s in support]
    bodies = [g[0] for g in groups]
    # Hold each support group by the position of its first point and its body orientation
    # (a group with one point, a knee, is held by position only).
    anchor_pts = [kin.points_soa(kin.pose_soa(model, anchors), np.array([b]), g[1][:1])[0].T for b, g in zip(bodies, groups)]
    anchor_R = kin.pose_soa(model, anchors).R
    target_xy = polygon_centre(support_points(model, anchors, support)[..., :2])
    active = np.ones(N, bool)
    for _ in range(iterations):
        m = com_margin(model, Q, support)
        err_feet = _contact_error(model, Q, support, anchors)
        active = ~((m >= margin) & (err_feet <= foot_tol))
        if not active.any():
            break
        Qa = Q[active]
        pose = kin.pose_soa(model, Qa)
        rows_J, rows_e = [], []
        for gi, (b, pts) in enumerate(groups):
            x = kin.points_soa(pose, np.array([b]), pts[:1])[0]  # (3, n)
            Jp = kin.point_jacobian(model, Qa, b, pts[0])  # (n, 3, 38)
            rows_J.append(Jp * 10.0)  # feet first: weight 10 on position
            rows_e.append((anchor_pts[gi][active] - x.T) * 10.0)
            if len(pts) > 1:
                Jf = kin.frame_jacobian(model, Qa, model.body_names[b])[:, 3:]  # (n, 3, 38)
                Rc = pose.R[b].transpose(2, 0, 1)
                Ra = anchor_R[b].transpose(2, 0, 1)[active]
                rows_J.append(Jf * 3.0)
                rows_e.append(_rot_error(Ra, Rc) * 3.0)
        Jc = kin.com_jacobian(model, Qa)[:, :2]
        c = kin.com(model, Qa)[:, :2]
        # Move the CoM towards the polygon centre only as far as the margin needs (plus 5 mm),
        # so that the projection stays a local perturbation.
        to_c = target_xy[active] - c
        dist = np.linalg.norm(to_c, axis=-1, keepdims=True)
        need = np.clip(margin + 0.005 - m[active][:, None], 0.0, dist)
        e_c = to_c / np.maximum(dist, 1e-12) * need
        rows_J.append(Jc)
        rows_e.append(e_c)
        J = np.concatenate(rows_J, axis=1) * movable[None, None, :]
        e = np.concatenate(rows_e, axis=1)
        JT = J.transpose(0, 2, 1)
        H = JT @ J + damping * np.eye(DOF)
        dq = np.linalg.solve(H, (JT @ e[..., None]))[..., 0]
        step = np.linalg.norm(dq, axis=-1, keepdims=True)
        dq *= np.minimum(1.0, 0.2 / np.maximum(step, 1e-12))  # trust region: 0.2 rad
        Q[active] = model.clip(Qa + dq)
    m = com_margin(model, Q, support)
    err_feet = _contact_error(model, Q, support, anchors)
    return BalanceResult(Q, (m >= margin - 1e-9) & (err_feet <= foot_tol), m, err_feet)


def _contact_error(model: HumanModel, Q: np.ndarray, support: Sequence[str], anchors: np.ndarray) -> np.ndarray:
    """Largest displacement [m] of any support contact point from its anchor placement."""
    return np.linalg.norm(support_points(model, Q, support) - support_points(model, anchors, support), axis=-1).max(-1)


def _rot_error(Ra: np.ndarray, Rc: np.ndarray) -> np.ndarray:
    """World-frame rotation vector (n, 3) that turns Rc into Ra (small-angle log map)."""
    E = Ra @ Rc.transpose(0, 2, 1)
    v = 0.5 * np.stack([E[:, 2, 1] - E[:, 1, 2], E[:, 0, 2] - E[:, 2, 0], E[:, 1, 0] - E[:, 0, 1]], -1)
    ang = rotation_angle(Ra, Rc)
    s = np.sin(ang)
    scale = np.where(s > 1e-9, ang / np.maximum(s, 1e-12), 1.0)
    return v * scale[:, None]
