"""The walk of HMT-II: the mapped walking clip's gait on the planned root path, feet pinned.

HMT-I's walk has the mocap's legs (inference) on the HMP's root path, so its feet slide: the
stride of the clip and the speed of the path do not agree frame by frame.  Here:

1. The walk is resampled every 1 / fps of its mapped timing.
2. **Stances** come from the mapped mocap q_m: a foot is in stance while its lowest sole point
   is within ``stance_height`` of the floor (q_m is aligned onto the path frame by frame, so
   heights are the clip's own); runs shorter than ``min_stance`` frames are dropped.
3. **Ends.**  The first and last ``walk_blend`` seconds blend into the HMP's first and last
   walk frames (the task's start and the act's stance), so the walk joins the act exactly.
4. **Pinning.**  During each stance the foot stays where it landed (position and orientation
   of its first stance frame, lowered or raised onto the floor; a stance that holds an end of
   the walk stays where the HMP's end frame puts the foot), by IK on the root and the legs,
   with every stance foot of the frame held at once.
5. **Collision.**  Frames that collide take the HMP's upper body (A2..A5), blended in over
   ``walk_blend`` seconds; a frame that still collides fails the replan.

A walk is not statically balanced (single support moves the CoM off the stance foot's
polygon): its balance is the actor's.  The ZMP margin is reported, not enforced.
"""
from __future__ import annotations

import numpy as np

from humo.errors import PlanningFailed
from humo.model import kinematics as kin
from humo.model.skeleton import DOF
from humo.motion import ik
from humo.plan.spaces import StepContext, check_configurations

STANCE_HEIGHT = 0.03   # [m] sole above the floor that still counts as stance
MIN_STANCE = 3         # frames


