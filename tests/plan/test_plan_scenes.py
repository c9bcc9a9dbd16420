"""The planner on the real benchmark scenes: every frame and every edge between frames is
checked with the collision checker's own edge test, the joint limits, the feet and the
static balance; and the same seed gives the same bytes."""
from pathlib import Path

import numpy as np
import pytest

from humo import kinematics as kin
from humo import model as model_mod
from humo import scene as scene_mod
from humo.collision import Checker
from humo.plan.balance import com_margin
from humo.plan.path import Path as CPath
from humo.plan.planner import plan

REPO = Path(__file__).resolve().parents[2]
# The scenes the planner solves within a test's budget on a 2-core machine (Walk & Bend is not
# solved yet: see the README's planning section).
SOLVED = {"picking": 1, "placing": 1, "more_bending": 1}


@pytest.fixture(scope="module")
def base():
    return model_mod.load()


@pytest.fixture(scope="module", params=sorted(SOLVED))
def planned(request, base):
    sc = scene_mod.load(REPO / "scenes" / f"{request.param}.yaml")
    model = sc.model(base)
    checker = Checker(sc, model)
    result = plan(sc, base, seed=SOLVED[request.param], time_limit=120.0, checker=checker)
    return sc, model, checker, result


def test_path_is_collision_free_with_edges(planned):
    sc, model, checker, r = planned
    assert r.q.shape[1] == 38 and len(r.q) > 10
    np.testing.assert_allclose(r.q[0], sc.start, atol=1e-9)
    walk = r.phase == 0
    act = ~walk
    # the checker's certified edge test between every pair of consecutive frames
    for phase in (walk, act):
        idx = np.flatnonzero(phase)
        if len(idx) < 2:
            continue
        support = sc.start_support if phase is walk else sc.goal_support
        ok = checker.edge_free(r.q[idx[:-1]], r.q[idx[1:]], support=support)
        assert ok.all(), f"{(~ok).sum()} edges collide"


def test_limits_feet_and_balance_at_fine_resolution(planned):
    sc, model, checker, r = planned
    act = r.phase == 1
    Q = r.q[act]
    assert model.within_limits(r.q).all()
    fine = CPath.from_nodes(Q, np.ones(38)).resample(0.01).q  # every 1 cm of joint change
    feet0 = np.concatenate([kin.contact_points(model, Q[0], s) for s in sc.goal_support])
    feet = np.concatenate([kin.contact_points(model, fine, s) for s in sc.goal_support], axis=1)
    assert np.linalg.norm(feet - feet0, axis=-1).max() < 3e-3  # the feet do not slide
    m = com_margin(model, fine, sc.goal_support)
    assert m.min() > 0.0  # statically balanced everywhere (the planner keeps 1 cm at its checks)


def test_goal_reached_and_timed(planned):
    sc, model, checker, r = planned
    if sc.goal_targets:
        for t in sc.goal_targets:
            assert np.linalg.norm(kin.frame_points(model, r.q[-1], t.frame) - t.position) < 6e-3
    else:
        np.testing.assert_allclose(r.q[-1], sc.goal, atol=1e-6)
    assert np.all(np.diff(r.t) > 0) and r.t[0] == 0.0
    zmp = r.stats["phases"][-1]["zmp"]
    assert zmp["violations"] == 0 and zmp["zmp_margin_min"] >= 0.0  # dynamic balance held


def test_same_seed_same_bytes(base):
    sc = scene_mod.load(REPO / "scenes" / "picking.yaml")
    checker = Checker(sc, sc.model(base))
    a = plan(sc, base, seed=3, time_limit=120.0, checker=checker)
    b = plan(sc, base, seed=3, time_limit=120.0, checker=checker)
    assert a.q.tobytes() == b.q.tobytes()


def test_walk_bend_walk_phase_is_solved_and_collision_free(base):
    """Walk & Bend's walk phase (root through the passage, ducking under the pipe, the tool
    held clear of the walls): solved with a fixed seed, every edge certified free for the
    upper body (the legs glide in the stride envelope until the blend stage)."""
    import time

    from humo.plan import planner as P
    from humo.plan.decomposition import plan_phase
    from humo.plan.metric import travel_weights
    from humo.plan.spaces import StepContext, WalkSpace, gait_envelope

    sc = scene_mod.load(REPO / "scenes" / "walk_bend.yaml")
    model = sc.model(base)
    checker = Checker(sc, model)
    cfg = P.PlannerConfig()
    qs = np.asarray(sc.start, float)
    qg = P.solve_goal(model, np.asarray(sc.goal, float), sc.goal_targets, sc.goal_support, cfg.margin)
    q_end = P.stance(model, qg, qs, sc.goal_support, cfg.margin)
    ctx = StepContext(model, checker, tuple(sc.start_support), qs, cfg.margin, cfg.resolution,
                      travel_weights(model), balance=False)
    box, gait = P._walk_box(sc, qs, q_end), gait_envelope(model)
    r = plan_phase(ctx, qs, q_end, cfg.walk_decomposition, np.random.default_rng(0), time.perf_counter() + 120,
                   first_space=lambda c, a, b, checked: WalkSpace(c, a, b, gait, box, checked))
    Q = r.path.q
    np.testing.assert_allclose(Q[0], qs, atol=1e-9)
    np.testing.assert_allclose(Q[-1], q_end, atol=1e-9)
    assert Q[:, 0].max() - Q[:, 0].min() > 3.0  # it walked the passage
    upper = np.isin(model.capsule_body, [b for c in ("A2", "A3", "A4", "A5") for b in model.component_bodies[c]])
    ok = checker.edge_free(Q[:-1], Q[1:], support=sc.start_support, capsules=upper)
    assert ok.all(), f"{(~ok).sum()} edges collide"
