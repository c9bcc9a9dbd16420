"""OMPL whole-body baseline: RRT-Connect on the 38-DOF problem with humo's own checks.

The decomposition planner (:mod:`humo.plan.planner`) plans the body component by component.
The baseline plans every DOF at once with OMPL's RRT-Connect and answers the same question
with the same checks:

- **State space.** A 38-D ``RealVectorStateSpace`` in *travel-scaled* coordinates
  ``y = w * q`` (``w`` = :func:`humo.plan.metric.travel_weights`), so that OMPL's Euclidean
  distance, its extension range and its geodesic step are metres of body travel, as in humo
  (humo's bound is the L1 sum ``w . |dq|``; OMPL's L2 norm of ``w * dq`` is smaller, so OMPL
  steps are at least as long as humo's for the same ``resolution``: in OMPL's favour).
  Bounds: the joint limits, and for the root the box of the humo planner
  (``decomposition._root_box``).
- **Feet held.** The contact feet must stay where they are at the anchor: an equality
  constraint (per foot 3 position + 3 rotation equations, 12 for two feet; a knee or toe
  group: 3), given to OMPL as a :class:`FeetConstraint` (an ``ompl.base.Constraint`` with the
  analytic Jacobian) inside a ``ProjectedStateSpace``: OMPL projects samples and every step
  of a motion onto the manifold (Newton with the Jacobian's pseudo-inverse).
- **Validity.** ``humo.plan.spaces.check_configurations`` on the full body: joint limits,
  feet within 2 mm of the anchor, static CoM margin in the support polygon, collision of
  every capsule with the scene, the floor and the body.  OMPL calls it once per state from
  C++ (a Python call per state); humo calls it on batches.
- **Phases.** Like humo: a task whose feet move (Walk & Bend) starts with a walking phase to
  the same stance humo computes (:func:`humo.plan.planner.stance`), planned in one space of
  the root's x, y, yaw and all upper-body DOFs (the rest of the lower body follows humo's
  progress blend, balance is left to the gait, the legs are checked in humo's gait
  envelope), then the feet-held phase in 38-D.  Both phases share one time limit.

Every result can be re-checked independently by :func:`verify_path` (humo's checks on the
path cut every ``resolution`` of body travel, the L1 bound).
"""
from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from humo.model import kinematics as kin
from humo.model.rotations import skew
from humo.model.skeleton import DOF, HumanModel
from humo.plan import ik
from humo.plan import planner as humo_planner
from humo.plan.decomposition import _root_box
from humo.plan.metric import travel_weights
from humo.plan.spaces import StepContext, WalkSpace, check_configurations, gait_envelope

log = logging.getLogger(__name__)

_SEEDED = []  # OMPL's seed generator can be set once per process


# ------------------------------------------------------------------------------------------
# The feet constraint
# ------------------------------------------------------------------------------------------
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


# ------------------------------------------------------------------------------------------
# Counters shared by the OMPL callbacks
# ------------------------------------------------------------------------------------------
@dataclass
class CallCounters:
    """What the OMPL search spent in Python (counts and seconds)."""

    valid_calls: int = 0        # StateValidityChecker.isValid calls
    valid_true: int = 0
    valid_seconds: float = 0.0
    function_calls: int = 0     # constraint evaluations (projection iterations, checks)
    jacobian_calls: int = 0
    projections: int = 0        # Constraint.project calls (samples, geodesic steps)
    projection_failures: int = 0
    # OMPL tests its termination condition between iterations only, and one iteration can
    # walk a long geodesic; past the deadline every projection and check fails at once, so
    # that the run stops within a step of the limit, like humo's.
    deadline: float = float("inf")
    constraint_seconds: float = 0.0

    def as_dict(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k != "deadline"}


class CountingChecker:
    """Wraps a collision checker to count the configurations it tests and the seconds it
    takes; every other attribute is the wrapped checker's.  Used for both planners so that
    their collision work is measured the same way."""

    def __init__(self, checker):
        self._checker = checker
        self.configurations = 0
        self.calls = 0
        self.seconds = 0.0

    def in_collision(self, Q, *args, **kwargs):
        t0 = time.perf_counter()
        out = self._checker.in_collision(Q, *args, **kwargs)
        self.seconds += time.perf_counter() - t0
        self.calls += 1
        self.configurations += int(np.prod(np.shape(Q)[:-1]))
        return out

    def __getattr__(self, name):
        return getattr(self._checker, name)


