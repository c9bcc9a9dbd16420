"""The OMPL whole-body baseline (benchmarks/ompl_whole_body.py): its feet constraint against
independent references (humo's batched kinematics, finite differences, humo's 2 mm feet
test), the bounded projection, path verification, and an OMPL solve run twice in fresh
processes (same seed, same path)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from helpers import FloorOnlyChecker, random_configurations

BENCH = Path(__file__).resolve().parents[2] / "benchmarks"
sys.path.insert(0, str(BENCH))
import ompl_whole_body as owb  # noqa: E402

from humo.motion.metric import travel_weights  # noqa: E402
from humo.plan.spaces import StepContext, check_configurations, contact_error  # noqa: E402

SUPPORTS = [("lfoot", "rfoot"), ("lknee", "rknee", "ltoe", "rtoe"), ("rfoot",)]


@pytest.mark.parametrize("support", SUPPORTS)
def test_single_configuration_path_equals_batched_kinematics(model, rng, support):
    res = owb.FeetResidual(model, support, model.posture("stand"))
    Q = random_configurations(model, rng, 12, spread=0.6)
    np.testing.assert_allclose(np.stack([res.residual1(q) for q in Q]), res.residual(Q), atol=1e-12)
    np.testing.assert_allclose(np.stack([res.jacobian1(q) for q in Q]), res.jacobian(Q), atol=1e-12)
    assert res.residual(Q).shape == (12, res.dim)


@pytest.mark.parametrize("support", SUPPORTS[:2])
def test_jacobian_matches_finite_differences(model, rng, support):
    res = owb.FeetResidual(model, support, model.posture("crouch"))
    Q = random_configurations(model, rng, 4, spread=0.4)
    h = 1e-6
    E = np.eye(model.dof)
    fd = np.stack([(res.residual(Q + h * E[j]) - res.residual(Q - h * E[j])) / (2 * h) for j in range(model.dof)], -1)
    np.testing.assert_allclose(res.jacobian(Q), fd, atol=1e-7)


def test_residual_zero_exactly_when_the_feet_are_in_place(model, rng):
    anchor = model.posture("stand")
    res = owb.FeetResidual(model, ("lfoot", "rfoot"), anchor)
    assert np.abs(res.residual(anchor)).max() < 1e-12
    moved = anchor.copy()
    moved[3] += 0.01  # a yaw of the whole body turns both feet
    assert np.linalg.norm(res.residual(moved)) > 5e-3
    moved = anchor.copy()
    moved[model.dof_index("lowerback_rx")] += 0.5  # the torso does not move the feet
    assert np.abs(res.residual(moved)).max() < 1e-12


def _constraint(model, anchor, support=("lfoot", "rfoot"), tol=1e-3):
    from humo.plan.decomposition import _root_box

    w = travel_weights(model)
    lo, hi = model.lower.copy(), model.upper.copy()
    lo[:6], hi[:6] = _root_box(anchor, anchor, 0.35, model)
    cls = owb._make_constraint_class()
    counters = owb.CallCounters()
    return cls(owb.FeetResidual(model, support, anchor), w, lo * w, hi * w, counters, tol), w, lo, hi, counters


def test_projection_lands_on_humos_feet_test_inside_the_bounds(model, rng):
    pytest.importorskip("ompl")
    anchor = model.posture("stand")
    c, w, lo, hi, counters = _constraint(model, anchor)
    support = ("lfoot", "rfoot")
    landed = 0
    for _ in range(20):
        q = np.clip(anchor + rng.normal(0.0, 0.15, size=model.dof), lo, hi)
        y = q * w
        if c.project(y):
            landed += 1
            q2 = y / w
            assert np.all(q2 >= lo - 1e-9) and np.all(q2 <= hi + 1e-9)
            assert contact_error(model, q2[None], support, anchor)[0] <= 2e-3  # what humo's check demands
    assert landed >= 18
    assert counters.projections == 20 and counters.jacobian_calls > 0


def test_bounded_step_holds_a_dof_at_its_bound_and_still_solves(rng):
    J = rng.normal(size=(6, 10))
    f = rng.normal(size=6)
    x = np.zeros(10)
    inf = np.full(10, np.inf)
    free = owb._bounded_step(J, f, x, -inf, inf, trust=1e9)
    np.testing.assert_allclose(J @ free, f, atol=1e-9)  # no bounds: the exact min-norm Newton step
    if free[0] < 0:
        f, free = -f, -free  # make the free step push DOF 0 below zero (x - step < 0)
    lo = -inf.copy()
    lo[0] = 0.0  # DOF 0 sits on its lower bound
    step = owb._bounded_step(J, f, x, lo, inf, trust=1e9)
    assert step[0] == 0.0
    np.testing.assert_allclose(J @ step, f, atol=1e-9)  # the other 9 DOFs still span the 6 rows
    assert np.linalg.norm(owb._bounded_step(J, f, x, lo, inf, trust=0.01)) <= 0.01 + 1e-12


def test_densify_bounds_travel_and_keeps_nodes(model, rng):
    w = travel_weights(model)
    Q = random_configurations(model, rng, 5, spread=0.2)
    D = owb.densify(Q, w, 0.02)
    assert (np.abs(np.diff(D, axis=0)) @ w).max() <= 0.02 + 1e-12
    for q in Q:
        assert np.min(np.abs(D - q).max(axis=1)) < 1e-12


def test_verify_path_fails_when_a_point_between_nodes_is_invalid(model):
    checker = FloorOnlyChecker(model)
    stand = model.posture("stand")
    ctx = StepContext(model, checker, ("lfoot", "rfoot"), stand, 0.01, 0.02, travel_weights(model))
    assert owb.verify_path(ctx, np.stack([stand, stand]))[0]
    bent = stand.copy()
    bent[model.dof_index("lowerback_rx")] = 0.3
    assert check_configurations(ctx, np.stack([stand, bent]), None).all()
    ok, n = owb.verify_path(ctx, np.stack([stand, bent]))
    assert ok and n > 2
    # The same nodes with a middle node that swings the arm into the floor.
    down = stand.copy()
    down[2] -= 0.5
    assert not owb.verify_path(ctx, np.stack([stand, down, stand]))[0]


SOLVE = """
import json, os, sys
sys.path.insert(0, {bench!r}); sys.path.insert(0, {tests!r})
import numpy as np
import ompl_whole_body as owb
from helpers import FloorOnlyChecker
from humo import model as mm
from humo.motion.metric import travel_weights
from humo.plan.spaces import StepContext
m = mm.load()
goal = m.posture("stand"); goal[m.dof_index("rhumerus_rx")] -= 0.6; goal[m.dof_index("lowerback_rx")] += 0.3
class Scene:
    start, goal = m.posture("stand"), goal
    start_support = goal_support = ("lfoot", "rfoot")
    locomotion, goal_targets, bounds = None, (), (None, None)
    def model(self, base): return base
