"""Retargeting a source motion onto humo's 38-DOF model.

For every frame and every humo body b (parents first):

1. its world *target* orientation is the source joint's world rotation (turned into humo
   axes, ``P R P^T``) times the rest compensation O_b of the joint map;
2. the local target is ``R_parent^T target``, with R_parent the humo parent's *achieved*
   orientation, so what a parent cannot reach its children make up for;
3. the local target is fitted on the body's kept DOFs: three DOFs decompose exactly
   (Z-Y-X in the joint frame A; the principal Euler solution, or the other one where only
   it lies inside the limits); one or
   two DOFs take the closest rotation they can make, weighted towards the bone direction
   (:mod:`humo.mocap.rotfit`).  A dropped CMU DOF is thereby folded into its kept neighbours
   by composing rotations (the clavicle into the humerus, upperneck and head into lowerneck,
   upperback's twist and bend into thorax), never simply discarded.

The root path is scaled from the source's leg length (thigh + shank segments) to humo's;
then the clip is placed so that its soles rest on the floor (z = 0) where they stand on it
(:mod:`humo.mocap.floor`: the lowest support level, balanced between the two soles).  Joint limits: frames outside them
are counted per DOF; with ``clip=True`` (what the posture database uses) rotational DOFs
other than yaw are clipped to the limits, and the counts say how much was clipped.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from humo.errors import MocapError
from humo.mocap import floor as ground
from humo.mocap import rotfit, sanity
from humo.mocap.floor import floor_stance, lowest_points, sole_heights  # noqa: F401  (public here too)
from humo.mocap.jointmap import JointMap, Segment, detect_map, joint_index, segment
from humo.mocap.source import Motion, Skeleton
from humo.model.kinematics import pose_soa
from humo.model.rotations import matrix_to_euler_zyx
from humo.model.skeleton import DOF, HumanModel

#: Weight of the bone direction against the other two body axes in 1- and 2-DOF fits.
DIRECTION_WEIGHT = 4.0


@dataclass(frozen=True, eq=False)
class Binding:
    """A joint map bound to one source skeleton and the humo model.  B = humo bodies."""

    jmap: JointMap
    joint: np.ndarray                    # (B,) source joint driving each body, -1 if none
    rest: np.ndarray                     # (B, 3, 3) O_b, humo axes
    segments: Mapping[int, Segment]      # body -> its source segment
    report: Mapping[str, tuple[int, Segment]]
    scale: float                         # humo leg length / source leg length [m per unit]
    aim: np.ndarray                      # (B,) bool: bone laid along the segment each frame


@dataclass(frozen=True, eq=False)
class Retargeted:
    """A retargeted clip.  ``q`` (T, 38): on the floor, clipped to the limits when asked."""

    name: str
    source: str
    fps: float
    q: np.ndarray
    outside: np.ndarray          # (38,) frames outside the limits before clipping, per DOF
    excess: np.ndarray           # (38,) largest excess beyond a limit [rad or m]
    frames_outside: int          # frames with any DOF outside the limits
    clipped: bool
    broken: np.ndarray           # frame indices the reader reported broken
    joint_map: str
    notes: tuple[str, ...] = ()
    binding: Binding | None = field(default=None, repr=False)
    #: (T, B) bool, bounded fits only: the body's own fit was held at a joint limit (its
    #: direction is then forced by the limits, not free to match the source)
    at_limit: np.ndarray | None = field(default=None, repr=False)
    #: (T, C) bool per body component (model.components order): frames whose source data
    #: is broken for that component (see :mod:`humo.mocap.sanity`); None: not checked
    bad: np.ndarray | None = field(default=None, repr=False)
    #: (3, 3) the rotation that levelled the file's floor (humo axes), applied to the root
    level: np.ndarray = field(default_factory=lambda: np.eye(3), repr=False)
    #: bones whose source data is broken (far outside human range, or flipping)
    broken_bones: tuple = ()


# ------------------------------------------------------------------------------------------
def bind(jmap: JointMap, skeleton: Skeleton, model: HumanModel, where: str = "") -> Binding:
    """Resolve a joint map against a skeleton: joint indices, rest compensation, leg scale."""
    P = jmap.axes
    rest_pos = skeleton.rest_positions() @ P.T
    tail = skeleton.tail @ P.T
    hinge = skeleton.hinge @ P.T
    B = model.n_bodies
    joint = np.full(B, -1)
    seg: dict[int, Segment] = {}
    for b, name in enumerate(model.body_names):
        bm = jmap.bodies.get(name)
        if bm is None:
            continue
        joint[b] = joint_index(skeleton, bm.joint, where, jmap.name)
        if bm.to is not None:
            seg[b] = segment(skeleton, bm.frm, bm.to, where, jmap.name, bm.tip)
    O = np.empty((B, 3, 3))
    for b, name in enumerate(model.body_names):
        bm = jmap.bodies.get(name)
        par = model.body_parent[b]
        inherited = O[par] if par >= 0 else np.eye(3)
        if bm is not None and isinstance(bm.rest, np.ndarray):
            O[b] = bm.rest
        elif bm is None or bm.rest == "inherit":
            O[b] = inherited
        elif bm.rest == "none":
            O[b] = np.eye(3)
        else:
            O[b] = _auto_rest(model, b, joint, seg[b].rest_vector(rest_pos, tail), hinge)
    lens = []
    for side in "lr":
        fem, tib = model.body(f"{side}femur"), model.body(f"{side}tibia")
        L_src = sum(np.linalg.norm(seg[k].rest_vector(rest_pos, tail)) for k in (fem, tib))
        L_h = np.linalg.norm(model.body_bone[fem]) + np.linalg.norm(model.body_bone[tib])
        lens.append((L_h, L_src))
    L_h, L_src = np.mean(lens, axis=0)
    if not L_src > 0:
        raise MocapError(f"{where}: the source's leg segments have zero length; cannot scale the root path")
    report = {n: (model.body(bn), segment(skeleton, f, t, where, jmap.name)) for n, (bn, f, t) in jmap.report.items()}
    aim = np.array([name in jmap.bodies and jmap.bodies[name].aim for name in model.body_names])
    return Binding(jmap, joint, O, seg, report, float(L_h / L_src), aim)


def _auto_rest(model: HumanModel, b: int, joint: np.ndarray, d_src: np.ndarray, hinge_src: np.ndarray) -> np.ndarray:
    """Rest compensation: humo's rest bone direction onto the source's, hinges aligned."""
    d_h = model.body_bone[b]
    if np.linalg.norm(d_h) < 1e-9 or np.linalg.norm(d_src) < 1e-9:
        return np.eye(3)
    R0 = rotfit.minimal_rotation(d_h, d_src)
    pair = None
    if _n_dof(model, b) == 1 and np.linalg.norm(hinge_src[joint[b]]) > 0:
        pair = (_hinge_axis(model, b), hinge_src[joint[b]])
    else:
        for c in np.flatnonzero(model.body_parent == b):
            if _n_dof(model, c) == 1 and joint[c] >= 0 and np.linalg.norm(hinge_src[joint[c]]) > 0:
                pair = (_hinge_axis(model, c), hinge_src[joint[c]])
                break
    if pair is None:
        return R0
    h_h, h_s = pair
    if np.dot(R0 @ h_h, h_s) < 0:  # hinge axes are defined up to sign; keep the smaller twist
        h_s = -h_s
    return rotfit.triad(d_h, h_h, d_src, h_s)


def _n_dof(model: HumanModel, b: int) -> int:
    return int((model.body_dof[b] >= 0).sum())


def _hinge_axis(model: HumanModel, b: int) -> np.ndarray:
    k = int(np.flatnonzero(model.body_dof[b] >= 0)[0])
    return model.body_axes[b][:, k]


# ------------------------------------------------------------------------------------------
def retarget(motion: Motion, model: HumanModel, jmap: JointMap | None = None, *, clip: bool = False,
             floor: bool = True, binding: Binding | None = None) -> Retargeted:
    """Retarget ``motion`` onto ``model``; ``jmap`` defaults to the built-in map that fits.

    Returns q (T, 38) with the limits report.  ``clip``: fit every rotational DOF (not yaw)
    inside the model's limits (a bounded fit, parents first; see :func:`solve`), else the
    unconstrained fit.  ``floor``: shift the clip vertically so the feet rest on z = 0.
    """
    if binding is None:
        jmap = jmap if jmap is not None else detect_map(motion.skeleton, motion.source, model)
        binding = bind(jmap, motion.skeleton, model, motion.source)
    q, wanted = solve(motion, model, binding, bounded=clip)
    broken = tuple(sanity.find_broken(model, wanted, motion.fps))
    lo, hi = model.lower, model.upper
    over = np.maximum(lo - wanted, 0.0) + np.maximum(wanted - hi, 0.0)
    over[:, 3] = 0.0  # yaw is unwrapped and continuous, never limited
    outside = np.sum(over > 1e-9, axis=0)
    excess = over.max(axis=0)
    notes = motion.notes
    level = np.eye(3)
    if floor:
        q, level = place_on_floor(model, q, motion.fps, clip)
        angle = np.degrees(np.arccos(np.clip(level[2, 2], -1, 1)))
        if angle > 0:
            notes = notes + (f"floor levelled (tilted {angle:.2f} deg in the file)",)
    at_limit = np.zeros((len(q), model.n_bodies), dtype=bool)
    for b in range(model.n_bodies):
        dofs = model.body_dof[b][model.body_dof[b] >= 3]
        at_limit[:, b] = np.any(over[:, dofs] > 1e-9, axis=1) if dofs.size else False
    return Retargeted(motion.name, motion.source, motion.fps, q, outside, excess,
                      int(np.any(over > 1e-9, axis=1).sum()), clip, motion.broken, binding.jmap.name,
                      notes, binding, at_limit if clip else None,
                      sanity.component_mask(model, list(broken), len(q)), level, broken)


def solve(motion: Motion, model: HumanModel, binding: Binding, bounded: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """The joint angles and root path (T, 38) before floor placement, and the angles each
    body wanted (T, 38): its unconstrained fit given its parent's achieved orientation.

    ``bounded``: every body is fitted inside its joint limits (yaw excepted), parents first,
    so a child aims at its own world target from wherever its parent could go and makes up
    what it can.  Without it the two arrays are the same.
    """
    P = binding.jmap.axes
    Rs = motion.world_rotations()
    used = np.unique(binding.joint[binding.joint >= 0])
    Rsrc = np.zeros((motion.n_frames, motion.skeleton.n_joints, 3, 3))
    Rsrc[:, used] = P @ Rs[:, used] @ P.T
    ps = motion.world_positions(Rs) if binding.aim.any() else None
    T = motion.n_frames
    q = np.zeros((T, DOF))
    wanted = np.zeros((T, DOF))
    Rw = np.empty((model.n_bodies, T, 3, 3))
    for b in range(model.n_bodies):
        par = model.body_parent[b]
        Rpar = Rw[par] if par >= 0 else None
        j = binding.joint[b]
        if j < 0:
            Rw[b] = Rpar if Rpar is not None else np.eye(3)
            continue
        target = Rsrc[:, j] @ binding.rest[b]
        if binding.aim[b]:
            v = binding.segments[b].world_vector(Rs, ps, motion.skeleton.tail) @ P.T
            target = rotfit.minimal_rotation(target @ model.body_bone[b], v) @ target
        L = target if Rpar is None else np.swapaxes(Rpar, -1, -2) @ target
        free, angles, Lfit = fit_joint_both(model, b, L, bounded)
        for s in range(3):
            if model.body_dof[b, s] >= 0:
                q[:, model.body_dof[b, s]] = angles[:, s]
                wanted[:, model.body_dof[b, s]] = free[:, s]
        Rw[b] = Lfit if Rpar is None else Rpar @ Lfit
    # yaw: continuous over the clip, its range centred on zero by whole turns (a clip that
    # spins up to two turns stays inside the model's +-360 degrees)
    q[:, 3] = np.unwrap(q[:, 3])
    q[:, 3] -= 2 * np.pi * np.round(0.5 * (q[:, 3].min() + q[:, 3].max()) / (2 * np.pi))
    q[:, 0:3] = (motion.root @ P.T) * binding.scale
    wanted[:, [0, 1, 2, 3]] = q[:, [0, 1, 2, 3]]
    return q, wanted


def fit_joint(model: HumanModel, b: int, L: np.ndarray, bounded: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Fit the local rotation L (T, 3, 3) on body b's kept DOFs (within its limits when
    ``bounded``).

    Returns angles (T, 3) for the x, y, z slots (0 where dropped) and the achieved local
    rotation (T, 3, 3) ``A Rz Ry Rx A^T``.
    """
    _, ang, Lfit = fit_joint_both(model, b, L, bounded)
    return ang, Lfit


