"""The walk of HMT-II: the mapped walking clip's gait on the planned root path, feet pinned.

HMT-I's walk has the mocap's legs (inference) on the HMP's root path, so its feet slide: the
stride of the clip and the speed of the path do not agree frame by frame.  Here:

1. The walk is worked on at HMT-I's frames (the HMP's, whose pieces are certified) and its
   mapped timing, resampled every 1 / fps s at the end (:func:`humo.plan.timing.certify`
   puts the walk's own points where a chord between two frames would cut a corner).
2. **Stances** come from the mapped mocap q_m: a foot is in stance while its lowest sole point
   is within ``log = logging.getLogger(__name__)
STANCE_HEIGHT`` of the floor and it does not swing forward relative to the
   pelvis (:func:`stances`); runs shorter than ``MIN_STANCE`` frames are dropped.
3. **Ends.**  The first and last ``walk_blend`` seconds blend into the HMP's first and last
   walk frames (the task's start and the act's stance), so the walk joins the act exactly;
   both feet stand there (double support).
4. **Pinning.**  During each stance the foot stays where it landed (position and orientation
   of its first stance frame, lowered or raised onto the floor; a stance that holds an end of
   the walk stays where the HMP's end frame puts the foot), by IK on the root and the legs,
   with every stance foot of the frame held at once.
5. **Collision.**  Frames that collide take the HMP's upper body (A2..A5), blended in over
   ``walk_blend`` seconds; where that is not enough (ducking under a sign takes the HMP's
   lowered pelvis), the HMP's whole frame, blended in the same way (its feet glide there:
   the skate is reported); a frame that still collides fails the replan.  (Re-pinning the
   legs under the HMP's pelvis was tried: it crossed the legs.)

The walk is first stretched in time where the mapped segment is faster than a person turns
(``TURN_RATE``) or walks (``WALK_SPEED``): Placing's 180° turn on the spot maps onto a
half-second segment.

The pinning IK also keeps the CoM ``margin`` inside the polygon of each frame's stance feet,
so the walk is statically balanced frame by frame (a careful, quasi-static walk: in single
support the pelvis shifts over the stance foot).  The ZMP margin is reported, not enforced:
at the clip's pace a quasi-static walk is not dynamically balanced.
"""
from __future__ import annotations

import logging

import numpy as np

from humo.errors import PlanningFailed
from humo.model import kinematics as kin
from humo.model.skeleton import DOF
from humo.motion import ik
from humo.motion.path import Path
from humo.plan.spaces import StepContext, failing_frames
from humo.plan.timing import certify

WALK_TRAVEL = 0.5      # [m] a walk this long or longer takes the clip's gait
log = logging.getLogger(__name__)
STANCE_HEIGHT = 0.04   # [m] sole above the floor that still counts as stance
SWING_SPEED = 0.15     # [m/s] forward sole speed relative to the pelvis above which a foot swings
MIN_STANCE = 3         # frames
MIN_STANCE_TIME = 0.1  # [s] shortest stance of a clip's gait
TURN_RATE = 1.5        # [rad/s] fastest heading change of a walk (a brisk turn on the spot)
WALK_SPEED = 1.4       # [m/s] fastest root speed of a walk


def sole_heights(model, Q: np.ndarray, foot: str) -> np.ndarray:
    """(n,) height [m] of the lowest contact point of ``foot`` in frames Q (n, 38)."""
    return kin.contact_points(model, Q, foot)[..., 2].min(axis=-1)