def resample(Q: np.ndarray, t: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Frames Q (n, 38) at times t (n,) -> every 1 / fps s from t[0] to t[-1] (the last exact)."""
    n = max(int(np.ceil((t[-1] - t[0]) * fps)) + 1, 2)
    tf = np.linspace(t[0], t[-1], n)
    return np.stack([np.interp(tf, t, Q[:, j]) for j in range(Q.shape[1])], axis=1), tf


def sole_heights(model, Q: np.ndarray, foot: str) -> np.ndarray:
    """(n,) height [m] of the lowest contact point of ``foot`` in frames Q (n, 38)."""
    return kin.contact_points(model, Q, foot)[..., 2].min(axis=-1)


def stances(model, Qm: np.ndarray, foot: str, floor: float, height: float = STANCE_HEIGHT,
            min_len: int = MIN_STANCE) -> list[tuple[int, int]]:
    """Stance intervals (first, last frame) of ``foot`` in the mapped mocap Qm (n, 38)."""
    low = sole_heights(model, Qm, foot) <= floor + height
    out, start = [], None
    for i, v in enumerate(np.append(low, False)):  # a scan over frames of one walk (tens)
        if v and start is None:
            start = i
        elif not v and start is not None:
            if i - start >= min_len:
                out.append((start, i - 1))
            start = None
    return out


def replan_walk(ctx: StepContext, Q1: np.ndarray, t1: np.ndarray, Qh: np.ndarray, qm: np.ndarray | None,
                support, cfg) -> tuple[np.ndarray, np.ndarray, dict]:
    """HMT-II's walk from HMT-I's walk frames Q1 (n, 38) at times t1 (n,), the HMP's walk
    frames Qh (n, 38) and the mapped mocap qm (n, 38)."""
    m = ctx.model
    floor = float(ctx.checker.floor_z) if hasattr(ctx.checker, "floor_z") else 0.0
    Q, t = resample(Q1, t1, cfg.fps)
    H, _ = resample(Qh, t1, cfg.fps)
    M, _ = resample(qm if qm is not None else Q1, t1, cfg.fps)
    n = len(Q)
    # 3. ends blend into the HMP's walk start and end
    w_end = _ramp(t, cfg.walk_blend)
    Q = w_end[:, None] * Q + (1 - w_end[:, None]) * np.where((t < 0.5 * t[-1])[:, None], H[0], H[-1])
    Q[0], Q[-1] = Qh[0], Qh[-1]
    # 2.+4. stances and pinning
    feet = [f for f in support if f in m.frames]
    pins = {}
    for f in feet:
        for a, b in stances(m, M, f, floor):
            if a == 0:
                src = Q[0]
            elif b == n - 1:
                src = Q[-1]
            else:
                src = Q[a]
            pos = kin.contact_points(m, src, f)            # (P, 3)
            R = kin.frame_rotation(m, src, f)
            lift = floor - pos[:, 2].min() if 0 < a and b < n - 1 else 0.0
            for i in range(a, b + 1):
                pins.setdefault(i, []).append((f, kin.frame_points(m, src, f) + np.array([0.0, 0.0, lift]), R))
    movable = np.zeros(DOF, bool)
    movable[np.asarray(m.components["A1"])] = True
    skate_before = _skate(m, Q, pins)
    groups: dict = {}
    for i, ps in pins.items():
        if 0 < i < n - 1:
            groups.setdefault(tuple(p[0] for p in ps), []).append(i)
    for names, idx in groups.items():
        idx = np.array(idx)
        targets = []
        for k, f in enumerate(names):
            pos = np.stack([pins[i][k][1] for i in idx])
            ori = np.stack([pins[i][k][2] for i in idx])
            targets.append(ik.FrameTarget(f, pos, ori))
        r = ik.solve(m, Q[idx], targets=targets, movable=movable, iterations=40, target_tol=2e-3)
        Q[idx] = r.q
    skate_after = _skate(m, Q, pins)
    # 5. collision: the HMP's upper body where the walk collides
    bad = ~check_configurations(ctx, Q, None)
    replaced = 0
    if bad.any():
        upper = np.concatenate([np.asarray(m.components[c]) for c in ("A2", "A3", "A4", "A5")])
        w = _dilate(bad, t, cfg.walk_blend)
        Q[:, upper] = (1 - w[:, None]) * Q[:, upper] + w[:, None] * H[:, upper]
        replaced = int((w > 0).sum())
        bad = ~check_configurations(ctx, Q, None)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise PlanningFailed(f"walk: frame {i} (t = {t[i]:.2f} s) still collides with the HMP's upper body "
                             "on the mocap gait")
    ok = np.asarray(ctx.checker.edge_free(Q[:-1], Q[1:], support=tuple(support)), bool)
    if not ok.all():
        # the pieces between frames: halve them where a chord fails (a few rounds)
        Q, t = _refine(ctx, Q, t, ok, support)
    stats = {"frames_in": len(Q1), "frames": len(Q), "stances": {f: len(stances(m, M, f, floor)) for f in feet},
             "foot_skate_before": skate_before, "foot_skate": skate_after, "upper_body_from_hmp_frames": replaced,
             "duration": float(t[-1] - t[0])}
    return Q, t - t[0], stats


def _ramp(t: np.ndarray, width: float) -> np.ndarray:
    """(n,) 0 at both ends of t, 1 inside, smooth (cosine) over ``width`` seconds."""
    d = np.minimum(t - t[0], t[-1] - t)
    x = np.clip(d / max(width, 1e-9), 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * x)


def _dilate(bad: np.ndarray, t: np.ndarray, width: float) -> np.ndarray:
    """(n,) weight 1 at failing frames, falling smoothly to 0 within ``width`` seconds."""
    tb = t[bad]
    d = np.abs(t[:, None] - tb[None, :]).min(axis=1)
    x = np.clip(1.0 - d / max(width, 1e-9), 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * x)


def _skate(model, Q: np.ndarray, pins: dict) -> float:
    """Largest horizontal slide [m] of a pinned foot from its pin, over the pinned frames."""
    worst = 0.0
    for f in {p[0] for ps in pins.values() for p in ps}:
        idx = np.array([i for i, ps in pins.items() if any(p[0] == f for p in ps)])
        target = np.stack([next(p[1] for p in pins[i] if p[0] == f) for i in idx])
        x = kin.frame_points(model, Q[idx], f)
        worst = max(worst, float(np.linalg.norm(x[:, :2] - target[:, :2], axis=1).max()))
    return worst


def _refine(ctx, Q, t, ok, support, rounds: int = 4):
    for _ in range(rounds):
        bad = np.flatnonzero(~ok)
        if not len(bad):
            return Q, t
        mid = 0.5 * (Q[bad] + Q[bad + 1])
        Q = np.insert(Q, bad + 1, mid, axis=0)
        t = np.insert(t, bad + 1, 0.5 * (t[bad] + t[bad + 1]))
        if not check_configurations(ctx, Q, None).all():
            break
        ok = np.asarray(ctx.checker.edge_free(Q[:-1], Q[1:], support=tuple(support)), bool)
    if not ok.all():
        i = int(np.flatnonzero(~ok)[0])
        raise PlanningFailed(f"walk: the piece between frames {i} and {i + 1} (t = {t[i]:.2f} s) "
                             "could not be certified collision-free")
    return Q, t
