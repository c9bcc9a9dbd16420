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
from humo.motion.balance import com_margin
from humo.motion.path import Path as CPath
from humo.plan.planner import plan

REPO = Path(__file__).resolve().parents[2]
# The four benchmark scenes, each with a fixed seed.
SOLVED = {"picking": 1, "placing": 1, "more_bending": 1, "walk_bend": 0}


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


def test_walk_bend_walks_the_passage_then_acts(planned):
    """Walk & Bend: a walk phase through the passage (the root travels over 3 m, ducking under
    the pipe with the tool held clear of the walls), then the act phase at the car."""
    sc, model, checker, r = planned
    if sc.name != "walk_bend":
        pytest.skip("Walk & Bend only")
    walk = r.phase == 0
    assert walk[0] and not walk[-1] and np.all(np.diff(r.phase) >= 0)  # walk first, then act
    assert r.q[walk, 0].max() - r.q[walk, 0].min() > 3.0
    head = kin.frame_points(model, r.q, "head")
    pipe_x = -1.7
    near = np.abs(r.q[:, 0] - pipe_x) < 0.1
    assert near.any() and head[near, 2].max() < 1.66 - 0.08  # under the pipe's axis, ducked