# ------------------------------------------------------------------------------------------
# OMPL glue
# ------------------------------------------------------------------------------------------
def _ompl():
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_ERROR)
    return ob, og, ou


def seed_ompl(seed: int) -> None:
    """Seed OMPL's generator of per-instance seeds.  OMPL ignores a seed of 0 and warns when
    seeding after the first generator exists, so the seed is ``seed + 1`` and this must be
    the first OMPL call of the process (the benchmark runs every job in a new process)."""
    _, _, ou = _ompl()
    if _SEEDED and _SEEDED[0] != seed:
        raise RuntimeError("OMPL was already seeded in this process; run each job in its own process")
    if not _SEEDED:
        ou.RNG.setSeed(int(seed) + 1)
        _SEEDED.append(seed)


def _make_constraint_class():
    ob, _, _ = _ompl()

    class FeetConstraint(ob.Constraint):
        """``ompl.base.Constraint`` in travel-scaled coordinates y = w q.

        ``project`` is OMPL's Newton iteration (y -= J^+ f until ||f|| <= tolerance, at most
        ``getMaxIterations()`` steps) made to respect the state-space bounds: DOFs that the
        step would push past a bound are held there (the step is recomputed without them) and
        a step is at most ``trust`` long.  OMPL's own sampler projects a uniform sample and
        *then* clips it into the bounds, which puts most whole-body samples (the Newton step
        swings joints past their limits) off the manifold again, and a geodesic towards such a
        sample fails after a full traversal: on 100 uniform samples of the stand-bend problem
        plain Newton + clipping ends on the manifold inside the bounds 19 times, this
        projection 80 times (17 iterations on average).  A strictly better baseline."""

        def __init__(self, residual: FeetResidual, scale: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                     counters: CallCounters, tolerance: float, trust: float = 0.5):
            super().__init__(DOF, residual.dim, tolerance)
            self.res, self.scale, self.lo, self.hi, self.counters = residual, scale, lo, hi, counters
            self.tol2 = tolerance**2
            self.trust = trust

        def function(self, y, out):
            t0 = time.perf_counter()
            out[:] = self.res.residual1(np.asarray(y) / self.scale)
            self.counters.function_calls += 1
            self.counters.constraint_seconds += time.perf_counter() - t0

        def jacobian(self, y, out):
            t0 = time.perf_counter()
            out[:, :] = self.res.jacobian1(np.asarray(y) / self.scale) / self.scale
            self.counters.jacobian_calls += 1
            self.counters.constraint_seconds += time.perf_counter() - t0

        def project(self, y):
            t0 = time.perf_counter()
            c = self.counters
            if t0 > c.deadline:
                return False
            x = np.clip(np.array(y, float), self.lo, self.hi)
            ok = False
            for it in range(self.getMaxIterations() + 1):
                f = self.res.residual1(x / self.scale)
                c.function_calls += 1
                if f @ f <= self.tol2:
                    ok = True
                    break
                if it == self.getMaxIterations():
                    break
                J = self.res.jacobian1(x / self.scale) / self.scale
                c.jacobian_calls += 1
                x = np.clip(x - _bounded_step(J, f, x, self.lo, self.hi, self.trust), self.lo, self.hi)
            y[:] = x
            c.projections += 1
            c.projection_failures += not ok
            c.constraint_seconds += time.perf_counter() - t0
            return ok

    return FeetConstraint


def _bounded_step(J: np.ndarray, f: np.ndarray, x: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                  trust: float) -> np.ndarray:
    """Minimum-norm Newton step (d,) for J (k, d) dx = f, without the DOFs it would push out
    of [lo, hi] (up to three rounds), at most ``trust`` long."""
    free = np.ones(len(x), bool)
    step = np.zeros(len(x))
    for _ in range(3):
        Jf = J[:, free]
        step = np.zeros(len(x))
        step[free] = Jf.T @ np.linalg.lstsq(Jf @ Jf.T, f, rcond=1e-12)[0]
        n = float(np.linalg.norm(step))
        if n > trust:
            step *= trust / n
        out = (x - step < lo) | (x - step > hi)
        if not out.any():
            break
        free &= ~out
    return step


