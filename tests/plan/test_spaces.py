import time

import numpy as np

from helpers import FloorOnlyChecker
from humo import kinematics as kin
from humo.motion import ik
from humo.motion.balance import com_margin
from humo.plan.decomposition import DecompositionConfig, plan_phase
from humo.motion.metric import travel, travel_weights
from humo.motion.path import Path
from humo.plan.spaces import ConstrainedSpace, LowerBodySpace, StepContext

FEET = ("lfoot", "rfoot")


def _task(model):
    qs = model.posture("stand")
    qg = model.posture("crouch")
    fs = kin.contact_points(model, qs, "lfoot").mean(0) + kin.contact_points(model, qs, "rfoot").mean(0)
    fg = kin.contact_points(model, qg, "lfoot").mean(0) + kin.contact_points(model, qg, "rfoot").mean(0)
    qg[:2] += 0.5 * (fs - fg)[:2]  # same feet
    qg[model.dof_index("rhumerus_rx")] = -1.0
    return qs, qg


def _ctx(model, anchor):
    return StepContext(model, FloorOnlyChecker(model), FEET, anchor, 0.01, 0.02, travel_weights(model))


def test_travel_bound_holds(model, rng):
    """No capsule end point moves farther than the travel bound."""
    from helpers import random_configurations

    Qa = random_configurations(model, rng, 200)
    Qb = Qa + rng.normal(0, 0.05, size=Qa.shape)
    bound = travel(model, Qa, Qb)
    for f in np.linspace(0, 1, 11)[1:]:
        Qf = Qa + f * (Qb - Qa)
        pa, pb = kin.capsules(model, Qa)[:2], kin.capsules(model, Qf)[:2]
        moved = np.maximum(np.linalg.norm(pb[0] - pa[0], axis=-1), np.linalg.norm(pb[1] - pa[1], axis=-1)).max(-1)
        assert np.all(moved <= bound * f + 1e-12)


def test_lower_body_samples_hold_feet_and_balance(model):
    qs, qg = _task(model)
    ctx = _ctx(model, qs)
    A1 = model.components["A1"]
    lo = np.concatenate([qs[:6] - [0.3, 0.3, 0, 0.5, 0, 0], [0]]); lo[2], lo[4], lo[5] = 0.3, -0.3, -0.3
    hi = np.concatenate([qs[:6] + [0.3, 0.3, 0, 0.5, 0, 0], [0]]); hi[2], hi[4], hi[5] = 1.1, 1.4, 0.3
    sp = LowerBodySpace(ctx, qs, qg, A1, (lo[:6], hi[:6]))
    X = sp.sample(np.random.default_rng(0), 64)
    assert len(X) >= 10
    Q = sp.full(X)
    assert np.all(com_margin(model, Q, FEET) >= 0.01 - 1e-6)
    feet0 = np.concatenate([kin.contact_points(model, qs, f) for f in FEET])
    feet = np.concatenate([kin.contact_points(model, Q, f) for f in FEET], axis=1)
    assert np.linalg.norm(feet - feet0, axis=-1).max() <= 2e-3


def test_constrained_sampling_keeps_previous_components_on_their_path(model):
    qs, qg = _task(model)
    ctx = _ctx(model, qs)
    planned = model.components["A1"]
    w = np.zeros(38)
    w[planned] = travel_weights(model)[planned]
    movable = np.zeros(38, bool)
    movable[planned] = True
    nodes = ik.solve(model, np.linspace(qs, qg, 9), hold=FEET, anchors=np.broadcast_to(qs, (9, 38)),
                     support=FEET, margin=0.015, movable=movable).q  # a feet-fixed, balanced M_1
    M = Path.from_nodes(nodes, w)
    sp = ConstrainedSpace(ctx, M, model.components["A4"], planned, qs, qg)
    X = sp.sample(np.random.default_rng(3), 64)
    assert len(X) > 10
    Q = sp.full(X)
    on_path = M.at(X[:, 0])
    others = np.setdiff1d(np.arange(38), model.components["A4"])
    np.testing.assert_array_equal(Q[:, others], on_path[:, others])  # exactly on M_(k-1)(s)
    assert np.ptp(Q[:, model.components["A4"]], axis=0).max() > 0.5  # A4 samples freely


def test_plan_phase_in_open_space_is_valid_and_deterministic(model):
    qs, qg = _task(model)
    paths = []
    for _ in range(2):
        ctx = _ctx(model, qs)
        r = plan_phase(ctx, qs, qg, DecompositionConfig(), np.random.default_rng(11), time.perf_counter() + 60)
        paths.append(r.path.q)
        np.testing.assert_allclose(r.path.q[0], qs, atol=1e-9)
        np.testing.assert_allclose(r.path.q[-1], qg, atol=1e-9)
        fine = r.path.resample(0.01).q
        assert np.all(com_margin(model, fine, FEET) >= 0.01 - 1e-6)
        # open space: the configured order succeeds at once, every step solved
        assert [s.component for s in r.steps] == list(DecompositionConfig().order) and all(s.solved for s in r.steps)
    assert paths[0].tobytes() == paths[1].tobytes()


def test_constrained_samples_include_both_ends_of_the_previous_path(model):
    """A share of step-k samples sit exactly at s = 0 and s = 1, where the earlier components
    hold still while A_k moves (reach under the seat once the torso is down)."""
    qs, qg = _task(model)
    ctx = _ctx(model, qs)
    planned = model.components["A1"]
    w = np.zeros(38)
    w[planned] = travel_weights(model)[planned]
    M = Path.from_nodes(np.stack([qs, qs]), w)
    sp = ConstrainedSpace(ctx, M, model.components["A4"], planned, qs, qg)
    X = sp.sample(np.random.default_rng(4), 400)
    e = sp.end_share
    assert 0 < e < 0.5
    for share in (np.mean(X[:, 0] == 1.0), np.mean(X[:, 0] == 0.0)):
        assert abs(share - e) < 0.06
    assert abs(np.mean((X[:, 0] > 0) & (X[:, 0] < 1)) - (1 - 2 * e)) < 0.08
    lo, hi = sp.bounds
    assert np.all(X >= lo - 1e-12) and np.all(X <= hi + 1e-12)


def test_step_context_is_frozen_and_replace_keeps_it_whole(model):
    import dataclasses

    import pytest

    qs, _ = _task(model)
    ctx = _ctx(model, qs)
    with pytest.raises(dataclasses.FrozenInstanceError):
        ctx.margin = 0.0
    with pytest.raises(ValueError):
        ctx.anchor[0] = 1.0  # read-only: no caller can move the held feet afterwards
    assert ctx.anchor_points.shape == (len(ctx.contact_bodies), 3) and not ctx.weights.flags.writeable
    g = dataclasses.replace(ctx, guide=lambda u: np.repeat(qs[None], len(u), 0), hull=ctx.hull,
                            anchor_points=ctx.anchor_points)
    assert g.hull is ctx.hull and g.counters is ctx.counters and g.guide is not None
    np.testing.assert_array_equal(g.contact_local, ctx.contact_local)
