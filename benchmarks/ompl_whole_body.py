"""OMPL whole-body baseline: RRT-Connect on the 38-DOF problem with humo's own checks.

The decomposition planner (:mod:`humo.plan.planner`) plans the body component by component.
The baseline plans every DOF at once with OMPL's RRT-Connect and answers the same question
with the same checks:

- **State space.** A 38-D ``RealVectorStateSpace`` in *travel-scaled* coordinates
  ``y = w * q`` (``w`` = :func:`humo.motion.metric.travel_weights`), so that OMPL's Euclidean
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

import time
from dataclasses import dataclass, field

import numpy as np

from humo.errors import PlanningFailed
from humo.model.skeleton import DOF, HumanModel
from humo.motion import ik
from humo.plan import planner as humo_planner
from humo.plan.decomposition import _root_box
from humo.motion.metric import travel_weights
from humo.plan.spaces import StepContext, WalkSpace, check_configurations, gait_envelope
from ompl_feet import FeetResidual

__all__ = ["FeetResidual", "CallCounters", "CountingChecker", "OmplSettings", "WholeBodyResult",
           "plan_whole_body", "seed_ompl", "onto_manifold", "densify", "verify_path"]

_SEEDED = []  # OMPL's seed generator can be set once per process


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
    """What the baseline lets one tune (the rest is fixed to humo's values)."""

    tolerance: float = 1e-3      # ||feet residual|| on the manifold [m | rad] (humo's IK: 1 mm)
    # RRT-Connect extension [m of body travel]; None: OMPL's default (0.2 x the space's
    # extent, ~2 m here).  0.5 was the best of {default, 1.0, 0.5, 0.35, 0.25} on the
    # development scenes (dev_open medians over 3 seeds: 15, 4.1, 2.1-2.9, 4.3, 3.9 s).
    range: float | None = 0.5
    lambda_: float = 2.0         # ProjectedStateSpace: geodesic length / distance allowed
    intermediate_states: bool = False


@dataclass
class PhaseOutcome:
    """One OMPL search: a walking phase (23-D) or the feet-held phase (38-D)."""

    name: str
    dims: int
    solved: bool
    seconds: float
    path: np.ndarray | None      # (T, 38) configurations (interpolated along the geodesics)
    status: str = ""


def _solve_phase(ss, planner, start, goal, seconds, space, to_q, dim):
    """Run ``planner`` for at most ``seconds``; (exact solution found, path (T, 38) with the
    motions between tree states interpolated as OMPL checked them, OMPL's status text)."""
    ss.setStartAndGoalStates(start, goal)
    ss.setPlanner(planner)
    ss.setup()
    status = ss.solve(max(seconds, 1e-3))
    exact = bool(ss.haveExactSolutionPath())
    path = None
    if exact:
        p = ss.getSolutionPath()
        p.interpolate()
        ys = np.array([[space.getValueAddressAtIndex(p.getState(i), j) for j in range(dim)]
                       for i in range(p.getStateCount())])
        path = np.stack([to_q(y) for y in ys])
    return exact, path, str(status)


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
    exact, path, status = _solve_phase(ss, planner, start, goal, seconds, css, to_q, DOF)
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
    exact, path, status = _solve_phase(ss, planner, start, goal, seconds, space, to_q, len(dofs))
    out = PhaseOutcome("walk", len(dofs), exact, time.perf_counter() - t0, path, status)
    _KEEP.extend([checker, space, si, ss, planner])
    return out


_KEEP: list = []


# ------------------------------------------------------------------------------------------
# The whole task, phase by phase like humo's planner
# ------------------------------------------------------------------------------------------
@dataclass
class WholeBodyResult:
    """:func:`plan_whole_body`'s answer; ``q`` (T, 38) joins the phases' paths."""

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
            g = humo_planner.task_goal(scene, model, checker, cfg)  # the goal humo's plan uses
            if not g.ok:
                raise PlanningFailed(g.message)
            q_goal = g.q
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
    except PlanningFailed as e:  # from the goal IK and the endpoint checks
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
    """The same re-check for both planners' paths ``Q`` (T, 38): joint limits, feet and
    static balance on the path cut every ``ctx.resolution`` of body travel, and collision by
    the checker's certified edge test between consecutive configurations (exact up to its
    documented tolerance: what "collision-free" means for either planner; the planners' own
    1 cm inflation is a search margin, not a property of the result).  ``extra(Q) -> (n,)
    bool`` adds checks (the walking phase's gait envelope).  Returns (all valid, number of
    configurations checked)."""
    dense = densify(Q, ctx.weights, ctx.resolution)
    if not hasattr(ctx.checker, "edge_free"):  # the development scenes' box checker
        ok = check_configurations(ctx, dense, None)
    else:
        none = np.zeros(len(ctx.model.capsule_names), bool)
        ok = check_configurations(ctx, dense, none)
        if len(Q) > 1:
            ok = ok & bool(np.all(ctx.checker.edge_free(Q[:-1], Q[1:], support=ctx.support)))
    if extra is not None:
        ok &= extra(dense)
    return bool(ok.all()), len(dense)
