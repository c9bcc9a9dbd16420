"""Incremental constrained coordination over the body components (the paper's decomposition
planner).

Step 1 plans A1 (root + legs) with RRT-Connect in :class:`LowerBodySpace`.  Step k plans
Ă_k = Ă_(k-1) ∪ A_k in the (1 + |A_k|)-dimensional :class:`ConstrainedSpace`.  When a step
fails because Ă_(k-1), moving along M_(k-1), blocks A_k, M_(k-1) is perturbed in its
neighbourhood (smooth random bumps that keep its ends, re-projected and re-checked) and the
step retried; when that fails too, another decomposition is tried (see :func:`plan_phase`):
the previous step planned again while *dragging* the blocked component along its rule and
checking it ("A2>A3": the torso must leave the head room), the two steps merged ("A2+A3"),
another order of the components, or a first step that drags everything ("A1*").
Every step's path is shortcut with the same checks as planning.

Search effort is budgeted in RRT iterations, not seconds, so that a seed gives the same path
on any machine; the time limit only stops the whole search.
"""
from __future__ import annotations

import logging
import time
from dataclasses import asdict, dataclass, field, replace
from typing import Callable

import numpy as np

from humo.errors import PlanningFailed
from humo.model.skeleton import DOF
from humo.motion import ik
from humo.motion.path import Path
from humo.plan.rrt import path_length, rrt_connect, shortcut
from humo.plan.spaces import ConstrainedSpace, LowerBodySpace, StepContext, check_configurations

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class DecompositionConfig:
    # A decomposition is a sequence of steps; a step plans one component or several joined
    # by "+", and may drag others (">A3": they follow their rule and are checked; "*": all the
    # components not planned yet).  The first step must contain A1.
    # The default: step 1 drags the torso and head (they follow their rule and are checked),
    # so the lower body's path leaves room for the trunk that rides on it - bending to a low
    # goal with the head kept out from under a car's roof or a table top; the torso step drags
    # the head (its 3 neck DOFs cannot undo where the torso puts it); the arms come last.
    order: tuple[str, ...] = ("A1>A2,A3", "A2>A3", "A3", "A4", "A5")
    # Tried after the adaptive repairs of the configured order (see plan_phase); first the
    # paper's plain hierarchy order.
    alternative_orders: tuple[tuple[str, ...], ...] = (("A1", "A2", "A3", "A4", "A5"),
                                                       ("A1", "A2", "A5", "A4", "A3"),
                                                       ("A1*", "A2*", "A3*", "A4*", "A5"),
                                                       ("A1+A2+A3", "A5", "A4"))
    first_iterations: int = 1500      # RRT extensions of step 1 per attempt, first round
    step_iterations: int = 1000       # RRT extensions of a later step per attempt, first round
    # RRT extension [m of body travel].  A line is checked in chunks, and a blocked one stops
    # at its first invalid chunk, so a long step costs little where it is blocked and buys a
    # lot where it is not.  CPU medians over 6 seeds (plan, this machine), 0.25 -> 1.0 m:
    # Picking 0.97 -> 0.63 s, Placing 2.18 -> 0.63 s, More Bending 8.5 -> 2.3 s, Walk & Bend
    # 5.2 -> 2.5 s with its walk at 1 m too (the walk keeps 0.25 m: PlannerConfig), all 6/6
    # solved, motion durations alike; 2.0 m was no better (More Bending 3.3 s).
    step: float = 1.0
    goal_bias: float = 0.1
    perturbations: int = 1            # path perturbations of M_(k-1) before changing order
    max_orders: int = 8               # decompositions ranked (the alternatives not counted)
    perturb_sigma: float = 0.06       # [rad] (root translation: [m]) amplitude of the bumps
    shortcut_attempts: int = 40
    root_box: float = 0.35            # root samples within this distance [m] of start/goal xy


@dataclass
class StepRecord:
    step: int
    component: str
    dofs: int
    samples: int = 0
    iterations: int = 0
    nodes: int = 0
    seconds: float = 0.0
    shortcuts: int = 0
    perturbations: int = 0
    solved: bool = False
    path_nodes: int = 0
    path_length: float = 0.0
    method: str = ""              # how the step was solved