def stances(model, Qm: np.ndarray, t: np.ndarray, foot: str, floor: float, height: float = STANCE_HEIGHT,
            swing: float = SWING_SPEED, min_len: int = MIN_STANCE) -> list[tuple[int, int]]:
    """Stance intervals (first, last frame) of ``foot`` in the mapped mocap Qm (n, 38) at
    times t (n,): the sole low, and the foot not swinging forward relative to the pelvis.

    Relative to the pelvis a stance foot moves backward (at the walking speed, whatever the
    path's speed) or stands, a swinging foot moves forward.  The relative motion is the clip's
    own: it does not depend on how q_m was placed on the path frame by frame, nor on whether
    the path walks as fast as the actor did."""
    x = kin.frame_points(model, Qm, foot)[:, :2] - Qm[:, :2]
    c, s = np.cos(Qm[:, 3]), np.sin(Qm[:, 3])
    forward = c * x[:, 0] + s * x[:, 1]          # along the pelvis' heading [m]
    vf = np.gradient(forward, t) if len(Qm) > 2 else np.zeros(len(Qm))
    return _runs((sole_heights(model, Qm, foot) <= floor + height) & (vf <= swing), min_len)


def progress(Q: np.ndarray) -> np.ndarray:
    """(n,) in [0, 1]: half horizontal root travel, half frame count, along frames Q (n, 38).
    A walk's path has stretches where the root stands while the arms move; pure distance
    would squeeze those into an instant."""
    d = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(Q[:, :2], axis=0), axis=1))])
    k = np.linspace(0.0, 1.0, len(Q))
    return 0.5 * (d / max(d[-1], 1e-12) + k) if d[-1] > 1e-9 else k


