"""The ZMP pass sizes each local slow-down by a closed form (``timing.needed_slowdown``): a
ZMP at CoM + offset / k^2 for a time stretch k.  The law on random polygons and offsets, and
the pass on a real fast motion: no violation left, the geometry untouched, few rounds."""
from types import SimpleNamespace

import numpy as np

from humo.motion.balance import hull_margin, hull_of
from humo.motion.metric import travel_weights
from humo.plan.spaces import StepContext
from humo.plan.timing import TimingConfig, balance_frames, needed_slowdown, zmp_margins
from helpers import FloorOnlyChecker


def _polygon(rng):
    a = np.sort(rng.uniform(0, 2 * np.pi, 7))
    return hull_of(np.stack([0.2 * np.cos(a), 0.1 * np.sin(a)], axis=1))


def test_the_stretch_is_the_smallest_that_brings_the_zmp_inside():
    rng = np.random.default_rng(0)
    target = 0.01
    for _ in range(50):
        hull = _polygon(rng)
        ctx = SimpleNamespace(hull=hull)
        com = rng.uniform([-0.15, -0.07], [0.15, 0.07], size=(40, 2))
        off = rng.normal(0.0, 0.2, size=(40, 2))
        k = needed_slowdown(ctx, com, off, target)
        static = hull_margin(hull, com)
        assert np.all(np.isinf(k) == (static < target))   # no stretch helps a CoM too close
        ok = np.isfinite(k)
        m_at = hull_margin(hull, com[ok] + off[ok] / k[ok, None] ** 2)
        assert np.all(m_at >= target - 1e-9)               # enough ...
        more = k[ok] > 1 + 1e-9
        m_less = hull_margin(hull, com[ok][more] + off[ok][more] / (0.99 * k[ok][more, None]) ** 2)
        assert np.all(m_less < target)                      # ... and no more than needed
        inside = ok & (hull_margin(hull, com + off) >= target)
        np.testing.assert_allclose(k[inside], 1.0)          # inside already: no stretch


def test_a_fast_reach_is_balanced_by_slowing_it_down_where_it_needs(model):
    support = ("lfoot", "rfoot")
    q0 = model.posture("stand")
    Q = np.repeat(q0[None], 31, axis=0)
    # a fast forward bend of the trunk and both arms in one second: the ZMP leaves the feet
    u = 0.5 - 0.5 * np.cos(np.pi * np.linspace(0, 1, 31))
    for name, amp in (("lowerback_rx", 0.5), ("lhumerus_rx", 1.2), ("rhumerus_rx", 1.2)):
        Q[:, model.dof_names.index(name)] += amp * u
    t = np.linspace(0.0, 0.6, 31)
    ctx = StepContext(model, FloorOnlyChecker(model), support, q0, 0.01, 0.02, travel_weights(model))
    cfg = TimingConfig()
    before, _ = zmp_margins(ctx, Q, t)
    assert (before < 0).sum() >= 3
    Qb, tb, rep = balance_frames(ctx, Q, t, cfg)
    after, _ = zmp_margins(ctx, Qb, tb)
    assert rep.violations == 0 and after.min() >= cfg.zmp_margin
    assert rep.rounds <= 4 and rep.perturbed_frames == 0
    assert np.all(np.diff(tb) >= np.diff(t) - 1e-12)       # time only stretches ...
    assert tb[-1] < 4 * t[-1]                               # ... locally, not the whole motion 4x
