"""The planning spaces of the decomposition planner.

- :class:`LowerBodySpace` (step 1): the 18 DOFs of A1 (root + legs).  A state is projected onto
  the constraint set "contact feet fixed, CoM inside the support polygon" by the IK of
  :mod:`humo.motion.ik`; the components not planned yet follow the documented rule: linear
  interpolation between their start and goal values by the A1 progress ratio
  ``lambda = d(start, x) / (d(start, x) + d(x, goal))``.
- :class:`ConstrainedSpace` (step k): the path parameter s along M_(k-1) plus A_k's joints
  (constrained sampling: only A_k samples freely; every DOF planned before comes from
  M_(k-1)(s), and the unplanned ones keep the values M_(k-1) carries).

Both check a straight move at the collision resolution: points every ``resolution`` metres
of body travel (:mod:`humo.motion.metric`), projected, then tested for collision (sub-model
capsules only: the components planned so far), joint limits, feet and static balance.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from humo.model import kinematics as kin
from humo.model.skeleton import DOF, HumanModel
from humo.motion import ik
from humo.motion.balance import hull_margin, support_hull
from humo.motion.metric import body_reach
from humo.motion.ik import com_xy
from humo.motion.path import Path


@dataclass
class Counters:
    """A tally the checks add to: the one mutable member of a :class:`StepContext`, shared by
    every copy made with ``dataclasses.replace`` (a phase's statistics)."""

    checked: int = 0       # configurations collision-checked
    projected: int = 0     # configurations sent through the balance/feet IK


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class StepContext:
    """What every space of one planning phase shares; frozen: nothing changes after
    construction (the derived members - the support polygon and the contact points at the
    anchor - are computed once, here, unless given), apart from the ``counters`` tally."""

    model: HumanModel
    checker: Any                     # humo.collision.Checker
    support: tuple[str, ...]         # contact groups on the ground (held fixed)
    anchor: np.ndarray               # (38,) a configuration with the contact placements to hold
    margin: float                    # required static CoM margin [m]
    resolution: float                # body-point travel between checked points [m]
    weights: np.ndarray              # (38,) travel weights
    balance: bool = True             # False in the walking phase (the gait comes from mocap)
    counters: Counters = field(default_factory=Counters)
    # Replanning's biased sampling (paper "Replanning"): with probability ``p_follow`` a sample
    # lies on the guide, a callable u (n,) in [0, 1] -> (n, 38) configurations along HMT-I
    # from the step's start (u = 0) to its goal (u = 1), jittered by ``guide_noise`` [rad].
    guide: Any = None
    p_follow: float = 0.0
    guide_noise: float = 0.02
    hull: Any = None                 # the support polygon at the anchor (Hull; None: computed)
    anchor_points: Any = None        # (P, 3) the anchor's support contact points (None: computed)
    contact_bodies: Any = None       # (P,) body of each support contact point (computed)
    contact_local: Any = None        # (P, 3) its position in the body frame [m] (computed)

    def __post_init__(self):
        # The dataclass idiom for derived members of a frozen class: set once, while it is
        # being built; read-only arrays, so no caller can change them later either.
        derived = {"support": tuple(self.support), "anchor": _frozen(self.anchor), "weights": _frozen(self.weights)}
        if self.support:
            m = self.model
            if self.hull is None:
                derived["hull"] = support_hull(m, derived["anchor"], self.support)
            if self.anchor_points is None:
                derived["anchor_points"] = _frozen(
                    _support_points(m, kin.pose_soa(m, derived["anchor"][None]), self.support)[:, :, 0])
            if self.contact_bodies is None or self.contact_local is None:
                b = np.concatenate([np.full(len(m.contacts[s][1]), m.contacts[s][0]) for s in self.support])
                b.setflags(write=False)
                derived["contact_bodies"] = b
                derived["contact_local"] = _frozen(np.concatenate([m.contacts[s][1] for s in self.support]))
        for k, v in derived.items():
            object.__setattr__(self, k, v)

    @property
    def contact_body_points(self):
        """(bodies (P,), local points (P, 3)) of the support contacts."""
        return self.contact_bodies, self.contact_local

    def capsule_mask(self, dofs: np.ndarray) -> np.ndarray:
        """Capsules of the components that own the given DOFs (the sub-model), held objects
        included (they ride on a hand body)."""
        m = self.model
        names = list(m.components)
        comps = {names[i] for i in np.unique(m.component_of_dof()[np.asarray(dofs)])}
        bodies = sorted({b for c in comps for b in m.component_bodies[c]})
        return np.isin(m.capsule_body, bodies)


def check_configurations(ctx: StepContext, Q: np.ndarray, mask: np.ndarray | None,
                         new: np.ndarray | None = None, pose: kin.Pose | None = None) -> np.ndarray:
    """(n,) bool for full configurations (n, 38): joint limits, contact feet held at the
    anchor (2 mm), static balance, and no collision of the capsules in ``mask`` (all when
    None), inflated by resolution / 2, with the scene, the floor (support bodies excepted) or
    each other.  ``new`` (C,) bool: only these capsules of the sub-model are tested against the
    scene and the floor, and only pairs with one of them for self-collision (the rest of the
    sub-model rides on a path M_(k-1) that was certified already).  ``pose``: Q's pose, when
    the caller has it already."""
    ok = ctx.model.within_limits(Q)
    if ctx.balance and ctx.support:
        pose = kin.pose_soa(ctx.model, Q) if pose is None else pose  # one pose for CoM and feet
        ok &= hull_margin(ctx.hull, com_xy(ctx.model, pose)) >= ctx.margin - 1e-6
        b, p = ctx.contact_body_points
        feet = kin.points_soa(pose, b, p)  # (P, 3, n)
        ok &= np.linalg.norm(feet - ctx.anchor_points[:, :, None], axis=1).max(0) <= 2e-3
    idx = np.flatnonzero(ok)
    if len(idx):
        ctx.counters.checked += len(idx)
        # Capsules inflated by half the resolution: points at most ``resolution`` apart along a
        # move then certify the whole move (every body point stays within resolution / 2 of a
        # checked one), the same rule as the checker's own edge test.
        # Self-collision within the sub-model only: a component that follows its rule is not
        # an obstacle to the one being planned (it is planned later, around it).
        capsules, pairs = (mask, "both") if new is None else (new, mask)
        hit = ctx.checker.in_collision(Q[idx], support=ctx.support, capsules=capsules,
                                       margin=0.5 * ctx.resolution, pairs=pairs)
        ok[idx[np.asarray(hit, bool)]] = False
    return ok


def failing_frames(ctx: StepContext, Q: np.ndarray) -> np.ndarray:
    """(n,) bool: frame i fails, or the piece from frame i to i + 1 does (checked every
    ``ctx.resolution`` of body travel)."""
    bad = ~check_configurations(ctx, Q, None)
    d = np.abs(np.diff(Q, axis=0)) @ ctx.weights
    k = np.maximum(np.ceil(d / ctx.resolution).astype(int), 1)
    seg = np.repeat(np.arange(len(Q) - 1), k - 1)
    if len(seg):
        f = np.concatenate([np.arange(1, n) / n for n in k])
        P = Q[seg] + f[:, None] * (Q[seg + 1] - Q[seg])
        pbad = ~check_configurations(ctx, P, None)
        bad[seg[pbad]] = True
    return bad


def _lines(space, XA: np.ndarray, XB: np.ndarray, max_len, res: float):
    """For k moves XA (k, d) -> XB (k, d): the points (m_i, d) from xa towards xb, at most
    ``max_len`` (a number or (k,)) long in the space's metric, spaced so that no checked body
    point travels more than ``res`` between two of them (the space's ``travel`` bound, one
    batched call); and whether the last point is xb."""
    d = np.abs(XB - XA) @ space.weights
    L = np.minimum(d, max_len)
    frac = np.where(d > 1e-12, L / np.maximum(d, 1e-12), 1.0)
    ends = XA + frac[:, None] * (XB - XA)
    n = np.maximum(np.ceil(space.travel(XA, ends) / res).astype(int), 1)
    out = []
    for xa, xb, di, Li, ni, fi in zip(XA, XB, d, L, n, frac):
        if di <= 1e-12:
            out.append((xb[None].copy(), True))
            continue
        f = (np.arange(1, ni + 1) / ni) * fi
        out.append((xa + f[:, None] * (xb - xa), bool(Li >= di)))
    return out


def _interp_rows(x: np.ndarray, xp: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Linear interpolation of every column of F (n, B) at x (m,) -> (m, B)."""
    if len(xp) == 1:
        return np.repeat(F[:1], len(x), axis=0)
    i = np.clip(np.searchsorted(xp, x, side="right") - 1, 0, len(xp) - 2)
    dx = xp[i + 1] - xp[i]
    f = np.where(dx > 0, (x - xp[i]) / np.where(dx > 0, dx, 1.0), 0.0)[:, None]
    return F[i] + f * (F[i + 1] - F[i])


def _prefix(valid: np.ndarray) -> int:
    bad = np.flatnonzero(~valid)
    return int(bad[0]) if len(bad) else len(valid)


class _Base:
    ctx: StepContext
    dim: int
    weights: np.ndarray
    dofs: np.ndarray        # DOFs this space moves
    mask: np.ndarray        # capsules checked

    def full(self, X: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _reach(self) -> np.ndarray:
        """(38, b) body reach restricted to the bodies this space checks."""
        if "_reach_cache" not in self.__dict__:
            bodies = np.unique(self.ctx.model.capsule_body[self.mask])
            self._reach_cache = body_reach(self.ctx.model)[:, bodies]
        return self._reach_cache

    def travel(self, XA: np.ndarray, XB: np.ndarray) -> np.ndarray:
        """(n,) bound [m] on how far a checked body point moves on the straight moves
        XA -> XB (n, d): the largest over the checked bodies of sum_j R[j, b] |dq_j|."""
        dQ = np.abs(self.full(XB) - self.full(XA))
        return (dQ @ self._reach()).max(axis=1)

    def project(self, X: np.ndarray) -> np.ndarray:
        """Projected states (n, d); the default moves the space's own DOFs only."""
        return X

    new_mask = None  # capsules tested against the scene (None: all of ``mask``)

    def validate(self, Q: np.ndarray, pose: kin.Pose | None = None) -> np.ndarray:
        return check_configurations(self.ctx, Q, self.mask, self.new_mask, pose)

    def project_and_validate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Projected states (n, d) and whether each is valid (n,)."""
        X = self.project(X)
        return X, self.validate(self.full(X))

    # Points per line in the first batch of a line check, and the growth of the batches after
    # it.  A checker call costs about 3 ms plus 20 us a configuration (More Bending), so an
    # extension (at most ``step`` long, 13 points at 2 cm) goes in one batch; a connection
    # (unbounded) starts with 4 points and grows 4x: most stop at their first point (the other
    # tree's nearest node sits where one of its extensions was blocked), and a free one takes
    # O(log n) calls.
    chunk = 16
    chunk_unbounded = 4
    growth = 4

    def check_line(self, xa: np.ndarray, xb: np.ndarray, max_len: float):
        return self.check_lines(xa[None], xb[None], max_len)[0]

    def check_lines(self, XA: np.ndarray, XB: np.ndarray, max_len) -> list[tuple[np.ndarray, bool]]:
        """Batched :meth:`check_line` of k moves XA (k, d) -> XB (k, d), ``max_len`` a number or
        one per move (k,): every round projects and checks the next chunk of every live line
        in one call; chunks grow by ``growth``, so a blocked line stops costing at its first
        invalid chunk and a long free one takes O(log n) rounds."""
        limit = np.broadcast_to(np.asarray(max_len, float), (len(XA),))
        lines = _lines(self, XA, XB, limit, self.ctx.resolution)
        out = [[] for _ in lines]
        done = [len(p) == 0 for p, _ in lines]
        blocked = [False] * len(lines)
        pos = [0] * len(lines)
        prev = [xa for xa in XA]
        size = np.where(np.isfinite(limit), self.chunk, self.chunk_unbounded).astype(int)
        while not all(done):
            live = [i for i in range(len(lines)) if not done[i]]
            parts = [lines[i][0][pos[i]:pos[i] + size[i]] for i in live]
            X, ok = self.project_and_validate(np.concatenate(parts))
            # Continuity: a projected point may not jump away from its predecessor (one batched
            # travel bound for every live line).
            starts = np.cumsum([0] + [len(p) for p in parts])[:-1]
            before = np.concatenate([X[:1], X[:-1]])
            before[starts] = np.stack([prev[i] for i in live])
            ok = ok & (self.travel(before, X) <= 2.5 * self.ctx.resolution)
            a = 0
            for i, part in zip(live, parts):
                Xi, oki = X[a:a + len(part)], ok[a:a + len(part)]
                a += len(part)
                k = _prefix(oki)
                out[i].append(Xi[:k])
                if k < len(Xi):
                    done[i], blocked[i] = True, True
                    continue
                prev[i] = Xi[-1]
                pos[i] += len(part)
                done[i] = pos[i] >= len(lines[i][0])
            size = size * self.growth
        empty = XA[:0]
        return [(np.concatenate(o) if o else empty, bool(r and not blk))
                for o, (_, r), blk in zip(out, lines, blocked)]

    def states_valid(self, X: np.ndarray) -> np.ndarray:
        return self.validate(self.full(X))


class LowerBodySpace(_Base):
    """Step 1: A1's 18 DOFs (or a group containing A1), feet held by IK, the rest
    interpolated by progress.  Components in ``drag`` (their DOFs) are checked too."""

    def __init__(self, ctx: StepContext, q_start: np.ndarray, q_goal: np.ndarray,
                 dofs: np.ndarray, root_box: tuple[np.ndarray, np.ndarray], drag=()):
        self.ctx = ctx
        self.q_start, self.q_goal = np.asarray(q_start, float), np.asarray(q_goal, float)
        self.dofs = np.asarray(dofs)
        self.dim = len(self.dofs)
        self.weights = ctx.weights[self.dofs]
        # drag: DOFs of components that follow the rule and are collision-checked too
        self.mask = ctx.capsule_mask(np.concatenate([self.dofs, np.asarray(drag, int)]))
        self.root_box = root_box
        self.movable = np.zeros(DOF, bool)
        self.movable[self.dofs] = True
        lo, hi = ctx.model.lower[self.dofs].copy(), ctx.model.upper[self.dofs].copy()
        root = self.dofs < 6
        lo[root] = np.maximum(lo[root], np.asarray(root_box[0])[self.dofs[root]])
        hi[root] = np.minimum(hi[root], np.asarray(root_box[1])[self.dofs[root]])
        self.bounds = (lo, hi)   # (d,), (d,) box of the state

    def progress(self, X: np.ndarray) -> np.ndarray:
        a = np.abs(X - self.q_start[self.dofs]) @ self.weights
        b = np.abs(X - self.q_goal[self.dofs]) @ self.weights
        return np.where(a + b > 0, a / np.maximum(a + b, 1e-12), 0.0)

    def full(self, X: np.ndarray) -> np.ndarray:
        lam = self.progress(X)[:, None]
        Q = (1 - lam) * self.q_start + lam * self.q_goal
        Q[:, self.dofs] = X
        return Q

    def project(self, X: np.ndarray, iterations: int = 25, max_step: float = 0.2) -> np.ndarray:
        """States X (n, d) put on the constraints: feet at the anchor and, with balance, the CoM
        margin (IK on the space's DOFs; ``max_step`` its trust region [rad | m])."""
        c = self.ctx
        if not c.balance and not c.support:
            return X
        Q = self.full(X)
        c.counters.projected += len(Q)
        r = ik.solve(c.model, Q, hold=c.support if c.balance else (), anchors=np.broadcast_to(c.anchor, Q.shape),
                     support=c.support, margin=c.margin if c.balance else None, movable=self.movable,
                     iterations=iterations, max_step=max_step)
        return r.q[:, self.dofs]

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        lo, hi = self.root_box
        X = np.empty((n, self.dim))
        u = rng.random((n, 1))
        base = (1 - u) * self.q_start[self.dofs] + u * self.q_goal[self.dofs]
        # The root samples its whole box; the legs stay near the start-goal blend, where the
        # feet can still be reached (the IK then holds them exactly).
        X[:] = base + rng.normal(0.0, 0.35, size=base.shape)
        X[:, :6] = rng.uniform(lo, hi, size=(n, 6))
        m = self.ctx.model
        X = _follow(self.ctx, rng, X, u[:, 0], self.dofs)
        X = np.clip(X, m.lower[self.dofs], m.upper[self.dofs])
        # A random root pose is far from where the feet allow: with the line points' trust
        # region (0.2) the IK needs 25-40 iterations, with 0.8 it needs 15 and more samples end
        # valid (Walk & Bend: 29 % of them against 23 %, in 55 % of the time).  A sample is a
        # target; how far the IK jumps to reach it does not matter.
        X = self.project(X, iterations=15, max_step=0.8)
        return X[self.states_valid(X)]


class ConstrainedSpace(_Base):
    """Step k: (s along M_(k-1), A_k's joints)."""

    end_share = 0.2  # share of samples at s = 0 and, as much, at s = 1

    def __init__(self, ctx: StepContext, prev: Path, dofs: np.ndarray, planned: np.ndarray,
                 q_start: np.ndarray, q_goal: np.ndarray, drag=(), certified: bool = False):
        self.ctx = ctx
        self.prev = prev
        self.dofs = np.asarray(dofs)
        self.dim = 1 + len(self.dofs)
        self.weights = np.concatenate([[max(prev.length, 1e-6)], ctx.weights[self.dofs]])
        self.mask = ctx.capsule_mask(np.concatenate([planned, self.dofs, np.asarray(drag, int)]))
        # M_(k-1) is dense (every checked point of its step) and certified for the planned
        # components' capsules, so only this step's own and dragged capsules meet the scene.
        # Their travel bound still counts every capsule of the sub-model (pairs move together).
        self.new_mask = ctx.capsule_mask(np.concatenate([self.dofs, np.asarray(drag, int)])) if certified else None
        self.theta_start = np.asarray(q_start, float)[self.dofs]
        self.theta_goal = np.asarray(q_goal, float)[self.dofs]
        self.movable = np.zeros(DOF, bool)
        self.movable[self.dofs] = True
        m = ctx.model
        self.bounds = (np.concatenate([[0.0], m.lower[self.dofs]]), np.concatenate([[1.0], m.upper[self.dofs]]))
        # travel of every checked body along M_(k-1), cumulative at its nodes
        R = self._reach()
        others = np.setdiff1d(np.arange(DOF), self.dofs)
        seg = np.abs(np.diff(prev.q[:, others], axis=0)) @ R[others]
        self._cum = np.concatenate([np.zeros((1, R.shape[1])), np.cumsum(seg, axis=0)])

    def travel(self, XA: np.ndarray, XB: np.ndarray) -> np.ndarray:
        """Along-M travel between the two s plus A_k's own joint travel, per checked body."""
        sa, sb = XA[:, 0], XB[:, 0]
        along = np.abs(_interp_rows(sb, self.prev.s, self._cum) - _interp_rows(sa, self.prev.s, self._cum))
        own = np.abs(XB[:, 1:] - XA[:, 1:]) @ self._reach()[self.dofs]
        return (along + own).max(axis=1)

    def full(self, X: np.ndarray) -> np.ndarray:
        Q = self.prev.at(X[:, 0])
        Q[:, self.dofs] = X[:, 1:]
        return Q

    def project(self, X: np.ndarray) -> np.ndarray:
        return self._project(X)[0]

    def _project(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, kin.Pose | None]:
        """Projected states, their configurations and (with balance) their pose: A_k's joints
        moved by IK where the CoM margin is short."""
        c = self.ctx
        Q = self.full(X)
        if not c.balance:
            return X, Q, None
        pose = kin.pose_soa(c.model, Q)
        bad = np.flatnonzero(hull_margin(c.hull, com_xy(c.model, pose)) < c.margin)
        if not len(bad):
            return X, Q, pose
        c.counters.projected += len(bad)
        r = ik.solve(c.model, Q[bad], hold=(), anchors=np.broadcast_to(c.anchor, Q[bad].shape),
                     support=c.support, margin=c.margin, movable=self.movable, iterations=15)
        X = X.copy()
        X[bad, 1:] = r.q[:, self.dofs]
        Q[bad] = self.full(X[bad])
        fixed = kin.pose_soa(c.model, Q[bad])
        pose.R[..., bad], pose.p[..., bad] = fixed.R, fixed.p
        return X, Q, pose

    def project_and_validate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # One forward kinematics for the balance test of both (the checker does its own).
        X, Q, pose = self._project(X)
        return X, self.validate(Q, pose)

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        m = self.ctx.model
        s = rng.random(n)
        # A share of the samples sit at the ends of M_(k-1): there the earlier components hold
        # still while this one moves (bend down first, then reach under the seat), which is
        # often the only way into a pocket that opens at the end of M_(k-1).
        u = rng.random(n)
        s = np.where(u < self.end_share, 0.0, np.where(u < 2 * self.end_share, 1.0, s))
        lo, hi = m.lower[self.dofs], m.upper[self.dofs]
        uniform = rng.uniform(lo, hi, size=(n, len(self.dofs)))
        near = (1 - s[:, None]) * self.theta_start + s[:, None] * self.theta_goal
        near = near + rng.normal(0.0, 0.4, size=near.shape)
        pick = rng.random(n) < 0.5
        theta = np.clip(_follow(self.ctx, rng, np.where(pick[:, None], uniform, near), s, self.dofs), lo, hi)
        # Not projected: a sample is only a target that extensions move towards (their points
        # are projected), and A_k alone can seldom restore a short CoM margin - the IK on the
        # few short samples of a batch cost as much as the rest of the search (More Bending).
        # The balance check below drops them.
        X = np.concatenate([s[:, None], theta], axis=1)
        return X[self.states_valid(X)]

    def endpoints(self) -> tuple[np.ndarray, np.ndarray]:
        return (np.concatenate([[0.0], self.theta_start]), np.concatenate([[1.0], self.theta_goal]))


def _follow(ctx: StepContext, rng: np.random.Generator, X: np.ndarray, u: np.ndarray, dofs: np.ndarray) -> np.ndarray:
    """Samples X (n, d) of ``dofs`` with a ``ctx.p_follow`` share replaced by the guide's
    values at progress u (n,): the replanner's bias onto HMT-I's one-dimensional path."""
    if ctx.guide is None or ctx.p_follow <= 0:
        return X
    on = rng.random(len(X)) < ctx.p_follow
    if not on.any():
        return X
    X = X.copy()
    G = ctx.guide(u[on])[:, dofs]
    X[on] = G + rng.normal(0.0, ctx.guide_noise, size=G.shape)
    return X


def _support_points(model: HumanModel, pose, support) -> np.ndarray:
    """(P, 3, n) world support contact points of a pose."""
    b = np.concatenate([np.full(len(model.contacts[s][1]), model.contacts[s][0]) for s in support])
    p = np.concatenate([model.contacts[s][1] for s in support])
    return kin.points_soa(pose, b, p)




class WalkSpace(LowerBodySpace):
    """Step 1 of a walking phase: the root's x, y and yaw.  The rest of A1 (height, pitch,
    roll, legs) blends from the phase's start to its end by progress, and the lower body is
    checked in a walkable envelope: at every gait pose of ``gait`` (G, 38) offsets added to the
    legs, so that a mocap gait of similar stride fits where the plan passed.  The stride
    shrinks to nothing within ``ramp`` metres of the walk's start and end (starting and
    stopping steps are short).  Balance is not checked here: the gait, and with it the
    dynamic balance of walking, comes from mocap."""

    ramp = 0.6  # [m] about one stride

    def __init__(self, ctx: StepContext, q_start: np.ndarray, q_end: np.ndarray, gait: np.ndarray,
                 box: tuple[np.ndarray, np.ndarray], checked: np.ndarray = ()):
        dofs = np.array([0, 1, 3])
        super().__init__(ctx, q_start, q_end, dofs, root_box=box)
        # checked: DOFs of the components collision-checked here (A1 and any dragged or merged)
        self.mask = ctx.capsule_mask(np.concatenate([ctx.model.components["A1"], np.asarray(checked, int)]))
        self.gait = np.asarray(gait, float)
        self.blend_dofs = np.setdiff1d(ctx.model.components["A1"], dofs)

    def project(self, X: np.ndarray) -> np.ndarray:
        return X

    def validate(self, Q: np.ndarray) -> np.ndarray:
        d0 = np.linalg.norm(Q[:, :2] - self.q_start[:2], axis=-1)
        d1 = np.linalg.norm(Q[:, :2] - self.q_goal[:2], axis=-1)
        stride = np.clip(np.minimum(d0, d1) / self.ramp, 0.0, 1.0)[:, None]
        # every gait pose of every configuration in one batched check
        G = self.ctx.model.clip((Q[None] + stride[None] * self.gait[:, None]).reshape(-1, Q.shape[1]))
        return check_configurations(self.ctx, G, self.mask).reshape(len(self.gait), len(Q)).all(axis=0)

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        lo, hi = self.root_box
        X = rng.uniform(lo[[0, 1, 3]], hi[[0, 1, 3]], size=(n, 3))
        return X[self.states_valid(X)]


def gait_envelope(model: HumanModel) -> np.ndarray:
    """(3, 38) leg offsets of a walking stride: neutral, left leg forward, right leg forward
    (hip flexion 25 deg, the trailing hip extended 15 deg, knees bent 20 and 5 deg)."""
    g = np.zeros((3, DOF))
    for row, (lead, trail) in ((1, ("l", "r")), (2, ("r", "l"))):
        g[row, model.dof_index(f"{lead}femur_rx")] = -np.radians(25)
        g[row, model.dof_index(f"{trail}femur_rx")] = np.radians(15)
        g[row, model.dof_index(f"{lead}tibia_rx")] = np.radians(20)
        g[row, model.dof_index(f"{trail}tibia_rx")] = np.radians(5)
    return g


def contact_error(model: HumanModel, Q: np.ndarray, support, anchor: np.ndarray) -> np.ndarray:
    """(n,) largest displacement [m] of any support contact point of Q (n, 38) from its
    place in ``anchor`` (38,)."""
    Q = np.atleast_2d(Q)
    if not support:
        return np.zeros(len(Q))
    cur = _support_points(model, kin.pose_soa(model, Q), support)        # (P, 3, n)
    ref = _support_points(model, kin.pose_soa(model, np.asarray(anchor)[None]), support)
    return np.linalg.norm(cur - ref, axis=1).max(0)