def _make_validity_class():
    ob, _, _ = _ompl()

    class Validity(ob.StateValidityChecker):
        """humo's checks on one state: ``to_q(y (d,)) -> (38,)``, ``check(Q (1, 38)) -> (1,)``."""

        def __init__(self, si, space, dim, to_q, check, counters: CallCounters):
            super().__init__(si)
            self.space, self.dim, self.to_q, self.check, self.counters = space, dim, to_q, check, counters

        def isValid(self, state):
            t0 = time.perf_counter()
            if t0 > self.counters.deadline:
                return False
            y = np.array([self.space.getValueAddressAtIndex(state, i) for i in range(self.dim)])
            ok = bool(self.check(self.to_q(y)[None])[0])
            c = self.counters
            c.valid_calls += 1
            c.valid_true += ok
            c.valid_seconds += time.perf_counter() - t0
            return ok

    return Validity


def _bounds(ob, lo: np.ndarray, hi: np.ndarray):
    b = ob.RealVectorBounds(len(lo))
    for i, (a, z) in enumerate(zip(lo, hi)):
        b.setLow(i, float(a))
        b.setHigh(i, float(z))
    return b


@dataclass(frozen=True)
class OmplSettings:
    tolerance: float = 1e-3      # ||feet residual|| on the manifold [m | rad] (humo's IK: 1 mm)
    # RRT-Connect extension [m of body travel]; None: OMPL's default (0.2 x the space's
    # extent, ~2 m here).  0.5 was the best of {default, 1.0, 0.5, 0.35, 0.25} on the
    # development scenes (dev_open medians over 3 seeds: 15, 4.1, 2.1-2.9, 4.3, 3.9 s).
    range: float | None = 0.5
    lambda_: float = 2.0         # ProjectedStateSpace: geodesic length / distance allowed
    intermediate_states: bool = False


@dataclass
class PhaseOutcome:
    name: str
    dims: int
    solved: bool
    seconds: float
    path: np.ndarray | None      # (T, 38) configurations (interpolated along the geodesics)
    status: str = ""
    tree_states: int = 0


def _solve_phase(ss, planner, start, goal, seconds, space, to_q, dim, interpolate=True):
    ss.setStartAndGoalStates(start, goal)
    ss.setPlanner(planner)
    ss.setup()
    t0 = time.perf_counter()
    status = ss.solve(max(seconds, 1e-3))
    elapsed = time.perf_counter() - t0
    exact = bool(ss.haveExactSolutionPath())
    path = None
    if exact:
        p = ss.getSolutionPath()
        if interpolate:
            p.interpolate()
        ys = np.array([[space.getValueAddressAtIndex(p.getState(i), j) for j in range(dim)]
                       for i in range(p.getStateCount())])
        path = np.stack([to_q(y) for y in ys])
    return exact, elapsed, path, str(status)


def plan_feet_held(ctx: StepContext, q_start: np.ndarray, q_goal: np.ndarray, root_box, *, seconds: float,
                   settings: OmplSettings, counters: CallCounters) -> PhaseOutcome:
    """RRT-Connect in the 38-D projected state space (feet held at ``ctx.anchor``)."""
    ob, og, _ = _ompl()
    m = ctx.model
    w = ctx.weights
    lo, hi = m.lower.copy(), m.upper.copy()
    lo[:6], hi[:6] = root_box
    # The start and goal must lie in the bounds (the root box is built around them).
    lo, hi = np.minimum(lo, np.minimum(q_start, q_goal)), np.maximum(hi, np.maximum(q_start, q_goal))
    ambient = ob.RealVectorStateSpace(DOF)
    ambient.setBounds(_bounds(ob, lo * w, hi * w))
    FeetConstraint = _make_constraint_class()
    residual = FeetResidual(m, ctx.support, ctx.anchor)
    constraint = FeetConstraint(residual, w, lo * w, hi * w, counters, settings.tolerance)
    css = ob.ProjectedStateSpace(ambient, constraint)
    css.setDelta(ctx.resolution)
    css.setLambda(settings.lambda_)
    csi = ob.ConstrainedSpaceInformation(css)
    ss = og.SimpleSetup(csi)

    def to_q(y):
        return y / w

    Validity = _make_validity_class()
    checker = Validity(csi, css, DOF, to_q, lambda Q: check_configurations(ctx, Q, None), counters)
    ss.setStateValidityChecker(checker)
    start, goal = css.allocState(), css.allocState()
    start.copy((q_start * w).tolist())
    goal.copy((q_goal * w).tolist())
    planner = og.RRTConnect(csi, settings.intermediate_states)
    if settings.range:
        planner.setRange(settings.range)
    t0 = time.perf_counter()
    exact, elapsed, path, status = _solve_phase(ss, planner, start, goal, seconds, css, to_q, DOF)
    out = PhaseOutcome("act", DOF, exact, time.perf_counter() - t0, path, status)
    # Keep the Python-side objects alive until OMPL is done with them.
    _KEEP.extend([constraint, checker, css, csi, ss, planner, ambient])
    return out


