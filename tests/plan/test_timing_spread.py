"""``timing._spread``: an IK correction of one frame reaches its neighbours smoothly, so the
corrected motion has no kink (a kink is an acceleration spike, hence a new ZMP violation)."""
from types import SimpleNamespace

import numpy as np

from humo.model.skeleton import DOF
from humo.plan.timing import _spread


def _frames(T=30):
    Q = np.zeros((T, DOF))
    Q[:, 0] = np.linspace(0.0, 1.0, T)  # a straight, uniformly timed motion
    return Q


def test_one_correction_is_applied_in_full_and_tapers_smoothly():
    Q = _frames()
    ctx = SimpleNamespace(support=())  # no feet to hold: the displacement alone
    target = Q[10].copy()
    target[1] += 0.05
    Q2 = _spread(ctx, Q, np.array([10]), target[None])
    D = Q2[:, 1] - Q[:, 1]
    assert np.isclose(D[10], 0.05)
    np.testing.assert_allclose(D[[9, 11]], 0.05 * np.exp(-0.125))
    assert D[0] == 0.0 and D[-1] == 0.0  # ends pinned
    # second difference (acceleration at unit dt): far below the single-frame step's 2 * 0.05
    assert np.abs(np.diff(D, 2)).max() < 0.3 * 0.1


def test_overlapping_corrections_average_instead_of_adding_up():
    Q = _frames()
    ctx = SimpleNamespace(support=())
    idx = np.arange(12, 17)
    targets = Q[idx].copy()
    targets[:, 1] += 0.04  # five neighbouring frames, the same correction
    Q2 = _spread(ctx, Q, idx, targets)
    D = Q2[:, 1] - Q[:, 1]
    np.testing.assert_allclose(D[idx], 0.04, rtol=1e-9)  # not 5 x 0.04
    assert np.all(D <= 0.04 + 1e-12)