@dataclass
class PhaseResult:
    path: Path
    order: tuple[str, ...]
    steps: list[StepRecord] = field(default_factory=list)
    orders_tried: list[tuple[str, ...]] = field(default_factory=list)

    def stats(self) -> dict:
        return {"order": list(self.order), "orders_tried": [list(o) for o in self.orders_tried],
                "steps": [asdict(s) for s in self.steps]}


def plan_phase(ctx: StepContext, q_start: np.ndarray, q_goal: np.ndarray, cfg: DecompositionConfig,
               rng: np.random.Generator, deadline: float, progress=None, first_space=None) -> PhaseResult:
    """Plan from q_start to q_goal (both (38,), valid) with every component, feet held at
    ``ctx.anchor``.  ``first_space(ctx, q_start, q_goal)`` makes step 1's space (default: a
    :class:`LowerBodySpace` with the feet held).  Raises PlanningFailed naming the step and
    component that failed.

    Decompositions are ranked: the configured order first; each time a step k of an order
    fails on component c after its path perturbations, two repairs of that order are ranked
    right after it: step k-1 planned again while *dragging* c (c follows its rule and is
    checked, so M_(k-1) cannot block it), and step k-1 merged with c; the configured
    alternatives come last.  Steps shared with an order already tried are reused, not planned
    again.  The search runs in rounds: in round r the orders of rank i <= r / 2 are tried with
    a budget of 2^(r-2i) times the base, so the configured order gets the most effort (on the
    benchmarks it is the one that succeeds; Picking and More Bending need only more search)
    and each lower rank joins two rounds later, with the smallest budget.  A step that failed before
    continues its search (same M_(k-1), same trees) up to its new budget rather than starting
    over, so no round repeats the work of the last.
    """
    failures = []
    tried: list[tuple[str, ...]] = []
    memo = _Memo()
    ranked: list[tuple[str, ...]] = [tuple(cfg.order)]
    for o in cfg.alternative_orders:
        if tuple(o) not in ranked:
            ranked.append(tuple(o))
    n_alternatives = len(ranked) - 1
    r = 0
    while time.perf_counter() < deadline:
        i = 0
        while i < len(ranked) and r >= 2 * i and time.perf_counter() < deadline:
            order, budget = ranked[i], 2 ** (r - 2 * i)
            phase = Phase(ctx, np.asarray(q_start, float), np.asarray(q_goal, float),
                          replace(cfg, first_iterations=cfg.first_iterations * budget,
                                  step_iterations=cfg.step_iterations * budget),
                          deadline, progress, first_space)
            if order not in tried:
                tried.append(order)
            result, failure = _try_order(phase, order, rng, memo)
            if result is not None:
                result.orders_tried = tried
                return result
            failures.append(failure)
            log.info("order %s failed at %s (budget x%d)", "-".join(order), failure, budget)
            repairs = [o for o in _repairs(order, failure[0] - 1) if o not in ranked]
            if repairs and len(ranked) - n_alternatives < cfg.max_orders:
                ranked[i + 1:i + 1] = repairs
            i += 1
        r += 1
    if not failures:
        raise PlanningFailed("no path found: the time limit ran out before the first decomposition finished")
    step, comp = failures[-1]
    names = sorted(set("-".join(o) for o in tried))
    raise PlanningFailed(
        f"no path found within the time limit: step {step} (component {comp}) failed last;"
        f" {len(failures)} attempts over {len(names)} decompositions ({'; '.join(names)})")


def parse_step(spec: str) -> tuple[list[str], list[str] | str]:
    """"A1+A2>A3" -> (["A1", "A2"], ["A3"]): the components a step plans, and those it drags
    (follow their rule and are collision-checked); "A1*" drags every component not planned."""
    if spec.endswith("*"):
        return spec[:-1].split("+"), "*"
    own, _, drag = spec.partition(">")
    return own.split("+"), [d for d in drag.split(",") if d]