def plan_walk(ctx: StepContext, q_start: np.ndarray, q_end: np.ndarray, walk: WalkSpace, *, seconds: float,
              settings: OmplSettings, counters: CallCounters) -> PhaseOutcome:
    """RRT-Connect over the root's x, y, yaw and every upper-body DOF at once (no feet
    constraint: the walking legs come from mocap; humo's gait-envelope checks)."""
    ob, og, _ = _ompl()
    m = ctx.model
    upper = np.concatenate([m.components[c] for c in m.components if c != "A1"])
    dofs = np.concatenate([[0, 1, 3], upper])
    w = ctx.weights[dofs]
    box_lo, box_hi = walk.root_box
    lo = np.concatenate([box_lo[[0, 1, 3]], m.lower[upper]])
    hi = np.concatenate([box_hi[[0, 1, 3]], m.upper[upper]])
    lo = np.minimum(lo, np.minimum(q_start[dofs], q_end[dofs]))
    hi = np.maximum(hi, np.maximum(q_start[dofs], q_end[dofs]))
    space = ob.RealVectorStateSpace(len(dofs))
    space.setBounds(_bounds(ob, lo * w, hi * w))
    si = ob.SpaceInformation(space)
    ss = og.SimpleSetup(si)

    def to_q(y):
        x = y / w
        q = walk.full(x[None, :3])[0]
        q[upper] = x[3:]
        return q

    def check(Q):
        return walk.validate(Q) & check_configurations(ctx, Q, None)

    Validity = _make_validity_class()
    checker = Validity(si, space, len(dofs), to_q, check, counters)
    ss.setStateValidityChecker(checker)
    space.setup()
    si.setStateValidityCheckingResolution(ctx.resolution / space.getMaximumExtent())
    start, goal = space.allocState(), space.allocState()
    for i, v in enumerate(q_start[dofs] * w):
        start[i] = float(v)
    for i, v in enumerate(q_end[dofs] * w):
        goal[i] = float(v)
    planner = og.RRTConnect(si, settings.intermediate_states)
    if settings.range:
        planner.setRange(settings.range)
    t0 = time.perf_counter()
    exact, elapsed, path, status = _solve_phase(ss, planner, start, goal, seconds, space, to_q, len(dofs))
    out = PhaseOutcome("walk", len(dofs), exact, time.perf_counter() - t0, path, status)
    _KEEP.extend([checker, space, si, ss, planner])
    return out


_KEEP: list = []


# ------------------------------------------------------------------------------------------
# The whole task, phase by phase like humo's planner
# ------------------------------------------------------------------------------------------
@dataclass
class WholeBodyResult:
    solved: bool
    seconds: float                      # wall time of the whole call (endpoints included)
    phases: list[PhaseOutcome] = field(default_factory=list)
    counters: CallCounters = field(default_factory=CallCounters)
    failure: str = ""
    contexts: list = field(default_factory=list)  # (phase name, StepContext) for verification

    @property
    def q(self) -> np.ndarray | None:
        if not self.solved:
            return None
        return np.concatenate([p.path if i == 0 else p.path[1:] for i, p in enumerate(self.phases)])


