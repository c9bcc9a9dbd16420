"""Incremental constrained coordination over the body components (the paper's decomposition
planner).

Step 1 plans A1 (root + legs) with RRT-Connect in :class:`LowerBodySpace`.  Step k plans
Ă_k = Ă_(k-1) ∪ A_k in the (1 + |A_k|)-dimensional :class:`ConstrainedSpace`.  When a step
fails because Ă_(k-1), moving along M_(k-1), blocks A_k, M_(k-1) is perturbed in its
neighbourhood (smooth random bumps that keep its ends, re-projected and re-checked) and the
step retried; when that fails too, the next decomposition is tried: another order of the
components, a first step that drags the components not planned yet along their
interpolation rule *and checks them* ("A1*": the hips may then not trap the torso under a
table), or a coarser scheme that plans some components together ("A1+A2": lower body and
torso as one 25-DOF first step).
Every step's path is shortcut with the same checks as planning.

Search effort is budgeted in RRT iterations, not seconds, so that a seed gives the same path
on any machine; the time limit only stops the whole search.
"""
from __future__ import annotations

import logging
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from humo.errors import PlanningFailed
from humo.model.skeleton import DOF
from humo.plan import ik
from humo.plan.path import Path
from humo.plan.rrt import path_length, rrt_connect, shortcut
from humo.plan.spaces import ConstrainedSpace, LowerBodySpace, StepContext, check_configurations

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class DecompositionConfig:
    # A decomposition is a sequence of steps; a step plans one component or several joined
    # by "+".  The first step must contain A1.
    order: tuple[str, ...] = ("A1", "A2", "A3", "A4", "A5")
    alternative_orders: tuple[tuple[str, ...], ...] = (("A1*", "A2", "A3", "A4", "A5"),
                                                       ("A1", "A2", "A5", "A4", "A3"),
                                                       ("A1+A2*", "A3", "A4", "A5"),
                                                       ("A1+A2+A3", "A5", "A4"))
    first_iterations: int = 1500      # RRT iterations of step 1, per attempt
    step_iterations: int = 600        # RRT iterations of a later step, per attempt
    step: float = 0.25                # RRT extension [m of body travel]
    goal_bias: float = 0.1
    perturbations: int = 3            # path perturbations of M_(k-1) before changing order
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
    component that failed."""
    failures = []
    tried = []
    for order in (cfg.order,) + tuple(cfg.alternative_orders):
        if time.perf_counter() > deadline:
            break
        tried.append(order)
        result, failure = _try_order(ctx, q_start, q_goal, order, cfg, rng, deadline, progress, first_space)
        if result is not None:
            result.orders_tried = tried
            return result
        failures.append(failure)
        log.info("order %s failed at %s", "-".join(order), failure)
    step, comp = failures[-1] if failures else (1, cfg.order[0])
    raise PlanningFailed(
        f"no path found within the time limit: step {step} (component {comp}) failed"
        f" after trying {len(tried)} decomposition order(s) ({'; '.join('-'.join(o) for o in tried)})")


def _try_order(ctx, q_start, q_goal, order, cfg, rng, deadline, progress, first_space):
    m = ctx.model
    records: list[StepRecord] = []
    first = group_dofs(m, order[0])
    if first_space is None:
        space = LowerBodySpace(ctx, q_start, q_goal, first, _root_box(q_start, q_goal, cfg.root_box, m),
                               drag=order[0].endswith("*"))
    else:
        space = first_space(ctx, q_start, q_goal)
        first = np.asarray(m.components["A1"])  # the walk space determines all of A1
    rec = StepRecord(1, order[0], len(first))
    records.append(rec)
    X, stats = rrt_connect(space, q_start[space.dofs], q_goal[space.dofs], rng, deadline=deadline,
                           max_iterations=cfg.first_iterations, step=cfg.step, goal_bias=cfg.goal_bias,
                           progress=_tick(progress, 1, len(order)))
    rec.samples, rec.iterations, rec.nodes, rec.seconds = stats.samples, stats.iterations, stats.nodes, stats.seconds
    if X is None:
        log.info("step 1 (%s) failed: %s", order[0], rec)
        return None, (1, order[0])
    t0 = time.perf_counter()
    X, rec.shortcuts = shortcut(space, X, rng, deadline=deadline, attempts=cfg.shortcut_attempts)
    rec.seconds += time.perf_counter() - t0
    rec.solved = True
    planned = first
    M = Path.from_nodes(space.full(X), _owned(ctx.weights, planned))
    rec.path_nodes, rec.path_length = len(M.q), M.length
    for k, comp in enumerate(order[1:], start=2):
        dofs = group_dofs(m, comp)
        rec = StepRecord(k, comp, len(dofs))
        records.append(rec)
        X = None
        for attempt in range(cfg.perturbations + 1):
            if attempt > 0:
                M2 = perturb_path(ctx, M, planned, cfg.perturb_sigma * attempt, rng)
                if M2 is None:
                    continue
                M = M2
                rec.perturbations += 1
            space = ConstrainedSpace(ctx, M, dofs, planned, q_start, q_goal)
            xs, xg = space.endpoints()
            if not space.states_valid(np.stack([xs, xg])).all():
                break  # the component's own start or goal is invalid on this sub-model
            X, stats = rrt_connect(space, xs, xg, rng, deadline=deadline, max_iterations=cfg.step_iterations,
                                   step=cfg.step, goal_bias=cfg.goal_bias, progress=_tick(progress, k, len(order)))
            rec.samples += stats.samples
            rec.iterations += stats.iterations
            rec.nodes += stats.nodes
            rec.seconds += stats.seconds
            if X is not None or time.perf_counter() > deadline:
                break
        if X is None:
            log.info("step %d (%s) failed: %s", k, comp, rec)
            return None, (k, comp)
        t0 = time.perf_counter()
        X, rec.shortcuts = shortcut(space, X, rng, deadline=deadline, attempts=cfg.shortcut_attempts)
        rec.seconds += time.perf_counter() - t0
        rec.solved = True
        planned = np.concatenate([planned, dofs])
        M = Path.from_nodes(space.full(X), _owned(ctx.weights, planned))
        rec.path_nodes, rec.path_length = len(M.q), M.length
    return PhaseResult(M, order, records), None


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
    """DOF indices of a step: one component ("A2") or several joined by "+" ("A1+A2"); a
    trailing "*" (drag the rest, checked) does not change the DOFs."""
    return np.sort(np.concatenate([np.asarray(model.components[c]) for c in group.rstrip("*").split("+")]))


def _tick(progress, k, n):
    if progress is None:
        return None
    return lambda nodes: progress(k, n, nodes)