def fit_joint_both(model: HumanModel, b: int, L: np.ndarray, bounded: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(free (T, 3), fitted (T, 3), achieved local rotation (T, 3, 3)) for body b.

    ``free`` is the unconstrained fit (angles brought towards the limits by whole turns);
    ``fitted`` equals it unless ``bounded``, where frames whose free fit leaves the limits are
    refitted inside them by :func:`rotfit.fit_bounded` on the direction-weighted score (from
    both Euler solutions of a 3-DOF joint, the better kept), so the bone keeps its direction
    as well as the limits allow.
    """
    A = model.body_axes[b]
    slots = model.body_dof[b]
    kept = [s for s in range(3) if slots[s] >= 0]
    Lp = A.T @ L @ A
    lo = np.where(slots >= 0, model.lower[np.maximum(slots, 0)], -np.pi)
    hi = np.where(slots >= 0, model.upper[np.maximum(slots, 0)], np.pi)
    T = L.shape[0]
    ang = np.zeros((T, 3))
    d = model.body_bone[b]
    n = np.linalg.norm(d)
    W = np.eye(3) + (DIRECTION_WEIGHT * np.outer(d, d) / n**2 if n > 1e-9 else 0.0)
    M = Lp @ (A.T @ W @ A)
    starts = []
    if len(kept) == 3:
        zyx = matrix_to_euler_zyx(Lp)
        first = zyx[:, ::-1]                                   # x, y, z
        second = np.stack([first[:, 0] + np.pi, np.pi - first[:, 1], first[:, 2] + np.pi], axis=1)
        first = rotfit.wrap_to_interval(first, lo, hi)
        second = rotfit.wrap_to_interval(second, lo, hi)
        # The principal solution (middle angle within +-90 deg) unless only the other one is
        # inside the limits: switching on anything less flips the angles back and forth
        # between frames where both are outside.
        v1 = rotfit.violation(first, lo, hi).sum(axis=1)
        v2 = rotfit.violation(second, lo, hi).sum(axis=1)
        ang = np.where(((v2 == 0) & (v1 > 0))[:, None], second, first)
        starts = [first, second]
    else:
        if len(kept) == 2:
            a_out, a_in = rotfit.fit_two_axes(M, kept[1], kept[0], init=Lp)
            ang[:, kept[1]], ang[:, kept[0]] = a_out, a_in
        else:
            ang[:, kept[0]] = rotfit.best_angle(M, kept[0])
        ang = rotfit.wrap_to_interval(ang, lo, hi)
        ang[:, [s for s in range(3) if s not in kept]] = 0.0
        starts = [ang]
    free = ang
    if bounded:
        out = np.flatnonzero(rotfit.violation(free, lo, hi).max(axis=1) > 0)
        if out.size:
            keep = np.isin(np.arange(3), kept)
            best, best_score = None, None
            for st in starts:
                a = rotfit.fit_bounded(M[out], keep, lo, hi, st[out])
                sc = rotfit.score(M[out], a)
                if best is None:
                    best, best_score = a, sc
                else:
                    better = sc > best_score
                    best = np.where(better[:, None], a, best)
                    best_score = np.maximum(sc, best_score)
            ang = free.copy()
            ang[out] = best
    return free, ang, A @ rotfit.zyx_matrix(ang) @ A.T


def place_on_floor(model: HumanModel, q: np.ndarray, fps: float, bounded: bool) -> tuple[np.ndarray, np.ndarray]:
    """Level the clip's floor and put it at z = 0 (see :mod:`humo.mocap.floor`).

    q (T, 38) -> (q on the floor, the levelling rotation (3, 3), identity when none).  The
    rotation turns the root rigidly (position and orientation, angles refitted); no joint
    angle changes.
    """
    q = q.copy()
    Rt = np.eye(3)
    pts, still = ground.supported(model, q, fps)
    low = pts[still]
    if len(low):  # the plane under the floor, not under steps or hanging feet
        low = low[low[:, 2] <= ground.lowest_level(low[:, 2]) + 2 * ground.RAISED]
    coef = ground.fit_floor_plane(low)
    angle = 0.0
    if coef is not None:
        angle = float(np.degrees(np.arctan(np.hypot(coef[1], coef[2]))))
        if 0.05 < angle <= ground.MAX_TILT_DEG:
            Rt = ground.tilt(coef)
            q[:, :3] = q[:, :3] @ Rt.T
            R = Rt @ pose_soa(model, q).R[0].transpose(2, 0, 1)
            yaw = q[:, 3].copy()
            _, ang, _ = fit_joint_both(model, 0, R, bounded)
            q[:, [5, 4, 3]] = ang
            q[:, 3] = yaw + np.angle(np.exp(1j * (q[:, 3] - yaw)))  # the yaw's turns as before
            pts, still = ground.supported(model, q, fps)
    z = pts[still, 2] if still.sum() >= 10 else ground.lowest_points(model, q)
    q[:, 2] -= ground.floor_height(model, q, fps, z)
    return q, Rt


# ------------------------------------------------------------------------------------------
def body_directions(model: HumanModel, q: np.ndarray) -> np.ndarray:
    """(B, T, 3) world unit bone direction of every body (zero for the root)."""
    pose = pose_soa(model, q)
    d = model.body_bone / np.maximum(np.linalg.norm(model.body_bone, axis=1, keepdims=True), 1e-12)
    return np.einsum("bijt,bj->bti", pose.R, d)


def segment_errors(motion: Motion, q: np.ndarray, model: HumanModel, binding: Binding,
                   level: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Angle [rad] per frame between each humo segment (FK of q) and the source segment it
    represents (FK of the source skeleton): ``{name: (T,)}``.  Keys are humo body names, the
    joint map's report names, and ``root`` (the pelvis orientation error); a segment of zero
    length in the file has no direction and no key.  ``level``: the
    floor-levelling rotation q was turned by (``Retargeted.level``), applied to the source."""
    Lv = np.eye(3) if level is None else level
    P = Lv @ binding.jmap.axes          # source vectors -> levelled humo axes
    Rs = motion.world_rotations()
    ps = motion.world_positions(Rs)
    tail = motion.skeleton.tail
    dirs = body_directions(model, q)
    out = {}
    pose = pose_soa(model, q)
    jr = binding.joint[0]
    Rt = P @ Rs[:, jr] @ binding.jmap.axes.T @ binding.rest[0]
    Rh = pose.R[0].transpose(2, 0, 1)
    out["root"] = np.arccos(np.clip((np.einsum("tij,tij->t", Rh, Rt) - 1) / 2, -1, 1))
    items = [(model.body_names[b], b, s) for b, s in binding.segments.items()]
    items += [(n, b, s) for n, (b, s) in binding.report.items()]
    for name, b, s in items:
        v = s.world_vector(Rs, ps, tail) @ P.T
        n = np.linalg.norm(v, axis=1)
        if not np.any(n > 1e-9):  # a zero-length segment in the file (MotionBuilder's thorax): no direction
            continue
        u = v / np.maximum(n, 1e-12)[:, None]
        out[name] = np.arccos(np.clip(np.sum(u * dirs[b], axis=1), -1.0, 1.0))
    return out


def direction_differences(model: HumanModel, qa: np.ndarray, qb: np.ndarray) -> dict[str, np.ndarray]:
    """Per body, the angle [rad] between its bone direction in qa and in qb (T, 38) each,
    plus the root orientation difference: ``{body: (T,)}``."""
    da, db = body_directions(model, qa), body_directions(model, qb)
    out = {}
    pa, pb = pose_soa(model, qa), pose_soa(model, qb)
    out["root"] = np.arccos(np.clip((np.einsum("ijt,ijt->t", pa.R[0], pb.R[0]) - 1) / 2, -1, 1))
    for b in range(1, model.n_bodies):
        out[model.body_names[b]] = np.arccos(np.clip(np.sum(da[b] * db[b], axis=1), -1.0, 1.0))
    return out