def _repairs(order: tuple[str, ...], i: int) -> list[tuple[str, ...]]:
    """Repairs of a decomposition whose step i (0-based, i >= 1) failed."""
    if i < 1:
        return []
    prev_own, prev_drag = parse_step(order[i - 1])
    own, _ = parse_step(order[i])
    out = []
    if prev_drag != "*" and not set(own) <= set(prev_drag):
        drag = ",".join(list(prev_drag) + [c for c in own if c not in prev_drag])
        out.append(order[: i - 1] + ("+".join(prev_own) + ">" + drag,) + order[i:])
    merged = "+".join(prev_own + [c for c in own if c not in prev_own])
    out.append(order[: i - 1] + (merged,) + order[i + 1:])
    return out


def _step_dofs(model, spec: str, planned: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(DOFs a step plans, DOFs of the components it drags)."""
    own, drag = parse_step(spec)
    dofs = np.sort(np.concatenate([np.asarray(model.components[c]) for c in own]))
    if drag == "*":
        rest = np.setdiff1d(np.arange(DOF), np.concatenate([planned, dofs]))
    else:
        rest = np.concatenate([np.asarray(model.components[c]) for c in drag]) if drag else np.zeros(0, int)
    return dofs, np.asarray(rest, int)


@dataclass(frozen=True)
class Phase:
    """One round's search problem: the phase's context, its ends (38,), the decomposition
    settings with this round's budget, the deadline (``time.perf_counter()``), the progress
    callback and step 1's space factory (None: a :class:`LowerBodySpace`)."""

    ctx: StepContext
    q_start: np.ndarray
    q_goal: np.ndarray
    cfg: DecompositionConfig
    deadline: float
    progress: Callable | None = None
    first_space: Callable | None = None


@dataclass(frozen=True)
class Step:
    """Step ``k`` of ``n`` of a decomposition, frozen: what it plans and drags, what was planned
    before it, and the path M_(k-1) it plans along (None for step 1)."""

    k: int
    n: int
    spec: str                      # "A2>A3"
    dofs: np.ndarray               # DOFs this step plans
    drag: np.ndarray               # DOFs of the components it drags (follow their rule, checked)
    planned: np.ndarray            # DOFs planned by the steps before
    before: tuple[str, ...]        # the specs of the steps before
    M: Path | None = None          # M_(k-1)
    certified: bool = False        # M_(k-1) passed its checks densely: only new capsules meet the scene

    def key(self, attempt: int) -> tuple:
        return (self.before, self.spec, attempt)


@dataclass
class _Memo:
    """What rounds of one phase share (the only mutable search state): steps already planned,
    by the decomposition prefix that planned them -> (M, planned DOFs, records, certified); and
    unsuccessful searches by (steps before, step, attempt) -> (M, space, RRT state), which a
    larger budget continues (same M_(k-1), same trees) instead of starting over."""

    planned: dict = field(default_factory=dict)
    searches: dict = field(default_factory=dict)


def _try_order(phase: Phase, order: tuple[str, ...], rng: np.random.Generator, memo: _Memo):
    """Plan the steps of one decomposition -> (PhaseResult, None) or (None, (k, spec) failed)."""
    m, ctx = phase.ctx.model, phase.ctx
    # Reuse the longest prefix of steps already planned by an earlier decomposition.
    k0, M, planned, records, certified = 0, None, np.zeros(0, int), [], False
    for k in range(len(order), 0, -1):
        if order[:k] in memo.planned:
            M, planned, records, certified = memo.planned[order[:k]]
            records = [StepRecord(**asdict(r)) for r in records]
            k0 = k
            break
    for k in range(k0 + 1, len(order) + 1):
        spec = order[k - 1]
        dofs, drag = _step_dofs(m, spec, planned)
        step = Step(k, len(order), spec, dofs, drag, planned, order[:k - 1], M, certified)
        rec = StepRecord(k, spec, len(dofs))
        records.append(rec)
        if k == 1:
            X, space = _first_step(phase, step, rec, rng, memo)
        else:
            X, space, M = _later_step(phase, step, rec, rng, memo)
        if X is None:
            log.info("step %d (%s) failed: %s", k, spec, rec)
            return None, (k, spec)
        if rec.iterations:  # a path of the search; the direct move (no iterations) has no shortcut
            t0 = time.perf_counter()
            X, rec.shortcuts = shortcut(space, X, rng, deadline=phase.deadline, attempts=phase.cfg.shortcut_attempts)
            rec.seconds += time.perf_counter() - t0
        rec.solved = True
        planned = np.concatenate([planned, dofs])
        Xd, certified = _dense(space, X)
        M = Path.from_nodes(space.full(Xd), _owned(ctx.weights, planned))
        rec.path_nodes, rec.path_length = len(M.q), M.length
        memo.planned[order[:k]] = (M, planned, [StepRecord(**asdict(r)) for r in records], certified)
    return PhaseResult(M, order, records), None


def _dense(space, X: np.ndarray) -> tuple[np.ndarray, bool]:
    """Every point the space checks along the path X (m, d), in order (the projected states
    of each move), and whether every move passed again.  A path through them stays within the
    collision resolution of checked states, so the next step need not test this step's
    capsules against the scene again.  X's states were all checked by this space (tree
    nodes, line points); a move between two of them no longer than the resolution is already
    certified by them, so only the longer ones (a projection may put consecutive line points
    up to 2.5 resolutions apart) are checked again, with points in between."""
    if len(X) < 2:
        return X, True
    long = np.flatnonzero(space.travel(X[:-1], X[1:]) > space.ctx.resolution)
    inner = [np.zeros((0, X.shape[1]))] * (len(X) - 1)
    ok = True
    if len(long):
        for i, (states, reached) in zip(long, space.check_lines(X[long], X[long + 1], np.inf)):
            if reached:
                inner[i] = states[:-1]
            else:
                ok = False  # a re-projection came out differently: keep the node only
    parts = [X[:1]]
    for i in range(len(X) - 1):
        parts += [inner[i], X[i + 1:i + 2]]
    return np.concatenate(parts), ok


def _first_step(phase: Phase, step: Step, rec: StepRecord, rng: np.random.Generator, memo: _Memo):
    """Step 1 by RRT-Connect (continuing an earlier search of it when there is one)."""
    ctx, cfg = phase.ctx, phase.cfg
    key = step.key(0)
    if key in memo.searches:
        _, space, state = memo.searches.pop(key)
    else:
        state = None
        if phase.first_space is None:
            space = LowerBodySpace(ctx, phase.q_start, phase.q_goal, step.dofs,
                                   _root_box(phase.q_start, phase.q_goal, cfg.root_box, ctx.model), drag=step.drag)
        else:
            # A custom first space (walking) samples only some of A1; every other DOF of the step
            # follows its rule, and with the dragged ones it is checked.
            space = phase.first_space(ctx, phase.q_start, phase.q_goal, np.concatenate([step.dofs, step.drag]))
    X, stats = rrt_connect(space, phase.q_start[space.dofs], phase.q_goal[space.dofs], rng, deadline=phase.deadline,
                           max_iterations=cfg.first_iterations, step=cfg.step, goal_bias=cfg.goal_bias,
                           progress=_tick(phase.progress, 1, step.n), resume=state)
    _record(rec, stats, space, memo, key)
    return X, space


def _record(rec, stats, space, memo: _Memo, key, M=None):
    rec.samples += stats.samples
    rec.iterations += stats.iterations
    rec.nodes += stats.nodes
    rec.seconds += stats.seconds
    if "state" in stats.extras:  # unsuccessful: keep it (with the M it searched along) for a larger budget
        memo.searches[key] = (M, space, stats.extras["state"])


def _later_step(phase: Phase, step: Step, rec: StepRecord, rng: np.random.Generator, memo: _Memo):
    """Step k >= 2 along M_(k-1) by RRT-Connect; after a failure M_(k-1) is perturbed
    (``cfg.perturbations`` times) and the step tried again.  -> (path or None, space, the M
    it planned along)."""
    ctx, cfg = phase.ctx, phase.cfg
    X, space, M = None, None, step.M
    for attempt in range(cfg.perturbations + 1):
        key = step.key(attempt)
        state = None
        if key in memo.searches:
            M, space, state = memo.searches.pop(key)
            rec.perturbations += attempt > 0
        else:
            if attempt > 0:
                M2 = perturb_path(ctx, M, step.planned, cfg.perturb_sigma * attempt, rng)
                if M2 is None:
                    continue
                M = M2
                rec.perturbations += 1
            space = ConstrainedSpace(ctx, M, step.dofs, step.planned, phase.q_start, phase.q_goal, drag=step.drag,
                                     certified=step.certified)
        xs, xg = space.endpoints()
        if state is None and not space.states_valid(np.stack([xs, xg])).all():
            break  # the component's own start or goal is invalid on this sub-model
        rec.method = "rrt-connect"
        X, stats = rrt_connect(space, xs, xg, rng, deadline=phase.deadline, max_iterations=cfg.step_iterations,
                               step=cfg.step, goal_bias=cfg.goal_bias, progress=_tick(phase.progress, step.k, step.n),
                               resume=state)
        _record(rec, stats, space, memo, key, M)
        if X is not None or time.perf_counter() > phase.deadline:
            break
    return X, space, M


def perturb_path(ctx: StepContext, M: Path, planned: np.ndarray, sigma: float,
                 rng: np.random.Generator, bumps: int = 3) -> Path | None:
    """Path perturbation: add smooth random bumps to the planned DOFs of M (ends kept), put the
    feet and the CoM back by IK, and keep the result only if it passes every check at the
    collision resolution.  Returns None when the perturbed path is invalid."""
    m = ctx.model
    dense = M.resample(ctx.resolution)
    s = dense.s
    delta = np.zeros((len(s), DOF))
    for _ in range(bumps):
        c, w = rng.uniform(0.15, 0.85), rng.uniform(0.08, 0.25)
        amp = np.zeros(DOF)
        amp[planned] = rng.normal(0.0, sigma, size=len(planned))
        delta += np.exp(-0.5 * ((s - c) / w) ** 2)[:, None] * amp
    delta *= np.sin(np.pi * s)[:, None]  # zero at both ends
    Q = m.clip(dense.q + delta)
    movable = np.zeros(DOF, bool)
    movable[planned] = True
    if ctx.balance and ctx.support:
        Q = ik.solve(m, Q, hold=ctx.support, anchors=np.broadcast_to(ctx.anchor, Q.shape), support=ctx.support,
                     margin=ctx.margin, movable=movable, iterations=25).q
    Qn = Path.from_nodes(Q, _owned(ctx.weights, planned))
    fine = Qn.resample(ctx.resolution).q
    if not validate_configurations(ctx, fine, planned).all():
        return None
    return Qn


def validate_configurations(ctx: StepContext, Q: np.ndarray, dofs: np.ndarray | None = None) -> np.ndarray:
    """(n,) bool: the planner's checks (limits, feet, balance, collision) on full configurations,
    for the sub-model owning ``dofs`` (default: the whole body)."""
    return check_configurations(ctx, Q, None if dofs is None else ctx.capsule_mask(dofs))


def _owned(weights: np.ndarray, dofs: np.ndarray) -> np.ndarray:
    w = np.zeros(DOF)
    w[dofs] = weights[dofs]
    return w


def _root_box(q_start, q_goal, margin, model):
    lo = np.minimum(q_start[:6], q_goal[:6])
    hi = np.maximum(q_start[:6], q_goal[:6])
    pad = np.array([margin, margin, 0.0, 0.5, 0.0, 0.0])
    lo, hi = lo - pad, hi + pad
    scale = model.height / 1.75
    lo[2], hi[2] = 0.3 * scale, 1.1 * scale              # root height: squat to tiptoe
    lo[4], hi[4] = -0.3, 1.4                             # pitch: lean back a little, bend far
    lo[5], hi[5] = -0.3, 0.3                             # roll
    return np.maximum(lo, model.lower[:6]), np.minimum(hi, model.upper[:6])


def group_dofs(model, group: str) -> np.ndarray:
    """DOF indices a step plans: one component ("A2") or several joined by "+" ("A1+A2");
    what it drags (">A3", "*") does not change them."""
    return np.sort(np.concatenate([np.asarray(model.components[c]) for c in parse_step(group)[0]]))


def _tick(progress, k, n):
    if progress is None:
        return None
    return lambda nodes: progress(k, n, nodes)