def gait_frames(model, clip_q: np.ndarray, fps: float, a: int, b: int, Q1: np.ndarray, Qh: np.ndarray,
                rate: float = 60.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The walk on the path with the clip's own gait and pace.

    Clip frames a..b (full rate ``fps``; sampled at about ``rate`` Hz) give the times, root
    height, pitch and roll and the legs; each is placed at the path frame of the same progress
    (:func:`progress` of the clip segment and of the HMP's walk frames Qh): the root's x, y and
    heading from the HMP, the upper body (A2..A5) from HMT-I's frames Q1.  Returns the frames
    (k, 38), their times (k,) [s], the clip frames (k, 38) in the clip's own world (for the
    stances) and each frame's progress (k,)."""
    step = max(int(round(fps / rate)), 1)
    idx = np.unique(np.concatenate([np.arange(a, b + 1, step), [b]]))
    C = clip_q[idx]
    t = (idx - a) / fps
    pc = progress(clip_q[a:b + 1])[idx - a]
    ph = progress(Qh)
    out = np.empty_like(C)
    for j in range(DOF):  # interpolation column by column (38 columns)
        out[:, j] = np.interp(pc, ph, Q1[:, j])
    yaw = np.interp(pc, ph, np.unwrap(Qh[:, 3]))
    out[:, 0] = np.interp(pc, ph, Qh[:, 0])
    out[:, 1] = np.interp(pc, ph, Qh[:, 1])
    out[:, 3] = yaw
    lower = np.setdiff1d(np.asarray(model.components["A1"]), [0, 1, 3])
    out[:, lower] = C[:, lower]
    return model.clip(out), t, C, pc


def stances_world(model, C: np.ndarray, t: np.ndarray, foot: str, height: float = STANCE_HEIGHT,
                  speed: float = 0.35, min_time: float = MIN_STANCE_TIME) -> list[tuple[int, int]]:
    """Stance intervals of ``foot`` in clip frames C (k, 38) in the clip's own world at times t:
    the sole within ``height`` of the clip's floor (its lowest sole point), slower than
    ``speed`` [m/s], for ``min_time`` [s] or longer."""
    h = sole_heights(model, C, foot)
    x = kin.frame_points(model, C, foot)[:, :2]
    v = np.linalg.norm(np.gradient(x, t, axis=0), axis=1) if len(C) > 2 else np.zeros(len(C))
    runs = _runs((h <= h.min() + height) & (v <= speed), 1)
    return [(a, b) for a, b in runs if t[b] - t[a] >= min_time]


def _runs(flag: np.ndarray, min_len: int) -> list[tuple[int, int]]:
    """(first, last) of every run of True in ``flag`` (n,) at least ``min_len`` long."""
    edges = np.diff(np.concatenate([[0], np.asarray(flag, np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [(int(a), int(b) - 1) for a, b in zip(starts, stops) if b - a >= min_len]


def replan_walk(ctx: StepContext, Q1: np.ndarray, t1: np.ndarray, Qh: np.ndarray, qm: np.ndarray | None,
                support, cfg, clip=None) -> tuple[np.ndarray, np.ndarray, dict]:
    """HMT-II's walk from HMT-I's walk frames Q1 (n, 38) at times t1 (n,), the HMP's walk
    frames Qh (n, 38) and the mapped mocap qm (n, 38).  ``clip``: (clip frames (F, 38), fps,
    first, last) of the mapped walking segment; with it, and a walk that travels, the gait is
    the clip's (:func:`gait_frames`), else HMT-I's frames are pinned where they stand."""
    m = ctx.model
    floor = float(ctx.checker.floor_z) if hasattr(ctx.checker, "floor_z") else 0.0
    travel = float(np.linalg.norm(np.diff(Qh[:, :2], axis=0), axis=1).sum())
    mode = "clip gait" if clip is not None and travel >= WALK_TRAVEL else "in place"
    stretch = 1.0
    if mode == "clip gait":
        cq, fps, a, b = clip
        Q, t, C, pc = gait_frames(m, np.asarray(cq, float), float(fps), int(a), int(b), Q1, Qh)
        step_stances = lambda f: stances_world(m, C, t, f)  # noqa: E731
    else:
        # a walk no faster than a person turns and walks (the mapped segment may be short)
        turn = float(np.abs(np.diff(np.unwrap(Qh[:, 3]))).sum())
        need = max(turn / TURN_RATE, travel / WALK_SPEED, 1e-9)
        stretch = max(1.0, need / max(t1[-1] - t1[0], 1e-9))
        # HMT-I's own frames (the HMP's: their pieces are certified), resampled at the end
        Q, t = Q1.copy(), t1[0] + (t1 - t1[0]) * stretch
        M = qm if qm is not None else Q1
        step_stances = lambda f: stances(m, M, t, f, floor)  # noqa: E731
    ph = progress(Qh)
    if mode == "clip gait":  # the HMP at each gait frame's progress (for the ends and the fallbacks)
        H = np.stack([np.interp(pc, ph, Qh[:, j]) for j in range(DOF)], axis=1)
        H[:, 3] = np.interp(pc, ph, np.unwrap(Qh[:, 3]))
        H[0], H[-1] = Qh[0], Qh[-1]
    else:
        H = Qh
    n = len(Q)
    # 3. ends blend into the HMP's walk start and end
    w_end = _ramp(t, cfg.walk_blend)
    Q = w_end[:, None] * Q + (1 - w_end[:, None]) * np.where((t < 0.5 * t[-1])[:, None], H[0], H[-1])
    Q[0], Q[-1] = Qh[0], Qh[-1]
    # 2.+4. stances and pinning
    feet = [f for f in support if f in m.frames]
    pins = {}
    counts = {}
    for f in feet:
        found = step_stances(f)
        counts[f] = len(found)
        for a, b in found:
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
    # Both feet stand while the gait blends in and out: the walk starts and ends in double
    # support, where the HMP's standing frames are balanced.
    for i in np.flatnonzero((t - t[0] < cfg.walk_blend) | (t[-1] - t < cfg.walk_blend)):
        src = Q[0] if t[i] - t[0] < cfg.walk_blend else Q[-1]
        pins[int(i)] = [(f, kin.frame_points(m, src, f), kin.frame_rotation(m, src, f)) for f in feet]
    skate_before = _skate(m, Q, pins)
    for _ in range(2):  # the second pass measures the polygon where the first put the feet
        Q = _pin(m, Q, pins, np.asarray(m.components["A1"]), margin=cfg.margin)
    # 5. collision: the HMP's upper body where the walk collides, then the HMP's whole frame
    upper = np.concatenate([np.asarray(m.components[c]) for c in ("A2", "A3", "A4", "A5")])
    levels = [upper] + [np.arange(DOF)] * 8   # the last repeats, wider each time
    bad = failing_frames(ctx, Q)
    _log_failures(ctx, Q, bad, support, "pinning")
    replaced = {}
    for level, dofs in enumerate(levels):
        if not bad.any():
            break
        w = _dilate(bad, t, cfg.walk_blend)
        Q[:, dofs] = (1 - w[:, None]) * Q[:, dofs] + w[:, None] * H[:, dofs]
        name = "upper body" if level == 0 else "whole frame"
        replaced[name] = replaced.get(name, 0) + int((w > 0).sum())
        bad = failing_frames(ctx, Q)
        if level < 2:
            _log_failures(ctx, Q, bad, support, name)
    Q, rebalanced = _balance_on_contacts(ctx, Q, support, floor, cfg.margin)
    skate_after = _skate(m, Q, pins)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise PlanningFailed(f"walk: frame {i} (t = {t[i]:.2f} s) or the piece after it still collides with the HMP's frames "
                             f"blended in{_what(ctx, Q[i], support)}")
    # every 1 / fps s of the timing; chords that cut a corner get the walk's own points
    path = _frames_path(Q, ctx.weights)
    s_of_t = path.s
    tf = np.linspace(t[0], t[-1], max(int(np.ceil((t[-1] - t[0]) * cfg.fps)) + 1, 2))
    sf = np.interp(tf, t, s_of_t)
    # the frames as written are balanced on the feet they stand on (interpolation between
    # two balanced frames need not be)
    Qf = path.at(sf)
    for _ in range(6):  # a pass changes the contacts' neighbourhood it measured; repeat until still
        Qf, again = _balance_on_contacts(ctx, Qf, support, floor, cfg.margin)
        rebalanced += again
        if not again:
            break
    path = _frames_path(Qf, ctx.weights)
    sf = path.s
    try:
        Q, sf, t, added = certify(ctx, path, Qf, sf, tf, tuple(support))
    except PlanningFailed as exc:
        raise PlanningFailed(f"walk: {exc}") from None
    stats = {"frames_in": len(Q1), "frames": len(Q), "stances": counts,
             "foot_skate_before": skate_before, "foot_skate": skate_after, "from_hmp_frames": replaced,
             "mode": mode, "time_stretch": stretch, "rebalanced_frames": rebalanced, "certify_added_frames": added, "duration": float(t[-1] - t[0])}
    return Q, t - t[0], stats


def _log_failures(ctx, Q: np.ndarray, bad: np.ndarray, support, after: str) -> None:
    """At debug level: how many frames fail after a step, and the pairs that meet most."""
    if not log.isEnabledFor(logging.DEBUG):
        return
    import collections

    why = collections.Counter(h[:2] for i in np.flatnonzero(bad)
                              for h in ctx.checker.explain(Q[i], support=tuple(support))[:2])
    log.debug("walk: after %s, %d of %d frames fail; pairs %s", after, int(bad.sum()), len(Q), why.most_common(6))


def _balance_on_contacts(ctx, Q: np.ndarray, support, floor: float, margin: float,
                         contact: float = 0.01) -> tuple[np.ndarray, int]:
    """Frames whose CoM is short of ``margin`` inside the polygon of the feet on the floor
    (lowest sole point within ``contact`` [m], the rule ``humo check`` uses; of those, the ones
    down in the neighbouring frames too) are balanced by IK
    on the lower body with those feet held; a frame is kept only when it and its pieces still
    pass.  Returns the frames and how many were changed."""
    from humo.motion.balance import com_margin

    m = ctx.model
    feet = [f for f in support if f in m.frames]
    on = np.stack([sole_heights(m, Q, f) <= floor + contact for f in feet], axis=1)  # (n, feet)
    # Balanced on the feet down in this frame *and* its neighbours: the pieces between frames
    # are checked too, and on a piece where a foot lifts only the other one carries.
    strict = on.copy()
    strict[1:] &= on[:-1]
    strict[:-1] &= on[1:]
    keep_one = ~strict.any(axis=1)  # no foot down throughout: keep the frame's own contacts
    strict[keep_one] = on[keep_one]
    on = strict
    out = Q.copy()
    movable = np.zeros(DOF, bool)
    movable[np.asarray(m.components["A1"])] = True
    changed = np.zeros(len(Q), bool)
    for key in {tuple(r) for r in on}:
        names = tuple(f for f, v in zip(feet, key) if v)
        if not names:
            continue
        idx = np.flatnonzero((on == np.array(key)).all(axis=1))
        idx = idx[(idx > 0) & (idx < len(Q) - 1)]
        if not len(idx):
            continue
        short = idx[com_margin(m, Q[idx], names) < margin]
        if not len(short):
            continue
        # every foot held where it is (a swing foot moved would change which feet are down)
        r = ik.solve(m, Q[short], hold=tuple(feet), support=names, margin=margin + 0.002, movable=movable,
                     iterations=30)
        out[short] = r.q
        changed[short] = True
    if not changed.any():
        return Q, 0
    bad = failing_frames(ctx, out)
    revert = changed & (bad | np.concatenate([[False], bad[:-1]]))
    out[revert] = Q[revert]
    return out, int((changed & ~revert).sum())


def _pin(m, Q: np.ndarray, pins: dict, movable_dofs: np.ndarray, only: np.ndarray | None = None,
         margin: float | None = None) -> np.ndarray:
    """Frames with every stance foot at its pin, by IK on ``movable_dofs`` (the ends of the
    walk are not moved); frames grouped by which feet stand.  With ``margin`` [m] the CoM is
    also brought that far inside the polygon of the frame's stance feet (a quasi-static walk:
    the check holds every frame to static balance)."""
    movable = np.zeros(DOF, bool)
    movable[movable_dofs] = True
    n = len(Q)
    keep = set(range(1, n - 1)) if only is None else set(int(i) for i in only) & set(range(1, n - 1))
    groups: dict = {}
    for i, ps in pins.items():
        if i in keep:
            groups.setdefault(tuple(p[0] for p in ps), []).append(i)
    Q = Q.copy()
    for names, idx in groups.items():
        idx = np.array(idx)
        targets = [ik.FrameTarget(f, np.stack([pins[i][k][1] for i in idx]), np.stack([pins[i][k][2] for i in idx]))
                   for k, f in enumerate(names)]
        Q[idx] = ik.solve(m, Q[idx], targets=targets, movable=movable, iterations=40, target_tol=2e-3,
                          support=names if margin is not None else None, margin=margin).q
    return Q


def _frames_path(Q: np.ndarray, weights: np.ndarray) -> Path:
    """A path through every frame Q (n, 38), repeated frames kept (the parameter is then flat
    there), so that frame i sits at parameter s[i]: certify refines and resets by it."""
    seg = np.abs(np.diff(Q, axis=0)) @ weights
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    L = float(cum[-1])
    return Path(Q, cum / L if L > 0 else np.linspace(0.0, 1.0, len(Q)), L)


def _ramp(t: np.ndarray, width: float) -> np.ndarray:
    """(n,) 0 at both ends of t, 1 inside, smooth (cosine) over ``width`` seconds."""
    d = np.minimum(t - t[0], t[-1] - t)
    x = np.clip(d / max(width, 1e-9), 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * x)


def _dilate(bad: np.ndarray, t: np.ndarray, width: float) -> np.ndarray:
    """(n,) weight 1 within ``width`` / 2 seconds of a failing frame, falling smoothly to 0
    over the next ``width`` seconds (a partial blend right next to a collision would often
    collide itself)."""
    tb = t[bad]
    d = np.abs(t[:, None] - tb[None, :]).min(axis=1)
    x = np.clip(1.0 - (d - 0.5 * width) / max(width, 1e-9), 0.0, 1.0)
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


def _what(ctx, q, support) -> str:
    hits = ctx.checker.explain(q, support=tuple(support)) if hasattr(ctx.checker, "explain") else []
    return (": " + "; ".join(f"{a} meets {b}" for a, b, _ in hits[:3])) if hits else ""