def plan_whole_body(scene, base_model: HumanModel, *, seed: int, time_limit: float, checker,
                    settings: OmplSettings | None = None,
                    config: humo_planner.PlannerConfig | None = None) -> WholeBodyResult:
    """Plan ``scene`` with OMPL RRT-Connect on the whole body.  Same start, goal (goal
    targets solved by humo's IK), support, CoM margin, resolution and root box as
    :func:`humo.plan.planner.plan`.  Never raises for "no path": ``solved`` says."""
    settings = settings or OmplSettings()
    cfg = config or humo_planner.PlannerConfig()
    seed_ompl(seed)
    t0 = time.perf_counter()
    deadline = t0 + time_limit
    model = scene.model(base_model)
    res = cfg.resolution or float(getattr(checker, "resolution", 0.02))
    weights = travel_weights(model)
    counters = CallCounters(deadline=deadline)
    out = WholeBodyResult(False, 0.0, counters=counters)
    q_start = np.asarray(scene.start, float)
    q_goal = np.asarray(scene.goal, float)
    try:
        if getattr(scene, "goal_targets", ()):
            q_goal = humo_planner.solve_goal(model, q_goal, scene.goal_targets, scene.goal_support, cfg.margin)
        humo_planner._check_endpoint(model, checker, "start", q_start, scene.start_support, cfg.margin)
        humo_planner._check_endpoint(model, checker, "goal", q_goal, scene.goal_support, cfg.margin)
        walking = (getattr(scene, "locomotion", None) == "walk"
                   or humo_planner._feet_moved(model, q_start, q_goal, scene, cfg))
        q_act = q_start
        if walking:
            q_act = humo_planner.stance(model, q_goal, q_start, scene.goal_support, cfg.margin)
            humo_planner._check_endpoint(model, checker, "walk-end stance", q_act, scene.goal_support, cfg.margin)
            ctx_w = StepContext(model, checker, tuple(scene.start_support), q_start, cfg.margin, res, weights,
                                balance=False)
            walk = WalkSpace(ctx_w, q_start, q_act, gait_envelope(model),
                             humo_planner._walk_box(scene, q_start, q_act))
            ph = plan_walk(ctx_w, q_start, q_act, walk, seconds=deadline - time.perf_counter(),
                           settings=settings, counters=counters)
            out.phases.append(ph)
            out.contexts.append(("walk", ctx_w, walk))
            if not ph.solved:
                out.failure = f"walk phase: {ph.status}"
                return out
    except Exception as e:  # PlanningFailed from the endpoint checks
        from humo.errors import PlanningFailed

        if not isinstance(e, PlanningFailed):
            raise
        out.failure = str(e)
        return out
    finally:
        out.seconds = time.perf_counter() - t0
    ctx = StepContext(model, checker, tuple(scene.goal_support), q_act, cfg.margin, res, weights)
    q_goal = onto_manifold(ctx, q_goal)
    box = _root_box(q_act, q_goal, cfg.decomposition.root_box, model)
    ph = plan_feet_held(ctx, q_act, q_goal, box, seconds=deadline - time.perf_counter(),
                        settings=settings, counters=counters)
    out.phases.append(ph)
    out.contexts.append(("act", ctx, None))
    out.solved = ph.solved
    if not ph.solved:
        out.failure = f"feet-held phase: {ph.status}"
    out.seconds = time.perf_counter() - t0
    return out


def onto_manifold(ctx: StepContext, q: np.ndarray) -> np.ndarray:
    """``q`` (38,) with its feet put exactly on the anchor's and balance kept, by humo's IK.
    A goal whose feet are a few mm from the start's (the scene's postures are placed one by
    one) is off the feet manifold; humo's planner reaches its projection (the last point of
    a checked line is projected like every other), so OMPL gets the same projected goal."""
    r = ik.solve(ctx.model, q[None], hold=ctx.support, anchors=ctx.anchor[None], support=ctx.support,
                 margin=ctx.margin, iterations=80)
    return r.q[0]


# ------------------------------------------------------------------------------------------
# Independent verification of a path (either planner's)
# ------------------------------------------------------------------------------------------
def densify(Q: np.ndarray, weights: np.ndarray, spacing: float) -> np.ndarray:
    """Configurations (T, 38) cut linearly so that consecutive ones are at most ``spacing``
    apart in the travel bound ``weights . |dq|`` [m]."""
    d = np.abs(np.diff(Q, axis=0)) @ weights
    n = np.maximum(np.ceil(d / spacing).astype(int), 1)
    seg = np.repeat(np.arange(len(d)), n)
    f = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n) + 1) / np.repeat(n, n)
    inner = Q[seg] + f[:, None] * (Q[seg + 1] - Q[seg])
    return np.concatenate([Q[:1], inner])


def verify_path(ctx: StepContext, Q: np.ndarray, extra=None) -> tuple[bool, int]:
    """humo's checks on ``Q`` (T, 38) cut every ``ctx.resolution`` of body travel.
    ``extra(Q) -> (n,) bool`` adds checks (the walking phase's gait envelope).  Returns
    (all valid, number of configurations checked)."""
    dense = densify(Q, ctx.weights, ctx.resolution)
    ok = check_configurations(ctx, dense, None)
    if extra is not None:
        ok &= extra(dense)
    return bool(ok.all()), len(dense)
