"""The goal configuration a scene asks for: the one ``humo scene check`` reports and
``humo plan`` uses.

A goal given by ``targets`` is solved by IK (:func:`humo.motion.ik.solve`: the goal's
contact feet held, balance kept) from the scene's goal posture; when that answer fails, or
lies within ``clearance`` of a collision (the planner's margin: its searches can never
reach such a goal), the IK restarts from ``restarts - 1`` seeds whose joints are perturbed
(an explicit ``numpy.random.Generator``), and of the balanced, collision-free answers the
one nearest the goal posture (sum of joint differences) is kept.  A goal that no restart gives fails at once, naming what
is too close.  ``checker`` is any object with ``in_collision``, ``clearance`` and
``explain`` (a :class:`humo.collision.Checker` of the scene's held model).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from humo.model.postures import COM_MARGIN
from humo.motion import ik

RESTARTS = 16
#: [rad] standard deviation of the perturbation of a restart seed's joints (root kept)
SPREAD = 0.35
ITERATIONS = 80


@dataclass(frozen=True, eq=False)
class Goal:
    """q (38,) the goal; ok: balanced, within tolerance of every target and clear of collision
    by the margin; restart: the seed that gave it (0: the scene's goal posture, -1: no
    target); target_error, com_margin [m]; contacts: (capsule, other, depth [m]) of q at the
    margin when it is not clear; message: why not ok ("" when ok)."""

    q: np.ndarray
    ok: bool
    restart: int
    target_error: float
    com_margin: float
    contacts: tuple = ()
    message: str = ""


def solve(scene, model, checker, *, com_margin: float = COM_MARGIN, clearance: float = 0.01,
          restarts: int = RESTARTS, seed: int = 0) -> Goal:
    """The goal of ``scene`` for ``model`` (its held model).  ``com_margin`` [m]: static
    balance asked of the IK; ``clearance`` [m]: the collision margin the goal must keep
    (the planner's resolution / 2); ``seed``: of the restarts' generator."""
    support = tuple(scene.goal_support)
    q0 = np.asarray(scene.goal, float)
    if not scene.goal_targets:
        hits = _contacts(checker, q0, support, clearance)
        msg = "" if not hits else f"the goal configuration is within {_mm(clearance)} of a collision: {_what(hits)}"
        return Goal(q0, not hits, -1, 0.0, float("nan"), hits, msg)
    targets = [ik.FrameTarget(t.frame, t.position, t.orientation) for t in scene.goal_targets]

    def run(Q, anchors=None):
        return ik.solve(model, Q, hold=support, anchors=anchors, support=support, margin=com_margin,
                        targets=targets, iterations=ITERATIONS)

    # The scene's posture first, alone: the answer humo has always given when it is good.
    r = run(q0[None])
    if r.ok[0] and not checker.in_collision(r.q[:1], support=support, margin=clearance)[0]:
        return Goal(r.q[0], True, 0, float(r.target_error[0]), float(r.com_margin[0]))
    rng = np.random.default_rng(seed)
    Q = np.repeat(q0[None], max(restarts - 1, 0), axis=0)
    Q[:, 6:] += rng.normal(0.0, SPREAD, (len(Q), Q.shape[1] - 6))
    Q = np.clip(Q, model.lower, model.upper)
    r2 = run(Q, np.repeat(q0[None], len(Q), axis=0)) if len(Q) else None  # feet held where the posture has them
    if r2 is not None:
        free = ~np.asarray(checker.in_collision(r2.q, support=support, margin=clearance), bool)
        good = np.flatnonzero(r2.ok & free)
        if len(good):  # the one nearest the scene's posture: least twisted
            k = good[int(np.argmin(np.abs(r2.q[good, 6:] - q0[6:]).sum(1)))]
            return Goal(r2.q[k], True, int(k) + 1, float(r2.target_error[k]), float(r2.com_margin[k]))
    # None works: report the IK answer closest to working (balanced and on target first).
    qs = r.q if r2 is None else np.concatenate([r.q, r2.q])
    ok = r.ok if r2 is None else np.concatenate([r.ok, r2.ok])
    err = r.target_error if r2 is None else np.concatenate([r.target_error, r2.target_error])
    cm = r.com_margin if r2 is None else np.concatenate([r.com_margin, r2.com_margin])
    k = int(np.flatnonzero(ok)[0]) if ok.any() else int(np.argmin(err))
    n = 1 + (0 if r2 is None else len(r2.q))
    if not ok.any():
        return Goal(qs[k], False, k, float(err[k]), float(cm[k]), (),
                    f"goal targets cannot be reached with the feet fixed and balance kept (target error "
                    f"{1000 * err[k]:.0f} mm, CoM margin {1000 * cm[k]:.0f} mm; best of {n} IK starts)")
    hits = _contacts(checker, qs[k], support, clearance)
    return Goal(qs[k], False, k, float(err[k]), float(cm[k]), hits,
                f"no IK start (of {n}) reaches the goal targets clear of collision by {_mm(clearance)}: "
                f"the first that reaches them: {_what(hits) or 'contact at the margin'}")


def _contacts(checker, q, support, margin) -> tuple:
    if not checker.in_collision(q[None], support=support, margin=margin)[0]:
        return ()
    return tuple(checker.explain(q, support=support, margin=margin))


def _mm(x: float) -> str:
    return f"{1000 * x:.0f} mm"


def _what(hits) -> str:
    return "; ".join(f"{a} meets {b} ({1000 * d:.0f} mm deep)" for a, b, d in hits[:3])


def joints_yaml(model, q: np.ndarray, base: np.ndarray) -> dict:
    """{dof name: degrees} of the joints (not the root) where q (38,) differs from ``base``
    (38,) (the goal's posture), rounded to 0.01 deg: what ``goal: {joints: ...}`` takes."""
    out = {}
    for i in range(6, len(q)):
        d = float(np.degrees(q[i]))
        if abs(d - float(np.degrees(base[i]))) >= 0.005:
            out[model.dof_names[i]] = round(d, 2)
    return out
