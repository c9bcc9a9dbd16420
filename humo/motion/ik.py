"""Batched damped-least-squares IK for the planner: hold contacts, place the CoM, reach targets.

One solver serves three jobs of the paper's "Motion Constraints": the static-balance
projection (CoM towards the support polygon with the contact feet as extra end-effectors), the
dynamic-balance perturbation (the same with the ZMP-CoM offset of a timed motion), and goals
given as end-effector targets.  Every call works on a batch of N configurations at once; the
iteration count is small and fixed, each iteration one stacked least-squares solve per
configuration (numpy batched ``solve``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np

from humo.model import kinematics as kin
from humo.model.rotations import rotation_angle
from humo.model.skeleton import DOF, HumanModel
from humo.motion.balance import Hull, hull_margin, hull_of, polygon_centre, polygon_margin, support_points

#: Task weights: contacts dominate (feet must not slide), then targets, then the CoM.
W_CONTACT_POS, W_CONTACT_ROT, W_TARGET_POS, W_TARGET_ROT = 10.0, 3.0, 3.0, 1.0


@dataclass(frozen=True)
class FrameTarget:
    """A named frame (``model.frames``: lhand, rhand, lfoot, rfoot, head) to bring to a world
    ``position`` (3,) [m] and, optionally, an ``orientation`` (3, 3) of its body."""

    frame: str
    position: np.ndarray
    orientation: np.ndarray | None = None


class IKResult(NamedTuple):
    q: np.ndarray              # (N, 38)
    ok: np.ndarray             # (N,) every requested task within tolerance
    com_margin: np.ndarray     # (N,) [m] margin of CoM (+ offset) in the support polygon, nan if unused
    contact_error: np.ndarray  # (N,) [m] largest contact-point displacement from its anchor
    target_error: np.ndarray   # (N,) [m] largest target position error


def solve(
    model: HumanModel,
    Q: np.ndarray,
    *,
    hold: Sequence[str] = (),
    anchors: np.ndarray | None = None,
    support: Sequence[str] | None = None,
    margin: float | None = None,
    com_offset: np.ndarray | None = None,
    targets: Sequence[FrameTarget] = (),
    movable: np.ndarray | None = None,
    iterations: int = 30,
    damping: float = 1e-3,
    contact_tol: float = 1e-3,
    target_tol: float = 5e-3,
    max_step: float = 0.2,
) -> IKResult:
    """Project configurations onto the constraints.

    Q: (N, 38) start configurations.
    hold: contact groups (``model.contacts``) whose placement must stay where it is in
      ``anchors`` (N, 38) (default: Q): position of the group's first point, and orientation
      of its body when the group has more than one point (a foot; a knee is a point).
    support, margin: when ``margin`` [m] is given, the CoM ground projection (plus
      ``com_offset`` (N, 2), e.g. ZMP - CoM of a timed motion) is moved into the support
      polygon of ``support`` (default: ``hold``) of the anchors until its margin is reached.
    targets: frame targets.  movable: (38,) bool mask of DOFs the solver may change.
    The solver: ``iterations`` damped least-squares steps at most (``damping``, a trust region
    ``max_step`` [rad | m]), contacts within ``contact_tol`` [m], targets ``target_tol`` [m].
    Joint limits always hold.  Stops per configuration when every task is within tolerance.

    The keywords stay flat because every stage calls it so; inside, the tasks are built once
    into a frozen :class:`_Tasks`, then each iteration is errors -> rows -> one damped step.
    """
    Q = np.array(np.atleast_2d(Q), dtype=float)
    movable = np.ones(DOF, bool) if movable is None else np.asarray(movable, bool)
    tasks = _tasks(model, Q, hold, anchors, support, margin, com_offset, targets)
    mov = np.flatnonzero(movable)
    N = Q.shape[0]
    c_all = np.zeros(N)
    m_all = np.full(N, np.nan)
    t_all = np.zeros(N)
    act = np.arange(N)
    for it in range(iterations + 1):
        Qa = Q[act]
        pose = kin.pose_soa(model, Qa)
        c_err, m, t_err, com = _errors(model, tasks, pose, act)
        c_all[act], m_all[act], t_all[act] = c_err, m, t_err
        keep = ~_satisfied(tasks, c_err, m, t_err, contact_tol, target_tol)
        if it == iterations or not keep.any():
            break
        act, Qa, m = act[keep], Qa[keep], m[keep]
        pose = kin.Pose(pose.R[..., keep], pose.p[..., keep])
        com = None if com is None else com[keep]
        J, e = _task_rows(model, tasks, Qa, pose, mov, act, com, m)
        if J is None:
            break
        Qa = Qa.copy()
        Qa[:, mov] += _damped_step(J, e, damping, max_step)
        Q[act] = model.clip(Qa)
    return IKResult(Q, _satisfied(tasks, c_all, m_all, t_all, contact_tol, target_tol), m_all, c_all, t_all)


class _Tasks(NamedTuple):
    """What a call's N configurations must reach, fixed for the call (batch last where
    per configuration)."""

    groups: list           # [(body, (K, 3) local points)] of the held contact groups
    anchor_x: list         # per group: (3, N) world position of its first point
    anchor_R: list         # per group: (3, 3, N) world orientation of its body
    anchor_all: list       # per group: (K, 3, N) world positions of all its points
    margin: float | None   # required CoM margin [m], None: no balance task
    hull: Hull | None      # the support polygon when every anchor holds the feet alike
    poly: np.ndarray | None    # (N or 1, P, 2) support points otherwise
    centre: np.ndarray | None  # (N, 2) polygon centres
    offset: np.ndarray     # (N, 2) added to the CoM (ZMP - CoM)
    frames: list           # [(body, (3,) local point, (N, 3) position, (N, 3, 3) or None)]


def _tasks(model, Q, hold, anchors, support, margin, com_offset, targets) -> _Tasks:
    N = Q.shape[0]
    anchors = Q.copy() if anchors is None else np.array(np.atleast_2d(anchors), dtype=float)
    support = tuple(hold) if support is None else tuple(support)
    offset = np.zeros((N, 2)) if com_offset is None else np.asarray(com_offset, float).reshape(N, 2)
    groups = [(model.contacts[h][0], model.contacts[h][1]) for h in hold]
    pose_a = kin.pose_soa(model, anchors)
    anchor_x = [kin.points_soa(pose_a, np.array([b]), pts[:1])[0] for b, pts in groups]
    anchor_R = [pose_a.R[b] for b, _ in groups]
    anchor_all = [kin.points_soa(pose_a, np.full(len(pts), b), pts) for b, pts in groups]
    hull = poly = centre = None
    if margin is not None:
        single = bool(np.all(anchors == anchors[0]))  # one foot placement for the whole batch
        poly = support_points(model, anchors[:1] if single else anchors, support)[..., :2]
        hull = hull_of(poly[0]) if single else None
        centre = np.broadcast_to(polygon_centre(poly), (N, 2))
    frames = []
    for t in targets:
        b, pt = model.frames[t.frame] if t.frame in model.frames else (model.body(t.frame), np.zeros(3))
        pos = np.broadcast_to(np.asarray(t.position, float), (N, 3))
        ori = None if t.orientation is None else np.broadcast_to(np.asarray(t.orientation, float), (N, 3, 3))
        frames.append((b, pt, pos, ori))
    return _Tasks(groups, anchor_x, anchor_R, anchor_all, margin, hull, poly, centre, offset, frames)


def _errors(model, tasks: _Tasks, pose: kin.Pose, idx: np.ndarray):
    """Per-task errors of the configurations ``idx`` (n,), whose pose is ``pose``: contact
    error (n,) [m], CoM margin (n,) [m] (nan without a balance task), target error (n,) [m],
    and the CoM (+ offset) ground point (n, 2) or None."""
    c_err = np.zeros(len(idx))
    for gi, (b, pts) in enumerate(tasks.groups):
        x = kin.points_soa(pose, np.full(len(pts), b), pts)  # (K, 3, n)
        c_err = np.maximum(c_err, np.linalg.norm(x - tasks.anchor_all[gi][:, :, idx], axis=1).max(0))
    if tasks.margin is not None:
        c = com_xy(model, pose) + tasks.offset[idx]
        m = hull_margin(tasks.hull, c) if tasks.hull is not None else polygon_margin(tasks.poly[idx], c)
    else:
        c, m = None, np.full(len(idx), np.nan)
    t_err = np.zeros(len(idx))
    for b, pt, pos, _ in tasks.frames:
        x = kin.points_soa(pose, np.array([b]), pt[None])[0].T
        t_err = np.maximum(t_err, np.linalg.norm(x - pos[idx], axis=-1))
    return c_err, m, t_err, c


def _satisfied(tasks: _Tasks, c_err, m, t_err, contact_tol: float, target_tol: float) -> np.ndarray:
    ok = c_err <= contact_tol
    if tasks.margin is not None:
        ok &= m >= tasks.margin - 1e-9
    return ok & (t_err <= target_tol)


def _task_rows(model, tasks: _Tasks, Qa, pose, mov, idx, com, m):
    """The weighted, stacked task Jacobian (n, rows, d) over the movable DOFs ``mov`` (d,) and
    its error (n, rows) for the configurations ``idx`` (n,) still short of a task; (None,
    None) when there is no task."""
    full = kin.dof_axes_soa(model, Qa, pose)
    axes = kin.Axes(full.w[mov], full.p[mov])  # the movable DOFs' columns only
    rows_J, rows_e = [], []
    for gi, (b, pts) in enumerate(tasks.groups):
        x = kin.points_soa(pose, np.array([b]), pts[:1])[0]
        rows_J.append(kin.point_jacobian_soa(model, axes, b, x, mov) * W_CONTACT_POS)
        rows_e.append((tasks.anchor_x[gi][:, idx] - x) * W_CONTACT_POS)
        if len(pts) > 1:
            rows_J.append(kin.rotation_jacobian_soa(model, axes, b, mov) * W_CONTACT_ROT)
            rows_e.append(_rot_error(tasks.anchor_R[gi][..., idx], pose.R[b]) * W_CONTACT_ROT)
    for b, pt, pos, ori in tasks.frames:
        x = kin.points_soa(pose, np.array([b]), pt[None])[0]
        rows_J.append(kin.point_jacobian_soa(model, axes, b, x, mov) * W_TARGET_POS)
        rows_e.append((pos[idx].T - x) * W_TARGET_POS)
        if ori is not None:
            rows_J.append(kin.rotation_jacobian_soa(model, axes, b, mov) * W_TARGET_ROT)
            rows_e.append(_rot_error(ori[idx].transpose(1, 2, 0), pose.R[b]) * W_TARGET_ROT)
    if tasks.margin is not None:
        # Move the CoM towards the polygon centre only as far as the margin needs (+5 mm),
        # so that the projection stays a local perturbation.
        to_c = tasks.centre[idx] - com
        dist = np.linalg.norm(to_c, axis=-1, keepdims=True)
        need = np.clip(tasks.margin + 0.005 - m[:, None], 0.0, dist)
        # Only where the margin is short: a CoM row asking "stay" would fight the contact
        # rows near a straight knee (the feet then converge in a few steps, not 25).
        short = (need[:, 0] > 0).astype(float)
        rows_J.append(kin.com_jacobian_soa(model, Qa, pose, axes, mov)[:, :2] * short)  # (d, 2, n)
        rows_e.append((to_c / np.maximum(dist, 1e-12) * need).T)
    if not rows_J:
        return None, None
    return np.concatenate(rows_J, axis=1).transpose(2, 1, 0), np.concatenate(rows_e, axis=0).T


def _damped_step(J: np.ndarray, e: np.ndarray, damping: float, max_step: float) -> np.ndarray:
    """Damped least-squares steps (n, d) for Jacobians J (n, m, d) and errors e (n, m), each
    at most ``max_step`` long (a trust region [rad | m])."""
    JT = J.transpose(0, 2, 1)
    if J.shape[1] < J.shape[2]:
        # Fewer task rows than DOFs: the same damped step from the m x m system,
        # (J^T J + l I)^-1 J^T e = J^T (J J^T + l I)^-1 e.
        G = J @ JT + damping * np.eye(J.shape[1])
        dq = (JT @ np.linalg.solve(G, e[..., None]))[..., 0]
    else:
        H = JT @ J + damping * np.eye(J.shape[2])
        dq = np.linalg.solve(H, (JT @ e[..., None]))[..., 0]
    step = np.linalg.norm(dq, axis=-1, keepdims=True)
    return dq * np.minimum(1.0, max_step / np.maximum(step, 1e-12))


def com_xy(model: HumanModel, pose: kin.Pose) -> np.ndarray:
    """(n, 2) CoM ground projection from a pose."""
    c = pose.p[:, :2] + np.einsum("bijn,bj->bin", pose.R[:, :2], model.body_com)  # (B, 2, n)
    return (np.tensordot(model.body_mass, c, axes=(0, 0)) / model.body_mass.sum()).T


def _rot_error(Ra: np.ndarray, Rc: np.ndarray) -> np.ndarray:
    """World rotation vector (3, n) turning Rc (3, 3, n) into Ra (3, 3, n) (log map)."""
    Ra_, Rc_ = Ra.transpose(2, 0, 1), Rc.transpose(2, 0, 1)
    E = Ra_ @ Rc_.transpose(0, 2, 1)
    v = 0.5 * np.stack([E[:, 2, 1] - E[:, 1, 2], E[:, 0, 2] - E[:, 2, 0], E[:, 1, 0] - E[:, 0, 1]], -1)
    ang = rotation_angle(Ra_, Rc_)
    s = np.sin(ang)
    scale = np.where(s > 1e-9, ang / np.maximum(s, 1e-12), 1.0)
    return (v * scale[:, None]).T


class BalanceResult(NamedTuple):
    q: np.ndarray           # (N, 38) projected configurations
    ok: np.ndarray          # (N,) bool: margin reached and feet held
    margin: np.ndarray      # (N,) final CoM margin [m]
    foot_error: np.ndarray  # (N,) largest contact-point displacement [m]


def balance_ik(
    model: HumanModel,
    Q: np.ndarray,
    support: Sequence[str],
    *,
    margin: float = 0.02,
    movable: np.ndarray | None = None,
    anchors: np.ndarray | None = None,
    com_offset: np.ndarray | None = None,
    iterations: int = 30,
    foot_tol: float = 1e-3,
) -> BalanceResult:
    """Push the CoM inside the support polygon with the contact feet held fixed.

    Damped least squares on the stacked Jacobian of the contact frames (extra end-effectors
    whose position and orientation must not change) and the CoM's ground projection, moved
    towards the polygon centre until its margin is at least ``margin`` [m] (the paper's
    IK-based CoM perturbation).  ``com_offset`` (N, 2) shifts the balance point, e.g. by
    ZMP - CoM for dynamic balance.  Q: (N, 38); movable: (38,) bool DOF mask; anchors: (N, 38)
    configurations whose contact placements are held (default: Q).  Joint limits hold.
    """
    r = solve(model, Q, hold=support, anchors=anchors, support=support, margin=margin,
              com_offset=com_offset, movable=movable, iterations=iterations, contact_tol=foot_tol)
    return BalanceResult(r.q, r.ok, r.com_margin, r.contact_error)