ch = owb.CountingChecker(FloorOnlyChecker(m))
r = owb.plan_whole_body(Scene(), m, seed=3, time_limit=20, checker=ch)
out = {{"solved": r.solved, "failure": r.failure, "valid_calls": r.counters.valid_calls, "checked": ch.configurations}}
if r.solved:
    ctx = r.contexts[-1][1]
    out["verified"] = owb.verify_path(ctx, r.q)[0]
    out["path"] = r.q.round(12).tolist()
    out["start_err"] = float(np.abs(r.q[0] - Scene.start).max())
print(json.dumps(out)); sys.stdout.flush(); os._exit(0)
"""


@pytest.mark.slow
def test_ompl_solves_a_short_problem_and_repeats_it_with_the_same_seed():
    pytest.importorskip("ompl")
    script = SOLVE.format(bench=str(BENCH), tests=str(Path(__file__).resolve().parents[1]))
    runs = []
    for _ in range(2):
        p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
        assert p.returncode == 0, p.stderr[-2000:]
        runs.append(json.loads(p.stdout.strip().splitlines()[-1]))
    a, b = runs
    assert a["solved"], a["failure"]
    assert a["verified"] and a["start_err"] < 1e-9
    assert a["valid_calls"] > 0 and a["checked"] > 0
    assert a["path"] == b["path"]
