"""``timing.certify``: every chord between the final frames passes the edge test, or it fails.

A stand-in checker makes the law visible: a chord passes when it is short (at most 0.1 in
DOF 0, the path's direction) and neither end is off the path (|DOF 1| <= 0.01).  Frames
that the ZMP perturbation moved off the path then fail whatever is inserted next to them.
"""
from types import SimpleNamespace

import numpy as np
import pytest

from humo.errors import PlanningFailed
from humo.model.skeleton import DOF
from humo.motion.path import Path
from humo.plan.timing import certify


class Chords:
    resolution = 0.05

    def __init__(self, blocked_at=None):
        self.blocked_at = blocked_at  # a value of DOF 0 that no chord may cross (an obstacle)

    def edge_free(self, Qa, Qb, support=None):
        short = np.abs(Qb[:, 0] - Qa[:, 0]) <= 0.1 + 1e-12
        on_path = (np.abs(Qa[:, 1]) <= 0.01) & (np.abs(Qb[:, 1]) <= 0.01)
        ok = short & on_path
        if self.blocked_at is not None:
            lo, hi = np.minimum(Qa[:, 0], Qb[:, 0]), np.maximum(Qa[:, 0], Qb[:, 0])
            ok &= ~((lo <= self.blocked_at) & (self.blocked_at <= hi))
        return ok


def _line_path():
    q = np.zeros((2, DOF))
    q[1, 0] = 1.0
    w = np.zeros(DOF)
    w[0] = 1.0
    return Path.from_nodes(q, w)


def _frames(path, n=5):
    s = np.linspace(0.0, 1.0, n)
    return path.at(s), s, 2.0 * s


def test_long_chords_are_refined_and_every_new_chord_passes():
    path = _line_path()
    ctx = SimpleNamespace(checker=Chords())
    Q, s, t = _frames(path)
    Q2, s2, t2, added = certify(ctx, path, Q, s, t, ())
    assert added > 0 and len(Q2) == len(Q) + added
    assert ctx.checker.edge_free(Q2[:-1], Q2[1:]).all()
    assert np.all(np.diff(s2) > 0) and np.all(np.diff(t2) > 0)
    np.testing.assert_allclose(t2, 2.0 * s2)  # times interpolated with the parameter


def test_a_frame_moved_off_the_path_goes_back_to_the_path():
    path = _line_path()
    ctx = SimpleNamespace(checker=Chords())
    Q, s, t = _frames(path)
    Q[2, 1] = 0.05  # the ZMP perturbation moved the middle frame off the path
    Q2, s2, _, _ = certify(ctx, path, Q, s, t, ())
    assert ctx.checker.edge_free(Q2[:-1], Q2[1:]).all()
    mid = int(np.flatnonzero(np.isclose(s2, 0.5))[0])
    np.testing.assert_allclose(Q2[mid], path.at(np.array([0.5]))[0])
    # frames that were fine are kept as they were
    np.testing.assert_array_equal(Q2[0], Q[0])
    np.testing.assert_array_equal(Q2[-1], Q[-1])


def test_unverifiable_pieces_fail_instead_of_passing_silently():
    path = _line_path()
    ctx = SimpleNamespace(checker=Chords(blocked_at=0.52))  # the path itself is not free there
    Q, s, t = _frames(path)
    with pytest.raises(PlanningFailed, match="certified collision-free"):
        certify(ctx, path, Q, s, t, ())


def test_already_free_frames_are_returned_unchanged():
    path = _line_path()
    ctx = SimpleNamespace(checker=Chords())
    Q, s, t = _frames(path, n=21)
    Q2, s2, t2, added = certify(ctx, path, Q, s, t, ())
    assert added == 0 and Q2 is Q and s2 is s and t2 is t
