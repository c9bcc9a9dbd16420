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
    step: float = 0.25                # RRT extension [m of body travel]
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
    cache: dict = {}
    # Unsuccessful searches by (steps before, step, attempt): a later round with a larger
    # budget continues them (same path M_(k-1), same trees) instead of starting over.
    searches: dict = {}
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
            round_cfg = replace(cfg, first_iterations=cfg.first_iterations * budget,
                                step_iterations=cfg.step_iterations * budget)
            if order not in tried:
                tried.append(order)
            result, failure = _try_order(ctx, q_start, q_goal, order, round_cfg, rng, deadline, progress,
                                         first_space, cache, searches)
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


def _try_order(ctx, q_start, q_goal, order, cfg, rng, deadline, progress, first_space, cache=None,
               searches=None):
    m = ctx.model
    cache = {} if cache is None else cache
    searches = {} if searches is None else searches
    # Reuse the longest prefix of steps already planned by an earlier decomposition.
    k0, M, planned, records, certified = 0, None, np.zeros(0, int), [], False
    for k in range(len(order), 0, -1):
        if order[:k] in cache:
            M, planned, records, certified = cache[order[:k]]
            records = [StepRecord(**asdict(r)) for r in records]
            k0 = k
            break
    for k in range(k0 + 1, len(order) + 1):
        spec = order[k - 1]
        dofs, drag = _step_dofs(m, spec, planned)
        rec = StepRecord(k, spec, len(dofs))
        records.append(rec)
        if k == 1:
            X, space = _first_step(ctx, q_start, q_goal, spec, dofs, drag, cfg, rng, deadline, progress,
                                   first_space, rec, len(order), searches)
        else:
            X, space, M = _later_step(ctx, q_start, q_goal, M, planned, dofs, drag, cfg, rng, deadline,
                                      progress, rec, k, len(order), searches, order[:k - 1], certified)
        if X is None:
            log.info("step %d (%s) failed: %s", k, spec, rec)
            return None, (k, spec)
        if rec.iterations:  # a path of the search; the direct move (no iterations) has no shortcut
            t0 = time.perf_counter()
            X, rec.shortcuts = shortcut(space, X, rng, deadline=deadline, attempts=cfg.shortcut_attempts)
            rec.seconds += time.perf_counter() - t0
        rec.solved = True
        planned = np.concatenate([planned, dofs])
        Xd, certified = _dense(space, X)
        M = Path.from_nodes(space.full(Xd), _owned(ctx.weights, planned))
        rec.path_nodes, rec.path_length = len(M.q), M.length
        cache[order[:k]] = (M, planned, [StepRecord(**asdict(r)) for r in records], certified)
    return PhaseResult(M, order, records), None


def _dense(space, X: np.ndarray) -> tuple[np.ndarray, bool]:
    """Every point the space checks along the path X (m, d), in order (the projected states
    of each move), and whether every move passed again.  A path through them stays within the
    collision resolution of checked states, so the next step need not test this step's
    capsules against the scene again."""
    if len(X) < 2:
        return X, True
    parts, ok = [X[:1]], True
    for (states, reached), xb in zip(space.check_lines(X[:-1], X[1:], np.inf), X[1:]):
        if reached:
            parts.append(states[:-1])
        else:
            ok = False  # a re-projection came out differently: keep the node only
        parts.append(xb[None])
    return np.concatenate(parts), ok


def _first_step(ctx, q_start, q_goal, spec, dofs, drag, cfg, rng, deadline, progress, first_space, rec, n,
                searches):
    m = ctx.model
    key = ((), spec, 0)
    if key in searches:
        _, space, state = searches.pop(key)
    else:
        state = None
        if first_space is None:
            space = LowerBodySpace(ctx, q_start, q_goal, dofs, _root_box(q_start, q_goal, cfg.root_box, m),
                                   drag=drag)
        else:
            # A custom first space (walking) samples only some of A1; every other DOF of the step
            # follows its rule, and with the dragged ones it is checked.
            space = first_space(ctx, q_start, q_goal, np.concatenate([dofs, drag]))
    X, stats = rrt_connect(space, q_start[space.dofs], q_goal[space.dofs], rng, deadline=deadline,
                           max_iterations=cfg.first_iterations, step=cfg.step, goal_bias=cfg.goal_bias,
                           progress=_tick(progress, 1, n), resume=state)
    _record(rec, stats, space, searches, key)
    return X, space


def _record(rec, stats, space, searches, key, M=None):
    rec.samples += stats.samples
    rec.iterations += stats.iterations
    rec.nodes += stats.nodes
    rec.seconds += stats.seconds
    if "state" in stats.extras:  # unsuccessful: keep it (with the M it searched along) for a larger budget
        searches[key] = (M, space, stats.extras["state"])


def _later_step(ctx, q_start, q_goal, M, planned, dofs, drag, cfg, rng, deadline, progress, rec, k, n,
                searches, before, certified=False):
    X, space = None, None
    spec = rec.component
    for attempt in range(cfg.perturbations + 1):
        key = (before, spec, attempt)
        state = None
        if key in searches:
            M, space, state = searches.pop(key)
            rec.perturbations += attempt > 0
        else:
            if attempt > 0:
                M2 = perturb_path(ctx, M, planned, cfg.perturb_sigma * attempt, rng)
                if M2 is None:
                    continue
                M = M2
                rec.perturbations += 1
            space = ConstrainedSpace(ctx, M, dofs, planned, q_start, q_goal, drag=drag, certified=certified)
        xs, xg = space.endpoints()
        if state is None and not space.states_valid(np.stack([xs, xg])).all():
            break  # the component's own start or goal is invalid on this sub-model
        rec.method = "rrt-connect"
        X, stats = rrt_connect(space, xs, xg, rng, deadline=deadline, max_iterations=cfg.step_iterations,
                               step=cfg.step, goal_bias=cfg.goal_bias, progress=_tick(progress, k, n),
                               resume=state)
        _record(rec, stats, space, searches, key, M)
        if X is not None or time.perf_counter() > deadline:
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
